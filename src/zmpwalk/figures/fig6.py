"""Fig. 6: unconstrained Laguerre LMPC for a few omnidirectional steps (x axis).

Scenario (model level, :mod:`zmpwalk.sim`, true state fed back): 0.5 s standing, then five
0.5 s steps (20 % double support) that go forward, sideways, turn, step back and forward again
(strides 6, 4, 0, -3, 5 cm; side steps 0, 3, 3, 0, 0 cm; turns 0, 0.25, 0.15, -0.2, 0 rad), then
standing. Two :class:`zmpwalk.control.LaguerreMPC` (x and y) with the paper's settings
(Np = 100, N = 15, alpha = 0.8) and the default ``r`` track the piecewise-linear ZMP reference
(eqs. 17-27). The figure shows the x axis as in the paper (reference ZMP, ZMP, CoM and the control
signal, the CoM jerk) and, for orientation, the walk seen from above.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from zmpwalk.control.lmpc import LaguerreMPC
from zmpwalk.model.cart_table import CartTable
from zmpwalk.sim.scenarios import run_unconstrained, walking_reference

__all__ = ["scenario", "make"]

STRIDES = (0.06, 0.04, 0.0, -0.03, 0.05)
SIDE_STEPS = (0.0, 0.03, 0.03, 0.0, 0.0)
TURNS = (0.0, 0.25, 0.15, -0.2, 0.0)


def scenario(ts: float = 0.01):
    """The omnidirectional stepping reference of Fig. 6."""
    return walking_reference(
        n_steps=len(STRIDES), stride=STRIDES, side_step=SIDE_STEPS, turn=TURNS,
        stand=0.5, tail=0.6, ts=ts,
    )  # fmt: skip


def _plot(ref, out, path: Path) -> None:
    from matplotlib.figure import Figure

    t = ref.t
    fig = Figure(figsize=(10.0, 6.0), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(2.6, 1.0), height_ratios=(1.6, 1.0))
    ax = fig.add_subplot(grid[0, 0])
    ax2 = fig.add_subplot(grid[1, 0], sharex=ax)
    top = fig.add_subplot(grid[:, 1])
    for a in (ax, ax2, top):
        a.spines[["top", "right"]].set_visible(False)
        a.grid(True, color="0.88", lw=0.5)
    ax.plot(t, ref.zmp[:, 0], color="k", ls="--", lw=1.2, label="reference ZMP")
    ax.plot(t, out["zmp"][:, 0], color="tab:blue", lw=1.6, label="ZMP")
    ax.plot(t, out["com"][:, 0], color="tab:green", lw=1.6, label="CoM")
    ax.set_ylabel("x [m]")
    ax.set_title("Unconstrained Laguerre LMPC, omnidirectional steps (x axis)", fontsize=11)
    ax.legend(loc="upper left", fontsize=9, frameon=False)
    ax.tick_params(labelbottom=False)
    ax2.plot(t, out["u"][:, 0], color="tab:red", lw=1.4, label="control $u_x$ (CoM jerk)")
    ax2.axhline(0.0, color="0.6", lw=0.6)
    ax2.set_ylabel("jerk [m/s$^3$]")
    ax2.set_xlabel("time [s]")
    ax2.set_xlim(t[0], t[-1])
    ax2.legend(loc="upper right", fontsize=9, frameon=False)

    top.plot(ref.zmp[:, 1], ref.zmp[:, 0], color="k", ls="--", lw=1.0, label="reference ZMP")
    top.plot(out["zmp"][:, 1], out["zmp"][:, 0], color="tab:blue", lw=1.2, label="ZMP")
    top.plot(out["com"][:, 1], out["com"][:, 0], color="tab:green", lw=1.4, label="CoM")
    ss = ~ref.double_support
    starts = np.flatnonzero(np.diff(ss.astype(int)) == 1) + 1
    corners = np.array([[0.08, 0.045], [-0.08, 0.045], [-0.08, -0.045], [0.08, -0.045]])
    for i, k in enumerate(starts):  # each support: the 0.16 x 0.09 m sole rotated by its yaw
        c, s = np.cos(ref.theta[k]), np.sin(ref.theta[k])
        world = corners @ np.array([[c, s], [-s, c]]) + ref.zmp[k]
        top.fill(world[:, 1], world[:, 0], facecolor="0.6", alpha=0.18, edgecolor="0.45", lw=0.8)
        top.annotate(str(i + 1), (ref.zmp[k, 1], ref.zmp[k, 0]), xytext=(4, 2),
                     textcoords="offset points", fontsize=8, color="0.3")  # fmt: skip
    top.set_xlabel("y [m]")
    top.set_ylabel("x [m]")
    top.set_aspect("equal")
    top.invert_xaxis()  # y to the left, as seen from above with x forward
    top.set_title("top view: supports 1-5 (soles shaded)", fontsize=10)
    top.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), fontsize=8, frameon=False, ncol=3)
    fig.savefig(path, dpi=150)


def make(out_dir: Path) -> dict:
    """Write ``out_dir/fig6.png`` and return the numbers behind it."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model = CartTable()
    ref = scenario(model.ts)
    ctrls = [LaguerreMPC(model), LaguerreMPC(model)]
    out = run_unconstrained(ref, ctrls)
    _plot(ref, out, out_dir / "fig6.png")
    err = out["err"]
    return {
        "duration_s": float(len(ref.zmp) * model.ts),
        "horizon": ctrls[0].horizon,
        "n": ctrls[0].n,
        "alpha": ctrls[0].alpha,
        "r": ctrls[0].r,
        "closed_loop_spectral_radius": ctrls[0].spectral_radius,
        "zmp_rmse_x_m": float(np.sqrt(np.mean(err[:, 0] ** 2))),
        "zmp_rmse_y_m": float(np.sqrt(np.mean(err[:, 1] ** 2))),
        "zmp_max_error_x_m": float(np.max(np.abs(err[:, 0]))),
        "zmp_max_error_y_m": float(np.max(np.abs(err[:, 1]))),
        "max_abs_jerk_x_m_s3": float(np.max(np.abs(out["u"][:, 0]))),
        "max_abs_jerk_y_m_s3": float(np.max(np.abs(out["u"][:, 1]))),
        "final_com_error_m": float(np.max(np.abs(out["com"][-1] - ref.zmp[-1]))),
    }
