"""Luenberger observers (eqs. 11-12) and the bias-augmented observer (eqs. 37-39)."""

import numpy as np
import pytest

from zmpwalk.control import PreviewController
from zmpwalk.estimation import BiasObserver, EstimationConfig, LuenbergerObserver
from zmpwalk.model import CartTable
from zmpwalk.sim import CartTableSim, MeasurementModel, reference_window, simulate


@pytest.fixture(scope="module")
def model():
    return CartTable()


def _riccati_iterated_gain(phi, c_m, q, r, iters=20000):
    """Predictor gain from the Riccati difference equation run to convergence (no DARE solver)."""
    p = np.zeros_like(phi)
    for _ in range(iters):
        s = c_m @ p @ c_m.T + r
        gain = phi @ p @ c_m.T @ np.linalg.inv(s)
        p_next = phi @ p @ phi.T - gain @ s @ gain.T + q
        if np.max(np.abs(p_next - p)) <= 1e-16 * max(1.0, np.max(np.abs(p))):
            p = p_next
            break
        p = p_next
    s = c_m @ p @ c_m.T + r
    return phi @ p @ c_m.T @ np.linalg.inv(s)


@pytest.mark.parametrize("cls", [LuenbergerObserver, BiasObserver])
def test_gain_matches_iterated_riccati_and_error_dynamics_are_stable(model, cls):
    obs = cls(model)
    ref = _riccati_iterated_gain(obs.A, obs.c_m, obs.q, obs.r)
    np.testing.assert_allclose(obs.gain, ref, rtol=1e-6, atol=1e-9)
    rho = np.max(np.abs(np.linalg.eigvals(obs.A - obs.gain @ obs.c_m)))
    assert rho < 1.0 and rho == pytest.approx(obs.spectral_radius)


def test_measurement_matrices_are_eqs_11_and_39(model):
    hc_g = model.com_height / model.gravity
    np.testing.assert_allclose(LuenbergerObserver(model).c_m, [[1, 0, 0], [1, 0, -hc_g]])
    np.testing.assert_allclose(BiasObserver(model).c_m, [[1, 0, 0, 0], [1, 0, -hc_g, 1]])


@pytest.mark.parametrize("cls", [LuenbergerObserver, BiasObserver])
def test_papers_design_on_closed_loop_matrix_is_unstable_and_rejected(model, cls):
    """Eq. 12's design on A - b Gx^T: the resulting A - L C has spectral radius > 1."""
    gx = PreviewController(model).gx
    n = 3 if cls is LuenbergerObserver else 4
    obs = cls(model)
    phi = obs.A.copy()
    phi[:3, :3] -= np.outer(model.b, gx)
    gain = _riccati_iterated_gain(phi, obs.c_m, obs.q, obs.r)
    assert np.max(np.abs(np.linalg.eigvals(obs.A - gain @ obs.c_m))) > 1.0
    assert gain.shape == (n, 2)
    with pytest.raises(ValueError, match="gx"):
        cls(model, gx=gx)


def _walk(model, observer, measurement, seed=0, x0_obs=None, n_steps=4):
    """y axis: preview control on the TRUE state; the observer only watches (no feedback)."""
    t_end = 1.2 + 0.45 * n_steps
    knots_t, knots_z = [0.0], [0.0]
    for i in range(n_steps + 1):
        c = 0.6 + 0.45 * i
        knots_t += [c - 0.05, c + 0.05]
        knots_z += [knots_z[-1], 0.05 * (-1) ** i if i < n_steps else 0.0]
    knots_t.append(t_end)
    knots_z.append(0.0)
    zy = np.interp(np.arange(int(round(t_end / model.ts))) * model.ts, knots_t, knots_z)
    zref = np.column_stack((np.zeros_like(zy), zy))
    ctrl = PreviewController(model)
    observer.reset(x0_obs)
    est, meas = [], []

    def policy(k, sim):
        com, zmp = sim.measure()
        u = ctrl.step(sim.state[1], reference_window(zy, k, ctrl.horizon + 1))
        est.append(observer.x_hat)
        meas.append((com[1], zmp[1]))
        observer.update(u, [com[1], zmp[1]])
        return 0.0, u

    log = simulate(CartTableSim(model, measurement=measurement, seed=seed), policy, zref)
    return log, np.array(est), np.array(meas)


