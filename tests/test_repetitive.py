"""Repetitive ZMP correction (zmpwalk.balance.repetitive, eqs. R1-R4): each piece against an
independent computation (numpy's FFT, scipy's frequency response, a simulated periodic plant),
and the walk's outcome with and without it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from zmpwalk.balance.config import RepetitiveConfig
from zmpwalk.balance.repetitive import (
    RepetitiveCorrection,
    StepPhase,
    coefficients,
    harmonics,
    measured_local,
    plant_model,
    plant_response,
    synthesize,
)
from zmpwalk.identify.model import SecondOrderDelay
from zmpwalk.model.config import PlantConfig

N, TS = 36, 0.01  # the default gait: 6 + 30 ticks per step


def test_harmonics_are_those_below_the_frequency_limit():
    f_step = 1.0 / (N * TS)
    x = harmonics(N, TS, 12.0, antiperiodic=False)
    y = harmonics(N, TS, 12.0, antiperiodic=True)
    assert np.allclose(x, [1, 2, 3, 4]) and np.all(x * f_step <= 12.0)
    assert np.allclose(y, [0.5, 1.5, 2.5, 3.5]) and np.all(y * f_step <= 12.0)
    assert harmonics(N, TS, 1.0, antiperiodic=False).size == 0
    with pytest.raises(ValueError, match="n_bins"):
        harmonics(1, TS, 12.0, antiperiodic=False)


def test_coefficients_match_numpy_fft():
    rng = np.random.default_rng(3)
    f = rng.normal(size=N)
    ks = np.array([1.0, 2.0, 5.0])
    assert np.allclose(coefficients(f, ks), np.fft.fft(f)[[1, 2, 5]] / N)
    # half harmonics: the FFT of the antiperiodic extension [f, -f] at the odd bins
    half = np.array([0.5, 1.5, 3.5])
    ext = np.fft.fft(np.concatenate([f, -f])) / (2 * N)
    assert np.allclose(coefficients(f, half), ext[[1, 3, 7]])


@pytest.mark.parametrize("antiperiodic", [False, True])
def test_synthesize_inverts_coefficients_with_derivatives(antiperiodic):
    ks = harmonics(N, TS, 12.0, antiperiodic)
    t = np.arange(N) * TS
    w = 2 * math.pi * ks / (N * TS)
    amp, phase = np.array([4e-3, 2e-3, 1e-3, 5e-4]), np.array([0.3, -1.0, 2.0, 0.5])
    f = sum(a * np.cos(wi * t + p) for a, wi, p in zip(amp, w, phase, strict=True))
    df = sum(-a * wi * np.sin(wi * t + p) for a, wi, p in zip(amp, w, phase, strict=True))
    ddf = sum(-a * wi**2 * np.cos(wi * t + p) for a, wi, p in zip(amp, w, phase, strict=True))
    values = synthesize(coefficients(f, ks), ks, N, TS)
    assert np.allclose(values[0], f, atol=1e-12)
    assert np.allclose(values[1], df, atol=1e-9)
    assert np.allclose(values[2], ddf, atol=1e-7)


@pytest.mark.parametrize("share, fast_lag", [(0.0, 0.0), (0.169, 0.0309)])
def test_plant_response_matches_scipy_frequency_response(share, fast_lag):
    h, g, fn, zeta, gain, delay = 0.26, 9.81, 1.719, 0.235, 1.232, 0.02
    w = np.array([2.0, 8.7, 17.5, 30.0])
    wn = 2 * math.pi * fn
    # (1 - (h/g) s^2) K [a / (T_f s + 1) + (1 - a) wn^2 / (s^2 + 2 zeta wn s + wn^2)] e^{-s T}
    mode_den = [1.0, 2 * zeta * wn, wn**2]
    fast_den = [fast_lag, 1.0]
    num = np.polyadd(share * np.array(mode_den), np.polymul([(1 - share) * wn**2], fast_den))
    num = np.polymul(np.polymul([-h / g, 0.0, 1.0], [gain]), num)
    _, resp = signal.freqs(num, np.polymul(mode_den, fast_den), worN=w)
    expected = resp * np.exp(-1j * w * delay)
    model = SecondOrderDelay(fn, zeta, gain, delay, fast_share=share, fast_lag_s=fast_lag)
    assert np.allclose(plant_response(w, h, g, model), expected)


def test_measured_local_is_the_zmp_in_the_mirrored_foot_frame():
    foot = np.array([0.3, -0.05, 0.0])
    yaw = 0.4
    point = foot[:2] + np.array([math.cos(yaw), math.sin(yaw)]) * 0.02  # 2 cm ahead of the foot
    assert np.allclose(measured_local(point, foot, yaw, -1.0), [0.02, 0.0], atol=1e-12)
    side = foot[:2] + np.array([-math.sin(yaw), math.cos(yaw)]) * 0.01  # 1 cm to its left
    assert np.allclose(measured_local(side, foot, yaw, -1.0), [0.0, -0.01], atol=1e-12)


def _phase(step: int, b: int, yaw: float = 0.0) -> StepPhase:
    side = "left" if step % 2 else "right"
    sign = 1.0 if side == "left" else -1.0
    return StepPhase(step, b, 6, 30, side, sign, 0.05 * step, 0.05 * sign, yaw)


def _simulate(cfg: RepetitiveConfig, plant: PlantConfig, true_plant: PlantConfig, steps: int):
    """A periodic plant in the frequency domain: the ZMP error of each step is a fixed
    disturbance plus the true plant's response to the applied offset (per harmonic). Returns
    the per-step RMS error (local, both axes)."""
    rep = RepetitiveCorrection(cfg, plant, 0.26, 9.81, TS)
    rng = np.random.default_rng(0)
    ks = {ax: harmonics(N, TS, cfg.max_hz, ax == "y") for ax in "xy"}
    dist = {ax: (rng.normal(size=len(ks[ax])) + 1j * rng.normal(size=len(ks[ax]))) * 4e-3
            for ax in "xy"}  # fmt: skip
    true = {
        ax: plant_response(2 * math.pi * ks[ax] / (N * TS), 0.26, 9.81, plant_model(true_plant, ax))
        for ax in "xy"
    }
    rms = []
    for s in range(1, steps + 1):
        # as in the engine, the previous step is learned from when this one's data begins
        first = _phase(s, 0)
        rep.record(s * 1000, (first.x, first.y), first)
        rep.observe(s * 1000, np.zeros(2), valid=True)  # overwritten below
        sign = first.sign  # yaw 0: the local frame is the world's, y mirrored
        applied = np.array([rep.offset(_phase(s, b))[:, 0] for b in range(N)])  # (N, 2) world
        local = applied * (1.0, sign)
        err = np.zeros((N, 2))
        for a, ax in enumerate("xy"):
            c = coefficients(local[:, a], ks[ax])
            err[:, a] = synthesize(dist[ax] + true[ax] * c, ks[ax], N, TS)[0]
        rms.append(float(np.sqrt(np.mean(err**2))))
        for b in range(N):
            ph = _phase(s, b)
            k = s * 1000 + b
            rep.record(k, (ph.x, ph.y), ph)
            rep.observe(k, err[b], valid=True)
    return rep, rms


def test_learning_cancels_a_periodic_error_with_a_model_phase_error():
    """The robot's plant differs from the learner's model (the default ``[plant]`` mode: the
    robot's mode 20 % lower in x, 18 % higher in y, other damping and gain, a 10 ms delay the
    model does not have): the error still falls below 10 % of the first step's in 25 steps."""
    cfg = RepetitiveConfig(enabled=True, leak=0.0)  # pure learning; the leak: below
    model = PlantConfig()  # the defaults: identified on the simulated NAO
    robot = PlantConfig(
        mode_hz=1.4, damping=0.3, dc_gain=1.3, delay_s=0.01, fast_share=0.0,
        mode_hz_y=4.3, damping_y=0.35, dc_gain_y=1.04, delay_s_y=0.01, fast_share_y=0.0,
    )  # fmt: skip
    rep, rms = _simulate(cfg, model, robot, 25)
    assert rms[-1] < 0.1 * rms[0], rms
    assert rep.updates >= 20 and rep.skipped <= 2
    assert max(rep.amplitude()) <= cfg.limit_m + 1e-12
    # the default leak (0.1) trades part of that for forgetting: a fixed point, still < 40 %
    _, leaky = _simulate(RepetitiveConfig(enabled=True), model, robot, 25)
    assert 0.1 * rms[0] < leaky[-1] < 0.4 * leaky[0] and abs(leaky[-1] - leaky[-2]) < 1e-4


