"""Walk plans: ZMP reference, support rectangles, windows, contact states, replanning."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay
from test_gait_geometry import inside_convex, rectangle

from zmpwalk.gait import (
    FootstepPlanner,
    GaitConfig,
    Phase,
    plan_walk,
    standing_stance,
)
from zmpwalk.gait.plan import WalkPlan, build_steps

# the stepping rule itself (the start and stop ramps: test_start_ramp_*, test_stop_ramp_*)
CFG = GaitConfig(start_ramp_steps=0, stop_ramp_steps=0)


def zmp_inside_feet(plan, zmp: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Per tick: is the point inside the convex hull of the soles on the ground at that tick?

    Independent of the planner's geometry: corners from test_gait_geometry, hull by a Delaunay
    triangulation; boundary points count if they are inside after a tol nudge to the centre.
    """
    feet = [plan.feet_on_ground(k) for k in range(plan.n_samples)]
    out = np.zeros(plan.n_samples, dtype=bool)
    k0 = 0
    for k in range(1, plan.n_samples + 1):
        if k < plan.n_samples and feet[k] == feet[k0]:
            continue
        corners = np.vstack(
            [
                rectangle(f.x, f.y, f.theta, plan.cfg.sole_length, plan.cfg.sole_width)
                for f in feet[k0]
            ]
        )
        tri, centre = Delaunay(corners), corners.mean(axis=0)
        pts = zmp[k0:k]
        away = centre - pts
        norm = np.maximum(np.linalg.norm(away, axis=1, keepdims=True), 1e-15)
        out[k0:k] = (tri.find_simplex(pts) >= 0) | (tri.find_simplex(pts + tol * away / norm) >= 0)
        k0 = k
    return out


def in_rectangle(px, py, cx, cy, theta, length, width, tol=1e-9) -> np.ndarray:
    ex, ey = px - cx, py - cy
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    lx, ly = cos_t * ex + sin_t * ey, -sin_t * ex + cos_t * ey
    return (np.abs(lx) <= length / 2 + tol) & (np.abs(ly) <= width / 2 + tol)


commands = st.tuples(st.floats(-0.3, 0.3), st.floats(-0.12, 0.12), st.floats(-0.8, 0.8))


@settings(max_examples=40, deadline=None)
@given(
    cmd=commands,
    n_steps=st.integers(1, 8),
    off=st.tuples(st.floats(-0.03, 0.03), st.floats(-0.02, 0.02)),
    smooth=st.booleans(),
    start=st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-4, 4)),
)
def test_reference_zmp_is_continuous_and_inside_the_support(cmd, n_steps, off, smooth, start):
    cfg = GaitConfig(zmp_offset_x=off[0], zmp_offset_y=off[1],
                     zmp_transition="smooth" if smooth else "linear")  # fmt: skip
    plan = plan_walk(cmd, n_steps, cfg, start=standing_stance(*start, cfg=cfg))
    ref = plan.reference
    n = plan.n_samples
    assert len(ref) == n == plan.times.size and np.all(np.isfinite(ref.zmp_x))
    # continuity: no jump larger than one blend increment of the longest transfer
    zmp = np.column_stack([ref.zmp_x, ref.zmp_y])
    jumps = np.linalg.norm(np.diff(zmp, axis=0), axis=1)
    points = [np.add(plan.start_stance[0].position, plan.start_stance[1].position) / 2]
    points += [s.support.position for s in plan.steps]
    longest = max(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:], strict=True))
    longest = max(longest, plan.cfg.feet_separation / 2) + 2 * np.hypot(*off)
    fewest = min(plan.timing.double, plan.timing.initial_shift, plan.timing.final_shift)
    assert jumps.max() <= longest * (1.5 if smooth else 1.0) / fewest + 1e-12
    assert np.abs(np.diff(ref.theta)).max() <= cfg.max_step_theta / fewest * 1.5 + 1e-12
    inside = zmp_inside_feet(plan, zmp)
    assert inside.all(), f"ZMP outside the feet at ticks {np.flatnonzero(~inside)[:5]}"
    assert in_rectangle(ref.zmp_x, ref.zmp_y, ref.center_x, ref.center_y, ref.theta,
                        cfg.sole_length, cfg.sole_width).all()  # fmt: skip
    assert np.allclose(ref.cos_theta, np.cos(ref.theta))
    # the reference starts and ends between the feet, in double support
    assert ref.phase[0] == Phase.DOUBLE and ref.phase[-1] == Phase.DOUBLE
    for stance, k in ((plan.start_stance, 0), (plan.final_stance, n - 1)):
        left, right = stance
        mid = (np.add(left.position, right.position)) / 2
        assert np.allclose((ref.center_x[k], ref.center_y[k]), mid)


