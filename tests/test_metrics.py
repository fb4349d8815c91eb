"""Walk metrics on synthetic data with known answers (zmpwalk.engine.metrics)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from zmpwalk import geometry
from zmpwalk.engine import metrics as m


def rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def truth(zmp, left=None, right=None):
    """A fake GroundTruth: feet as (x, y, yaw, normal force) or None (unloaded, far away)."""

    def foot(spec):
        if spec is None:
            return np.array([9.0, 9.0, 0.0]), np.eye(3), np.zeros(3)
        x, y, yaw, fz = spec
        return np.array([x, y, 0.0]), rot_z(yaw), np.array([0.0, 0.0, fz])

    pl, rl, fl = foot(left)
    pr, rr, fr = foot(right)
    return SimpleNamespace(
        zmp=np.array([zmp[0], zmp[1], 0.0]), foot_pos_left=pl, foot_rot_left=rl, force_left=fl,
        foot_pos_right=pr, foot_rot_right=rr, force_right=fr,
    )  # fmt: skip


# ------------------------------------------------------------------------ support polygon
def test_sole_corners_of_a_rotated_foot():
    yaw = 0.7
    c = geometry.sole_corners(np.array([0.1, -0.2, 0.0]), rot_z(yaw), 0.157, 0.088)
    # back in the foot frame the corners are the +-half sizes
    local = (c - [0.1, -0.2]) @ rot_z(yaw)[:2, :2]
    assert sorted(map(tuple, np.round(np.abs(local), 12))) == [(0.0785, 0.044)] * 4
    assert np.allclose(c.mean(axis=0), [0.1, -0.2])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(-50, 50), st.integers(-50, 50)), min_size=3, max_size=30))
def test_convex_hull_matches_scipy(points):
    pts = np.array(points, dtype=float) / 64.0  # exact in binary: no rounding in the tests
    try:
        ref = ConvexHull(pts)
    except Exception:  # degenerate (collinear) sets: scipy refuses them
        return
    hull = geometry.convex_hull(pts)
    x, y = hull[:, 0], hull[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)  # > 0: counter-clockwise
    assert area == pytest.approx(ref.volume, rel=1e-9, abs=1e-12)
    assert {tuple(p) for p in hull} == {tuple(p) for p in pts[ref.vertices]}


def brute_distance(point, polygon, n=4000):
    """Distance to a dense sampling of the polygon's boundary (0 if inside by a winding test)."""
    poly = np.asarray(polygon)
    nxt = np.roll(poly, -1, axis=0)
    s = np.linspace(0, 1, n)[:, None, None]
    boundary = (poly + s * (nxt - poly)).reshape(-1, 2)
    d = np.min(np.linalg.norm(boundary - point, axis=1))
    from matplotlib.path import Path

    return 0.0 if Path(poly).contains_point(point) else d


@pytest.mark.parametrize("yaw", [0.0, 0.5, -1.2])
@pytest.mark.parametrize(
    "point", [(0.0, 0.0), (0.2, 0.0), (0.0, -0.1), (0.12, 0.09), (-0.3, 0.3), (0.07, 0.04)]
)
def test_distance_outside_a_rotated_rectangle(yaw, point):
    corners = geometry.sole_corners(np.zeros(3), rot_z(yaw), m.SOLE_LENGTH, m.SOLE_WIDTH)
    rect = geometry.convex_hull(corners)
    d = m.distance_outside(np.array(point), rect)
    assert d == pytest.approx(brute_distance(np.array(point), rect), abs=2e-5)


def test_distance_outside_known_values():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert m.distance_outside([0.5, 0.5], sq) == 0.0
    assert m.distance_outside([1.0, 0.5], sq) == 0.0  # on the edge
    assert m.distance_outside([1.5, 0.5], sq) == pytest.approx(0.5)
    assert m.distance_outside([2.0, 2.0], sq) == pytest.approx(math.sqrt(2.0))  # to the corner


