"""Safety of the real NAO: joint limits, rate limit, blends, sitting posture, fall and start checks.

Everything works in LoLA's 25-joint order (:data:`zmpwalk.lola.protocol.LOLA_JOINTS`) on what
goes out on the wire, so no path (walk, stand-up, sit-down, watchdog resend) can send a target
outside the limits.

- Joint limits: the tighter of B-Human's NAO v6 ``jointLimits.cfg``
  (docs/reference/lola-protocol.md) and the project's NAO model (``nao.JOINT_LIMITS``), shrunk
  by :data:`LIMIT_MARGIN`.
- Rate limit: a target moves at most ``min(max_joint_speed, the joint's no-load speed) * dt`` per
  frame from the previous one (no-load speeds: ``nao.VELOCITY_LIMITS``, 4.2-8.3 rad/s).
- Blends: cosine from a start to a goal posture (Nao Devils' stand-up); stiffness ramps linearly.
- The sitting posture (:data:`SIT_POSTURE`): deep crouch within the limits, arms as they are; the
  robot sits down onto it at ``lola.sit_stiffness``, then goes limp (stiffness 0, positions set to
  the measured angles, as B-Human's limp joints).
"""

from __future__ import annotations

import math

import numpy as np

from zmpwalk.lola.protocol import LOLA_JOINTS, N_LOLA, LolaSensors
from zmpwalk.nao import description as nao

__all__ = [
    "LolaSafetyError",
    "LIMITS",
    "LEG_MASK",
    "ARM_HEAD_MASK",
    "SIT_POSTURE",
    "clip_targets",
    "max_steps",
    "cosine_blend",
    "preflight",
    "FallMonitor",
]

LIMIT_MARGIN = math.radians(0.5)

_DEG = {  # B-Human jointLimits.cfg (NAO v6), degrees; right rolls mirror the left
    "HeadYaw": (-119.5, 119.5), "HeadPitch": (-38.5, 29.5),
    "LShoulderPitch": (-119.5, 119.5), "RShoulderPitch": (-119.5, 119.5),
    "LShoulderRoll": (-18.0, 76.0), "RShoulderRoll": (-76.0, 18.0),
    "LElbowYaw": (-119.5, 119.5), "RElbowYaw": (-119.5, 119.5),
    "LElbowRoll": (-88.5, -2.0), "RElbowRoll": (2.0, 88.5),
    "LWristYaw": (-104.5, 104.5), "RWristYaw": (-104.5, 104.5),
    "LHipYawPitch": (-65.62, 42.44),
    "LHipRoll": (-21.74, 45.29), "RHipRoll": (-45.29, 21.74),
    "LHipPitch": (-88.0, 27.73), "RHipPitch": (-88.0, 27.73),
    "LKneePitch": (-5.29, 121.04), "RKneePitch": (-5.90, 121.47),
    "LAnklePitch": (-68.15, 52.86), "RAnklePitch": (-67.97, 53.40),
    "LAnkleRoll": (-22.79, 44.06), "RAnkleRoll": (-44.06, 22.80),
}  # fmt: skip


class LolaSafetyError(ValueError):
    """The robot is not in a state to start (battery, temperature) or a safety stop happened."""


def _limits() -> np.ndarray:
    out = np.zeros((N_LOLA, 2))
    for i, name in enumerate(LOLA_JOINTS):
        lo, hi = nao.JOINT_LIMITS[name]
        if name in _DEG:
            lo = max(lo, math.radians(_DEG[name][0]))
            hi = min(hi, math.radians(_DEG[name][1]))
            lo, hi = lo + LIMIT_MARGIN, hi - LIMIT_MARGIN
        out[i] = lo, hi  # hands: 0..1 (opening), no margin
    out.setflags(write=False)
    return out


LIMITS = _limits()
"""(25, 2) lower and upper target limit per LoLA joint [rad] (hands: 0-1)."""

_LEG_NAMES = {n for side in nao.SIDES for n in nao.LEG_JOINTS[side]}
LEG_MASK = np.array([n in _LEG_NAMES for n in LOLA_JOINTS])
ARM_HEAD_MASK = ~LEG_MASK


def _sit_posture() -> np.ndarray:
    q = np.zeros(N_LOLA)
    seat = {"HipPitch": -0.85, "KneePitch": 2.05, "AnklePitch": -1.15}
    for i, name in enumerate(LOLA_JOINTS):
        if name[1:] in seat:
            q[i] = seat[name[1:]]
    q = np.clip(q, LIMITS[:, 0], LIMITS[:, 1])
    q.setflags(write=False)
    return q


