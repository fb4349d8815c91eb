"""Studies behind ``docs/design/lmpc.md``: stepping references, LMPC runs on the model-level
simulator, the penalty-vs-exact gap, LMPC vs preview control, and the stability map of ``r``.

Run ``python -m zmpwalk.sim.scenarios`` to print every number quoted in ``docs/design/lmpc.md``.
This module is for studies, figures and tests; the controllers do not import it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from zmpwalk.model import CartTable
from zmpwalk.sim import CartTableSim, Disturbance, reference_window

__all__ = [
    "WalkingReference",
    "walking_reference",
    "run_constrained",
    "run_unconstrained",
    "run_preview",
    "penalty_vs_exact",
    "gap_scenario",
    "lateral_push_scenario",
    "stability_map",
]


@dataclass(frozen=True)
class WalkingReference:
    """A ZMP reference (n, 2) [m], the support yaw (n,) [rad] and the support phase per sample."""

    zmp: np.ndarray
    theta: np.ndarray
    double_support: np.ndarray  # bool (n,)
    ts: float

    @property
    def t(self) -> np.ndarray:
        return np.arange(len(self.zmp)) * self.ts


def walking_reference(
    n_steps: int = 8,
    step_time: float = 0.5,
    ds_fraction: float = 0.2,
    stride=0.05,
    lateral: float = 0.05,
    turn=0.0,
    side_step=0.0,
    stand: float = 1.0,
    tail: float = 1.5,
    ts: float = 0.01,
) -> WalkingReference:
    """A piecewise-linear ZMP reference of a walk (for tests, studies and figures).

    Standing with the ZMP between the feet for ``stand`` s, then ``n_steps`` steps of
    ``step_time`` s: a double-support transfer (``ds_fraction`` of the step, ZMP and yaw
    interpolated linearly from the previous support to the next, the moving foot of Fig. 7), then
    single support on the foot. Feet alternate (right first) ``lateral`` m to each side of a path
    that advances ``stride`` m and ``side_step`` m sideways per step and turns ``turn`` rad per
    step (each a number or one value per step: omnidirectional walking). Ends with a transfer back
    between the feet and ``tail`` s of standing.
    """
    strides = np.broadcast_to(np.asarray(stride, dtype=float), (n_steps,))
    sides = np.broadcast_to(np.asarray(side_step, dtype=float), (n_steps,))
    turns = np.broadcast_to(np.asarray(turn, dtype=float), (n_steps,))
    centre = np.zeros(2)
    heading = 0.0
    supports = [(centre.copy(), 0.0)]
    for i in range(n_steps):
        side = -1.0 if i % 2 == 0 else 1.0
        normal = np.array([-math.sin(heading), math.cos(heading)])
        supports.append((centre + side * lateral * normal, heading))
        forward = np.array([math.cos(heading), math.sin(heading)])
        centre = centre + strides[i] * forward + sides[i] * normal
        heading += turns[i]
    heading -= turns[-1] if n_steps else 0.0
    last = strides[-1] if n_steps else 0.0
    supports.append((centre - last * np.array([math.cos(heading), math.sin(heading)]), heading))

    n_stand = round(stand / ts)
    n_ds = max(1, round(ds_fraction * step_time / ts))
    n_ss = round(step_time / ts) - n_ds
    zmp, theta, ds = [], [], []
    for _ in range(n_stand):
        zmp.append(supports[0][0])
        theta.append(0.0)
        ds.append(True)
    for j in range(1, len(supports)):
        (p0, th0), (p1, th1) = supports[j - 1], supports[j]
        for k in range(1, n_ds + 1):
            w = k / n_ds
            zmp.append((1 - w) * p0 + w * p1)
            theta.append((1 - w) * th0 + w * th1)
            ds.append(True)
        hold = n_ss if j < len(supports) - 1 else round(tail / ts)
        for _ in range(hold):
            zmp.append(p1)
            theta.append(th1)
            ds.append(j == len(supports) - 1)
    return WalkingReference(np.array(zmp), np.array(theta), np.array(ds), ts)


def _windows(ref: WalkingReference, k: int, horizon: int):
    return (
        reference_window(ref.zmp[:, 0], k, horizon + 1),
        reference_window(ref.zmp[:, 1], k, horizon + 1),
        reference_window(ref.theta, k, horizon + 1),
    )


def run_constrained(
    ref: WalkingReference,
    ctrl,
    disturbances=(),
    model: CartTable | None = None,
    per_tick=None,
) -> dict:
    """Closed loop of a :class:`ConstrainedLaguerreMPC` on the model-level simulator.

    ``per_tick(k, ctrl)`` is called after every step (for studies). Returns time series and the
    realised ZMP error expressed in the support frame.
    """
    model = model or ctrl.model
    sim = CartTableSim(model, disturbances=disturbances)
    n = len(ref.zmp)
    h = ctrl.horizon
    zmp = np.empty((n, 2))
    com = np.empty((n, 2))
    u = np.empty((n, 2))
    pred_viol = np.empty(n)
    active = np.zeros(n, dtype=bool)
    step_time = np.empty(n)
    solved = np.zeros(n, dtype=bool)
    clock = time.perf_counter
    for k in range(n):
        zmp[k] = sim.zmp()
        com[k] = sim.state[:, 0]
        wx, wy, wt = _windows(ref, k, h)
        t0 = clock()
        u[k] = ctrl.step(sim.state[0], sim.state[1], wx, wy, wt)
        step_time[k] = clock() - t0
        sol = ctrl.last_solution
        pred_viol[k] = sol.max_violation
        active[k] = sol.n_active > 0
        solved[k] = sol.qp_status is not None
        if per_tick is not None:
            per_tick(k, ctrl)
        sim.step(u[k])
    err = zmp - ref.zmp
    c, s = np.cos(ref.theta), np.sin(ref.theta)
    local = np.column_stack([c * err[:, 0] + s * err[:, 1], -s * err[:, 0] + c * err[:, 1]])
    half = np.array(ctrl.foot_size) / 2
    realised_viol = np.max(np.abs(local) - half, axis=1)
    return {
        "zmp": zmp, "com": com, "u": u, "err": err, "local_err": local,
        "realised_violation": realised_viol, "predicted_violation": pred_viol, "active": active,
        "step_time": step_time, "qp_solved": solved,
    }  # fmt: skip


def _run_per_axis(ref: WalkingReference, ctrls, model, disturbances) -> dict:
    """Closed loop of one single-axis controller per axis (x, y) on the model-level simulator."""
    sim = CartTableSim(model, disturbances=disturbances)
    n = len(ref.zmp)
    h = ctrls[0].horizon
    zmp, com, u = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    for k in range(n):
        zmp[k] = sim.zmp()
        com[k] = sim.state[:, 0]
        wx, wy, _ = _windows(ref, k, h)
        u[k] = (ctrls[0].step(sim.state[0], wx), ctrls[1].step(sim.state[1], wy))
        sim.step(u[k])
    return {"zmp": zmp, "com": com, "u": u, "err": zmp - ref.zmp}


def run_unconstrained(ref: WalkingReference, ctrls, disturbances=(), model=None) -> dict:
    """Closed loop of two :class:`LaguerreMPC` (x, y) on the model-level simulator."""
    model = model or ctrls[0].model
    return _run_per_axis(ref, ctrls, model, disturbances)


def run_preview(ref: WalkingReference, model: CartTable, disturbances=(), **kwargs) -> dict:
    """Closed loop of two ``PreviewController`` (x, y) (needs ``zmpwalk.control.preview``)."""
    from zmpwalk.control.preview import PreviewController

    ctrls = [PreviewController(model, **kwargs) for _ in range(2)]
    return _run_per_axis(ref, ctrls, model, disturbances)


def gap_scenario(seed: int = 3) -> tuple[WalkingReference, list[Disturbance]]:
    """The walking run of the penalty-vs-exact study: 14 turning steps (0.08 rad per step) and a
    push every 0.4-0.6 s (0.1 s long, 9-14 N on 5.3 kg, random axis and sign), strong enough to
    make constraints active after every push and weak enough to keep the QPs feasible."""
    ref = walking_reference(n_steps=14, turn=0.08)
    rng = np.random.default_rng(seed)
    pushes = []
    t = 1.5
    end = len(ref.zmp) * ref.ts - 1.5
    while t < end:
        axis = "xy"[int(rng.integers(2))]
        force = float(rng.choice([-1.0, 1.0]) * rng.uniform(9.0, 14.0))
        pushes.append(Disturbance(axis, round(t, 2), round(t + 0.1, 2), force))
        t += float(rng.uniform(0.4, 0.6))
    return ref, pushes


def lateral_push_scenario(turn: float = 0.0, force: float = 8.0):
    """10 steps with one lateral push (``force`` N for 0.1 s at t = 2.3 s) for LMPC vs preview."""
    ref = walking_reference(n_steps=10, turn=turn)
    return ref, [Disturbance("y", 2.3, 2.4, force)]


def penalty_vs_exact(ref=None, disturbances=None, penalty_options=None) -> dict:
    """Run the exact-solver controller and, on each tick's QP, also Algorithm 1; compare.

    Returns arrays over the ticks where the QP was solved and the exact answer is optimal:
    relative cost gap ``(J_pen - J_opt) / J_opt`` (J the horizon cost, >= 0), the penalty
    answer's max violation, iteration counts and the applied jerk from each.
    """
    from zmpwalk.control.constrained_lmpc import ConstrainedLaguerreMPC
    from zmpwalk.control.qp import DaqpSolver, PenaltySolver

    if ref is None:
        ref, disturbances = gap_scenario()
    model = CartTable()
    ctrl = ConstrainedLaguerreMPC(model, solver="exact")
    pen = PenaltySolver(**(penalty_options or {}))
    pen.setup(ctrl.H, None)
    exact = DaqpSolver()
    exact.setup(ctrl.H, None)
    rows = []
    last_a = [None]
    nb = ctrl.n

    def tick(k, c):
        sol = c.last_solution
        if sol.qp_status is None:
            return
        qp = c.last_qp()
        if last_a[0] is None or not np.array_equal(last_a[0], qp["A"]):
            pen.setup(None, qp["A"])
            exact.setup(None, qp["A"])
            last_a[0] = qp["A"]
        res = pen.solve(qp["f"], qp["upper"], qp["lower"])
        ex = exact.solve(qp["f"], qp["upper"], qp["lower"])
        l0 = c.basis.L0
        rows.append({
            "k": k, "exact_status": sol.status, "pen_status": res.status,
            "J_opt": sol.cost, "J_pen": res.objective + qp["constant"],
            "pen_violation": res.max_violation, "pen_iterations": res.iterations,
            "exact_iterations": sol.iterations, "n_active": sol.n_active,
            "du_opt": (float(l0 @ c.eta[:nb]), float(l0 @ c.eta[nb:])),
            "du_pen": (float(l0 @ res.x[:nb]), float(l0 @ res.x[nb:])),
            "pen_time": res.solve_time, "exact_time": ex.solve_time,
        })  # fmt: skip

    out = run_constrained(ref, ctrl, disturbances or (), model, per_tick=tick)
    ok = [r for r in rows if r["exact_status"] == "optimal" and r["pen_status"] == "feasible"]
    gap = np.array([(r["J_pen"] - r["J_opt"]) / r["J_opt"] for r in ok])
    du_opt = np.array([r["du_opt"] for r in ok])
    du_pen = np.array([r["du_pen"] for r in ok])
    return {
        "ticks": len(ref.zmp),
        "qp_ticks": len(rows),
        "compared": len(ok),
        "penalty_capped": sum(r["pen_status"] != "feasible" for r in rows),
        "exact_not_optimal": sum(r["exact_status"] != "optimal" for r in rows),
        "gap": gap,
        "pen_violation": np.array([r["pen_violation"] for r in ok]),
        "pen_iterations": np.array([r["pen_iterations"] for r in ok]),
        "exact_iterations": np.array([r["exact_iterations"] for r in ok]),
        "n_active": np.array([r["n_active"] for r in ok]),
        "du_opt": du_opt,
        "du_pen": du_pen,
        "pen_time": np.array([r["pen_time"] for r in ok]),
        "exact_time": np.array([r["exact_time"] for r in ok]),
        "stats": ctrl.stats,
        "run": out,
    }


def stability_map(rs, settings, model=None, horizon: int = 100) -> dict:
    """Spectral radius of the nominal closed loop for each ``(n, alpha)`` in ``settings`` and r."""
    from zmpwalk.control.lmpc import closed_loop_spectral_radius

    model = model or CartTable()
    return {
        (n, a): [closed_loop_spectral_radius(model, horizon, n, a, r) for r in rs]
        for n, a in settings
    }


def _summary(x: np.ndarray) -> str:
    if len(x) == 0:
        return "n/a"
    return (
        f"median {np.median(x):.4g}, p90 {np.percentile(x, 90):.4g}, max {np.max(x):.4g}"
    )


def main() -> None:  # pragma: no cover - prints the documentation's numbers
    """Print the numbers of the LMPC study (docs): every section below in turn."""
    model = CartTable()
    _print_stability(model)
    _print_tracking_vs_r(model)
    _print_penalty_vs_exact()
    _print_closed_loop_gap(model)
    _print_constrained_vs_preview(model)
    _print_matched_weights(model)


def _print_stability(model: CartTable) -> None:  # pragma: no cover
    """Spectral radius of the nominal closed loop and the smallest stable r."""
    from zmpwalk.control.lmpc import closed_loop_spectral_radius

    print("== stability: spectral radius of the nominal closed loop (Np = 100)")
    rs = [1e-9, 1e-8, 1e-7, 3e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2]
    settings = [(15, 0.8), (15, 0.9), (30, 0.8), (10, 0.8), (15, 0.6), (100, 0.0), (5, 0.8)]
    for key, vals in stability_map(rs, settings, model).items():
        print(f"  n={key[0]:3d} alpha={key[1]:.1f}: " + " ".join(f"{v:.4f}" for v in vals))
    print("   r = " + " ".join(f"{r:g}" for r in rs))
    # smallest stable r for the paper's basis (bisection on log r)
    for n, a in [(15, 0.8), (15, 0.9), (30, 0.8)]:
        lo, hi = 1e-9, 1e-5
        for _ in range(40):
            mid = math.sqrt(lo * hi)
            if closed_loop_spectral_radius(model, 100, n, a, mid) < 1.0:
                hi = mid
            else:
                lo = mid
        print(f"  n={n} alpha={a}: stable for r > {hi:.3g}")


def _print_tracking_vs_r(model: CartTable) -> None:  # pragma: no cover
    """Tracking of the unconstrained LMPC against r."""
    from zmpwalk.control.lmpc import LaguerreMPC

    print("== tracking vs r (unconstrained LMPC, n=15, alpha=0.8, 8 straight steps)")
    ref = walking_reference()
    for r in [3e-7, 1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 1e-3]:
        ctrls = [LaguerreMPC(model, 100, 15, 0.8, r) for _ in range(2)]
        out = run_unconstrained(ref, ctrls)
        rmse = np.sqrt(np.mean(out["err"] ** 2, axis=0)) * 1e3
        mx = np.max(np.abs(out["err"]), axis=0) * 1e3
        jerk = np.max(np.abs(out["u"]), axis=0)
        print(
            f"  r={r:g}: rho={ctrls[0].spectral_radius:.4f} rmse x,y = {rmse[0]:.2f}, "
            f"{rmse[1]:.2f} mm; max err {mx[0]:.1f}, {mx[1]:.1f} mm; max |jerk| {jerk[0]:.1f}, "
            f"{jerk[1]:.1f} m/s^3"
        )


def _print_penalty_vs_exact() -> None:  # pragma: no cover
    """The penalty method against the exact QP on the same QPs."""
    print("== penalty vs exact (same QPs along the exact controller's run)")
    t0 = time.perf_counter()
    res = penalty_vs_exact()
    st = res["stats"]
    print(f"  ({time.perf_counter() - t0:.1f} s) ticks {res['ticks']}, QP ticks {res['qp_ticks']},"
          f" compared {res['compared']}, penalty capped {res['penalty_capped']}, "
          f"exact not optimal {res['exact_not_optimal']}; controller stats {st}")
    print(f"  relative cost gap: {_summary(res['gap'])}; mean {np.mean(res['gap']):.4g}")
    print(f"  gap > 1 %: {np.mean(res['gap'] > 0.01) * 100:.1f} % of QP ticks")
    print(f"  penalty max violation: {_summary(res['pen_violation'])}")
    print(f"  penalty iterations: {_summary(res['pen_iterations'])}")
    print(f"  exact iterations: {_summary(res['exact_iterations'])}")
    print(f"  active rows (exact): {_summary(res['n_active'])}")
    ddu = np.abs(res["du_pen"] - res["du_opt"])
    print(f"  |du_pen - du_opt| x: {_summary(ddu[:, 0])}; y: {_summary(ddu[:, 1])}")
    sign = np.sign(res["du_pen"]) != np.sign(res["du_opt"])
    big = np.abs(res["du_opt"]) > 1e-3
    print(f"  opposite-sign du (|du_opt|>1e-3): {int(np.sum(sign & big))} of {res['compared'] * 2}")
    print(f"  penalty time [ms]: {_summary(res['pen_time'] * 1e3)}")
    print(f"  daqp time [ms] (same QPs, daqp.solve): {_summary(res['exact_time'] * 1e3)}")
    run = res["run"]
    print(f"  exact run realised max violation {np.max(run['realised_violation']) * 1e3:.3f} mm")


def _print_closed_loop_gap(model: CartTable) -> None:  # pragma: no cover
    """Exact and penalty controllers in closed loop on the gap scenario."""
    from zmpwalk.control.constrained_lmpc import ConstrainedLaguerreMPC

    print("== closed loop: exact vs penalty controllers on the gap scenario")
    ref, pushes = gap_scenario()
    for solver in ("exact", "penalty"):
        ctrl = ConstrainedLaguerreMPC(model, solver=solver)
        t0 = time.perf_counter()
        out = run_constrained(ref, ctrl, pushes)
        el = time.perf_counter() - t0
        st_t = out["step_time"] * 1e6
        qp_t = st_t[out["qp_solved"]]
        print(f"  {solver} step time [us]: all {_summary(st_t)}; QP ticks {_summary(qp_t)}; "
              f"other ticks {_summary(st_t[~out['qp_solved']])}")
        rmse = np.sqrt(np.mean(out["err"] ** 2, axis=0)) * 1e3
        print(
            f"  {solver}: rmse {rmse[0]:.2f}, {rmse[1]:.2f} mm; max |jerk| "
            f"{np.max(np.abs(out['u']), axis=0)}; realised max viol "
            f"{np.max(out['realised_violation']) * 1e3:.3f} mm; active ticks "
            f"{np.mean(out['active']) * 100:.1f} %; {el / len(ref.zmp) * 1e6:.0f} us/tick; "
            f"{ctrl.stats}"
        )


def _print_constrained_vs_preview(model: CartTable) -> None:  # pragma: no cover
    """Constrained LMPC (defaults) against preview control on several scenarios."""
    from zmpwalk.control.constrained_lmpc import ConstrainedLaguerreMPC

    print("== constrained LMPC (defaults) vs preview (qe=1, qx=0, r=1e-6)")
    for name, ref, pushes in [
        ("straight 8 steps", walking_reference(), []),
        ("turning 10 steps", walking_reference(n_steps=10, turn=0.08), []),
        ("straight, 0.35 s steps", walking_reference(n_steps=10, step_time=0.35), []),
        ("straight + 8 N y push", *lateral_push_scenario(0.0, 8.0)),
        ("turning + 8 N y push", *lateral_push_scenario(0.08, 8.0)),
        ("straight + 12 N y push", *lateral_push_scenario(0.0, 12.0)),
        ("gap scenario (13 pushes)", *gap_scenario()),
    ]:
        ctrl = ConstrainedLaguerreMPC(model)
        out = run_constrained(ref, ctrl, pushes)
        try:
            prev = run_preview(ref, model, pushes, horizon=100, qe=1.0, qx=None, r=1e-6)
        except ImportError:
            print("  preview controller not available")
            break
        for label, o in (("LMPC", out), ("preview", prev)):
            rmse = np.sqrt(np.mean(o["err"] ** 2, axis=0)) * 1e3
            mx = np.max(np.abs(o["err"]), axis=0) * 1e3
            jerk = np.max(np.abs(o["u"]), axis=0)
            print(f"  {name} {label}: rmse {rmse[0]:.2f}, {rmse[1]:.2f} mm; max err {mx[0]:.1f}, "
                  f"{mx[1]:.1f} mm; max |jerk| {jerk[0]:.1f}, {jerk[1]:.1f}")
        st = ctrl.stats
        print(f"    (LMPC: {st.active_ticks} active ticks, {st.fallbacks} fallbacks)")


def _print_matched_weights(model: CartTable) -> None:  # pragma: no cover
    """Preview control and unconstrained LMPC at matched weights."""
    from zmpwalk.control.lmpc import LaguerreMPC

    print("== preview and LMPC at matched weights (no disturbance, 8 straight steps)")
    ref = walking_reference()
    for r in (1e-6, 1e-5):
        prev = run_preview(ref, model, horizon=100, qe=1.0, qx=None, r=r)
        lm = run_unconstrained(ref, [LaguerreMPC(model, r=r) for _ in range(2)])
        for label, o in (("preview", prev), ("LMPC", lm)):
            rmse = np.sqrt(np.mean(o["err"] ** 2, axis=0)) * 1e3
            jerk = np.max(np.abs(o["u"]), axis=0)
            print(f"  r={r:g} {label}: rmse {rmse[0]:.2f}, {rmse[1]:.2f} mm; "
                  f"max |jerk| {jerk[0]:.1f}, {jerk[1]:.1f}")


if __name__ == "__main__":  # pragma: no cover
    main()
