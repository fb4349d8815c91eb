"""Online servo-stiffness estimate (zmpwalk.balance.stiffness, eqs. K1-K3): the load torques
against the virtual work of the leg's kinematics (finite differences), the recursive estimate
against the batch least squares on a synthetic compliant leg, and a walk on a stiff robot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from zmpwalk.balance.config import StiffnessConfig
from zmpwalk.balance.stiffness import (
    ESTIMATION_JOINTS,
    StiffnessEstimator,
    fit_compliance,
    load_torques,
)
from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics
from zmpwalk.nao.posture import crouch_posture

TS = 0.01
LEFT = nao.LEG_INDEX["left"]


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_load_torques_are_the_virtual_work_of_the_ground_force():
    q = crouch_posture(0.26)[LEFT]
    cop, load, rot = np.array([0.012, -0.006]), 48.0, _rot_y(0.05)
    tau = load_torques("left", q, cop, load, rot)
    force = rot.T @ np.array([0.0, 0.0, load])  # in the torso frame

    def point(angles):
        sole = kinematics.leg_fk("left", angles)
        return sole[:3, :3] @ np.array([cop[0], cop[1], 0.0]) + sole[:3, 3]

    eps = 1e-6
    for j in range(6):  # tau_j = f . d r / d q_j (the point fixed in the foot)
        dq = np.zeros(6)
        dq[j] = eps
        work = (point(q + dq) - point(q - dq)) @ force / (2 * eps)
        assert tau[j] == pytest.approx(work, abs=1e-6)


def test_fit_compliance_recovers_stiffness_and_damping():
    rng = np.random.default_rng(0)
    tau, rate = rng.normal(0, 1.5, 500), rng.normal(0, 0.5, 500)
    kp, kv = 120.0, 2.0
    d = tau / kp - kv / kp * rate + rng.normal(0, 1e-4, 500)
    c, c_v = fit_compliance(tau, d, rate)
    assert 1 / c == pytest.approx(kp, rel=0.02)
    assert c_v / c == pytest.approx(kv, rel=0.05)


def _synthetic_walk(kp: float, kv: float, delay: int, n: int = 400, share=1.0, scale=None):
    """Frames of a left leg in single support whose servos obey (K1) exactly: the encoders
    ``q``, the previous tick's targets, the FSR loads and CoPs as read (``delay`` ticks late);
    ``scale(k)``: the stiffness command in force (the servo's gain ``s kp``, damping ``kv``)."""
    base = crouch_posture(0.26)
    ticks = []
    for k in range(n):
        t = k * TS
        q = base.copy()
        q[LEFT[2:5]] += 0.05 * np.sin(2 * math.pi * np.array([1.1, 0.7, 1.7]) * t)
        cop = np.array([0.02 * math.sin(2 * math.pi * 2.3 * t), 0.01 * math.cos(5.0 * t)])
        ticks.append((q, cop))
    frames, total = [], 52.0
    for k in range(1, n):
        q, _ = ticks[k]
        rate = (q - ticks[k - 1][0]) / TS
        cop = ticks[k][1]
        tau = np.zeros(26)
        tau[LEFT] = load_torques("left", q[LEFT], cop, share * total, np.eye(3))
        gain = kp * (1.0 if scale is None else scale(k))
        q_cmd_prev = q - tau / gain + kv / gain * rate  # (K1) solved for the target
        shown = max(k - delay, 1)  # the FSRs show the tick `delay` ago
        loads = (share * total, (1 - share) * total)
        frames.append((q, q_cmd_prev, loads, (ticks[shown][1], np.zeros(2))))
    return frames


def _estimate(frames, delay, nominal=50.0, cfg=None, scale=None):
    est = StiffnessEstimator(cfg or StiffnessConfig(), nominal, TS, delay, 52.0)
    for k, (q, q_cmd_prev, loads, cops) in enumerate(frames, start=1):
        est.update(q, np.eye(3), q_cmd_prev, loads, cops, 1.0 if scale is None else scale(k))
    return est


@pytest.mark.parametrize("kp, kv, delay", [(35.0, 1.5, 5), (200.0, 1.5, 5), (100.0, 3.0, 3)])
def test_recursive_estimate_matches_the_batch_fit_on_a_compliant_leg(kp, kv, delay):
    frames = _synthetic_walk(kp, kv, delay)
    exact = StiffnessConfig(prior_weight=0.0, forget_s=1e4, rate_ridge=1e-9)
    est = _estimate(frames, delay, cfg=exact)
    with_prior = _estimate(frames, delay)  # the default prior (50) and forgetting
    # batch least squares over the same samples, an independent computation of (K1)
    taus, ds, rates = [], [], []
    for k in range(delay + 1, len(frames)):
        q_then, cmd_then = frames[k - delay][0], frames[k - delay][1]
        rate = (q_then - frames[k - delay - 1][0]) / TS
        tau = load_torques("left", q_then[LEFT], frames[k][3][0], 52.0, np.eye(3))
        for j in ESTIMATION_JOINTS:
            taus.append(tau[j])
            ds.append((q_then - cmd_then)[LEFT[j]])
            rates.append(rate[LEFT[j]])
    c, _ = fit_compliance(np.array(taus), np.array(ds), np.array(rates))
    assert 1 / c == pytest.approx(kp, rel=1e-6)
    assert est.samples == len(taus)
    assert est.stiffness == pytest.approx(1 / c, rel=1e-4)
    assert abs(with_prior.stiffness - kp) < 0.15 * abs(50.0 - kp) + 1e-6  # pulled to the prior


def test_no_estimate_without_single_support_and_prior_without_data():
    frames = _synthetic_walk(150.0, 1.5, 5, n=100, share=0.5)
    est = _estimate(frames, 5, nominal=50.0)
    assert est.samples == 0 and est.stiffness == 50.0
    with pytest.raises(ValueError, match="nominal"):
        StiffnessEstimator(StiffnessConfig(), 0.0, TS, 5, 52.0)


@pytest.mark.slow
def test_stiff_robot_walk_estimates_its_stiffness_and_tracks(tmp_path):
    """kp 200 (four times the nominal): the estimate lands within 30 % and, softened to the
    nominal robot through the servos' stiffness, the walk tracks within the robustness target's
    20 mm on both axes (without the estimate: 47 / 26 mm on this walk)."""
    from zmpwalk.config import Config, config_from_mapping, config_to_mapping
    from zmpwalk.engine.run import run_walk

    data = config_to_mapping(Config())
    data["engine"].update(controller="lmpc-constrained", speed=0.14, steps=10)
    data["robot"]["servo_kp"] = 200.0
    m = run_walk(config_from_mapping(data), tmp_path, progress=False, plots=False)
    assert not m["fell"]
    assert m["stiffness_estimate"] == pytest.approx(200.0, rel=0.3)
    # softened through the servos: the command is the softened gain over the estimate
    softened = 50.0 * (1 + StiffnessConfig().soften_margin)
    assert m["leg_stiffness_command"] == pytest.approx(softened / m["stiffness_estimate"], abs=1e-3)
    assert m["zmp_rmse_m"]["y"] < 0.020 and m["zmp_rmse_m"]["x"] < 0.020


def _servo_under_load(kp, kv, load, estimator, ticks=300, sub=10):
    """A joint of inertia 0.01 kg m^2 on a position servo ``kp (u - q) - kv q_dot`` holding a
    constant load torque, its target ``u`` softened (K4) once per tick from the encoder."""
    q, qd, inertia, dt = 0.0, 0.0, 0.01, TS / sub
    joints = np.array([LEFT[3]])
    for _ in range(ticks):
        meas = np.zeros(26)
        meas[LEFT[3]] = q
        u = estimator.soften(np.zeros(26), meas, joints)[LEFT[3]]
        for _ in range(sub):  # semi-implicit Euler
            qd += dt * (kp * (u - q) - kv * qd + load) / inertia
            q += dt * qd
    return q


def test_softening_makes_a_stiff_servo_deflect_as_the_nominal_one():
    cfg = StiffnessConfig(soften_margin=0.2)
    est = StiffnessEstimator(cfg, 50.0, TS, 5, 52.0)
    est.stiffness = 200.0  # as if estimated
    assert est.effective == pytest.approx(60.0)
    load = 1.2  # N m
    q = _servo_under_load(200.0, 1.5, load, est)
    assert q == pytest.approx(load / 60.0, rel=1e-3)  # the nominal (1 + margin) compliance
    est.stiffness = 55.0  # within the margin: nothing changes
    assert est.effective == 55.0
    assert _servo_under_load(55.0, 1.5, load, est) == pytest.approx(load / 55.0, rel=1e-3)
    off = StiffnessEstimator(StiffnessConfig(soften=False), 50.0, TS, 5, 52.0)
    off.stiffness = 200.0
    assert off.effective == 200.0
    assert _servo_under_load(200.0, 1.5, load, off) == pytest.approx(load / 200.0, rel=1e-3)


def test_the_estimate_is_the_servos_own_gain_under_a_stiffness_command():
    """Samples taken at stiffness ``s`` show ``s kp``; divided by the ``s`` in force the
    estimate is ``kp`` itself, whatever the command did meanwhile (so the softening it
    drives does not feed back into it); without the division it is the mixture."""
    def scale(k):
        return 0.3 + 0.7 * (k % 97) / 96  # any pattern: the division is per sample

    frames = _synthetic_walk(200.0, 1.5, 5, scale=scale)
    exact = StiffnessConfig(prior_weight=0.0, forget_s=1e4, rate_ridge=1e-9)
    assert _estimate(frames, 5, cfg=exact, scale=scale).stiffness == pytest.approx(200.0, rel=1e-4)
    mixed = _estimate(frames, 5, cfg=exact).stiffness  # the scale ignored
    assert 0.3 * 200.0 < mixed < 0.9 * 200.0


def test_servo_softening_commands_the_nominal_gain_and_leaves_the_targets():
    cfg = StiffnessConfig(soften_margin=0.2)
    est = StiffnessEstimator(cfg, 50.0, TS, 5, 52.0, servo=True)
    assert est.by_servo and est.servo_scale == 1.0  # the prior: nothing to soften
    est.stiffness = 200.0
    assert est.servo_scale == pytest.approx(60.0 / 200.0)
    assert est.effective == pytest.approx(60.0)
    q = np.arange(26.0)
    assert est.soften(q, q + 1.0, LEFT) is q  # the targets untouched
    load = 1.2  # the servo at kp 200 x the command deflects as the nominal (1 + margin) one
    assert _servo_under_load(200.0 * est.servo_scale, 1.5, load, est) == pytest.approx(
        load / 60.0, rel=1e-3
    )
    est.stiffness = 400.0  # beyond 1 / servo_floor: the floor holds, the layer knows it
    assert est.servo_scale == cfg.servo_floor == 0.25
    assert est.effective == pytest.approx(100.0)
    est.stiffness = 55.0  # within the margin
    assert est.servo_scale == 1.0
    for other in (StiffnessConfig(soften_by="targets"), StiffnessConfig(soften=False)):
        assert not StiffnessEstimator(other, 50.0, TS, 5, 52.0, servo=True).by_servo
    no_command = StiffnessEstimator(cfg, 50.0, TS, 5, 52.0, servo=False)  # a robot without one
    no_command.stiffness = 200.0
    assert no_command.servo_scale == 1.0 and no_command.soften(q, q + 1.0, LEFT) is not q


@pytest.mark.parametrize(
    "soften_by, is_gain, by_servo",
    [("auto", True, True), ("auto", False, False), ("servo", False, True),
     ("targets", True, False)],  # fmt: skip
)
def test_the_engine_softens_through_the_servos_where_the_command_is_a_gain(
    soften_by, is_gain, by_servo, monkeypatch
):
    """``auto``: the servos' stiffness command where it scales the gain (the simulator), the
    targets on a robot whose command is not known to (a real NAO through LoLA)."""
    from zmpwalk.config import Config, config_from_mapping, config_to_mapping
    from zmpwalk.engine.walk import WalkEngine, standing_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    monkeypatch.setattr(MujocoNao, "stiffness_is_gain", is_gain)
    data = config_to_mapping(Config())
    data["engine"].update(controller="preview", steps=2)
    data["stiffness"]["soften_by"] = soften_by
    cfg = config_from_mapping(data)
    q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
    engine = WalkEngine(cfg, MujocoNao(cfg.robot, cfg.sensors, posture=q0), q0)
    assert engine.stiffness.by_servo is by_servo
