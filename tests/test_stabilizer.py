"""Balance damping stabilizer: torso tilt from the IMU orientation, ankle offsets, closed loop."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from zmpwalk.nao import description as nao
from zmpwalk.nao.stabilizer import BalanceStabilizer, ankle_offsets, torso_tilt

_angle = st.floats(-0.5, 0.5)


def _rot(yaw=0.0, pitch=0.0, roll=0.0) -> np.ndarray:
    """Torso to world: yaw about z, then pitch about y, then roll about x (intrinsic)."""
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()


@given(yaw=st.floats(-math.pi, math.pi), pitch=_angle)
def test_pure_pitch_and_roll_are_read_back_at_any_heading(yaw, pitch):
    assert torso_tilt(_rot(yaw, pitch, 0.0)) == pytest.approx((pitch, 0.0), abs=1e-12)
    assert torso_tilt(_rot(yaw, 0.0, pitch)) == pytest.approx((0.0, pitch), abs=1e-12)


@settings(max_examples=50)
@given(yaw=st.floats(-math.pi, math.pi), pitch=_angle, roll=_angle)
def test_combined_tilt_matches_the_euler_angles_closed_form(yaw, pitch, roll):
    """For ``R = Rz(yaw) Ry(pitch) Rx(roll)`` the vertical in the torso frame is
    ``(-sin p, cos p sin r, cos p cos r)``: the tilt is ``(atan(tan p / cos r), r)``, whatever
    the heading."""
    expected = (math.atan(math.tan(pitch) / math.cos(roll)), roll)
    assert torso_tilt(_rot(yaw, pitch, roll)) == pytest.approx(expected, abs=1e-12)


def test_forward_lean_raises_the_ankle_pitch_target():
    # a torso leaning forward has its z axis pointing towards world +x
    rot = _rot(0.0, 0.1, 0.0)
    assert rot[0, 2] > 0
    d_pitch, d_roll = ankle_offsets(np.zeros(3), rot, (0.0, 0.0), (1.0, 1.0))
    assert d_pitch == pytest.approx(0.1) and d_roll == pytest.approx(0.0, abs=1e-15)
    # leaning right (z axis towards world -y): positive roll
    d_pitch, d_roll = ankle_offsets(np.zeros(3), _rot(0.0, 0.0, 0.1), (0.0, 0.0), (1.0, 1.0))
    assert _rot(0.0, 0.0, 0.1)[1, 2] < 0 and d_roll == pytest.approx(0.1)


def test_offsets_combine_gyro_and_tilt_error():
    gyro = np.array([0.3, -0.2, 5.0])  # yaw rate plays no part
    d_pitch, d_roll = ankle_offsets(
        gyro, _rot(1.0, 0.05, 0.0), (0.1, 0.2), (0.5, 2.0), tilt_ref=(0.02, 0.0)
    )
    assert d_pitch == pytest.approx(0.1 * -0.2 + 0.5 * (0.05 - 0.02))
    assert d_roll == pytest.approx(0.2 * 0.3 + 2.0 * 0.0, abs=1e-12)


def _index(name):
    return nao.JOINT_NAMES.index(name)


@pytest.mark.parametrize(
    "support, changed",
    [("left", ("LAnklePitch", "LAnkleRoll")), ("right", ("RAnklePitch", "RAnkleRoll")),
     ("mean", ("LAnklePitch", "LAnkleRoll", "RAnklePitch", "RAnkleRoll"))],
)  # fmt: skip
def test_apply_touches_only_the_support_ankles(support, changed):
    stab = BalanceStabilizer(gyro_gains=(0.1, 0.1), tilt_gains=(0.0, 0.0))
    q0 = np.linspace(-0.5, 0.5, len(nao.JOINT_NAMES))
    q = stab.apply(q0.copy(), np.array([0.2, 0.4, 0.0]), np.eye(3), support)
    diff = q - q0
    for name in nao.JOINT_NAMES:
        expected = 0.0
        if name in changed:
            expected = 0.04 if "Pitch" in name else 0.02
        assert diff[_index(name)] == pytest.approx(expected, abs=1e-15), name


def test_both_ankles_when_not_support_only_and_off_passes_through():
    stab = BalanceStabilizer((0.1, 0.0), (0.0, 0.0), support_only=False)
    q = stab.apply(np.zeros(26), np.array([0.0, 1.0, 0.0]), np.eye(3), "left")
    assert q[_index("LAnklePitch")] == pytest.approx(0.1) == q[_index("RAnklePitch")]
    off = BalanceStabilizer()
    q0 = np.zeros(26)
    assert not off.enabled and off.apply(q0, np.ones(3), np.eye(3), "left") is q0


def test_offsets_are_bounded_by_the_limit_and_unchanged_below_it():
    """A gyro spike (5 rad/s at gain 0.05: 0.25 rad asked) is cut to the limit on each axis,
    with its sign; below the limit the offsets are ankle_offsets' own."""
    stab = BalanceStabilizer((0.05, 0.05), limit=0.1)
    q = stab.apply(np.zeros(26), np.array([-5.0, 5.0, 0.0]), np.eye(3), "left")
    assert q[_index("LAnklePitch")] == pytest.approx(0.1)
    assert q[_index("LAnkleRoll")] == pytest.approx(-0.1)
    gyro = np.array([0.4, -0.6, 0.0])
    q = stab.apply(np.zeros(26), gyro, _rot(0.0, 0.02, 0.0), "left")
    expected = ankle_offsets(gyro, _rot(0.0, 0.02, 0.0), (0.05, 0.05), (0.0, 0.0))
    assert (q[_index("LAnklePitch")], q[_index("LAnkleRoll")]) == pytest.approx(expected)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="limit"):
        BalanceStabilizer(limit=0.0)
    with pytest.raises(ValueError, match="gyro_gains"):
        BalanceStabilizer(gyro_gains=(0.1,))
    with pytest.raises(ValueError, match="tilt_gains"):
        BalanceStabilizer(tilt_gains=(math.nan, 0.0))
    with pytest.raises(ValueError, match="support"):
        BalanceStabilizer((0.1, 0.1)).apply(np.zeros(26), np.zeros(3), np.eye(3), "both")


@pytest.mark.slow
def test_paper_feedback_stands_only_with_the_stabilizer_and_the_paper_command():
    """Closed loop on MuJoCo, realistic sensors, the estimate fed back in full (gain 1): the
    robot keeps standing through a one-step plan with the stabilizer and the paper's command
    ``A x_est + b u``, and falls with the model integrator as the command
    (docs/design/walking.md, "The paper's loop")."""
    from zmpwalk.config import config_from_mapping
    from zmpwalk.engine.walk import WalkEngine, standing_posture
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    def fell(**engine):
        cfg = config_from_mapping(
            {
                "engine": {
                    "steps": 1,
                    "speed": 0.0,
                    "feedback_gain": 1.0,
                    "controller": "lmpc-constrained",
                    **engine,
                },
                "balance": {"enabled": False},  # the paper's loop: controllers on the estimate
            }
        )
        q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
        robot = MujocoNao(cfg.robot, cfg.sensors, posture=q0)
        eng = WalkEngine(cfg, robot, q0)
        while not eng.finished and not robot.fallen:
            eng.tick()
        return robot.fallen

    paper = {"stabilizer_gyro": (0.03, 0.03), "stabilizer_tilt": (1.0, 1.0)}
    assert not fell(command_from="controlled", **paper)
    assert fell(command_from="model")
