"""QP solvers (eqs. 28-30, Algorithm 1): exact (daqp) vs penalty vs quadprog vs scipy, KKT,
infeasibility."""


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from zmpwalk.control import QPResult, solve_qp
from zmpwalk.control.qp import PenaltySolver, make_solver


def random_qp(seed: int, n: int = 8, m: int = 20, scale: float = 1.0):
    """Strictly convex QP ``x'Hx + f'x`` with two-sided rows ``lower <= A x <= upper``."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, n))
    h = q @ q.T + 0.1 * np.eye(n)
    f = rng.normal(size=n) * scale
    a = rng.normal(size=(m, n))
    upper = rng.uniform(0.5, 1.5, m)
    lower = -rng.uniform(0.5, 1.5, m)
    return h, f, a, upper, lower


def kkt_residuals(h, f, a, upper, lower, x, tol=1e-7):
    """Independent KKT check: multipliers re-estimated by least squares on the active rows.

    Returns (stationarity residual, most negative sign-corrected multiplier, primal violation).
    """
    ax = a @ x
    at_upper = np.abs(ax - upper) <= tol
    at_lower = np.abs(ax - lower) <= tol
    rows = np.vstack([a[at_upper], -a[at_lower]])  # outward normals of the active rows
    grad = 2 * h @ x + f
    if len(rows):
        lam = np.linalg.lstsq(rows.T, -grad, rcond=None)[0]
        stationarity = np.abs(grad + rows.T @ lam).max()
        min_lam = lam.min()
    else:
        stationarity, min_lam = np.abs(grad).max(), 0.0
    violation = max(0.0, (ax - upper).max(), (lower - ax).max())
    return stationarity, min_lam, violation


def scipy_reference(h, f, a, upper, lower):
    n = len(f)
    cons = [
        {"type": "ineq", "fun": lambda x: upper - a @ x, "jac": lambda x: -a},
        {"type": "ineq", "fun": lambda x: a @ x - lower, "jac": lambda x: a},
    ]
    res = minimize(
        lambda x: x @ h @ x + f @ x,
        np.zeros(n),
        jac=lambda x: 2 * h @ x + f,
        constraints=cons,
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 500},
    )
    assert res.success, res.message
    return res.x


@pytest.mark.parametrize("seed", range(8))
def test_exact_satisfies_kkt_and_matches_quadprog_and_scipy(seed):
    h, f, a, upper, lower = random_qp(seed, scale=4.0)  # large f: several rows active
    res = solve_qp(h, f, a, upper, lower=lower)
    assert isinstance(res, QPResult) and res.status == "optimal" and res.ok
    stationarity, min_lam, violation = kkt_residuals(h, f, a, upper, lower, res.x)
    assert stationarity < 1e-8 and min_lam > -1e-8 and violation < 1e-7
    assert len(res.active) > 0
    # daqp's own multipliers, in the paper's objective (the factor 2 of x'Hx)
    np.testing.assert_allclose(2 * h @ res.x + f + a.T @ res.multipliers, 0.0, atol=1e-8)
    assert res.objective == pytest.approx(res.x @ h @ res.x + f @ res.x)
    qp = solve_qp(h, f, a, upper, lower=lower, solver="quadprog")
    np.testing.assert_allclose(res.x, qp.x, atol=1e-8)
    np.testing.assert_allclose(res.x, scipy_reference(h, f, a, upper, lower), atol=1e-5)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 12), m=st.integers(1, 40))
def test_all_solvers_agree_when_no_row_is_active(seed, n, m):
    h, f, a, upper, lower = random_qp(seed, n, m, scale=1.0)
    x_free = -np.linalg.solve(2 * h, f)
    # widen the rows so that the unconstrained optimum is strictly inside
    margin = np.abs(a @ x_free) + 0.1
    upper, lower = np.maximum(upper, margin), np.minimum(lower, -margin)
    solvers = ("exact", "penalty", "quadprog")
    results = [solve_qp(h, f, a, upper, lower=lower, solver=s) for s in solvers]
    for res in results:
        assert res.ok
        np.testing.assert_allclose(res.x, x_free, atol=1e-8)
        assert len(res.active) == 0
    assert results[1].iterations == 0


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 10))
def test_penalty_is_exact_with_a_single_active_row(seed, n):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, n))
    h = q @ q.T + 0.1 * np.eye(n)
    f = rng.normal(size=n)
    a = rng.normal(size=(1, n))
    x_free = -np.linalg.solve(2 * h, f)
    b = a @ x_free - 0.5  # cuts off the unconstrained optimum
    pen = solve_qp(h, f, a, b, solver="penalty")
    exact = solve_qp(h, f, a, b)
    assert pen.status == "feasible" and exact.status == "optimal"
    np.testing.assert_allclose(pen.x, exact.x, atol=1e-7)
    assert pen.multipliers[0] == pytest.approx(exact.multipliers[0], rel=1e-6)


@pytest.mark.parametrize("seed", range(8))
def test_penalty_answer_is_feasible_within_tolerance_and_not_better_than_exact(seed):
    h, f, a, upper, lower = random_qp(seed, scale=4.0)
    for tol in (1e-4, 1e-7):
        pen = solve_qp(h, f, a, upper, lower=lower, solver="penalty", tol=tol)
        exact = solve_qp(h, f, a, upper, lower=lower)
        assert pen.status == "feasible"
        ax = a @ pen.x
        assert (ax - upper).max() <= tol and (lower - ax).max() <= tol
        assert pen.max_violation <= tol
        # a feasible point cannot beat the optimum by more than what the tolerance allows
        assert pen.objective >= exact.objective - 1e-3 * tol * (1 + abs(exact.objective))
        assert np.all(pen.multipliers[pen.multipliers != 0] != 0)


def test_penalty_matches_a_literal_algorithm_1():
    """Rank-one implementation = Algorithm 1 written literally (re-solve with updated f)."""
    h, f, a, upper, lower = random_qp(11, scale=4.0)
    ac = np.vstack([a, -a])  # the paper's one-sided rows
    bc = np.concatenate([upper, -lower])
    h2inv = np.linalg.inv(2 * h)
    ff = f.copy()
    for _ in range(10_000):
        eta = -h2inv @ ff
        v = ac @ eta - bc
        i = int(np.argmax(v))
        if v[i] <= 1e-6:
            break
        ti = v[i] / (ac[i] @ h2inv @ ac[i])
        ff = ff + ti * ac[i]
    res = solve_qp(h, f, a, upper, lower=lower, solver="penalty", tol=1e-6)
    np.testing.assert_allclose(res.x, eta, atol=1e-10)


def test_infeasible_qp_is_reported_without_hanging():
    h = np.eye(3)
    f = np.array([1.0, 0.0, 0.0])
    a = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    upper = np.array([-1.0, 5.0])
    lower = np.array([-5.0, 4.0])  # x0 <= -1, x0 + x1 >= 4: feasible
    assert solve_qp(h, f, a, upper, lower=lower).status == "optimal"
    a = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    upper = np.array([-1.0, 10.0])
    lower = np.array([-10.0, 1.0])  # x0 <= -1 and x0 >= 1
    exact = solve_qp(h, f, a, upper, lower=lower)
    pen = solve_qp(h, f, a, upper, lower=lower, solver="penalty", max_iter=2000)
    quad = solve_qp(h, f, a, upper, lower=lower, solver="quadprog")
    assert exact.status == "infeasible" and not exact.ok and np.all(np.isnan(exact.x))
    assert pen.status == "iteration_limit" and not pen.ok and pen.iterations == 2000
    assert pen.max_violation > 0.5
    assert quad.status == "infeasible" and not quad.ok


def test_violated_zero_row_is_infeasible_for_every_solver():
    h, f = np.eye(2), np.zeros(2)
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = np.array([-1.0, 1.0])  # 0 <= -1
    for name in ("exact", "penalty", "quadprog"):
        res = solve_qp(h, f, a, b, solver=name)
        assert res.status == "infeasible" and not res.ok


def test_reusable_solver_setup_then_many_solves():
    h, f, a, upper, lower = random_qp(3, scale=4.0)
    for name in ("exact", "penalty"):
        solver = make_solver(name)
        solver.setup(h, a)
        for k in range(5):
            fk = f * (1 + 0.3 * k)
            fresh = solve_qp(h, fk, a, upper, lower=lower, solver=name)
            again = solver.solve(fk, upper, lower)
            np.testing.assert_allclose(again.x, fresh.x, atol=1e-12)
        a2 = a[::-1].copy()  # new rows: the cache must be dropped
        solver.setup(None, a2)
        np.testing.assert_allclose(
            solver.solve(f, upper[::-1].copy(), lower[::-1].copy()).x,
            solve_qp(h, f, a, upper, lower=lower, solver=name).x,
            atol=1e-9,
        )


def test_one_sided_rows_and_infinite_bounds():
    h, f, a, upper, lower = random_qp(5, scale=4.0)
    upper = upper.copy()
    upper[:5] = np.inf
    for name in ("exact", "penalty", "quadprog"):
        res = solve_qp(h, f, a, upper, solver=name)
        assert res.ok and ((a @ res.x) - upper).max() <= 1e-6


def test_bad_inputs_name_the_argument():
    h, f, a, upper, lower = random_qp(0)
    with pytest.raises(ValueError, match="H must be a square"):
        solve_qp(h[:, :3], f, a, upper)
    with pytest.raises(ValueError, match="H must be symmetric"):
        solve_qp(h + np.triu(np.ones_like(h)), f, a, upper)
    with pytest.raises(ValueError, match="positive definite"):
        solve_qp(-h, f, a, upper)
    with pytest.raises(ValueError, match="f must"):
        solve_qp(h, f[:3], a, upper)
    with pytest.raises(ValueError, match="f must"):
        solve_qp(h, f * np.nan, a, upper)
    with pytest.raises(ValueError, match="A must"):
        solve_qp(h, f, a[:, :2], upper)
    with pytest.raises(ValueError, match="b "):
        solve_qp(h, f, a, upper[:3])
    with pytest.raises(ValueError, match="lower"):
        solve_qp(h, f, a, upper, lower=lower[:2])
    with pytest.raises(ValueError, match="solver"):
        solve_qp(h, f, a, upper, solver="osqp")
    with pytest.raises(ValueError, match="tol"):
        PenaltySolver(tol=0.0)
    with pytest.raises(ValueError, match="max_iter"):
        PenaltySolver(max_iter=0)


def test_exact_warm_started_model_equals_fresh_solves_through_rows_changes_and_infeasibility():
    h, f, a, upper, lower = random_qp(11, n=6, m=16, scale=4.0)
    solver = make_solver("exact")
    solver.setup(h, a)
    rng = np.random.default_rng(0)
    for k in range(12):
        if k % 4 == 3:  # new rows
            a = a + rng.normal(0, 0.1, a.shape)
            solver.setup(None, a)
        fk = f * (1 + 0.2 * k)
        if k == 6:  # an infeasible QP in the sequence: reported, and the next one is fine
            bad_upper, bad_lower = upper.copy(), lower.copy()
            a_bad = a.copy()
            a_bad[1] = a_bad[0]
            solver.setup(None, a_bad)
            bad_upper[0], bad_lower[1] = -1.0, 1.0  # a_0 x <= -1 and a_0 x >= 1
            assert solver.solve(fk, bad_upper, bad_lower).status == "infeasible"
            solver.setup(None, a)
        got = solver.solve(fk, upper, lower)
        ref = solve_qp(h, fk, a, upper, lower=lower, solver="quadprog")
        assert got.status == "optimal" and ref.ok
        np.testing.assert_allclose(got.x, ref.x, atol=1e-8)
        assert got.objective == pytest.approx(ref.objective, rel=1e-10)
        ax = a @ got.x
        near = np.flatnonzero((np.abs(ax - upper) <= 1e-6) | (np.abs(ax - lower) <= 1e-6))
        np.testing.assert_array_equal(got.active, near)
        assert got.max_violation == pytest.approx(
            max(0.0, (ax - upper).max(), (lower - ax).max()), abs=1e-15
        )