def test_single_support_rectangle_is_the_support_sole_and_double_support_moves():
    plan = plan_walk((0.15, 0.03, 0.3), 9, CFG)
    ref = plan.reference
    for s in plan.steps:
        ks = np.arange(s.ss_begin, s.ss_end)
        code = Phase.LEFT_SUPPORT if s.support.side == "left" else Phase.RIGHT_SUPPORT
        assert np.all(ref.phase[ks] == code)
        assert np.allclose(ref.center_x[ks], s.support.x) and np.allclose(
            ref.center_y[ks], s.support.y
        )
        assert np.allclose(ref.theta[ks], s.support.theta)
        # the reference ZMP: the sole centre moved zmp_offset_x forward and zmp_offset_y inward
        # (towards the other foot) in the support sole's own frame
        inward = -1.0 if s.support.side == "left" else 1.0
        c, sn = np.cos(s.support.theta), np.sin(s.support.theta)
        dx, dy = CFG.zmp_offset_x, inward * CFG.zmp_offset_y
        assert np.allclose(ref.zmp_x[ks], s.support.x + c * dx - sn * dy)
        assert np.allclose(ref.zmp_y[ks], s.support.y + sn * dx + c * dy)
    for a, b in zip(plan.steps[:-1], plan.steps[1:], strict=True):
        ks = np.arange(a.ss_end, b.ss_begin)
        assert np.all(ref.phase[ks] == Phase.DOUBLE)
        w = (ks - a.ss_end + 1) / len(ks)  # linear transfer from the old to the new support
        assert np.allclose(ref.theta[ks], a.support.theta + w * (b.support.theta - a.support.theta))
        assert np.allclose(ref.center_x[ks], a.support.x + w * (b.support.x - a.support.x))


def test_turning_walk_support_orientation_follows_the_feet():
    plan = plan_walk((0.1, 0.0, 0.3), 13, CFG)
    ref = plan.reference
    assert ref.theta[-1] == pytest.approx(0.3 * 12 * CFG.step_period_s)
    assert np.all(np.diff(ref.theta) >= -1e-12)  # a left turn never turns back
    for k in range(0, plan.n_samples, 7):
        fs = plan.foot_state(k)
        if fs.support is not None:
            assert ref.theta[k] == pytest.approx(fs.support.theta)
        else:  # between the two feet's yaws
            lo, hi = sorted((fs.left.theta, fs.right.theta))
            assert lo - 1e-12 <= ref.theta[k] <= hi + 1e-12


def test_sideways_walk_rectangles_follow_the_feet():
    plan = plan_walk((0.0, 0.06, 0.0), 11, CFG)
    ref = plan.reference
    assert np.allclose(ref.theta, 0.0)
    for k in range(0, plan.n_samples, 5):
        fs = plan.foot_state(k)
        if fs.support is not None:
            assert (ref.center_x[k], ref.center_y[k]) == pytest.approx((fs.support.x, fs.support.y))
        else:
            lo, hi = sorted((fs.left.y, fs.right.y))
            assert lo - 1e-12 <= ref.center_y[k] <= hi + 1e-12
    assert ref.center_y[-1] == pytest.approx(0.06 * 10 * CFG.step_period_s)


