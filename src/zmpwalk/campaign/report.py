"""Reports of a campaign: ``summary.json`` and the plots, from ``DIR/results.parquet``.

- ``summary.json`` (:func:`summarize`): runs, failures, survival rate and tracking statistics
  per controller, per value of every axis (overall and per controller), push survival per
  controller x phase x direction x size, and the survival threshold: per controller, phase
  and direction the largest push size below which (it included) every run stood;
- ``push_survival.png`` (:func:`plot_push_survival`): polar maps, one per controller (rows)
  and gait phase (columns): angle = push direction (0 deg = forward, up; 90 deg = left), radius
  = push size, colour = fraction of runs that did not fall; the black line is the threshold;
- ``distributions.png`` (:func:`plot_distributions`): ZMP RMSE x / y and mean speed over each
  of the other axes, one box per value and controller.

A run "survives" when it has no error and did not fall; statistics are over the runs without
error (fallen ones included: their tracking is that of the upright part).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from zmpwalk.campaign.spec import SweepSpec
from zmpwalk.campaign.store import read_results

__all__ = ["results_frame", "summarize", "write_report", "plot_push_survival", "plot_distributions",
           "survival_threshold", "METRICS"]

METRICS = {"zmp_rmse_m_x": ("ZMP RMSE x [mm]", 1e3), "zmp_rmse_m_y": ("ZMP RMSE y [mm]", 1e3),
           "mean_speed_mps": ("mean speed [m/s]", 1.0)}  # fmt: skip
SIZE_AXES = ("push.impulse_ns", "push.force_n")
MAX_BOX_VALUES = 16


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def results_frame(spec: SweepSpec, out_dir: Path) -> pd.DataFrame:
    """The spec's rows with ``controller`` and ``survived`` columns (other rows left out)."""
    table = read_results(out_dir)
    if table.empty:
        return table
    table = table[table["run_key"].isin({r.key for r in spec.runs})].copy()
    ctrl = table["controller"] if "controller" in table else pd.Series(None, index=table.index)
    if "engine.controller" in table:
        ctrl = ctrl.fillna(table["engine.controller"])
    table["controller"] = ctrl.fillna(spec.base["engine"]["controller"])
    ok = table["error"].isna()
    fell = table["fell"].astype("boolean").fillna(True) if "fell" in table else True
    table["ok"] = ok
    table["survived"] = ok & ~fell
    return table


def _stats(values: pd.Series) -> dict:
    v = pd.to_numeric(values, errors="coerce").dropna().to_numpy(dtype=float)
    if len(v) == 0:
        return {"mean": None, "median": None, "p90": None, "max": None}
    return {"mean": float(np.mean(v)), "median": float(np.median(v)),
            "p90": float(np.percentile(v, 90)), "max": float(np.max(v))}  # fmt: skip


def _group_stats(rows: pd.DataFrame) -> dict:
    done = rows[rows["ok"]]
    out = {
        "runs": int(len(rows)),
        "failed": int((~rows["ok"]).sum()),
        "fell": int(len(done) - done["survived"].sum()),
        "survival_rate": float(done["survived"].mean()) if len(done) else None,
    }
    for name in (*METRICS, "zmp_rmse_continuous_m_x", "zmp_rmse_continuous_m_y",
                 "steps_completed", "max_abs_jerk_x", "max_abs_jerk_y"):  # fmt: skip
        if name in done:
            out[name] = _stats(done[name])
    return out


