"""``zmpwalk bench``: every benchmark in one run, the rows of the results file and the targets.

:func:`run_benchmarks` records the walking run, times the controllers and the solvers side by
side on it, the hard single ticks, the conventional LMPC, then (unless ``skip_sim``) the engine on
the simulated NAO, and returns the results document::

    {"machine": {...}, "versions": {...}, "settings": {...}, "scenario": "...",
     "results": [{"name", "median_us", "p99_us", "max_us", "calls", "notes", ...}, ...],
     "targets": [{"target", "measured", "met"}, ...]}
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from zmpwalk.bench.machine import machine_info, versions
from zmpwalk.bench.timing import CONTROL_PERIOD_US, Row, summarize, timer_floor_ns

__all__ = ["BenchSettings", "FULL", "QUICK", "run_benchmarks", "required_names", "SIM_NAMES"]

QP_SOLVERS = ("daqp", "daqp_model", "quadprog", "osqp")  # first: accuracy reference
CONVENTIONAL_SOLVERS = ("daqp", "daqp_model", "quadprog")  # exact solvers only
SIM_NAMES = (
    "engine.tick", "engine.controller", "sim.realtime_factor", "sim.physics_step",
    "sim.physics_realtime_factor", "engine.tick_long_walk", "engine.tick_support_change",
    "engine.tick_command_schedule", "engine.tick_per_physics_step",
)  # fmt: skip
#: how much slower a core of the NAO v6's Intel Atom E3845 (Silvermont, 1.91 GHz, no turbo, no
#: AVX) runs this code than a current desktop core: 6-7x on public single-thread scores of
#: Silvermont parts (an estimate: no E3845 score and no run on a NAO yet; the project's notes,
#: "The robot's clock"); the budget is LoLA's period, 12 ms
NAO_SLOWDOWN = (6.0, 7.0)
NAO_PERIOD_US = 12_000.0
#: "a few microseconds" taken as at most this per call
FEW_US = 5.0


@dataclass(frozen=True)
class BenchSettings:
    """How much of everything to run (:data:`FULL`, :data:`QUICK`)."""

    ticks: int | None  # ticks of the walking run (None: all 960)
    controller_passes: int  # replays of the run for the controllers
    qp_passes: int  # replays of the QPs for the third-party solvers
    qp_stride: int  # every qp_stride-th tick's QP for the third-party solvers
    conventional_stride: int  # every ...-th tick for the conventional LMPC
    conventional_passes: int
    hard_calls: int  # calls per hard case
    engine_steps: int
    engine_walks: int
    engine_max_ticks: int | None
    physics_calls: int
    long_steps: int = 300  # the long walk of engine.tick_long_walk
    schedule_s: float = 180.0  # the command schedule of engine.tick_command_schedule [s]
    quick: bool = False


FULL = BenchSettings(
    ticks=None, controller_passes=20, qp_passes=4, qp_stride=1, conventional_stride=1,
    conventional_passes=2, hard_calls=20, engine_steps=5, engine_walks=5, engine_max_ticks=None,
    physics_calls=2000,
)  # fmt: skip
QUICK = BenchSettings(
    ticks=450, controller_passes=2, qp_passes=1, qp_stride=2, conventional_stride=6,
    conventional_passes=1, hard_calls=2, engine_steps=2, engine_walks=1, engine_max_ticks=120,
    physics_calls=200, long_steps=12, schedule_s=8.0, quick=True,
)  # fmt: skip


def required_names(include_sim: bool = True) -> list[str]:
    """Every result name a run produces (the sim names only with ``include_sim``)."""
    names = ["preview.step", "lmpc.step"]
    for solver in ("exact", "penalty"):
        base = f"lmpc_constrained.{solver}"
        names += [base, f"{base}.active", f"{base}.inactive", f"{base}.hard_push",
                  f"{base}.infeasible"]  # fmt: skip
    for solver in QP_SOLVERS:
        names += [f"qp.{solver}", f"qp.{solver}.active"]
    for solver in CONVENTIONAL_SOLVERS:
        names += [f"conventional_mpc.{solver}", f"conventional_mpc.{solver}.active"]
    for base in ("lmpc_constrained.exact", "qp.daqp", "qp.daqp_model",
                 "conventional_mpc.daqp_model"):  # fmt: skip
        names += [f"{base}.straight", f"{base}.straight.active"]
    if include_sim:
        names += list(SIM_NAMES)
    return names


def _split(name: str, samples, notes: str, extra_all=None, extra_active=None, inactive=True):
    rows = [summarize(name, samples.select(), notes, **(extra_all or {}))]
    act = samples.select(True)
    if len(act):
        rows.append(summarize(f"{name}.active", act, "ticks with active rows at the exact optimum",
                              **(extra_active or {})))  # fmt: skip
    if inactive:
        rows.append(summarize(f"{name}.inactive", samples.select(False),
                              "ticks without active rows (unconstrained optimum feasible)"))
    return rows


def _fmt(v: float) -> str:
    return f"{v:.3g}"


def run_benchmarks(
    settings: BenchSettings = FULL,
    skip_sim: bool = False,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run every benchmark (see the module docstring); progress lines go to ``log``."""
    from zmpwalk.bench.walkrun import record_walking_run
    from zmpwalk.control.config import LMPCConfig

    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    t_start = time.perf_counter()
    cfg = LMPCConfig()

    log("recording the walking run (exact constrained LMPC on the Cart-and-Table simulator)")
    run = record_walking_run(settings.ticks, cfg)
    log(f"  {run.description}")
    rows = _controller_rows(run, settings, cfg, log)
    rows += _hard_tick_rows(settings, cfg, log)
    rows += _qp_solver_rows(run, settings, cfg, log)
    rows += _conventional_rows(run, settings, cfg, log)
    rows += _straight_walk_rows(settings, cfg, log)
    with_sim = not skip_sim
    if with_sim:
        rows += _simulated_nao_rows(settings, log)

    by_name = {r.name: r for r in rows}
    report = {
        "machine": {**machine_info(), "timer_floor_ns": timer_floor_ns()},
        "versions": versions(),
        "settings": {**asdict(settings), "skip_sim": bool(skip_sim),
                     "command": "zmpwalk bench" + (" --quick" if settings.quick else "")
                     + (" --skip-sim" if skip_sim else "")},  # fmt: skip
        "scenario": run.description
        + f"; the orientation window changes on {run.orientation_changes} ticks",
        "control_period_us": CONTROL_PERIOD_US,
        "duration_s": time.perf_counter() - t_start,
        "results": [r.to_json() for r in rows],
        "targets": evaluate_targets(by_name, with_sim),
    }
    return report


