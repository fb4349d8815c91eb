"""Closed-loop walks of the simulated NAO with realistic sensors, checked by their outcome."""

import numpy as np
import pytest

from zmpwalk.cli import main
from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.run import run_walk
from zmpwalk.engine.runlog import read_log
from zmpwalk.sim.mujoco.disturbances import parse_push

pytestmark = pytest.mark.slow


def _cfg(**engine) -> Config:
    data = config_to_mapping(Config())  # defaults: realistic sensors, FSR delay 5, bias on
    data["engine"].update(engine)
    return config_from_mapping(data)


@pytest.mark.parametrize(
    "controller, speed", [("preview", 0.14), ("lmpc", 0.14), ("lmpc-constrained", 0.21)]
)
def test_straight_walk_of_ten_steps(tmp_path, controller, speed):
    cfg = _cfg(controller=controller, speed=speed, steps=10)
    m = run_walk(cfg, tmp_path, progress=False)
    assert not m["fell"]
    assert m["steps_completed"] == 10
    # nine steps follow the command, the first gait.start_ramp_steps of them ramped up (step j:
    # (j + 1) / (n + 1) of it) and the last gait.stop_ramp_steps ramped down (the j-th from the
    # end j / (n_stop + 1)), the tenth closes the feet
    n, n_stop = cfg.gait.start_ramp_steps, cfg.gait.stop_ramp_steps
    shares = [min(1, (j + 1) / (n + 1)) * min(1, (9 - j) / (n_stop + 1)) for j in range(9)]
    steps = sum(shares)
    planned = steps * speed * cfg.gait.step_period_s
    assert m["forward_distance_m"] > 0.85 * planned
    assert m["mean_speed_mps"] > 0.85 * speed * steps / 9
    # tracking in the feet's frame, and the true ZMP stays in the true support polygon
    assert m["zmp_rmse_m"]["x"] < 0.05 and m["zmp_rmse_m"]["y"] < 0.06
    assert m["zmp_outside_support_fraction"] < 0.02


def test_turning_walk(tmp_path):
    cfg = _cfg(controller="lmpc-constrained", speed=0.0, steps=8, turn=0.3)
    m = run_walk(cfg, tmp_path, progress=False)
    assert not m["fell"] and m["steps_completed"] == 8


def test_sideways_walk_of_twenty_steps_does_not_build_up_a_rocking(tmp_path):
    """The 20-step sideways acceptance walk on sensor seed 1 checks for a rocking that builds
    up: an estimate feedback that drives a limit cycle at the gait's two-step period grows the
    deviation step after step until the torso rocks and the walk falls. The default walk ends
    standing, the torso within 0.03 rad and the lateral ZMP within 8 mm RMS."""
    data = config_to_mapping(Config())
    data["engine"].update(controller="lmpc-constrained", speed=0.0, lateral=0.05, steps=20)
    data["sensors"]["seed"] = 1
    cfg = config_from_mapping(data)
    m = run_walk(cfg, tmp_path, progress=False)
    assert not m["fell"] and m["steps_completed"] == 20
    # it moved sideways, to the left (19 steps follow the command, the last closes the feet)
    assert m["distance_m"] > 0.6 * 19 * 0.05 * cfg.gait.step_period_s
    tilt = read_log(tmp_path / "log.csv")["torso_tilt"]
    assert np.nanmax(tilt) < 0.2
    assert m["zmp_rmse_m"]["y"] < 0.04


def test_a_hard_push_is_a_clean_fall(tmp_path):
    out = tmp_path / "fall"
    status = main(
        ["walk", "--steps", "6", "--push", "1.0,0,60,0.2", "--out", str(out), "--no-progress",
         "--fail-on-fall"]
    )  # fmt: skip
    import json

    m = json.loads((out / "metrics.json").read_text())
    assert m["fell"] is True and m["fall_time_s"] is not None and status == 1
    assert (out / "log.csv").exists() and (out / "zmp_y.png").exists()


def test_push_during_walk_is_survived(tmp_path):
    cfg = _cfg(controller="lmpc-constrained", speed=0.14, steps=8)
    m = run_walk(cfg, tmp_path, pushes=[parse_push("2.0,0,8,0.1")], progress=False)
    assert not m["fell"] and m["steps_completed"] == 8