def test_windows_slice_the_plan_and_extend_with_the_final_stance():
    plan = plan_walk((0.2, 0.0, 0.0), 6, CFG)
    n = plan.n_samples
    w = plan.window(40, 101)
    assert w.k0 == 40 and len(w) == 101
    assert np.array_equal(w.zmp_y, plan.zmp_y[40:141]) and np.array_equal(
        w.phase, plan.phase[40:141]
    )
    with pytest.raises(ValueError):
        w.zmp_x[0] = 1.0  # read-only views of the plan
    tail = plan.window(n - 10, 101)
    assert len(tail) == 101
    assert np.all(tail.zmp_x[10:] == plan.zmp_x[-1]) and np.all(tail.phase[10:] == Phase.DOUBLE)
    with pytest.raises(ValueError, match="longer than the plan"):
        plan.window(n - 10, 101, extend=False)
    with pytest.raises(ValueError, match="outside the plan"):
        plan.window(n, 10)
    with pytest.raises(ValueError, match="outside the plan"):
        plan.window(-1, 10)
    with pytest.raises(ValueError, match="length"):
        plan.window(0, 0)


def test_foot_states_describe_the_swings():
    plan = plan_walk((0.2, 0.0, 0.1), 5, CFG)
    fs = plan.foot_state(0)
    assert fs.both_on_ground and fs.swing_side is None and fs.step_index == 0
    assert (fs.left, fs.right) == plan.start_stance
    for s in plan.steps:
        begin = plan.foot_state(s.ss_begin)
        assert begin.swing_side == s.swing_side and begin.swing_phase == 0.0
        assert begin.swing_target == s.target and begin.support == s.support
        last = plan.foot_state(s.ss_end - 1)
        assert last.swing_phase == pytest.approx(1 - 1 / CFG.single_support_s * plan.ts)
        landed = plan.foot_state(s.ss_end)
        assert landed.both_on_ground
        assert {landed.left.side: landed.left, landed.right.side: landed.right}[
            s.swing_side
        ] == s.target
        poses = plan.foot_poses(s.ss_begin + plan.timing.single // 2)
        p, r = poses[s.swing_side]
        assert p[2] > 0.9 * CFG.swing_height  # lifted around mid-swing
        assert np.allclose(r.T @ r, np.eye(3))
        ps, _ = poses[s.support.side]
        assert np.allclose(ps, (s.support.x, s.support.y, 0.0))
    # swings alternate and each starts where that foot last landed
    sides = [s.swing_side for s in plan.steps]
    assert all(a != b for a, b in zip(sides[:-1], sides[1:], strict=True))
    end = plan.foot_state(plan.n_samples - 1)
    assert end.step_index is None and (end.left, end.right) == plan.final_stance
    with pytest.raises(ValueError, match="outside the plan"):
        plan.foot_state(plan.n_samples)


def test_initial_double_support_shifts_the_zmp_onto_the_first_support():
    plan = plan_walk((0.1, 0.0, 0.0), 4, CFG)
    tm = plan.timing
    first = plan.steps[0].support
    assert plan.zmp_y[0] == 0.0 and plan.zmp_y[tm.initial_stand - 1] == 0.0
    inward = -np.sign(first.y) * CFG.zmp_offset_y  # the reference sits inward of the sole
    assert plan.zmp_y[tm.initial_stand + tm.initial_shift - 1] == pytest.approx(first.y + inward)
    shift = plan.zmp_y[tm.initial_stand : tm.initial_stand + tm.initial_shift]
    assert np.all(np.diff(shift) * np.sign(first.y) > 0)  # monotone transfer


def test_command_change_replans_only_steps_not_started():
    planner = FootstepPlanner(CFG, 12, (0.2, 0.0, 0.0))
    before = planner.plan
    k = before.steps[4].ss_begin + 5  # step 4 is swinging
    clip = planner.set_command(0.05, 0.0, 0.4, k=k)
    after = planner.plan
    assert not clip.clipped and after.command_clips[-1] is clip
    assert after.steps[:5] == before.steps[:5]
    assert (
        after.steps[5].command == clip.applied and after.steps[5].target != before.steps[5].target
    )
    keep = after.steps[5].ss_end  # step 5's support is step 4's landing: unchanged until then
    for name in ("zmp_x", "zmp_y", "theta", "center_x", "center_y", "phase"):
        assert np.array_equal(getattr(after, name)[:keep], getattr(before, name)[:keep])
    assert after.steps[-1].command == (0.0, 0.0, 0.0)  # still closes to a stance
    assert after.final_stance[0].theta > 0.3
    with pytest.raises(ValueError, match="finite"):
        planner.set_command(math.nan, 0.0, 0.0, k=k)
    assert planner.plan is after  # a rejected command changes nothing


def test_step_correction_in_the_planner_shifts_like_a_full_replan():
    shifted = FootstepPlanner(CFG, 10, (0.15, 0.02, 0.2))
    k = shifted.plan.steps[3].ss_begin + 10
    nominal = shifted.plan.steps[3].target
    t1 = shifted.correct_step(k, (0.02, -0.01), 0.8)
    t2 = shifted.correct_step(k + 1, (0.02, -0.01), 0.8)  # not cumulative
    assert t1 == t2
    assert (t1.x - nominal.x, t1.y - nominal.y) == pytest.approx((0.016, -0.008))
    assert shifted.correct_step(shifted.plan.steps[3].ss_end, (0.02, 0.0), 0.8) is None  # DS
    # the same correction through a full replan from scratch
    fresh = FootstepPlanner(CFG, 10, (0.15, 0.02, 0.2)).plan
    commands = [s.command for s in fresh.steps]
    steps = build_steps(CFG, fresh.timing, fresh.start_stance, commands, {3: (0.02, -0.01, 0.8)})
    a, b = shifted.plan, WalkPlan(CFG, fresh.timing, fresh.start_stance, steps, fresh.command_clips)
    for name in ("zmp_x", "zmp_y", "theta", "center_x", "center_y", "phase"):
        assert np.allclose(getattr(a, name), getattr(b, name), atol=1e-12), name
    for sa, sb in zip(a.steps, b.steps, strict=True):
        for f in ("support", "start", "target"):
            fa, fb = getattr(sa, f), getattr(sb, f)
            assert (fa.x, fa.y, fa.theta) == pytest.approx((fb.x, fb.y, fb.theta), abs=1e-12)
    # a later command change keeps the correction of the step in swing
    shifted.set_command(0.1, 0.0, 0.0, k=k + 2)
    assert shifted.plan.steps[3].target == t1


def test_yaw_stays_continuous_across_the_angle_wrap():
    from zmpwalk.gait import Footstep

    start = (Footstep(0.0, 0.056, 3.1, "left"), Footstep(0.0, -0.056, -3.1, "right"))
    plan = plan_walk((0.1, 0.0, 0.3), 8, CFG, start=start)  # right foot supports first
    assert np.abs(np.diff(plan.theta)).max() < 0.05
    assert np.abs(np.diff(plan.cos_theta)).max() < 0.05


def test_plan_is_never_empty_or_non_finite_for_extreme_commands():
    for cmd in [(1e6, -1e6, 1e6), (-1e6, 1e6, -1e6), (0.0, 0.0, 0.0)]:
        plan = plan_walk(cmd, 3, CFG)
        assert plan.n_samples > 0 and len(plan.steps) == 3
        for name in ("zmp_x", "zmp_y", "theta", "center_x", "center_y"):
            assert np.all(np.isfinite(getattr(plan, name)))


def test_support_polygon_helper_matches_independent_hull():
    plan = plan_walk((0.1, 0.02, 0.2), 5, CFG)
    for k in (0, plan.steps[1].ss_begin, plan.steps[1].ss_end + 2):
        poly = plan.support_polygon(k)
        for f in plan.feet_on_ground(k):
            for corner in rectangle(f.x, f.y, f.theta, CFG.sole_length, CFG.sole_width):
                assert inside_convex(corner, poly, tol=1e-9)


def test_sole_matrices_equal_foot_poses():
    from zmpwalk.gait.plan import plan_walk

    plan = plan_walk((0.1, 0.02, 0.2), 6)
    for k in range(0, plan.n_samples, 7):
        poses = plan.foot_poses(k)
        mats = plan.foot_state(k).sole_matrices()
        for side in ("left", "right"):
            np.testing.assert_allclose(mats[side][:3, 3], poses[side][0], atol=1e-15)
            np.testing.assert_allclose(mats[side][:3, :3], poses[side][1], atol=1e-15)
