"""zmpwalk identify: the model, the fits and the direct step reading against independent
computations, the experiment's safety, and the command end to end on the simulated NAO."""

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from zmpwalk.cli import main
from zmpwalk.config import Config, ConfigError, config_from_mapping, load_config
from zmpwalk.identify.config import IdentifyConfig
from zmpwalk.identify.experiment import Recording, axis_schedule
from zmpwalk.identify.fit import fit_frequency_domain, fit_time_domain, step_reading
from zmpwalk.identify.model import SecondOrderDelay
from zmpwalk.model.config import PlantConfig

DT = 0.01
PLANT = SecondOrderDelay(mode_hz=1.7, damping=0.25, dc_gain=1.2, delay_s=0.037)
# with a fast share beside the mode (eq. P1), as identified on the forward axis
PLANT_FAST = SecondOrderDelay(mode_hz=1.7, damping=0.22, dc_gain=1.2, delay_s=0.012,
                              fast_share=0.18, fast_lag_s=0.03)  # fmt: skip


def _transfer(mode_hz, damping, gain, share=0.0, fast_lag=0.0) -> signal.TransferFunction:
    """``K [a / (T s + 1) + (1 - a) w^2 / (s^2 + 2 z w s + w^2)]`` as one scipy polynomial."""
    w = 2 * math.pi * mode_hz
    mode_den = [1, 2 * damping * w, w**2]
    num = np.polyadd(np.polymul([(1 - share) * gain * w**2], [fast_lag, 1]),
                     np.polymul([share * gain], mode_den))  # fmt: skip
    if share == 0.0:
        return signal.TransferFunction([gain * w**2], mode_den)
    return signal.TransferFunction(num, np.polymul(mode_den, [fast_lag, 1]))


def _lsim(plant: SecondOrderDelay, u: np.ndarray, dt: float, fine: int = 100) -> np.ndarray:
    """Independent reference: scipy's continuous lsim on a grid ``fine`` times finer, the held
    input shifted by the delay on that grid, sampled back at the ticks."""
    sys = _transfer(plant.mode_hz, plant.damping, plant.dc_gain, plant.fast_share,
                    plant.fast_lag_s)  # fmt: skip
    h = dt / fine
    uf = np.repeat(u, fine)
    shift = int(round(plant.delay_s / h))
    uf = np.concatenate([np.zeros(shift), uf[: len(uf) - shift]])
    t = np.arange(len(uf)) * h
    _, y, _ = signal.lsim(sys, uf, t, interp=False)
    return y[::fine]


def _recording(u: np.ndarray, y: np.ndarray, segments) -> Recording:
    n = len(u)
    return Recording(axis="x", dt=DT, t=np.arange(n) * DT, u=u, y=y, y_cross=np.zeros(n),
                     tilt=np.zeros(n), segments=tuple(segments))  # fmt: skip


@pytest.mark.parametrize("plant", [PLANT, PLANT_FAST], ids=["mode", "fast share"])
def test_sampled_model_matches_a_fine_continuous_simulation(plant):
    u = np.zeros(300)
    u[20:] = 0.005
    u[120:] = -0.003
    u[200:230] = np.linspace(0, 0.002, 30)
    np.testing.assert_allclose(plant.simulate(u, DT), _lsim(plant, u, DT), atol=2e-7)


@pytest.mark.parametrize("plant", [PLANT, PLANT_FAST], ids=["mode", "fast share"])
def test_frequency_response_is_the_transform_of_the_impulse_response(plant):
    impulse = np.zeros(4000)
    impulse[0] = 1.0
    g = plant.simulate(impulse, DT)
    f = np.array([0.2, 1.0, 1.7, 3.0])
    dtft = np.array([np.sum(g * np.exp(-2j * np.pi * fk * DT * np.arange(len(g)))) for fk in f])
    np.testing.assert_allclose(plant.frequency_response(f, DT), dtft, rtol=1e-6)
    # the held, sampled model trails the continuous one by half a tick at low frequency
    low = np.angle(plant.frequency_response(np.array([0.05]), DT) /
                   plant.continuous_response(np.array([0.05])))  # fmt: skip
    assert low[0] == pytest.approx(-2 * np.pi * 0.05 * DT / 2, rel=0.05)


def _area_lag(sys: signal.TransferFunction, delay: float, horizon: float = 8.0) -> float:
    """Mean lag [s] from the area between a unit step response and its final value."""
    t = np.linspace(0.0, horizon, 80001)
    _, r = signal.step(sys, T=t)
    return delay + float(np.trapezoid(1.0 - r / r[-1], t))