@pytest.mark.parametrize("cls", [LuenbergerObserver, BiasObserver])
def test_converges_from_wrong_initial_state(model, cls):
    x0 = np.array([0.03, -0.1, 0.5] + ([0.0] if cls is BiasObserver else []))
    # q = 0.1: the weight that suits an exact cart-table plant (docs/design/estimation.md)
    log, est, _ = _walk(model, cls(model, q=0.1), MeasurementModel(), x0_obs=x0)
    true_y = log.state[:, 1, :]
    err_c = est[:, 0] - true_y[:, 0]
    err_z = est[:, :3] @ model.c - log.zmp[:, 1]
    assert abs(err_c[0]) == pytest.approx(0.03)
    late = slice(150, None)  # after 1.5 s
    assert np.max(np.abs(err_c[late])) < 5e-4
    assert np.max(np.abs(err_z[late])) < 5e-4
    assert np.max(np.abs(err_c[-50:])) < 5e-5


def test_rejects_noise_better_than_the_raw_measurement(model):
    noise = MeasurementModel(com_noise_std=0.001, zmp_noise_std=0.005)
    log, est, meas = _walk(model, LuenbergerObserver(model), noise, seed=4)
    k = slice(100, None)
    true_c, true_z = log.state[k, 1, 0], log.zmp[k, 1]
    rms = lambda a: float(np.sqrt(np.mean(a**2)))  # noqa: E731
    raw_c, raw_z = rms(meas[k, 0] - true_c), rms(meas[k, 1] - true_z)
    est_c, est_z = rms(est[k, 0] - true_c), rms(est[k] @ model.c - true_z)
    assert raw_z == pytest.approx(0.005, rel=0.1) and raw_c == pytest.approx(0.001, rel=0.1)
    assert est_z < 0.5 * raw_z
    assert est_c < 0.8 * raw_c


def test_bias_observer_estimates_a_constant_bias(model):
    bias = 0.007
    meas = MeasurementModel(zmp_bias=(0.0, bias))
    obs = BiasObserver(model)
    log, est, _ = _walk(model, obs, meas, n_steps=12)  # 6.6 s: ~4 bias time constants
    assert obs.bias == pytest.approx(bias, abs=2e-4)
    assert abs(obs.zmp - log.zmp[-1, 1]) < 2e-4  # the ZMP estimate is bias-free
    plain = LuenbergerObserver(model)
    log, est_plain, _ = _walk(model, plain, meas, n_steps=12)
    # without the bias state the estimate of c_ddot (hence of the ZMP) is pulled by the bias
    assert abs(est_plain[-1] @ model.c - log.zmp[-1, 1]) > 10 * abs(obs.zmp - log.zmp[-1, 1])


def test_from_config(model):
    cfg = EstimationConfig(observer_q=0.5, observer_r_com=2e-6, observer_r_zmp=1e-4,
                           observer_q_bias=1e-8)
    a = BiasObserver.from_config(model, cfg)
    b = BiasObserver(model, q=0.5, q_bias=1e-8, r=(2e-6, 1e-4))
    np.testing.assert_allclose(a.gain, b.gain)
    np.testing.assert_allclose(LuenbergerObserver.from_config(model, cfg).gain,
                               LuenbergerObserver(model, q=0.5, r=(2e-6, 1e-4)).gain)


def test_bad_input(model):
    with pytest.raises(ValueError, match="r must"):
        LuenbergerObserver(model, r=(1e-6,))
    with pytest.raises(ValueError, match="r must"):
        LuenbergerObserver(model, r=(0.0, 1e-3))
    with pytest.raises(ValueError, match="q must"):
        LuenbergerObserver(model, q=-1.0)
    with pytest.raises(ValueError, match="q must"):
        LuenbergerObserver(model, q=-np.eye(3))
    with pytest.raises(ValueError, match="q_bias"):
        BiasObserver(model, q_bias=0.0)
    with pytest.raises(ValueError, match="model"):
        LuenbergerObserver("nao")
    obs = LuenbergerObserver(model)
    with pytest.raises(ValueError, match="y_m"):
        obs.update(0.0, [0.0])
    with pytest.raises(ValueError, match="y_m"):
        obs.update(0.0, [0.0, np.nan])
    with pytest.raises(ValueError, match="u must"):
        obs.update(np.inf, [0.0, 0.0])
    with pytest.raises(ValueError, match="x0"):
        obs.reset([0.0, 0.0])
    assert np.all(obs.x_hat == 0.0)  # rejected updates leave the estimate untouched
