"""Design maths of the balance layer: pure, stateless functions (equations B1-B5 of
docs/design/balance.md).

Notation: per horizontal axis the CoM state is ``x = [c, c_dot, c_ddot]`` (the paper's eq. 1),
the cart-table ZMP ``p = c - (h/g) c_ddot`` (eq. 3), ``omega = sqrt(g/h)``.

Divergent component (capture point). With the linear inverted pendulum of the cart-table
(``c_ddot = omega^2 (c - p)``, eq. 3 solved for the acceleration) the capture point

    xi = c + c_dot / omega                                                     (B1)

obeys ``xi_dot = omega (xi - p)``: a first-order unstable system driven by the ZMP. The error
``e = xi_real - xi_plan`` therefore obeys ``e_dot = omega (e - dp)`` for a ZMP deviation ``dp``
from the plan. The real ZMP follows a commanded one through a lag (servo compliance and
filtering; Kajita et al. 2010 model it as first order), ``T dp_dot = dp_cmd - dp``, with ``T``
the identified plant's mean lag per axis (``[plant]``, ``PlantConfig.lag_s``, eq. P2: the first
order lag with the same low-frequency phase). With the feedback ``dp_cmd = k e`` the error
dynamics are

    [e_dot ]   [ omega   -omega ] [e ]
    [dp_dot] = [ k/T     -1/T   ] [dp]                                          (B2)

with characteristic polynomial ``s^2 + (1/T - omega) s + omega (k - 1) / T``. It is stable for
``k > 1`` and ``T < 1/omega``; the damping ratio ``zeta`` of both poles is set by
``k = 1 + T omega_n^2 / omega`` with ``omega_n = (1/T - omega) / (2 zeta)`` (B3,
:func:`dcm_gain`).

Realising a ZMP on compliant position servos. A position servo of stiffness ``kp`` holding a
joint against a torque ``tau`` deflects by ``tau / kp``. A leg carrying the ground force ``f``
(torso frame) at the point ``r`` (its centre of pressure) feels the joint torques
``tau = J_r(q)^T f`` (B4, :func:`leg_torques`; ``J_r`` the Jacobian of the point ``r``, fixed in
the foot, w.r.t. the leg's joints in the torso frame). Commanding ``q_des - tau / kp`` (B5)
makes the servos supply exactly that load at the desired posture: the joints do not deflect
when the ZMP is where it was planned, and they push the ZMP towards ``r`` when it is not. The
same relation therefore serves as the feedforward of the planned load (joint deflection
compensation) and as the actuator of the feedback ZMP (foot CoP control): the offsets of all
five pitch/roll joints of the leg carry the moment, so a CoP shift does not bend the knee or hip.
"""

from __future__ import annotations

import math

import numpy as np

from zmpwalk.nao import kinematics, rotations

__all__ = [
    "capture_point",
    "dcm_gain",

    "cart_table_zmp",
    "double_support_split",
    "clip_to_sole",
    "leg_torques",
]


def capture_point(x: np.ndarray, omega: float) -> np.ndarray:
    """Capture point ``xi = c + c_dot / omega`` (B1) of CoM states ``x`` (..., 3)."""
    x = np.asarray(x, dtype=float)
    return x[..., 0] + x[..., 1] / omega


def cart_table_zmp(x: np.ndarray, com_height: float, gravity: float) -> np.ndarray:
    """ZMP ``c - (h/g) c_ddot`` of CoM states ``x`` (..., 3) (paper eq. 3)."""
    x = np.asarray(x, dtype=float)
    return x[..., 0] - com_height / gravity * x[..., 2]


def dcm_gain(omega: float, lag: float, damping: float) -> float:
    """Capture-point feedback gain ``k`` placing both poles of (B2) at damping ``damping`` (B3).

    ``omega`` [rad/s] of the pendulum, ``lag`` [s] the first-order ZMP lag ``T``. For ``lag``
    zero the lag-free law ``e_dot = omega (1 - k) e`` is used and ``k`` puts its pole at
    ``-omega / damping`` (so a smaller damping stands for a faster, harder loop as with a lag).
    """
    if not (omega > 0 and math.isfinite(omega)):
        raise ValueError(f"omega must be > 0, got {omega!r}")
    if not (lag >= 0 and math.isfinite(lag)):
        raise ValueError(f"lag must be >= 0 s, got {lag!r}")
    if not (damping > 0 and math.isfinite(damping)):
        raise ValueError(f"damping must be > 0, got {damping!r}")
    if lag == 0.0:
        return 1.0 + 1.0 / damping
    if lag * omega >= 1.0:
        raise ValueError(
            f"a ZMP lag of {lag} s is too long for omega = {omega:.3g} rad/s (needs lag < "
            "1/omega): no proportional capture-point feedback stabilises it"
        )
    omega_n = (1.0 / lag - omega) / (2.0 * damping)
    return 1.0 + lag * omega_n**2 / omega


