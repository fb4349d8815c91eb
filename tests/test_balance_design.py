"""The balance layer's design maths, each against an independent computation."""

import math

import numpy as np
import pytest

from zmpwalk.balance import design
from zmpwalk.nao import kinematics
from zmpwalk.nao.whole_body import pose_matrix, yaw_rotation


@pytest.mark.parametrize("damping", [0.5, 0.7, 1.0, 2.0])
def test_dcm_gain_places_the_error_poles_at_the_requested_damping(damping):
    omega, lag = math.sqrt(9.81 / 0.26), 0.04
    k = design.dcm_gain(omega, lag, damping)
    # independent: simulate (B2) and read the damping from the eigenvalues of its matrix
    a = np.array([[omega, -omega], [k / lag, -1.0 / lag]])
    poles = np.linalg.eigvals(a)
    assert np.all(poles.real < 0)
    wn = math.sqrt(abs(np.prod(poles)))
    assert -poles.real.sum() / (2 * wn) == pytest.approx(damping, rel=1e-9)
    # and the error of a capture-point offset decays in a forward-Euler simulation
    x, dt = np.array([0.01, 0.0]), 1e-4
    for _ in range(int(5.0 / dt)):
        x = x + dt * (a @ x)
    assert abs(x[0]) < 1e-4


def test_dcm_gain_rejects_a_lag_no_feedback_can_handle():
    with pytest.raises(ValueError, match="lag"):
        design.dcm_gain(6.0, 0.2, 1.0)
    assert design.dcm_gain(6.0, 0.0, 0.5) == pytest.approx(3.0)


def test_double_support_split_reconstructs_the_zmp():
    left, right = np.array([0.05, 0.056]), np.array([0.0, -0.056])
    p = np.array([0.03, 0.01])
    w, cl, cr = design.double_support_split(p, left, right)
    assert 0.0 < w < 1.0
    assert w * cl + (1 - w) * cr == pytest.approx(p)


def test_clip_to_sole_in_a_rotated_foot():
    sole = pose_matrix(yaw_rotation(math.pi / 2), np.array([0.1, 0.2, 0.0]))
    # 0.2 m ahead in the world is sideways for a foot turned by 90 degrees: clipped to width
    p = design.clip_to_sole(np.array([0.3, 0.2]), sole, 0.07, 0.04)
    assert p == pytest.approx([0.14, 0.2])


@pytest.mark.parametrize("side, q", [
    ("left", [0.0, 0.05, -0.45, 0.9, -0.45, -0.05]),
    ("right", [-0.3, -0.2, -0.6, 1.2, -0.5, 0.15]),
    ("left", [0.4, 0.3, -0.2, 0.4, 0.3, -0.3]),
])  # fmt: skip
def test_leg_torques_equal_the_virtual_work_of_the_force(side, q):
    rng = np.random.default_rng(3)
    q = np.array(q)
    t = kinematics.leg_fk(side, q)
    point = t[:3, 3] + t[:3, :3] @ np.array([0.03, -0.01, 0.0])
    force = rng.normal(size=3)
    tau = design.leg_torques(side, q, point, force)
    # independent: the work of the force over a small motion of each joint (central difference)
    local = t[:3, :3].T @ (point - t[:3, 3])
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = 1e-5
        tp, tm = kinematics.leg_fk(side, q + dq), kinematics.leg_fk(side, q - dq)
        moved = tp[:3, 3] + tp[:3, :3] @ local - tm[:3, 3] - tm[:3, :3] @ local
        assert tau[j] == pytest.approx(force @ moved / 2e-5, rel=1e-6, abs=1e-9)
    with pytest.raises(ValueError, match="side"):
        design.leg_torques("middle", q, point, force)
