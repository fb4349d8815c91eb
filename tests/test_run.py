"""The walk harness (zmpwalk.engine.run.run_walk): files, metrics keys, log, crash handling.

These tests check the harness, not the walking: the robot may or may not fall.
"""

import json
import math

import numpy as np
import pytest

from zmpwalk.config import config_from_mapping, config_to_mapping
from zmpwalk.engine.run import RUN_LOG_COLUMNS, new_run_dir, run_walk
from zmpwalk.engine.runlog import read_log
from zmpwalk.engine.walk import WalkEngine

SHORT = {"engine": {"steps": 2, "controller": "preview"}, "sensors": {"profile": "ideal"}}

NUMBER = (int, float)
XY = {"zmp_rmse_m", "max_abs_jerk", "bias_estimate_m"}
REQUIRED = {
    "fell": bool, "fall_time_s": (float, type(None)), "steps_completed": int,
    "distance_m": float, "forward_distance_m": float, "mean_speed_mps": (float, type(None)),
    "zmp_max_error_m": float, "zmp_outside_support_fraction": float,
    "realtime_factor": float, "duration_s": float, "clipped_commands": list,
    "pushes": list, "ik_clipped_ticks": int, "ticks": int, "config": dict,
}  # fmt: skip


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk") / "run"
    cfg = config_from_mapping(SHORT)
    metrics = run_walk(cfg, out, progress=False)
    return cfg, out, metrics