def test_standing_bias_estimate_converges_to_the_injected_bias(tmp_path):
    """Standing, the cart-table model is exact, so the observer's bias state (eqs. 37-39) must
    find the bias the sensor model injected (here 1 cm / 2 mm, larger than the defaults),
    through the 50 ms FSR delay and the noise, within 1 mm."""
    data = config_to_mapping(Config())
    data["engine"].update(controller="lmpc-constrained", speed=0.0, steps=1)
    data["gait"].update(initial_stand_s=6.0)
    data["sensors"].update(zmp_bias_left=[0.010, 0.008], zmp_bias_right=[0.010, -0.004])
    cfg = config_from_mapping(data)
    m = run_walk(cfg, tmp_path, progress=False)
    assert not m["fell"]
    log = read_log(tmp_path / "log.csv")
    t = np.asarray(log["t"], float)
    late = (t > 4.0) & (t < 6.0)  # standing, 2.5 bias time constants after the start
    for axis, injected in (("x", 0.010), ("y", 0.002)):
        true = np.asarray(log[f"bias_true_{axis}"], float)[late]
        est = np.asarray(log[f"bias_est_{axis}"], float)[late]
        assert abs(true.mean() - injected) < 5e-4  # equal feet loads: the feet's mean bias
        assert abs(est.mean() - true.mean()) < 1e-3


@pytest.mark.parametrize("controller", ["preview", "lmpc-constrained"])
def test_without_the_delay_filter_and_the_bias_state_the_same_walk_tracks_worse(
    tmp_path, controller
):
    """The estimation ablation on the robot, in a loop where the estimate drives the controllers
    directly: they act on 5 % of the estimated deviation (the balance layer off) on the open-loop
    plan (not re-anchored on the measured feet), without the swing frame blend, the ankle
    damping, the repetitive correction, the start and stop ramps and the inward ZMP reference:
    the same 10-step walk (same sensor seed) with the FSR-delay filter and the bias state
    switched off tracks the reference worse (measured: y RMSE +22-24 %, x +9-10 %). With the
    balance layer they matter less (docs/design/estimation.md, "The estimate matters in the
    walk"); tests/test_balance_walk.py checks that the estimate matters there."""
    rmse = {}
    for name, est in (("full", {}), ("off", {"delay_filter": False, "bias_state": False})):
        data = config_to_mapping(Config())
        data["engine"].update(controller=controller, speed=0.14, steps=10, feedback_gain=0.05)
        data["engine"]["anchor_on_odometry"] = False
        data["engine"]["swing_frame_blend"] = (0.0, 0.0)  # the swing frame switched at once
        data["engine"]["stabilizer_gyro"] = (0.0, 0.0)  # no ankle damping
        data["balance"]["enabled"] = False
        data["repetitive"]["enabled"] = False  # nor the learned correction
        data["gait"]["start_ramp_steps"] = 0  # nor the start ramp
        data["gait"]["stop_ramp_steps"] = 0  # nor the stop ramp
        data["gait"]["zmp_offset_y"] = 0.0  # nor the inward ZMP reference
        data["estimation"].update(est)
        m = run_walk(config_from_mapping(data), tmp_path / name, progress=False)
        assert not m["fell"]
        rmse[name] = m["zmp_rmse_m"]
    assert rmse["off"]["y"] > 1.1 * rmse["full"]["y"]
    assert rmse["off"]["x"] > rmse["full"]["x"]


def test_ideal_sensors_walk_on_an_estimator_designed_for_no_fsr_delay(tmp_path):
    """The default walk (0.21 m/s, 30 steps) on ideal sensors: the simulator designs the
    estimator for their FSR delay (none) and the walk completes. Designed for the realistic
    profile's 5 samples against FSRs without delay (the realistic profile with
    ``sensors.fsr_delay_samples = 0``, which keeps the configured design), the same walk falls:
    the repetitive correction's harmonics above ~5 Hz are learned 50 ms off and grow
    (docs/design/walking.md, "The FSR delay the estimator assumes")."""
    data = config_to_mapping(Config())
    data["engine"]["steps"] = 30
    data["sensors"]["profile"] = "ideal"
    m = run_walk(config_from_mapping(data), tmp_path / "ideal", progress=False, plots=False)
    assert not m["fell"] and m["steps_completed"] == 30
    assert m["config"]["estimation"]["fsr_delay_samples"] == 0
