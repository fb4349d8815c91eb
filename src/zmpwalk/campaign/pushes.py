"""The ``[pushes]`` table of a campaign spec: one push per run, placed by gait phase or time.

Keys (each a scalar, a list or a range, see :mod:`zmpwalk.campaign.values`):

- ``impulse_ns`` [N s] or ``force_n`` [N] (exactly one): size of the push; a push of impulse
  ``J`` lasting ``d`` seconds has the force ``J / d``;
- ``direction_deg``: direction in the horizontal plane of the world frame (the walking frame at
  the start): 0 = forward (+x), 90 = left (+y), 180 = backward, 270 = right;
- ``phase`` (one of :data:`PHASES`) or ``time_s`` (exactly one): when it lands. A phase is taken
  in the first full step whose single support begins at or after ``after_s`` (default 2.5 s):
  ``single_start`` at the lift-off of its swing foot, ``single_mid`` half-way through its single
  support, ``double`` at its landing (the start of the double support that follows it);
- ``after_s`` (default 2.5) and ``duration_s`` (default 0.1).
"""

from __future__ import annotations

import math
from typing import Any

from zmpwalk.campaign.values import SpecError

__all__ = ["PHASES", "PUSH_KEYS", "DEFAULT_AFTER_S", "DEFAULT_DURATION_S", "check_push_keys",
           "resolve_push"]  # fmt: skip

PHASES = ("single_start", "single_mid", "double")
PUSH_KEYS = ("impulse_ns", "force_n", "direction_deg", "phase", "time_s", "after_s", "duration_s")
DEFAULT_AFTER_S = 2.5
DEFAULT_DURATION_S = 0.1


def check_push_keys(keys) -> None:
    """Unknown keys, or not exactly one of each alternative pair -> :class:`SpecError`."""
    unknown = sorted(set(keys) - set(PUSH_KEYS))
    if unknown:
        raise SpecError(
            f"unknown key pushes.{unknown[0]} (known keys of pushes: {', '.join(PUSH_KEYS)})"
        )
    for a, b in (("impulse_ns", "force_n"), ("phase", "time_s")):
        if (a in keys) == (b in keys):
            raise SpecError(f"pushes: give exactly one of {a} and {b}")
    if "direction_deg" not in keys:
        raise SpecError("pushes: direction_deg is missing (0 = forward +x, 90 = left +y)")
    if "after_s" in keys and "time_s" in keys:
        raise SpecError("pushes: after_s places a phase; it has no meaning with time_s")


def _finite(name: str, value: Any, minimum: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f"pushes.{name}: expected a finite number, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise SpecError(f"pushes.{name} = {value!r} must be {'>' if strict else '>='} {minimum}")
    return float(value)


def check_push_value(name: str, value: Any) -> None:
    """One value of a push axis, on its own (ranges, types, phase names)."""
    if name == "phase":
        if value not in PHASES:
            raise SpecError(f"pushes.phase = {value!r} is not allowed (one of {', '.join(PHASES)})")
    elif name == "duration_s":
        _finite(name, value, 0.0, strict=True)
    elif name == "direction_deg":
        _finite(name, value)
    else:
        _finite(name, value, 0.0)


def _phase_start(cfg, phase: str, after_s: float) -> float:
    """Start time [s] of ``phase`` in the first full step beginning at or after ``after_s``."""
    from zmpwalk.gait import PhaseTiming

    try:
        timing = PhaseTiming.from_config(cfg.gait, cfg.model.ts)
    except ValueError as exc:
        raise SpecError(f"gait timing: {exc}") from None
    ts, steps = cfg.model.ts, cfg.engine.steps
    j = max(0, math.ceil((after_s / ts - timing.ss_begin(0)) / (timing.single + timing.double)
                         - 1e-9))  # fmt: skip
    if j >= steps - 1:
        last = timing.ss_begin(steps - 2) * ts if steps >= 2 else None
        where = "there is none" if last is None else f"the last one begins at {last:.2f} s"
        raise SpecError(
            f"pushes.phase: no full step begins at or after after_s = {after_s:g} s in a walk of "
            f"engine.steps = {steps} (the closing step does not count; {where}); "
            "use more steps or an earlier after_s"
        )
    begin = timing.ss_begin(j)
    tick = {"single_start": begin, "single_mid": begin + timing.single // 2,
            "double": begin + timing.single}[phase]  # fmt: skip
    return round(tick * ts, 9)


def resolve_push(cfg, values: dict) -> dict:
    """The push of one run: ``{"start_s", "duration_s", "force_n": [fx, fy, 0], "step_phase"}``.

    ``cfg`` is the run's :class:`~zmpwalk.config.Config` (phases depend on its gait timing and
    step count); ``values`` the run's value of each push key.
    """
    duration = _finite("duration_s", values.get("duration_s", DEFAULT_DURATION_S), 0.0, True)
    if "impulse_ns" in values:
        magnitude = _finite("impulse_ns", values["impulse_ns"], 0.0) / duration
    else:
        magnitude = _finite("force_n", values["force_n"], 0.0)
    angle = math.radians(_finite("direction_deg", values["direction_deg"]))
    force = [round(magnitude * math.cos(angle), 9) + 0.0,
             round(magnitude * math.sin(angle), 9) + 0.0, 0.0]  # fmt: skip
    if "phase" in values:
        check_push_value("phase", values["phase"])
        after = _finite("after_s", values.get("after_s", DEFAULT_AFTER_S), 0.0)
        start = _phase_start(cfg, values["phase"], after)
    else:
        start = _finite("time_s", values["time_s"], 0.0)
    planned = _planned_duration(cfg)
    if start >= planned:
        raise SpecError(
            f"pushes: the push at t = {start:g} s starts after the walk ends ({planned:.2f} s "
            f"with engine.steps = {cfg.engine.steps})"
        )
    return {"start_s": start, "duration_s": duration, "force_n": force}


def _planned_duration(cfg) -> float:
    from zmpwalk.gait import PhaseTiming

    timing = PhaseTiming.from_config(cfg.gait, cfg.model.ts)
    return timing.n_samples(cfg.engine.steps) * cfg.model.ts