def _controller_rows(run, settings: BenchSettings, cfg, log) -> list[Row]:
    """The controllers, side by side on the same ticks of the walking run."""
    from zmpwalk.bench.controllers import time_controllers

    log(f"timing the controllers: {settings.controller_passes} passes of {run.n_ticks} ticks")
    ctl = time_controllers(run, settings.controller_passes, cfg=cfg)
    s = ctl["samples"]
    rows = [summarize("preview.step", s["preview.step"].select(),
                      "PreviewController.step, one axis per call (the engine makes two), "
                      "Np = 100, with the integral of the error")]  # fmt: skip
    rows.append(summarize("lmpc.step", s["lmpc.step"].select(),
                          "LaguerreMPC.step (unconstrained, eqs. 26-27), one axis per call, "
                          "Np = 100, N = 15, alpha = 0.8"))  # fmt: skip
    est = ctl["exact_stats"]
    rows += _split(
        "lmpc_constrained.exact", s["lmpc_constrained.exact"],
        f"ConstrainedLaguerreMPC.step, both axes, 30 variables, 200 two-sided rows (= 400 "
        f"one-sided), daqp; per pass: {est.qp_solves} QP solves of {est.ticks} ticks, "
        f"{est.constraint_builds} constraint rebuilds, {est.fallbacks} fallbacks",
    )  # fmt: skip
    pen = ctl["penalty"]
    gap = pen["gap"]
    gap_extra = {
        "gap_median": float(np.median(gap)) if len(gap) else None,
        "gap_max": float(np.max(gap)) if len(gap) else None,
        "gap_ticks": int(len(gap)),
    }
    pst = pen["stats"]
    gap_note = (
        f"relative horizon-cost gap vs exact over {len(gap)} active ticks: median "
        f"{_fmt(gap_extra['gap_median'] or math.nan)}, max {_fmt(gap_extra['gap_max'] or math.nan)}"
    )
    iters = pen["iterations"]
    rows += _split(
        "lmpc_constrained.penalty", s["lmpc_constrained.penalty"],
        f"the paper's Algorithm 1 (tol {pen['tol']:g} m, cap {pen['max_iter']} iterations, "
        f"fallback: relaxed rectangle via daqp); {gap_note}; statuses on active ticks "
        f"{pen['status']}; iterations median {int(np.median(iters)) if len(iters) else 0}, max "
        f"{int(iters.max()) if len(iters) else 0}; per pass {pst.fallbacks} fallbacks",
        extra_all=gap_extra, extra_active=gap_extra,
    )  # fmt: skip
    return rows