@pytest.mark.parametrize("plant", [PLANT, PLANT_FAST], ids=["mode", "fast share"])
def test_mean_lag_formula_is_the_area_of_the_step_response(plant):
    sys = _transfer(plant.mode_hz, plant.damping, plant.dc_gain, plant.fast_share,
                    plant.fast_lag_s)  # fmt: skip
    assert plant.lag_s == pytest.approx(_area_lag(sys, plant.delay_s), rel=1e-3)
    cfg = PlantConfig(**plant.as_dict(), mode_hz_y=None, damping_y=None, dc_gain_y=None,
                      delay_s_y=None, fast_share_y=None, fast_lag_s_y=None)  # fmt: skip
    assert cfg.lag_s("x") == pytest.approx(plant.lag_s) and cfg.lag_s("y") == cfg.lag_s("x")


def _synthetic(plant: SecondOrderDelay, noise: float, seed: int = 0) -> Recording:
    sched = axis_schedule(IdentifyConfig(), DT)
    y = _lsim(plant, sched.u, DT)
    y += np.random.default_rng(seed).normal(0.0, noise, len(y))
    return _recording(sched.u, y, sched.segments)


@pytest.mark.parametrize("plant, model, tol", [(PLANT, "plain", 0.03), (PLANT_FAST, "fast", 0.05)],
                         ids=["mode", "fast share"])  # fmt: skip
def test_fits_recover_a_known_plant_from_noisy_data(plant, model, tol):
    rec = _synthetic(plant, noise=1e-4)
    step = step_reading(rec)
    fit = fit_time_domain(rec, step, max_delay_s=0.2, model=model)
    for key, value in plant.as_dict().items():
        assert fit.plant.as_dict()[key] == pytest.approx(value, rel=tol, abs=1e-9), key
    freq = fit_frequency_domain(rec, fit.plant, max_delay_s=0.2)
    for key, value in plant.as_dict().items():
        assert freq.plant.as_dict()[key] == pytest.approx(value, rel=0.08, abs=1e-9), key
    assert fit.fit_percent > 90
    assert fit.plant.lag_s == pytest.approx(plant.lag_s, rel=0.02)


def test_step_reading_of_an_exact_response_matches_the_formulas():
    rec = _synthetic(PLANT, noise=0.0)
    s = step_reading(rec)
    w = 2 * math.pi * PLANT.mode_hz
    wd = w * math.sqrt(1 - PLANT.damping**2)
    assert s.dc_gain == pytest.approx(PLANT.dc_gain, rel=1e-3)
    assert s.mode_hz == pytest.approx(PLANT.mode_hz, rel=0.01)
    assert s.damping == pytest.approx(PLANT.damping, rel=0.02)
    assert s.peak_time_s == pytest.approx(PLANT.delay_s + math.pi / wd, abs=1.5e-3)
    assert s.delay_s == pytest.approx(PLANT.delay_s, abs=2e-3)
    # the area method integrates the 2.5 s hold: a 0.1 % error of the final value (the mode's
    # last wiggle) shifts it by ~2.5 ms
    assert s.lag_s == pytest.approx(PLANT.delay_s + 2 * PLANT.damping / w, abs=3e-3)
    assert PLANT.lag_s == pytest.approx(PLANT.delay_s + 2 * PLANT.damping / w)


def test_schedule_is_bounded_and_starts_and_ends_at_rest():
    icfg = IdentifyConfig()
    sched = axis_schedule(icfg, DT)
    assert np.max(np.abs(sched.u)) == pytest.approx(icfg.step_amplitude)
    assert sched.u[0] == 0.0 and sched.u[-1] == 0.0
    chirp = next(s for s in sched.segments if s.kind == "chirp")
    c = sched.u[chirp.start:chirp.stop]
    assert np.max(np.abs(c)) <= icfg.chirp_amplitude + 1e-12
    assert np.max(np.abs(np.diff(c))) < 0.3 * icfg.chirp_amplitude  # tapered: no jumps
    assert [s.size for s in sched.segments if s.kind == "step"] == pytest.approx(
        [0.005, -0.005, -0.005, 0.005]
    )


