"""Killing a 30-step walk at random moments leaves a consistent folder.

20 trials each of SIGINT, SIGTERM and SIGKILL (``tests/kill_driver.py`` forks each walk from a
process that imported zmpwalk once, so a trial costs the walk, not the interpreter's start; the
three signals run side by side). Each walk takes over the folder of an earlier run
(``--overwrite``) and is killed once its log holds a random number of rows (0-1100 of the
1254 ticks: mid-walk on a slow or a fast machine). After
SIGINT/SIGTERM ``metrics.json`` is complete and says ``interrupted`` with the true number of
steps (those landed before the last logged tick) and the exit status is 130/143; after SIGKILL
``log.csv`` parses to its last complete row and the earlier run's ``metrics.json`` is gone.
"""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from zmpwalk.config import Config
from zmpwalk.engine.runlog import read_log
from zmpwalk.gait.plan import FootstepPlanner

TRIALS = 20
MAX_ROWS = 1100  # of the walk's 1254 ticks: the kill lands mid-walk however fast the machine
DRIVER = Path(__file__).with_name("kill_driver.py")
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "MPLBACKEND": "Agg"}


def _landings() -> list[float]:
    cfg = Config()
    e = cfg.engine
    plan = FootstepPlanner(cfg.gait, 30, (e.speed, e.lateral, e.turn), ts=cfg.model.ts).plan
    return [s.ss_end * cfg.model.ts for s in plan.steps]


def _check(trial: dict, sig: int, landings) -> str:
    """Check one killed walk's folder; returns its outcome ("" after SIGKILL)."""
    folder, code, err = Path(trial["folder"]), trial["code"], trial["stderr"]
    assert "Traceback" not in err, err
    log_path = folder / "log.csv"
    lines = log_path.read_text().splitlines() if log_path.exists() else []
    log = read_log(log_path) if lines else {"t": [], "t_truth": []}
    if lines:
        width = len(lines[0].split(","))
        complete = [line for line in lines[1:] if len(line.split(",")) == width]
        assert len(log["t"]) == len(complete) >= len(lines) - 2  # at most the last row cut
    if sig == signal.SIGKILL:
        assert code == -signal.SIGKILL or code == 0
        if (folder / "metrics.json").exists():  # only if the walk ended before the kill
            assert "stale" not in json.loads((folder / "metrics.json").read_text())
        return ""
    m = json.loads((folder / "metrics.json").read_text())
    assert "stale" not in m
    if m["outcome"] == "completed":  # the kill came after the walk ended
        assert m["steps_completed"] == 30
        return "completed"
    assert m["outcome"] == "interrupted", m.get("error")
    assert code == 128 + sig, err
    assert m["interrupted_by"] == signal.Signals(sig).name
    t_end = float(log["t_truth"][-1]) if len(log["t"]) else 0.0
    assert m["steps_completed"] == sum(1 for t in landings if t <= t_end + 1e-9)
    assert m["ticks"] == len(log["t"])
    return "interrupted"


@pytest.mark.slow
def test_killed_walks_leave_consistent_folders(tmp_path):
    signals = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)
    drivers = {}
    for sig in signals:
        root = tmp_path / signal.Signals(sig).name
        root.mkdir()
        cmd = [sys.executable, str(DRIVER), str(int(sig)), str(TRIALS), str(root),
               str(1600 + int(sig)), str(MAX_ROWS)]  # fmt: skip
        drivers[sig] = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, text=True)
    landings = _landings()
    for sig, proc in drivers.items():
        out, _ = proc.communicate(timeout=600)
        assert proc.returncode == 0
        trials = json.loads(out)
        assert len(trials) == TRIALS
        outcomes = [_check(t, sig, landings) for t in trials]
        if sig != signal.SIGKILL:
            assert outcomes.count("interrupted") >= TRIALS // 2  # most kills land mid-walk
