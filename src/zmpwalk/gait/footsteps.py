"""Footsteps: planar sole poses, NAO stepping limits, command clipping, step correction.

A :class:`Footstep` is the planar pose ``(x, y, theta)`` of a SOLE CENTRE on the ground (world
frame, x forward, y left, yaw ``theta`` about z, radians, not wrapped so that it stays continuous
along a turning walk) together with the foot it belongs to.

Stepping rule (a walk frame between the feet). Each step moves an imaginary walk frame ``M``
placed half a feet separation from the support foot towards the swing foot by
``(dx, dy, dtheta)`` expressed in ``M``; the swing foot lands half a separation beyond the moved
frame. With a step period ``T``:
``dx = vx T`` on every step; ``dy = 2 vy T`` and ``dtheta = 2 wz T`` only on steps of the foot on
the side the robot moves or turns towards (the other foot then closes to the nominal stance), so
the average velocity over two steps is exactly the command and the closing foot never swings
into the other one. The landing pose is then clipped to the reachable region around the support
foot (:func:`clip_to_reachable`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from zmpwalk.gait.config import GaitConfig
from zmpwalk.geometry import sole_corners, wrap_angle

__all__ = [
    "SIDES",
    "Footstep",
    "CommandClip",
    "command_limits",
    "clip_command",
    "soles_overlap",
    "clip_to_reachable",
    "next_footstep",
    "correct_step",
    "other_side",
]

SIDES = ("left", "right")


def other_side(side: str) -> str:
    """The other foot's name."""
    if side == "left":
        return "right"
    if side == "right":
        return "left"
    raise ValueError(f"side must be 'left' or 'right', got {side!r}")


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


