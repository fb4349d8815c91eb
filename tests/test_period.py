"""Designs at another control period (zmpwalk.engine.period.retime) and the shipped 12 ms config."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from zmpwalk.config import Config, load_config
from zmpwalk.engine.period import retime
from zmpwalk.gait.plan import PhaseTiming
from zmpwalk.model.cart_table import CartTable

ROOT = Path(__file__).resolve().parents[1]


def test_retime_keeps_the_time_meaning_of_every_sample_parameter():
    base = Config()
    cfg = retime(base, 0.012)
    assert cfg.model.ts == cfg.robot.control_dt == 0.012
    # horizons: the same seconds (1.0 s), whole samples
    assert abs(cfg.preview.horizon * 0.012 - base.preview.horizon * 0.01) <= 0.006
    assert abs(cfg.lmpc.horizon * 0.012 - base.lmpc.horizon * 0.01) <= 0.006
    # poles: the same continuous-time rate, log(p) / ts
    assert math.log(cfg.lmpc.alpha) / 0.012 == pytest.approx(math.log(base.lmpc.alpha) / 0.01)
    for p12, p10 in zip(cfg.preview.inverse_poles, base.preview.inverse_poles, strict=True):
        assert math.log(p12) / 0.012 == pytest.approx(math.log(p10) / 0.01)
    # FSR delay ~50 ms in both the estimator and the simulated sensors
    for d in (cfg.estimation.fsr_delay_samples, cfg.sensors.fsr_delay_samples):
        assert abs(d * 0.012 - 0.05) <= 0.006
    # gait phases: whole ticks (PhaseTiming refuses anything else) within half a tick
    timing = PhaseTiming.from_config(cfg.gait, 0.012)
    assert timing.single * 0.012 == pytest.approx(base.gait.single_support_s)
    assert abs(cfg.gait.initial_stand_s - base.gait.initial_stand_s) <= 0.006
    with pytest.raises(ValueError, match="whole number of ticks"):
        PhaseTiming.from_config(base.gait, 0.012)  # why retiming is needed
    # the model is built from ts: its matrices change with it
    assert CartTable.from_config(cfg.model).A[0, 1] == pytest.approx(0.012)
    assert retime(base, 0.01) is base
    back = retime(cfg, 0.01)
    assert back.lmpc.alpha == pytest.approx(base.lmpc.alpha)
    assert back.preview.horizon == base.preview.horizon


def test_retime_rejects_bad_periods():
    with pytest.raises(ValueError, match="ts"):
        retime(Config(), float("nan"))
    with pytest.raises(ValueError, match="control_dt"):
        retime(Config(), 0.0125)  # not a whole number of 1 ms physics steps


def test_shipped_12ms_config_is_the_retimed_defaults():
    assert load_config(ROOT / "configs" / "nao-v6-12ms.toml") == retime(Config(), 0.012)
