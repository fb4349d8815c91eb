"""Unconstrained Laguerre LMPC (eqs. 17-27) against brute-force simulation and direct solves."""

import numpy as np
import pytest

from zmpwalk.control import LaguerreBasis, LaguerreMPC
from zmpwalk.control.lmpc import closed_loop_spectral_radius
from zmpwalk.model import CartTable
from zmpwalk.sim.scenarios import run_unconstrained, walking_reference

MODEL = CartTable()


def plant_zmp(model, x_prev, u_prev, du):
    """ZMP z(k+1..k+len(du)) of the plant (eq. 2) with u(k+m) = u(k-1) + sum_{i<=m} du(i).

    Starts from x(k-1) = x_prev with input u(k-1) = u_prev, i.e. x(k) = A x_prev + b u_prev.
    Independent of the augmented model: it steps the 3-state plant directly.
    """
    x = model.A @ x_prev + model.b * u_prev
    u = u_prev
    out = []
    for d in du:
        u = u + d
        x = model.A @ x + model.b * u
        out.append(model.c @ x)
    return np.array(out), model.A @ x_prev + model.b * u_prev


def realise_augmented_state(model, xe):
    """(x(k-1), u(k-1)) whose next state x(k) has x(k) - x(k-1) = xe[:3] and c^T x(k) = xe[3]."""
    a, b, c = model.A, model.b, model.c
    system = np.zeros((4, 4))
    system[:3, :3] = a - np.eye(3)
    system[:3, 3] = b
    system[3, :3] = c @ a
    system[3, 3] = c @ b
    sol = np.linalg.solve(system, xe)
    return sol[:3], sol[3]


def brute_force_prediction(model, basis_seq, horizon):
    """(T, Phi) by simulating the plant: Phi from each basis function as input increments,
    T from states realising each unit augmented state with zero increments."""
    n = basis_seq.shape[1]
    phi = np.column_stack(
        [plant_zmp(model, np.zeros(3), 0.0, basis_seq[:horizon, j])[0] for j in range(n)]
    )
    t_rows = np.empty((horizon, 4))
    for i in range(4):
        xe = np.eye(4)[i]
        x_prev, u_prev = realise_augmented_state(model, xe)
        z, xk = plant_zmp(model, x_prev, u_prev, np.zeros(horizon))
        assert np.allclose(np.concatenate([xk - x_prev, [model.c @ xk]]), xe)
        t_rows[:, i] = z
    return t_rows, phi


