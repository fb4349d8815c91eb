"""Outcome metrics of a walk, from its time-series log (pure functions, no simulation).

Timing convention of the walk log (:mod:`zmpwalk.engine.run`): row ``k`` holds the engine's
control tick ``k`` (``t = k ts``: the sensors it read, the reference ``zmp_ref`` it tracked, the
jerk it commanded) and the ground truth right AFTER that tick's physics step, at
``t_truth = (k + 1) ts`` (true ZMP, CoM, feet).

Definitions (what ``metrics.json`` reports; "upright rows" are the rows whose ``t_truth`` is
before the fall time, all rows if the robot did not fall):

- ``steps_completed``: steps whose single support ended (planned landing tick ``ss_end``, at
  ``ss_end ts``) at or before the end of the run: the fall time if it fell, else the last
  ``t_truth``.
- ``distance_m``: planar displacement of the true CoM from the first to the last logged row
  (falling included); ``forward_distance_m``: its component along the initial heading (the mean
  yaw of the true feet at the first row).
- ``mean_speed_mps``: planar displacement of the true CoM between the start of the first single
  support (``ss_begin[0] ts``) and the end of the last completed single support
  (``ss_end[j] ts``), divided by that time: the walking part, without the standing phases;
  ``None`` if no step completed.
- ``zmp_rmse_m`` {x, y}: root mean square of (true ZMP - reference ZMP) per axis over the upright
  rows in contact (rows with a NaN true ZMP, i.e. airborne, skipped), the reference taken at the
  true ZMP's time ``t_truth`` (the next row's reference; the last row has none and is skipped)
  and carried with the feet's drift (``zmp_ref_feet``: the reference plus the mean offset of the
  true feet in contact from their planned poses, as legged odometry sees it; the open-loop plan
  itself does not move when a foot slips); ``zmp_max_error_m``: the largest planar norm of that
  error over the same rows, ``zmp_max_error_stop_m`` over those from the closing step's
  landing on (the stop). ``zmp_rmse_world_m``: the same against the plan's reference in the
  world frame, drift included.
- ``zmp_rmse_continuous_m`` {x, y}: the same error integrated over time instead of sampled
  once per control period (:func:`period_tracking`): the log's ``zmp_true`` is the ZMP at the
  end of each period, one fixed phase of it, while within a period the ZMP ramps and rings
  after each joint-target step (by +-4 mm on the default robot, +-15 mm in x with
  ``robot.servo_kp = 200``: docs/design/walking.md "Sampled and continuous ZMP"). Per period: the
  backend's ZMP at every physics step (``GroundTruth.zmp_period``, logged as
  ``zmp_period_mean/std/ramp``), trapezoid-integrated, against the reference interpolated
  linearly across the period. ``zmp_rmse_period_mean_m``: the RMSE of the period's mean ZMP
  (what one period's targets placed, the ripple averaged out); ``zmp_within_period_rms_m``: RMS
  of the ZMP's standard deviation within a period. ``None`` when the backend has no per-step
  truth.
- ``zmp_outside_support_fraction``: fraction of the upright in-contact rows whose TRUE ZMP lies
  more than :data:`OUTSIDE_MARGIN_M` (1 mm) outside the TRUE support polygon: the convex hull of
  the soles in contact (sole rectangles ``sole_length x sole_width``, 0.157 x 0.088 m, centred on
  the true foot frames, projected on the ground plane); a foot is in contact when its true
  ground force has ``z > CONTACT_FORCE_N`` (5 N); a row is in contact when some foot is.
- ``max_abs_jerk`` {x, y}: largest |commanded jerk| per axis over the upright rows [m/s^3].
- ``bias_estimate_m`` {x, y}: mean of the observer's bias estimate (eq. 39) over the last
  ``min(2 s, a third of the upright part)`` of the upright rows; ``bias_injected_m`` {x, y}: the
  mean, over the same rows, of the bias the sensor model put on the FSR ZMP (``bias_true_x/y``,
  load-weighted foot biases), and ``bias_error_m`` the larger per-axis difference of the two
  (present when the log has ``bias_true_x/y``). The estimate also absorbs whatever the
  cart-table model gets wrong about the robot's ZMP, so a walk's ``bias_error_m`` is not the
  estimator's error alone (docs/design/estimation.md).
- ``engine_tick_us`` {median, p99, p999, max} and ``deadline_misses`` (ticks whose engine work took
  longer than the control period ``ts``);
- ``controller_step_us`` {median, p99} / ``engine_tick_us``: wall time of the controller step and
  of the whole engine tick (without the physics) [microseconds], over all rows.
- ``realtime_factor``: simulated time / wall time of the run loop (physics, engine, logging).

Where the walk went (:func:`pose_metrics`; poses are ``[x, y, yaw]`` [m, m, rad] of the TORSO in
the *start frame*: origin at the midpoint of the true feet at the first row, x along their mean
yaw; in the simulator, as the robot starts, the world frame):

- ``final_pose_true``: the simulator's torso pose at the last row (``torso_x/y/yaw`` of the log);
- ``final_pose_commanded``: where the commands ask the torso to be at the end: with a target
  (``--target``), the target; otherwise the final stance of the *nominal* plan (the footstep plan
  of the commands actually applied, after clipping, integrated step by step from the start
  stance by the stepping rule: :mod:`zmpwalk.gait.anchoring`) composed with the torso's offset
  in the start stance; it is the walk's full command even if the walk fell before its end;
- ``final_pose_odometry``: the engine's own estimate at the last row (``odom_x/y/yaw``, legged
  odometry in the plan's frame, which starts on the planned start stance);
- ``pose_error_m``: planar distance between ``final_pose_true`` and ``final_pose_commanded``;
  ``odometry_error_m``: between ``final_pose_true`` and ``final_pose_odometry``;
  ``yaw_error_rad``: ``final_pose_true`` yaw minus ``final_pose_commanded`` yaw (wrapped to
  [-pi, pi)); ``odometry_yaw_error_rad``: true minus odometry yaw; ``walked_m``: planar length of
  the true torso path (the distance the odometry errors are relative to).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from zmpwalk.engine.record import COL
from zmpwalk.geometry import convex_hull
from zmpwalk.nao import description as nao

__all__ = [
    "SOLE_LENGTH",
    "SOLE_WIDTH",
    "CONTACT_FORCE_N",
    "OUTSIDE_MARGIN_M",
    "period_squared_error",
    "period_tracking",
    "BIAS_WINDOW_S",
    "distance_outside",
    "SupportCheck",
    "zmp_tracking",
    "reference_at",
    "steps_completed",
    "mean_speed",
    "planar_distance",
    "forward_distance",
    "tail_mean",
    "percentiles",
    "summarize_walk",
    "pose_metrics",
    "se2_rates",
    "segment_speed_errors",
]

SOLE_LENGTH, SOLE_WIDTH = nao.SOLE_SIZE  # [m] the NAO sole (zmpwalk.nao.description)
CONTACT_FORCE_N = 5.0  # a foot is in contact when its true normal force exceeds this [N]
OUTSIDE_MARGIN_M = 0.001  # a ZMP counts as outside when farther than this from the polygon [m]
BIAS_WINDOW_S = 2.0


# --------------------------------------------------------------------------- support polygon
def distance_outside(point, polygon) -> float:
    """Euclidean distance from ``point`` (2,) to a convex CCW ``polygon`` (m, 2); 0 inside.

    (Scalar loop: polygons here have 4-8 corners and this runs once per logged tick.)
    """
    verts = np.asarray(polygon, dtype=float).reshape(-1, 2).tolist()
    px, py = float(point[0]), float(point[1])
    m = len(verts)
    inside = m >= 3
    best = math.inf
    for i in range(m):
        ax, ay = verts[i]
        bx, by = verts[(i + 1) % m]
        ex, ey = bx - ax, by - ay
        rx, ry = px - ax, py - ay
        if ex * ry - ey * rx < 0.0:
            inside = False
        length2 = ex * ex + ey * ey
        s = 0.0 if length2 == 0.0 else min(1.0, max(0.0, (rx * ex + ry * ey) / length2))
        best = min(best, math.hypot(rx - s * ex, ry - s * ey))
    return 0.0 if inside else best


class SupportCheck:
    """Is the true ZMP inside the true support polygon? One call per logged tick.

    ``check(truth)`` takes a :class:`~zmpwalk.nao.interface.GroundTruth` (``zmp``,
    ``force_*``, ``foot_pos_*``, ``foot_rot_*``) and returns ``(outside, distance)``: ``outside``
    is 1.0 if the ZMP is more than ``margin`` outside the convex hull of the soles in contact,
    0.0 if not, NaN when no foot is in contact (normal force <= ``force_threshold``) or the
    ZMP is undefined; ``distance`` is its distance outside the polygon [m] (0 inside, NaN then).
    """

    def __init__(
        self,
        sole_length: float = SOLE_LENGTH,
        sole_width: float = SOLE_WIDTH,
        force_threshold: float = CONTACT_FORCE_N,
        margin: float = OUTSIDE_MARGIN_M,
    ):
        for name, v in (("sole_length", sole_length), ("sole_width", sole_width)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive length [m], got {v!r}")
        for name, v in (("force_threshold", force_threshold), ("margin", margin)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        self.sole_length = float(sole_length)
        self.sole_width = float(sole_width)
        self.force_threshold = float(force_threshold)
        self.margin = float(margin)
        hl, hw = 0.5 * self.sole_length, 0.5 * self.sole_width
        self._local = np.array([[hl, hw, 0.0], [-hl, hw, 0.0], [-hl, -hw, 0.0], [hl, -hw, 0.0]])

    def _corners(self, pos, rot) -> np.ndarray:
        return pos[:2] + self._local @ rot[:2, :].T

    def polygon(self, truth) -> np.ndarray | None:
        """Support polygon (m, 2), counter-clockwise, of the soles in contact; None if none."""
        feet = [
            (pos, rot)
            for force, pos, rot in (
                (truth.force_left, truth.foot_pos_left, truth.foot_rot_left),
                (truth.force_right, truth.foot_pos_right, truth.foot_rot_right),
            )
            if force[2] > self.force_threshold
        ]
        if not feet:
            return None
        if len(feet) == 1:
            poly = self._corners(*feet[0])
            e1, e2 = poly[1] - poly[0], poly[2] - poly[1]
            if e1[0] * e2[1] - e1[1] * e2[0] > 0.0:  # CCW unless the foot is upside down
                return poly
            return convex_hull(poly)
        return convex_hull(np.vstack([self._corners(*f) for f in feet]))

    def check(self, truth) -> tuple[float, float]:
        zmp = truth.zmp
        if not (math.isfinite(zmp[0]) and math.isfinite(zmp[1])):
            return math.nan, math.nan
        poly = self.polygon(truth)
        if poly is None:
            return math.nan, math.nan
        d = distance_outside(zmp[:2], poly)
        return (1.0 if d > self.margin else 0.0), d


# --------------------------------------------------------------------------- summary statistics
def zmp_tracking(ref_xy, true_xy) -> dict:
    """RMSE per axis and max planar error of ``true_xy - ref_xy`` (n, 2), NaN rows skipped.

    Returns ``{"rmse": (x, y) | None, "max": float | None, "n": rows used}``.
    """
    err = np.asarray(true_xy, dtype=float) - np.asarray(ref_xy, dtype=float)
    err = err[np.all(np.isfinite(err), axis=1)]
    if len(err) == 0:
        return {"rmse": None, "max": None, "n": 0}
    rmse = np.sqrt(np.mean(err**2, axis=0))
    return {
        "rmse": (float(rmse[0]), float(rmse[1])),
        "max": float(np.max(np.linalg.norm(err, axis=1))),
        "n": int(len(err)),
    }


def period_squared_error(mean, std, ramp, ref_start, ref_end):
    """Time mean of the squared error ``(z - r)^2`` over one period, per axis, from the signal's
    period moments (:func:`zmpwalk.engine.record.period_moments`) and a reference ``r`` linear
    across the period from ``ref_start`` to ``ref_end``: with ``z = mean + dz`` and
    ``r = r_mid + dr s`` (``s`` from -1/2 to 1/2, ``mean(s^2) = 1/12``),
    ``(mean - r_mid)^2 + std^2 + (dr^2 - 2 dr ramp) / 12``."""
    mean, std, ramp = (np.asarray(v, dtype=float) for v in (mean, std, ramp))
    ref_start, ref_end = np.asarray(ref_start, dtype=float), np.asarray(ref_end, dtype=float)
    mid, dr = 0.5 * (ref_start + ref_end), ref_end - ref_start
    return (mean - mid) ** 2 + std**2 + (dr**2 - 2.0 * dr * ramp) / 12.0


def period_tracking(log: Mapping, ref_names: tuple[str, str], ts: float, rows) -> dict:
    """``zmp_rmse_continuous_m``, ``zmp_rmse_period_mean_m`` and ``zmp_within_period_rms_m``
    of the module docstring over the log rows ``rows`` (bool mask), against the reference
    columns ``ref_names`` (x, y) taken at each period's start (``t_truth - ts``) and end."""
    keys = ("zmp_rmse_continuous_m", "zmp_rmse_period_mean_m", "zmp_within_period_rms_m")
    none = {key: _xy(None) for key in keys}
    if COL.zmp_period_mean_x not in log:
        return none

    t, t_truth = np.asarray(log[COL.t], float), np.asarray(log[COL.t_truth], float)
    rows = np.asarray(rows, dtype=bool)
    out = {key: [] for key in keys}
    for axis, ref_name in zip("xy", ref_names, strict=True):  # one axis at a time: less memory
        ref = np.asarray(log[ref_name], dtype=float)[:, None]
        r0, r1 = reference_at(t, ref, t_truth - ts)[:, 0], reference_at(t, ref, t_truth)[:, 0]
        del ref
        mean, std, ramp = (np.asarray(log[COL.axis(f"zmp_period_{m}", axis)], dtype=float)
                           for m in ("mean", "std", "ramp"))  # fmt: skip
        ok = rows.copy()
        for v in (mean, std, ramp, r0, r1):
            ok &= np.isfinite(v)
        if not ok.any():
            return none
        mean, std, ramp, r0, r1 = mean[ok], std[ok], ramp[ok], r0[ok], r1[ok]
        out[keys[0]].append(float(np.sqrt(np.mean(period_squared_error(mean, std, ramp, r0, r1)))))
        out[keys[1]].append(float(np.sqrt(np.mean((mean - 0.5 * (r0 + r1)) ** 2))))
        out[keys[2]].append(float(np.sqrt(np.mean(std**2))))
    return {key: _xy(values) for key, values in out.items()}


