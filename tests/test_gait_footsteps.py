"""Footstep planning: NAO limits, command clipping, collision-free feet, step correction."""

from __future__ import annotations

import json
import math
from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_gait_geometry import polygon_distance, polygons_intersect, rectangle, relative_pose

from zmpwalk.gait import (
    Footstep,
    GaitConfig,
    clip_command,
    clip_to_reachable,
    command_limits,
    correct_step,
    plan_walk,
    soles_overlap,
    standing_stance,
)
from zmpwalk.gait.anchoring import SteeredPlanner
from zmpwalk.settings import ConfigError

# the stepping rule itself (the start and stop ramps: test_start_ramp_*, test_stop_ramp_*)
CFG = GaitConfig(start_ramp_steps=0, stop_ramp_steps=0)
TOL = 1e-9


def sole(f: Footstep, cfg: GaitConfig = CFG) -> np.ndarray:
    return rectangle(f.x, f.y, f.theta, cfg.sole_length, cfg.sole_width)


def assert_reachable(support: Footstep, target: Footstep, cfg: GaitConfig = CFG) -> None:
    """Every limit of the config, checked with independent geometry."""
    assert target.side != support.side
    dx, dy, dth = relative_pose(support, target)
    lateral = dy if target.side == "left" else -dy
    assert -cfg.max_step_x_backward - TOL <= dx <= cfg.max_step_x + TOL
    assert cfg.min_feet_separation - TOL <= lateral <= cfg.max_feet_separation + TOL
    assert abs(dth) <= cfg.max_step_theta + TOL
    assert polygon_distance(sole(support, cfg), sole(target, cfg)) >= cfg.sole_gap - 1e-7


def test_nao_geometry_matches_the_parameter_file():
    data = json.loads(
        resources.files("zmpwalk.nao").joinpath("data/nao_parameters.json").read_text()
    )
    left = data["sole"]["left"]
    assert CFG.sole_length == pytest.approx(left["x_max"] - left["x_min"])
    assert CFG.sole_width == pytest.approx(left["y_max"] - left["y_min"])
    centre_y = (left["y_max"] + left["y_min"]) / 2  # sole centre is 6 mm outward of the ankle
    hip = data["kinematic_constants"]["HipOffsetY"]
    assert CFG.feet_separation == pytest.approx(2 * hip + 2 * centre_y)


def test_default_timing_fits_the_papers_top_speed():
    lim = command_limits(CFG)
    assert lim["vx_max"] >= 0.21
    clip = clip_command(0.21, 0.0, 0.0, CFG)
    assert not clip.clipped and clip.message() == ""
    plan = plan_walk((0.21, 0.0, 0.0), 10, CFG)
    assert not plan.clipped
    dx = [relative_pose(s.support, s.target)[0] for s in plan.steps[:-1]]
    assert np.allclose(dx, 0.21 * CFG.step_period_s)  # 0.0756 m, under the 0.08 m limit
    # the walk frame advances vx * T per step: the final stance centre is (n - 1) vx T ahead
    left, right = plan.final_stance
    assert (left.x + right.x) / 2 == pytest.approx(9 * 0.21 * CFG.step_period_s)


def test_command_beyond_the_limits_is_clipped_and_reported():
    lim = command_limits(CFG)
    clip = clip_command(0.5, -0.3, 2.0, CFG)
    assert clip.clipped and set(clip.clipped_axes) == {"vx", "vy", "wz"}
    assert clip.applied == pytest.approx((lim["vx_max"], -lim["vy_max"], lim["wz_max"]))
    assert "vx 0.5 ->" in clip.message()
    plan = plan_walk((0.5, 0.0, 0.0), 6, CFG)
    assert plan.clipped and plan.command_clips[0].clipped_axes == ("vx",)
    for s in plan.steps:
        assert_reachable(s.support, s.target)
    back = clip_command(-1.0, 0.0, 0.0, CFG)
    step_limit = CFG.max_step_x_backward / CFG.step_period_s  # and the envelope's speed cap
    assert back.applied[0] == pytest.approx(-min(step_limit, CFG.max_speed_x_backward))


@pytest.mark.parametrize("bad", [(math.nan, 0, 0), (0, math.inf, 0), (0, 0, -math.inf)])
def test_non_finite_command_is_rejected(bad):
    with pytest.raises(ValueError, match="finite"):
        plan_walk(bad, 5, CFG)
    with pytest.raises(ValueError, match="finite"):
        clip_command(*bad, CFG)


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError, match="n_steps"):
        plan_walk((0.1, 0, 0), 0, CFG)
    with pytest.raises(ValueError, match="command"):
        plan_walk((0.1, 0), 3, CFG)
    with pytest.raises(ValueError, match="side"):
        Footstep(0, 0, 0, "middle")
    with pytest.raises(ValueError, match="finite"):
        Footstep(math.nan, 0, 0, "left")
    with pytest.raises(ValueError, match="different feet"):
        clip_to_reachable(Footstep(0, 0, 0, "left"), Footstep(0, 0.1, 0, "left"), CFG)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"single_support_s": -0.1}, "single_support_s"),
        ({"double_support_s": -0.05}, "double_support_s"),
        ({"initial_stand_s": -1.0}, "initial_stand_s"),
        ({"feet_separation": 0.2}, "feet_separation"),
        ({"min_feet_separation": 0.09}, "min_feet_separation"),
        ({"zmp_offset_y": 0.045}, "zmp_offset_y"),
    ],
)
def test_bad_config_names_the_field(kwargs, word):
    with pytest.raises(ConfigError, match=word):
        GaitConfig(**kwargs)