@pytest.mark.parametrize(
    "table, match",
    [({"chirp_f0_hz": 1.5, "chirp_f1_hz": 1.0}, "identify.chirp_f1_hz"),
     ({"step_amplitude": 0.05}, r"identify.step_amplitude = 0.05 is out of range"),
     ({"axes": "z"}, "identify.axes")],
)  # fmt: skip
def test_bad_identify_config_is_a_clear_error(table, match):
    with pytest.raises(ConfigError, match=match):
        config_from_mapping({"identify": table})


def test_identify_aborts_when_the_torso_tilts(tmp_path, capsys):
    cfg = tmp_path / "strict.toml"
    cfg.write_text("[identify]\naxes = \"x\"\ntilt_limit = 0.003\nramp_s = 0.2\nsettle_s = 0.5\n")
    code = main(["identify", "--config", str(cfg), "--out", str(tmp_path / "out")])
    assert code == 1
    err = capsys.readouterr().err
    assert "identification aborted: torso tilt" in err and "identify.tilt_limit" in err
    assert not (tmp_path / "out" / "plant.toml").exists()


def _independent_step_reading(rows: list[dict], axis: str) -> dict:
    """Read the averaged step response from identify.csv without the package's code: peak
    time, the crossings of the final value (half a damped period apart), the decrement from
    the first peak to the first trough."""
    r = [row for row in rows if row["axis"] == axis]
    u = np.array([float(row["u"]) for row in r])
    y = np.array([float(row["y"]) for row in r])
    steps = [k for k in range(1, len(u)) if u[k] != u[k - 1] and r[k]["segment"].startswith("step")]
    n = min(np.diff(steps))
    resp = np.mean([(y[k:k + n] - y[k - 30:k].mean()) / (u[k] - u[k - 1]) for k in steps], axis=0)
    final = resp[-50:].mean()
    d = resp - final
    idx = np.flatnonzero(d[:-1] * d[1:] < 0)
    cross = (idx + d[idx] / (d[idx] - d[idx + 1])) * DT
    k_peak = int(np.argmax(resp[: idx[1]]))
    k_trough = int(np.argmin(resp[idx[1]: idx[2] + 1])) + idx[1]
    a, b, c = resp[k_peak - 1: k_peak + 2]
    t_peak = (k_peak + 0.5 * (a - c) / (a - 2 * b + c)) * DT
    ratio = (resp[k_peak] - final) / (final - resp[k_trough])  # one half period of decay
    zeta = math.log(ratio) / math.sqrt(math.pi**2 + math.log(ratio) ** 2)
    wd = math.pi / np.mean(np.diff(cross[:3]))
    gap = 1.0 - resp / final
    lag = (np.sum(gap) - 0.5 * (gap[0] + gap[-1])) * DT  # trapezoids
    return {"mode_hz": wd / math.sqrt(1 - zeta**2) / (2 * math.pi), "peak_time_s": t_peak,
            "delay_s": t_peak - math.pi / wd, "dc_gain": final, "lag_s": lag}  # fmt: skip