SIT_POSTURE = _sit_posture()
"""(25,) legs of the sitting posture (hips -0.85, knees 2.05, ankles -1.15 rad: a deep crouch
that lowers the torso onto the ground; ASSUMED, not a team's published posture). Arms and head:
:func:`cosine_blend` keeps them where they were (``ARM_HEAD_MASK``)."""


def max_steps(max_speed: float, dt: float) -> np.ndarray:
    """(25,) largest target change per frame [rad]: ``min(max_speed, the joint's no-load speed
    in the NAO description) * dt``."""
    speed = np.array([min(max_speed, nao.VELOCITY_LIMITS[n]) for n in LOLA_JOINTS])
    return speed * dt


def clip_targets(target: np.ndarray, previous: np.ndarray | None, max_step) -> np.ndarray:
    """``target`` (25,) clipped to :data:`LIMITS`, then to ``previous +- max_step`` (the rate
    limit, a number or (25,); none when ``previous`` is None). Non-finite targets raise
    ``ValueError``."""
    t = np.asarray(target, dtype=float)
    if t.shape != (N_LOLA,):
        raise ValueError(f"targets must have {N_LOLA} LoLA joints, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        bad = [LOLA_JOINTS[i] for i in np.flatnonzero(~np.isfinite(t))]
        raise ValueError(f"joint targets must be finite (bad: {', '.join(bad)})")
    out = np.clip(t, LIMITS[:, 0], LIMITS[:, 1])
    if previous is not None:
        out = np.clip(out, previous - max_step, previous + max_step)
        out = np.clip(out, LIMITS[:, 0], LIMITS[:, 1])
    return out


def cosine_blend(start: np.ndarray, goal: np.ndarray, s: float) -> np.ndarray:
    """``start + (goal - start) (1 - cos(pi s)) / 2`` for ``s`` in [0, 1] (clamped)."""
    s = min(1.0, max(0.0, float(s)))
    w = 0.5 * (1.0 - math.cos(math.pi * s))
    return np.asarray(start, dtype=float) + w * (np.asarray(goal) - np.asarray(start))


def preflight(raw: LolaSensors, min_battery: float, max_leg_status: int) -> None:
    """Refuse to start (:class:`LolaSafetyError`, with what to do) on a low battery or a leg
    joint hotter than ``max_leg_status`` (LoLA's Status: 0 normal .. 3 critically hot)."""
    charge = float(raw.battery[0])
    if not math.isfinite(charge) or charge < min_battery:
        raise LolaSafetyError(
            f"battery at {charge * 100:.0f} % (minimum lola.min_battery = {min_battery * 100:.0f}"
            " %): charge the robot before walking"
        )
    hot = [
        f"{LOLA_JOINTS[i]} (status {int(raw.status[i])}, {raw.temperature[i]:.0f} C)"
        for i in np.flatnonzero(LEG_MASK)
        if int(raw.status[i]) > max_leg_status
    ]
    if hot:
        raise LolaSafetyError(
            f"leg joints too hot to walk: {', '.join(hot)} (lola.max_leg_status = "
            f"{max_leg_status}); let the robot cool down, limp, before starting"
        )


class FallMonitor:
    """A fall: LoLA's torso tilt above ``tilt`` [rad], or both feet together below
    ``min_load`` [N] for ``lost_s`` [s] (falling, lying, or lifted off the ground)."""

    def __init__(self, tilt: float, min_load: float, lost_s: float, dt: float):
        self.tilt, self.min_load, self.dt = float(tilt), float(min_load), float(dt)
        self._lost_frames = max(1, int(round(lost_s / dt)))
        self._unloaded = 0
        self.reason: str | None = None

    def update(self, roll: float, pitch: float, total_load: float) -> bool:
        """Feed one frame; True (latched) once fallen, with :attr:`reason`."""
        if self.reason is not None:
            return True
        tilt = math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))
        self._unloaded = self._unloaded + 1 if total_load < self.min_load else 0
        if tilt > self.tilt:
            self.reason = f"torso tilt {tilt:.2f} rad > lola.fall_tilt {self.tilt:.2f}"
        elif self._unloaded >= self._lost_frames:
            self.reason = (
                f"feet carry {total_load:.1f} N < lola.min_total_load {self.min_load:.1f} N "
                f"for {self._unloaded * self.dt:.2f} s"
            )
        return self.reason is not None
