"""The gait's timeline: contact phases, phase durations in ticks, and the sample-to-step layout.

A walk is a sequence of segments (initial stand, initial shift, per step a single support and a
double support, final shift and stand); :class:`PhaseTiming` gives their lengths in control ticks
(from :class:`~zmpwalk.gait.config.GaitConfig` and the control period ``ts``) and
:func:`sample_layout` maps every tick to its segment, interpolation weight and step.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
from collections.abc import Sequence

import numpy as np

from zmpwalk.gait.config import GaitConfig

__all__ = ["Phase", "PhaseTiming", "SampleLayout", "sample_layout", "phase_codes"]


class Phase(enum.IntEnum):
    """Contact phase of a sample."""

    DOUBLE = 0
    LEFT_SUPPORT = 1
    RIGHT_SUPPORT = 2


def _ticks(name: str, seconds: float, ts: float, minimum: int) -> int:
    n = round(seconds / ts)
    if abs(n * ts - seconds) > 1e-9 * max(1.0, seconds):
        raise ValueError(f"{name} = {seconds!r} s must be a whole number of ticks of ts = {ts!r} s")
    if n < minimum:
        raise ValueError(f"{name} = {seconds!r} s must last at least {minimum} tick(s) of {ts!r} s")
    return int(n)


@dataclasses.dataclass(frozen=True)
class PhaseTiming:
    """Phase durations in ticks."""

    ts: float
    initial_stand: int
    initial_shift: int
    single: int
    double: int
    final_shift: int
    final_stand: int

    @classmethod
    def from_config(cls, cfg: GaitConfig, ts: float) -> PhaseTiming:
        """Durations of ``cfg`` in ticks of ``ts`` (each must be a whole number of ticks)."""
        if isinstance(ts, bool) or not isinstance(ts, (int, float)) or not math.isfinite(ts):
            raise ValueError(f"ts must be a finite number, got {ts!r}")
        if ts <= 0:
            raise ValueError(f"ts must be > 0, got {ts!r}")
        ts = float(ts)
        return cls(
            ts=ts,
            initial_stand=_ticks("initial_stand_s", cfg.initial_stand_s, ts, 0),
            initial_shift=_ticks("initial_shift_s", cfg.initial_shift_s, ts, 1),
            single=_ticks("single_support_s", cfg.single_support_s, ts, 1),
            double=_ticks("double_support_s", cfg.double_support_s, ts, 1),
            final_shift=_ticks("final_shift_s", cfg.final_shift_s, ts, 1),
            final_stand=_ticks("final_stand_s", cfg.final_stand_s, ts, 0),
        )

    def ss_begin(self, step_index: int) -> int:
        """First tick of the single support of step ``step_index``."""
        return self.initial_stand + self.initial_shift + step_index * (self.single + self.double)

    def n_samples(self, n_steps: int) -> int:
        """Length of a plan of ``n_steps`` steps."""
        last = self.ss_begin(n_steps - 1) + self.single
        return last + self.final_shift + self.final_stand


@dataclasses.dataclass(frozen=True)
class SampleLayout:
    """Sample-to-segment map of a plan (depends only on the timing and the step count)."""

    segment: np.ndarray  # segment index per sample
    weight: np.ndarray  # interpolation weight per sample (1 in hold segments)
    step_of: np.ndarray  # step in progress / next step per sample (-1: none left)
    support_step: np.ndarray  # step whose single support a sample is in (-1: double support)
    times: np.ndarray


@functools.lru_cache(maxsize=32)
def sample_layout(timing: PhaseTiming, n_steps: int, smooth: bool) -> SampleLayout:
    """Segments: stand, shift, then per step (single support, double support), final stand.

    The last step's double support is the final shift. Blend weights are ``(i + 1) / n`` for
    sample ``i`` of an ``n``-sample double support (smoothstep of it if ``smooth``).
    """
    tm = timing
    lengths = [tm.initial_stand, tm.initial_shift]
    blend = [False, True]
    step_of = [0, 0]
    for j in range(n_steps):
        lengths += [tm.single, tm.double if j + 1 < n_steps else tm.final_shift]
        blend += [False, True]
        step_of += [j, j + 1 if j + 1 < n_steps else -1]
    lengths.append(tm.final_stand)
    blend.append(False)
    step_of.append(-1)
    lengths_a = np.array(lengths)
    segment = np.repeat(np.arange(len(lengths)), lengths_a)
    starts = np.cumsum(lengths_a) - lengths_a
    local = np.arange(segment.size) - starts[segment]
    weight = (local + 1) / np.maximum(lengths_a[segment], 1)
    if smooth:
        weight = weight * weight * (3.0 - 2.0 * weight)
    weight = np.where(np.array(blend)[segment], weight, 1.0)
    single = (segment >= 2) & (segment % 2 == 0) & (segment < 2 + 2 * n_steps)
    support_step = np.where(single, (segment - 2) // 2, -1)
    arrays = [segment, weight, np.array(step_of, dtype=np.int32)[segment], support_step,
              np.arange(segment.size) * tm.ts]  # fmt: skip
    for arr in arrays:
        arr.flags.writeable = False
    return SampleLayout(*arrays)


def phase_codes(layout: SampleLayout, steps: Sequence) -> np.ndarray:
    """Contact phase code per sample of ``steps`` (:class:`~zmpwalk.gait.plan.Step` objects)."""
    codes = np.array(
        [
            int(Phase.LEFT_SUPPORT if s.support.side == "left" else Phase.RIGHT_SUPPORT)
            for s in steps
        ]
        + [int(Phase.DOUBLE)],
        dtype=np.int8,
    )
    return codes[layout.support_step]  # index -1 picks the DOUBLE code