def _hard_tick_rows(settings: BenchSettings, cfg, log) -> list[Row]:
    """The hard single ticks (a push at the ankle limit, an infeasible QP), by name."""
    from zmpwalk.bench.controllers import time_hard_cases

    log(f"timing the hard single ticks ({settings.hard_calls} calls each)")
    hard = time_hard_cases(settings.hard_calls, cfg)
    hard_rows = {}
    for (solver, case), (smp, sol) in hard.items():
        name = f"lmpc_constrained.{solver}.{'hard_push' if case == 'capped' else case}"
        speed = 1.0 if case == "capped" else 1.5
        row = summarize(
            name, smp.select(),
            f"one tick from rest with the CoM at {speed} m/s sideways, standing reference "
            f"({'QP feasible' if case == 'capped' else 'QP infeasible'}): status {sol.status} "
            f"(solver: {sol.qp_status}), {sol.iterations} iterations, {sol.n_active} active rows, "
            f"relaxation {sol.relaxation * 1e3:.3g} mm",
            status=sol.status, qp_status=sol.qp_status, iterations=int(sol.iterations),
        )  # fmt: skip
        hard_rows[name] = row
    return [hard_rows[n] for n in sorted(hard_rows)]


def _qp_solver_rows(run, settings: BenchSettings, cfg, log) -> list[Row]:
    """The same QPs, third-party solvers through their own APIs."""
    from zmpwalk.bench.controllers import time_solvers
    from zmpwalk.bench.solvers import available_adapters
    from zmpwalk.bench.walkrun import QPSet

    qp_names, missing = available_adapters(QP_SOLVERS)
    if "daqp" not in qp_names:
        raise ValueError("the benchmarks need daqp (a dependency of zmpwalk)")
    lag = QPSet.laguerre(run, cfg)
    ticks = list(range(0, run.n_ticks, settings.qp_stride))
    log(f"timing QP solvers {', '.join(qp_names)} on {len(ticks)} QPs x {settings.qp_passes}")
    qpr = time_solvers(lag, qp_names, ticks, settings.qp_passes)
    rows: list[Row] = []
    for name in qp_names:
        acc = qpr["accuracy"][name]
        rows += _split(
            f"qp.{name}", qpr["samples"][name],
            f"same QPs as lmpc_constrained ({lag.n_variables} variables, 200 two-sided rows), "
            f"one QP per tick of the run incl. the ticks the controller skips; vs daqp: max "
            f"cost gap {_fmt(acc['max_cost_gap'])}, max violation {_fmt(acc['max_violation'])} "
            f"m, failures {acc['failures'] or 0}",
            extra_all={"accuracy": acc}, inactive=False,
        )  # fmt: skip
    for name in missing:
        log(f"  {name} is not installed: no qp.{name} row")
    return rows


