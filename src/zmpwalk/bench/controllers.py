"""Per-call timing of the controllers' ``step`` and of the QP solvers over a recorded walk.

Side by side: at every tick of the replayed run each benchmark is called once, in an order that
rotates from tick to tick, so that machine noise (shared cores) falls on all of them alike.
Warm-up calls come first and are discarded; the cyclic garbage collector is paused while timing.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from zmpwalk.bench.solvers import make_adapter, objective, relative_gap, violation
from zmpwalk.bench.timing import Samples, gc_paused
from zmpwalk.bench.walkrun import QPSet, WalkingRun
from zmpwalk.control.config import LMPCConfig
from zmpwalk.control.constrained_lmpc import ConstrainedLaguerreMPC
from zmpwalk.control.lmpc import LaguerreMPC
from zmpwalk.control.preview import PreviewController
from zmpwalk.model.cart_table import CartTable

__all__ = ["time_controllers", "time_solvers", "time_hard_cases", "CONTROLLER_BENCHES"]

CONTROLLER_BENCHES = (
    "preview.step", "lmpc.step", "lmpc_constrained.exact", "lmpc_constrained.penalty"
)  # fmt: skip


def _controllers(model: CartTable, cfg: LMPCConfig):
    # The paper's sizes; preview with the weights of the study (qe = 1, qx = 0, R = 1e-6).
    preview = [PreviewController(model, horizon=100, qe=1.0, qx=None, r=1e-6) for _ in range(2)]
    lmpc = [LaguerreMPC(model, horizon=cfg.horizon, n=cfg.n, alpha=cfg.alpha, r=cfg.r)
            for _ in range(2)]  # fmt: skip
    exact = ConstrainedLaguerreMPC.from_config(model, dataclasses.replace(cfg, solver="exact"))
    penalty = ConstrainedLaguerreMPC.from_config(model, dataclasses.replace(cfg, solver="penalty"))
    return preview, lmpc, exact, penalty


def _selected_benches(benches) -> list[int]:
    """Indices in :data:`CONTROLLER_BENCHES` of ``benches`` (checked)."""
    unknown = set(benches) - set(CONTROLLER_BENCHES)
    if unknown or not benches:
        raise ValueError(f"benches must be among {CONTROLLER_BENCHES}, got {benches!r}")
    return [CONTROLLER_BENCHES.index(b) for b in CONTROLLER_BENCHES if b in benches]


def _warm_up(run: WalkingRun, ticks: int, preview, lmpc, exact, penalty) -> None:
    """Step every controller on the first ``ticks`` ticks of ``run`` (timings discarded)."""
    states, zx, zy, th = run.states, run.zref_x, run.zref_y, run.theta
    for k in range(ticks):
        x = states[k]
        for axis, (w, c) in enumerate(((zx[k], preview[0]), (zy[k], preview[1]))):
            c.step(x[axis], w)
        for axis, (w, c) in enumerate(((zx[k], lmpc[0]), (zy[k], lmpc[1]))):
            c.step(x[axis], w)
        exact.step(x[0], x[1], zx[k], zy[k], th[k])
        penalty.step(x[0], x[1], zx[k], zy[k], th[k])


def time_controllers(
    run: WalkingRun,
    passes: int,
    warmup: int = 100,
    cfg: LMPCConfig | None = None,
    benches=CONTROLLER_BENCHES,
) -> dict:
    """Time ``step`` of the controllers ``benches`` on every tick of ``run``, ``passes`` times.

    Returns ``{name: Samples}`` (tags: the tick has active rows at the exact optimum) and, under
    ``"penalty"``, the penalty method's outcome per active tick (relative cost gap vs exact,
    statuses, iterations) and both controllers' stats of the last pass.
    """
    cfg = cfg or LMPCConfig()
    model = CartTable()
    preview, lmpc, exact, penalty = _controllers(model, cfg)
    samples = {name: Samples() for name in CONTROLLER_BENCHES}
    s_prev, s_lmpc = samples["preview.step"], samples["lmpc.step"]
    s_exact, s_pen = samples["lmpc_constrained.exact"], samples["lmpc_constrained.penalty"]
    states, zx, zy, th, active = run.states, run.zref_x, run.zref_y, run.theta, run.active
    clock = time.perf_counter_ns
    gaps, pen_status, pen_iters, pen_fallbacks, exact_mismatch = [], {}, [], 0, 0

    def reset_all():
        for c in (*preview, *lmpc, exact, penalty):
            c.reset()
        exact.reset_stats()
        penalty.reset_stats()

    selected = _selected_benches(benches)
    n_benches = len(selected)
    n = run.n_ticks
    with gc_paused():
        _warm_up(run, min(warmup, n), preview, lmpc, exact, penalty)
        for p in range(passes):
            reset_all()
            for k in range(n):
                x, wx, wy, wt, tag = states[k], zx[k], zy[k], th[k], bool(active[k])
                x0, x1 = x[0], x[1]
                for j in range(n_benches):
                    which = selected[(j + k) % n_benches]
                    if which == 0:
                        t0 = clock()
                        preview[0].step(x0, wx)
                        t1 = clock()
                        preview[1].step(x1, wy)
                        t2 = clock()
                        s_prev.add(t1 - t0, tag)
                        s_prev.add(t2 - t1, tag)
                    elif which == 1:
                        t0 = clock()
                        lmpc[0].step(x0, wx)
                        t1 = clock()
                        lmpc[1].step(x1, wy)
                        t2 = clock()
                        s_lmpc.add(t1 - t0, tag)
                        s_lmpc.add(t2 - t1, tag)
                    elif which == 2:
                        t0 = clock()
                        exact.step(x0, x1, wx, wy, wt)
                        t1 = clock()
                        s_exact.add(t1 - t0, tag)
                    else:
                        t0 = clock()
                        penalty.step(x0, x1, wx, wy, wt)
                        t1 = clock()
                        s_pen.add(t1 - t0, tag)
                if p == 0 and 2 in selected:
                    se, sp = exact.last_solution, penalty.last_solution
                    if abs(se.cost - run.cost[k]) > 1e-9 * max(1.0, abs(run.cost[k])):
                        exact_mismatch += 1
                    if tag and 3 in selected:
                        pen_status[sp.status] = pen_status.get(sp.status, 0) + 1
                        pen_iters.append(sp.iterations)
                        pen_fallbacks += int(sp.fallback)
                        if se.status == "optimal":
                            gaps.append(relative_gap(sp.cost, se.cost))
    if exact_mismatch:
        raise RuntimeError(
            f"{exact_mismatch} ticks of the replay gave another exact cost than the recorded run"
        )
    gaps_arr = np.array([g for g in gaps if math.isfinite(g)])
    return {
        "samples": samples,
        "penalty": {
            "gap": gaps_arr,
            "status": pen_status,
            "iterations": np.array(pen_iters, dtype=int),
            "fallbacks": pen_fallbacks,
            "max_iter": penalty.solver.max_iter,
            "tol": penalty.solver.tol,
            "stats": penalty.stats,
        },
        "exact_stats": exact.stats,
    }


def time_solvers(
    qps: QPSet, names, ticks, passes: int, warmup: int = 20
) -> dict:
    """Time each solver of ``names`` (see :mod:`zmpwalk.bench.solvers`) on the QPs of ``ticks``.

    The first listed solver is the reference for accuracy. Returns ``{"samples": {name: Samples},
    "accuracy": {name: {max_cost_gap, median_cost_gap, max_violation, failures}}}``; the cost gap
    is relative to the reference's horizon cost on the same QP.
    """
    ticks = list(ticks)
    run = qps.run
    adapters = [make_adapter(name, qps.H) for name in names]
    samples = {a.name: Samples() for a in adapters}
    gaps = {a.name: [] for a in adapters}
    viols = {a.name: 0.0 for a in adapters}
    failures = {a.name: {} for a in adapters}
    clock = time.perf_counter_ns
    order = list(range(len(adapters)))
    warm = [k for k in ticks if run.active[k]][:warmup // 2] + ticks[: warmup // 2]
    with gc_paused():
        for k in warm:
            f, a, upper, lower = qps.qp(k)
            for ad in adapters:
                ad.prepare(f, a, upper, lower)
                ad.solve()
        for p in range(passes):
            for i, k in enumerate(ticks):
                f, a, upper, lower = qps.qp(k)
                tag = bool(run.active[k])
                const = qps.constant(k)
                costs = {}
                for j in order[i % len(order):] + order[: i % len(order)]:
                    ad = adapters[j]
                    ad.prepare(f, a, upper, lower)
                    t0 = clock()
                    ad.solve()
                    t1 = clock()
                    samples[ad.name].add(t1 - t0, tag)
                    if p:
                        continue
                    x, status = ad.answer()
                    if status != "optimal" or x is None:
                        failures[ad.name][status] = failures[ad.name].get(status, 0) + 1
                    if x is not None:
                        viols[ad.name] = max(viols[ad.name], violation(a, upper, lower, x))
                        costs[ad.name] = objective(qps.H, f, x) + const
                reference = costs.get(adapters[0].name)
                if reference is not None:
                    for name, cost in costs.items():
                        gaps[name].append(relative_gap(cost, reference))
    accuracy = {}
    for ad in adapters:
        g = np.abs(np.array([v for v in gaps[ad.name] if math.isfinite(v)]))
        accuracy[ad.name] = {
            "max_cost_gap": float(g.max()) if len(g) else math.nan,
            "median_cost_gap": float(np.median(g)) if len(g) else math.nan,
            "max_violation": viols[ad.name],
            "failures": failures[ad.name],
        }
    return {"samples": samples, "accuracy": accuracy}


#: The hard cases: standing reference, the CoM leaving at ``v`` m/s sideways from rest.
HARD_CASES = {
    # QP feasible, but the penalty method needs more than its iteration cap (1000)
    "capped": 1.0,
    # QP infeasible (the rectangle cannot hold the ZMP): fallback for both solvers
    "infeasible": 1.5,
}


def time_hard_cases(calls: int, cfg: LMPCConfig | None = None) -> dict:
    """Worst cases of one tick: ``{(solver, case): (Samples, last LMPCSolution)}``.

    Each call starts from a reset controller (the state is consistent with rest before the tick).
    """
    cfg = cfg or LMPCConfig()
    model = CartTable()
    zero = np.zeros(cfg.horizon + 1)
    x_x = np.zeros(3)
    clock = time.perf_counter_ns
    out = {}
    for solver in ("exact", "penalty"):
        ctrl = ConstrainedLaguerreMPC.from_config(model, dataclasses.replace(cfg, solver=solver))
        for case, speed in HARD_CASES.items():
            x_y = np.array([0.0, speed, 0.0])
            s = Samples()
            with gc_paused():
                ctrl.reset()
                ctrl.step(x_x, x_y, zero, zero, zero)  # warm-up
                for _ in range(calls):
                    ctrl.reset()
                    t0 = clock()
                    ctrl.step(x_x, x_y, zero, zero, zero)
                    t1 = clock()
                    s.add(t1 - t0, True)
            out[(solver, case)] = (s, ctrl.last_solution)
    return out
