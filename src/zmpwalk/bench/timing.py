"""Timing primitives of the benchmarks: per-call samples and their summary.

Every figure comes from ``time.perf_counter_ns()`` read right before and right after one call
(warm-up calls are run first and discarded by the callers). The summary of a sample set is its
median, 99th percentile and maximum in microseconds and the number of calls.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

__all__ = ["CONTROL_PERIOD_US", "Samples", "Row", "summarize", "timer_floor_ns", "gc_paused"]

#: The control period the figures are compared with (100 Hz loop, paper section VII).
CONTROL_PERIOD_US = 10_000.0


class Samples:
    """Per-call durations [ns] of one benchmark, optionally tagged per call (e.g. active ticks)."""

    def __init__(self) -> None:
        self.ns: list[int] = []
        self.tags: list[bool] = []

    def add(self, duration_ns: int, tag: bool = False) -> None:
        self.ns.append(duration_ns)
        self.tags.append(tag)

    def __len__(self) -> int:
        return len(self.ns)

    def select(self, tag: bool | None = None) -> np.ndarray:
        """Durations [us] of all calls (``tag=None``) or of the calls with this tag."""
        ns = np.asarray(self.ns, dtype=float)
        if tag is not None:
            ns = ns[np.asarray(self.tags, dtype=bool) == tag]
        return ns / 1000.0


@dataclass
class Row:
    """One result row: the JSON schema's ``name, median_us, p99_us, max_us, calls, notes``.

    A ratio (``sim.realtime_factor``) has ``value`` instead of the times. ``extra`` holds
    additional keys (for example the penalty method's optimality gap).
    """

    name: str
    median_us: float | None = None
    p99_us: float | None = None
    max_us: float | None = None
    calls: int = 0
    notes: str = ""
    value: float | None = None
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        out: dict = {"name": self.name}
        if self.value is None:
            out.update(
                median_us=self.median_us,
                p99_us=self.p99_us,
                max_us=self.max_us,
                calls=self.calls,
                median_period_fraction=self.median_us / CONTROL_PERIOD_US,
                p99_period_fraction=self.p99_us / CONTROL_PERIOD_US,
            )
        else:
            out.update(value=self.value, calls=self.calls)
        out["notes"] = self.notes
        out.update(self.extra)
        return out


def summarize(name: str, us: np.ndarray, notes: str = "", **extra) -> Row:
    """Median, p99, p99.9 (``extra["p999_us"]``) and max [us] of the per-call durations
    ``us``; raises on an empty set."""
    us = np.asarray(us, dtype=float)
    if len(us) == 0:
        raise ValueError(f"benchmark {name!r} has no timed calls")
    return Row(
        name=name,
        median_us=float(np.median(us)),
        p99_us=float(np.percentile(us, 99)),
        max_us=float(np.max(us)),
        calls=int(len(us)),
        notes=notes,
        extra={"p999_us": float(np.percentile(us, 99.9)), **extra},
    )


def timer_floor_ns(calls: int = 2000) -> float:
    """Median duration [ns] of two back-to-back ``perf_counter_ns`` reads (the method's floor)."""
    clock = time.perf_counter_ns
    out = np.empty(calls)
    for i in range(calls):
        t0 = clock()
        out[i] = clock() - t0
    return float(np.median(out))


@contextmanager
def gc_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector (as ``timeit`` does) for micro-benchmarks."""
    enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
