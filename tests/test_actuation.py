"""Actuation-error correction (section VI) against a servo with a constant error."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from zmpwalk.nao.actuation import ActuationCorrection, damped_error


def _pose(rotvec, pos):
    t = np.eye(4)
    t[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    t[:3, 3] = pos
    return t


def test_gamma_zero_passes_through():
    corr = ActuationCorrection(0.0)
    target = _pose([0.1, 0, 0], [0, 0.05, -0.2])
    assert corr.correct("left", target, np.eye(4)) is target
    assert corr.correct("left", target, np.eye(4)) is target


def test_damped_error_scales_small_errors_like_euler_angles():
    measured = _pose([0.01, -0.02, 0.005], [0.001, 0.002, -0.003])
    e_full = np.linalg.inv(measured)  # commanded = identity
    eg = damped_error(measured, np.eye(4), 0.3)
    # paper's recipe: Euler angles and displacement of E scaled by gamma
    euler = Rotation.from_matrix(e_full[:3, :3]).as_euler("xyz") * 0.3
    np.testing.assert_allclose(
        eg[:3, :3], Rotation.from_euler("xyz", euler).as_matrix(), atol=5e-5
    )  # equal to first order
    np.testing.assert_allclose(eg[:3, 3], 0.3 * e_full[:3, 3], atol=1e-15)


def test_constant_sag_is_reduced_by_one_plus_gamma():
    """A servo that always falls short by a constant offset d: the correction leaves d/(1+g)."""
    gamma, sag = 0.5, np.array([0.0, 0.0, 0.01])
    corr = ActuationCorrection(gamma)
    reference = _pose([0, 0, 0], [0.02, 0.05, -0.2])
    command = reference
    measured = reference
    for _ in range(60):
        measured = command.copy()
        measured[:3, 3] -= sag  # the servo reaches the command minus the sag
        command = corr.correct("left", reference, measured)
    residual = reference[:3, 3] - measured[:3, 3]
    np.testing.assert_allclose(residual, sag / (1 + gamma), atol=1e-9)


def test_bad_gamma():
    with pytest.raises(ValueError, match="gamma"):
        ActuationCorrection(1.5)
