"""Constrained Laguerre LMPC (eqs. 28-31) on the model-level simulator."""

import numpy as np
import pytest
from scipy.optimize import linprog

from zmpwalk.control import ConstrainedLaguerreMPC, LaguerreMPC, solve_qp
from zmpwalk.control.qp import QPResult
from zmpwalk.model import CartTable
from zmpwalk.sim import reference_window
from zmpwalk.sim.scenarios import (
    lateral_push_scenario,
    run_constrained,
    run_unconstrained,
    walking_reference,
)

MODEL = CartTable()
HALF = np.array([0.08, 0.045])  # default foot_size / 2


def rotate_into_support(err_xy: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """(n, 2) world-frame errors -> support-frame errors with explicit 2x2 rotations R(theta)^T."""
    out = np.empty_like(err_xy)
    for i, (e, th) in enumerate(zip(err_xy, theta, strict=True)):
        rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        out[i] = rot.T @ e
    return out


def test_equals_two_unconstrained_controllers_when_no_row_is_active():
    ref = walking_reference(n_steps=4, turn=0.05)
    for solver in ("exact", "penalty"):
        ctrl = ConstrainedLaguerreMPC(MODEL, solver=solver)
        uncon = [LaguerreMPC(MODEL), LaguerreMPC(MODEL)]
        out_c = run_constrained(ref, ctrl)
        out_u = run_unconstrained(ref, uncon)
        assert ctrl.stats.unconstrained == ctrl.stats.ticks == len(ref.zmp)
        np.testing.assert_allclose(out_c["u"], out_u["u"], rtol=1e-9, atol=1e-9)


def test_constraint_rows_are_the_rotated_predicted_error():
    rng = np.random.default_rng(2)
    ctrl = ConstrainedLaguerreMPC(MODEL, horizon=100)
    theta = np.cumsum(rng.normal(0, 0.05, 101))
    zx, zy = rng.normal(0, 0.02, 101), rng.normal(0, 0.02, 101)
    x_prev = (rng.normal(0, 0.01, 3), rng.normal(0, 0.01, 3))
    ctrl.step(x_prev[0], x_prev[1], zx, zy, theta)
    x = (rng.normal(0, 0.01, 3), rng.normal(0, 0.01, 3))
    ctrl.step(x[0], x[1], zx, zy, theta)
    qp = ctrl.last_qp()
    eta = rng.normal(0, 1.0, 30)
    xe = [np.concatenate([x[i] - x_prev[i], [MODEL.c @ x[i]]]) for i in range(2)]
    eta2 = eta.reshape(2, 15)
    pred = np.column_stack([ctrl.T @ xe[i] + ctrl.Phi @ eta2[i] for i in range(2)])
    local = rotate_into_support(pred - np.column_stack([zx[1:], zy[1:]]), theta[1:])
    # rows: A eta + offset = local error, offset = half size - upper = -half size - lower
    offset = np.concatenate([np.full(100, 0.08), np.full(100, 0.045)]) - qp["upper"]
    np.testing.assert_allclose(qp["A"] @ eta + offset, local.T.reshape(-1), atol=1e-12)
    np.testing.assert_allclose(qp["lower"], qp["upper"] - np.repeat([0.16, 0.09], 100), atol=1e-15)
    # the horizon cost of the record: ||Z_ref - Z||^2 + r ||eta||^2 = eta'H eta + f'eta + constant
    e = pred - np.column_stack([zx[1:], zy[1:]])
    cost = np.sum(e**2) + ctrl.r * eta @ eta
    assert eta @ qp["H"] @ eta + qp["f"] @ eta + qp["constant"] == pytest.approx(cost, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("solver, tol", [("exact", 1e-7), ("penalty", 1e-6)])
def test_keeps_predicted_and_realised_zmp_inside_the_rectangle_under_a_push(solver, tol):
    ref, pushes = lateral_push_scenario(turn=0.08, force=12.0)
    ctrl = ConstrainedLaguerreMPC(MODEL, solver=solver)
    predicted_worst = [0.0]

    def check_prediction(k, c):  # independent of last_solution.max_violation
        wt = np.asarray(ref.theta)[np.minimum(np.arange(k + 1, k + 101), len(ref.theta) - 1)]
        idx = np.minimum(np.arange(k + 1, k + 101), len(ref.zmp) - 1)
        local = rotate_into_support(c.predicted_zmp() - ref.zmp[idx], wt)
        predicted_worst[0] = max(predicted_worst[0], float(np.max(np.abs(local) - HALF)))

    out = run_constrained(ref, ctrl, pushes, per_tick=check_prediction)
    assert ctrl.stats.active_ticks >= 5 and ctrl.stats.fallbacks == 0
    assert predicted_worst[0] <= tol
    assert np.max(out["realised_violation"]) <= tol
    # the same push takes the unconstrained controller's ZMP well outside the rectangle
    free = run_unconstrained(ref, [LaguerreMPC(MODEL), LaguerreMPC(MODEL)], pushes)
    local_free = rotate_into_support(free["err"], ref.theta)
    assert np.max(np.abs(local_free) - HALF) > 0.01


def test_exact_answer_is_the_optimum_of_the_controllers_qp():
    ctrl = ConstrainedLaguerreMPC(MODEL)
    x_y = np.array([0.0, 0.25, 0.0])  # lateral velocity: constraints become active
    theta = np.full(101, 0.3)
    ctrl.step(np.zeros(3), x_y, np.zeros(101), np.zeros(101), theta)
    sol = ctrl.last_solution
    assert sol.status == "optimal" and sol.n_active > 0
    qp = ctrl.last_qp()
    ref = solve_qp(qp["H"], qp["f"], qp["A"], qp["upper"], lower=qp["lower"], solver="quadprog")
    np.testing.assert_allclose(ctrl.eta, ref.x, atol=1e-6 * np.abs(ref.x).max())
    assert sol.objective == pytest.approx(ref.objective, rel=1e-9)
    assert sol.cost == pytest.approx(ref.objective + qp["constant"], rel=1e-9)
    pen = ConstrainedLaguerreMPC(MODEL, solver="penalty")
    pen.step(np.zeros(3), x_y, np.zeros(101), np.zeros(101), theta)
    assert pen.last_solution.status == "feasible"
    assert pen.last_solution.max_violation <= 1e-6
    assert pen.last_solution.cost >= sol.cost * (1 - 1e-9)


def test_orientation_cache_rebuilds_only_for_new_windows():
    straight = walking_reference(n_steps=4)
    ctrl = ConstrainedLaguerreMPC(MODEL)
    run_constrained(straight, ctrl)
    assert ctrl.stats.orientation_updates == 1 and ctrl.stats.constraint_builds == 0
    turning = walking_reference(n_steps=4, turn=0.1)
    ctrl = ConstrainedLaguerreMPC(MODEL)
    run_constrained(turning, ctrl)
    windows = [reference_window(turning.theta, k, 101)[1:] for k in range(len(turning.theta))]
    changes = 1 + sum(not np.array_equal(a, b) for a, b in zip(windows, windows[1:], strict=False))
    assert ctrl.stats.orientation_updates == changes < len(turning.theta)


def test_infeasible_qp_falls_back_to_the_smallest_relaxation():
    ctrl = ConstrainedLaguerreMPC(MODEL)
    x_y = np.array([0.1, 0.7, 0.0])  # 10 cm off and 0.7 m/s sideways: infeasible
    zeros = np.zeros(101)
    u = ctrl.step(np.zeros(3), x_y, zeros, zeros, zeros)
    sol = ctrl.last_solution
    assert np.all(np.isfinite(u))
    assert sol.status == "fallback_relaxed" and sol.qp_status == "infeasible" and sol.fallback
    assert ctrl.stats.fallbacks == ctrl.stats.infeasible == ctrl.stats.fallback_relaxed == 1
    assert 0 < sol.max_violation <= sol.relaxation + 1e-7
    # the relaxation is (nearly) the smallest one: compare with the LP min s, s.t. the grown rows
    qp = ctrl.last_qp()
    a, m = qp["A"], qp["A"].shape[0]
    ones = np.ones((m, 1))
    lp = linprog(
        np.r_[np.zeros(a.shape[1]), 1.0],
        A_ub=np.block([[a, -ones], [-a, -ones]]),
        b_ub=np.r_[qp["upper"], -qp["lower"]],
        bounds=[(None, None)] * a.shape[1] + [(0, None)],
        method="highs",
    )
    assert lp.status == 0 and lp.x[-1] > 0.0
    assert lp.x[-1] <= sol.relaxation <= 1.003 * lp.x[-1] + 2e-6
    grown = solve_qp(
        qp["H"], qp["f"], a, qp["upper"] + sol.relaxation, lower=qp["lower"] - sol.relaxation,
        solver="quadprog",
    )
    assert grown.ok
    np.testing.assert_allclose(ctrl.eta, grown.x, atol=1e-6 * np.abs(grown.x).max())


def test_penalty_iteration_cap_falls_back_and_is_counted():
    ctrl = ConstrainedLaguerreMPC(MODEL, solver="penalty", solver_options={"max_iter": 100})
    zeros = np.zeros(101)
    ctrl.step(np.zeros(3), np.array([0.1, 0.7, 0.0]), zeros, zeros, zeros)
    sol = ctrl.last_solution
    assert sol.qp_status == "iteration_limit" and sol.status == "fallback_relaxed"
    assert ctrl.stats.iteration_limit == ctrl.stats.fallbacks == 1
    # a feasible tick afterwards is solved normally
    ctrl.reset()
    ctrl.step(np.zeros(3), np.zeros(3), zeros, zeros, zeros)
    assert ctrl.last_solution.status == "unconstrained"


def test_last_resort_is_the_unconstrained_optimum(monkeypatch):
    ctrl = ConstrainedLaguerreMPC(MODEL)
    failed = QPResult(
        np.full(31, np.nan), "failed", 0, np.nan, np.inf, np.zeros(0, int), np.zeros(1), "exact"
    )
    monkeypatch.setattr(ctrl.margin_solver, "solve_bounded", lambda *a, **k: failed)
    zeros = np.zeros(101)
    x_y = np.array([0.1, 0.7, 0.0])
    u = ctrl.step(np.zeros(3), x_y, zeros, zeros, zeros)
    assert ctrl.last_solution.status == "fallback_unconstrained"
    assert ctrl.stats.fallback_unconstrained == 1
    free = LaguerreMPC(MODEL)
    assert u[1] == pytest.approx(free.step(x_y, zeros), rel=1e-9)


@pytest.mark.slow
def test_tracks_at_least_as_well_as_preview_with_half_the_peak_jerk_under_a_push():
    pytest.importorskip("zmpwalk.control.preview")
    from zmpwalk.sim.scenarios import run_preview

    ref, pushes = lateral_push_scenario(turn=0.0, force=8.0)
    lmpc = run_constrained(ref, ConstrainedLaguerreMPC(MODEL), pushes)
    prev = run_preview(ref, MODEL, pushes, horizon=100, qe=1.0, qx=None, r=1e-6)
    rmse = lambda o: np.sqrt(np.mean(o["err"][:, 1] ** 2))  # noqa: E731
    jerk = lambda o: np.max(np.abs(o["u"][:, 1]))  # noqa: E731
    assert rmse(lmpc) <= rmse(prev)
    assert np.max(np.abs(lmpc["err"][:, 1])) <= 0.045 + 1e-6 < np.max(np.abs(prev["err"][:, 1]))
    assert jerk(lmpc) <= 0.6 * jerk(prev)
    # without the push, the default LMPC still uses a smaller peak jerk (it tracks less tightly)
    lmpc0 = run_constrained(ref, ConstrainedLaguerreMPC(MODEL))
    prev0 = run_preview(ref, MODEL, horizon=100, qe=1.0, qx=None, r=1e-6)
    assert np.all(np.max(np.abs(lmpc0["u"]), axis=0) < np.max(np.abs(prev0["u"]), axis=0))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"foot_size": (0.16,)}, "foot_size"),
        ({"foot_size": (0.16, -0.1)}, "foot_size"),
        ({"solver": "osqp"}, "solver"),
        ({"alpha": 1.2}, "alpha"),
        ({"n": 0}, "n must"),
        ({"r": 1e-9}, "unstable"),
        ({"solver": "penalty", "solver_options": {"tol": -1.0}}, "tol"),
    ],
)
def test_bad_construction_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ConstrainedLaguerreMPC(MODEL, **kwargs)


