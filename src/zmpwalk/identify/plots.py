"""``identify.png``: the identified model against the measurement, one column per axis.

Rows: the averaged, normalised step response (measured, both fits, the direct reading's peak);
the chirp (command, measured, time-domain model); the residual of the time-domain model over the
whole schedule (segments shaded); the frequency response, magnitude and phase (the chirp's
empirical transfer function against both fits).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from zmpwalk.identify.fit import AxisResult, empirical_transfer

__all__ = ["plot_identification"]

COLORS = {"meas": "0.15", "time": "tab:blue", "freq": "tab:orange", "cmd": "0.6",
          "lead": "tab:green", "plain": "tab:red"}  # fmt: skip


def _label(name: str, p) -> str:
    fast = (f", fast {p.fast_share:.2f} x {p.fast_lag_s * 1e3:.0f} ms"
            if p.fast_share > 0 else "")  # fmt: skip
    return (f"{name}: {p.mode_hz:.2f} Hz, damping {p.damping:.2f}, gain {p.dc_gain:.2f}, "
            f"delay {p.delay_s * 1e3:.0f} ms{fast}, lag {p.lag_s * 1e3:.0f} ms")  # fmt: skip


def _step_panel(ax, r: AxisResult) -> None:
    s, rec = r.step, r.recording
    unit = np.ones(len(s.t))
    ax.plot(s.t, s.response, color=COLORS["meas"], lw=2.0, label="measured (4 steps averaged)")
    ax.plot(s.t, r.time.plant.simulate(unit, rec.dt), color=COLORS["time"], lw=1.3,
            label=_label("time fit", r.time.plant))  # fmt: skip
    if r.frequency is not None:
        ax.plot(s.t, r.frequency.plant.simulate(unit, rec.dt), color=COLORS["freq"], lw=1.0,
                ls="--", label=_label("frequency fit", r.frequency.plant))  # fmt: skip
    plain = r.time_plain.plant
    ax.plot(s.t, plain.simulate(unit, rec.dt), color=COLORS["plain"], lw=1.0, ls="-.",
            label=_label("the mode alone", plain))  # fmt: skip
    lead = r.time_with_lead.plant
    ax.plot(s.t, lead.simulate(unit, rec.dt), color=COLORS["lead"], lw=1.0, ls=":",
            label=_label("with a lead zero", lead) + f", lead {lead.lead_s * 1e3:.0f} ms")
    ax.axhline(1.0, color=COLORS["cmd"], lw=0.8, ls=":")
    if np.isfinite(s.peak_time_s):
        ax.plot([s.peak_time_s], [s.dc_gain * (1 + s.overshoot)], "kv", ms=6,
                label=f"reading: {s.mode_hz:.2f} Hz, damping {s.damping:.2f}, peak "
                f"{s.peak_time_s:.3f} s, lag {s.lag_s * 1e3:.0f} ms")  # fmt: skip
    ax.set_xlim(0, min(s.t[-1], 1.5))
    ax.set_xlabel("time since the step command [s]")
    ax.set_ylabel("CoM / step size")
    ax.set_title(f"axis {rec.axis}: step response of the CoM")
    ax.legend(fontsize=7, loc="lower right")


def _chirp_panel(ax, r: AxisResult) -> None:
    rec = r.recording
    chirp = next((s for s in rec.segments if s.kind == "chirp"), None)
    if chirp is None:
        ax.set_visible(False)
        return
    sl = slice(chirp.start, chirp.stop)
    t = rec.t[sl] - rec.t[chirp.start]
    ax.plot(t, rec.u[sl] * 1e3, color=COLORS["cmd"], lw=0.8, label="commanded CoM")
    ax.plot(t, (rec.y[sl] - r.time.offset) * 1e3, color=COLORS["meas"], lw=1.2, label="measured")
    ax.plot(t, (r.time.model[sl] - r.time.offset) * 1e3, color=COLORS["time"], lw=0.9,
            label=f"time fit ({r.time.segment_fit_percent.get('chirp', np.nan):.0f} % fit)")
    ax.set_xlabel("time since the chirp start [s]")
    ax.set_ylabel("CoM offset [mm]")
    ax.set_title(f"axis {rec.axis}: chirp")
    ax.legend(fontsize=7, loc="upper right")


def _residual_panel(ax, r: AxisResult) -> None:
    rec = r.recording
    ax.plot(rec.t, (rec.y - r.time.model) * 1e3, color=COLORS["time"], lw=0.7)
    for k, s in enumerate(rec.segments):
        if k % 2:
            ax.axvspan(rec.t[s.start], rec.t[s.stop - 1], color="0.9")
        ax.text(rec.t[s.start], 0.98, s.name, transform=ax.get_xaxis_transform(), fontsize=6,
                va="top")  # fmt: skip
    ax.set_xlabel("time [s]")
    ax.set_ylabel("measured - model [mm]")
    ax.set_title(f"axis {rec.axis}: residual of the time fit (RMS {r.time.residual_rms * 1e3:.2f}"
                 f" mm, fit {r.time.fit_percent:.1f} %)")  # fmt: skip


def _bode_panels(ax_mag, ax_phase, r: AxisResult) -> None:
    rec = r.recording
    if r.frequency is None:
        ax_mag.set_visible(False)
        ax_phase.set_visible(False)
        return
    _, _, f, h = empirical_transfer(rec)
    fine = np.geomspace(f[0], f[-1], 200)
    ax_mag.semilogx(f, np.abs(h), ".", color=COLORS["meas"], ms=4, label="measured (chirp)")
    ax_phase.semilogx(f, np.degrees(np.unwrap(np.angle(h))), ".", color=COLORS["meas"], ms=4)
    for key, plant, ls in (("time", r.time.plant, "-"), ("freq", r.frequency.plant, "--")):
        g = plant.frequency_response(fine, rec.dt)
        ax_mag.semilogx(fine, np.abs(g), color=COLORS[key], ls=ls, label=f"{key} fit")
        ax_phase.semilogx(fine, np.degrees(np.unwrap(np.angle(g))), color=COLORS[key], ls=ls)
    ax_mag.set_ylabel("|CoM / command|")
    ax_mag.set_title(f"axis {rec.axis}: frequency response")
    ax_mag.legend(fontsize=7)
    ax_phase.set_ylabel("phase [deg]")
    ax_phase.set_xlabel("frequency [Hz]")


def plot_identification(path: Path, results: list[AxisResult]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(results)
    fig, axes = plt.subplots(5, n, figsize=(7.5 * n, 16), squeeze=False)
    for j, r in enumerate(results):
        col = axes[:, j]
        _step_panel(col[0], r)
        _chirp_panel(col[1], r)
        _residual_panel(col[2], r)
        _bode_panels(col[3], col[4], r)
        for ax in col:
            ax.grid(alpha=0.3)
    fig.suptitle("zmpwalk identify: commanded -> measured CoM (encoders + IMU), a fast share "
                 "beside a second-order mode, + delay", fontsize=11)  # fmt: skip
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    fig.savefig(path, dpi=100)
    plt.close(fig)
