"""Inverse system (eqs. 6-10): structure, pole placement, closed loop with preview control."""

import numpy as np
import pytest
import scipy.signal

from zmpwalk.control import InverseSystem, PreviewController
from zmpwalk.control.inverse_system import DEFAULT_POLES, inverse_system_matrices
from zmpwalk.model import CartTable
from zmpwalk.model.lq import ackermann
from zmpwalk.sim import CartTableSim, reference_window, simulate


@pytest.fixture(scope="module")
def model():
    return CartTable()


@pytest.fixture(scope="module")
def gx(model):
    return PreviewController(model).gx


def test_inverse_poles_are_zero_and_the_cart_table_zeros(model, gx):
    """eig(A_inv) = {0} + the transmission zeros of (Abar, b, c), computed by scipy's ss2tf."""
    m = inverse_system_matrices(model, gx)
    num, _ = scipy.signal.ss2tf(m.a_bar, model.b[:, None], model.c[None, :], np.zeros((1, 1)))
    zeros = np.roots(np.trim_zeros(num[0], "f"))
    expected = np.sort(np.concatenate(([0.0], zeros.real)))
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(m.a_inv).real), expected, atol=1e-7)
    omega = np.sqrt(model.gravity / model.com_height)
    assert max(expected) == pytest.approx(np.exp(omega * model.ts), rel=2e-3)  # unstable zero


def test_pole_placement_places_the_chosen_poles(model, gx):
    inv = InverseSystem(model, gx)
    m = inv.matrices
    closed = m.a_inv - np.outer(m.b_inv, inv.k_inv)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(closed).real), np.sort(DEFAULT_POLES),
                               atol=1e-8)
    # independent: scipy's pole placement (distinct poles) gives the same unique SISO gain
    ref = scipy.signal.place_poles(m.a_inv, m.b_inv[:, None], DEFAULT_POLES).gain_matrix[0]
    np.testing.assert_allclose(inv.k_inv, ref, rtol=1e-6)


def test_ackermann_repeated_and_complex_poles(model, gx):
    m = inverse_system_matrices(model, gx)
    for poles in ([0.9, 0.9, 0.9], [0.8, 0.7 + 0.2j, 0.7 - 0.2j]):
        k = ackermann(m.a_inv, m.b_inv, poles)
        char = np.poly(m.a_inv - np.outer(m.b_inv, k))
        np.testing.assert_allclose(char, np.poly(poles).real, atol=1e-9)


def test_inverse_state_replicates_the_plant_part_caused_by_v_aux(model, gx):
    """x_inv(k+1) = Abar x_inv + b v_aux and c^T x_inv(k+1) = z~_aux(k) (eqs. 7-9)."""
    inv = InverseSystem(model, gx)
    m = inv.matrices
    rng = np.random.default_rng(0)
    for z_aux in rng.normal(0, 0.02, 50):
        x = inv.x_inv
        z_tilde = inv.prefilter * z_aux - inv.k_inv @ x
        v = inv.step(z_aux)
        np.testing.assert_allclose(inv.x_inv, m.a_bar @ x + model.b * v, atol=1e-12)
        assert inv.zmp_shift == pytest.approx(z_tilde, abs=1e-12)


def test_step_response_settles_at_unity(model, gx):
    """The equilibrium prefilter gives the auxiliary ZMP a unit steady-state gain."""
    inv = InverseSystem(model, gx)
    shifts = []
    for _ in range(300):
        shifts.append(inv.zmp_shift)
        inv.step(0.02)
    shifts = np.array(shifts)
    assert shifts[-1] == pytest.approx(0.02, abs=1e-8)
    assert np.all(np.abs(shifts[40:] - 0.02) < 0.002)  # within 10 % after 0.4 s
    assert shifts.min() < 0.0  # the non-minimum-phase undershoot the docstring describes
    inv.reset()
    assert inv.zmp_shift == 0.0 and np.all(inv.x_inv == 0.0)


def _closed_loop(model, zref_y, z_aux, use_offset=True):
    ctrl = PreviewController(model)
    inv = InverseSystem(model, ctrl.gx)
    window = ctrl.horizon + 1
    zref = np.column_stack((np.zeros_like(zref_y), zref_y))

    def policy(k, sim):
        shift = inv.zmp_shift
        u = ctrl.step(sim.state[1], reference_window(zref_y, k, window),
                      zmp_offset=shift if use_offset else 0.0)
        return 0.0, u + inv.step(z_aux[k])

    return simulate(CartTableSim(model), policy, zref)


def _stepping_reference(n_steps=6, step_s=0.45, double_support_s=0.1, amplitude=0.05, pad_s=0.6,
                       ts=0.01):
    t_end = 2 * pad_s + n_steps * step_s
    knots_t, knots_z = [0.0], [0.0]
    for i in range(n_steps + 1):
        centre = pad_s + i * step_s
        target = amplitude * (-1) ** i if i < n_steps else 0.0
        knots_t += [centre - double_support_s / 2, centre + double_support_s / 2]
        knots_z += [knots_z[-1], target]
    knots_t.append(t_end)
    knots_z.append(0.0)
    return np.interp(np.arange(int(round(t_end / ts))) * ts, knots_t, knots_z)


@pytest.mark.slow
def test_closed_loop_realised_zmp_follows_reference_plus_aux(model):
    zref_y = _stepping_reference(n_steps=6)
    n = len(zref_y)
    t = np.arange(n) * model.ts
    z_aux = np.where((t >= 1.0) & (t < 2.6), 0.02, 0.0) + np.where(t >= 3.0, -0.01, 0.0)
    nominal = _closed_loop(model, zref_y, np.zeros(n))
    log = _closed_loop(model, zref_y, z_aux)
    settled = ((t >= 1.6) & (t < 2.6)) | (t >= 3.6)
    # the shift adds to the nominal response (superposition), exactly after the transient
    shift = log.zmp[:, 1] - nominal.zmp[:, 1]
    assert np.max(np.abs(shift[settled] - z_aux[settled])) < 5e-4
    assert np.max(np.abs(shift[t < 1.0])) < 1e-12
    # and the realised ZMP tracks zref + z_aux as well as preview control tracks zref
    err = log.zmp[:, 1] - zref_y - z_aux
    assert np.sqrt(np.mean(err[settled] ** 2)) < 0.003
    assert np.sqrt(np.mean((nominal.zmp[:, 1] - zref_y) ** 2)) < 0.003
    # without telling the controller, its integral cancels a lasting shift (why zmp_offset exists)
    log_plain = _closed_loop(model, zref_y, np.where(t >= 1.0, 0.02, 0.0), use_offset=False)
    assert abs(log_plain.zmp[-1, 1] - zref_y[-1]) < 0.002


def test_bad_input(model, gx):
    with pytest.raises(ValueError, match="poles"):
        InverseSystem(model, gx, poles=(0.9, 0.9))
    with pytest.raises(ValueError, match="poles"):
        InverseSystem(model, gx, poles=(0.9, 1.1, 0.5))
    with pytest.raises(ValueError, match="conjugate"):
        InverseSystem(model, gx, poles=(0.9, 0.5 + 0.1j, 0.5 + 0.2j))
    with pytest.raises(ValueError, match="gx"):
        InverseSystem(model, gx[:2])
    with pytest.raises(ValueError, match="gx"):
        InverseSystem(model, [np.nan, 1.0, 1.0])
    inv = InverseSystem(model, gx)
    with pytest.raises(ValueError, match="z_aux"):
        inv.step(float("nan"))
    assert inv.zmp_shift == 0.0
