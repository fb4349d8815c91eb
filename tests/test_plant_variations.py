"""Plant variations of the simulated NAO: command delay (a FIFO of joint targets), torso payload."""

import numpy as np
import pytest

from zmpwalk.config import ConfigError, config_from_mapping
from zmpwalk.config.sim import RobotConfig, SensorConfig
from zmpwalk.nao.description import JOINT_INDEX
from zmpwalk.nao.posture import crouch_posture
from zmpwalk.sim.mujoco import mjcf
from zmpwalk.sim.mujoco.robot import MujocoNao

IDEAL = SensorConfig(profile="ideal")
JOINT = JOINT_INDEX["LKneePitch"]


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_command_delay_shifts_the_applied_target_by_exactly_n_ticks(delay):
    robot = MujocoNao(RobotConfig(command_delay_ticks=delay), IDEAL)
    q0 = robot.targets
    knee_act = [robot.model.actuator(i).name for i in range(robot.model.nu)].index("LKneePitch")
    applied, ctrl = [], []
    for tick in range(8):
        q = q0.copy()
        q[JOINT] += 0.001 * (tick + 1)  # a distinct, rate-limit-free target every tick
        robot.command(q)
        robot.step()
        applied.append(robot.applied_targets[JOINT])
        ctrl.append(robot.data.ctrl[knee_act])
    expected = [
        q0[JOINT] if tick < delay else q0[JOINT] + 0.001 * (tick + 1 - delay) for tick in range(8)
    ]
    np.testing.assert_allclose(applied, expected, atol=1e-12)
    np.testing.assert_allclose(ctrl, expected, atol=1e-12)
    assert robot.targets[JOINT] == pytest.approx(q0[JOINT] + 0.008)  # the latest command


def test_command_delay_changes_the_motion_only_by_the_delay():
    """The delayed robot's trajectory under a step command is the undelayed one, N ticks later."""
    runs = {}
    for delay in (0, 2):
        robot = MujocoNao(RobotConfig(command_delay_ticks=delay), IDEAL)
        q = robot.targets
        q[JOINT_INDEX["HeadYaw"]] += 0.3
        head = []
        for _ in range(30):
            robot.command(q)
            robot.step()
            head.append(robot.read().q[JOINT_INDEX["HeadYaw"]])
        runs[delay] = np.array(head)
    assert abs(runs[0][5] - runs[0][0]) > 0.02  # the head moved
    # the head is a light chain on a standing body: its motion is the same, shifted by 2 ticks
    np.testing.assert_allclose(runs[2][2:], runs[0][:-2], atol=2e-3)
    assert abs(runs[2][1] - runs[2][0]) < 1e-3  # nothing moved in the delayed ticks


@pytest.mark.parametrize(
    "key, value, allowed",
    [("command_delay_ticks", 4, "<= 3"), ("command_delay_ticks", -1, ">= 0"),
     ("payload_kg", 1.5, "<= 1.0"), ("payload_kg", -0.1, ">= 0.0")],
)  # fmt: skip
def test_plant_variation_ranges_are_checked(key, value, allowed):
    with pytest.raises(ConfigError, match=rf"robot\.{key} = .* \(allowed: .*{allowed}"):
        config_from_mapping({"robot": {key: value}})


def test_command_delay_must_be_whole_ticks():
    with pytest.raises(ConfigError, match="robot.command_delay_ticks"):
        config_from_mapping({"robot": {"command_delay_ticks": 1.5}})
    with pytest.raises(ConfigError, match="robot.command_delay_ticks"):
        RobotConfig(command_delay_ticks=1.5)


def test_payload_adds_its_mass_at_the_torso_com():
    base = mjcf.load_model(RobotConfig())
    heavy = mjcf.load_model(RobotConfig(payload_kg=0.7))
    torso = base.body("torso").id
    assert heavy.body_subtreemass[0] - base.body_subtreemass[0] == pytest.approx(0.7, abs=1e-9)
    assert heavy.body_mass[torso] - base.body_mass[torso] == pytest.approx(0.7, abs=1e-9)
    np.testing.assert_allclose(heavy.body_ipos[torso], base.body_ipos[torso], atol=1e-12)
    np.testing.assert_allclose(heavy.body_inertia[torso], base.body_inertia[torso], rtol=1e-9)
    # the whole-body CoM moves towards the torso's CoM by the lever rule
    rb, rh = MujocoNao(RobotConfig(), IDEAL), MujocoNao(RobotConfig(payload_kg=0.7), IDEAL)
    m0 = base.body_subtreemass[0]
    com0 = rb.truth().com
    torso_com = rb.data.xipos[torso]
    np.testing.assert_allclose(rh.truth().com, (m0 * com0 + 0.7 * torso_com) / (m0 + 0.7),
                               atol=1e-9)  # fmt: skip


def test_standing_with_a_half_kilogram_payload_does_not_fall():
    posture = crouch_posture(0.26)
    robot = MujocoNao(RobotConfig(payload_kg=0.5), SensorConfig(), posture=posture)
    for _ in range(300):
        robot.command(posture)
        robot.step()
    assert not robot.fallen
    assert robot.torso_tilt() < 0.2
