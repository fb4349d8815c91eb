"""``zmpwalk bench``: the command's output schema and the benchmark's own computations.

No timing is asserted anywhere (machines are shared and noisy): the tests check that the
command runs and writes the documented schema, and that the QPs it times are the right ones
(against independent computations).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from zmpwalk.bench import BenchSettings, required_names, run_benchmarks
from zmpwalk.bench.machine import cpu_model, machine_info
from zmpwalk.bench.report import format_table, write_json
from zmpwalk.bench.solvers import make_adapter, objective, violation
from zmpwalk.bench.suite import SIM_NAMES, evaluate_targets
from zmpwalk.bench.timing import Row, Samples, summarize
from zmpwalk.bench.walkrun import (
    QPSet,
    conventional_prediction,
    record_walking_run,
)
from zmpwalk.cli import main
from zmpwalk.control.config import LMPCConfig
from zmpwalk.control.laguerre import LaguerreBasis
from zmpwalk.control.lmpc import embedded_integrator, prediction_matrices
from zmpwalk.control.qp import solve_qp
from zmpwalk.model import CartTable

TIME_KEYS = ("median_us", "p99_us", "max_us")


@pytest.fixture(scope="module")
def short_run():
    # the first pushes of the study's scenario: active rows from tick ~150 on
    return record_walking_run(260)


# ------------------------------------------------------------------ the command and its schema
def test_quick_bench_writes_the_schema(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert set(report["machine"]) >= {"cpu", "cores", "python", "numpy", "blas"}
    assert report["machine"]["cores"] >= 1 and report["machine"]["cpu"]
    assert isinstance(report["versions"], dict) and report["versions"]["numpy"]
    rows = {r["name"]: r for r in report["results"]}
    assert len(rows) == len(report["results"])  # names are unique
    missing = set(required_names(include_sim=True)) - set(rows)
    assert not missing
    for name, r in rows.items():
        assert isinstance(r["notes"], str)
        assert isinstance(r["calls"], int) and r["calls"] > 0, name
        if name in ("sim.realtime_factor", "sim.physics_realtime_factor",
                    "engine.tick_per_physics_step"):  # fmt: skip
            assert "median_us" not in r and "p99_us" not in r
            assert r["value"] > 0 and math.isfinite(r["value"])
            continue
        assert "value" not in r, name
        for key in TIME_KEYS:
            assert r[key] > 0 and math.isfinite(r[key]), (name, key)
        assert r["median_us"] <= r["p99_us"] <= r["max_us"], name
    pen = rows["lmpc_constrained.penalty"]
    assert pen["gap_ticks"] > 0 and 0 <= pen["gap_median"] <= pen["gap_max"]
    assert all(t["met"] in (True, False) for t in report["targets"])
    table = capsys.readouterr().out
    for name in rows:
        assert name in table
    assert "med/10ms" in table and "targets:" in table


def test_skip_sim_leaves_out_the_closed_loop():
    tiny = BenchSettings(
        ticks=220, controller_passes=1, qp_passes=1, qp_stride=4, conventional_stride=20,
        conventional_passes=1, hard_calls=1, engine_steps=1, engine_walks=1, engine_max_ticks=1,
        physics_calls=1,
    )  # fmt: skip
    report = run_benchmarks(tiny, skip_sim=True, log=lambda _msg: None)
    names = {r["name"] for r in report["results"]}
    assert names == set(required_names(include_sim=False))
    assert not names & set(SIM_NAMES)
    assert [t["met"] for t in report["targets"]][-1] is None  # the sim target: not measured


# ------------------------------------------------------------------ the QPs being timed
def test_conventional_prediction_is_the_impulse_response():
    model = CartTable()
    ae, be, ce = embedded_integrator(model)
    horizon = 30
    phi = conventional_prediction(ae, be, ce, horizon)
    brute = np.zeros((horizon, horizon))
    for i in range(horizon):  # simulate a unit increment at sample i, from x_e = 0
        x = np.zeros(4)
        for m in range(horizon):
            x = ae @ x + be * (1.0 if m == i else 0.0)
            brute[m, i] = ce @ x  # ZMP at k + m + 1
    np.testing.assert_allclose(phi, brute, rtol=1e-12, atol=1e-15)
    assert np.all(np.triu(phi, 1) == 0.0)


def test_laguerre_prediction_is_the_conventional_one_restricted():
    # Delta u(k+i) = L(i)^T eta (eq. 20), so Phi = Phi_conv [L(0); ...; L(Np-1)] (eqs. 21-25)
    cfg = LMPCConfig()
    ae, be, ce = embedded_integrator(CartTable())
    basis = LaguerreBasis(cfg.alpha, cfg.n)
    _, phi = prediction_matrices(ae, be, ce, basis, cfg.horizon)
    phi_conv = conventional_prediction(ae, be, ce, cfg.horizon)
    np.testing.assert_allclose(phi_conv @ basis.sequence(cfg.horizon), phi, rtol=1e-10,
                               atol=1e-13 * np.abs(phi).max())  # fmt: skip


def test_recorded_qps_match_the_controller_and_the_conventional_restriction(short_run):
    run = short_run  # record_walking_run already checked f, A, bounds against last_qp()
    assert run.active.sum() > 0 and (~run.active).sum() > 0
    assert np.array_equal(run.solved, run.active)
    cfg = LMPCConfig()
    lag, conv = QPSet.laguerre(run, cfg), QPSet.conventional(run, cfg)
    assert lag.n_variables == 2 * cfg.n and conv.n_variables == 2 * cfg.horizon
    seq = LaguerreBasis(cfg.alpha, cfg.n).sequence(cfg.horizon)
    lift = np.kron(np.eye(2), seq)  # eta (both axes) -> Delta U (both axes)
    for k in (0, int(np.flatnonzero(run.active)[0]), run.n_ticks - 1):
        f_l, a_l, up_l, lo_l = lag.qp(k)
        f_c, a_c, up_c, lo_c = conv.qp(k)
        np.testing.assert_allclose(lift.T @ f_c, f_l, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(a_c @ lift, a_l, rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(up_c, up_l)
        np.testing.assert_array_equal(lo_c, lo_l)
        assert a_l.shape == (2 * cfg.horizon, 2 * cfg.n)  # 200 two-sided = 400 one-sided rows


def test_solver_adapters_agree_with_zmpwalk_exact_solver(short_run):
    lag = QPSet.laguerre(short_run)
    ticks = np.flatnonzero(short_run.active)[:3]
    adapters = [make_adapter(n, lag.H) for n in ("daqp", "daqp_model", "quadprog", "osqp")]
    for k in ticks:
        f, a, upper, lower = lag.qp(int(k))
        ref = solve_qp(lag.H, f, a, upper, lower=lower, solver="exact")
        assert ref.status == "optimal" and len(ref.active) > 0
        cost_ref = ref.objective + lag.constant(int(k))
        for ad in adapters:
            ad.prepare(f, a, upper, lower)
            ad.solve()
            x, status = ad.answer()
            assert status == "optimal", (ad.name, status)
            cost = objective(lag.H, f, x) + lag.constant(int(k))
            tol = 1e-2 if ad.name == "osqp" else 1e-8  # osqp: first-order, eps 1e-5
            assert abs(cost - cost_ref) <= tol * cost_ref, ad.name
            assert violation(a, upper, lower, x) <= (1e-4 if ad.name == "osqp" else 1e-7)


def test_replayed_controllers_see_the_recorded_qps(short_run):
    from zmpwalk.bench.controllers import time_controllers

    out = time_controllers(short_run, passes=1, warmup=10)
    n = short_run.n_ticks
    assert len(out["samples"]["preview.step"]) == 2 * n  # one call per axis
    assert len(out["samples"]["lmpc_constrained.exact"]) == n
    # replay reproduces the exact costs (else time_controllers raises); the penalty method's
    # answer is feasible, so it can only cost more than the exact optimum
    gap = out["penalty"]["gap"]
    assert len(gap) == short_run.active.sum()
    assert np.all(gap >= -1e-9)


def test_hard_cases_end_in_the_documented_fallbacks():
    from zmpwalk.bench.controllers import time_hard_cases

    out = time_hard_cases(calls=1)
    _, sol = out[("penalty", "capped")]
    assert sol.qp_status == "iteration_limit" and sol.fallback
    _, sol = out[("exact", "capped")]
    assert sol.status == "optimal"  # the same QP is feasible
    for solver in ("exact", "penalty"):
        _, sol = out[(solver, "infeasible")]
        assert sol.fallback and sol.relaxation > 0


# ------------------------------------------------------------------ timing and report plumbing
def test_summarize_and_tags():
    s = Samples()
    for i, ns in enumerate([1000, 2000, 3000, 4000, 100_000]):
        s.add(ns, tag=i % 2 == 0)
    np.testing.assert_array_equal(s.select(True), [1.0, 3.0, 100.0])
    np.testing.assert_array_equal(s.select(False), [2.0, 4.0])
    row = summarize("x", s.select())
    assert row.median_us == 3.0 and row.max_us == 100.0 and row.calls == 5
    assert row.p99_us == pytest.approx(np.percentile([1, 2, 3, 4, 100], 99))
    with pytest.raises(ValueError, match="no timed calls"):
        summarize("empty", np.array([]))


def test_ratio_rows_have_a_value_and_no_times(tmp_path):
    ratio = Row("sim.realtime_factor", value=12.5, calls=3, notes="n")
    timed = summarize("engine.tick", np.array([500.0, 700.0]))
    js = ratio.to_json()
    assert js["value"] == 12.5 and "median_us" not in js
    assert timed.to_json()["median_period_fraction"] == pytest.approx(0.06)
    report = {"results": [timed.to_json(), js, {**timed.to_json(), "max_us": math.nan}]}
    path = write_json(report, tmp_path / "r.json")
    assert json.loads(path.read_text())["results"][2]["max_us"] is None  # NaN -> null
    table = format_table({"results": report["results"][:2]})
    assert "value 12.5x" in table and "6 %" in table


def test_targets_follow_the_thresholds():
    def rows(p99_exact, conv_median, tick_median, rtf):
        r = {
            "lmpc_constrained.exact.active": summarize("a", np.array([100.0, p99_exact])),
            "lmpc_constrained.exact": summarize("b", np.array([50.0])),
            "qp.daqp.active": summarize("c", np.array([300.0])),
            "conventional_mpc.daqp.active": summarize("d", np.array([conv_median])),
            "conventional_mpc.daqp": summarize("e", np.array([conv_median])),
            "preview.step": summarize("f", np.array([3.0])),
            "lmpc.step": summarize("g", np.array([6.0])),
            "engine.tick": summarize("h", np.array([tick_median])),
            "sim.realtime_factor": Row("i", value=rtf),
            "sim.physics_realtime_factor": Row("j", value=rtf),
        }
        return {t["target"]: t["met"] for t in evaluate_targets(r)}

    good = rows(p99_exact=150.0, conv_median=5000.0, tick_median=900.0, rtf=11.0)
    bad = rows(p99_exact=250.0, conv_median=500.0, tick_median=1100.0, rtf=9.0)
    for text in good:
        if "p99 < 200" in text or "10x faster than conventional" in text:
            assert good[text] is True and bad[text] is False
        if "engine tick" in text or "real time" in text:
            assert good[text] is True and bad[text] is False
        if "few microseconds" in text:  # lmpc.step at 6 us is not "a few" (<= 5 us)
            assert good[text] is False and bad[text] is False


def test_machine_info(tmp_path):
    fake = tmp_path / "cpuinfo"
    fake.write_text("processor\t: 0\nmodel name\t: Test CPU @ 1 GHz\nflags\t: x\n")
    assert cpu_model(fake) == "Test CPU @ 1 GHz"
    assert cpu_model(tmp_path / "missing")  # falls back to platform info, never empty
    info = machine_info()
    assert set(info) >= {"cpu", "cores", "python", "numpy", "blas"}
    assert isinstance(info["blas"], dict) and "name" in info["blas"]
