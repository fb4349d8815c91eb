"""Killing a 30-step walk at random moments leaves a consistent folder (issue 16).

20 trials each of SIGINT, SIGTERM and SIGKILL, four walks at a time, each killed at a random
moment within its first seconds after it claimed its folder (the folder of an earlier run,
taken over with --overwrite). After SIGINT/SIGTERM ``metrics.json`` is complete and says
``interrupted`` with the true number of steps (those landed before the last logged tick), the
exit status is 130/143; after SIGKILL ``log.csv`` parses to its last complete row and the
earlier run's ``metrics.json`` is gone.
"""

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from zmpwalk.config import Config
from zmpwalk.engine.runlog import read_log
from zmpwalk.gait.plan import FootstepPlanner

TRIALS = 20
PARALLEL = 4
MAX_DELAY_S = 2.0
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "MPLBACKEND": "Agg"}
ARGV = ["walk", "--steps", "30", "--no-progress", "--no-plots", "--sensors", "ideal",
        "--overwrite"]  # fmt: skip


def _landings() -> list[float]:
    cfg = Config()
    e = cfg.engine
    plan = FootstepPlanner(cfg.gait, 30, (e.speed, e.lateral, e.turn), ts=cfg.model.ts).plan
    return [s.ss_end * cfg.model.ts for s in plan.steps]


def _stale_run(folder: Path) -> None:
    folder.mkdir(parents=True)
    (folder / "metrics.json").write_text(json.dumps({"outcome": "completed", "stale": True}))
    (folder / "log.csv").write_text("t\n0\n")


def _start(folder: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "zmpwalk.cli", *ARGV, "--out", str(folder)],
        env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def _claimed(folder: Path) -> bool:
    """The run took the folder over: the stale files are gone (the new log may exist)."""
    return not (folder / "metrics.json").exists()


def _kill_when_claimed(proc, folder: Path, sig: int, delay: float) -> None:
    deadline = time.monotonic() + 60
    while not _claimed(folder) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(delay)
    if proc.poll() is None:
        proc.send_signal(sig)


def _check(folder: Path, proc: subprocess.Popen, sig: int, err: str, landings) -> None:
    assert "Traceback" not in err, err
    log_path = folder / "log.csv"
    log = read_log(log_path) if log_path.exists() else {"t": [], "t_truth": []}
    lines = log_path.read_text().splitlines() if log_path.exists() else []
    if lines:
        width = len(lines[0].split(","))
        complete = [line for line in lines[1:] if len(line.split(",")) == width]
        assert len(log["t"]) == len(complete) >= len(lines) - 2  # at most the last row cut
    if sig == signal.SIGKILL:
        if (folder / "metrics.json").exists():  # only if the walk ended before the kill
            assert "stale" not in json.loads((folder / "metrics.json").read_text())
        return
    m = json.loads((folder / "metrics.json").read_text())
    assert "stale" not in m
    t_end = float(log["t_truth"][-1]) if len(log["t"]) else 0.0
    true_steps = sum(1 for t in landings if t <= t_end + 1e-9)
    if m["outcome"] == "completed":  # the kill came after the walk ended
        assert m["steps_completed"] == 30
        return
    assert m["outcome"] == "interrupted", m.get("error")
    assert proc.returncode == 128 + sig
    assert m["interrupted_by"] == signal.Signals(sig).name
    assert m["steps_completed"] == true_steps and m["ticks"] == len(log["t"])


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_a_killed_walk_leaves_a_consistent_folder(tmp_path, sig):
    rng = random.Random(1600 + int(sig))
    landings = _landings()
    trials = [(tmp_path / f"run{i:02d}", rng.uniform(0.0, MAX_DELAY_S)) for i in range(TRIALS)]
    for batch in range(0, TRIALS, PARALLEL):
        running = []
        for folder, delay in trials[batch : batch + PARALLEL]:
            _stale_run(folder)
            running.append((folder, delay, _start(folder)))
        for folder, delay, proc in running:
            _kill_when_claimed(proc, folder, sig, delay)
        for folder, _delay, proc in running:
            _, err = proc.communicate(timeout=120)
            _check(folder, proc, sig, err, landings)
