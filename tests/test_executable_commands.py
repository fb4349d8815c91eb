"""Commands the servos can execute: rate limits, no jumps across changes of support."""

import numpy as np
import pytest

from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.transitions import blend_pose, swing_frame_weight
from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics
from zmpwalk.nao.rate_limit import JointRateLimiter
from zmpwalk.nao.whole_body import pose_matrix, yaw_rotation

_LIMIT = np.array([nao.VELOCITY_LIMITS[n] for n in nao.JOINT_NAMES])


def test_swing_frame_weight_ramps_in_and_out():
    assert swing_frame_weight(0.0, 0.0, 0.0) == 1.0
    assert swing_frame_weight(0.0, 0.0, 0.2) == 1.0  # the lift-off keeps its switch
    assert swing_frame_weight(0.5, 0.2, 0.2) == 1.0
    assert swing_frame_weight(0.0, 0.2, 0.2) == 0.0
    assert swing_frame_weight(1.0, 0.2, 0.2) == 0.0
    assert swing_frame_weight(0.9, 0.0, 0.2) == pytest.approx(0.5)  # smoothstep midpoint
    s = np.linspace(0.8, 1.0, 41)
    w = [swing_frame_weight(v, 0.0, 0.2) for v in s]
    assert np.all(np.diff(w) <= 0) and max(abs(np.diff(w))) < 0.04  # no step
    with pytest.raises(ValueError, match="touch_down"):
        swing_frame_weight(0.5, 0.1, 0.6)


def test_blend_pose_interpolates_position_and_rotation_on_the_geodesic():
    a = pose_matrix(yaw_rotation(0.0), np.array([0.0, 0.0, 0.3]))
    b = pose_matrix(yaw_rotation(0.4), np.array([0.1, -0.02, 0.3]))
    half = blend_pose(a, b, 0.5)
    assert np.allclose(half[:3, 3], [0.05, -0.01, 0.3])
    assert np.allclose(half[:3, :3], yaw_rotation(0.2))  # about one axis: half the angle
    assert blend_pose(a, b, 0.0) is a and blend_pose(a, b, 1.0) is b


def test_leg_rate_limit_keeps_every_joint_within_its_speed_and_the_leg_on_its_direction():
    lo, hi = np.array([nao.JOINT_LIMITS[n] for n in nao.JOINT_NAMES]).T
    q0 = np.clip(np.zeros(len(nao.JOINT_NAMES)), lo, hi)
    limiter = JointRateLimiter("leg", 0.01, 1.0, q0)
    want = q0.copy()
    left = nao.LEG_INDEX["left"]
    want[left[3]] = 0.5  # knee: 7.8 ticks' worth
    want[left[2]] = -0.1  # hip pitch: 1.6 ticks' worth
    out = limiter.limit(want)
    step = out - q0
    assert np.all(np.abs(step) <= _LIMIT * 0.01 + 1e-12)
    assert step[left[3]] == pytest.approx(_LIMIT[left[3]] * 0.01)  # the binding joint at its limit
    assert step[left[2]] / step[left[3]] == pytest.approx(-0.1 / 0.5)  # one factor for the leg
    joint = JointRateLimiter("joint", 0.01, 1.0, q0).limit(want)  # each joint at its limit
    assert joint[left[2]] == pytest.approx(-_LIMIT[left[2]] * 0.01)
    for _ in range(20):  # it gets there
        out = limiter.limit(want)
    assert np.allclose(out, want)
    with pytest.raises(ValueError, match="mode"):
        JointRateLimiter("fast", 0.01, 1.0, q0)


