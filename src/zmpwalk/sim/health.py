"""Physics health check of a simulated robot: a blown-up simulation never passes for a walk.

A physics engine that diverges (an absurd force, a stiff contact, a bad time step) produces
non-finite or huge states; MuJoCo then resets the state to the model's initial one and goes on,
so the walk would continue from a standing robot as if nothing happened. :class:`PhysicsHealth`
is called after every control period with the new state and the engine's own warning counters
(MuJoCo's ``data.warning[...]``, e.g. ``mjWARN_BADQACC``) and raises :class:`SimulationUnstable`
when:

- the state (positions, velocities) is not finite, or beyond :data:`MAX_SPEED` /
  :data:`MAX_DISTANCE_M` (no walking robot gets there);
- a warning counter of instability increased since the last check;
- the torso moved more than :data:`MAX_TORSO_JUMP_M` in one control period (a teleport: the
  state was reset or integrated through a blow-up).

The check is backend-free (arrays in, exception out), so it is tested without a simulator.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from zmpwalk.nao.interface import SimulationUnstable

__all__ = [
    "SimulationUnstable", "PhysicsHealth", "MAX_SPEED", "MAX_DISTANCE_M", "MAX_TORSO_JUMP_M",
]  # fmt: skip

MAX_SPEED = 1.0e3  # [m/s or rad/s] any generalised velocity beyond this is a blow-up
MAX_DISTANCE_M = 1.0e3  # [m] a torso this far from the origin is a blow-up
MAX_TORSO_JUMP_M = 0.5  # [m] per control period (50 m/s at 10 ms): a teleport


class PhysicsHealth:
    """Per-tick health check (see the module docstring); ``reset(torso_pos, warnings)`` at the
    start, then ``check(t, qpos, qvel, torso_pos, warnings)`` after every control period."""

    def __init__(
        self,
        max_speed: float = MAX_SPEED,
        max_distance: float = MAX_DISTANCE_M,
        max_jump: float = MAX_TORSO_JUMP_M,
    ):
        for name, v in (("max_speed", max_speed), ("max_distance", max_distance),
                        ("max_jump", max_jump)):  # fmt: skip
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive finite number, got {v!r}")
        self.max_speed = float(max_speed)
        self.max_distance = float(max_distance)
        self.max_jump = float(max_jump)
        self._torso: np.ndarray | None = None
        self._warnings: dict[str, int] = {}

    def reset(self, torso_pos, warnings: Mapping[str, int]) -> None:
        self._torso = np.array(torso_pos, dtype=float)
        self._warnings = dict(warnings)

    def check(self, t: float, qpos, qvel, torso_pos, warnings: Mapping[str, int]) -> None:
        """Raise :class:`SimulationUnstable` if the new state is not healthy."""
        raised = [n for n, count in warnings.items() if count > self._warnings.get(n, 0)]
        self._warnings = dict(warnings)
        if raised:
            raise SimulationUnstable(t, f"the physics engine warned {', '.join(raised)}")
        qpos, qvel = np.asarray(qpos), np.asarray(qvel)
        if not (np.isfinite(qpos).all() and np.isfinite(qvel).all()):
            raise SimulationUnstable(t, "non-finite state (NaN or inf positions or velocities)")
        speed = float(np.max(np.abs(qvel))) if qvel.size else 0.0
        if speed > self.max_speed:
            raise SimulationUnstable(t, f"exploding state (a velocity of {speed:.3g})")
        torso = np.asarray(torso_pos, dtype=float)
        if float(np.linalg.norm(torso)) > self.max_distance:
            raise SimulationUnstable(t, f"torso {np.linalg.norm(torso):.3g} m from the origin")
        if self._torso is not None:
            jump = float(np.linalg.norm(torso - self._torso))
            if jump > self.max_jump:
                raise SimulationUnstable(
                    t, f"the torso jumped {jump:.3g} m in one control period (teleported)"
                )
        self._torso = torso.copy()
