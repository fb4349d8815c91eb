"""The true ZMP resolved within each control period: the simulator's per-physics-step samples
(GroundTruth.zmp_period), their period moments and the time-integrated tracking error."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from zmpwalk.engine.metrics import period_squared_error, period_tracking
from zmpwalk.engine.record import COL, period_moments, period_weights
from zmpwalk.sim.mujoco import require_mujoco

mujoco = require_mujoco()  # after MUJOCO_GL is chosen (headless: EGL)


def _signal(s):
    return 0.03 + 0.02 * s + 0.004 * np.sin(2 * np.pi * 3 * s + 0.7)


def test_period_moments_against_quadrature_and_a_weighted_line_fit():
    n = 400
    _, s = period_weights(n)
    z = np.column_stack([_signal(s), -_signal(-s)])
    mean, std, ramp = period_moments(z)
    for k, f in enumerate((_signal, lambda u: -_signal(-u))):
        m = quad(f, -0.5, 0.5)[0]
        var = quad(lambda u, f=f, m=m: (f(u) - m) ** 2, -0.5, 0.5)[0]
        assert mean[k] == pytest.approx(m, abs=1e-8)
        assert std[k] == pytest.approx(np.sqrt(var), rel=1e-4)
        w, _ = period_weights(n)  # least-squares line with the trapezoid weights
        slope = np.polyfit(s, z[:, k], 1, w=np.sqrt(w))[0]
        assert ramp[k] == pytest.approx(slope, rel=1e-9)


def test_period_squared_error_is_the_time_mean_of_the_squared_error():
    _, s = period_weights(2000)
    z = np.column_stack([_signal(s), 0.5 * _signal(s) + 0.01])
    r_start, r_end = np.array([0.035, 0.01]), np.array([0.05, 0.02])
    r = 0.5 * (r_start + r_end) + np.outer(s, r_end - r_start)
    w, _ = period_weights(2000)
    direct = w @ (z - r) ** 2
    got = period_squared_error(*period_moments(z), r_start, r_end)
    np.testing.assert_allclose(got, direct, rtol=1e-6)


def test_period_moments_reject_bad_shapes_and_carry_nan():
    with pytest.raises(ValueError, match="samples"):
        period_moments(np.zeros(5))
    with pytest.raises(ValueError, match="n >= 1"):
        period_weights(0)
    z = np.zeros((11, 2))
    z[3, 1] = np.nan
    mean, std, ramp = period_moments(z)
    assert np.isfinite(mean[0]) and np.isnan(mean[1]) and np.isnan(ramp[1])


def test_period_tracking_without_the_columns_is_none():
    log = {COL.t: np.arange(3.0), COL.t_truth: np.arange(3.0) + 1}
    out = period_tracking(log, (COL.zmp_ref_x, COL.zmp_ref_y), 1.0, np.ones(3, bool))
    assert all(v == {"x": None, "y": None} for v in out.values()) and len(out) == 3


def test_the_simulator_samples_every_physics_step_of_the_period():
    """Rows 1..n of zmp_period against a second robot stepped one physics step at a time with
    the contact ZMP taken from its full truth() after each step; row 0 is under the new targets."""
    from zmpwalk.sim.mujoco.robot import MujocoNao

    a, b = MujocoNao(), MujocoNao()
    rng = np.random.default_rng(3)
    n = a.cfg.substeps
    for tick in range(30):
        target = a.targets + rng.normal(0.0, 0.01, a.targets.shape) * (tick > 5)
        for r in (a, b):
            r.command(target)
        before = a.truth().zmp[:2].copy()
        a.step()
        period = a.truth().zmp_period
        assert period.shape == (n + 1, 2)
        np.testing.assert_allclose(period[-1], a.truth().zmp[:2], atol=1e-12)
        rows = []
        for _ in range(n):  # b: the same physics, a full forward pass after every step
            mujoco.mj_step(b.model, b.data)
            mujoco.mj_forward(b.model, b.data)
            rows.append(b.truth().zmp[:2].copy())
        np.testing.assert_allclose(period[1:], rows, atol=1e-9)
        if tick > 6:  # the target step changes the contact force at once
            assert np.max(np.abs(period[0] - before)) > 1e-6