@pytest.fixture(scope="module")
def identified(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("identify")
    assert main(["identify", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_identify_recovers_the_mode_and_lag_of_the_step_response(identified):
    """On both axes the model in plant.toml has the mode frequency and the mean lag of the
    logged step response within 10 %, each computed independently: the reading from
    identify.csv, the model's lag and peak from scipy's step response of its keys."""
    doc = json.loads((identified / "identify.json").read_text())
    plant = load_config(identified / "plant.toml").plant
    with (identified / "identify.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    for axis in ("x", "y"):
        mode, damping, gain, delay = plant.axis(axis)
        share, fast_lag = plant.fast(axis)
        sys = _transfer(mode, damping, gain, share, fast_lag)
        direct = _independent_step_reading(rows, axis)
        assert mode == pytest.approx(direct["mode_hz"], rel=0.10), axis
        assert _area_lag(sys, delay) == pytest.approx(direct["lag_s"], rel=0.10), axis
        t = np.linspace(0.0, 1.0, 10001)
        _, r = signal.step(sys, T=t)
        assert delay + t[np.argmax(r)] == pytest.approx(direct["peak_time_s"], rel=0.10), axis
        assert delay == pytest.approx(direct["delay_s"], abs=0.005), axis  # half a tick
        assert gain == pytest.approx(direct["dc_gain"], rel=0.05), axis
        fits = doc["axes"][axis]
        assert fits["time_domain_fit"]["fit_percent"] > 85
        for other in ("time_domain_fit_plain", "time_domain_fit_with_lead"):
            assert fits["time_domain_fit"]["fit_percent"] >= fits[other]["fit_percent"], other
    # the [plant] defaults are this identified model (seed 0 of the default robot)
    default = PlantConfig()
    for axis in ("x", "y"):
        assert default.lag_s(axis) == pytest.approx(plant.lag_s(axis), rel=0.05), axis
        assert default.axis(axis)[0] == pytest.approx(plant.axis(axis)[0], rel=0.05), axis
    for name in ("identify.png", "identify.csv"):
        assert (identified / name).stat().st_size > 10_000
    # the FSR delay of the default simulated sensors (5 samples), read off the lateral axis
    assert load_config(identified / "plant.toml").estimation.fsr_delay_samples == 5
    assert doc["axes"]["y"]["fsr_delay"]["ticks"] == 5


@pytest.mark.slow
def test_identified_plant_toml_walks(identified, tmp_path):
    out = tmp_path / "walk"
    code = main(["walk", "--config", str(identified / "plant.toml"), "--steps", "4",
                 "--speed", "0.14", "--out", str(out), "--no-progress"])  # fmt: skip
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert not metrics["fell"]
    plant = load_config(identified / "plant.toml").plant
    assert metrics["config"]["plant"]["mode_hz"] == plant.mode_hz


def test_plant_lateral_keys_default_to_the_identified_lateral_model(tmp_path):
    path = tmp_path / "plant.toml"
    path.write_text("[plant]\nmode_hz = 1.75\ndamping = 0.27\nmode_hz_y = 3.6\n")
    plant = load_config(path).plant
    default = PlantConfig()
    assert plant.axis("x") == (1.75, 0.27, default.dc_gain, default.delay_s)
    # an absent _y key is the default robot's lateral value, not the scalar key
    assert plant.axis("y") == (3.6, default.damping_y, default.dc_gain_y, default.delay_s_y)
    assert plant.fast("y") == (default.fast_share_y, default.fast_lag_s_y)
    # None (in code only; TOML has no null) falls back to the scalar key
    same = PlantConfig(mode_hz=1.75, mode_hz_y=None, fast_share_y=None)
    assert same.axis("y")[0] == 1.75 and same.fast("y")[0] == same.fast_share
    with pytest.raises(ConfigError, match=r"plant.damping_y = 4.0 is out of range"):
        config_from_mapping({"plant": {"damping_y": 4.0}})
    with pytest.raises(ConfigError, match=r"plant.fast_share = 1.5 is out of range"):
        config_from_mapping({"plant": {"fast_share": 1.5}})
    with pytest.raises(ValueError, match="axis must be"):
        plant.axis("z")


@pytest.mark.slow
def test_a_plant_toml_sets_the_balance_layers_gain_per_axis_from_its_mean_lag(tmp_path):
    """The balance layer's capture-point gain (B3) is designed per axis on the [plant] model's
    mean lag (eq. P2): a softer robot's identified model (more lag) gives a smaller gain."""
    from zmpwalk.balance.design import dcm_gain
    from zmpwalk.engine.walk import WalkEngine, standing_posture
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    soft = tmp_path / "plant.toml"  # identified on servo_kp 35 (docs/design/identification.md)
    soft.write_text("[plant]\nmode_hz = 1.367\ndamping = 0.288\ndc_gain = 1.364\n"
                    "fast_share = 0.154\nfast_lag_s = 0.0467\nmode_hz_y = 3.018\n"
                    "damping_y = 0.452\nfast_share_y = 0.105\nfast_lag_s_y = 0.0549\n")  # fmt: skip
    gains = {}
    for name, cfg in (("default", Config()), ("soft", load_config(soft))):
        q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
        with MujocoNao(cfg.robot, cfg.sensors, posture=q0) as robot:
            gains[name] = WalkEngine(cfg, robot, q0).balance.gain
        omega = math.sqrt(cfg.model.gravity / cfg.model.com_height)
        for k, axis in enumerate("xy"):
            mode, damping, _, delay = cfg.plant.axis(axis)
            share, fast_lag = cfg.plant.fast(axis)
            lag = _area_lag(_transfer(mode, damping, 1.0, share, fast_lag), delay)
            assert gains[name][k] == pytest.approx(
                dcm_gain(omega, lag, cfg.balance.dcm_damping), rel=1e-3), (name, axis)  # fmt: skip
    assert np.all(gains["soft"] < gains["default"] - 0.05)


@pytest.mark.slow
def test_an_injected_command_delay_shows_in_the_identified_lag():
    """Two command ticks of delay (robot.command_delay_ticks) add 20 ms to the lag that the step
    response shows and that the fitted model carries (lateral axis, steps only)."""
    from zmpwalk.identify.experiment import run_experiments
    from zmpwalk.identify.fit import analyze
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    lags = {}
    for delay in (0, 2):
        cfg = config_from_mapping({
            "robot": {"command_delay_ticks": delay},
            "identify": {"axes": "y", "chirp_amplitude": 0.0, "step_hold_s": 1.5,
                         "settle_s": 1.0, "ramp_s": 0.5},
        })  # fmt: skip
        base = crouch_posture(cfg.model.com_height)
        robot = MujocoNao(cfg.robot, cfg.sensors, posture=base)
        result = analyze(run_experiments(robot, cfg, base)[0], cfg.identify.max_delay_s)
        lags[delay] = (result.step.lag_s, result.time.plant.lag_s)
    measured = lags[2][0] - lags[0][0]
    fitted = lags[2][1] - lags[0][1]
    assert measured == pytest.approx(0.020, rel=0.10)
    assert fitted == pytest.approx(measured, rel=0.10)


@pytest.mark.slow
@pytest.mark.parametrize("profile, delay", [("realistic", 2), ("realistic", 5),
                                            ("realistic", 8), ("ideal", 0)])  # fmt: skip
def test_identify_reads_the_fsr_delay_the_simulated_sensors_have(profile, delay):
    """The FSR delay read off the lateral axis's recording (identify/fsr_delay.py, D1-D2) is
    the one the simulated FSRs were given (``sensors.fsr_delay_samples``; none for the ideal
    profile), with a clear minimum of the residual."""
    from zmpwalk.identify.experiment import run_experiments
    from zmpwalk.identify.fit import analyze
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    cfg = config_from_mapping({
        "sensors": {"profile": profile, "fsr_delay_samples": delay},
        "identify": {"axes": "y"},
    })  # fmt: skip
    base = crouch_posture(cfg.model.com_height)
    robot = MujocoNao(cfg.robot, cfg.sensors, posture=base)
    rec = run_experiments(robot, cfg, base)[0]
    got = analyze(rec, cfg.identify.max_delay_s, cfg.model.com_height / cfg.model.gravity)
    assert got.fsr_delay.ticks == (delay if profile == "realistic" else 0)
    assert got.fsr_delay.contrast > 1.1


def test_fsr_delay_of_a_synthetic_recording_is_the_shift_put_in():
    """(D1-D2) on a made-up recording: a CoM motion, the cart-table ZMP of it shifted by 7
    ticks plus an offset and noise as the FSR reading: the reading is 7; bad arguments are
    clear errors."""
    from zmpwalk.identify.fsr_delay import fsr_delay

    dt, hg, n = 0.01, 0.26 / 9.81, 3000
    t = np.arange(n) * dt
    rng = np.random.default_rng(4)
    c = 0.005 * np.sin(2 * np.pi * 0.7 * t) + 0.002 * np.sin(2 * np.pi * (0.3 + 0.1 * t) * t)
    acc = np.gradient(np.gradient(c, dt), dt)
    p = c - hg * acc
    z = np.concatenate([np.full(7, p[0]), p[:-7]]) + 0.003 + rng.normal(0, 0.0005, n)
    rec = Recording(axis="y", dt=dt, t=t, u=c, y=c + rng.normal(0, 1e-5, n), y_cross=0 * t,
                    tilt=0 * t, segments=(), zmp=z)  # fmt: skip
    got = fsr_delay(rec, hg, 20)
    assert got.ticks == 7 and got.seconds == pytest.approx(0.07)
    assert got.contrast > 1.1
    with pytest.raises(ValueError, match="h_over_g"):
        fsr_delay(rec, -1.0, 20)
    with pytest.raises(ValueError, match="max_ticks"):
        fsr_delay(rec, hg, 0)
    with pytest.raises(ValueError, match="cutoff_hz"):
        fsr_delay(rec, hg, 20, cutoff_hz=80.0)
    assert fsr_delay(dataclasses.replace(rec, zmp=None), hg, 20) is None


def test_identify_rejects_bad_options_before_moving_the_robot(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[identify]\nstep_amplitude = 0.02\n")
    assert main(["identify", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "identify.step_amplitude = 0.02 is out of range" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