def test_support_check_single_support_rotated_foot():
    check = m.SupportCheck()
    yaw = math.pi / 2  # the foot's long side along y
    inside = truth((0.0, 0.07), left=(0.0, 0.0, yaw, 50.0))  # 7 cm along the rotated length
    assert check.check(inside) == (0.0, 0.0)
    outside, d = check.check(truth((0.05, 0.0), left=(0.0, 0.0, yaw, 50.0)))
    assert outside == 1.0 and d == pytest.approx(0.05 - 0.044)
    # the same point would be inside the unrotated foot
    assert check.check(truth((0.05, 0.0), left=(0.0, 0.0, 0.0, 50.0)))[0] == 0.0


def test_support_check_double_support_uses_the_hull_of_both_soles():
    check = m.SupportCheck()
    feet = {"left": (0.0, 0.056, 0.0, 25.0), "right": (0.1, -0.056, 0.0, 25.0)}
    # between the feet, outside both rectangles but inside their hull
    between = truth((0.05, 0.0), **feet)
    assert check.check(between)[0] == 0.0
    # the same point in single support on the left foot is outside
    assert check.check(truth((0.05, 0.0), left=feet["left"]))[0] == 1.0
    # a foot below the contact threshold does not count
    light = dict(feet, right=(0.1, -0.056, 0.0, m.CONTACT_FORCE_N - 1.0))
    assert check.check(truth((0.05, 0.0), **light))[0] == 1.0
    # outside the hull: beyond the front of both feet
    assert check.check(truth((0.2, 0.0), **feet))[0] == 1.0


def test_support_check_margin_and_no_contact():
    check = m.SupportCheck()
    edge = 0.157 / 2
    assert check.check(truth((edge + 0.0005, 0.0), left=(0, 0, 0, 50.0)))[0] == 0.0  # < 1 mm
    assert check.check(truth((edge + 0.0015, 0.0), left=(0, 0, 0, 50.0)))[0] == 1.0
    out, d = check.check(truth((0.0, 0.0)))  # no foot loaded
    assert math.isnan(out) and math.isnan(d)
    out, d = check.check(truth((math.nan, math.nan), left=(0, 0, 0, 50.0)))  # airborne ZMP
    assert math.isnan(out) and math.isnan(d)
    with pytest.raises(ValueError, match="sole_length"):
        m.SupportCheck(sole_length=-1.0)


# ------------------------------------------------------------------------ summary statistics
def test_zmp_tracking_rmse_and_max_skip_nan_rows():
    ref = np.zeros((4, 2))
    true = np.array([[0.03, 0.0], [-0.03, 0.04], [math.nan, math.nan], [0.0, 0.0]])
    r = m.zmp_tracking(ref, true)
    assert r["n"] == 3
    assert r["rmse"][0] == pytest.approx(math.sqrt((0.03**2 * 2) / 3))
    assert r["rmse"][1] == pytest.approx(math.sqrt(0.04**2 / 3))
    assert r["max"] == pytest.approx(0.05)  # the 3-4-5 row
    assert m.zmp_tracking(ref[:1], true[2:3]) == {"rmse": None, "max": None, "n": 0}


def test_reference_at_interpolates_inside_and_is_nan_outside():
    t = np.array([0.0, 0.01, 0.02])
    ref = np.array([[0.0, 1.0], [0.1, 2.0], [0.3, 3.0]])
    got = m.reference_at(t, ref, np.array([0.01, 0.015, 0.03]))
    assert np.allclose(got[:2], [[0.1, 2.0], [0.2, 2.5]])
    assert np.all(np.isnan(got[2]))


def test_steps_completed_counts_landings_up_to_the_end():
    landings = [1.2, 1.56, 1.92]
    assert m.steps_completed(landings, 1.1) == 0
    assert m.steps_completed(landings, 1.2) == 1  # landing at the end counts
    assert m.steps_completed(landings, 1.9) == 2
    assert m.steps_completed(landings, 5.0) == 3