def reference_at(t, ref, when) -> np.ndarray:
    """The reference rows ``ref`` (n, m) sampled at times ``t`` (n,), taken at the times
    ``when`` (k,): linear interpolation between samples, NaN outside ``[t[0], t[-1]]``.

    The true ZMP of a log row is at ``t_truth = t + ts``: it is compared with the reference of
    that instant (the next row's), not with the reference its tick tracked 10 ms earlier.
    """
    t = np.asarray(t, dtype=float)
    ref = np.asarray(ref, dtype=float)
    when = np.asarray(when, dtype=float)
    out = np.full((len(when), ref.shape[1]), np.nan)
    if len(t) == 0:
        return out
    inside = (when >= t[0] - 1e-9) & (when <= t[-1] + 1e-9)
    for j in range(ref.shape[1]):
        out[inside, j] = np.interp(when[inside], t, ref[:, j])
    return out


def steps_completed(landing_times: Sequence[float], end_time: float) -> int:
    """Number of steps whose single support ended (landing) at or before ``end_time`` [s]."""
    landing = np.asarray(landing_times, dtype=float)
    return int(np.count_nonzero(landing <= end_time + 1e-9))


def _value_at(t, values, when: float) -> np.ndarray | None:
    """The row of ``values`` whose time ``t`` equals ``when`` (within half a sample), or None."""
    t = np.asarray(t, dtype=float)
    if len(t) == 0:
        return None
    i = int(np.argmin(np.abs(t - when)))
    half = 0.5 * (t[1] - t[0]) if len(t) > 1 else 1e-9
    if abs(t[i] - when) > half + 1e-12:
        return None
    return np.asarray(values, dtype=float)[i]


