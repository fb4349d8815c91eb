"""Step timing adjustment (balance/timing.py): the deadline (T1), the shortening (T2), the clock."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from zmpwalk.balance import timing
from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.gait.config import GaitConfig
from zmpwalk.gait.footsteps import Footstep

OMEGA = math.sqrt(9.81 / 0.26)


def _need(e, reach, absorb, t):
    """(S1)-(S2) by direct integration of e_dot = omega (e - dp), dp held at the ankle's limit."""
    e = np.array(e, dtype=float)
    dt = 1e-4
    for _ in range(int(round(t / dt))):
        e += dt * OMEGA * np.where(np.abs(e) > reach, e - np.sign(e) * reach, 0.0)
    return np.sign(e) * np.maximum(np.abs(e) - absorb, 0.0)


ARGS = dict(reach=np.array([0.03, 0.02]), absorb=np.full(2, 0.02), omega=OMEGA, ts=0.01)


def test_a_swing_that_cannot_catch_the_push_in_time_lands_sooner():
    """A deviation whose landing at the planned touchdown (0.2 s) would need more than the 4 cm
    of room: the chosen touchdown is the latest whose need, integrated independently, fits."""
    e, room = np.array([0.05, 0.0]), np.array([0.04, 0.0])
    ticks = range(5, 21)
    n = timing.choose_touchdown(e, room=room, catch=room, later=np.zeros(2), ticks=ticks,
                                planned=20, foot=np.zeros(2), base=np.zeros(2), speed=10.0,
                                **ARGS)  # fmt: skip
    assert n < 20
    assert abs(_need(e, ARGS["reach"], 0.02, n * 0.01)[0]) <= room[0] + 5e-4
    assert abs(_need(e, ARGS["reach"], 0.02, (n + 1) * 0.01)[0]) > room[0] + 4e-4
    # nothing to catch: the planned touchdown stays
    n = timing.choose_touchdown(np.array([0.01, 0.0]), room=room, catch=room, later=np.zeros(2),
                                ticks=ticks, planned=20, foot=np.zeros(2), base=np.zeros(2),
                                speed=10.0, **ARGS)  # fmt: skip
    assert n == 20


def test_a_foot_sent_far_gets_the_time_it_needs():
    """Landing 6 cm away at 0.4 m/s needs 0.15 s: an earlier touchdown is not feasible, and if
    none is, the latest is taken."""
    e, room = np.array([0.07, 0.0]), np.array([0.06, 0.0])
    n = timing.choose_touchdown(e, room=room, catch=room, later=np.zeros(2), ticks=range(5, 31),
                                planned=20, foot=np.array([-0.0, 0.0]), base=np.zeros(2),
                                speed=0.4, **ARGS)  # fmt: skip
    need = min(abs(_need(e, ARGS["reach"], 0.02, n * 0.01)[0]), room[0])
    assert need <= 0.4 * n * 0.01 + 1e-9
    n = timing.choose_touchdown(e, room=room, catch=room, later=np.zeros(2), ticks=range(5, 9),
                                planned=8, foot=np.array([-0.2, 0.0]), base=np.zeros(2),
                                speed=0.4, **ARGS)  # fmt: skip
    assert n == 8


def test_a_push_towards_the_support_foot_lands_the_swing_foot_early():
    """No room for this landing (y), the other foot's step 0.26 s later catches up to 6 cm:
    the sooner this foot lands the less is left uncaught, so the earliest touchdown wins."""
    e = np.array([0.0, 0.045])
    n = timing.choose_touchdown(e, room=np.zeros(2), catch=np.array([0.0, 0.06]),
                                later=np.array([0.0, 0.26]), ticks=range(8, 21), planned=20,
                                foot=np.zeros(2), base=np.zeros(2), speed=10.0,
                                **ARGS)  # fmt: skip
    assert n == 8
    left = [max(abs(_need(e, ARGS["reach"], 0.02, m * 0.01 + 0.26)[1]) - 0.06, 0) for m in (8, 20)]
    assert left[0] < left[1]