def test_a_step_beyond_the_gate_is_not_learned():
    cfg = RepetitiveConfig(enabled=True, gate_m=0.05)
    rep = RepetitiveCorrection(cfg, PlantConfig(delay_s=0.0), 0.26, 9.81, TS)
    for s in (1, 2, 3):
        for b in range(N):
            ph = _phase(s, b)
            rep.record(s * 100 + b, (ph.x, ph.y), ph)
            error = (0.08 if (s == 2 and b == 10) else 0.01, 0.0)  # a push in step 2
            rep.observe(s * 100 + b, error)
    assert rep.updates == 1 and rep.skipped == 1  # step 1 learned, step 2 gated (3 unfinished)


def _late_rmse(log: dict, first_step: int, last_step: int) -> np.ndarray:
    from zmpwalk.engine.metrics import reference_at  # the metrics' own alignment

    step = np.asarray(log["step"])
    rows = (step >= first_step) & (step <= last_step)
    t = np.asarray(log["t"])
    ref = np.stack([log["zmp_ref_feet_x"], log["zmp_ref_feet_y"]], axis=1)
    ref_at_truth = reference_at(t, ref, np.asarray(log["t_truth"]))
    err = np.stack([log["zmp_true_x"], log["zmp_true_y"]], axis=1) - ref_at_truth
    err = err[rows]
    err = err[np.all(np.isfinite(err), axis=1)]
    return np.sqrt(np.mean(err**2, axis=0))