def mean_speed(t, com_xy, start_time: float, end_time: float) -> float | None:
    """Planar CoM displacement between ``start_time`` and ``end_time`` over that time [m/s].

    ``t`` (n,) are the sample times of ``com_xy`` (n, 2). None if either time is not sampled or
    the interval is empty.
    """
    if not end_time > start_time:
        return None
    a = _value_at(t, com_xy, start_time)
    b = _value_at(t, com_xy, end_time)
    if a is None or b is None:
        return None
    return float(np.linalg.norm(b - a) / (end_time - start_time))


def planar_distance(com_xy) -> float | None:
    """Planar displacement [m] of the first to the last finite row of ``com_xy`` (n, 2)."""
    c = np.asarray(com_xy, dtype=float)
    c = c[np.all(np.isfinite(c), axis=1)]
    if len(c) == 0:
        return None
    return float(np.linalg.norm(c[-1] - c[0]))


def forward_distance(com_xy, heading: float) -> float | None:
    """Displacement [m] of the first to the last finite row along the unit vector ``heading``."""
    c = np.asarray(com_xy, dtype=float)
    c = c[np.all(np.isfinite(c), axis=1)]
    if len(c) == 0:
        return None
    d = c[-1] - c[0]
    return float(d[0] * math.cos(heading) + d[1] * math.sin(heading))