def _conventional_rows(run, settings: BenchSettings, cfg, log) -> list[Row]:
    """Conventional LMPC: 2 Np variables, the same constraints."""
    from zmpwalk.bench.controllers import time_solvers
    from zmpwalk.bench.solvers import available_adapters
    from zmpwalk.bench.walkrun import QPSet

    conv = QPSet.conventional(run, cfg)
    cticks = list(range(0, run.n_ticks, settings.conventional_stride))
    cnames, _ = available_adapters(CONVENTIONAL_SOLVERS)
    log(f"timing conventional LMPC ({conv.n_variables} variables) on {len(cticks)} QPs x "
        f"{settings.conventional_passes}")
    cres = time_solvers(conv, cnames, cticks, settings.conventional_passes)
    rows: list[Row] = []
    for name in cnames:
        acc = cres["accuracy"][name]
        rows += _split(
            f"conventional_mpc.{name}", cres["samples"][name],
            f"input increments over the horizon, {conv.n_variables} variables, the same 200 "
            f"two-sided rows, Phi_conv = impulse responses of the embedded-integrator model; "
            f"vs daqp: max cost gap {_fmt(acc['max_cost_gap'])}, failures {acc['failures'] or 0}",
            extra_all={"accuracy": acc}, inactive=False,
        )  # fmt: skip
    return rows


