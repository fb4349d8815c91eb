"""Model-level demo of the whole estimation chain (Fig. 10): preview control on the estimated
state with a delayed, noisy, biased FSR; with and without the delay filter and the bias state."""

import numpy as np
import pytest

from zmpwalk.control import PreviewController
from zmpwalk.estimation import EstimationConfig
from zmpwalk.estimation.observer import EstimatorChain
from zmpwalk.model import CartTable
from zmpwalk.sim import CartTableSim, MeasurementModel, reference_window, simulate

BIAS = (0.006, -0.004)
# The plant here IS the cart-table model, so the observer may lean on its model: the robot's
# default (observer_q = 1) trusts the measurements more because the simulated NAO is not a
# cart-table (docs/design/estimation.md); on this exact plant q = 1 passes more noise (7.9 / 7.0 mm
# RMSE instead of 4.6 / 4.3) and the naive chain (no delay filter) diverges.
EXACT_PLANT_Q = 0.1
FULL = EstimationConfig(observer_q=EXACT_PLANT_Q)
NAIVE = EstimationConfig(observer_q=EXACT_PLANT_Q, delay_filter=False, bias_state=False)
SENSORS = MeasurementModel(com_noise_std=0.001, zmp_noise_std=0.005, zmp_delay_samples=5,
                           zmp_bias=BIAS)


def _lateral_walk(n_steps=8, step_s=0.45, stance_s=3.0, ts=0.01):
    knots_t, knots_z = [0.0], [0.0]
    for i in range(n_steps + 1):
        c = 0.6 + step_s * i
        knots_t += [c - 0.05, c + 0.05]
        knots_z += [knots_z[-1], 0.05 * (-1) ** i if i < n_steps else 0.0]
    t_end = 0.6 + step_s * n_steps + stance_s
    knots_t.append(t_end)
    knots_z.append(0.0)
    return np.interp(np.arange(int(round(t_end / ts))) * ts, knots_t, knots_z)


def _run(cfg, seed=0, sensors=SENSORS):
    model = CartTable()
    zy = _lateral_walk()
    zref = np.column_stack((np.zeros_like(zy), zy))
    ctrls = [PreviewController(model) for _ in range(2)]
    window = ctrls[0].horizon + 1
    chain = EstimatorChain(model, cfg)
    biases = []

    def policy(k, sim):
        x_hat = chain.state
        u = [c.step(x_hat[i], reference_window(zref[:, i], k, window)) for i, c in enumerate(ctrls)]
        com, zmp = sim.measure()
        chain.update(u, com, zmp)
        biases.append(chain.bias)
        return u

    log = simulate(CartTableSim(model, measurement=sensors, seed=seed), policy, zref)
    return log, np.array(biases)


@pytest.mark.slow
def test_chain_tracks_and_estimates_the_bias_and_beats_the_naive_estimator():
    full, bias = _run(FULL)
    naive, _ = _run(NAIVE)
    rmse_full = full.zmp_rmse(start=100)
    rmse_naive = naive.zmp_rmse(start=100)
    assert np.all(rmse_full < 0.006)  # 5 mm FSR noise, 1 mm encoder noise, 50 ms delay
    assert rmse_naive[1] > 1.3 * rmse_full[1]  # the walking axis suffers from the delay
    # the bias estimate has converged to the injected bias within 1 mm (last second, standing)
    assert np.all(np.abs(bias[-100:] - BIAS) < 0.001)
    assert np.all(np.isfinite(full.zmp)) and np.max(np.abs(full.com[:, 1])) < 0.06


@pytest.mark.slow
def test_without_noise_the_delay_filter_and_the_bias_state_each_matter():
    clean = MeasurementModel(zmp_delay_samples=5, zmp_bias=BIAS)
    full, bias = _run(FULL, sensors=clean)
    naive, _ = _run(NAIVE, sensors=clean)
    assert full.zmp_rmse(start=100)[1] < 0.4 * naive.zmp_rmse(start=100)[1]
    # standing at the end: the bias leaves a ZMP offset unless it is estimated
    offset_full = np.mean(full.zmp[-100:] - full.zref[-100:], axis=0)
    offset_naive = np.mean(naive.zmp[-100:] - naive.zref[-100:], axis=0)
    assert np.all(np.abs(offset_naive) > 1e-4)
    assert np.all(np.abs(offset_full) < 0.3 * np.abs(offset_naive))
    np.testing.assert_allclose(bias[-1], BIAS, atol=2e-4)