def tail_mean(t, values, window_s: float = BIAS_WINDOW_S) -> tuple[float, ...] | None:
    """Mean of ``values`` (n, m) over the last ``min(window_s, span / 3)`` of the times ``t``.

    ``span`` is ``t[-1] - t[0]``; a single row is its own mean. None for no rows.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    if len(t) == 0:
        return None
    window = min(window_s, (t[-1] - t[0]) / 3.0)
    keep = t >= t[-1] - window - 1e-9
    return tuple(float(x) for x in np.mean(v[keep], axis=0))


def percentiles(values) -> dict:
    """``{"median", "p99"}`` of the finite values, None for both if there are none."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return {"median": None, "p99": None}
    return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99))}


def tick_statistics(values) -> dict:
    """``{"median", "p99", "p999", "max"}`` of the finite values (None each if there are none):
    the distribution of a per-tick duration, its tail included."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return {"median": None, "p99": None, "p999": None, "max": None}
    median, p99, p999 = np.percentile(v, (50, 99, 99.9))
    return {"median": float(median), "p99": float(p99), "p999": float(p999),
            "max": float(v.max())}  # fmt: skip


def _xy(pair) -> dict:
    return {"x": None, "y": None} if pair is None else {"x": pair[0], "y": pair[1]}


def summarize_walk(
    log: Mapping[str, np.ndarray],
    *,
    ss_begin: Sequence[int],
    ss_end: Sequence[int],
    ts: float,
    fall_time: float | None,
    wall_time_s: float,
    heading: float = 0.0,
) -> dict:
    """The metrics of the module docstring from a walk log (columns as arrays, one row a tick).

    Args:
        log: columns ``t, t_truth, zmp_ref_x/y, zmp_true_x/y, com_true_x/y, jerk_x/y,
            bias_est_x/y, controller_us, tick_us, zmp_outside`` (and ``ik_clipped``, optional).
        ss_begin, ss_end: the plan's single-support tick ranges per step.
        ts: control period [s].
        fall_time: time of the fall [s] or None.
        wall_time_s: wall time of the run loop [s].
        heading: initial walking direction [rad] for ``forward_distance_m``.
    """
    t_truth = np.asarray(log[COL.t_truth], dtype=float)
    n = len(t_truth)
    fell = fall_time is not None
    sim_time = float(t_truth[-1]) if n else 0.0
    end_time = float(fall_time) if fell else sim_time
    upright = t_truth < fall_time - 1e-9 if fell else np.ones(n, dtype=bool)
    # the upright rows: a slice when that is all of them (no copy of the long columns)
    rows = slice(None) if upright.all() else upright

    def col(name: str) -> np.ndarray:  # float32 columns stay float32: no copy of a long log
        values = np.asarray(log[name])
        return values if values.dtype.kind == "f" else values.astype(float)

    feet_ref = COL.zmp_ref_feet_x in log
    ref_names = (COL.zmp_ref_feet_x, COL.zmp_ref_feet_y) if feet_ref else (
        COL.zmp_ref_x, COL.zmp_ref_y)  # fmt: skip
    # first, before the arrays below exist: a long log's peaks do not add up
    period = period_tracking(log, ref_names, ts, upright)
    landing = np.asarray(ss_end, dtype=float) * ts
    n_done = steps_completed(landing, end_time) if n else 0
    com = np.column_stack([col(COL.com_true_x), col(COL.com_true_y)])
    speed = None
    if n_done > 0:
        speed = mean_speed(t_truth, com, ss_begin[0] * ts, landing[n_done - 1])

    true = np.column_stack([col(COL.zmp_true_x), col(COL.zmp_true_y)])
    ref_world = reference_at(
        col(COL.t), np.column_stack([col(COL.zmp_ref_x), col(COL.zmp_ref_y)]), t_truth
    )
    tracking_world = zmp_tracking(ref_world[rows], true[rows])
    if feet_ref:
        ref = reference_at(
            col(COL.t), np.column_stack([col(COL.zmp_ref_feet_x), col(COL.zmp_ref_feet_y)]), t_truth
        )
        tracking = zmp_tracking(ref[rows], true[rows])
    else:
        tracking, ref = tracking_world, ref_world
    outside = col(COL.zmp_outside)[rows]
    outside = outside[np.isfinite(outside)]
    jerk = np.column_stack([col(COL.jerk_x), col(COL.jerk_y)])[rows]
    bias = np.column_stack([col(COL.bias_est_x), col(COL.bias_est_y)])[rows]
    max_jerk = tuple(float(v) for v in np.max(np.abs(jerk), axis=0)) if len(jerk) else None
    bias_mean = tail_mean(t_truth[rows], bias) if len(bias) else None
    injected = None
    if COL.bias_true_x in log and len(bias):
        true_bias = np.column_stack([col(COL.bias_true_x), col(COL.bias_true_y)])[rows]
        injected = tail_mean(t_truth[rows], true_bias)
    bias_error = None
    if injected is not None and bias_mean is not None:
        bias_error = float(np.max(np.abs(np.subtract(bias_mean, injected))))
    return {
        "fell": fell,
        "fall_time_s": None if fall_time is None else float(fall_time),
        "steps_planned": int(len(ss_end)),
        "steps_completed": n_done,
        "distance_m": planar_distance(com),
        "forward_distance_m": forward_distance(com, heading),
        "mean_speed_mps": speed,
        "zmp_rmse_m": _xy(tracking["rmse"]),
        "zmp_max_error_m": tracking["max"],
        "zmp_max_error_stop_m": _stop_error(t_truth, ref, true, upright, landing),
        "zmp_rmse_world_m": _xy(tracking_world["rmse"]),
        **period,
        "zmp_contact_ticks": tracking["n"],
        "zmp_outside_support_fraction": float(np.mean(outside)) if len(outside) else None,
        "max_abs_jerk": _xy(max_jerk),
        "bias_estimate_m": _xy(bias_mean),
        "bias_injected_m": _xy(injected),
        "bias_error_m": bias_error,
        "controller_step_us": percentiles(col(COL.controller_us)),
        "engine_tick_us": tick_statistics(col(COL.tick_us)),
        "deadline_misses": int(np.sum(col(COL.tick_us) > ts * 1e6)),
        "ik_clipped_ticks": int(np.nansum(col(COL.ik_clipped))) if COL.ik_clipped in log else None,
        "stiffness_estimate": (
            _last_finite(col(COL.stiffness_est)) if COL.stiffness_est in log else None
        ),
        "leg_stiffness_command": (  # the softening through the servos (stiffness.soften_by)
            _last_finite(col(COL.stiffness_scale)) if COL.stiffness_scale in log else None
        ),
        "ticks": int(n),
        "duration_s": sim_time,
        "wall_time_s": float(wall_time_s),
        "realtime_factor": float(sim_time / wall_time_s) if wall_time_s > 0 and n else None,
    }


def _stop_error(t_truth, ref, true, upright, landing) -> float | None:
    """``zmp_max_error_stop_m``: the largest planar (true - reference) ZMP error of the upright
    rows from the closing step's landing (the last planned ``ss_end``) on: the stop's transient."""
    if not len(landing):
        return None
    rows = upright & (t_truth >= landing[-1] - 1e-9)
    err = (true - ref)[rows]
    err = err[np.all(np.isfinite(err), axis=1)]
    return float(np.max(np.linalg.norm(err, axis=1))) if len(err) else None


# --------------------------------------------------------------------------- where the walk went
def _last_finite(values) -> float | None:
    """The last finite value of a column (None if there is none)."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    return float(finite[-1]) if finite.size else None


