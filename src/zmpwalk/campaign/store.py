"""The results table of a campaign: ``DIR/results.parquet``, a Parquet dataset folder.

Each finished run is written at once as its own part file (``part-<time>-<key>.parquet``,
written under a hidden name and renamed, so a reader never sees half a file); from time to time
and at the end of a sweep the parts are merged into one (:meth:`ResultStore.compact`), which
also gives every part one schema. ``pandas.read_parquet("DIR/results.parquet")`` reads the
table; :func:`read_results` reads it part by part (columns added by later parts included, a
run key seen twice kept once), which is what to use while a sweep is still writing.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["ResultStore", "read_results", "RESULTS_NAME"]

RESULTS_NAME = "results.parquet"
STRING_COLUMNS = ("run_key", "error", "warnings", "worker", "run_spec", "zmpwalk_version",
                  "controller", "sensors",
                  "terrain", "clipped_commands", "qp_status_counts", "qp_statuses", "outcome",
                  "interrupted_by", "video_error")  # fmt: skip
BOOL_COLUMNS = ("fell",)


def _column_type(name: str, values: list) -> pa.DataType:
    """Arrow type of a column: strings and booleans by name, numbers as float64 (a metric may
    be missing: NaN), axis values by what they are (integers stay integers when none is
    missing)."""
    if name in STRING_COLUMNS:
        return pa.string()
    if name in BOOL_COLUMNS:
        return pa.bool_()
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, str) for v in present):
        return pa.string()
    if present and all(isinstance(v, bool) for v in present):
        return pa.bool_()
    if present and len(present) == len(values) and all(
        isinstance(v, int) and not isinstance(v, bool) for v in present
    ):
        return pa.int64()
    return pa.float64()


def _plain(value):
    """numpy scalars as Python ones, NaN as None."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and value != value:
        return None
    return value


def _table(rows: list[dict]) -> pa.Table:
    names: list[str] = []
    for row in rows:
        names.extend(k for k in row if k not in names)
    arrays, fields = [], []
    for name in names:
        values = [_plain(row.get(name)) for row in rows]
        kind = _column_type(name, values)
        if kind == pa.float64():
            values = [None if v is None else float(v) for v in values]
        arrays.append(pa.array(values, type=kind))
        fields.append(pa.field(name, kind))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def _dedupe(frame: pd.DataFrame) -> pd.DataFrame:
    """One row per run key: the last successful row, else the last one."""
    if frame.empty or "run_key" not in frame:
        return frame
    ok = frame["error"].isna() if "error" in frame else pd.Series(True, index=frame.index)
    order = frame.assign(_ok=ok.values, _i=range(len(frame))).sort_values(["_ok", "_i"])
    last = order.drop_duplicates("run_key", keep="last").sort_values("_i")
    return last.drop(columns=["_ok", "_i"]).reset_index(drop=True)


def read_results(path: str | Path) -> pd.DataFrame:
    """The results table of a sweep folder (or of its ``results.parquet``), one row per run."""
    path = Path(path)
    if path.name != RESULTS_NAME and (path / RESULTS_NAME).exists():
        path = path / RESULTS_NAME
    return ResultStore(path).read()


class ResultStore:
    """Append-only table of run rows in a Parquet dataset folder."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise ValueError(
                f"{self.path} is a file; a sweep keeps its table as a folder of Parquet parts "
                "(choose another --out)"
            )
        self.parts_since_compaction = 0

    def parts(self) -> list[Path]:
        if not self.path.is_dir():
            return []
        return sorted(p for p in self.path.glob("part-*.parquet") if p.is_file())

    def read(self) -> pd.DataFrame:
        frames = [pq.read_table(p).to_pandas() for p in self.parts()]
        frames = [f for f in frames if not f.empty]
        if not frames:
            return pd.DataFrame()
        return _dedupe(pd.concat(frames, ignore_index=True, sort=False))

    def _write(self, table: pa.Table, name: str) -> Path:
        self.path.mkdir(parents=True, exist_ok=True)
        final = self.path / name
        tmp = self.path / f".{name}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, final)
        return final

    def append(self, rows: list[dict]) -> Path | None:
        """Write ``rows`` as a new part (durable when this returns)."""
        if not rows:
            return None
        name = f"part-{time.time_ns():020d}-{rows[0].get('run_key', 'row')}.parquet"
        self.parts_since_compaction += 1
        return self._write(_table(rows), name)

    def compact(self) -> int:
        """Merge every part into one (one schema, one row per run key); returns the rows."""
        parts = self.parts()
        self.parts_since_compaction = 0
        if len(parts) <= 1:
            return len(self.read())
        frame = self.read()
        rows = frame.astype(object).where(frame.notna(), None).to_dict("records")
        self._write(_table(rows), f"part-{time.time_ns():020d}-all.parquet")
        for p in parts:
            p.unlink(missing_ok=True)
        return len(rows)
