"""Actuation-error correction (paper section VI).

A commanded foot pose ``T_ref`` is never reached exactly: servos are compliant and lag. With
``T_m(k)`` the pose the encoders measure (forward kinematics) and ``T_ref(k-1)`` the pose
commanded one tick before, the actuation error is ``E(k) = T_m(k)^-1 T_ref(k-1)``. Assuming it
stays roughly constant over consecutive ticks, the next target is corrected by a damped copy of
it: ``T(k) = T_ref(k) E_gamma(k)``, where ``E_gamma`` scales the error's rotation and
displacement by ``0 <= gamma << 1``.

The paper scales the Euler angles of ``E``; here the rotation is scaled along its rotation
vector (the geodesic), which equals scaling the Euler angles to first order for the small
errors at hand and, unlike Euler angles, has no singularity or axis-order convention.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from zmpwalk.nao.whole_body import inverse_pose

__all__ = ["ActuationCorrection", "damped_error"]


def damped_error(measured: np.ndarray, commanded_prev: np.ndarray, gamma: float) -> np.ndarray:
    """``E_gamma`` from ``E = T_m^-1 T_ref(k-1)``: rotation vector and displacement times gamma."""
    e = inverse_pose(measured) @ commanded_prev
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(
        gamma * Rotation.from_matrix(e[:3, :3]).as_rotvec()
    ).as_matrix()
    out[:3, 3] = gamma * e[:3, 3]
    return out


class ActuationCorrection:
    """Per-foot damped actuation-error correction, ``T(k) = T_ref(k) E_gamma(k)``.

    Poses are 4x4 matrices in the torso frame (where the leg IK works). ``gamma = 0`` turns the
    correction off (the target passes through unchanged).
    """

    def __init__(self, gamma: float = 0.0, max_translation: float = 0.02):
        if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and 0.0 <= gamma <= 1.0):
            raise ValueError(f"gamma must be within [0, 1], got {gamma!r}")
        if not (math.isfinite(max_translation) and max_translation > 0):
            raise ValueError(f"max_translation must be > 0, got {max_translation!r}")
        self.gamma = float(gamma)
        self.max_translation = float(max_translation)
        self._previous: dict[str, np.ndarray] = {}

    def reset(self) -> None:
        self._previous.clear()

    def correct(self, side: str, target: np.ndarray, measured: np.ndarray) -> np.ndarray:
        """Corrected target for ``side`` given this tick's reference and the measured pose.

        The correction uses the previous tick's *reference* (``T_ref(k-1)``), remembered here;
        the first call of a side passes ``target`` through. The damped displacement is bounded
        by ``max_translation`` so a sensor glitch cannot throw the foot.
        """
        prev = self._previous.get(side)
        self._previous[side] = target
        if self.gamma == 0.0 or prev is None:
            return target
        e = damped_error(measured, prev, self.gamma)
        n = float(np.linalg.norm(e[:3, 3]))
        if n > self.max_translation:
            e[:3, 3] *= self.max_translation / n
        return target @ e
