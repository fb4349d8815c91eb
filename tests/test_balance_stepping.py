"""Push-recovery stepping (balance/stepping.py) and the anchored plan after a corrected step."""

import dataclasses
import math

import numpy as np
import pytest

from zmpwalk.balance import stepping
from zmpwalk.config import Config
from zmpwalk.gait.anchoring import SteeredPlanner
from zmpwalk.gait.footsteps import Footstep


def _sole(x=0.0, y=0.0, yaw=0.0):
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:2, 3] = [x, y]
    return m


def test_touchdown_deviation_integrates_the_capture_point_with_the_cop_at_its_limit():
    """(S1) against a direct integration of e_dot = omega (e - dp), dp held at the limit."""
    omega, reach, e0, t_end = 6.14, np.array([0.03, 0.02]), np.array([0.05, -0.035]), 0.25
    e, dt = e0.copy(), 1e-5
    for _ in range(int(round(t_end / dt))):
        e += dt * omega * (e - np.sign(e) * reach)
    got = stepping.touchdown_deviation(e0, reach, omega, t_end)
    assert got == pytest.approx(e, rel=1e-3)
    # inside what the ankle holds the deviation is not grown
    held = stepping.touchdown_deviation(np.array([0.01, -0.01]), reach, omega, t_end)
    assert held == pytest.approx([0.01, -0.01])


def test_capture_step_leaves_the_next_ankle_its_share():
    out = stepping.capture_step(np.array([0.10, -0.05]), np.array([0.02, 0.02]))
    assert out == pytest.approx([0.08, -0.03])
    assert stepping.capture_step(np.array([0.01, -0.01]), np.full(2, 0.02)) == pytest.approx(0)


def test_ankle_reach_is_the_distance_to_the_sole_edge_per_axis():
    half = (0.068, 0.034)
    reach = stepping.ankle_reach(np.array([0.01, 0.0]), _sole(), half, np.array([1.0, -1.0]))
    assert reach == pytest.approx([0.058, 0.034])
    # a turned sole (90 deg): world x runs along the sole's width
    reach = stepping.ankle_reach(np.zeros(2), _sole(yaw=math.pi / 2), half, np.array([1.0, 1.0]))
    assert reach == pytest.approx([0.034, 0.068])


def test_encoder_capture_point_sees_a_velocity_change_within_two_ticks():
    ts, omega = 0.01, 6.14
    est = stepping.EncoderCapturePoint(omega, ts)
    x_cmd = np.zeros((2, 3))
    for k in range(5):  # standing still, then moving at 0.3 m/s in x
        c = np.array([0.0 if k < 3 else 0.3 * ts * (k - 2), 0.0])
        e = est.update(c, x_cmd)
    # two ticks at 0.3 m/s: the position 6 mm, the two-tick velocity 0.3 m/s
    assert e == pytest.approx([0.006 + 0.3 / omega, 0.0])


