"""What a trial is scored on: a statistic of one metric over a batch of walks (docs/tuning.md).

A metric is a column of a campaign row (:mod:`zmpwalk.campaign.task`: every scalar of a walk's
``metrics.json``) or one of the two derived per-walk scores:

- ``survived``: 1 when the walk ended without error and did not fall, else 0;
- ``fell``: 1 when it fell or failed (an error counts as a fall), else 0.

Statistics (:data:`STATS`) are taken over the walks of the batch; for a plain metric over the
walks without error whose value is present (a fallen walk's tracking is that of its upright
part, as in ``zmpwalk sweep``'s summary).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["DERIVED", "METRICS", "STATS", "metric_values", "aggregate"]

DERIVED = {
    "survived": "1 when the walk ended without error and did not fall, else 0",
    "fell": "1 when the walk fell or failed (error), else 0",
}

# the scalar columns of a campaign row that a walk's metrics.json gives (zmpwalk/engine/
# metrics.py has their definitions); tests check this list against a real walk's row
METRICS = (
    "fell", "fall_time_s", "steps_planned", "steps_completed", "distance_m",
    "forward_distance_m", "mean_speed_mps", "zmp_rmse_m_x", "zmp_rmse_m_y", "zmp_max_error_m",
    "zmp_max_error_stop_m", "zmp_rmse_world_m_x", "zmp_rmse_world_m_y",
    "zmp_rmse_continuous_m_x", "zmp_rmse_continuous_m_y", "zmp_rmse_period_mean_m_x",
    "zmp_rmse_period_mean_m_y", "zmp_within_period_rms_m_x", "zmp_within_period_rms_m_y",
    "zmp_rmse_estimated_m_x", "zmp_rmse_estimated_m_y", "zmp_contact_ticks",
    "zmp_outside_support_fraction", "max_abs_jerk_x", "max_abs_jerk_y", "bias_estimate_m_x",
    "bias_estimate_m_y", "bias_injected_m_x", "bias_injected_m_y", "bias_error_m",
    "controller_step_us_median", "controller_step_us_p99", "engine_tick_us_median",
    "engine_tick_us_p99", "engine_tick_us_p999", "engine_tick_us_max", "deadline_misses",
    "ik_clipped_ticks", "ticks", "duration_s", "planned_duration_s",
    "wall_time_s", "realtime_factor", "pose_error_m", "odometry_error_m", "yaw_error_rad",
    "odometry_yaw_error_rad", "walked_m", "qp_fallbacks", "qp_failed", "qp_infeasible",
    "qp_max_violation", "qp_max_iterations", "clipped_steps", "task_wall_s",
)  # fmt: skip


def _percentile(q: float) -> Callable[[np.ndarray], float]:
    return lambda v: float(np.percentile(v, q))


STATS: dict[str, Callable[[np.ndarray], float]] = {
    "mean": lambda v: float(np.mean(v)),
    "median": lambda v: float(np.median(v)),
    "min": lambda v: float(np.min(v)),
    "max": lambda v: float(np.max(v)),
    "p90": _percentile(90),
    "p99": _percentile(99),
    "sum": lambda v: float(np.sum(v)),
}


def _ok(row: dict) -> bool:
    return row.get("error") is None or (isinstance(row.get("error"), float)
                                        and math.isnan(row["error"]))  # fmt: skip


def _number(value) -> float | None:
    if value is None or isinstance(value, str):
        return None
    try:
        out = float(value)
    except (TypeError, ValueError):
        return None
    return out if math.isfinite(out) else None


def _stood(row: dict) -> bool:
    fell = row.get("fell")
    if fell is None or (isinstance(fell, float) and math.isnan(fell)):
        return False  # no outcome: the walk failed
    return _ok(row) and not bool(fell)


def metric_values(rows: Sequence[dict], metric: str) -> np.ndarray:
    """The per-walk values of ``metric`` over ``rows`` (see the module docstring)."""
    if metric == "survived":
        return np.array([float(_stood(r)) for r in rows])
    if metric == "fell":
        return np.array([float(not _stood(r)) for r in rows])
    values = [_number(r.get(metric)) for r in rows if _ok(r)]
    return np.array([v for v in values if v is not None])


def aggregate(rows: Sequence[dict], metric: str, stat: str) -> float | None:
    """``stat`` of ``metric`` over ``rows``; ``None`` when no walk has a value."""
    values = metric_values(rows, metric)
    if values.size == 0:
        return None
    return STATS[stat](values)
