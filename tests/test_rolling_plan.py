"""The rolling plan: windows sampled on demand, steps planned to a horizon (docs/design/tick.md).

Each check holds the rolling plan against a plan built whole: every step planned at once
and the whole plan sampled segment by segment from :func:`zmpwalk.gait.timeline.sample_layout`
(written out here, independently of :meth:`WalkPlan.window`).
"""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zmpwalk.gait import Footstep, FootstepPlanner, GaitConfig
from zmpwalk.gait.anchoring import SteeredPlanner
from zmpwalk.gait.plan import Phase
from zmpwalk.gait.timeline import phase_codes, sample_layout
from zmpwalk.geometry import wrap_angle

CFG = GaitConfig()
NAMES = ("zmp_x", "zmp_y", "theta", "cos_theta", "sin_theta", "center_x", "center_y", "phase")


def full_samples(plan) -> dict[str, np.ndarray]:
    """The whole plan sampled at once: a begin and end value per segment, blended by the
    layout's weights (stance yaws kept continuous with the first and last supports)."""
    cfg = plan.cfg
    steps = plan.steps
    layout = sample_layout(plan.timing, len(steps), cfg.zmp_transition == "smooth")

    def zmp(f):
        return f.point(cfg.zmp_offset_x, -f.sign * cfg.zmp_offset_y)

    def stand(left, right, near):
        (ax, ay), (bx, by) = zmp(left), zmp(right)
        th = left.theta + 0.5 * wrap_angle(right.theta - left.theta)
        th = near + wrap_angle(th - near)
        return (0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (left.x + right.x),
                0.5 * (left.y + right.y), th)  # fmt: skip

    sup = [(*zmp(s.support), s.support.x, s.support.y, s.support.theta) for s in steps]
    stand0 = stand(*plan.start_stance, steps[0].support.theta)
    stand1 = stand(*plan.final_stance, steps[-1].support.theta)
    begin, finish = [stand0, stand0], [stand0, sup[0]]
    for j, s in enumerate(sup):
        begin += [s, s]
        finish += [s, sup[j + 1] if j + 1 < len(sup) else stand1]
    begin.append(stand1)
    finish.append(stand1)
    b, f = np.array(begin)[layout.segment], np.array(finish)[layout.segment]
    v = b + layout.weight[:, None] * (f - b)
    return {"zmp_x": v[:, 0], "zmp_y": v[:, 1], "center_x": v[:, 2], "center_y": v[:, 3],
            "theta": v[:, 4], "cos_theta": np.cos(v[:, 4]), "sin_theta": np.sin(v[:, 4]),
            "phase": phase_codes(layout, steps), "step_of": layout.step_of}  # fmt: skip


def assert_window_matches(window, full, k, length):
    n = len(full["zmp_x"])
    for name in NAMES:
        want = full[name][k : k + length]
        if k + length > n:  # past the end: the final stance repeated
            want = np.concatenate((want, np.full(k + length - n, full[name][-1])))
        assert np.allclose(getattr(window, name), want, rtol=0, atol=1e-12), name


commands = st.tuples(st.floats(-0.1, 0.2), st.floats(-0.1, 0.1), st.floats(-0.5, 0.5))


@settings(max_examples=40, deadline=None)
@given(cmd=commands, n_steps=st.integers(1, 12), smooth=st.booleans(),
       starts=st.lists(st.integers(0, 10_000), min_size=1, max_size=6),
       length=st.integers(1, 260))  # fmt: skip
def test_windows_equal_the_plan_sampled_the_old_way(cmd, n_steps, smooth, starts, length):
    cfg = GaitConfig(zmp_transition="smooth" if smooth else "linear")
    plan = FootstepPlanner(cfg, n_steps, cmd).plan
    full = full_samples(plan)
    assert np.array_equal(plan.step_of, full["step_of"])
    for s in starts:
        k = s % plan.n_samples
        assert_window_matches(plan.window(k, length), full, k, length)
        assert plan.phase_at(k) == full["phase"][k]
        assert plan.step_index_at(k) == full["step_of"][k]


def _walk(planner, horizon_window: int, anchor_noise=None, command_at=None, seed=0):
    """Walk ``planner`` tick by tick as the engine does: advance, anchor at each change of
    support on a noisy 'measured' foot, a command change at ``command_at``; yields (k, window)."""
    rng = np.random.default_rng(seed)
    k = 0
    while k < planner.plan.n_samples:
        if command_at is not None and k == command_at:
            planner.set_command(0.05, 0.06, 0.3, k)
        planner.advance(k)
        plan = planner.plan
        if anchor_noise is not None and k > 0 and plan.phase_at(k) != 0 == plan.phase_at(k - 1):
            sup = plan.steps[plan.step_index_at(k)].support
            dx, dy, dth = rng.normal(0.0, anchor_noise, 3)
            planner.anchor(k, Footstep(sup.x + dx, sup.y + dy, sup.theta + dth, sup.side))
        yield k, planner.plan.window(k, horizon_window), planner.plan.foot_state(k)
        k += 1


