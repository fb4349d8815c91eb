"""Joint postures of the NAO: the default (arms down) posture and the crouched walking stance.

A posture is a ``(26,)`` array in :data:`zmpwalk.robot.nao.JOINT_NAMES` order.

Default posture (:func:`default_posture`): head straight; arms hanging down along the body
(``ShoulderPitch`` = pi/2 turns the forward-pointing zero-posture arm down), abducted by
``ShoulderRoll`` = +-0.15 rad so the hands stay ~3 cm clear of the hips, elbows at their
straightest limit (``ElbowRoll`` = -+0.0349 rad), wrists and hands 0; legs straight.

Crouch (:func:`crouch_posture`): torso upright, feet flat, the legs bent by equal amounts
``HipPitch = -a, KneePitch = 2a, AnklePitch = -a``, ``a`` found by bisection on the MuJoCo model so
that the whole-body CoM is ``com_height`` above the soles. Independent of the analytic IK in
``zmpwalk.robot.kinematics``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping

import numpy as np

from zmpwalk.robot import nao

__all__ = [
    "ARM_DOWN_POSTURE",
    "default_posture",
    "posture_from_mapping",
    "with_legs",
    "crouch_posture",
    "crouch_bend",
    "com_height_of_bend",
    "JOINT_INDEX",
    "LEG_INDEX",
]

JOINT_INDEX: dict[str, int] = {n: i for i, n in enumerate(nao.JOINT_NAMES)}
LEG_INDEX: dict[str, np.ndarray] = {
    side: np.array([JOINT_INDEX[n] for n in names]) for side, names in nao.LEG_JOINTS.items()
}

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
        if name not in JOINT_INDEX:
            raise ValueError(f"unknown joint {name!r} (allowed: {', '.join(nao.JOINT_NAMES)})")
        q[JOINT_INDEX[name]] = float(value)
    return q


def default_posture() -> np.ndarray:
    """Head straight, arms down (:data:`ARM_DOWN_POSTURE`), legs straight."""
    q = np.zeros(len(nao.JOINT_NAMES))
    for name, value in ARM_DOWN_POSTURE.items():
        q[JOINT_INDEX[name]] = value
    return q


def with_legs(base: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Copy of ``base`` with the 6 leg angles of each side (``nao.LEG_JOINTS`` order).

    NAO has one hip yaw-pitch motor: the right leg's first angle must equal the left's on the
    real robot; the simulated servo follows ``LHipYawPitch`` (see ``MujocoNao.command``).
    """
    q = np.array(base, dtype=float)
    q[LEG_INDEX["left"]] = left
    q[LEG_INDEX["right"]] = right
    return q


def _bent_legs(bend: float, base: np.ndarray) -> np.ndarray:
    leg = np.array([0.0, 0.0, -bend, 2.0 * bend, -bend, 0.0])
    return with_legs(base, leg, leg)


@functools.cache
def _kinematic_model() -> tuple:
    """(MjModel, qpos addresses, torso id, sole site ids); ``mujoco`` imported here only, so
    the rest of this module (and the controllers) run without it."""
    from zmpwalk.robot import mjcf

    model = mjcf.load_model()
    qadr = tuple(int(model.jnt_qposadr[model.joint(n).id]) for n in nao.JOINT_NAMES)
    torso = model.body("torso").id
    soles = (model.site(mjcf.SOLE_SITES["left"]).id, model.site(mjcf.SOLE_SITES["right"]).id)
    return model, qadr, torso, soles


def com_height_of_bend(bend: float, base: np.ndarray | None = None) -> float:
    """Height of the whole-body CoM above the lower sole, torso upright, for the bend ``a``."""
    import mujoco

    model, qadr, torso, soles = _kinematic_model()
    data = mujoco.MjData(model)
    q = _bent_legs(bend, default_posture() if base is None else base)
    data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    data.qpos[list(qadr)] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    sole_z = min(data.site_xpos[soles[0]][2], data.site_xpos[soles[1]][2])
    return float(data.subtree_com[torso][2] - sole_z)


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