def test_tail_mean_window():
    t = np.arange(0, 10.0, 0.01)
    v = np.column_stack([t, -t])
    # last 2 s of a 10 s run: mean of t over [7.99, 9.99]
    assert m.tail_mean(t, v)[0] == pytest.approx(np.mean(t[t >= 7.99 - 1e-9]))
    short = t[:301]  # 3 s: the last third = 1 s
    assert m.tail_mean(short, v[:301])[1] == pytest.approx(-np.mean(short[short >= 2.0 - 1e-9]))
    assert m.tail_mean([], np.zeros((0, 2))) is None


def synthetic_walk(fall_at=None):
    """Stand 1 s, walk at 0.1 m/s in x for 2.8 s (8 steps), drift at 0.02 m/s. ts = 0.01."""
    ts = 0.01
    n = 488
    t = np.arange(n) * ts
    t_truth = t + ts
    ss_begin = [100 + 36 * j for j in range(8)]
    ss_end = [b + 28 for b in ss_begin]
    walk_start, walk_end = ss_begin[0] * ts, ss_end[-1] * ts

    def x_of(time):
        x = 0.1 * np.clip(time - walk_start, 0.0, walk_end - walk_start)
        return x + 0.02 * np.clip(time - walk_end, 0.0, None)  # settling drift

    com_x = x_of(t_truth)
    log = {
        "t": t, "t_truth": t_truth, "com_true_x": com_x, "com_true_y": np.full(n, 0.5),
        "zmp_ref_x": x_of(t), "zmp_ref_y": np.zeros(n),
        "zmp_true_x": com_x + 0.01, "zmp_true_y": np.zeros(n),
        "jerk_x": np.sin(t), "jerk_y": np.full(n, -3.0),
        "bias_est_x": np.full(n, 0.002),
        "bias_est_y": np.where(t_truth > n * ts - 2.5, -0.004, 9.0),
        "controller_us": np.full(n, 50.0), "tick_us": np.full(n, 800.0),
        "zmp_outside": np.where(np.arange(n) % 4 == 0, 1.0, 0.0), "ik_clipped": np.zeros(n),
    }  # fmt: skip
    log["zmp_outside"][:8] = np.nan  # not in contact
    if fall_at is not None:
        # after the fall the truth goes wild: must not enter the tracking statistics
        wild = t_truth >= fall_at - 1e-9
        for key in ("zmp_true_x", "jerk_x", "bias_est_x"):
            log[key] = np.where(wild, 99.0, log[key])
    return log, ss_begin, ss_end, ts


def test_summarize_walk_on_a_synthetic_walk():
    log, ss_begin, ss_end, ts = synthetic_walk()
    r = m.summarize_walk(
        log, ss_begin=ss_begin, ss_end=ss_end, ts=ts, fall_time=None, wall_time_s=1.22
    )
    assert r["fell"] is False and r["fall_time_s"] is None
    assert r["steps_completed"] == 8
    assert r["mean_speed_mps"] == pytest.approx(0.1)  # the walking part only
    walked = 0.1 * (ss_end[-1] - ss_begin[0]) * ts
    assert r["distance_m"] == pytest.approx(walked + 0.02 * (4.88 - ss_end[-1] * ts))
    assert r["forward_distance_m"] == pytest.approx(r["distance_m"])
    # the true ZMP (at t_truth) against the reference of the same instant: exactly 1 cm
    assert r["zmp_rmse_m"] == {"x": pytest.approx(0.01, abs=1e-12), "y": 0.0}
    assert r["zmp_max_error_m"] == pytest.approx(0.01, abs=1e-12)
    assert r["zmp_contact_ticks"] == 487  # the last row has no reference at its t_truth
    n_contact = 488 - 8
    assert r["zmp_outside_support_fraction"] == pytest.approx(
        np.count_nonzero(np.arange(8, 488) % 4 == 0) / n_contact
    )
    assert r["max_abs_jerk"] == {"x": pytest.approx(1.0, abs=1e-3), "y": 3.0}
    assert r["bias_estimate_m"] == {"x": pytest.approx(0.002), "y": pytest.approx(-0.004)}
    assert r["controller_step_us"] == {"median": 50.0, "p99": 50.0}
    assert r["realtime_factor"] == pytest.approx(4.88 / 1.22)
    assert r["ticks"] == 488 and r["duration_s"] == pytest.approx(4.88)