def _wrap(angle: float) -> float:
    return math.remainder(float(angle), 2 * math.pi)


def _relative(a, b) -> list[float]:
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return [c * dx + s * dy, -s * dx + c * dy, _wrap(b[2] - a[2])]


def pose_metrics(true_poses, commanded, odometry, start_frame=(0.0, 0.0, 0.0)) -> dict:
    """The pose keys of the module docstring.

    Args:
        true_poses: (n, 3) true torso poses (world x, y, yaw) of the rows (the last one is the
            final pose; the path gives ``walked_m``).
        commanded: (3,) the commanded final torso pose, start frame.
        odometry: (3,) the odometry's final torso pose, start frame.
        start_frame: (3,) pose of the start frame in the world (true_poses' frame).
    """
    poses = np.asarray(true_poses, dtype=float)
    poses = poses[np.all(np.isfinite(poses), axis=1)]
    if len(poses) == 0:
        return {k: None for k in ("final_pose_true", "final_pose_commanded", "final_pose_odometry",
                                  "pose_error_m", "odometry_error_m", "yaw_error_rad",
                                  "odometry_yaw_error_rad", "walked_m")}  # fmt: skip
    final = _relative(start_frame, poses[-1])
    cmd = [float(v) for v in commanded]
    odo = [float(v) for v in odometry]
    walked = float(np.sum(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1)))
    return {
        "final_pose_true": final,
        "final_pose_commanded": cmd,
        "final_pose_odometry": odo,
        "pose_error_m": float(math.hypot(final[0] - cmd[0], final[1] - cmd[1])),
        "odometry_error_m": float(math.hypot(final[0] - odo[0], final[1] - odo[1])),
        "yaw_error_rad": _wrap(final[2] - cmd[2]),
        "odometry_yaw_error_rad": _wrap(final[2] - odo[2]),
        "walked_m": walked,
    }


