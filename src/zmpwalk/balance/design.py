"""Design maths of the balance layer: pure, stateless functions (docs/walking.md, "Balance layer").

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

from zmpwalk.nao import kinematics

__all__ = [
    "capture_point",
    "dcm_gain",
    "error_poles",
    "cart_table_zmp",
    "double_support_split",
    "clip_to_sole",
    "leg_torques",
    "capture_step_offset",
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


def error_poles(omega: float, lag: float, gain: float) -> np.ndarray:
    """Eigenvalues of (B2) [1/s] for the capture-point gain ``gain`` (for checks and docs)."""
    if lag == 0.0:
        return np.array([omega * (1.0 - gain)])
    a = np.array([[omega, -omega], [gain / lag, -1.0 / lag]])
    return np.linalg.eigvals(a)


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


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def leg_torques(
    side: str, q_leg: np.ndarray, point_in_torso: np.ndarray, force_in_torso: np.ndarray
) -> np.ndarray:
    """Joint torques ``J_r^T f`` (B4) [N m] of a leg (6 angles, ``LEG_JOINTS`` order).

    ``point_in_torso`` (3,): where the ground force ``force_in_torso`` (3,) [N] acts, both in the
    torso frame. Joint ``j`` (axis ``a_j`` through ``p_j``) gets ``a_j . ((r - p_j) x f)``, the
    moment of the force about its axis (positive: the direction the force turns the joint). The
    axes and joint positions come from one forward kinematics call (the ankle frame) and the
    chain's geometry walked back to the hip; the hip yaw-pitch, whose axis is not in that chain,
    by a central difference of the leg's kinematics.
    """
    q = np.asarray(q_leg, dtype=float)
    r = np.asarray(point_in_torso, dtype=float)
    f = np.asarray(force_in_torso, dtype=float)
    t_ankle = kinematics.leg_fk(side, q, kinematics.ANKLE)
    r_foot, ankle = t_ankle[:3, :3], t_ankle[:3, 3]
    r_shank = r_foot @ _rx(-q[5]) @ _ry(-q[4])  # thigh frame rotated by the knee
    knee = ankle + kinematics.TIBIA_LENGTH * r_shank[:, 2]
    r_thigh = r_shank @ _ry(-q[3])
    hip = knee + kinematics.THIGH_LENGTH * r_thigh[:, 2]
    pitch_axis = r_thigh[:, 1]
    axes = np.array(
        [(r_thigh @ _ry(-q[2]))[:, 0], pitch_axis, pitch_axis, pitch_axis, r_foot[:, 0]]
    )  # hip roll, hip pitch, knee, ankle pitch, ankle roll
    d = r - np.array([hip, hip, knee, ankle, ankle])
    moment = np.column_stack(
        (d[:, 1] * f[2] - d[:, 2] * f[1], d[:, 2] * f[0] - d[:, 0] * f[2],
         d[:, 0] * f[1] - d[:, 1] * f[0])
    )  # (r - p_j) x f, each row  # fmt: skip
    out = np.zeros(6)
    out[1:] = np.einsum("ij,ij->i", axes, moment)
    eps = 1e-6  # hip yaw-pitch: the work of f over a small rotation of the whole leg
    local = r_foot.T @ (r - ankle)
    dq = np.zeros(6)
    dq[0] = eps
    tp = kinematics.leg_fk(side, q + dq, kinematics.ANKLE)
    tm = kinematics.leg_fk(side, q - dq, kinematics.ANKLE)
    vel = (tp[:3, :3] @ local + tp[:3, 3] - tm[:3, :3] @ local - tm[:3, 3]) / (2.0 * eps)
    out[0] = float(vel @ f)
    return out


def capture_step_offset(
    xi_error: np.ndarray, omega: float, time_left: float, ankle_margin: np.ndarray
) -> np.ndarray:
    """Footstep offset (2,) [m] that lands on the capture point's deviation from the plan.

    ``xi_error`` (2,): capture point minus its planned value now; it grows as
    ``e^(omega t)`` while the ZMP stays on the plan (B1), so at touchdown ``time_left`` [s]
    from now it is ``xi_error e^(omega time_left)``. The part the ankles can still absorb,
    ``ankle_margin`` (2,) [m] per axis (the CoP travel left in the sole), is not stepped for.
    """
    grown = np.asarray(xi_error, dtype=float) * math.exp(omega * max(time_left, 0.0))
    margin = np.asarray(ankle_margin, dtype=float)
    return np.sign(grown) * np.maximum(np.abs(grown) - margin, 0.0)