def test_the_stop_error_counts_the_rows_from_the_closing_landing_on():
    log, ss_begin, ss_end, ts = synthetic_walk()
    land = ss_end[-1]  # row i holds the truth at (i + 1) ts
    y = np.zeros(len(log["t"]))
    y[land - 5], y[land + 3] = 0.05, 0.03  # before the landing, after it
    log["zmp_true_y"] = y
    r = m.summarize_walk(
        log, ss_begin=ss_begin, ss_end=ss_end, ts=ts, fall_time=None, wall_time_s=1.0
    )
    assert r["zmp_max_error_m"] == pytest.approx(math.hypot(0.01, 0.05), abs=1e-12)
    assert r["zmp_max_error_stop_m"] == pytest.approx(math.hypot(0.01, 0.03), abs=1e-12)
    # no per-physics-step truth in this log: the time-integrated metrics say so
    assert r["zmp_rmse_continuous_m"] == {"x": None, "y": None}


def test_summarize_walk_after_a_fall():
    log, ss_begin, ss_end, ts = synthetic_walk(fall_at=2.0)
    # heading 90 degrees: the walk along x is sideways
    r = m.summarize_walk(
        log,
        ss_begin=ss_begin,
        ss_end=ss_end,
        ts=ts,
        fall_time=2.0,
        wall_time_s=1.0,
        heading=math.pi / 2,
    )
    assert r["fell"] is True and r["fall_time_s"] == 2.0
    landed = [e * ts for e in ss_end if e * ts <= 2.0]
    assert r["steps_completed"] == len(landed) == 3
    assert r["mean_speed_mps"] == pytest.approx(0.1)
    assert r["forward_distance_m"] == pytest.approx(0.0, abs=1e-12)
    # statistics over the upright rows only: the wild values after the fall are excluded
    assert r["zmp_rmse_m"]["x"] == pytest.approx(0.01)
    assert r["max_abs_jerk"]["x"] <= 1.0
    assert r["bias_estimate_m"]["x"] == pytest.approx(0.002)


def test_summarize_walk_of_an_empty_log():
    log, ss_begin, ss_end, ts = synthetic_walk()
    empty = {k: v[:0] for k, v in log.items()}
    r = m.summarize_walk(
        empty, ss_begin=ss_begin, ss_end=ss_end, ts=ts, fall_time=None, wall_time_s=0.1
    )
    assert r["ticks"] == 0 and r["steps_completed"] == 0
    assert r["distance_m"] is None and r["mean_speed_mps"] is None
    assert r["zmp_rmse_m"] == {"x": None, "y": None} and r["realtime_factor"] is None


def test_tick_statistics_and_deadline_misses_against_the_control_period():
    log, ss_begin, ss_end, ts = synthetic_walk()
    n = len(log["t"])
    tick = np.full(n, 400.0)
    tick[[10, 200, 300]] = (9_999.0, 10_001.0, 25_000.0)  # one under the 10 ms period, two over
    log["tick_us"] = tick
    r = m.summarize_walk(
        log, ss_begin=ss_begin, ss_end=ss_end, ts=ts, fall_time=None, wall_time_s=1.0
    )
    assert set(r["engine_tick_us"]) == {"median", "p99", "p999", "max"}
    assert r["engine_tick_us"]["median"] == 400.0 and r["engine_tick_us"]["max"] == 25_000.0
    assert r["engine_tick_us"]["p999"] == pytest.approx(np.percentile(tick, 99.9))
    assert r["deadline_misses"] == 2
    assert m.tick_statistics([]) == {"median": None, "p99": None, "p999": None, "max": None}
