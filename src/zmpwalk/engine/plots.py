"""Plots of a walk log in the style of the paper's Figs. 11-13.

- :func:`plot_zmp_axis`: one axis of the walk (Figs. 11-12): reference ZMP (dashed black), true
  ZMP (red), estimated ZMP, CoM (blue) on top; the commanded jerk (control signal ``u``) below.
- :func:`plot_bias`: the observer's ZMP bias estimate (eq. 39) in x and y (Fig. 13).

Support phases are shaded lightly (left single support blue, right single support orange,
double support white); a fall is marked with a red line, pushes with a grey band.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from zmpwalk.engine.record import COL
from zmpwalk.gait.plan import Phase

__all__ = ["plot_zmp_axis", "plot_bias", "write_plots", "phase_spans"]

BIAS_REACH_MM = 30.0  # Fig. 13 shows the estimate up to 30 mm beyond the injected bias

_PHASE_COLOURS = {int(Phase.LEFT_SUPPORT): "#4c72b0", int(Phase.RIGHT_SUPPORT): "#dd8452"}
_PHASE_LABELS = {int(Phase.LEFT_SUPPORT): "left support", int(Phase.RIGHT_SUPPORT): "right support"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def phase_spans(t: np.ndarray, phase: np.ndarray) -> list[tuple[float, float, int]]:
    """Maximal runs of equal support phase: ``(t_start, t_end, phase_code)`` (end exclusive)."""
    t = np.asarray(t, dtype=float)
    phase = np.asarray(phase)
    if len(t) == 0:
        return []
    dt = t[1] - t[0] if len(t) > 1 else 0.01
    change = np.flatnonzero(np.diff(phase) != 0) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(t)]])
    return [
        (float(t[a]), float(t[b - 1] + dt), int(phase[a]))
        for a, b in zip(starts, ends, strict=True)
    ]


def _width(t: np.ndarray) -> float:
    """Figure width [in]: 10 for short runs, growing with the duration up to 16."""
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    return float(min(16.0, max(10.0, 6.0 + 0.5 * span)))


def _decorate(ax, spans, fall_time, pushes, legend: bool = False) -> None:
    """Shade the support phases and pushes, mark the fall; labels once if ``legend``."""
    t_end = spans[-1][1] if spans else 0.0
    seen: set = set()

    def label(name: str) -> str | None:
        if not legend or name in seen:
            return None
        seen.add(name)
        return name

    for t0, t1, code in spans:
        colour = _PHASE_COLOURS.get(code)
        if colour is not None:
            ax.axvspan(t0, t1, color=colour, alpha=0.10, lw=0, label=label(_PHASE_LABELS[code]))
    for p in pushes:
        if p.start < t_end:
            ax.axvspan(
                p.start,
                min(p.start + p.duration, t_end),
                color="0.3",
                alpha=0.18,
                lw=0,
                label=label("push"),
            )
    if fall_time is not None:
        ax.axvline(fall_time, color="red", ls=":", lw=1.2, label=label("fall"))
    ax.grid(alpha=0.3, lw=0.5)


def _legend_above(ax) -> None:
    ax.legend(
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        ncol=4,
        fontsize=8,
        frameon=False,
        borderaxespad=0.3,
    )


def plot_zmp_axis(
    path: str | Path,
    log: Mapping[str, np.ndarray],
    axis: str,
    title: str = "",
    fall_time: float | None = None,
    pushes: Sequence = (),
) -> Path:
    """Figs. 11-12 for ``axis`` ("x" or "y"): ZMP/CoM on top, jerk below; writes a PNG."""
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    plt = _pyplot()
    t = np.asarray(log[COL.t], dtype=float)
    t_truth = np.asarray(log[COL.t_truth], dtype=float)
    spans = phase_spans(t, log[COL.phase])
    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(_width(t), 6.2), sharex=True, gridspec_kw={"height_ratios": [2.2, 1.0]}
    )
    zmp_true = np.asarray(log[COL.axis("zmp_true", axis)], dtype=float)
    com_true = np.asarray(log[COL.axis("com_true", axis)], dtype=float)
    drift_label = ""
    if COL.axis("zmp_ref_feet", axis) in log:
        # the truth seen from the feet: minus the feet's drift from their planned poses (the
        # same legged-odometry frame the robot's estimator and the zmp_rmse_m metric use)
        drift = np.asarray(log[COL.axis("zmp_ref_feet", axis)], float) - np.asarray(
            log[COL.axis("zmp_ref", axis)], float
        )
        zmp_true, com_true = zmp_true - drift, com_true - drift
        drift_label = " (feet frame)"
    top.plot(t_truth, zmp_true, color="tab:red", lw=1.0, label="true ZMP" + drift_label)
    zmp_est, zmp_ref = log[COL.axis("zmp_est", axis)], log[COL.axis("zmp_ref", axis)]
    top.plot(t, zmp_est, color="tab:green", lw=0.9, alpha=0.8, label="estimated ZMP")
    top.plot(t_truth, com_true, color="tab:blue", lw=1.6, label="true CoM" + drift_label)
    top.plot(t, zmp_ref, color="black", ls="--", lw=1.3, label="reference ZMP")
    _decorate(top, spans, fall_time, pushes, legend=True)
    top.set_ylabel(f"ZMP, CoM {axis} [m]")
    fig.suptitle(title or f"{axis}-axis response", fontsize=12)
    _robust_ylim(
        top,
        [zmp_ref],
        [com_true, zmp_true, zmp_est],
    )
    _legend_above(top)
    bottom.plot(t, log[COL.axis("jerk", axis)], color="black", lw=0.9)
    _decorate(bottom, spans, fall_time, pushes)
    bottom.set_ylabel(f"jerk u$_{axis}$ [m/s$^3$]")
    bottom.set_xlabel("time [s]")
    _robust_ylim(bottom, [], [log[COL.axis("jerk", axis)]])
    if len(t):
        t_end = max(t[-1], t_truth[-1])
        bottom.set_xlim(t[0], t_end + 0.01 * (t_end - t[0]))
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _robust_ylim(ax, always: Sequence, clipped: Sequence, min_reach: float = 0.03) -> None:
    """Y range that shows ``always`` in full and ``clipped`` up to its 0.5-99.5 % quantiles,
    at most 3/4 of the span of ``always`` (``min_reach`` at least, in the plot's unit: 3 cm)
    beyond it (a fall or a diverging estimate would otherwise squash the walk into a line; such
    curves leave the frame)."""

    def finite(arr) -> np.ndarray:
        v = np.asarray(arr, dtype=float)
        return v[np.isfinite(v)]

    base = [v for v in (finite(a) for a in always) if len(v)]
    extra = [v for v in (finite(a) for a in clipped) if len(v)]
    lo = [v.min() for v in base] + [np.percentile(v, 0.5) for v in extra]
    hi = [v.max() for v in base] + [np.percentile(v, 99.5) for v in extra]
    if not lo:
        return
    a, b = min(lo), max(hi)
    if base:
        a0, b0 = min(v.min() for v in base), max(v.max() for v in base)
        reach = max(0.75 * (b0 - a0), min_reach)
        a, b = max(a, a0 - reach), min(b, b0 + reach)
    pad = 0.06 * (b - a) if b > a else 0.01
    ax.set_ylim(a - pad, b + pad)


def _support_foot_bias(phase, foot_bias: Mapping[str, Sequence[float]], axis: int) -> np.ndarray:
    """[mm] per row: the configured CoP bias of the support foot in single support, NaN in
    double support (where the combined bias depends on the load split)."""
    phase = np.asarray(phase)
    out = np.full(len(phase), np.nan)
    out[phase == int(Phase.LEFT_SUPPORT)] = 1000.0 * foot_bias["left"][axis]
    out[phase == int(Phase.RIGHT_SUPPORT)] = 1000.0 * foot_bias["right"][axis]
    return out


def plot_bias(
    path: str | Path,
    log: Mapping[str, np.ndarray],
    title: str = "",
    fall_time: float | None = None,
    pushes: Sequence = (),
    foot_bias: Mapping[str, Sequence[float]] | None = None,
) -> Path:
    """Fig. 13: the estimated ZMP bias in x and y [mm] over time, support phases shaded.

    The bias the sensor model injected (``bias_true_x/y``, the feet's biases weighted by their
    loads) is drawn for comparison when the log has it; otherwise ``foot_bias``
    ``{"left": (x, y), "right": (x, y)}`` [m], the per-foot CoP bias, in single support.
    """
    plt = _pyplot()
    t = np.asarray(log[COL.t], dtype=float)
    spans = phase_spans(t, log[COL.phase])
    fig, axes = plt.subplots(2, 1, figsize=(_width(t), 5.2), sharex=True)
    for k, (ax, axis) in enumerate(zip(axes, "xy", strict=True)):
        mm = 1000.0 * np.asarray(log[COL.axis("bias_est", axis)], dtype=float)
        ax.plot(t, mm, color="black", lw=1.2, label="estimated bias (observer)")
        shown = [mm]
        true_name = COL.axis("bias_true", axis)
        if true_name in log and np.any(np.asarray(log[true_name], float)):
            injected = 1000.0 * np.asarray(log[true_name], dtype=float)
            t_true = np.asarray(log.get(COL.t_truth, t), dtype=float)
            ax.plot(t_true, injected, color="tab:purple", ls="--", lw=1.0,
                    label="injected bias (sensor model, load-weighted feet)")  # fmt: skip
            shown.append(injected)
        elif foot_bias is not None:
            model = _support_foot_bias(log[COL.phase], foot_bias, k)
            ax.plot(
                t,
                model,
                color="tab:purple",
                ls="--",
                lw=1.2,
                label="sensor model: support foot's CoP bias",
            )
            shown.append(model)
        _decorate(ax, spans, fall_time, pushes, legend=(k == 0))
        upright = mm if fall_time is None else mm[t < fall_time]
        _robust_ylim(ax, [*shown[1:], upright], [mm], min_reach=BIAS_REACH_MM)
        ax.set_ylabel(f"ZMP bias {axis} [mm]")
    _legend_above(axes[0])
    fig.suptitle(title or "Estimated ZMP bias (augmented observer, eq. 39)", fontsize=12)
    axes[1].set_xlabel("time [s]")
    if len(t):
        t_end = max(t[-1], fall_time or t[-1])
        axes[1].set_xlim(t[0], t_end + 0.01 * (t_end - t[0]))
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_plots(
    out_dir: str | Path,
    log: Mapping[str, np.ndarray],
    label: str = "",
    fall_time: float | None = None,
    pushes: Sequence = (),
    foot_bias: Mapping[str, Sequence[float]] | None = None,
) -> list[Path]:
    """``zmp_x.png``, ``zmp_y.png`` and ``bias.png`` of a walk log in ``out_dir``."""
    out = Path(out_dir)
    if len(np.asarray(log[COL.t])) == 0:
        return []
    suffix = f" ({label})" if label else ""
    return [
        plot_zmp_axis(out / "zmp_x.png", log, "x", f"x-axis response{suffix}", fall_time, pushes),
        plot_zmp_axis(out / "zmp_y.png", log, "y", f"y-axis response{suffix}", fall_time, pushes),
        plot_bias(
            out / "bias.png", log, f"Estimated ZMP bias{suffix}", fall_time, pushes, foot_bias
        ),
    ]