def test_the_clock_keeps_the_swing_continuous_and_lands_when_chosen():
    clock = timing.StepClock()
    # swing 3 planned from plan tick 100 to 130; at plan tick 110 (real 110, phase 1/3) land in
    # 10 real ticks: 10 plan ticks are left out
    k = clock.retime(3, 110, 110, 1 / 3, 130, 10)
    assert k == 120 and clock.skipped == 10 and clock.remaining(k, 130) == 10
    assert clock.phase(3, 110, 2 / 3) == pytest.approx(1 / 3)  # the foot does not jump
    phases = [clock.phase(3, t, 0.0) for t in range(110, 121)]
    assert np.diff(phases) == pytest.approx(np.full(10, (2 / 3) / 10))
    assert clock.phase(4, 140, 0.25) == 0.25  # other steps keep the plan's phase
    # lengthened: land in 15 real ticks from plan tick 125 (5 planned): the clock holds 10
    k = clock.retime(5, 125, 115, 0.5, 130, 15)
    assert k == 125 and clock.hold == 10
    steps = [clock.advance() for _ in range(12)]
    assert steps == [0] * 10 + [1, 1] and clock.skipped == 0
    assert clock.phase(5, 130, 0.0) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="cannot land"):
        clock.retime(3, 125, 0, 0.5, 130, 0)


def test_step_room_is_what_the_nao_step_limits_leave():
    gait = GaitConfig()
    support = Footstep(0.0, -0.056, 0.0, "right")
    target = Footstep(0.05, 0.056, 0.0, "left")  # 5 cm ahead, 0.112 m apart
    room = timing.step_room(support, target, np.array([1.0, 1.0]), 0.06, gait)
    assert room == pytest.approx([gait.max_step_x - 0.05, 0.06])  # x to 8 cm; y by step_max
    room = timing.step_room(support, target, np.array([-1.0, 1.0]), 0.2, gait)
    assert room == pytest.approx(
        [0.05 + gait.max_step_x_backward, gait.max_feet_separation - 0.112]
    )
    # towards the support foot: none when inward steps are not allowed, else to min separation
    inward = np.array([0.0, -1.0])
    room = timing.step_room(support, target, np.array([1.0, -1.0]), 0.06, gait, inward)
    assert room[1] == 0.0
    room = timing.step_room(support, target, np.array([1.0, -1.0]), 0.06, gait)
    assert room[1] == pytest.approx(0.112 - gait.min_feet_separation)


def _retime_after(e, inward_mode: str, controller="lmpc-constrained", hold_planner="preview"):
    """retime_swing on swing 3 (support right foot, plan ticks to touchdown 130, now plan and
    real tick 110, 10 ticks after lift-off) with the layer's deviation ``e`` on the y axis;
    returns (real ticks to the touchdown after it, the clock)."""
    data = config_to_mapping(Config())
    data["balance"]["timing_inward"] = inward_mode
    data["balance"]["hold_planner"] = hold_planner
    data["engine"]["controller"] = controller
    cfg = config_from_mapping(data)
    support = Footstep(0.0, -0.056, 0.0, "right")
    base = Footstep(0.05, 0.056, 0.0, "left")
    step = SimpleNamespace(index=3, support=support, ss_end=130)
    state = (np.array([0.0, e]), np.array([0.03, 0.02]), np.array([False, True]))
    clock = timing.StepClock()
    k = timing.retime_swing(clock, OMEGA, np.array([0.0, -1.0]), cfg, state, step, 110, 110,
                            0.33, base, 10, np.array([0.03, 0.056]))  # fmt: skip
    return clock.remaining(k, 130), clock


@pytest.mark.parametrize("mode", ["hold", "early"])
def test_a_push_towards_the_support_foot_holds_or_lands_early(mode):
    """Towards the support foot (y < 0 here): 'hold' keeps the single support
    timing_hold_single_s long from lift-off (0.5 s: 50 - 10 ticks from now, the plan clock held
    for the 20 beyond the planned touchdown); 'early' lands at the earliest allowed touchdown
    (timing_min_single_s 0.2 s from lift-off, i.e. 10 ticks from now)."""
    left, clock = _retime_after(-0.08, mode)
    if mode == "hold":
        assert left == 40 and clock.hold == 20 and clock.held_inward == 3
    else:
        assert left == 10 and clock.hold == 0 and clock.skipped == 10
        assert clock.held_inward is None


def test_a_push_away_from_the_support_foot_is_timed_the_same_either_way():
    """The hold is only for pushes towards the support foot: outward, both modes agree."""
    assert _retime_after(0.08, "hold")[0] == _retime_after(0.08, "early")[0]


def test_auto_holds_and_lands_early_only_under_lmpcs_planning_the_hold_themselves():
    """``auto``: hold for every controller while preview control plans the held ticks (the
    default ``hold_planner``); the LMPCs planning them themselves land early."""
    hold = _retime_after(-0.08, "hold")[0]
    early = _retime_after(-0.08, "early")[0]
    assert hold != early
    for controller in ("preview", "lmpc", "lmpc-constrained"):
        assert _retime_after(-0.08, "auto", controller)[0] == hold
        own = _retime_after(-0.08, "auto", controller, hold_planner="own")[0]
        assert own == (hold if controller == "preview" else early)