@pytest.mark.parametrize("anchor_noise, command_at", [(None, None), (0.004, None), (0.004, 700)])
def test_a_rolling_planner_walks_the_plan_of_a_planner_that_planned_everything(
    anchor_noise, command_at
):
    """Anchored on the same measured feet and given the same command, the planner with a
    horizon gives every tick the window and foot state of the one that planned every step."""
    window, horizon = 101, 101 + 72
    rolling = SteeredPlanner(CFG, 40, (0.2, 0.0, 0.1), horizon_ticks=horizon)
    full = SteeredPlanner(CFG, 40, (0.2, 0.0, 0.1))
    pairs = zip(_walk(rolling, window, anchor_noise, command_at),
                _walk(full, window, anchor_noise, command_at), strict=True)  # fmt: skip
    for (k, wa, fa), (_, wb, fb) in pairs:
        for name in NAMES:
            assert np.allclose(getattr(wa, name), getattr(wb, name), rtol=0, atol=1e-12), (k, name)
        assert (fa.left, fa.right, fa.step_index) == (fb.left, fb.right, fb.step_index)
        # the rolling planner never plans more than its horizon asks for
        assert len(rolling.steps) <= rolling.first_unstarted(k + horizon) + 1
    assert rolling.nominal_final_stance() == full.nominal_final_stance()


def test_work_per_change_does_not_grow_with_the_walk():
    """The steps rebuilt at a re-anchoring: the same few in a 30- and a 3000-step walk."""
    rebuilt = {}
    for n in (30, 3000):
        planner = SteeredPlanner(CFG, n, (0.2, 0.0, 0.0), horizon_ticks=173)
        k = planner.timing.ss_begin(10)
        planner.advance(k)
        before = list(planner.steps)
        planner.anchor(k, planner.plan.steps[10].support)
        rebuilt[n] = sum(1 for a, b in zip(before, planner.steps, strict=True) if a is not b)
        assert len(planner.steps) < 20
    assert rebuilt[30] == rebuilt[3000] and rebuilt[30] <= 8


def test_a_long_scripted_walk_runs_in_bounded_memory():
    """1500 steps walked through the rolling planner (advance, anchor, a command change every
    50 steps): the memory it holds grows by no more than its step records (under 1.6 kB a
    step), far from what the whole plan sampled at once would hold (36 samples x 8 arrays a
    step)."""
    planner = SteeredPlanner(CFG, 1500, (0.2, 0.0, 0.0), horizon_ticks=173)
    tracemalloc.start()
    try:
        marks = {}
        for j in range(1, 1499):
            k = planner.timing.ss_begin(j)
            planner.advance(k)
            st_j = planner.plan.steps[j]
            planner.anchor(k, st_j.support)
            planner.plan.window(k, 101)
            if j % 50 == 0:
                planner.set_command(0.2, 0.0, 0.05 * (j % 100 == 0), k)
            if j in (300, 1300):
                marks[j] = tracemalloc.get_traced_memory()[0]
    finally:
        tracemalloc.stop()
    per_step = (marks[1300] - marks[300]) / 1000
    assert per_step < 1600, f"{per_step:.0f} bytes a step"


def test_plans_know_the_walk_beyond_the_steps_planned():
    planner = FootstepPlanner(CFG, 200, (0.2, 0.0, 0.0), horizon_ticks=120)
    plan = planner.plan
    assert plan.n_steps == 200 and len(plan.steps) < 10 and not plan.complete
    assert plan.n_samples == planner.timing.n_samples(200)
    with pytest.raises(ValueError, match="final stance needs all 200 steps"):
        _ = plan.final_stance
    with pytest.raises(ValueError, match="not planned yet"):
        plan.foot_state(planner.timing.ss_begin(50))
    assert plan.first_step_after(0) == 0
    tm = planner.timing
    assert plan.first_step_after(tm.ss_begin(7)) == 8
    assert plan.first_step_after(tm.ss_begin(7) - 1) == 7
    planner.advance(tm.ss_begin(7))
    plan = planner.plan
    assert plan.phase_at(tm.ss_begin(7)) in (Phase.LEFT_SUPPORT, Phase.RIGHT_SUPPORT)
    with pytest.raises(ValueError, match="horizon_ticks"):
        FootstepPlanner(CFG, 10, (0.1, 0.0, 0.0), horizon_ticks=0)
    assert math.isfinite(plan.window(0, 101).zmp_x.sum())
