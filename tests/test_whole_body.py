"""Whole-body IK: the CoM reaches its target and the feet their poses (checked by FK)."""

import numpy as np
import pytest

from zmpwalk.nao import kinematics
from zmpwalk.nao.description import LEG_INDEX
from zmpwalk.nao.posture import crouch_posture
from zmpwalk.nao.whole_body import WholeBodyIK, pose_matrix, yaw_rotation


def _feet(dx=0.0, yaw=0.0, lift=0.0):
    left = pose_matrix(yaw_rotation(yaw), [dx, 0.056, lift])
    right = pose_matrix(np.eye(3), [0.0, -0.056, 0.0])
    return left, right


@pytest.mark.parametrize("dx, yaw, lift", [(0.0, 0.0, 0.0), (0.05, 0.2, 0.03), (-0.03, -0.1, 0.01)])
def test_com_and_feet_reached(dx, yaw, lift):
    ik = WholeBodyIK(crouch_posture(0.26), iterations=20)
    left, right = _feet(dx, yaw, lift)
    target = np.array([0.01, -0.02, 0.255])
    sol = ik.solve(target, left, right, torso_yaw=yaw / 2, support="right", check=True)
    assert sol.com_error < 1e-6
    # independent check: CoM from the body model placed at the returned torso pose
    com_world = sol.torso[:3, :3] @ kinematics.com_position(sol.q) + sol.torso[:3, 3]
    np.testing.assert_allclose(com_world, target, atol=1e-6)
    # the support foot exactly, the other up to the coupled hip yaw-pitch's yaw residual
    for side, want, tol in (("right", right, 1e-9), ("left", left, 2e-3)):
        got = sol.torso @ kinematics.leg_fk(side, sol.q[LEG_INDEX[side]])
        np.testing.assert_allclose(got[:3, 3], want[:3, 3], atol=max(tol, 1e-9))


def test_one_iteration_per_tick_tracks_a_moving_target():
    ik = WholeBodyIK(crouch_posture(0.26), iterations=1)
    left, right = _feet()
    errors = []
    for k in range(100):
        target = np.array([0.02 * np.sin(k / 15), 0.03 * np.sin(k / 10), 0.26])
        errors.append(ik.solve(target, left, right, 0.0, check=True).com_error)
    assert max(errors[5:]) < 2e-3  # sub-millimetre to millimetre lag at walking speeds


def test_swing_foot_placed_in_measured_torso_frame():
    ik = WholeBodyIK(crouch_posture(0.26), iterations=4)
    left, right = _feet(0.04, 0.0, 0.02)
    target = np.array([0.0, -0.03, 0.26])
    nominal = ik.solve(target, left, right, 0.0, support="right")
    tilted = nominal.torso.copy()
    tilted[:3, :3] = tilted[:3, :3] @ np.array(
        [[1, 0, 0], [0, np.cos(0.08), -np.sin(0.08)], [0, np.sin(0.08), np.cos(0.08)]]
    )
    sol = ik.solve(target, left, right, 0.0, support="right", swing="left", measured_torso=tilted)
    # the swing foot reaches its world target from the MEASURED torso pose
    got = tilted @ kinematics.leg_fk("left", sol.q[LEG_INDEX["left"]])
    np.testing.assert_allclose(got[:3, 3], left[:3, 3], atol=2e-3)


def test_bad_arguments():
    with pytest.raises(ValueError, match="base_posture"):
        WholeBodyIK(np.zeros(3))
    with pytest.raises(ValueError, match="iterations"):
        WholeBodyIK(crouch_posture(0.26), iterations=0)
    with pytest.raises(ValueError, match="torso_pitch"):
        WholeBodyIK(crouch_posture(0.26), torso_pitch=2.0)
