"""Axis values of a campaign spec: lists, ranges and random draws (docs/guide/campaigns.md).

An axis is written as one of

- a scalar (``duration_s = 0.1``): one fixed value;
- a list (``impulse_ns = [1.0, 2.0]``): these values;
- ``{ start = a, stop = b, step = s }``: ``a, a + s, ...`` up to and including ``b`` (within
  1e-9 of a step); integers if ``a``, ``b`` and ``s`` are integers;
- ``{ start = a, stop = b, num = n }``: ``n`` evenly spaced values from ``a`` to ``b`` inclusive;
- ``{ low = a, high = b }``: uniform on ``[a, b]`` (integers: ``a .. b`` inclusive); random
  sampling only, since a grid cannot enumerate it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["SpecError", "AxisValues", "parse_axis"]


class SpecError(ValueError):
    """A campaign spec is malformed: unknown key, bad value, impossible combination."""


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number(name: str, table: dict, key: str) -> float | int:
    v = table[key]
    if not _is_number(v) or not math.isfinite(v):
        raise SpecError(f"{name}: {key} must be a finite number, got {v!r}")
    return v


@dataclass(frozen=True)
class AxisValues:
    """The values of one axis: a finite list, or a uniform interval (``low``, ``high``)."""

    name: str
    values: tuple[Any, ...] = ()
    low: float | int | None = None
    high: float | int | None = None

    @property
    def continuous(self) -> bool:
        return self.low is not None

    def draw(self, rng: np.random.Generator) -> Any:
        """One random value (uniform over the list, or over ``[low, high]``)."""
        if self.continuous:
            if isinstance(self.low, int) and isinstance(self.high, int):
                return int(rng.integers(self.low, self.high + 1))
            return float(rng.uniform(self.low, self.high))
        return self.values[int(rng.integers(len(self.values)))]


def _stepped(name: str, table: dict) -> tuple:
    start, stop = _number(name, table, "start"), _number(name, table, "stop")
    if "step" in table:
        step = _number(name, table, "step")
        if step == 0 or (stop - start) * step < 0:
            raise SpecError(
                f"{name}: step {step!r} does not lead from start {start!r} to stop {stop!r}"
            )
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > 100_000:
            raise SpecError(f"{name}: {n} values is too many (at most 100000)")
        if all(isinstance(v, int) for v in (start, stop, step)):
            return tuple(start + i * step for i in range(n))
        return tuple(round(start + i * step, 12) for i in range(n))
    num = table["num"]
    if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= 100_000:
        raise SpecError(f"{name}: num must be an integer from 1 to 100000, got {num!r}")
    if num == 1:
        return (start,)
    values = [round(float(v), 12) for v in np.linspace(start, stop, num)]
    if isinstance(start, int) and isinstance(stop, int) and all(v.is_integer() for v in values):
        return tuple(int(v) for v in values)
    return tuple(values)


def parse_axis(name: str, raw: Any) -> AxisValues:
    """An axis entry of the spec (see the module docstring) -> :class:`AxisValues`."""
    if isinstance(raw, dict):
        keys = set(raw)
        if keys == {"low", "high"}:
            low, high = _number(name, raw, "low"), _number(name, raw, "high")
            if not low <= high:
                raise SpecError(f"{name}: low {low!r} must be <= high {high!r}")
            return AxisValues(name, low=low, high=high)
        if keys in ({"start", "stop", "step"}, {"start", "stop", "num"}):
            return AxisValues(name, values=_stepped(name, raw))
        raise SpecError(
            f"{name}: a range table has the keys start, stop and step (or num), or low and high;"
            f" got {', '.join(sorted(keys)) or 'none'}"
        )
    if isinstance(raw, list):
        if not raw:
            raise SpecError(f"{name}: the list of values is empty")
        return AxisValues(name, values=tuple(raw))
    return AxisValues(name, values=(raw,))