def _key(value) -> str:
    """A value as a JSON object key (numbers as %g)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, str):
        return value
    return f"{value:g}" if isinstance(value, float) else json.dumps(value)


def _size_axis(spec: SweepSpec) -> str | None:
    return next((a for a in SIZE_AXES if a in spec.axis_names), None)


def survival_threshold(rows: pd.DataFrame, size: str) -> float | None:
    """Largest push size such that every run at that size and below survived (None: not even
    the smallest)."""
    best = None
    for value, group in sorted(rows.groupby(size), key=lambda kv: kv[0]):
        if not group["survived"].all():
            break
        best = float(value)
    return best


def _push_tables(table: pd.DataFrame, spec: SweepSpec) -> tuple[list, dict]:
    size = _size_axis(spec)
    if size is None or "push.direction_deg" not in table:
        return [], {}
    phase = "push.phase" if "push.phase" in table else "push_start_s"
    done = table[table["ok"]]
    cells = []
    for (ctrl, ph, direction, value), g in done.groupby(
        ["controller", phase, "push.direction_deg", size], sort=True
    ):
        cells.append({"controller": ctrl, "phase": _key(ph), "direction_deg": float(direction),
                      size.removeprefix("push."): float(value), "runs": int(len(g)),
                      "survived": int(g["survived"].sum()),
                      "survival_rate": float(g["survived"].mean())})  # fmt: skip
    thresholds: dict = {}
    for (ctrl, ph, direction), g in done.groupby(["controller", phase, "push.direction_deg"]):
        by = thresholds.setdefault(ctrl, {}).setdefault(_key(ph), {})
        by[f"{float(direction):g}"] = survival_threshold(g, size)
    return cells, thresholds


def summarize(table: pd.DataFrame, spec: SweepSpec) -> dict:
    """The content of ``summary.json`` (see the module docstring)."""
    rows = {"runs": len(spec.runs), "rows": int(len(table))}
    if table.empty:
        return {**rows, "missing": len(spec.runs)}
    out = {**rows, "missing": len(spec.runs) - int(len(table)), **_group_stats(table)}
    out["runs"] = len(spec.runs)
    out["by_controller"] = {c: _group_stats(g) for c, g in table.groupby("controller")}
    by_axis: dict = {}
    for axis in spec.axis_names:
        if axis not in table or axis == "engine.controller":
            continue
        by_axis[axis] = {
            _key(value): {"all": _group_stats(g),
                          "controllers": {c: _group_stats(h) for c, h in g.groupby("controller")}}
            for value, g in table.groupby(axis, sort=True)
        }  # fmt: skip
    out["by_axis"] = by_axis
    cells, thresholds = _push_tables(table, spec)
    if cells:
        size = _size_axis(spec).removeprefix("push.")
        out["push_survival"] = {"size": size, "cells": cells}
        out["push_threshold"] = {"size": size, "meaning": "largest push size with every run at "
                                 "it and below standing", "values": thresholds}  # fmt: skip
    if "task_wall_s" in table:
        out["task_wall_s"] = {**_stats(table["task_wall_s"]),
                              "total": float(table["task_wall_s"].sum())}  # fmt: skip
    return out


def _edges(values: np.ndarray, lower: float | None = None) -> np.ndarray:
    v = np.asarray(sorted(values), dtype=float)
    if len(v) == 1:
        step = max(abs(v[0]) * 0.5, 0.5)
        return np.array([v[0] - step, v[0] + step])
    mid = 0.5 * (v[1:] + v[:-1])
    e = np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
    if lower is not None:
        e[0] = max(e[0], lower)
    return e


def plot_push_survival(table: pd.DataFrame, spec: SweepSpec, path: Path) -> bool:
    """The push-survival map (module docstring); False if the spec has no such axes."""
    size = _size_axis(spec)
    if size is None or "push.direction_deg" not in table:
        return False
    done = table[table["ok"]]
    if done.empty:
        return False
    phase = "push.phase" if "push.phase" in table else "push_start_s"
    controllers = sorted(done["controller"].unique())
    phases = list(dict.fromkeys(_key(p) for p in done[phase]))
    if phase == "push.phase":
        order = {p: i for i, p in enumerate(spec.pushes["phase"].values)}
        phases.sort(key=lambda p: order.get(p, 99))
    directions = np.sort(done["push.direction_deg"].astype(float).unique() % 360)
    sizes = np.sort(done[size].astype(float).unique())
    theta_edges = np.radians(_edges(directions)) if len(directions) > 1 else np.radians([0, 360])
    r_edges = _edges(sizes, lower=0.0)
    plt = _pyplot()
    from matplotlib.ticker import MaxNLocator

    fig, axes = plt.subplots(len(controllers), len(phases), subplot_kw={"projection": "polar"},
                             figsize=(max(7.0, 3.6 * len(phases) + 1.2),
                                      3.6 * len(controllers) + 1.0),
                             squeeze=False, layout="constrained")  # fmt: skip
    unit = "N s" if size == "push.impulse_ns" else "N"
    mesh = None
    for i, ctrl in enumerate(controllers):
        for j, ph in enumerate(phases):
            ax = axes[i, j]
            g = done[(done["controller"] == ctrl) & (done[phase].map(_key) == ph)]
            rate = np.full((len(sizes), len(directions)), np.nan)
            pivot = g.assign(d=g["push.direction_deg"].astype(float) % 360).pivot_table(
                index=size, columns="d", values="survived", aggfunc="mean")
            for a, s in enumerate(sizes):
                for b, d in enumerate(directions):
                    if s in pivot.index and d in pivot.columns:
                        value = pivot.loc[s, d]
                        if not pd.isna(value):  # a cell no run of this phase fell in
                            rate[a, b] = float(value)
            mesh = ax.pcolormesh(theta_edges, r_edges, rate, cmap="RdYlGn", vmin=0, vmax=1,
                                 shading="flat")  # fmt: skip
            _threshold_line(ax, g, size, directions, theta_edges, sizes, r_edges)
            ax.set_theta_zero_location("N")
            ax.set_theta_direction(1)  # counter-clockwise: 90 deg (left, +y) on the left
            ax.set_xticks(np.radians(directions))
            ax.set_xticklabels([_direction_label(d) for d in directions], fontsize=8)
            ax.set_ylim(0, r_edges[-1])
            ax.yaxis.set_major_locator(MaxNLocator(4))
            ax.set_rlabel_position(22.5)
            ax.tick_params(axis="y", labelsize=7)
            ax.set_title(f"{ctrl}, {ph}", fontsize=10, pad=14)
    fig.suptitle(f"push survival: fraction of runs standing\nradius: push {size[5:]} [{unit}]; "
                 "angle: push direction; black: every run stands inside", fontsize=10)  # fmt: skip
    fig.colorbar(mesh, ax=axes, shrink=0.6, label="survival rate")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _threshold_line(ax, rows, size, directions, theta_edges, sizes, r_edges) -> None:
    """Black outline of the survival threshold per direction: the outer edge of the last
    push size at and below which every run stood."""
    th, r = [], []
    for b, d in enumerate(directions):
        g = rows[rows["push.direction_deg"].astype(float) % 360 == d]
        value = survival_threshold(g, size) if len(g) else None
        edge = r_edges[0] if value is None else r_edges[int(np.searchsorted(sizes, value)) + 1]
        th += list(np.linspace(theta_edges[b], theta_edges[b + 1], 12))
        r += [edge] * 12
    ax.plot(th, r, color="black", linewidth=1.4)


def _direction_label(d: float) -> str:
    names = {0.0: " fwd", 90.0: " left", 180.0: " back", 270.0: " right"}
    return f"{d:g}°{names.get(float(d), '')}"


def _other_axes(table: pd.DataFrame, spec: SweepSpec) -> list[str]:
    return [a for a in spec.axis_names if a in table and a != "engine.controller"
            and table[a].map(_key).nunique() > 1]  # fmt: skip


def plot_distributions(table: pd.DataFrame, spec: SweepSpec, path: Path) -> bool:
    """ZMP RMSE x / y and mean speed over the other axes (one row per axis)."""
    done = table[table["ok"]]
    if done.empty:
        return False
    axes_names = _other_axes(done, spec)[:6] or [None]
    controllers = sorted(done["controller"].unique())
    colours = {c: f"C{i}" for i, c in enumerate(controllers)}
    plt = _pyplot()
    fig, grid = plt.subplots(len(axes_names), len(METRICS), squeeze=False,
                             figsize=(4.2 * len(METRICS), 2.8 * len(axes_names) + 0.8))  # fmt: skip
    for i, axis in enumerate(axes_names):
        for j, (metric, (label, scale)) in enumerate(METRICS.items()):
            ax = grid[i, j]
            if metric in done:
                _distribution(ax, done, axis, metric, scale, controllers, colours)
            ax.set_xlabel(axis or "all runs", fontsize=8)
            ax.set_ylabel(label, fontsize=8)
            ax.tick_params(labelsize=7)
    handles = [plt.Line2D([], [], color=colours[c], linewidth=6) for c in controllers]
    fig.legend(handles, controllers, loc="upper center", ncol=len(controllers), fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def _distribution(ax, done, axis, metric, scale, controllers, colours) -> None:
    values = [None] if axis is None else sorted(done[axis].unique(), key=_sort_key)
    if len(values) > MAX_BOX_VALUES:  # many (random) values: scatter
        for c in controllers:
            g = done[done["controller"] == c]
            ax.scatter(g[axis], g[metric] * scale, s=6, color=colours[c], alpha=0.6)
        return
    width = 0.8 / len(controllers)
    for k, c in enumerate(controllers):
        data, pos = [], []
        for x, v in enumerate(values):
            g = done[(done["controller"] == c) & ((done[axis] == v) if axis else True)]
            col = pd.to_numeric(g[metric], errors="coerce").dropna() * scale
            if len(col):
                data.append(col.to_numpy())
                pos.append(x - 0.4 + width * (k + 0.5))
        if data:
            box = ax.boxplot(data, positions=pos, widths=width * 0.9, patch_artist=True,
                             showfliers=False, manage_ticks=False)  # fmt: skip
            for patch in box["boxes"]:
                patch.set_facecolor(colours[c])
                patch.set_alpha(0.6)
    ax.set_xticks(range(len(values)))
    ax.set_xticklabels(["all" if v is None else _label(v) for v in values], fontsize=7,
                       rotation=30 if len(values) > 6 else 0)  # fmt: skip


def _sort_key(v):
    return (0, float(v), "") if isinstance(v, (int, float, np.number)) else (1, 0.0, str(v))


def _label(v) -> str:
    return f"{v:g}" if isinstance(v, (float, np.floating)) and math.isfinite(v) else str(v)


def write_report(spec: SweepSpec, out_dir: str | Path) -> list[str]:
    """Write ``summary.json`` and the plots into ``out_dir``; returns the file names."""
    out = Path(out_dir)
    table = results_frame(spec, out)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(table, spec) if not table.empty else summarize(pd.DataFrame(), spec)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    files = ["summary.json"]
    if table.empty:
        return files
    if plot_push_survival(table, spec, out / "push_survival.png"):
        files.append("push_survival.png")
    if plot_distributions(table, spec, out / "distributions.png"):
        files.append("distributions.png")
    return files