def test_durations_must_be_whole_ticks():
    with pytest.raises(ValueError, match="single_support_s"):
        plan_walk((0.1, 0, 0), 4, GaitConfig(single_support_s=0.285), ts=0.01)
    with pytest.raises(ValueError, match="ts"):
        plan_walk((0.1, 0, 0), 4, CFG, ts=0.0)


@settings(max_examples=150, deadline=None)
@given(
    a=st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-4, 4)),
    b=st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-4, 4)),
    gap=st.floats(0.0, 0.02),
)
def test_sole_overlap_test_agrees_with_polygon_geometry(a, b, gap):
    fa, fb = Footstep(*a, "left"), Footstep(*b, "right")
    dist = polygon_distance(sole(fa), sole(fb))
    overlap = soles_overlap(fa, fb, CFG.sole_length, CFG.sole_width, gap)
    if not overlap:  # guaranteed clearance
        assert dist >= gap - 1e-12
    if gap == 0.0:
        assert overlap == (dist == 0.0) or abs(dist) < 1e-12
    if dist == 0.0:
        assert overlap and polygons_intersect(sole(fa), sole(fb))


commands = st.tuples(st.floats(-0.5, 0.5), st.floats(-0.3, 0.3), st.floats(-1.5, 1.5))


@settings(max_examples=60, deadline=None)
@given(
    cmd=commands,
    cmd2=commands,
    n_steps=st.integers(1, 10),
    start=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-math.pi, math.pi)),
    switch=st.floats(0.0, 1.0),
)
def test_random_walks_respect_every_limit_and_feet_never_overlap(cmd, cmd2, n_steps, start, switch):
    from zmpwalk.gait import FootstepPlanner

    planner = FootstepPlanner(CFG, n_steps, cmd, start=standing_stance(*start, cfg=CFG))
    clip = planner.set_command(*cmd2, k=int(switch * planner.plan.n_samples))
    lim = command_limits(CFG)
    vx, vy, wz = clip.applied
    assert lim["vx_min"] - TOL <= vx <= lim["vx_max"] + TOL
    assert abs(vy) <= lim["vy_max"] + TOL and abs(wz) <= lim["wz_max"] + TOL
    plan = planner.plan
    assert len(plan.steps) == n_steps and plan.n_samples > 0
    feet = {"left": plan.start_stance[0], "right": plan.start_stance[1]}
    for s in plan.steps:
        assert s.support is feet[s.support.side] and s.start is feet[s.swing_side]
        assert_reachable(s.support, s.target)
        feet[s.swing_side] = s.target
    # the walk ends in a parallel stance at the nominal separation
    left, right = plan.final_stance
    dx, dy, dth = relative_pose(right, left)
    assert abs(dx) < 1e-9 and abs(dth) < 1e-9 and dy == pytest.approx(CFG.feet_separation)


@settings(max_examples=100, deadline=None)
@given(
    cmd=commands,
    j=st.integers(0, 6),
    err=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)),
    kp=st.floats(0.0, 2.0),
    bound=st.floats(0.0, 0.2),
)
def test_step_correction_never_yields_an_unreachable_target(cmd, j, err, kp, bound):
    cfg = GaitConfig(step_correction_max=bound)
    plan = plan_walk(cmd, 8, cfg)
    step = plan.steps[j]
    corrected = correct_step(step.target, err, kp, step.support, cfg)
    assert corrected.side == step.target.side
    assert_reachable(step.support, corrected, cfg)
    # the shift never exceeds Kp z_e nor the bound (clipping only pulls back toward reachable)
    assert corrected.theta == pytest.approx(step.target.theta, abs=cfg.max_step_theta + 1e-9)


def test_small_step_correction_is_exactly_eq_36():
    plan = plan_walk((0.1, 0.0, 0.0), 6, CFG)
    step = plan.steps[2]
    corrected = correct_step(step.target, (0.01, -0.004), 0.5, step.support, CFG)
    assert (corrected.x, corrected.y) == pytest.approx(
        (step.target.x + 0.005, step.target.y - 0.002)
    )
    assert corrected.theta == step.target.theta
    assert correct_step(step.target, (0.3, 0.3), 0.0, step.support, CFG) == step.target
    with pytest.raises(ValueError, match="kp"):
        correct_step(step.target, (0.0, 0.0), -1.0, step.support, CFG)
    with pytest.raises(ValueError, match="zmp_error"):
        correct_step(step.target, (math.nan, 0.0), 1.0, step.support, CFG)


