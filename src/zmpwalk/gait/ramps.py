"""The ramps of a walk of a fixed number of steps: its first steps grow to the command, its last
ones shrink before the closing step (``gait.start_ramp_steps``, ``gait.stop_ramp_steps``)."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["start_ramp", "stop_ramp", "stop_factor"]


def start_ramp(commands: Sequence[tuple[float, float, float]], n: int) -> list:
    """The per-step commands of a walk from standing with its first ``n`` steps ramped up:
    step ``j < n`` follows ``(j + 1) / (n + 1)`` of its command (smaller first steps: the
    robot's start-up transient is smaller; docs/design/balance.md, "Repetitive correction")."""
    return [tuple(v * min(1.0, (j + 1) / (n + 1)) for v in c) for j, c in enumerate(commands)]


def stop_factor(j: int, n_walking: int, n: int) -> float:
    """Share of its command that walking step ``j`` of ``n_walking`` (the closing step not
    counted) follows under a stop ramp of ``n`` steps: ``(n_walking - j) / (n + 1)``, at most 1."""
    return min(1.0, (n_walking - j) / (n + 1))


def stop_ramp(commands: Sequence[tuple[float, float, float]], n: int) -> list:
    """The walking steps' ``commands`` with the last ``n`` ramped down to the closing step:
    the j-th from the end (j = 1..n) follows ``j / (n + 1)`` of its command (a smaller last
    step before the feet close: the stop's transient is smaller; docs/design/walking.md, "The
    stop")."""
    m = len(commands)
    return [tuple(v * stop_factor(j, m, n) for v in c) for j, c in enumerate(commands)]