def _straight_walk_rows(settings: BenchSettings, cfg, log) -> list[Row]:
    """The same walk without turning: the constraint matrix never changes."""
    from zmpwalk.bench.controllers import time_controllers, time_solvers
    from zmpwalk.bench.walkrun import QPSet, record_walking_run

    log("recording the straight walk (same steps and pushes, no turn)")
    straight = record_walking_run(settings.ticks, cfg, turn=0.0)
    log(f"  {straight.description}")
    sc = time_controllers(straight, max(1, settings.controller_passes // 4), cfg=cfg,
                          benches=("lmpc_constrained.exact",))  # fmt: skip
    rows = _split(
        "lmpc_constrained.exact.straight", sc["samples"]["lmpc_constrained.exact"],
        "as lmpc_constrained.exact on the straight walk (constant constraint matrix)",
        inactive=False,
    )  # fmt: skip
    sticks = list(range(0, straight.n_ticks, settings.qp_stride))
    sq = time_solvers(QPSet.laguerre(straight, cfg), ["daqp", "daqp_model"], sticks,
                      max(1, settings.qp_passes // 2))  # fmt: skip
    for name in ("daqp", "daqp_model"):
        rows += _split(f"qp.{name}.straight", sq["samples"][name],
                       f"as qp.{name} on the straight walk", inactive=False)  # fmt: skip
    sticks = list(range(0, straight.n_ticks, settings.conventional_stride))
    scv = time_solvers(QPSet.conventional(straight, cfg), ["daqp", "daqp_model"], sticks, 1)
    rows += _split(
        "conventional_mpc.daqp_model.straight", scv["samples"]["daqp_model"],
        "as conventional_mpc.daqp_model on the straight walk: the matrix is set up once, each "
        "QP warm-starts from the previous one's active set",
        inactive=False,
    )  # fmt: skip
    return rows


def _simulated_nao_rows(settings: BenchSettings, log) -> list[Row]:
    """The closed loop on the simulated NAO: engine tick, real-time factors, physics step."""
    from zmpwalk.bench.engine import time_engine_walk, time_physics

    log(f"walking {settings.engine_steps} steps with the engine on MujocoNao (ideal sensors)"
        f", {settings.engine_walks} walks")
    eng = time_engine_walk(settings.engine_steps, settings.engine_walks,
                           max_ticks=settings.engine_max_ticks)  # fmt: skip
    log(f"  {eng['stop']}")
    walk_note = (
        f"{eng['controller_name']} ({eng['solver']}), ideal sensors, {eng['walks']} walks of "
        f"{settings.engine_steps} steps planned ({eng['planned_s']:.2f} s each): "
        f"{eng['stop']}; {len(eng['tick'])} ticks timed (5 warm-up ticks per walk discarded)"
    )
    rows = [summarize("engine.tick", eng["tick"].select(),
                      "tick_us of WalkEngine.tick (estimation, planning, control, swing, "
                      "IK; without physics); " + walk_note)]  # fmt: skip
    rows.append(summarize("engine.controller", eng["controller"].select(),
                          "controller_us of the same ticks (the controller adapter's step)"))
    rows.append(Row(
        "sim.realtime_factor", value=float(eng["realtime_factor"]), calls=len(eng["loop"]),
        notes=f"simulated time / wall time of the loop (engine tick + robot.step()): "
        f"{eng['sim_time_s']:.2f} s in {eng['wall_time_s']:.3f} s; " + walk_note,
        extra={"fell": "FELL" in eng["stop"], "stop": eng["stop"],
               "sim_time_s": eng["sim_time_s"], "wall_time_s": eng["wall_time_s"]},
    ))  # fmt: skip
    log(f"timing MujocoNao.step() alone ({settings.physics_calls} calls)")
    phy = time_physics(settings.physics_calls)
    rows.append(summarize(
        "sim.physics_step", phy["step"].select(),
        f"MujocoNao.step() with fixed targets (standing): {phy['substeps']} physics steps of "
        f"{phy['physics_dt'] * 1e3:g} ms + forward + sensors = 10 ms of simulated time",
    ))  # fmt: skip
    rows.append(Row(
        "sim.physics_realtime_factor", value=float(phy["realtime_factor"]),
        calls=len(phy["step"]), notes="simulated time / wall time of robot.step() alone",
    ))  # fmt: skip
    rows += _long_walk_rows(settings, log, rows[0], rows[-2])
    return rows


def _long_walk_rows(settings: BenchSettings, log, short: Row, physics: Row) -> list[Row]:
    """The engine tick however long the walk: a long walk, its changes of support, a changing
    command schedule, and the tick against the physics step of the same run."""
    from zmpwalk.bench.engine import time_command_schedule, time_long_walk

    log(f"walking {settings.long_steps} steps at 0.21 m/s (ideal sensors)")
    long = time_long_walk(settings.long_steps)
    log(f"  {long['stop']}")
    log(f"walking a {settings.schedule_s:g} s random command schedule (ideal sensors)")
    sched = time_command_schedule(settings.schedule_s)
    log(f"  {sched['stop']}")
    rows = [
        summarize("engine.tick_long_walk", long["tick"].select(),
                  f"tick_us over a whole walk of {settings.long_steps} steps at 0.21 m/s "
                  f"(default gait, ideal sensors; {long['ticks']} ticks): {long['stop']}"),
        summarize("engine.tick_support_change", long["support_change"].select(),
                  "tick_us of the first single-support tick of each step of that walk (the "
                  "re-anchoring on the measured foot)"),
        summarize("engine.tick_command_schedule", sched["tick"].select(),
                  f"tick_us over an open-ended walk of {settings.schedule_s:g} s, "
                  f"{sched['commands']} random commands (a new one every 1-4 s, "
                  f"zmpwalk.bench.engine.random_schedule): {sched['stop']}"),
    ]  # fmt: skip
    rows.append(Row(
        "engine.tick_per_physics_step", value=short.median_us / physics.median_us,
        calls=short.calls,
        notes="median engine.tick / median sim.physics_step, measured in this run "
        f"(p99: {short.p99_us / physics.median_us:.2f}x the physics step's median)",
        extra={"p99_ratio": short.p99_us / physics.median_us},
    ))  # fmt: skip
    return rows


def _long_walk_targets(rows: dict[str, Row]) -> list[dict]:
    """Bounded ticks (a long walk and a command schedule against the short walk), the tick
    against the physics step, and the budget on the NAO's CPU."""
    names = ("engine.tick", "engine.tick_long_walk", "engine.tick_command_schedule",
             "engine.tick_per_physics_step")  # fmt: skip
    if not all(n in rows for n in names):
        return []
    short, ratio = rows["engine.tick"], rows["engine.tick_per_physics_step"]
    out = []
    for name in names[1:3]:
        r = rows[name]
        within = (abs(r.median_us / short.median_us - 1.0) <= 0.2
                  and abs(r.p99_us / short.p99_us - 1.0) <= 0.2)  # fmt: skip
        out.append(_target(
            f"{name}: median and p99 within 20 % of the short walk's, max at most 5x its median",
            f"median {r.median_us:.0f} us ({r.median_us / short.median_us:.2f}x), p99 "
            f"{r.p99_us:.0f} us ({r.p99_us / short.p99_us:.2f}x), max {r.max_us:.0f} us "
            f"({r.max_us / r.median_us:.1f}x its median)",
            within and r.max_us <= 5.0 * r.median_us,
        ))  # fmt: skip
    p99_ratio = ratio.extra["p99_ratio"]
    out.append(_target(
        "engine tick: median at most 1.0x, p99 at most 2.5x the physics step (one run)",
        f"median {ratio.value:.2f}x, p99 {p99_ratio:.2f}x", ratio.value <= 1.0 and p99_ratio <= 2.5,
    ))  # fmt: skip
    worst = max(rows[n].extra.get("p999_us", rows[n].p99_us) for n in names[:3])
    lo, hi = NAO_SLOWDOWN
    out.append(_target(
        f"on the NAO's Atom E3845 (estimated {lo:g}-{hi:g}x slower per core): the worst p99.9 "
        f"tick within LoLA's {NAO_PERIOD_US / 1e3:g} ms",
        f"p99.9 {worst:.0f} us here, {worst * lo / 1e3:.1f}-{worst * hi / 1e3:.1f} ms there",
        worst * hi <= NAO_PERIOD_US,
    ))  # fmt: skip
    return out


def _target(text: str, measured: str, met: bool | None) -> dict:
    return {"target": text, "measured": measured, "met": met}


def evaluate_targets(rows: dict[str, Row], with_sim: bool = True) -> list[dict]:
    """The suite's targets against the measured rows (``met`` None: not measured in this run)."""
    return (_exact_solver_targets(rows) + _penalty_solver_targets(rows)
            + _conventional_targets(rows) + _fast_step_targets(rows)
            + _simulated_nao_targets(rows, with_sim))


def _exact_solver_targets(rows: dict[str, Row]) -> list[dict]:
    out = []
    ex_act = rows.get("lmpc_constrained.exact.active")
    dq_act = rows.get("qp.daqp.active")
    if ex_act:
        out.append(_target(
            "constrained LMPC step, exact, active constraints: p99 < 200 us",
            f"p99 {ex_act.p99_us:.0f} us (median {ex_act.median_us:.0f} us)",
            ex_act.p99_us < 200.0,
        ))  # fmt: skip
    if ex_act and dq_act:
        out.append(_target(
            "... and no slower than daqp on the same QP",
            f"median {ex_act.median_us:.0f} vs {dq_act.median_us:.0f} us, p99 "
            f"{ex_act.p99_us:.0f} vs {dq_act.p99_us:.0f} us (bare daqp.solve)",
            ex_act.median_us <= dq_act.median_us and ex_act.p99_us <= dq_act.p99_us,
        ))  # fmt: skip
    return out


def _penalty_solver_targets(rows: dict[str, Row]) -> list[dict]:
    out = []
    worst = [rows[n] for n in ("lmpc_constrained.penalty.hard_push",
                               "lmpc_constrained.penalty.infeasible") if n in rows]
    pen = rows.get("lmpc_constrained.penalty")
    if worst and pen:
        stops = all(r.extra.get("status", "").startswith("fallback") for r in worst)
        w = max(r.max_us for r in worst)
        out.append(_target(
            "penalty solver: worst case bounded (iteration cap with a safe fallback)",
            f"cap reached -> fallback on the hard ticks: {stops}; worst {w / 1e3:.1f} ms = "
            f"{w / CONTROL_PERIOD_US:.1f} control periods; worst on the walk "
            f"{pen.max_us / 1e3:.1f} ms",
            stops,
        ))  # fmt: skip
        out.append(_target(
            "penalty solver: optimality gap reported",
            f"median {_fmt(pen.extra.get('gap_median') or math.nan)}, max "
            f"{_fmt(pen.extra.get('gap_max') or math.nan)} (relative horizon cost vs exact, "
            f"{pen.extra.get('gap_ticks')} active ticks)",
            pen.extra.get("gap_ticks", 0) > 0,
        ))  # fmt: skip
    return out


def _conventional_targets(rows: dict[str, Row]) -> list[dict]:
    out = []
    ex_act = rows.get("lmpc_constrained.exact.active")
    conv = [n for n in rows if n.startswith("conventional_mpc.") and n.endswith(".active")
            and ".straight" not in n]  # fmt: skip
    ex_all = rows.get("lmpc_constrained.exact")
    if conv and ex_act and ex_all:
        fastest_name = min(conv, key=lambda n: rows[n].median_us)
        fastest = rows[fastest_name]
        base = fastest_name[: -len(".active")]
        solver = base.split(".", 1)[1]
        ratio = fastest.median_us / ex_act.median_us
        ratio_all = rows[base].median_us / ex_all.median_us
        same = rows.get(f"qp.{solver}.active")
        qp_only = (
            f"; QP alone, same solver: {fastest.median_us / same.median_us:.0f}x "
            f"(qp.{solver}.active median {same.median_us:.0f} us)"
            if same else ""
        )
        out.append(_target(
            "constrained LMPC at least 10x faster than conventional LMPC (fastest exact solver)",
            f"{solver} is the fastest: median {fastest.median_us:.0f} us on the active ticks = "
            f"{ratio:.1f}x the Laguerre step ({ratio_all:.0f}x over all ticks, where the Laguerre "
            f"step usually skips the QP){qp_only}",
            ratio >= 10.0,
        ))  # fmt: skip
    st_l = rows.get("lmpc_constrained.exact.straight.active")
    st_c = rows.get("conventional_mpc.daqp_model.straight.active")
    st_q = rows.get("qp.daqp_model.straight.active")
    if st_l and st_c:
        qp_only = (
            f"; QP alone (daqp.Model both): {st_c.median_us / st_q.median_us:.1f}x" if st_q else ""
        )
        out.append(_target(
            "... the same on the straight walk (constant constraint matrix)",
            f"conventional daqp_model median {st_c.median_us:.0f} us on the active ticks = "
            f"{st_c.median_us / st_l.median_us:.1f}x the Laguerre step "
            f"({st_l.median_us:.0f} us){qp_only}",
            st_c.median_us / st_l.median_us >= 10.0,
        ))  # fmt: skip
    return out


def _fast_step_targets(rows: dict[str, Row]) -> list[dict]:
    out = []
    few = [rows[n] for n in ("preview.step", "lmpc.step") if n in rows]
    if few:
        out.append(_target(
            f"preview and unconstrained LMPC steps: a few microseconds (<= {FEW_US:g} us)",
            ", ".join(f"{r.name} median {r.median_us:.1f} us (p99 {r.p99_us:.1f})" for r in few),
            all(r.median_us <= FEW_US for r in few),
        ))  # fmt: skip
    return out


def _simulated_nao_targets(rows: dict[str, Row], with_sim: bool) -> list[dict]:
    out = []
    if with_sim and "engine.tick" in rows:
        tick = rows["engine.tick"]
        out.append(_target(
            "one full engine tick under 1 ms median",
            f"median {tick.median_us:.0f} us, p99 {tick.p99_us:.0f} us", tick.median_us < 1000.0,
        ))  # fmt: skip
        rtf, phy = rows["sim.realtime_factor"], rows["sim.physics_realtime_factor"]
        out.append(_target(
            "simulated NAO at least 10x faster than real time: closed loop (engine + physics)",
            f"{rtf.value:.1f}x"
            + (" (the robot fell: the ticks before the fall)" if rtf.extra.get("fell") else ""),
            rtf.value >= 10.0,
        ))  # fmt: skip
        out.append(_target(
            "simulated NAO at least 10x faster than real time: physics alone (robot.step())",
            f"{phy.value:.1f}x", phy.value >= 10.0,
        ))  # fmt: skip
        out += _long_walk_targets(rows)
    else:
        out.append(_target("engine tick / real-time factor", "not measured (--skip-sim)", None))
    return out
