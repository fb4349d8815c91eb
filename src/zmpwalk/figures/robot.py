"""The paper's robot figures (11-14) made from real runs of the simulated NAO.

Each figure runs :func:`zmpwalk.engine.run.run_walk` (its full run folder, with ``log.csv``,
``metrics.json`` and the standard plots, is kept under ``<out>/runs/<figure>``) and draws the
paper's view of it:

- Fig. 11: y-axis response of a 30-step straight walk at 0.14 m/s with preview control and the
  inverse system, realistic sensors (FSR delay 50 ms, noise, per-foot ZMP bias).
- Fig. 12: the same walk with constrained Laguerre LMPC.
- Fig. 13: the ZMP bias estimated by the augmented observer (eqs. 37-39) during the Fig. 12 walk,
  against the sensor model's per-foot bias; plus the ablation of the estimation stages (delay
  filter and bias state off) on the same walk.
- Fig. 14: x-axis response of constrained LMPC holding a standing NAO under a constant push, with
  the ZMP constraint (the foot rectangle around the reference).

The true ZMP and CoM are drawn in the feet's frame (the legged-odometry frame the estimator
works in; the open-loop plan does not move when a foot slips), as in ``zmp_x.png``/``zmp_y.png``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.plots import plot_bias, plot_zmp_axis
from zmpwalk.engine.record import COL
from zmpwalk.engine.run import run_walk
from zmpwalk.engine.runlog import read_log
from zmpwalk.nao.disturbances import constant_push

__all__ = ["make_fig11", "make_fig12", "make_fig13", "make_fig14", "walk_config"]

STRAIGHT_SPEED = 0.14  # the paper's 30-step comparison (section VII)
FIG14_PUSH_N = 6.0
FIG14_PUSH_START_S = 1.0
FIG14_STAND_S = 5.0  # the plan's standing phase; its closing step in place comes after


def walk_config(controller: str, **engine) -> Config:
    """The default configuration with a controller and engine overrides (30 steps, 0.14 m/s)."""
    base = config_to_mapping(Config())
    base["engine"].update({"controller": controller, "speed": STRAIGHT_SPEED, "steps": 30})
    base["engine"].update(engine)
    return config_from_mapping(base)


def _summary(m: dict) -> dict:
    keys = ("fell", "fall_time_s", "steps_completed", "mean_speed_mps", "zmp_rmse_m",
            "zmp_max_error_m", "zmp_outside_support_fraction", "max_abs_jerk",
            "bias_estimate_m", "bias_injected_m", "bias_error_m")  # fmt: skip
    return {k: m.get(k) for k in keys}


def _run(out: Path, name: str, cfg: Config, pushes=()) -> tuple[dict, dict]:
    folder = out / "runs" / name
    metrics = run_walk(cfg, folder, pushes=pushes, progress=False, overwrite=True)  # figures own it
    return metrics, read_log(folder / "log.csv")


def _walk_figure(out: Path, name: str, controller: str, label: str) -> dict:
    cfg = walk_config(controller)
    metrics, log = _run(out, name, cfg)
    plot_zmp_axis(
        out / f"{name}.png",
        log,
        "y",
        title=f"{label}: y-axis response, 30 steps at {STRAIGHT_SPEED} m/s, realistic sensors",
        fall_time=metrics.get("fall_time_s"),
    )
    return _summary(metrics)


def make_fig11(out: Path) -> dict:
    """Fig. 11: preview control with the inverse system on the simulated NAO (y axis)."""
    return _walk_figure(Path(out), "fig11", "preview", "Preview control + inverse system")


def make_fig12(out: Path) -> dict:
    """Fig. 12: constrained Laguerre LMPC on the simulated NAO (y axis)."""
    return _walk_figure(Path(out), "fig12", "lmpc-constrained", "Constrained Laguerre LMPC")


def _tail(log: dict, names: tuple[str, str], window) -> np.ndarray:
    return np.nanmean(np.column_stack([log[n] for n in names]).astype(float)[window], axis=0)


def make_fig13(out: Path) -> dict:
    """Fig. 13: the estimated ZMP bias; and the ablation of the estimation stages.

    The bias estimate is compared with the bias the sensor model injected (``bias_true``,
    load-weighted foot biases) over the last 2 s. While walking the estimate also holds the
    cart-table model's mean error, so the same walk is run again without injected bias (same
    seed): the difference of the two estimates is what the observer attributed to the
    injected bias (``bias_attributed_*``), to compare with the injected one.
    """
    out = Path(out)
    cfg = walk_config("lmpc-constrained")
    metrics, log = _run(out, "fig13", cfg)
    plot_bias(
        out / "fig13.png",
        log,
        title="ZMP bias estimated by the augmented observer (constrained LMPC walk)",
        fall_time=metrics.get("fall_time_s"),
        foot_bias={"left": cfg.sensors.zmp_bias_left, "right": cfg.sensors.zmp_bias_right},
    )
    unbiased = dataclasses.replace(
        cfg, sensors=dataclasses.replace(cfg.sensors, zmp_bias_left=(0.0, 0.0),
                                         zmp_bias_right=(0.0, 0.0)),
    )  # fmt: skip
    metrics0, log0 = _run(out, "fig13-no-injected-bias", unbiased)
    n = min(len(log[COL.t]), len(log0[COL.t]))
    log = {k: np.asarray(v)[:n] for k, v in log.items()}
    log0 = {k: np.asarray(v)[:n] for k, v in log0.items()}
    t = np.asarray(log[COL.t], float)
    windows = {"last_2s": t >= t[-1] - 2.0, "walking": (t > 3.0) & (t < t[-1] - 2.0)}
    result = {"walk": _summary(metrics), "walk_without_injected_bias": _summary(metrics0)}
    errors = []
    for name, window in windows.items():
        est = _tail(log, (COL.bias_est_x, COL.bias_est_y), window)
        est0 = _tail(log0, (COL.bias_est_x, COL.bias_est_y), window)
        injected = _tail(log, (COL.bias_true_x, COL.bias_true_y), window)
        attributed = est - est0
        result[f"bias_estimate_{name}_m"] = {"x": float(est[0]), "y": float(est[1])}
        result[f"bias_injected_{name}_m"] = {"x": float(injected[0]), "y": float(injected[1])}
        result[f"bias_without_injection_{name}_m"] = {"x": float(est0[0]), "y": float(est0[1])}
        result[f"bias_attributed_{name}_m"] = {"x": float(attributed[0]),
                                               "y": float(attributed[1])}  # fmt: skip
        result[f"bias_error_{name}_m"] = float(np.max(np.abs(est - injected)))
        errors.append(float(np.max(np.abs(attributed - injected))))
    result["bias_attribution_error_m"] = max(errors)
    # ablation: the same walk with the delay filter and the bias state switched off
    ablations = {
        "no_delay_filter": {"delay_filter": False},
        "no_bias_state": {"bias_state": False},
        "no_delay_filter_no_bias_state": {"delay_filter": False, "bias_state": False},
    }
    result["ablation"] = {}
    for key, change in ablations.items():
        c = dataclasses.replace(cfg, estimation=dataclasses.replace(cfg.estimation, **change))
        m, _ = _run(out, f"fig13-{key}", c)
        result["ablation"][key] = _summary(m)
    return result


def make_fig14(out: Path) -> dict:
    """Fig. 14: constrained LMPC, standing NAO under a constant push (x axis, with bounds)."""
    out = Path(out)
    base = config_to_mapping(Config())
    base["engine"].update({"controller": "lmpc-constrained", "speed": 0.0, "steps": 1})
    base["gait"].update({"initial_stand_s": FIG14_STAND_S})
    cfg = config_from_mapping(base)
    push = constant_push((FIG14_PUSH_N, 0.0, 0.0), start=FIG14_PUSH_START_S)
    metrics, log = _run(out, "fig14", cfg, pushes=[push])
    half = cfg.lmpc.foot_size[0] / 2
    from matplotlib.figure import Figure

    keep = np.asarray(log[COL.t], float) < FIG14_STAND_S  # standing only
    log = {k: np.asarray(v)[keep] for k, v in log.items()}
    t = np.asarray(log[COL.t], float)
    t_truth = np.asarray(log[COL.t_truth], float)
    ref = np.asarray(log[COL.zmp_ref_x], float)
    drift = np.asarray(log[COL.zmp_ref_feet_x], float) - ref
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    for ax in (top, bottom):
        ax.axvspan(FIG14_PUSH_START_S, t[-1], color="0.94", zorder=0, lw=0)
        ax.grid(True, color="0.88", lw=0.5)
        ax.spines[["top", "right"]].set_visible(False)
    top.fill_between(t, ref - half, ref + half, color="tab:orange", alpha=0.12, lw=0)
    top.plot(t, ref + half, color="tab:orange", lw=1.0, label="ZMP constraint (foot rectangle)")
    top.plot(t, ref - half, color="tab:orange", lw=1.0)
    top.plot(t, ref, "k--", lw=1.2, label="reference ZMP")
    top.plot(t_truth, np.asarray(log[COL.zmp_true_x], float) - drift, color="tab:red", lw=1.0,
             label="true ZMP (feet frame)")  # fmt: skip
    top.plot(t, log[COL.zmp_est_x], color="tab:green", lw=1.0, label="estimated ZMP")
    top.plot(t_truth, np.asarray(log[COL.com_true_x], float) - drift, color="tab:blue", lw=1.6,
             label="true CoM (feet frame)")  # fmt: skip
    top.set_ylabel("x [m]")
    top.set_title(
        f"Constrained LMPC, standing NAO, constant push of {FIG14_PUSH_N:g} N forward from "
        f"{FIG14_PUSH_START_S:g} s (shaded)",
        fontsize=10,
    )
    top.legend(fontsize=8, ncol=3, loc="lower left")
    bottom.plot(t, log[COL.jerk_x], color="black", lw=0.9)
    bottom.set_ylabel("jerk u$_x$ [m/s$^3$]")
    bottom.set_xlabel("time [s]")
    fig.savefig(out / "fig14.png", dpi=110)
    pushed = t >= FIG14_PUSH_START_S
    est_err = np.asarray(log[COL.zmp_est_x], float)[pushed] - ref[pushed]
    true_err = (np.asarray(log[COL.zmp_true_x], float) - drift - ref)[pushed]
    active = np.asarray(log[COL.qp_active], float)[pushed]
    return {
        "max_true_zmp_error_m": float(np.nanmax(np.abs(true_err))),
        "estimated_bias_end_m": float(np.asarray(log[COL.bias_est_x], float)[-1]),
        **_summary(metrics),
        "push_n": FIG14_PUSH_N,
        "constraint_half_length_m": half,
        "max_estimated_zmp_error_m": float(np.nanmax(np.abs(est_err))),
        "ticks_with_active_constraints": int(np.sum(active > 0)),
        "ticks_pushed": int(pushed.sum()),
        "qp_status_counts": metrics.get("qp_status_counts"),
    }
