"""Running a campaign: every run of a spec as one task on a Dask cluster, rows stored as they come.

:func:`run_sweep` reads what ``DIR/results.parquet`` already holds, submits the missing runs
(by run key; runs that failed before are run again), and appends each finished row at once
(:class:`~zmpwalk.campaign.store.ResultStore`). The cluster is a
:class:`distributed.LocalCluster` with one single-threaded worker process per core, or the
existing one at ``scheduler``. When a worker dies, the scheduler gives its task to another
worker (up to ``distributed.scheduler.allowed-failures`` times, 3 by default; past that the run
is a failed row, ``KilledWorker``); rows already written are not touched. ``workers=0`` runs
the same tasks in this process, one after the other (no Dask: for debugging, and the baseline
of the throughput benchmark).
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from zmpwalk import __version__
from zmpwalk.campaign.spec import RunSpec, SweepSpec
from zmpwalk.campaign.store import RESULTS_NAME, ResultStore
from zmpwalk.campaign.task import row_from_metrics, run_task

__all__ = ["SweepOutcome", "run_sweep", "plan_sweep", "COMPACT_EVERY", "Cluster", "failed_row"]

COMPACT_EVERY = 200  # merge the part files after this many new ones


@dataclass
class SweepOutcome:
    """What a sweep did: runs in the spec, found done, run now, failed now; where and how long."""

    total: int
    already_done: int
    ran: int
    failed: int
    out_dir: Path
    wall_s: float
    interrupted: bool = False


def plan_sweep(spec: SweepSpec, store: ResultStore) -> tuple[list[RunSpec], int, int]:
    """``(runs to do, runs already done, runs that failed before and will run again)``."""
    table = store.read()
    done: set[str] = set()
    failed: set[str] = set()
    if not table.empty:
        ok = table["error"].isna()
        done = set(table.loc[ok, "run_key"])
        failed = set(table.loc[~ok, "run_key"])
    todo = [r for r in spec.runs if r.key not in done]
    return todo, len(spec.runs) - len(todo), sum(1 for r in todo if r.key in failed)


def failed_row(run: RunSpec, error: BaseException) -> dict:
    """The results row of a run that raised ``error`` (its metrics empty, the error named)."""
    row = row_from_metrics(run.task(), {}, f"{type(error).__name__}: {error}", 0.0, "")
    row["worker"] = None
    return row


def _worker_version() -> str:
    import zmpwalk

    return zmpwalk.__version__


class Cluster:
    """A Dask client on a new LocalCluster (``workers`` processes) or on ``scheduler``."""

    def __init__(self, workers: int | None, scheduler: str | None, stream: TextIO):
        from distributed import Client, LocalCluster

        self.cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
            if not self.client.scheduler_info().get("workers"):
                print(f"sweep: waiting for a worker to join {scheduler} ...", file=stream)
                self.client.wait_for_workers(1)
        else:
            n = workers or os.cpu_count() or 1
            self.cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                silence_logs=logging.ERROR,
            )  # fmt: skip
            self.client = Client(self.cluster)
        versions = self.client.run(_worker_version)
        wrong = {w: v for w, v in versions.items() if v != __version__}
        if wrong:
            self.close()
            raise ValueError(
                f"workers run another zmpwalk version than this one ({__version__}): "
                + ", ".join(f"{w} has {v}" for w, v in sorted(wrong.items()))
            )
        self.n_workers = len(versions)

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _progress(total: int, enabled: bool, stream: TextIO):
    from tqdm import tqdm

    return tqdm(total=total, desc="sweep", unit="run", file=stream, disable=not enabled,
                dynamic_ncols=True, smoothing=0.05)  # fmt: skip


def _results_dask(cluster: Cluster, todo: list[RunSpec]):
    """``(run, row)`` pairs as the tasks finish on the cluster."""
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    pending = {}
    for run in todo:
        future = cluster.client.submit(run_task, run.task(), key=f"zmpwalk-run-{run.key}-{token}",
                                       pure=False)  # fmt: skip
        pending[future.key] = (future, run)
    try:
        for future in as_completed([f for f, _ in pending.values()]):
            _, run = pending.pop(future.key)
            if future.status == "finished":
                row = future.result()
            else:  # e.g. KilledWorker: the run's worker died more often than allowed
                try:
                    error = future.exception() or RuntimeError(f"task {future.status}")
                except Exception as exc:  # noqa: BLE001 - e.g. CancelledError
                    error = exc
                row = failed_row(run, error)
            future.release()
            yield run, row
    finally:
        if pending:
            cluster.client.cancel([f for f, _ in pending.values()])


def _results_loop(todo: list[RunSpec]):
    for run in todo:
        yield run, run_task(run.task())


def _stop_on_sigterm() -> Callable[[], None]:
    """SIGTERM (and SIGINT, also when a background shell ignores it) stop the sweep like Ctrl-C:
    finished rows are kept and merged. Returns the function that restores the old handlers."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def stop(signum, frame):
        raise KeyboardInterrupt

    old = {s: signal.signal(s, stop) for s in (signal.SIGTERM, signal.SIGINT)}

    def restore() -> None:
        for s, handler in old.items():
            signal.signal(s, handler)

    return restore


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    stream: TextIO | None = None,
    compact_every: int = COMPACT_EVERY,
    on_row: Callable[[dict], None] | None = None,
) -> SweepOutcome:
    """Run the runs of ``spec`` missing from ``out_dir``'s table; returns what was done.

    Args:
        workers: local worker processes (default: one per core; 0: no Dask, in this process).
        scheduler: address of an existing Dask scheduler (``tcp://host:port``); overrides
            ``workers``.
        on_row: called with each stored row (tests, custom monitoring).
    """
    stream = sys.stderr if stream is None else stream
    if workers is not None and (isinstance(workers, bool) or workers < 0):
        raise ValueError(f"--workers must be an integer >= 0, got {workers!r}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    store = ResultStore(out / RESULTS_NAME)
    todo, done, retried = plan_sweep(spec, store)
    t0 = time.perf_counter()
    where = f"{out / RESULTS_NAME}"
    if not todo:
        print(f"sweep: all {len(spec.runs)} runs are already in {where}; nothing to run",
              file=stream)  # fmt: skip
        return SweepOutcome(len(spec.runs), done, 0, 0, out, 0.0)
    note = f" ({retried} failed before: run again)" if retried else ""
    print(f"sweep: {len(spec.runs)} runs in the spec, {done} already in {where}, "
          f"{len(todo)} to run{note}", file=stream)  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    cluster = None if workers == 0 and not scheduler else Cluster(workers, scheduler, stream)
    if cluster is not None:
        kind = f"scheduler {scheduler}" if scheduler else "a local Dask cluster"
        print(f"sweep: {cluster.n_workers} worker(s) on {kind}", file=stream)
    outcome = SweepOutcome(len(spec.runs), done, 0, 0, out, 0.0)
    restore = _stop_on_sigterm()
    bar = _progress(len(todo), progress, stream)
    results = _results_loop(todo) if cluster is None else _results_dask(cluster, todo)
    fell = 0
    try:
        for _run, row in results:
            store.append([row])
            outcome.ran += 1
            outcome.failed += row.get("error") is not None
            fell += row.get("fell") is True
            if on_row is not None:
                on_row(row)
            bar.set_postfix_str(f"done {outcome.ran - outcome.failed} (fell {fell}), failed "
                                f"{outcome.failed}, left {len(todo) - outcome.ran}",
                                refresh=False)  # fmt: skip
            bar.update(1)
            if store.parts_since_compaction >= compact_every:
                store.compact()
    except KeyboardInterrupt:
        outcome.interrupted = True
    finally:
        restore()
        bar.close()
        results.close()
        if cluster is not None:
            cluster.close()
        store.compact()
    outcome.wall_s = time.perf_counter() - t0
    return outcome