def test_bad_step_inputs_name_the_argument():
    ctrl = ConstrainedLaguerreMPC(MODEL)
    z, x = np.zeros(101), np.zeros(3)
    with pytest.raises(ValueError, match="zref_x"):
        ctrl.step(x, x, np.zeros(100), z, z)
    with pytest.raises(ValueError, match="theta"):
        ctrl.step(x, x, z, z, np.zeros(102))
    with pytest.raises(ValueError, match="x_y"):
        ctrl.step(x, np.zeros(4), z, z, z)
    with pytest.raises(ValueError, match="x_x must be finite"):
        ctrl.step(np.array([np.nan, 0, 0]), x, z, z, z)
    bad = z.copy()
    bad[0] = np.nan
    with pytest.raises(ValueError, match="zref_y must be finite"):
        ctrl.step(x, x, z, bad, z)
    bad = z.copy()
    bad[40] = np.inf
    with pytest.raises(ValueError, match="theta must be finite"):
        ctrl.step(x, x, z, z, bad)
    # nothing was committed by the rejected calls
    fresh = ConstrainedLaguerreMPC(MODEL)
    assert ctrl.step(x, x, z, z, z) == fresh.step(x, x, z, z, z)


def explicit_rows(phi: np.ndarray, theta_future: np.ndarray) -> np.ndarray:
    """``[E Phi, F Phi; -F Phi, E Phi]`` (eq. 29) built directly from cos/sin of the window."""
    c, s = np.cos(theta_future)[:, None], np.sin(theta_future)[:, None]
    return np.block([[c * phi, s * phi], [-s * phi, c * phi]])


