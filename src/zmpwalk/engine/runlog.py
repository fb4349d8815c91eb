"""A time-series log that is written as the run goes, so a crash loses nothing computed.

The file always ends with a complete row as far as the writer can help it: when a write fails
(a full disk), the file is cut back to the end of the last row that was completely written
before the error is raised; a reader (:func:`read_log`) also drops a trailing row cut by a
killed process.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import queue
import sys
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

__all__ = ["RunLog", "BackgroundRunLog", "read_log"]


class RunLog:
    """Append-only CSV log with fixed columns, flushed to disk every ``flush_every`` rows.

    Use as a context manager; ``close()`` flushes what is left. Values are floats (NaN for a
    missing value) except for columns listed as text.
    """

    def __init__(self, path: str | Path, columns: Sequence[str], flush_every: int = 50):
        if flush_every < 1:
            raise ValueError(f"flush_every must be >= 1, got {flush_every}")
        self.path = Path(path)
        self.columns = tuple(columns)
        self._index = {c: i for i, c in enumerate(self.columns)}
        self.flush_every = flush_every
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = self.path.open("w", newline="")
        self._writer = csv.writer(self._fh)
        self._writer.writerow(self.columns)
        self._good = 0  # file offset after the last completely written row
        self._pending = 0
        self.rows = 0
        self.flush()

    def append(self, row) -> None:
        """Write a row: a mapping ``column -> value`` (missing columns NaN) or a record
        (a dataclass such as :class:`~zmpwalk.engine.record.TickRecord`) with a field per
        column."""
        self._write(row)
        self.rows += 1

    def _write(self, row) -> None:
        if dataclasses.is_dataclass(row):
            out = [getattr(row, c) for c in self.columns]
        else:
            out = self._from_mapping(row)
        try:  # the text buffer may write (and fail) here, not only in flush()
            self._writer.writerow(
                [f"{v:.9g}" if isinstance(v, float) else v for v in out]  # compact, lossless
            )
        except OSError:
            self._cut_back()
            raise
        self._pending += 1
        if self._pending >= self.flush_every:
            self.flush()

    def _from_mapping(self, row: Mapping[str, float | str]) -> list[object]:
        out: list[object] = [math.nan] * len(self.columns)
        for key, value in row.items():
            try:
                out[self._index[key]] = value
            except KeyError:
                raise ValueError(f"RunLog: unknown column {key!r}") from None
        return out

    def flush(self) -> None:
        try:
            self._fh.flush()
        except OSError:
            self._cut_back()
            raise
        self._good = self._fh.tell()
        self._pending = 0

    def _cut_back(self) -> None:
        """After a failed write: the file back to its last complete row, the handle closed."""
        try:
            os.truncate(self.path, self._good)
        except OSError:
            pass
        try:
            self._fh.close()  # flushes again and may fail again: the cut above stands
        except OSError:
            pass
        if not self._fh.closed:
            self._fh.buffer.raw.close()
        try:
            os.truncate(self.path, self._good)
        except OSError:
            pass

    def close(self) -> None:
        if not self._fh.closed:
            self.flush()
            self._fh.close()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class BackgroundRunLog(RunLog):
    """A :class:`RunLog` whose rows are formatted and written by a thread of its own, for a
    loop paced by a real robot (``docs/design/tick.md``, "No pauses in the hot path"):
    :meth:`append` only queues the record (a bounded queue of ``max_rows``; a writer that
    falls that far behind makes append wait rather than lose rows). The thread runs while the
    control loop waits for the robot's next frame; the interpreter's switch interval is
    lowered to ``switch_interval_s`` meanwhile so that the control loop gets the interpreter
    back within that when its frame arrives. A write error (a full disk) is raised by the next
    :meth:`append` or by :meth:`close`. ``rows`` counts the rows appended.
    """

    def __init__(self, path, columns, flush_every: int = 50, max_rows: int = 2000,
                 switch_interval_s: float = 0.0005):  # fmt: skip
        super().__init__(path, columns, flush_every)
        self._queue: queue.Queue = queue.Queue(maxsize=max_rows)
        self._error: BaseException | None = None
        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(switch_interval_s)
        self._thread = threading.Thread(target=self._write_rows, name="zmpwalk-log", daemon=True)
        self._thread.start()

    def append(self, row) -> None:
        if self._error is not None:
            raise self._error
        self._queue.put(row)
        self.rows += 1

    def _write_rows(self) -> None:
        while True:
            row = self._queue.get()
            if row is None:
                return
            if self._error is not None:
                continue  # drain: the error is raised in the control loop
            try:
                self._write(row)
            except BaseException as exc:  # noqa: BLE001 - handed to the control loop
                self._error = exc

    def close(self) -> None:
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        sys.setswitchinterval(self._switch)
        if self._error is None:
            super().close()
        if self._error is not None:
            raise self._error


def read_log(path: str | Path) -> dict[str, np.ndarray]:
    """Read a :class:`RunLog` CSV back into a dict of arrays (numeric columns as float).

    A last row cut short (a process killed while writing it) is left out."""
    with Path(path).open(newline="") as fh:
        text = fh.read()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    reader = csv.reader(text.splitlines())
    header = next(reader)
    rows = [r for r in reader if len(r) == len(header)]
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        col = [r[j] for r in rows]
        try:
            out[name] = np.array([float(v) for v in col])
        except ValueError:
            out[name] = np.array(col)
    return out
