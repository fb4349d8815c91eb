"""Balance damping stabilizer: IMU feedback on the ankle joints (an inner loop under Fig. 10).

The simulated NAO's CoM follows the commanded one through the compliant ankle servos: the body
leans on them like an inverted pendulum on a torsion spring, a ~1.7 Hz mode with damping ~0.2
(docs/design/walking.md, "The paper's loop"; the gyro damping of the default walk:
docs/design/balance.md, "Gyro damping on the support ankle"). Walk engines of real NAOs damp
it with gyro feedback on the
ankles (e.g. B-Human's walk). Here the commanded ankle pitch and roll angles get

    d_pitch = k_gyro_pitch * w_y + k_tilt_pitch * (theta_pitch - theta_pitch_ref)
    d_roll  = k_gyro_roll  * w_x + k_tilt_roll  * (theta_roll - theta_roll_ref)

with ``w`` the gyro's angular velocity in the torso (IMU) frame [rad/s] and ``theta`` the torso
tilt [rad] (:func:`torso_tilt`). A torso leaning forward (positive pitch about the torso's y axis)
raises the ankle pitch target (toes down), which moves the ZMP forward and pushes the body back;
likewise for roll. With a servo of stiffness ``kp`` the gyro term adds a damping torque
``kp * k_gyro`` to the ankle's own (``servo_kv``); the tilt term makes the ankle effectively
stiffer against lean. Both are computed from the torso frame only, so they do not depend on
the walk's heading.

Pure maths: :func:`torso_tilt`, :func:`ankle_offsets`. :class:`BalanceStabilizer` applies the
offsets to a posture (the support leg's ankle, or both in double support).
"""

from __future__ import annotations

import math

import numpy as np

from zmpwalk.nao import description as nao

__all__ = ["torso_tilt", "ankle_offsets", "BalanceStabilizer"]

_ANKLES = {
    side: (nao.JOINT_INDEX[names[4]], nao.JOINT_INDEX[names[5]])
    for side, names in nao.LEG_JOINTS.items()
}  # (AnklePitch, AnkleRoll) per side


def torso_tilt(torso_rot: np.ndarray) -> tuple[float, float]:
    """``(pitch, roll)`` [rad] of the torso w.r.t. the vertical, from its orientation
    ``torso_rot`` (3, 3), torso to world.

    The world's up axis seen in the torso frame is ``g = torso_rot.T @ e_z`` (the last row of
    ``torso_rot``); ``pitch = atan2(-g_x, g_z)`` (positive: leaning forward, rotation about
    the torso's y axis), ``roll = atan2(g_y, g_z)`` (positive: leaning right, about x). Both are
    independent of the torso's yaw.
    """
    gx, gy, gz = float(torso_rot[2, 0]), float(torso_rot[2, 1]), float(torso_rot[2, 2])
    return math.atan2(-gx, gz), math.atan2(gy, gz)


def ankle_offsets(
    gyro: np.ndarray,
    torso_rot: np.ndarray,
    gyro_gains: tuple[float, float],
    tilt_gains: tuple[float, float],
    tilt_ref: tuple[float, float] = (0.0, 0.0),
) -> tuple[float, float]:
    """``(d_pitch, d_roll)`` [rad] to add to the commanded ankle pitch and roll.

    ``gyro`` (3,) angular velocity in the torso frame [rad/s]; ``gyro_gains`` = (pitch, roll)
    [s], ``tilt_gains`` = (pitch, roll) [-], ``tilt_ref`` = commanded (pitch, roll) [rad].
    """
    pitch, roll = torso_tilt(torso_rot)
    d_pitch = gyro_gains[0] * float(gyro[1]) + tilt_gains[0] * (pitch - tilt_ref[0])
    d_roll = gyro_gains[1] * float(gyro[0]) + tilt_gains[1] * (roll - tilt_ref[1])
    return d_pitch, d_roll


def _gain_pair(name: str, value) -> tuple[float, float]:
    try:
        pair = tuple(float(v) for v in value)
    except TypeError:
        raise ValueError(f"{name} must be a (pitch, roll) pair, got {value!r}") from None
    if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
        raise ValueError(f"{name} must be a finite (pitch, roll) pair, got {value!r}")
    return pair


class BalanceStabilizer:
    """Adds :func:`ankle_offsets` to the ankles of a commanded posture.

    Args:
        gyro_gains: (pitch, roll) gyro gains [s] (rad of ankle per rad/s of torso rate).
        tilt_gains: (pitch, roll) tilt gains [-] (rad of ankle per rad of torso tilt error).
        tilt_ref: commanded torso (pitch, roll) [rad] (the walk's constant torso lean).
        support_only: in single support, offset only the support leg's ankle (the swing foot
            keeps its planned orientation for the landing); both ankles in double support.
        limit: largest offset [rad] applied to each of pitch and roll (a gyro spike or a
            toppling torso must not swing the ankles to their stops); > 0.

    All gains zero turns the stabilizer off (:attr:`enabled` False; postures pass unchanged).
    """

    def __init__(
        self,
        gyro_gains=(0.0, 0.0),
        tilt_gains=(0.0, 0.0),
        tilt_ref=(0.0, 0.0),
        support_only: bool = True,
        limit: float = 0.15,
    ):
        if not (isinstance(limit, (int, float)) and math.isfinite(limit) and limit > 0):
            raise ValueError(f"limit must be a finite angle > 0 rad, got {limit!r}")
        self.limit = float(limit)
        self.gyro_gains = _gain_pair("gyro_gains", gyro_gains)
        self.tilt_gains = _gain_pair("tilt_gains", tilt_gains)
        self.tilt_ref = _gain_pair("tilt_ref", tilt_ref)
        self.support_only = bool(support_only)
        self.enabled = any(v != 0.0 for v in self.gyro_gains + self.tilt_gains)
        self.last_offsets = (0.0, 0.0)

    def apply(self, q: np.ndarray, gyro: np.ndarray, torso_rot: np.ndarray, support: str):
        """Add the offsets to posture ``q`` (26,) in place and return it.

        ``support``: ``"left"``/``"right"`` (single support) or ``"mean"`` (double support).
        """
        if not self.enabled:
            return q
        d_pitch, d_roll = ankle_offsets(
            gyro, torso_rot, self.gyro_gains, self.tilt_gains, self.tilt_ref
        )
        d_pitch = min(max(d_pitch, -self.limit), self.limit)
        d_roll = min(max(d_roll, -self.limit), self.limit)
        self.last_offsets = (d_pitch, d_roll)
        if self.support_only and support in _ANKLES:
            sides = (support,)
        elif support in _ANKLES or support == "mean":
            sides = ("left", "right")
        else:
            raise ValueError(f"support must be 'left', 'right' or 'mean', got {support!r}")
        for side in sides:
            i_pitch, i_roll = _ANKLES[side]
            q[i_pitch] += d_pitch
            q[i_roll] += d_roll
        return q
