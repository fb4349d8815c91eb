"""Analytical NAO leg kinematics: IK against FK, the hip yaw-pitch coupling, limits, bad input.

FK against an independent computation (MuJoCo) is in ``test_kinematics_mujoco.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics as kin

SIDES = ("left", "right")
LIMITS = {s: np.array([nao.JOINT_LIMITS[n] for n in nao.LEG_JOINTS[s]]) for s in SIDES}
KNEE_MIN = 0.1  # away from the straight-knee singularity
L1 = nao.KINEMATIC_CONSTANTS["ThighLength"]
L2 = nao.KINEMATIC_CONSTANTS["TibiaLength"]
OFFSETS = {
    "ankle": lambda side: np.zeros(3),
    "sole": lambda side: np.array(nao.SOLE_FRAME_IN_ANKLE),
    "sole centre": lambda side: np.array(nao.SOLE_OFFSET_IN_ANKLE[side]),
}


def hip_height_above_ankle_plane(q) -> float:
    """Component of the hip, seen from the ankle, along the ankle-pitch frame's z axis.

    Zero on the surface where the hip lies in the foot's x-y plane: there the ankle roll is
    undetermined (a true singularity of the leg), so random tests keep away from it.
    """
    q3, q4 = q[3], q[4]
    wx, wz = -L1 * math.sin(q3), L2 + L1 * math.cos(q3)
    return wx * math.sin(q4) + wz * math.cos(q4)


@st.composite
def leg_angles(draw, side):
    lim = LIMITS[side]
    q = [draw(st.floats(lo, hi)) for lo, hi in lim]
    q[3] = draw(st.floats(KNEE_MIN, lim[3][1]))
    q = np.array(q)
    assume(abs(hip_height_above_ankle_plane(q)) > 0.02)
    return q


def random_leg_angles(rng, side, n):
    lim = LIMITS[side]
    q = rng.uniform(lim[:, 0], lim[:, 1], size=(n, 6))
    q[:, 3] = rng.uniform(KNEE_MIN, lim[3, 1], size=n)
    keep = [abs(hip_height_above_ankle_plane(x)) > 0.02 for x in q]
    return q[np.array(keep)]


def rotation_angle(R) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def yaw_pose(x, y, z, yaw=0.0, pitch=0.0, roll=0.0):
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(pitch), math.sin(pitch)
    cx, sx = math.cos(roll), math.sin(roll)
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1.0]])
    Ry = np.array([[cy, 0, sy], [0, 1.0, 0], [-sy, 0, cy]])
    Rx = np.array([[1.0, 0, 0], [0, cx, -sx], [0, sx, cx]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = (x, y, z)
    return T


# ---------------------------------------------------------------------------------------------
# IK(FK(q)) = q and FK(IK(T)) = T
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", SIDES)
@settings(max_examples=1500, deadline=None)
@given(data=st.data())
def test_ik_inverts_fk_hypothesis(side, data):
    q = data.draw(leg_angles(side))
    offset = OFFSETS[data.draw(st.sampled_from(sorted(OFFSETS)))](side)
    T = kin.leg_fk(side, q, offset)
    sol = kin.leg_ik(side, T, offset)
    assert not sol.clipped
    np.testing.assert_allclose(sol.angles, q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(kin.leg_fk(side, sol.angles, offset), T, rtol=0, atol=1e-9)


@pytest.mark.parametrize("side", SIDES)
def test_ik_inverts_fk_dense_sweep(side):
    """20000 random configurations per leg (seeded): the worst error is far below 1e-9."""
    rng = np.random.default_rng(11 if side == "left" else 12)
    worst_q = worst_T = 0.0
    qs = random_leg_angles(rng, side, 20000)
    assert len(qs) > 15000
    for q in qs:
        T = kin.leg_fk(side, q)
        sol = kin.leg_ik(side, T)
        worst_q = max(worst_q, float(np.abs(sol.angles - q).max()))
        worst_T = max(worst_T, float(np.abs(kin.leg_fk(side, sol.angles) - T).max()))
    assert worst_q < 1e-9
    assert worst_T < 1e-12


@pytest.mark.parametrize("side", SIDES)
def test_fk_of_ik_for_directly_sampled_poses(side):
    """Poses drawn in a box around the walking stance (not from FK): where IK succeeds,
    FK(IK(T)) = T; most of the box is reachable."""
    rng = np.random.default_rng(3)
    s = 1.0 if side == "left" else -1.0
    solved = 0
    for _ in range(3000):
        T = yaw_pose(rng.uniform(-0.08, 0.08), s * 0.05 + rng.uniform(-0.05, 0.05),
                     rng.uniform(-0.32, -0.24), *rng.uniform(-0.3, 0.3, size=3))
        try:
            sol = kin.leg_ik(side, T)
        except ValueError:
            continue
        solved += 1
        assert np.all(sol.angles >= LIMITS[side][:, 0]) and np.all(sol.angles <= LIMITS[side][:, 1])
        np.testing.assert_allclose(kin.leg_fk(side, sol.angles), T, rtol=0, atol=1e-9)
    assert solved > 1800


def test_zero_posture_is_straight_leg_below_the_hip():
    c = nao.KINEMATIC_CONSTANTS
    T = kin.leg_fk("left", np.zeros(6), kin.ANKLE)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(
        T[:3, 3], [0, c["HipOffsetY"], -c["HipOffsetZ"] - c["ThighLength"] - c["TibiaLength"]],
        atol=1e-15,
    )
    # the sole (default end effector: the sole centre) of the zero posture is on the ground
    sole = kin.leg_fk("right", np.zeros(6))[:3, 3]
    np.testing.assert_allclose(sole[2], -nao.TORSO_HEIGHT_AT_ZERO_POSTURE, atol=1e-12)


def test_hip_yaw_pitch_axis_is_the_json_axis():
    """A pure hip yaw-pitch rotation turns the foot about (0, 1, -s)/sqrt(2) (json axis)."""
    links = {ln["joint"]["name"]: ln for ln in nao.load_parameters()["links"] if ln["joint"]}
    for side, name in (("left", "LHipYawPitch"), ("right", "RHipYawPitch")):
        axis = np.array(links[name]["joint"]["axis"])
        axis /= np.linalg.norm(axis)
        R = kin.leg_fk(side, [0.4, 0, 0, 0, 0, 0])[:3, :3]
        np.testing.assert_allclose(R @ axis, axis, atol=1e-12)
        assert rotation_angle(R) == pytest.approx(0.4, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# Unreachable poses
# ---------------------------------------------------------------------------------------------
def test_too_far_raises_naming_the_distance():
    T = yaw_pose(0.0, 0.05, -0.085 - 0.25)
    with pytest.raises(ValueError, match="out of reach.*leg length"):
        kin.leg_ik("left", T, kin.ANKLE)


def test_too_close_raises_naming_the_knee():
    T = yaw_pose(0.0, -0.05, -0.085 - 0.02)
    with pytest.raises(ValueError, match="too close.*knee"):
        kin.leg_ik("right", T, kin.ANKLE)


def test_joint_beyond_limit_raises_naming_the_joint():
    # a reachable distance, but the foot yawed 1.3 rad inwards: hip yaw-pitch beyond its limit
    T = yaw_pose(0.0, 0.05, -0.28, yaw=-1.3)
    with pytest.raises(ValueError, match="LHipYawPitch would be .* outside its limits"):
        kin.leg_ik("left", T, kin.ANKLE)
    # the right foot rolled 1 rad outwards: ankle roll beyond its limit
    T = yaw_pose(0.0, -0.05, -0.27, roll=-1.0)
    with pytest.raises(ValueError, match=r"RAnkle\w+ would be .* outside its limits"):
        kin.leg_ik("right", T, kin.ANKLE)


@pytest.mark.parametrize(
    "T",
    [yaw_pose(0.0, 0.05, -0.4), yaw_pose(0.0, 0.05, -0.09), yaw_pose(0.05, 0.05, -0.3, yaw=-1.3),
     yaw_pose(0.0, 0.1, -0.27, roll=1.2)],
    ids=["far", "close", "yaw", "roll"],
)
def test_clip_returns_limited_angles_and_true_residual(T):
    sol = kin.leg_ik("left", T, clip=True)
    assert sol.clipped
    lim = LIMITS["left"]
    assert np.all(sol.angles >= lim[:, 0]) and np.all(sol.angles <= lim[:, 1])
    reached = kin.leg_fk("left", sol.angles)
    assert sol.position_error == pytest.approx(np.linalg.norm(reached[:3, 3] - T[:3, 3]), abs=1e-12)
    assert sol.rotation_error == pytest.approx(
        rotation_angle(T[:3, :3].T @ reached[:3, :3]), abs=1e-7
    )
    assert sol.position_error + sol.rotation_error > 1e-3


def test_clipped_far_target_gives_straight_leg_pointing_at_it():
    hip = np.array([0.0, 0.05, -0.085])
    direction = np.array([0.2, 0.1, -1.0])
    direction /= np.linalg.norm(direction)
    T = np.eye(4)
    T[:3, 3] = hip + 0.3 * direction
    sol = kin.leg_ik("left", T, kin.ANKLE, clip=True)
    assert sol.angles[3] == pytest.approx(0.0, abs=1e-12)
    ankle = kin.leg_fk("left", sol.angles, kin.ANKLE)[:3, 3]
    np.testing.assert_allclose(ankle, hip + kin.LEG_REACH * direction, atol=1e-12)
    assert sol.position_error == pytest.approx(0.3 - kin.LEG_REACH, abs=1e-12)


def test_clip_on_reachable_pose_is_the_exact_solution():
    q = np.array([-0.2, 0.1, -0.5, 1.0, -0.45, -0.05])
    T = kin.leg_fk("left", q)
    sol = kin.leg_ik("left", T, clip=True)
    assert not sol.clipped and sol.position_error == 0.0
    np.testing.assert_allclose(sol.angles, q, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# Hip yaw-pitch coupling
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", SIDES)
@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_fixed_hip_yaw_pitch_with_own_value_is_exact(side, data):
    """Independent derivation (5-joint solver) agrees with the 6-joint closed form."""
    q = data.draw(leg_angles(side))
    lim1 = LIMITS[side][1]
    assume(lim1[0] + 0.01 < q[1] < lim1[1] - 0.01)
    offset = OFFSETS[data.draw(st.sampled_from(sorted(OFFSETS)))](side)
    T = kin.leg_fk(side, q, offset)
    sol = kin.leg_ik_with_hip_yaw_pitch(side, T, float(q[0]), offset)
    np.testing.assert_allclose(sol.angles, q, rtol=0, atol=1e-9)
    assert sol.position_error < 1e-9 and sol.rotation_error < 1e-9


def _check_approximate_foot(side, sol, T, offset=None):
    """Point and sole normal exact; the residual rotation is about the normal; residuals true."""
    reached = kin.leg_fk(side, sol.angles, offset)
    np.testing.assert_allclose(reached[:3, 3], T[:3, 3], atol=1e-9)
    np.testing.assert_allclose(reached[:3, 2], T[:3, 2], atol=1e-9)
    E = T[:3, :3].T @ reached[:3, :3]
    assert sol.rotation_error == pytest.approx(abs(math.atan2(E[1, 0], E[0, 0])), abs=1e-9)
    assert sol.position_error < 1e-9


def walking_pair(rng):
    """Two sole-centre poses of a walking-like stance (CoM ~0.26 m high) with independent yaws,
    hence different exact hip yaw-pitch values."""
    def foot(s):
        return yaw_pose(rng.uniform(-0.04, 0.07), s * rng.uniform(0.04, 0.08),
                        rng.uniform(-0.31, -0.28), rng.uniform(-0.3, 0.3),
                        rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1))

    return foot(1.0), foot(-1.0)


@pytest.mark.parametrize("policy", ["mean", "left", "right"])
def test_solve_legs_returns_one_common_hip_yaw_pitch(policy):
    rng = np.random.default_rng({"mean": 1, "left": 2, "right": 3}[policy])
    solved = 0
    for _ in range(300):
        T_l, T_r = walking_pair(rng)
        try:
            exact_l = kin.leg_ik("left", T_l).angles[0]
            exact_r = kin.leg_ik("right", T_r).angles[0]
            res = kin.solve_legs(T_l, T_r, hip_yaw_pitch_from=policy)
        except ValueError:
            continue
        solved += 1
        assert res.left.angles[0] == res.right.angles[0] == res.hip_yaw_pitch
        assert res.angles.shape == (12,)
        assert list(res.as_dict()) == list(nao.LEG_JOINTS["left"] + nao.LEG_JOINTS["right"])
        expected = {"mean": 0.5 * (exact_l + exact_r), "left": exact_l, "right": exact_r}[policy]
        assert res.hip_yaw_pitch == pytest.approx(expected, abs=1e-12)
        for side, T, leg in (("left", T_l, res.left), ("right", T_r, res.right)):
            if policy == side:
                np.testing.assert_allclose(kin.leg_fk(side, leg.angles), T, atol=1e-9)
            else:
                _check_approximate_foot(side, leg, T)
    assert solved > 250


def test_solve_legs_exact_for_mirror_symmetric_feet():
    T_l = yaw_pose(0.03, 0.06, -0.28, yaw=0.2, pitch=0.05, roll=0.04)
    M = np.diag([1.0, -1.0, 1.0, 1.0])
    T_r = M @ T_l @ M  # mirror image in the x-z plane
    res = kin.solve_legs(T_l, T_r)
    np.testing.assert_allclose(kin.leg_fk("left", res.left.angles), T_l, atol=1e-12)
    np.testing.assert_allclose(kin.leg_fk("right", res.right.angles), T_r, atol=1e-12)
    assert res.left.rotation_error == res.right.rotation_error == 0.0


def test_mean_policy_splits_the_yaw_residual():
    T_l = yaw_pose(0.0, 0.06, -0.28, yaw=0.25)
    T_r = yaw_pose(0.0, -0.06, -0.28)
    res = kin.solve_legs(T_l, T_r)
    one_sided = kin.solve_legs(T_l, T_r, hip_yaw_pitch_from="right")
    assert 0.0 < res.left.rotation_error < one_sided.left.rotation_error
    assert res.right.rotation_error > 0.0
    assert max(res.left.rotation_error, res.right.rotation_error) < one_sided.left.rotation_error


def test_fixed_hip_yaw_pitch_residual_grows_with_the_mismatch():
    q = np.array([-0.25, 0.05, -0.45, 0.9, -0.45, -0.05])
    T = kin.leg_fk("left", q)
    errors = [kin.leg_ik_with_hip_yaw_pitch("left", T, q[0] + d).rotation_error
              for d in (0.0, 0.02, 0.05, 0.1)]
    assert errors[0] < 1e-12
    assert all(a < b for a, b in zip(errors, errors[1:], strict=False))


# ---------------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------------
def test_bad_inputs_raise_value_error():
    T = kin.leg_fk("left", np.zeros(6))
    with pytest.raises(ValueError, match="side"):
        kin.leg_ik("middle", T)
    with pytest.raises(ValueError, match="4x4"):
        kin.leg_ik("left", np.eye(3))
    with pytest.raises(ValueError, match="finite"):
        kin.leg_ik("left", np.full((4, 4), np.nan))
    bad = T.copy()
    bad[:3, :3] *= 1.1
    with pytest.raises(ValueError, match="rotation matrix"):
        kin.leg_ik("left", bad)
    bad = T.copy()
    bad[:3, 0] *= -1.0  # a reflection
    with pytest.raises(ValueError, match="rotation matrix"):
        kin.leg_ik("left", bad)
    with pytest.raises(ValueError, match="foot_offset"):
        kin.leg_ik("left", T, foot_offset=(0, 0))
    with pytest.raises(ValueError, match="q must be 6"):
        kin.leg_fk("left", np.zeros(5))
    with pytest.raises(ValueError, match="q must be 6"):
        kin.leg_fk("left", [0, 0, np.inf, 0, 0, 0])
    with pytest.raises(ValueError, match="hip_yaw_pitch"):
        kin.leg_ik_with_hip_yaw_pitch("left", T, 2.0)
    with pytest.raises(ValueError, match="hip_yaw_pitch_from"):
        kin.solve_legs(T, kin.leg_fk("right", np.zeros(6)), hip_yaw_pitch_from="support")
    with pytest.raises(ValueError, match="T_right"):
        kin.solve_legs(T, np.eye(3))
