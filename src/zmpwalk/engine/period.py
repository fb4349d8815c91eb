"""The walk at another control period: every design re-derived for a new sampling time ``ts``.

The defaults are designed at the paper's 10 ms. A NAO v6 driven through LoLA runs at 12 ms,
and several parameters are counted in *samples* or are *per-sample* poles, so simply setting
``model.ts = 0.012`` changes what they mean (a 100-sample horizon becomes 1.2 s, a 5-sample FSR
delay 60 ms) or is refused (the gait's 0.5 s stand is not a whole number of 12 ms ticks).
:func:`retime` maps a configuration designed at ``cfg.model.ts`` to ``ts`` keeping the time
meaning of each parameter:

- ``model.ts`` and ``robot.control_dt`` (the simulator's control period) become ``ts``; the
  cart-table matrices, preview gains (eqs. 4-10), Laguerre prediction matrices (eqs. 13-31), the
  observer (eqs. 11-12, 37-39) and the delay filter are all designed from ``model.ts`` when they
  are built, so they follow;
- horizons in samples (``preview.horizon``, ``lmpc.horizon``): same duration, rounded;
- per-sample poles (``lmpc.alpha``, the Laguerre pole, eq. 13; ``preview.inverse_poles``,
  eq. 10): the same continuous-time decay, ``p ** (ts / ts0)``;
- delays in samples (``estimation.fsr_delay_samples`` and, for the simulator,
  ``sensors.fsr_delay_samples``): the same delay in seconds, rounded to whole samples;
- gait phase durations: rounded to whole ticks of ``ts`` (the plan needs whole ticks); the
  single and double supports of the defaults (0.30 s, 0.06 s) are whole 12 ms ticks already.

Weights (``preview.r``, ``lmpc.r``, the observer's and the filter's variances) are kept: they are
per-sample quantities too, but the walks at 12 ms meet the acceptance walks with them unchanged
(docs/guide/real-nao.md), so no rescaling rule is invented for them.
"""

from __future__ import annotations

import dataclasses
import math

from zmpwalk.config import Config

__all__ = ["retime", "configured"]

_GAIT_DURATIONS = (
    "single_support_s", "double_support_s", "initial_stand_s", "initial_shift_s",
    "final_shift_s", "final_stand_s",
)  # fmt: skip
_GAIT_MINIMUM_TICKS = {"initial_stand_s": 0, "final_stand_s": 0}


def _samples(n: int, ratio: float, minimum: int) -> int:
    return max(minimum, int(round(n * ratio)))


def _ticks(seconds: float, ts: float, minimum: int) -> float:
    return max(minimum, int(round(seconds / ts))) * ts


def retime(cfg: Config, ts: float) -> Config:
    """``cfg`` (designed at ``cfg.model.ts``) re-derived for the control period ``ts`` [s].

    Identity when ``ts`` equals ``cfg.model.ts``. Raises ``ValueError`` for a ``ts`` that is not
    a positive number or not a whole number of the simulator's physics steps.
    """
    if isinstance(ts, bool) or not isinstance(ts, (int, float)) or not math.isfinite(ts):
        raise ValueError(f"ts must be a finite number of seconds, got {ts!r}")
    if not 0.0 < ts <= 0.1:
        raise ValueError(f"ts = {ts!r} s is out of range (allowed: > 0 and <= 0.1)")
    ts0 = cfg.model.ts
    if abs(ts - ts0) < 1e-12:
        return cfg
    ratio = ts0 / ts  # samples at ts per sample at ts0
    preview = dataclasses.replace(
        cfg.preview,
        horizon=_samples(cfg.preview.horizon, ratio, 1),
        inverse_poles=tuple(p ** (1.0 / ratio) for p in cfg.preview.inverse_poles),
    )
    lmpc = dataclasses.replace(
        cfg.lmpc,
        horizon=_samples(cfg.lmpc.horizon, ratio, 1),
        alpha=cfg.lmpc.alpha ** (1.0 / ratio),
    )
    estimation = dataclasses.replace(
        cfg.estimation,
        fsr_delay_samples=_samples(cfg.estimation.fsr_delay_samples, ratio, 0),
    )
    sensors = dataclasses.replace(
        cfg.sensors, fsr_delay_samples=_samples(cfg.sensors.fsr_delay_samples, ratio, 0)
    )
    gait = dataclasses.replace(
        cfg.gait,
        **{
            name: _ticks(getattr(cfg.gait, name), ts, _GAIT_MINIMUM_TICKS.get(name, 1))
            for name in _GAIT_DURATIONS
        },
    )
    robot = dataclasses.replace(cfg.robot, control_dt=ts)  # validates the physics substeps
    return dataclasses.replace(
        cfg,
        model=dataclasses.replace(cfg.model, ts=ts),
        preview=preview,
        lmpc=lmpc,
        estimation=estimation,
        sensors=sensors,
        gait=gait,
        robot=robot,
    )


def configured(cfg: Config, backend) -> Config:
    """``cfg`` as it runs on ``backend`` (a :mod:`zmpwalk.backends` backend): every design
    retimed to the backend's control period (:func:`retime`), then the backend's own design
    adjustments (``backend.design``: the estimator for the simulator's ideal sensors)."""
    return backend.design(retime(cfg, backend.period(cfg)))