def double_support_split(p: np.ndarray, left: np.ndarray, right: np.ndarray):
    """Share a ZMP ``p`` (2,) between two feet whose sole centres are ``left``/``right`` (2,).

    Returns ``(w_left, cop_left, cop_right)``: the left foot's load fraction from the projection
    of ``p`` on the segment between the sole centres (clipped to [0, 1]) and each foot's centre
    of pressure, the sole centre moved by the part of ``p`` off that segment, so that
    ``w cop_left + (1 - w) cop_right = p`` whenever ``p`` projects inside the segment.
    """
    p, left, right = (np.asarray(v, dtype=float) for v in (p, left, right))
    d = left - right
    dd = float(d @ d)
    s = 0.5 if dd < 1e-12 else float(np.clip((p - right) @ d / dd, 0.0, 1.0))
    off = p - (right + s * d)
    return s, left + off, right + off


def clip_to_sole(p: np.ndarray, sole: np.ndarray, half_length: float, half_width: float):
    """The point of a sole rectangle (pose ``sole`` 4x4, world; half sizes [m]) nearest ``p``."""
    rot = sole[:2, :2]
    local = rot.T @ (np.asarray(p, dtype=float) - sole[:2, 3])
    local = np.array(
        [np.clip(local[0], -half_length, half_length), np.clip(local[1], -half_width, half_width)]
    )
    return sole[:2, 3] + rot @ local


_INV_SQRT2 = 1.0 / math.sqrt(2.0)


def _moment(axis, origin, r, f) -> float:
    """``axis . ((r - origin) x f)``: the moment of a force ``f`` at ``r`` about an axis."""
    dx, dy, dz = r[0] - origin[0], r[1] - origin[1], r[2] - origin[2]
    return (axis[0] * (dy * f[2] - dz * f[1]) + axis[1] * (dz * f[0] - dx * f[2])
            + axis[2] * (dx * f[1] - dy * f[0]))  # fmt: skip


def leg_torques(
    side: str, q_leg: np.ndarray, point_in_torso: np.ndarray, force_in_torso: np.ndarray
) -> np.ndarray:
    """Joint torques ``J_r^T f`` (B4) [N m] of a leg (6 angles, ``LEG_JOINTS`` order).

    ``point_in_torso`` (3,): where the ground force ``force_in_torso`` (3,) [N] acts, both in the
    torso frame. Joint ``j`` (axis ``a_j`` through ``p_j``) gets ``a_j . ((r - p_j) x f)``, the
    moment of the force about its axis (positive: the direction the force turns the joint). The
    axes and joint positions are the leg's forward kinematics (the chain of
    :func:`~zmpwalk.nao.kinematics.leg_fk`): the hip yaw-pitch axis ``(0, 1, -s) / sqrt(2)``
    (``s`` = 1 left, -1 right), the hip roll axis after it, the thigh's pitch axis for the hip
    pitch, knee and ankle pitch, the foot's x axis for the ankle roll; the three hip joints at
    the hip, the others at the knee and the ankle. In plain floats (a 3x3 chain of ~60 numpy calls
    costs ~0.4 ms here; this is a tenth).
    """
    kinematics.check_side(side)
    q0, q1, q2, q3, q4, q5 = (float(v) for v in np.asarray(q_leg, dtype=float).reshape(6))
    r = tuple(float(v) for v in np.asarray(point_in_torso, dtype=float).reshape(3))
    f = tuple(float(v) for v in np.asarray(force_in_torso, dtype=float).reshape(3))
    sign = 1.0 if side == "left" else -1.0
    uy, uz = _INV_SQRT2, -sign * _INV_SQRT2  # the hip yaw-pitch axis (Rodrigues' rotation)
    c, sn = math.cos(q0), math.sin(q0)
    k = 1.0 - c
    hyp = (c, -sn * uz, sn * uy, sn * uz, c + k * uy * uy, k * uy * uz,
           -sn * uy, k * uy * uz, c + k * uz * uz)  # fmt: skip
    thigh = rotations.mul_ry(rotations.mul_rx(hyp, q1), q2)
    foot = rotations.mul_rx(rotations.mul_ry(thigh, q3 + q4), q5)
    hip = (0.0, sign * kinematics.HIP_OFFSET_Y, -kinematics.HIP_OFFSET_Z)
    length = kinematics.THIGH_LENGTH
    knee = (hip[0] - length * thigh[2], hip[1] - length * thigh[5], hip[2] - length * thigh[8])
    kx = -kinematics.TIBIA_LENGTH * math.sin(q3)  # knee -> ankle in the thigh frame: (kx, 0, kz)
    kz = -length - kinematics.TIBIA_LENGTH * math.cos(q3)
    ankle = (hip[0] + thigh[0] * kx + thigh[2] * kz, hip[1] + thigh[3] * kx + thigh[5] * kz,
             hip[2] + thigh[6] * kx + thigh[8] * kz)  # fmt: skip
    pitch = (thigh[1], thigh[4], thigh[7])
    return np.array([
        _moment((0.0, uy, uz), hip, r, f),
        _moment((hyp[0], hyp[3], hyp[6]), hip, r, f),
        _moment(pitch, hip, r, f),
        _moment(pitch, knee, r, f),
        _moment(pitch, ankle, r, f),
        _moment((foot[0], foot[3], foot[6]), ankle, r, f),
    ])  # fmt: skip