@dataclasses.dataclass(frozen=True, slots=True)
class Footstep:
    """Planar pose of a sole centre: position ``(x, y)`` [m], yaw ``theta`` [rad], foot ``side``."""

    x: float
    y: float
    theta: float
    side: str

    def __post_init__(self) -> None:
        if self.side not in SIDES:
            raise ValueError(f"Footstep.side must be 'left' or 'right', got {self.side!r}")
        for name in ("x", "y", "theta"):
            value = getattr(self, name)
            object.__setattr__(self, name, _finite(f"Footstep.{name}", value))

    @classmethod
    def trusted(cls, x: float, y: float, theta: float, side: str) -> Footstep:
        """A footstep of values the caller already checked (finite floats, side "left" or
        "right"): the constructor without its checks, for the planners' inner loops."""
        obj = object.__new__(cls)
        object.__setattr__(obj, "x", x)
        object.__setattr__(obj, "y", y)
        object.__setattr__(obj, "theta", theta)
        object.__setattr__(obj, "side", side)
        return obj

    @property
    def sign(self) -> int:
        """+1 for the left foot, -1 for the right foot (the side it lies on)."""
        return 1 if self.side == "left" else -1

    @property
    def position(self) -> np.ndarray:
        """``(x, y)`` as an array."""
        return np.array([self.x, self.y])

    def rotation(self) -> np.ndarray:
        """3x3 rotation matrix ``Rz(theta)``."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def matrix(self, z: float = 0.0) -> np.ndarray:
        """4x4 homogeneous pose of the sole centre at height ``z``."""
        out = np.eye(4)
        out[:3, :3] = self.rotation()
        out[:3, 3] = (self.x, self.y, z)
        return out

    def compose(self, dx: float, dy: float, dtheta: float, side: str | None = None) -> Footstep:
        """The pose ``self (+) (dx, dy, dtheta)``: a displacement expressed in this foot's frame."""
        x, y, th = _compose((self.x, self.y, self.theta), (dx, dy, dtheta))
        return Footstep(x, y, th, self.side if side is None else side)

    def relative(self, other: Footstep) -> tuple[float, float, float]:
        """Pose of ``other`` in this foot's frame: ``(dx, dy, dtheta)``, dtheta wrapped."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        ex, ey = other.x - self.x, other.y - self.y
        return (c * ex + s * ey, -s * ex + c * ey, wrap_angle(other.theta - self.theta))

    def corners(self, length: float, width: float, margin: float = 0.0) -> np.ndarray:
        """(4, 2) corners of this sole grown by ``margin`` per side, counter-clockwise."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return sole_corners((self.x, self.y), ((c, -s), (s, c)), length, width, margin)

    def point(self, local_x: float, local_y: float) -> tuple[float, float]:
        """World coordinates of a point given in this foot's frame."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return (self.x + c * local_x - s * local_y, self.y + s * local_x + c * local_y)


def _compose(pose: Sequence[float], delta: Sequence[float]) -> tuple[float, float, float]:
    x, y, th = pose
    dx, dy, dth = delta
    c, s = math.cos(th), math.sin(th)
    return (x + c * dx - s * dy, y + s * dx + c * dy, th + dth)


def soles_overlap(a: Footstep, b: Footstep, length: float, width: float, gap: float = 0.0) -> bool:
    """Whether the sole rectangles of ``a`` and ``b`` come closer than ``gap`` (separating axes).

    ``b``'s rectangle is grown by ``gap`` on every side; the grown box contains every point within
    ``gap`` of the sole, so ``False`` guarantees a clearance of at least ``gap``. Touching counts
    as overlapping.
    """
    hl, hw = length / 2.0, width / 2.0
    ca, sa = math.cos(a.theta), math.sin(a.theta)
    cb, sb = math.cos(b.theta), math.sin(b.theta)
    axes_a = ((ca, sa), (-sa, ca))
    axes_b = ((cb, sb), (-sb, cb))
    dx, dy = b.x - a.x, b.y - a.y
    for ux, uy in axes_a + axes_b:
        ra = hl * abs(axes_a[0][0] * ux + axes_a[0][1] * uy) + hw * abs(
            axes_a[1][0] * ux + axes_a[1][1] * uy
        )
        rb = (hl + gap) * abs(axes_b[0][0] * ux + axes_b[0][1] * uy) + (hw + gap) * abs(
            axes_b[1][0] * ux + axes_b[1][1] * uy
        )
        if abs(dx * ux + dy * uy) > ra + rb:
            return False
    return True


# --------------------------------------------------------------------------------------------
# command limits
# --------------------------------------------------------------------------------------------


def command_limits(cfg: GaitConfig) -> dict[str, float]:
    """Largest walk command the stepping rule can follow within the step limits.

    With step period ``T``: ``vx in [-max_step_x_backward / T, max_step_x / T]``,
    ``|vy| <= (max_feet_separation - feet_separation) / (2 T)``,
    ``|wz| <= min(max_step_theta / (2 T), max_turn_rate)`` (the rate the walk survives), each
    also capped by the envelope (``max_speed_x``, ``max_speed_x_backward``, ``max_speed_y``,
    ``max_turn``: what the simulated NAO was measured to walk, docs/design/walking.md).
    """
    period = cfg.step_period_s
    return {
        "vx_max": min(cfg.max_step_x / period, cfg.max_speed_x),
        "vx_min": -min(cfg.max_step_x_backward / period, cfg.max_speed_x_backward),
        "vy_max": min(
            (cfg.max_feet_separation - cfg.feet_separation) / (2.0 * period), cfg.max_speed_y
        ),
        "wz_max": min(cfg.max_step_theta / (2.0 * period), cfg.max_turn_rate, cfg.max_turn),
    }


@dataclasses.dataclass(frozen=True)
class CommandClip:
    """A walk command as requested and as applied after clipping to the limits."""

    requested: tuple[float, float, float]
    applied: tuple[float, float, float]
    clipped_axes: tuple[str, ...]

    @property
    def clipped(self) -> bool:
        """True if any axis was reduced."""
        return bool(self.clipped_axes)

    def message(self) -> str:
        """Human-readable report of the clipping (empty if nothing was clipped)."""
        if not self.clipped:
            return ""
        parts = []
        names = ("vx", "vy", "wz")
        for i, n in enumerate(names):
            if n in self.clipped_axes or "budget" in self.clipped_axes:
                parts.append(f"{n} {self.requested[i]:.4g} -> {self.applied[i]:.4g}")
        if "budget" in self.clipped_axes:
            parts.append("(the three axes share one envelope budget)")
        return "walk command clipped to the step limits: " + ", ".join(parts)


def clip_command(vx: float, vy: float, wz: float, cfg: GaitConfig) -> CommandClip:
    """Clip a walk command ``(vx, vy, wz)`` [m/s, m/s, rad/s] to :func:`command_limits`.

    Raises ``ValueError`` for a non-finite component.
    """
    requested = (_finite("vx", vx), _finite("vy", vy), _finite("wz", wz))
    lim = command_limits(cfg)
    applied = (
        min(max(requested[0], lim["vx_min"]), lim["vx_max"]),
        min(max(requested[1], -lim["vy_max"]), lim["vy_max"]),
        min(max(requested[2], -lim["wz_max"]), lim["wz_max"]),
    )
    # a request within rounding of a limit (0.15 vs 0.1499999) is not reported as clipped
    axes = tuple(
        n
        for n, r, a in zip(("vx", "vy", "wz"), requested, applied, strict=True)
        if abs(r - a) > 1e-9
    )
    return CommandClip(requested, applied, axes)


# --------------------------------------------------------------------------------------------
# reachability
# --------------------------------------------------------------------------------------------


def clip_to_reachable(
    support: Footstep, target: Footstep, cfg: GaitConfig
) -> tuple[Footstep, tuple[str, ...]]:
    """Clip a swing-foot target to the region NAO can reach from ``support``.

    In the support foot's frame the target must satisfy
    ``-max_step_x_backward <= dx <= max_step_x``,
    ``min_feet_separation <= sign * dy <= max_feet_separation`` (it stays on its own side) and
    ``|dtheta| <= max_step_theta``; then, if the two soles come closer than ``sole_gap``, the
    target moves outward (larger separation, found by bisection) and, if that is not enough, turns
    back toward the support's yaw. Returns the clipped footstep and the names of the limits that
    acted (``"x"``, ``"y"``, ``"theta"``, ``"collision"``).
    """
    if target.side == support.side:
        raise ValueError(f"target and support must be different feet, both are {target.side!r}")
    sign = target.sign
    dx, dy, dth = support.relative(target)
    lateral = sign * dy
    reasons = []
    cx = min(max(dx, -cfg.max_step_x_backward), cfg.max_step_x)
    if cx != dx:
        reasons.append("x")
    cl = min(max(lateral, cfg.min_feet_separation), cfg.max_feet_separation)
    if cl != lateral:
        reasons.append("y")
    cth = min(max(dth, -cfg.max_step_theta), cfg.max_step_theta)
    if cth != dth:
        reasons.append("theta")

    def make(lat: float, th: float) -> Footstep:
        x, y, yaw = _compose((support.x, support.y, support.theta), (cx, sign * lat, th))
        return Footstep.trusted(x, y, yaw, target.side)

    def collides(lat: float, th: float) -> bool:
        return soles_overlap(support, make(lat, th), cfg.sole_length, cfg.sole_width, cfg.sole_gap)

    if collides(cl, cth):
        reasons.append("collision")
        if not collides(cfg.max_feet_separation, cth):
            lo, hi = cl, cfg.max_feet_separation  # lo collides, hi is clear
            while hi - lo > 1e-6:
                mid = 0.5 * (lo + hi)
                if collides(mid, cth):
                    lo = mid
                else:
                    hi = mid
            cl = hi
        else:  # turn back toward parallel feet, which are clear at any allowed separation
            cl = cfg.max_feet_separation
            lo, hi = 1.0, 0.0  # fraction of the turn kept: lo collides, hi is clear
            while lo - hi > 1e-6:
                mid = 0.5 * (lo + hi)
                if collides(cl, mid * cth):
                    lo = mid
                else:
                    hi = mid
            cth = hi * cth
    return make(cl, cth), tuple(reasons)


def next_footstep(
    support: Footstep, command: Sequence[float], cfg: GaitConfig
) -> tuple[Footstep, tuple[str, ...]]:
    """Landing pose of the foot that swings while ``support`` carries the robot.

    ``command = (vx, vy, wz)`` is assumed already clipped (:func:`clip_command`); the walk-frame
    stepping rule of this module's docstring is applied and the result is clipped by
    :func:`clip_to_reachable` (the returned names say which limits acted).
    """
    vx, vy, wz = command
    swing_side = other_side(support.side)
    sign = -support.sign  # side of the swing foot as seen from the support foot
    period = cfg.step_period_s
    half = 0.5 * cfg.feet_separation
    dx = vx * period
    dy = 2.0 * vy * period if vy * sign > 0 else 0.0
    dth = 2.0 * wz * period if wz * sign > 0 else 0.0
    frame = _compose((support.x, support.y, support.theta), (0.0, sign * half, 0.0))
    frame = _compose(frame, (dx, dy, dth))
    x, y, th = _compose(frame, (0.0, sign * half, 0.0))
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)):
        raise ValueError(f"command must be finite, got {tuple(command)!r}")
    return clip_to_reachable(support, Footstep.trusted(x, y, th, swing_side), cfg)


def correct_step(
    target: Footstep,
    zmp_error_xy: Sequence[float],
    kp: float,
    support: Footstep,
    cfg: GaitConfig,
) -> Footstep:
    """Adaptive step correction (eqs. 35-36): ``d = d_ref + Kp z_e``, kept reachable.

    ``zmp_error_xy`` is the predicted ZMP error ``z_e(k+1) = z_hat(k+1) - z_ref(k+1)`` (eq. 35) in
    world x/y [m]. The shift ``Kp z_e`` is bounded per axis by ``cfg.step_correction_max`` and the
    shifted target is clipped by :func:`clip_to_reachable`, so it never leaves the reachable region
    around ``support`` nor crosses to the support foot's side. The yaw is unchanged.
    """
    kp = _finite("kp", kp)
    if kp < 0:
        raise ValueError(f"kp must be >= 0, got {kp!r}")
    if len(zmp_error_xy) != 2:
        raise ValueError(f"zmp_error_xy must hold 2 values (x, y), got {len(zmp_error_xy)}")
    ex = _finite("zmp_error_xy[0]", zmp_error_xy[0])
    ey = _finite("zmp_error_xy[1]", zmp_error_xy[1])
    bound = cfg.step_correction_max
    sx = min(max(kp * ex, -bound), bound)
    sy = min(max(kp * ey, -bound), bound)
    moved = Footstep(target.x + sx, target.y + sy, target.theta, target.side)
    return clip_to_reachable(support, moved, cfg)[0]