def test_a_corrected_step_moves_the_next_support_on_an_anchored_plan():
    """After the plan is anchored on a measured (slightly turned) support foot, a landing
    correction rebuilds the steps; the next step must stand where the corrected foot lands
    (on the uncorrected target the measured landing would be rejected)."""
    cfg = Config()
    gait = dataclasses.replace(cfg.gait, step_correction_max=0.09)
    planner = SteeredPlanner(gait, 10, (0.14, 0.0, 0.0), ts=cfg.model.ts)
    st = planner.plan.steps[4]
    sup = st.support
    planner.anchor(st.ss_begin, Footstep(sup.x + 0.003, sup.y, sup.theta + 0.015, sup.side))
    before = planner.plan.steps[4].target
    planner.correct_step((st.ss_begin + st.ss_end) // 2, (0.02, 0.01), kp=1.0)
    target = planner.plan.steps[4].target
    assert target.x == pytest.approx(before.x + 0.02, abs=2e-3)
    nxt = planner.plan.steps[5]
    assert (nxt.support.x, nxt.support.y) == pytest.approx((target.x, target.y), abs=1e-9)
    assert nxt.target.x - nxt.support.x == pytest.approx(before.x - sup.x, abs=0.01)


def test_encoder_capture_point_reads_no_push_in_a_jump_of_its_base():
    """Moving at 0.3 m/s, the odometry's base moves by 4 cm between two readings (a change of
    support): after ``rebase`` the velocity stays 0.3 m/s; without it a 2 m/s spike shows."""
    ts, omega = 0.01, 6.14
    x_cmd = np.zeros((2, 3))
    out = []
    for rebase in (True, False):
        est = stepping.EncoderCapturePoint(omega, ts)
        for k in range(6):
            if k == 4 and rebase:
                est.rebase()
            c = np.array([0.3 * ts * k + (0.04 if k >= 4 else 0.0), 0.0])
            e = est.update(c, x_cmd)
        out.append(e[0] - c[0])  # the velocity part, v / omega
    assert out[0] == pytest.approx(0.3 / omega)
    assert out[1] == pytest.approx((0.3 + 0.04 / (2 * ts)) / omega)


def _layer_in_single_support(relax_s: float = 0.05, **balance):
    """A layer in the left foot's single support, the plan's ZMP on the sole centre (the
    default ``[balance]`` with ``step_relax_s`` and the ``balance`` keys replaced)."""
    from zmpwalk.balance.layer import BalanceLayer

    cfg = dataclasses.replace(Config().balance, step_relax_s=relax_s, **balance)
    layer = BalanceLayer(cfg, 0.04, 0.26, 9.81, 0.01, 5.0, (0.07, 0.04))
    layer._support = (_sole(0.2, 0.05), np.array([0.2, 0.05]), "left")
    return layer


def _need(layer, e, time_left):
    """The touchdown rule's landing for deviation ``e``, computed from S1-S2 directly."""
    reach = np.asarray(layer.cfg.step_reach) * stepping.ankle_reach(
        np.array([0.2, 0.05]), _sole(0.2, 0.05), layer.half, e
    )
    grown = stepping.touchdown_deviation(e, reach, layer.omega, time_left)
    need = stepping.capture_step(grown, np.full(2, layer.cfg.step_margin))
    return np.clip(need, -layer.cfg.step_max, layer.cfg.step_max), reach


@pytest.mark.parametrize("relax_s", [0.0, 0.05])
def test_landing_correction_relaxes_to_what_touchdown_still_needs(relax_s):
    """A forward deviation that asks for a full step_max step, then falls back inside what the
    ankle holds: with step_relax_s 0 the largest correction is held until the foot lands; with
    step_relax_s > 0 (the default 0.05) the landing follows the smaller need, a first-order lag
    of step_relax_s (closed form: need + (held - need) (1 - ts / tau)^k), never beyond the
    largest step."""
    layer = _layer_in_single_support(relax_s)
    ts, big, small = layer.ts, np.array([0.09, 0.0]), np.array([0.04, 0.0])
    need_big, reach = _need(layer, big, 0.25)
    assert abs(big[0]) > reach[0] + layer.cfg.step_excess[0]  # the rule steps
    assert need_big[0] == pytest.approx(layer.cfg.step_max)
    layer.encoder_xi.deviation = big
    first = layer.step_offset(5, 0.1, 0.25)
    assert first == pytest.approx(need_big)
    need_small, _ = _need(layer, small, 0.2)
    assert 0.0 < need_small[0] < need_big[0]
    layer.encoder_xi.deviation = small
    got = [layer.step_offset(5, 0.1 + 0.05 * k, 0.2)[0] for k in range(1, 11)]
    if relax_s == 0.0:
        assert got == pytest.approx([need_big[0]] * 10)
    else:
        a = 1.0 - ts / relax_s
        want = [need_small[0] + (need_big[0] - need_small[0]) * a**k for k in range(1, 11)]
        assert got == pytest.approx(want)
    # a need against the correction's sign relaxes it towards zero, never across
    layer.encoder_xi.deviation = -small
    back = [layer.step_offset(5, 0.6, 0.2)[0] for _ in range(30)]
    assert min(back) >= 0.0
    assert back[-1] == pytest.approx(need_big[0] if relax_s == 0.0 else got[-1] * a**30)


def test_relaxed_landing_follows_a_larger_push_at_once():
    """After the landing relaxed, a deviation beyond what the swing stepped for moves the
    landing at once (no low-pass lag on a new push)."""
    layer = _layer_in_single_support(0.05)
    moderate, small, big = np.array([0.06, 0.0]), np.array([0.03, 0.0]), np.array([0.1, 0.0])
    need_moderate, reach = _need(layer, moderate, 0.05)
    assert abs(moderate[0]) > reach[0] + layer.cfg.step_excess[0]
    assert 0.0 < need_moderate[0] < layer.cfg.step_max
    layer.encoder_xi.deviation = moderate
    assert layer.step_offset(3, 0.1, 0.05) == pytest.approx(need_moderate)
    layer.encoder_xi.deviation = small
    for _ in range(5):
        relaxed = layer.step_offset(3, 0.2, 0.05)[0]
    assert relaxed < need_moderate[0]
    layer.encoder_xi.deviation = big
    need_big, _ = _need(layer, big, 0.2)
    assert need_big[0] > need_moderate[0]
    assert layer.step_offset(3, 0.3, 0.2)[0] == pytest.approx(need_big[0])


def test_lead_deviation_extrapolates_only_a_growing_deviation():
    """(S3) against the closed form: e + (e_k - e_{k-2}) / (2 ts) * lead on the axes where the
    rate grows |e|; a shrinking axis, a zero lead or too short a history give e itself."""
    ts, lead = 0.01, np.array([0.03, 0.04])
    recent = [np.array([0.010, -0.020]), np.array([0.014, -0.026]), np.array([0.020, -0.030])]
    got = stepping.lead_deviation(recent[-1], recent, ts, lead)
    rate = (recent[-1] - recent[0]) / (2 * ts)  # 0.5 and -0.5 m/s
    assert got == pytest.approx(recent[-1] + rate * lead)
    shrinking = [np.array([0.030, -0.040]), np.array([0.025, -0.035]), np.array([0.020, -0.030])]
    assert stepping.lead_deviation(shrinking[-1], shrinking, ts, lead) == pytest.approx(
        shrinking[-1]
    )
    assert stepping.lead_deviation(recent[-1], recent, ts, (0.0, 0.0)) == pytest.approx(
        recent[-1]
    )
    assert stepping.lead_deviation(recent[-1], recent[1:], ts, lead) == pytest.approx(recent[-1])


def _first_step_tick(lead_y, swing_phase=0.6):
    """(tick the layer first steps to the right, the tick computed by hand) for an encoder CoM
    accelerating sideways at 1.5 m/s^2 (a push still acting), with step_lead_s (0, lead_y), at
    ``swing_phase`` (the look-ahead applies from step_lead_phase, 0.5, on)."""
    layer = _layer_in_single_support(step_lead_s=(0.0, lead_y))
    cfg = layer.cfg
    ts, accel = layer.ts, -1.5  # to the right: towards the swing foot
    com = [np.array([0.2, 0.05 + 0.5 * accel * (k * ts) ** 2]) for k in range(40)]
    x_cmd = np.array([[0.2, 0.0, 0.0], [0.05, 0.0, 0.0]])
    reach = np.asarray(cfg.step_reach) * stepping.ankle_reach(
        np.array([0.2, 0.05]), _sole(0.2, 0.05), layer.half, np.array([0.0, -1.0])
    )
    want, e_hand = None, []
    for k in range(40):  # the encoder capture point c + v / omega, v a two-tick difference
        v = (com[k] - com[k - 2]) / (2 * ts) if k >= 2 else np.zeros(2)
        e_hand.append(com[k] - x_cmd[:, 0] + v / layer.omega)
        lead = (0.0, lead_y) if swing_phase >= cfg.step_lead_phase else (0.0, 0.0)
        ahead = stepping.lead_deviation(e_hand[-1], e_hand[-3:], ts, lead)
        if want is None and abs(ahead[1]) > reach[1] + cfg.step_excess[1]:
            want = k
    got = None
    for k in range(40):
        layer.observe(com[k], x_cmd)
        offset = layer.step_offset(5, swing_phase, 0.2)
        if got is None and offset is not None and offset[1] < 0.0:
            got = k
    return got, want


def test_step_lead_steps_a_growing_push_earlier():
    """The tick the touchdown rule first steps for a push still acting, against the tick
    computed by hand from the encoder capture point and (S3): with a 40 ms lead it comes
    earlier than on the deviation now, in the swing's second half only."""
    now, now_hand = _first_step_tick(0.0)
    ahead, ahead_hand = _first_step_tick(0.04)
    early, early_hand = _first_step_tick(0.04, swing_phase=0.3)
    assert None not in (now_hand, ahead_hand, early_hand)
    assert (now, ahead, early) == (now_hand, ahead_hand, early_hand)
    assert ahead < now and early == now


def test_step_lead_leaves_a_push_towards_the_support_foot_to_the_deviation_now():
    """The same push to the left, towards the left support foot (the landing does not move
    there): the trigger does not look ahead, with or without step_lead_s."""
    ticks = []
    for lead_y in (0.0, 0.04):
        layer = _layer_in_single_support(step_lead_s=(0.0, lead_y))
        x_cmd = np.array([[0.2, 0.0, 0.0], [0.05, 0.0, 0.0]])
        for k in range(40):
            layer.observe(np.array([0.2, 0.05 + 0.75 * (k * 0.01) ** 2]), x_cmd)
            layer.step_offset(5, 0.6, 0.2)
            if layer.recovering:  # the rule stepped (an inward landing is not moved)
                ticks.append(k)
                break
    assert len(ticks) == 2 and ticks[0] == ticks[1]