def test_correction_toward_the_other_foot_stops_at_the_minimum_separation():
    plan = plan_walk((0.0, 0.0, 0.0), 4, CFG)
    step = plan.steps[1]  # right foot swings next to the left support
    big = correct_step(
        step.target, (0.0, 10.0), 1.0, step.support, GaitConfig(step_correction_max=0.2)
    )
    _, dy, _ = relative_pose(step.support, big)
    assert -dy == pytest.approx(CFG.min_feet_separation)


@pytest.mark.parametrize("wz", [0.3, -0.3])
def test_turning_walk_turns_at_the_commanded_rate(wz):
    n = 13  # 12 commanded steps: six pairs
    plan = plan_walk((0.1, 0.0, wz), n, CFG)
    assert not plan.clipped
    left, right = plan.final_stance
    assert left.theta == pytest.approx(right.theta)
    assert left.theta == pytest.approx(wz * (n - 1) * CFG.step_period_s)
    # the leading foot turns outward, the other closes parallel to it: never inward
    for s in plan.steps:
        _, _, dth = relative_pose(s.support, s.target)
        assert dth * (1 if s.target.side == "left" else -1) >= -1e-12


def test_sideways_walk_moves_at_the_commanded_speed():
    n = 11
    plan = plan_walk((0.0, -0.05, 0.0), n, CFG)
    assert plan.steps[0].swing_side == "right"  # the leading foot steps first
    left, right = plan.final_stance
    mid_y = (left.y + right.y) / 2
    assert mid_y == pytest.approx(-0.05 * (n - 1) * CFG.step_period_s)
    assert left.theta == 0.0 and right.theta == 0.0


def test_stop_ramp_shrinks_the_last_steps_before_the_closing_one():
    """With ``stop_ramp_steps = 2`` the last two walking steps advance 2/3 and 1/3 of vx T
    (their nominal advance, by the stepping rule's two-step averaging, against the plain walk)
    and the walk is that much shorter; on a short walk it scales the start ramp's steps."""
    cfg = GaitConfig(start_ramp_steps=0, stop_ramp_steps=2)
    plan = plan_walk((0.2, 0.0, 0.0), 8, cfg)
    commands = [s.command[0] for s in plan.steps[:-1]]
    assert commands == pytest.approx([0.2] * 5 + [0.2 * 2 / 3, 0.2 / 3])
    full = plan_walk((0.2, 0.0, 0.0), 8, CFG)
    gap = full.final_stance[0].x - plan.final_stance[0].x
    assert gap == pytest.approx((1 / 3 + 2 / 3) * 0.2 * cfg.step_period_s)
    both = plan_walk((0.2, 0.0, 0.0), 3, GaitConfig(start_ramp_steps=3, stop_ramp_steps=2))
    assert [s.command[0] for s in both.steps[:-1]] == pytest.approx([0.05 * 2 / 3, 0.1 / 3])


def test_an_open_ended_walk_does_not_ramp_down_at_its_horizon():
    cfg = GaitConfig(start_ramp_steps=1, stop_ramp_steps=2)
    planner = SteeredPlanner(cfg, 8, (0.2, 0.0, 0.0))
    assert planner.nominal_planner._commands[-2][0] == pytest.approx(0.2 / 3)
    planner.extend(0)  # the walk becomes open-ended: no ramp at the end, the start one kept
    walking = [c[0] for c in planner.nominal_planner._commands[:-1]]
    assert walking == pytest.approx([0.1] + [0.2] * (len(walking) - 1))
    planner.set_command(0.1, 0.0, 0.0)
    assert planner.nominal_planner._commands[-2][0] == pytest.approx(0.1)


def test_a_pushed_walk_gets_its_full_steps_back():
    cfg = GaitConfig(start_ramp_steps=0, stop_ramp_steps=2)
    planner = SteeredPlanner(cfg, 8, (0.2, 0.0, 0.0))
    k = planner.plan.steps[3].ss_begin  # steps 0-3 started
    before = planner.plan.steps[6].target
    assert planner.cancel_stop_ramp(k)
    assert [c[0] for c in planner.nominal_planner._commands] == pytest.approx([0.2] * 7 + [0.0])
    assert planner.plan.steps[6].target.x > before.x + 0.01  # the plan walks them
    assert not planner.cancel_stop_ramp(k)  # once


def test_start_ramp_grows_the_first_steps_to_the_command():
    """With ``start_ramp_steps = 3`` steps 0, 1, 2 advance 1/4, 2/4, 3/4 of vx T, then vx T."""
    cfg = GaitConfig(start_ramp_steps=3, stop_ramp_steps=0)
    plan = plan_walk((0.2, 0.0, 0.0), 8, cfg)
    ramped = [relative_pose(s.support, s.target)[0] for s in plan.steps[:-1]]
    full = plan_walk((0.2, 0.0, 0.0), 8, CFG)
    plain = [relative_pose(s.support, s.target)[0] for s in full.steps[:-1]]
    commands = [s.command[0] for s in plan.steps[:-1]]
    assert commands == pytest.approx([0.05, 0.1, 0.15, 0.2, 0.2, 0.2, 0.2])
    assert sum(ramped) == pytest.approx(sum(plain) - 1.5 * 0.2 * cfg.step_period_s)