@pytest.mark.slow
def test_the_learned_correction_reduces_the_walks_tracking_error(tmp_path):
    """16 steps at 0.14 m/s (constrained LMPC, realistic sensors): over steps 10-14 the true
    ZMP tracks the reference at least 30 % better in x and no worse in y than without."""
    from zmpwalk.config import config_from_mapping
    from zmpwalk.engine.run import run_walk
    from zmpwalk.engine.runlog import read_log

    plant = dict(mode_hz=1.754, damping=0.272, dc_gain=1.218, delay_s=0.0, mode_hz_y=3.641,
                 damping_y=0.402, dc_gain_y=1.07, delay_s_y=0.0)  # fmt: skip
    results = {}
    for enabled in (False, True):
        cfg = config_from_mapping({
            "engine": {"controller": "lmpc-constrained", "speed": 0.14, "steps": 16},
            "plant": plant, "repetitive": {"enabled": enabled},
        })  # fmt: skip
        out = tmp_path / f"rep-{enabled}"
        metrics = run_walk(cfg, out, progress=False, plots=False)
        assert metrics["outcome"] == "completed"
        log = read_log(out / "log.csv")
        results[enabled] = (_late_rmse(log, 10, 14), log)
    off, on = results[False][0], results[True][0]
    assert on[0] <= 0.7 * off[0], (on, off)
    assert on[1] <= 1.0 * off[1], (on, off)
    offsets = results[True][1]
    assert np.nanmax(np.abs(offsets["com_offset_x"])) > 1e-3  # it did act
    assert np.all(results[False][1]["com_offset_x"] == 0.0)
