"""Joint postures of the NAO: the default (arms down) posture and the crouched walking stance.

A posture is a ``(26,)`` array in :data:`zmpwalk.nao.description.JOINT_NAMES` order.

Default posture (:func:`default_posture`): head straight; arms hanging down along the body
(``ShoulderPitch`` = pi/2 turns the forward-pointing zero-posture arm down), abducted by
``ShoulderRoll`` = +-0.15 rad so the hands stay ~3 cm clear of the hips, elbows at their
straightest limit (``ElbowRoll`` = -+0.0349 rad), wrists and hands 0; legs straight.

Crouch (:func:`crouch_posture`): torso upright, feet flat, the legs bent by equal amounts
``HipPitch = -a, KneePitch = 2a, AnklePitch = -a``, ``a`` found by bisection on the MuJoCo model so
that the whole-body CoM is ``com_height`` above the soles (whole-body CoM and sole positions from
the forward kinematics of :mod:`zmpwalk.nao.kinematics`; no inverse kinematics involved).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping

import numpy as np

from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics

__all__ = [
    "ARM_DOWN_POSTURE",
    "default_posture",
    "posture_from_mapping",
    "with_legs",
    "crouch_posture",
    "crouch_bend",
    "com_height_of_bend",
]


ARM_DOWN_POSTURE: dict[str, float] = {
    "LShoulderPitch": math.pi / 2,
    "LShoulderRoll": 0.15,
    "LElbowYaw": 0.0,
    "LElbowRoll": nao.JOINT_LIMITS["LElbowRoll"][1],
    "LWristYaw": 0.0,
    "LHand": 0.0,
    "RShoulderPitch": math.pi / 2,
    "RShoulderRoll": -0.15,
    "RElbowYaw": 0.0,
    "RElbowRoll": nao.JOINT_LIMITS["RElbowRoll"][0],
    "RWristYaw": 0.0,
    "RHand": 0.0,
}


def posture_from_mapping(angles: Mapping[str, float], base: np.ndarray | None = None) -> np.ndarray:
    """``base`` (default :func:`default_posture`) with the named joints replaced."""
    q = default_posture() if base is None else np.array(base, dtype=float)
    if q.shape != (len(nao.JOINT_NAMES),):
        raise ValueError(f"base must have shape ({len(nao.JOINT_NAMES)},), got {q.shape}")
    for name, value in angles.items():
        if name not in nao.JOINT_INDEX:
            raise ValueError(f"unknown joint {name!r} (allowed: {', '.join(nao.JOINT_NAMES)})")
        q[nao.JOINT_INDEX[name]] = float(value)
    return q


def default_posture() -> np.ndarray:
    """Head straight, arms down (:data:`ARM_DOWN_POSTURE`), legs straight."""
    q = np.zeros(len(nao.JOINT_NAMES))
    for name, value in ARM_DOWN_POSTURE.items():
        q[nao.JOINT_INDEX[name]] = value
    return q


def with_legs(base: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Copy of ``base`` with the 6 leg angles of each side (``nao.LEG_JOINTS`` order).

    NAO has one hip yaw-pitch motor: the right leg's first angle must equal the left's on the
    real robot; the simulated servo follows ``LHipYawPitch`` (see ``MujocoNao.command``).
    """
    q = np.array(base, dtype=float)
    q[nao.LEG_INDEX["left"]] = left
    q[nao.LEG_INDEX["right"]] = right
    return q


def _bent_legs(bend: float, base: np.ndarray) -> np.ndarray:
    leg = np.array([0.0, 0.0, -bend, 2.0 * bend, -bend, 0.0])
    return with_legs(base, leg, leg)


def com_height_of_bend(bend: float, base: np.ndarray | None = None) -> float:
    """Height of the whole-body CoM above the lower sole, torso upright, for the bend ``a``."""
    q = _bent_legs(bend, default_posture() if base is None else base)
    com_z = kinematics.com_position(q)[2]
    sole_z = min(
        kinematics.leg_fk(side, q[list(nao.LEG_INDEX[side])])[2, 3] for side in nao.SIDES
    )
    return float(com_z - sole_z)


def crouch_bend(com_height: float, base: np.ndarray | None = None, tol: float = 1e-7) -> float:
    """The bend ``a`` [rad] that puts the CoM ``com_height`` [m] above the soles (bisection)."""
    lo, hi = 0.0, 1.0
    h_lo, h_hi = com_height_of_bend(lo, base), com_height_of_bend(hi, base)
    if not (h_hi <= com_height <= h_lo):
        raise ValueError(
            f"com_height = {com_height!r} m is not reachable by bending the legs "
            f"(allowed: {h_hi:.4f} .. {h_lo:.4f} m)"
        )
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if com_height_of_bend(mid, base) > com_height:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@functools.cache
def _crouch_cached(com_height: float) -> tuple[float, ...]:
    bend = crouch_bend(com_height)
    return tuple(_bent_legs(bend, default_posture()))


def crouch_posture(com_height: float = 0.26) -> np.ndarray:
    """Default posture with the legs bent so the CoM is ``com_height`` above the soles."""
    if not isinstance(com_height, (int, float)) or not math.isfinite(com_height):
        raise ValueError(f"com_height must be a finite number, got {com_height!r}")
    return np.array(_crouch_cached(float(com_height)))
