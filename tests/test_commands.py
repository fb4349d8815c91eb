"""Walking where it is sent: schedules, targets, the envelope, odometry, steering.

The pure parts are checked against independent computations; the closed-loop behaviour by a
few short walks on the simulated NAO (marked slow)."""

import math

import numpy as np
import pytest

from zmpwalk.cli import main
from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.commands import STOP, KeyboardSource, ScheduleSource, Velocity, read_schedule
from zmpwalk.engine.metrics import pose_metrics, se2_rates
from zmpwalk.gait.anchoring import SteeredPlanner
from zmpwalk.gait.config import GaitConfig
from zmpwalk.gait.envelope import envelope_clip, fast_gait, gait_for_commands
from zmpwalk.gait.footsteps import command_limits
from zmpwalk.gait.plan import standing_stance
from zmpwalk.gait.target import parse_target, steps_to_target, walk_frame
from zmpwalk.nao.odometry import compose_pose, invert_pose, relative_pose


def write(tmp_path, text):
    path = tmp_path / "cmd.csv"
    path.write_text(text)
    return path


# ----------------------------------------------------------------------------- schedules
def test_schedule_parses_and_polls(tmp_path):
    src = ScheduleSource(write(tmp_path, "t,vx,vy,wz\n0,0.1,0,0\n2.5,0,0.05,0.2\n5,0,0,0\n"))
    assert src.poll(0.0) == Velocity(0.1, 0.0, 0.0)
    assert src.poll(1.0) is None
    assert src.poll(2.5) == Velocity(0.0, 0.05, 0.2)
    assert src.poll(6.0) is STOP  # a last row of zeros ends the walk


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,vx,vy,wz\n1,0.1,0,0\n0.5,0,0,0\n", "times must increase"),
        ("t,vx,vy,wz\n0,nan,0,0\n", "must be finite"),
        ("t,vx,vy,wz,speed\n0,0,0,0,1\n", "unknown column(s) speed"),
        ("t,vx,vy\n0,0,0\n", "missing wz"),
        ("t,vx,vy,wz\n0,fast,0,0\n", "is not a number"),
        ("t,vx,vy,wz\n", "no commands"),
    ],
)
def test_schedule_errors_name_the_problem(tmp_path, text, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        read_schedule(write(tmp_path, text))


def test_cli_bad_schedule_and_target_fail_before_walking(tmp_path, capsys, monkeypatch):
    import zmpwalk.engine.run as run_module

    monkeypatch.setattr(run_module, "run_walk", lambda *a, **k: pytest.fail("simulated"))
    bad = write(tmp_path, "t,vx,vy,wz\n2,0.1,0,0\n1,0,0,0\n")
    assert main(["walk", "--commands", str(bad), "--no-progress"]) == 2
    assert "times must increase" in capsys.readouterr().err
    assert main(["walk", "--target", "1,nan,0", "--no-progress"]) == 2
    assert "finite" in capsys.readouterr().err


def test_keyboard_source():
    keys = KeyboardSource()
    assert keys.poll(0.0) is None
    keys.key(265)  # up
    keys.key(265)
    keys.key(263)  # left: turn
    assert keys.poll(0.1) == Velocity(0.1, 0.0, 0.2)
    keys.key(259)  # backspace: stop
    keys.key(265)
    assert keys.poll(0.2) is STOP


# ----------------------------------------------------------------------------- envelope
def test_envelope_reaches_the_issue_speeds_and_keeps_default_timing():
    cfg = GaitConfig()
    lim = command_limits(fast_gait(cfg))
    assert lim["vx_max"] >= 0.30 - 1e-9 and lim["vx_min"] <= -0.10 + 1e-9
    assert lim["vy_max"] >= 0.15 - 1e-9 and lim["wz_max"] >= 1.0 - 1e-9
    assert gait_for_commands(cfg, [(0.21, 0, 0), (0, 0.05, 0), (0, 0, 0.3)]) is cfg
    assert gait_for_commands(cfg, [(0.3, 0, 0)]).step_period_s < cfg.step_period_s
    clip = envelope_clip(0.30, 0.15, 0.0, fast_gait(cfg))  # both axes at their edge: halved
    assert clip.clipped and clip.applied == pytest.approx((0.15, 0.075, 0.0))


# ----------------------------------------------------------------------------- target, poses
def test_target_steps_end_on_the_target_stance():
    cfg = GaitConfig()
    target = (0.6, -0.3, 1.2)
    commands = steps_to_target(standing_stance(cfg=cfg), target, cfg)
    planner = SteeredPlanner(cfg, 2, (0.0, 0.0, 0.0))
    planner.set_step_commands(commands)
    left, right = planner.plan.final_stance
    frame = walk_frame(left, cfg)
    assert frame == pytest.approx(target, abs=3e-3)
    assert right.relative(left)[1] == pytest.approx(cfg.feet_separation, abs=1e-6)
    with pytest.raises(ValueError, match="finite"):
        parse_target("1,inf,0")


def test_planar_pose_algebra_and_rates():
    a, b = (0.3, -0.2, 0.7), (1.0, 0.4, -0.5)
    assert compose_pose(a, relative_pose(a, b)) == pytest.approx(b)
    assert compose_pose(a, invert_pose(a)) == pytest.approx((0, 0, 0), abs=1e-12)
    v, w, dt = 0.2, -0.4, 3.0  # a constant twist, integrated in closed form
    th = w * dt
    end = (v / w * math.sin(th), v / w * (1 - math.cos(th)), th)
    assert se2_rates((0, 0, 0), end, dt) == pytest.approx((v, 0.0, w))
    m = pose_metrics([[0, 0, 0], [1.0, 0.1, 0.2]], (1.0, 0.0, 0.25), (0.98, 0.1, 0.2))
    assert m["pose_error_m"] == pytest.approx(0.1) and m["odometry_error_m"] == pytest.approx(0.02)
    assert m["yaw_error_rad"] == pytest.approx(-0.05)


def test_stop_and_set_command_replan_only_unstarted_steps():
    planner = SteeredPlanner(GaitConfig(), 20, (0.1, 0.0, 0.0))
    k = planner.plan.steps[3].ss_begin + 5  # step 3 in swing
    before = planner.plan.steps[:4]
    planner.set_command(0.0, 0.0, 0.5, k)
    assert planner.plan.steps[:4] == before
    assert planner.plan.steps[5].target.theta > planner.plan.steps[4].support.theta
    n = planner.stop(k)
    assert n == 5 and planner.plan.steps[-1].command == (0.0, 0.0, 0.0)
    left, right = planner.plan.final_stance
    assert right.relative(left)[2] == pytest.approx(0.0, abs=1e-9)  # closed, parallel feet


# ----------------------------------------------------------------------------- short walks
def _engine(**engine):
    from zmpwalk.engine.walk import WalkEngine, standing_posture
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    data = config_to_mapping(Config())
    data["engine"].update(engine)
    cfg = config_from_mapping(data)
    q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
    robot = MujocoNao(cfg.robot, cfg.sensors, posture=q0)
    return WalkEngine(cfg, robot, q0), robot


def _walk(engine, robot, until=None):
    rows = []
    while not engine.finished and (until is None or engine.k < until):
        rows.append(engine.tick())
        assert not robot.fallen, f"fell at {robot.time:.2f} s"
    return rows


def _torso(robot):
    tr = robot.truth()
    yaw = math.atan2(tr.torso_rot[1, 0], tr.torso_rot[0, 0])
    return np.array([tr.torso_pos[0], tr.torso_pos[1], yaw])


@pytest.mark.slow
def test_set_command_turns_the_walk_and_stop_ends_standing():
    engine, robot = _engine(speed=0.1, steps=40)
    _walk(engine, robot, until=250)
    engine.set_command(0.0, 0.0, 0.4)
    _walk(engine, robot, until=450)
    n = engine.stop()
    rows = _walk(engine, robot)
    assert n < 40 and engine.finished
    yaw = _torso(robot)[2]
    assert yaw > 0.4  # it turned left after the new command
    tr = robot.truth()
    assert tr.force_left[2] > 5 and tr.force_right[2] > 5  # standing on both feet
    left, right = engine.plan.final_stance
    assert abs(right.relative(left)[2]) < 1e-9
    # odometry vs truth over the walk: within a centimetre and 2 degrees
    odo = np.array([rows[-1].odom_x, rows[-1].odom_y, rows[-1].odom_yaw])
    true = _torso(robot)
    assert np.hypot(*(odo[:2] - true[:2])) < 0.01 and abs(odo[2] - true[2]) < math.radians(2)


@pytest.mark.slow
def test_short_target_is_reached_standing():
    engine, robot = _engine()
    engine.set_target(0.3, 0.1, 0.5)
    _walk(engine, robot)
    true = _torso(robot)
    assert np.hypot(true[0] - 0.3, true[1] - 0.1) < 0.03
    assert abs(true[2] - 0.5) < math.radians(5)
