"""Fig. 8: constrained Laguerre LMPC under a constant lateral disturbance (y axis).

Scenario (model level, :mod:`zmpwalk.sim`, true state fed back): 0.5 s standing, six straight
0.5 s steps (5 cm stride, feet 5 cm either side, 20 % double support), standing again; from
0.8 s to the end a constant lateral force of 7 N pushes the 5.3 kg CoM (``"force"`` disturbance,
1.3 m/s^2). :class:`zmpwalk.control.ConstrainedLaguerreMPC` with the paper's settings and the
default (exact) solver keeps the ZMP error from the reference inside the 0.16 x 0.09 m foot
rectangle (eqs. 28-31); the walk is straight, so in y the bounds are ``z_ref +- 0.045 m``. To hold
the pushed CoM the ZMP has to lean towards the push; on the support foot that lies on the pushed
side it runs into the bound, stays on it and does not cross it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from zmpwalk.control.constrained_lmpc import ConstrainedLaguerreMPC
from zmpwalk.model.cart_table import CartTable
from zmpwalk.sim import Disturbance
from zmpwalk.sim.scenarios import run_constrained, walking_reference

__all__ = ["scenario", "make"]

PUSH_START_S = 0.8
PUSH_FORCE_N = 7.0
MASS_KG = 5.3  # CartTableSim default


def scenario(ts: float = 0.01):
    """(reference, disturbances) of Fig. 8."""
    ref = walking_reference(n_steps=6, stand=0.5, tail=0.8, ts=ts)
    end = len(ref.zmp) * ts + 1.0
    return ref, [Disturbance("y", PUSH_START_S, end, PUSH_FORCE_N, kind="force")]


def _plot(ref, out, half_y: float, path: Path) -> None:
    from matplotlib.figure import Figure

    t = ref.t
    fig = Figure(figsize=(9.0, 8.4), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True, height_ratios=(2.0, 1.3, 1.2, 0.6))
    for ax in axes:
        ax.axvspan(PUSH_START_S, t[-1], color="0.94", zorder=0, lw=0)
        ax.spines[["top", "right"]].set_visible(False)
        ax.grid(True, color="0.88", lw=0.5)
    active = out["active"]
    ax = axes[0]
    zr = ref.zmp[:, 1]
    ax.fill_between(t, zr - half_y, zr + half_y, color="tab:orange", alpha=0.12, lw=0)
    ax.plot(t, zr - half_y, color="tab:orange", lw=1.0, label="constraints on the ZMP")
    ax.plot(t, zr + half_y, color="tab:orange", lw=1.0)
    ax.plot(t, zr, color="k", ls="--", lw=1.2, label="reference ZMP")
    ax.plot(t, out["zmp"][:, 1], color="tab:blue", lw=1.6, label="ZMP")
    ax.plot(t, out["com"][:, 1], color="tab:green", lw=1.6, label="CoM")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"Constrained Laguerre LMPC, constant lateral push of {PUSH_FORCE_N:g} N from "
        f"{PUSH_START_S} s (shaded), y axis",
        fontsize=11,
    )
    ax.legend(loc="upper left", fontsize=8.5, frameon=False, ncol=4)
    ax.set_ylim(-0.13, 0.15)

    ax = axes[1]
    err = 1000 * out["local_err"][:, 1]
    ax.axhline(1000 * half_y, color="tab:orange", lw=1.2, label=f"bound ±{1000 * half_y:.0f} mm")
    ax.axhline(-1000 * half_y, color="tab:orange", lw=1.2)
    ax.plot(t, err, color="tab:blue", lw=1.5, label="ZMP error $z_y - z_y^{ref}$")
    ax.plot(t[active], err[active], ".", color="tab:red", ms=3.5,
            label="constraint active in the QP")  # fmt: skip
    ax.set_ylabel("error [mm]")
    ax.set_ylim(-95, 60)
    ax.legend(loc="lower left", fontsize=8.5, frameon=False, ncol=3)

    ax = axes[2]
    ax.plot(t, out["u"][:, 1], color="tab:red", lw=1.4, label="control $u_y$ (CoM jerk)")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_ylabel("jerk [m/s$^3$]")
    ax.legend(loc="upper right", fontsize=8.5, frameon=False)

    ax = axes[3]
    force = np.where(t >= PUSH_START_S, PUSH_FORCE_N, 0.0)
    ax.plot(t, force, color="tab:purple", lw=1.4, label="disturbance force (y)")
    ax.set_ylabel("force [N]")
    ax.set_ylim(-1, PUSH_FORCE_N * 1.4)
    ax.set_xlabel("time [s]")
    ax.set_xlim(t[0], t[-1])
    ax.legend(loc="lower right", fontsize=8.5, frameon=False)
    fig.savefig(path, dpi=150)


def make(out_dir: Path) -> dict:
    """Write ``out_dir/fig8.png`` and return the numbers behind it."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model = CartTable()
    ref, pushes = scenario(model.ts)
    ctrl = ConstrainedLaguerreMPC(model)
    out = run_constrained(ref, ctrl, pushes)
    half = np.array(ctrl.foot_size) / 2
    _plot(ref, out, half[1], out_dir / "fig8.png")
    err = out["err"]
    st = ctrl.stats
    n = len(ref.zmp)
    at_bound = np.abs(out["local_err"][:, 1]) >= half[1] - 1e-6
    return {
        "duration_s": float(n * model.ts),
        "push_force_n": PUSH_FORCE_N,
        "push_accel_m_s2": PUSH_FORCE_N / MASS_KG,
        "solver": ctrl.solver_name,
        "zmp_rmse_x_m": float(np.sqrt(np.mean(err[:, 0] ** 2))),
        "zmp_rmse_y_m": float(np.sqrt(np.mean(err[:, 1] ** 2))),
        "zmp_max_error_y_m": float(np.max(np.abs(err[:, 1]))),
        "max_abs_jerk_x_m_s3": float(np.max(np.abs(out["u"][:, 0]))),
        "max_abs_jerk_y_m_s3": float(np.max(np.abs(out["u"][:, 1]))),
        "max_realised_violation_m": float(max(0.0, np.max(out["realised_violation"]))),
        "max_predicted_violation_m": float(np.max(out["predicted_violation"])),
        "fraction_ticks_active": float(np.mean(out["active"])),
        "fraction_ticks_zmp_on_bound": float(np.mean(at_bound)),
        "qp_solves": st.qp_solves,
        "fallbacks": st.fallbacks,
        "max_active_rows": st.max_active,
    }