def test_phi_and_t_equal_brute_force_simulation():
    ctrl = LaguerreMPC(MODEL, horizon=100, n=8, alpha=0.7, r=1e-4)
    seq = LaguerreBasis(0.7, 8).sequence(100)
    t_bf, phi_bf = brute_force_prediction(MODEL, seq, 100)
    np.testing.assert_allclose(ctrl.Phi, phi_bf, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(ctrl.T, t_bf, rtol=1e-10, atol=1e-12)
    assert ctrl.Phi.shape == (100, 8) and ctrl.T.shape == (100, 4)


def test_prediction_of_a_random_state_and_coefficients():
    rng = np.random.default_rng(4)
    ctrl = LaguerreMPC(MODEL, horizon=100, n=6, alpha=0.8, r=1e-4)
    x_prev, u_prev, eta = rng.normal(size=3), rng.normal(), rng.normal(size=6)
    du = LaguerreBasis(0.8, 6).sequence(100) @ eta  # eq. 20
    z, xk = plant_zmp(MODEL, x_prev, u_prev, du)
    xe = np.concatenate([xk - x_prev, [MODEL.c @ xk]])
    np.testing.assert_allclose(ctrl.T @ xe + ctrl.Phi @ eta, z, rtol=1e-9, atol=1e-11)


def test_unconstrained_step_equals_least_squares_of_eq_24():
    rng = np.random.default_rng(5)
    ctrl = LaguerreMPC(MODEL)  # paper settings: Np = 100, N = 15, alpha = 0.8
    x0 = np.array([0.01, 0.05, -0.2])
    x1 = MODEL.A @ x0 + MODEL.b * 0.3 + np.array([0.002, -0.01, 0.05])  # not nominal: any x works
    z0 = rng.normal(0, 0.03, 101)
    z1 = np.cumsum(rng.normal(0, 0.005, 101))
    u0 = ctrl.step(x0, z0)
    u1 = ctrl.step(x1, z1)
    xe = np.concatenate([x1 - x0, [MODEL.c @ x1]])
    stacked = np.vstack([ctrl.Phi, np.sqrt(ctrl.r) * np.eye(15)])
    rhs = np.concatenate([z1[1:] - ctrl.T @ xe, np.zeros(15)])
    eta = np.linalg.lstsq(stacked, rhs, rcond=None)[0]
    assert u1 - u0 == pytest.approx(LaguerreBasis(0.8, 15).L0 @ eta, rel=1e-8, abs=1e-9)
    np.testing.assert_allclose(ctrl.coefficients(xe, z1), eta, rtol=1e-7, atol=1e-9)


def test_alpha_zero_full_basis_is_conventional_lmpc_eq_23():
    horizon, r = 80, 1e-4  # shorter horizons give unstable closed loops (docs/design/lmpc.md)
    ctrl = LaguerreMPC(MODEL, horizon=horizon, n=horizon, alpha=0.0, r=r)
    # conventional LMPC: free increments du(k..k+Np-1); Phi_c from unit increments of the plant
    phi_c = np.column_stack(
        [plant_zmp(MODEL, np.zeros(3), 0.0, np.eye(horizon)[j])[0] for j in range(horizon)]
    )
    np.testing.assert_allclose(ctrl.Phi, phi_c, rtol=1e-10, atol=1e-14)
    x_prev = np.array([0.0, 0.02, 0.1])
    ref = np.linspace(0.0, 0.04, horizon + 1)
    ctrl.step(x_prev, ref)  # first step: u(k-1) = 0 and x(k-1) = A^-1 x_prev
    u_first = ctrl.u_prev
    x = MODEL.A @ x_prev + MODEL.b * u_first
    u = ctrl.step(x, ref)
    z_free, _ = plant_zmp(MODEL, x_prev, u_first, np.zeros(horizon))
    du_all = np.linalg.solve(phi_c.T @ phi_c + r * np.eye(horizon), phi_c.T @ (ref[1:] - z_free))
    assert u - u_first == pytest.approx(du_all[0], rel=1e-8, abs=1e-10)


def _simulate_lstsq_law(t_rows, phi, r, l0, steps, x0):
    """Closed loop on the nominal plant with eta from a least-squares solve of eq. 24 every
    sample (constant reference 0), with prediction matrices from brute-force simulation."""
    n = phi.shape[1]
    stacked = np.vstack([phi, np.sqrt(r) * np.eye(n)])
    pinv = np.linalg.pinv(stacked)[:, : phi.shape[0]]
    x_prev = np.linalg.solve(MODEL.A, x0)
    x, u = x0.copy(), 0.0
    for _ in range(steps):
        xe = np.concatenate([x - x_prev, [MODEL.c @ x]])
        u += l0 @ (pinv @ (0.0 - t_rows @ xe))
        x_prev, x = x, MODEL.A @ x + MODEL.b * u
    return x


def test_unstable_settings_are_rejected_and_really_diverge():
    with pytest.raises(ValueError, match=r"r=1e-08, alpha=0.8, n=15.*unstable"):
        LaguerreMPC(MODEL, r=1e-8)
    assert closed_loop_spectral_radius(MODEL, 100, 15, 0.8, 1e-8) > 1.0
    # the same law, built independently, diverges on the nominal model; the default converges
    basis = LaguerreBasis(0.8, 15)
    t_rows, phi = brute_force_prediction(MODEL, basis.sequence(100), 100)
    x0 = np.array([0.01, 0.0, 0.0])
    assert np.abs(_simulate_lstsq_law(t_rows, phi, 1e-8, basis.L0, 500, x0)).max() > 1.0
    assert np.abs(_simulate_lstsq_law(t_rows, phi, 1e-5, basis.L0, 500, x0)).max() < 1e-6


def test_accepted_settings_have_spectral_radius_below_one():
    for n, a, r in [(15, 0.8, 1e-5), (15, 0.8, 1e-6), (10, 0.5, 1e-9), (30, 0.8, 1e-5)]:
        assert LaguerreMPC(MODEL, n=n, alpha=a, r=r).spectral_radius < 1.0


def test_tracks_a_stepping_reference_on_the_simulator():
    ref = walking_reference(n_steps=6, turn=0.0)
    ctrls = [LaguerreMPC(MODEL) for _ in range(2)]
    out = run_unconstrained(ref, ctrls)
    rmse = np.sqrt(np.mean(out["err"] ** 2, axis=0))
    assert np.all(rmse < 5e-3)
    assert np.all(np.abs(out["err"][-1]) < 1e-4)  # settled on the final reference
    assert np.all(np.abs(out["com"][-1] - ref.zmp[-1]) < 1e-3)


def test_reset_restores_fresh_behaviour():
    a, b = LaguerreMPC(MODEL), LaguerreMPC(MODEL)
    ref = np.full(101, 0.02)
    x = np.array([0.0, 0.1, 0.0])
    a.step(x, ref)
    a.step(x, ref)
    a.reset()
    assert a.step(x, ref) == b.step(x, ref)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"alpha": 1.0}, "alpha"),
        ({"alpha": -0.2}, "alpha"),
        ({"n": 0}, "n must"),
        ({"r": 0.0}, "r must"),
        ({"r": float("nan")}, "r must"),
        ({"horizon": 0}, "horizon"),
        ({"horizon": 40}, "unstable"),
    ],
)
def test_bad_construction_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LaguerreMPC(MODEL, **kwargs)


def test_bad_model():
    with pytest.raises(ValueError, match="model"):
        LaguerreMPC(object())


def test_bad_step_inputs():
    ctrl = LaguerreMPC(MODEL)
    ok_ref = np.zeros(101)
    with pytest.raises(ValueError, match="zref"):
        ctrl.step(np.zeros(3), np.zeros(100))
    with pytest.raises(ValueError, match="x must"):
        ctrl.step(np.zeros(2), ok_ref)
    with pytest.raises(ValueError, match="x must be finite"):
        ctrl.step(np.array([0.0, np.nan, 0.0]), ok_ref)
    bad = ok_ref.copy()
    bad[0] = np.nan
    with pytest.raises(ValueError, match="zref must be finite"):
        ctrl.step(np.zeros(3), bad)
    bad = ok_ref.copy()
    bad[50] = np.inf
    with pytest.raises(ValueError, match="zref must be finite"):
        ctrl.step(np.zeros(3), bad)
    # a rejected call leaves the controller as it was
    assert ctrl.step(np.zeros(3), ok_ref) == LaguerreMPC(MODEL).step(np.zeros(3), ok_ref)