def test_orientation_ring_matches_direct_rows_over_slides_and_jumps():
    # a plan of yaws; windows mostly slide by one sample (the ring's cheap path), sometimes
    # jump, repeat or stay constant; more than Np slides in a row wrap the ring around
    rng = np.random.default_rng(7)
    plan = np.concatenate([np.cumsum(rng.normal(0, 0.03, 400)), np.full(250, 0.4)])
    ctrl = ConstrainedLaguerreMPC(MODEL)
    starts = list(range(0, 260)) + [300, 301, 301, 50, 51] + list(range(380, 520))
    for k, start in enumerate(starts):
        window = plan[start : start + 101]
        rows = ctrl.constraint_rows(window)
        if k % 7 == 0 or start >= 400:  # 400+: constant window (the 2x2 rotation path)
            np.testing.assert_allclose(rows, explicit_rows(ctrl.Phi, window[1:]), atol=1e-14)
    # the rotation of the check follows the same cache: a tick on a turning, sliding window
    # with a lateral velocity is the optimum of its QP (eqs. 28-29, built independently)
    ctrl = ConstrainedLaguerreMPC(MODEL)
    zeros = np.zeros(101)
    for start in range(0, 130):  # > Np slides: the ring has wrapped
        ctrl.constraint_rows(plan[start : start + 101])
    window = plan[130:231]
    ctrl.reset()
    ctrl.step(np.zeros(3), np.array([0.0, 0.3, 0.0]), zeros, zeros, window)
    sol = ctrl.last_solution
    assert sol.status == "optimal" and sol.n_active > 0
    qp = ctrl.last_qp()
    np.testing.assert_allclose(qp["A"], explicit_rows(ctrl.Phi, window[1:]), atol=1e-14)
    ref = solve_qp(qp["H"], qp["f"], qp["A"], qp["upper"], lower=qp["lower"], solver="quadprog")
    np.testing.assert_allclose(ctrl.eta, ref.x, atol=1e-6 * np.abs(ref.x).max())
    assert sol.cost == pytest.approx(ref.objective + qp["constant"], rel=1e-9)
    assert sol.max_violation <= 1e-7


def test_reset_controller_repeats_a_fresh_one_exactly_despite_warm_starts():
    ref, pushes = lateral_push_scenario(turn=0.08, force=12.0)
    ctrl = ConstrainedLaguerreMPC(MODEL)
    first = run_constrained(ref, ctrl, pushes)
    assert ctrl.stats.qp_solves > 5
    ctrl.reset()
    again = run_constrained(ref, ctrl, pushes)
    np.testing.assert_array_equal(first["u"], again["u"])
