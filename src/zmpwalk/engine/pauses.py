"""Keeping Python's garbage collector out of the control tick (``docs/design/tick.md``, "No
pauses in the hot path").

Python collects cyclic garbage when allocations pass a threshold, at whatever moment that
happens: inside a tick, a full collection walks every tracked object, 100-150 ms after the
set-up of a walk on this project's machine. :class:`CollectorOutsideTicks` freezes what the
set-up built (``gc.freeze()``: moved to a permanent generation no collection visits, after a
collection of the young generations only: a full one would hold a robot that already stands for
as long), switches the automatic collector off for the loop and collects the young generations
itself in the loop's slack, after a tick's command was sent (:meth:`between_ticks`); the
collector is back as it was when the loop ends.
"""

from __future__ import annotations

import gc
import time

__all__ = ["CollectorOutsideTicks"]


class CollectorOutsideTicks:
    """Context manager for a control loop; call :meth:`between_ticks` once per tick, after the
    tick's work.

    Args:
        every: collect generations 0 and 1 every ``every`` ticks (objects are rarely cyclic
            here: the engine builds no reference cycles per tick, so these stay short).
    """

    def __init__(self, every: int = 50):
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every!r}")
        self.every = every
        self._ticks = 0
        self._was_enabled = True
        self.collections = 0
        self.longest_s = 0.0

    def __enter__(self) -> CollectorOutsideTicks:
        self._was_enabled = gc.isenabled()
        gc.collect(1)
        gc.freeze()
        gc.disable()
        return self

    def between_ticks(self) -> None:
        self._ticks += 1
        if self._ticks % self.every:
            return
        t0 = time.perf_counter()
        gc.collect(1)
        self.longest_s = max(self.longest_s, time.perf_counter() - t0)
        self.collections += 1

    def __exit__(self, *exc: object) -> None:
        gc.unfreeze()
        if self._was_enabled:
            gc.enable()
