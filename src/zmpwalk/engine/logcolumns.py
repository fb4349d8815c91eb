"""The columns a walk's metrics and plots read, taken back from its log file after the walk.

A walk keeps nothing per tick in memory (design note ``docs/design/tick.md``, "Constant
memory"): every :class:`~zmpwalk.engine.record.TickRecord` goes to ``log.csv`` as it is made,
and when the walk ends :func:`read_columns` reads back only the columns the metrics and the
plots need, in chunks of 2000 rows, the times (``t``, ``t_truth``) as float64 and the other
values as float32 (a 3000-step walk, 108,000 ticks: about 18 MB). The log holds nine
significant digits; float32 keeps seven, 15 um at 200 m from the start, far below what the
metrics report.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

from zmpwalk.engine.record import COL

__all__ = ["METRIC_COLUMNS", "TIME_COLUMNS", "LogColumns", "read_columns"]

TIME_COLUMNS = (COL.t, COL.t_truth)

#: what :func:`zmpwalk.engine.metrics.summarize_walk`, the pose metrics, the backend context
#: and the plots read
METRIC_COLUMNS = (
    COL.t, COL.t_truth, COL.phase, COL.step,
    COL.zmp_ref_x, COL.zmp_ref_y, COL.zmp_ref_feet_x, COL.zmp_ref_feet_y,
    COL.zmp_true_x, COL.zmp_true_y, COL.zmp_est_x, COL.zmp_est_y,
    COL.com_true_x, COL.com_true_y, COL.zmp_outside,
    COL.jerk_x, COL.jerk_y, COL.bias_est_x, COL.bias_est_y, COL.bias_true_x, COL.bias_true_y,
    COL.controller_us, COL.tick_us, COL.ik_clipped, COL.stiffness_est, COL.stiffness_scale,
    COL.zmp_period_mean_x, COL.zmp_period_mean_y, COL.zmp_period_std_x, COL.zmp_period_std_y,
    COL.zmp_period_ramp_x, COL.zmp_period_ramp_y,
    COL.torso_x, COL.torso_y, COL.torso_yaw, COL.odom_x, COL.odom_y, COL.odom_yaw,
)  # fmt: skip


class LogColumns(dict):
    """Column name -> array (one row a logged tick), with ``qp_status_counts`` (the text column
    ``qp_status`` counted) and ``rows``."""

    qp_status_counts: dict[str, int]
    rows: int


def read_columns(
    path: str | Path, rows: int | None = None, columns=METRIC_COLUMNS, chunk_rows: int = 2_000
) -> LogColumns:
    """The ``columns`` of a walk log (those it has), ``rows`` rows at most (the rows its writer
    completed: a last row cut by a killed process is left out), read ``chunk_rows`` at a time
    into preallocated arrays (the parser tokenises every column of a chunk: 2000 rows of the
    walk log's 130 columns take about 3 MB while they are read)."""
    path = Path(path)
    out = LogColumns()
    out.qp_status_counts, out.rows = {}, 0
    try:
        header = pd.read_csv(path, nrows=0).columns
    except (FileNotFoundError, pd.errors.EmptyDataError):  # no tick was logged: empty columns
        for c in columns:
            out[c] = np.empty(0, dtype=np.float64 if c in TIME_COLUMNS else np.float32)
        return out
    present = [c for c in columns if c in header]
    text = [c for c in (COL.qp_status,) if c in header]
    if rows is None:
        with path.open("rb") as fh:
            rows = max(sum(1 for _ in fh) - 1, 0)
    arrays = {
        c: np.empty(rows, dtype=np.float64 if c in TIME_COLUMNS else np.float32) for c in present
    }
    counts: Counter = Counter()
    n = 0
    if rows > 0:
        reader = pd.read_csv(
            path, usecols=present + text, nrows=rows, chunksize=chunk_rows,
            dtype={c: str for c in text}, keep_default_na=False, na_values=["nan", "NaN"],
        )  # fmt: skip
        for chunk in reader:
            m = len(chunk)
            for c in present:
                arrays[c][n : n + m] = pd.to_numeric(chunk[c], errors="coerce").to_numpy()
            for c in text:
                counts.update(v for v in chunk[c].tolist() if v)
            n += m
    for c in present:
        out[c] = arrays[c][:n]
    out.qp_status_counts = {s: counts[s] for s in sorted(counts)}
    out.rows = n
    return out
