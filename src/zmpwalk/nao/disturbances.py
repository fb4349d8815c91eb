"""External disturbances on the NAO: pushes on the torso (paper Fig. 14), backend-free.

A :class:`Push` is a force (any direction, world frame) on the torso's centre of mass over
``[start, start + duration)``; ``duration = inf`` is the constant push of the paper's Fig. 14
(:func:`constant_push`). A backend that can push applies it (the simulator through MuJoCo's
``xfrc_applied``, :class:`~zmpwalk.sim.mujoco.robot.MujocoNao`); a real robot is pushed by
hand. Uneven ground is a property of the simulated world, see ``RobotConfig.ground``.

A push is bounded to :data:`MAX_PUSH_FORCE_N` (1000 N per component, about 20 times the NAO's
weight of 52 N; the paper's pushes are a few newtons): a larger force is no experiment on a
robot, and from about 1e6 N MuJoCo's integration diverges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Push", "constant_push", "parse_push", "MAX_PUSH_FORCE_N"]

MAX_PUSH_FORCE_N = 1000.0  # [N] per force component


@dataclass(frozen=True)
class Push:
    """Force ``force`` [N] (world frame) on the torso CoM from ``start`` for ``duration`` [s]."""

    start: float
    duration: float
    force: tuple[float, float, float]

    def __post_init__(self) -> None:
        if not math.isfinite(self.start) or self.start < 0:
            raise ValueError(f"push start must be a finite time >= 0 s, got {self.start!r}")
        if not (self.duration > 0):
            raise ValueError(f"push duration must be > 0 s (inf allowed), got {self.duration!r}")
        f = tuple(float(v) for v in self.force)
        if len(f) != 3 or not all(math.isfinite(v) for v in f):
            raise ValueError(f"push force must be 3 finite numbers [N], got {self.force!r}")
        if max(abs(v) for v in f) > MAX_PUSH_FORCE_N:
            raise ValueError(
                f"push force must be within +-{MAX_PUSH_FORCE_N:g} N per component, got "
                f"{self.force!r}"
            )
        object.__setattr__(self, "force", f)

    @property
    def end(self) -> float:
        return self.start + self.duration

    def active(self, t: float) -> bool:
        """Whether the push acts at time ``t``."""
        return self.start <= t < self.end

    def changes_within(self, t0: float, t1: float) -> bool:
        """Whether the push switches on or off inside ``(t0, t1]``."""
        return t0 < self.start <= t1 or t0 < self.end <= t1

    def vector(self) -> np.ndarray:
        return np.array(self.force)


def constant_push(force: tuple[float, float, float], start: float = 0.0) -> Push:
    """A push that never ends (paper Fig. 14: constant disturbance on a standing NAO)."""
    return Push(start=start, duration=math.inf, force=force)


def parse_push(text: str) -> Push:
    """``"T,FX,FY,DURATION"`` (s, N, N, s; DURATION may be ``inf``) -> :class:`Push`."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 4:
        raise ValueError(f"--push expects T,FX,FY,DURATION (4 numbers), got {text!r}")
    try:
        t, fx, fy, dur = (float(p) for p in parts)
    except ValueError:
        raise ValueError(f"--push expects T,FX,FY,DURATION (numbers), got {text!r}") from None
    return Push(start=t, duration=dur, force=(fx, fy, 0.0))
