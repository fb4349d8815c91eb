"""One run of a campaign, as a task on a worker: a walk, its metrics as one flat table row.

:func:`run_task` is what the Dask workers execute (it takes and returns plain data). The walk is
:func:`zmpwalk.engine.run.run_walk` exactly as ``zmpwalk walk`` runs it, in a temporary folder,
without the plots (``plots=False``: the metrics do not depend on them; its ``log.csv`` goes
with the temporary folder). An exception of the walk does not fail the task: the row carries
its text in ``error``
(and whatever metrics were written before it).
"""

from __future__ import annotations

import io
import json
import math
import os
import resource
import socket
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["run_task", "flatten_metrics", "row_from_metrics", "SKIPPED_METRICS", "JSON_METRICS"]

# metrics.json entries that are not part of a row: the configuration (the run's axis values and
# run_spec carry it), the worker's temporary folder and file names, the pushes (push_* columns)
SKIPPED_METRICS = ("config", "out_dir", "files", "pushes")
# entries whose keys vary from run to run: stored as JSON text, so the table has one schema
JSON_METRICS = ("qp_status_counts", "qp_statuses", "clipped_commands")


def flatten_metrics(metrics: dict, prefix: str = "") -> dict[str, Any]:
    """Every scalar of a ``metrics.json``, nested keys joined by ``_`` (``zmp_rmse_m_x``)."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if not prefix and key in SKIPPED_METRICS:
            continue
        if name in JSON_METRICS:
            out[name] = None if value is None else json.dumps(value, sort_keys=True)
        elif isinstance(value, dict):
            out.update(flatten_metrics(value, prefix=f"{name}_"))
        elif isinstance(value, (list, tuple)):
            out[name] = json.dumps(value)
        elif isinstance(value, float) and not math.isfinite(value):
            out[name] = None
        else:
            out[name] = value
    return out


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"local:{socket.gethostname()}:{os.getpid()}"


def _version() -> str:
    from zmpwalk import __version__

    return __version__


def row_from_metrics(task: dict, metrics: dict, error: str | None, wall: float, warnings: str):
    """The table row of a run (column meanings in docs/guide/campaigns.md)."""
    push = task.get("push")
    row: dict[str, Any] = {"run_key": task["key"]}
    for name, value in task["axes"].items():
        row[name] = json.dumps(value) if isinstance(value, (list, tuple)) else value
    row.update(
        push_start_s=None if push is None else push["start_s"],
        push_duration_s=None if push is None else push["duration_s"],
        push_fx_n=None if push is None else push["force_n"][0],
        push_fy_n=None if push is None else push["force_n"][1],
    )
    row.update(flatten_metrics(metrics))
    row.update(
        task_wall_s=wall,
        worker=_worker_name(),
        zmpwalk_version=_version(),
        error=error,
        warnings=warnings or None,
        run_spec=json.dumps({"config": task["config"], "push": push}, sort_keys=True),
    )
    return row


def run_task(task: dict) -> dict:
    """Run one walk (``task`` from :meth:`zmpwalk.campaign.spec.RunSpec.task`) -> its row."""
    from zmpwalk.config import config_from_mapping
    from zmpwalk.engine.run import run_walk
    from zmpwalk.nao.disturbances import Push

    t0 = time.perf_counter()
    stream = io.StringIO()
    metrics: dict = {}
    error = None
    with tempfile.TemporaryDirectory(prefix="zmpwalk-sweep-") as tmp:
        try:
            cfg = config_from_mapping(task["config"])
            push = task.get("push")
            pushes = []
            if push is not None:
                pushes = [Push(push["start_s"], push["duration_s"], tuple(push["force_n"]))]
            metrics = run_walk(cfg, tmp, pushes=pushes, progress=False, stream=stream,
                               plots=False)  # fmt: skip
        except Exception as exc:  # noqa: BLE001 - a failed run is a row with its error text
            error = f"{type(exc).__name__}: {exc}"
            written = Path(tmp) / "metrics.json"
            if written.exists():
                metrics = json.loads(written.read_text())
                metrics.pop("error", None)
    warnings = "\n".join(
        line for line in stream.getvalue().splitlines() if not line.startswith("walk ended by")
    )
    row = row_from_metrics(task, metrics, error, time.perf_counter() - t0, warnings)
    # peak resident memory of the worker process so far (Linux: KiB) [MiB]
    row["worker_peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row