def _walk(engine: dict, steps: int = 8, speed: float = 0.14):
    """Walk the simulated NAO; per tick the IK's foot targets in the torso frame (2, 3) and the
    targets in force on the robot (26,)."""
    from zmpwalk.backends import SimBackend
    from zmpwalk.engine.walk import WalkEngine, standing_posture

    data = config_to_mapping(Config())
    data["engine"].update({"controller": "lmpc-constrained", "speed": speed, "steps": steps})
    data["engine"].update(engine)
    cfg = config_from_mapping(data)
    backend = SimBackend()
    q0 = standing_posture(cfg, backend.base_posture(cfg))
    robot = backend.open(cfg, q0, ())
    try:
        walk = WalkEngine(cfg, robot, q0)
        feet, targets = [], [robot.targets.copy()]
        solve = walk.ik.solve

        def probe(*args, **kwargs):
            sol = solve(*args, **kwargs)
            feet.append([kinematics.leg_fk(s, sol.q[nao.LEG_INDEX[s]])[:3, 3] for s in nao.SIDES])
            return sol

        walk.ik.solve = probe
        while not walk.finished and not robot.fallen:
            walk.tick()
            targets.append(robot.targets.copy())
        return np.array(feet), np.array(targets), robot.fallen
    finally:
        robot.close()


@pytest.mark.slow
def test_swing_targets_do_not_jump_at_touch_down():
    """The swing foot's target (torso frame) moves < 14 mm per tick with the default blend; the
    one-tick frame switch of before jumped ~20 mm (docs/design/walking.md, "Executable
    commands")."""
    feet, _, fallen = _walk({})
    assert not fallen
    jump = np.linalg.norm(np.diff(feet, axis=0), axis=2).max()
    old, _, _ = _walk({"swing_frame_blend": (0.0, 0.0)}, steps=4)
    old_jump = np.linalg.norm(np.diff(old, axis=0), axis=2).max()
    assert jump < 0.014 < old_jump


@pytest.mark.slow
def test_engine_rate_limit_keeps_the_commanded_leg_rates_within_the_nao_limits():
    _, targets, fallen = _walk({"rate_limit": "leg"})
    assert not fallen
    legs = np.concatenate([nao.LEG_INDEX[s] for s in nao.SIDES])
    rates = np.abs(np.diff(targets, axis=0))[:, legs] / 0.01
    assert np.all(rates <= _LIMIT[legs] * (1 + 1e-9))
    assert rates.max(axis=0)[3] > 0.95 * _LIMIT[legs][3]  # the knee does need its full speed


def test_weighted_rate_limit_keeps_the_swing_foot_on_its_xy_path_better_than_joint_cuts():
    """A knee step of 3x its limit: the weighted fit gives way in height; cutting joint by joint
    (what the servos do) moves the foot off its path in x as well."""
    from zmpwalk.nao.posture import crouch_posture

    q0 = crouch_posture(0.26)
    idx = nao.LEG_INDEX["right"]
    want = q0.copy()
    want[idx[3]] += 0.2  # knee flexes
    want[idx[2]] -= 0.1  # hip pitch: the foot lifts, about in place
    want[idx[4]] -= 0.1
    fit = JointRateLimiter("weighted", 0.01, 1.0, q0).limit(want, swing="right")
    cut = JointRateLimiter("joint", 0.01, 1.0, q0).limit(want)
    assert np.all(np.abs(fit - q0) <= _LIMIT * 0.01 + 1e-9)
    goal = kinematics.leg_fk("right", want[idx])[:3, 3]
    start = kinematics.leg_fk("right", q0[idx])[:3, 3]
    err_fit = kinematics.leg_fk("right", fit[idx])[:3, 3] - goal
    err_cut = kinematics.leg_fk("right", cut[idx])[:3, 3] - goal
    assert np.hypot(*err_fit[:2]) < 0.5 * np.hypot(*err_cut[:2])
    assert abs(err_fit[2]) < abs(goal[2] - start[2])  # and it still lifts
    # no limit exceeded: the IK's angles pass unchanged
    small = q0.copy()
    small[idx[3]] += 0.02
    lo, hi = np.array([nao.JOINT_LIMITS[n] for n in nao.JOINT_NAMES]).T
    passed = JointRateLimiter("weighted", 0.01, 1.0, q0).limit(small, "right")
    assert np.array_equal(passed, np.clip(small, lo, hi))
