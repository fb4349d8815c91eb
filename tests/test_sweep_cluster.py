"""``zmpwalk sweep`` on a real distributed.LocalCluster (loopback, 2 worker processes): one row
per run with the metrics of the same walk run by ``zmpwalk walk``, resuming runs nothing, a
worker killed mid-sweep loses no finished row and its run is retried."""

from __future__ import annotations

import io
import json
import logging
import os
import signal

import pandas as pd
import pytest

from zmpwalk.campaign import load_spec, read_results, run_sweep
from zmpwalk.campaign.report import write_report
from zmpwalk.campaign.task import flatten_metrics
from zmpwalk.cli import main

pytestmark = pytest.mark.slow

distributed = pytest.importorskip("distributed")

SPEC = """\
[axes]
"engine.steps" = 3
"engine.controller" = ["preview", "lmpc-constrained"]
[pushes]
impulse_ns = [0.5, 2.5]
direction_deg = [{directions}]
phase = "single_mid"
after_s = 0.5
"""
# timing and the cluster-specific entries differ from run to run by nature
TIMING = ("wall_time_s", "realtime_factor", "controller_step_us_median", "controller_step_us_p99",
          "engine_tick_us_median", "engine_tick_us_p99", "engine_tick_us_p999",
          "engine_tick_us_max", "deadline_misses")  # fmt: skip


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  silence_logs=logging.ERROR) as c:  # fmt: skip
        yield c


def _spec(tmp_path, directions: str):
    path = tmp_path / "spec.toml"
    path.write_text(SPEC.format(directions=directions))
    return load_spec(path)


def _walk_metrics(tmp_path, row) -> dict:
    """The same walk by ``zmpwalk walk`` (defaults + controller, steps, push)."""
    out = tmp_path / f"walk-{row['run_key']}"
    push = f"{row['push_start_s']!r},{row['push_fx_n']!r},{row['push_fy_n']!r},0.1"
    argv = ["walk", "--controller", row["engine.controller"], "--steps", "3", "--push", push,
            "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    return json.loads((out / "metrics.json").read_text())


def test_sweep_rows_match_walk_and_resume_runs_nothing(tmp_path, cluster):
    spec = _spec(tmp_path, "90")
    out = tmp_path / "sweep"
    outcome = run_sweep(spec, out, scheduler=cluster.scheduler_address, progress=False,
                        stream=io.StringIO())  # fmt: skip
    assert (outcome.ran, outcome.failed) == (4, 0)
    table = pd.read_parquet(out / "results.parquet")
    assert sorted(table["run_key"]) == sorted(r.key for r in spec.runs)  # one row per run
    assert table["error"].isna().all()
    assert table["worker"].nunique() == 2  # both worker processes took runs
    for _, row in table[table["push.impulse_ns"] == 2.5].iterrows():  # one per controller
        expected = flatten_metrics(_walk_metrics(tmp_path, row))
        for key, value in expected.items():
            if key in TIMING:
                continue
            got = row[key]
            if value is None:
                assert pd.isna(got), key
            else:
                assert got == value, key
    # the same sweep again: nothing runs, nothing changes
    stream = io.StringIO()
    again = run_sweep(spec, out, scheduler=cluster.scheduler_address, progress=False,
                      stream=stream)  # fmt: skip
    assert again.ran == 0 and again.already_done == 4
    assert "nothing to run" in stream.getvalue()
    pd.testing.assert_frame_equal(read_results(out), table)
    files = write_report(spec, out)
    assert "push_survival.png" in files
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 4 and summary["failed"] == 0
    survived = int((~table["fell"]).sum())
    assert summary["survival_rate"] == pytest.approx(survived / 4)


def test_killed_worker_loses_no_row_and_its_run_is_retried(tmp_path, cluster):
    spec = _spec(tmp_path, "0, 180")
    out = tmp_path / "sweep"
    client = distributed.Client(cluster.scheduler_address)
    seen: list[dict] = []
    killed: list[str] = []

    def on_row(row):
        seen.append(row)
        if killed:
            return
        busy = {w: keys for w, keys in client.processing().items() if keys}
        if not busy:
            return
        worker, keys = sorted(busy.items())[0]
        pid = client.run(os.getpid, workers=[worker])[worker]
        killed.append((str(keys[0]).split("-")[2], worker))  # zmpwalk-run-<run key>-<token>
        os.kill(pid, signal.SIGKILL)

    outcome = run_sweep(spec, out, scheduler=cluster.scheduler_address, progress=False,
                        stream=io.StringIO(), on_row=on_row)  # fmt: skip
    client.close()
    assert killed, "no task was running to kill"
    table = read_results(out)
    assert outcome.failed == 0 and table["error"].isna().all()
    assert sorted(table["run_key"]) == sorted(r.key for r in spec.runs)
    key, worker = killed[0]
    # the killed run was retried on a live worker (the restarted one has a new address)
    assert table.set_index("run_key").loc[key, "worker"] != worker
    first = seen[0]  # stored before the kill, still there unchanged
    kept = table.set_index("run_key").loc[first["run_key"]]
    assert kept["zmp_rmse_m_x"] == first["zmp_rmse_m_x"]
    assert kept["worker"] == first["worker"]