def se2_rates(a, b, dt: float) -> tuple[float, float, float]:
    """The constant body velocity (vx, vy, wz) that moves the planar pose ``a`` onto ``b`` in
    ``dt`` seconds (the SE(2) logarithm of ``a^-1 b`` over ``dt``)."""
    dx, dy, dth = _relative(a, b)
    if abs(dth) < 1e-6:
        return dx / dt, dy / dt, dth / dt
    # a^-1 b = exp((vx, vy, wz) dt): p = V(theta) v dt, V = [[s, -(1 - c)], [1 - c, s]] / theta
    sa, ca = math.sin(dth), math.cos(dth)
    det = sa * sa + (1.0 - ca) ** 2
    vx = dth * (sa * dx + (1.0 - ca) * dy) / det
    vy = dth * (-(1.0 - ca) * dx + sa * dy) / det
    return vx / dt, vy / dt, dth / dt


def segment_speed_errors(t, torso, segments, skip_s: float = 0.0) -> list[dict]:
    """Per command segment: achieved vs commanded body velocity of the true torso.

    Args:
        t: (n,) row times [s]; torso: (n, 3) true torso poses (world).
        segments: ``(t_begin, t_end, (vx, vy, wz))`` of each command as applied (after
            clipping).
        skip_s: time left out at the start of each segment (the steps still under the previous
            command and the change-over).

    Returns one dict per segment long enough to measure: ``commanded``, ``achieved`` (vx, vy,
    wz), ``speed_error_mps`` (planar norm of the velocity difference) and
    ``turn_error_radps``.
    """
    t = np.asarray(t, dtype=float)
    torso = np.asarray(torso, dtype=float)
    out = []
    for t0, t1, cmd in segments:
        a, b = t0 + skip_s, t1
        if b - a < 0.5 or a < t[0] or b > t[-1] + 1e-9:
            continue
        ia, ib = int(np.argmin(np.abs(t - a))), int(np.argmin(np.abs(t - b)))
        if not (np.all(np.isfinite(torso[ia])) and np.all(np.isfinite(torso[ib]))):
            continue
        ach = se2_rates(torso[ia], torso[ib], t[ib] - t[ia])
        out.append({
            "t": [float(t[ia]), float(t[ib])],
            "commanded": [float(c) for c in cmd],
            "achieved": [float(v) for v in ach],
            "speed_error_mps": float(math.hypot(ach[0] - cmd[0], ach[1] - cmd[1])),
            "turn_error_radps": float(abs(ach[2] - cmd[2])),
        })  # fmt: skip
    return out