@pytest.mark.slow
def test_a_short_walk_writes_every_file(short_run):
    _, out, metrics = short_run
    for name in ("metrics.json", "log.csv", "zmp_x.png", "zmp_y.png", "bias.png"):
        assert (out / name).is_file(), name
    for name in ("zmp_x.png", "zmp_y.png", "bias.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert not (out / "walk.mp4").exists()
    assert json.loads((out / "metrics.json").read_text()) == metrics
    assert set(metrics["files"].values()) == {p.name for p in out.iterdir()}


@pytest.mark.slow
def test_metrics_have_every_key_with_its_type(short_run):
    cfg, _, metrics = short_run
    for key, kind in REQUIRED.items():
        assert isinstance(metrics[key], kind), (key, metrics[key])
    for key in XY:
        assert set(metrics[key]) == {"x", "y"} and all(
            isinstance(v, NUMBER) for v in metrics[key].values()
        ), key
    for key in ("controller_step_us", "engine_tick_us"):
        assert metrics[key]["median"] > 0 and metrics[key]["p99"] >= metrics[key]["median"]
    assert metrics["commanded"] == {"vx": cfg.engine.speed, "vy": 0.0, "wz": 0.0}
    from zmpwalk.backends import SimBackend

    # the configuration that ran: the simulator designs the estimator for its ideal sensors
    assert metrics["config"] == config_to_mapping(SimBackend().design(cfg))
    assert metrics["qp"] is None  # preview control has no QP
    assert (metrics["fall_time_s"] is None) == (not metrics["fell"])
    assert 0 <= metrics["steps_completed"] <= 2
    assert 0.0 <= metrics["zmp_outside_support_fraction"] <= 1.0
    assert "error" not in metrics


@pytest.mark.slow
def test_the_log_has_a_row_per_tick_and_agrees_with_the_metrics(short_run):
    cfg, out, metrics = short_run
    log = read_log(out / "log.csv")
    assert tuple(log) == RUN_LOG_COLUMNS
    n = len(log["t"])
    ts = cfg.model.ts
    assert n == metrics["ticks"] == round(metrics["duration_s"] / ts)
    assert np.allclose(log["t"], np.arange(n) * ts)
    assert np.allclose(log["t_truth"], log["t"] + ts)
    if metrics["fell"]:
        assert metrics["duration_s"] == pytest.approx(metrics["fall_time_s"])
    else:
        assert n == round(metrics["planned_duration_s"] / ts)
    # the metrics recomputed from the file (upright rows, in contact)
    upright = log["t_truth"] < (metrics["fall_time_s"] or math.inf) - 1e-9
    # the true ZMP of row k (at t_truth = t + ts) against the reference of row k + 1: in the
    # world (zmp_rmse_world_m) and carried with the true feet's drift (zmp_rmse_m)
    for ref, key in (("zmp_ref", "zmp_rmse_world_m"), ("zmp_ref_feet", "zmp_rmse_m")):
        err = np.column_stack(
            [
                log["zmp_true_x"][:-1] - log[f"{ref}_x"][1:],
                log["zmp_true_y"][:-1] - log[f"{ref}_y"][1:],
            ]
        )[upright[:-1]]
        err = err[np.all(np.isfinite(err), axis=1)]
        assert metrics[key]["x"] == pytest.approx(np.sqrt(np.mean(err[:, 0] ** 2)), rel=1e-6)
    # the drift-carried reference: planned reference + mean (true - planned) of the feet down
    phase = log["phase"].astype(int)
    left = log["foot_left_x"] - log["plan_left_x"]
    right = log["foot_right_x"] - log["plan_right_x"]
    shift = np.where(phase == 0, 0.5 * (left + right), np.where(phase == 1, left, right))
    np.testing.assert_allclose(log["zmp_ref_feet_x"], log["zmp_ref_x"] + shift, atol=1e-8)
    outside = log["zmp_outside"][upright]
    outside = outside[np.isfinite(outside)]
    assert metrics["zmp_outside_support_fraction"] == pytest.approx(outside.mean())
    com = np.column_stack([log["com_true_x"], log["com_true_y"]])
    assert metrics["distance_m"] == pytest.approx(np.linalg.norm(com[-1] - com[0]), rel=1e-6)
    # the outside flag agrees with the distance column
    both = np.isfinite(log["zmp_outside_m"])
    assert np.array_equal(log["zmp_outside"][both] == 1.0, log["zmp_outside_m"][both] > 0.001)


@pytest.mark.slow
def test_a_crash_leaves_a_flushed_log_and_metrics_with_the_error(tmp_path, monkeypatch):
    crash_at = 80  # during the initial double support: before any fall
    on_disk = {}
    original = WalkEngine.tick

    def tick(self):
        if self.k == crash_at:
            with (tmp_path / "crash" / "log.csv").open() as fh:
                on_disk["rows"] = sum(1 for _ in fh) - 1  # flushed while running
            raise RuntimeError("simulated crash")
        return original(self)

    monkeypatch.setattr(WalkEngine, "tick", tick)
    cfg = config_from_mapping(
        {
            "engine": {"steps": 2, "controller": "lmpc-constrained", "fall_stop": False},
            "sensors": {"profile": "ideal"},
        }
    )
    with pytest.raises(RuntimeError, match="simulated crash"):
        run_walk(cfg, tmp_path / "crash", progress=False)
    assert crash_at - 50 < on_disk["rows"] <= crash_at
    log = read_log(tmp_path / "crash" / "log.csv")
    assert len(log["t"]) == crash_at
    metrics = json.loads((tmp_path / "crash" / "metrics.json").read_text())
    assert metrics["error"] == "RuntimeError: simulated crash"
    assert metrics["ticks"] == crash_at
    assert isinstance(metrics["qp"], dict) and metrics["qp"]["ticks"] == crash_at
    assert (tmp_path / "crash" / "zmp_y.png").is_file()


def test_bad_arguments_fail_before_any_simulation(tmp_path):
    cfg = config_from_mapping(SHORT)
    with pytest.raises(ValueError, match="cfg"):
        run_walk({"engine": {}}, tmp_path / "x")
    with pytest.raises(ValueError, match="Push"):
        run_walk(cfg, tmp_path / "x", pushes=["1,2,3,4"])
    (tmp_path / "file").write_text("")
    with pytest.raises(OSError, match="not a folder"):  # the environment's (exit 4), not input
        run_walk(cfg, tmp_path / "file")
    assert not (tmp_path / "x").exists()


def test_new_run_dir_does_not_reuse_a_folder(tmp_path):
    first = new_run_dir("walk", tmp_path)
    assert first.parent == tmp_path and first.name.startswith("walk-")
    first.mkdir()
    second = new_run_dir("walk", tmp_path)
    assert second != first and not second.exists()


def test_the_simulator_designs_the_estimator_for_ideal_sensors_only():
    """SimBackend.design: ideal FSRs have no delay, the estimator is designed for none; the
    realistic profile and a real robot keep the configured design."""
    from zmpwalk.backends import LolaBackend, SimBackend
    from zmpwalk.config import Config

    data = config_to_mapping(Config())
    data["sensors"]["profile"] = "ideal"
    ideal = config_from_mapping(data)
    assert SimBackend().design(ideal).estimation.fsr_delay_samples == 0
    assert SimBackend().design(ideal).sensors == ideal.sensors
    assert LolaBackend("").design(ideal) == ideal
    data["sensors"]["profile"] = "realistic"
    data["sensors"]["fsr_delay_samples"] = 0
    realistic = config_from_mapping(data)
    assert SimBackend().design(realistic) == realistic
