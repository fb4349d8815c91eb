"""Walking to a target pose: the per-step commands that bring the stance to it.

The stepping rule (:mod:`zmpwalk.gait.footsteps`) moves a walk frame between the feet by
``(vx T, 2 vy T, 2 wz T)`` per step (the lateral and turning parts on the steps of the foot on
that side). :func:`steps_to_target` chooses, step after step, the command that would take the walk
frame onto the target in one step (``vx = e_x / T``, ``vy = e_y / (2T)``, ``wz = e_theta / (2T)``
with ``e`` the target in the current walk frame), scaled so the three axes share one speed budget
(``gait.target_speed_x``, ``target_speed_y``, ``target_turn``: speeds the simulated NAO walks
reliably) and ramped up over the first :data:`RAMP_STEPS` steps — full speed while far, the
remainder on the last steps — until the frame is within ``tol_m`` / ``tol_rad`` of the target,
then closes the feet (omnidirectional: the three axes move together).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from zmpwalk.gait.config import GaitConfig
from zmpwalk.gait.footsteps import Footstep, clip_command, next_footstep, other_side
from zmpwalk.gait.plan import first_swing_side

__all__ = ["parse_target", "steps_to_target", "walk_frame", "RAMP_STEPS"]

RAMP_STEPS = 3  # the first steps of a target walk ramp up to its speed over this many steps


def _bounded(command: Sequence[float], cfg: GaitConfig) -> tuple[float, float, float]:
    """The command scaled (direction kept) so that ``|vx| / target_speed_x + |vy| /
    target_speed_y + |wz| / target_turn <= 1``: the axes share one budget."""
    budget = (
        abs(command[0]) / cfg.target_speed_x
        + abs(command[1]) / cfg.target_speed_y
        + abs(command[2]) / cfg.target_turn
    )
    scale = 1.0 / budget if budget > 1.0 else 1.0
    return tuple(scale * c for c in command)  # type: ignore[return-value]


def parse_target(text: str) -> tuple[float, float, float]:
    """``"X,Y,THETA"`` [m, m, rad] -> floats; ``ValueError`` naming ``--target`` if bad."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 3:
        raise ValueError(f"--target {text!r}: expected X,Y,THETA (3 numbers: m, m, rad)")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(f"--target {text!r}: X,Y,THETA must be numbers") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"--target {text!r}: X,Y,THETA must be finite")
    return values  # type: ignore[return-value]


def walk_frame(support: Footstep, cfg: GaitConfig) -> tuple[float, float, float]:
    """The walk frame half a feet separation from ``support`` toward the other foot."""
    x, y = support.point(0.0, -support.sign * 0.5 * cfg.feet_separation)
    return (x, y, support.theta)


def _local(frame: Sequence[float], target: Sequence[float]) -> tuple[float, float, float]:
    c, s = math.cos(frame[2]), math.sin(frame[2])
    dx, dy = target[0] - frame[0], target[1] - frame[1]
    return (c * dx + s * dy, -s * dx + c * dy, math.remainder(target[2] - frame[2], 2 * math.pi))


def steps_to_target(
    start: tuple[Footstep, Footstep],
    target: Sequence[float],
    cfg: GaitConfig,
    first_swing: str | None = None,
    tol_m: float = 0.002,
    tol_rad: float = 0.005,
    max_steps: int = 400,
) -> list[tuple[float, float, float]]:
    """Per-step commands (the last one the closing (0, 0, 0)) from the stance ``start`` (left,
    right) to the stance centred on ``target`` = (x, y, theta) [m, m, rad]. ``first_swing``:
    the foot that steps first (default: the one :class:`~zmpwalk.gait.plan.FootstepPlanner`
    picks for the first command, toward the side the walk moves or turns to).

    ``ValueError`` if the target is not reached within ``max_steps`` steps.
    """
    period = cfg.step_period_s
    feet = {"left": start[0], "right": start[1]}
    swing = first_swing
    commands: list[tuple[float, float, float]] = []
    for _ in range(max_steps):
        if swing is None:  # as the planner picks it from the first command
            ex, ey, eth = _local(walk_frame(start[0], cfg), target)
            swing = first_swing_side(clip_command(ex, ey, eth, cfg).applied)
        support = feet[other_side(swing)]
        ex, ey, eth = _local(walk_frame(support, cfg), target)
        if abs(ex) < tol_m and abs(ey) < tol_m and abs(eth) < tol_rad:
            return commands + [(0.0, 0.0, 0.0)]
        command = _bounded((ex / period, ey / (2 * period), eth / (2 * period)), cfg)
        ramp = min(1.0, (len(commands) + 1) / RAMP_STEPS)
        command = clip_command(*(ramp * c for c in command), cfg).applied
        commands.append(command)
        feet[swing] = next_footstep(support, command, cfg)[0]
        swing = other_side(swing)
    raise ValueError(f"target {tuple(target)} not reached within {max_steps} steps")
