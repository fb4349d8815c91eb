"""Driver of ``tests/test_kill.py`` (not a test): imports zmpwalk and MuJoCo once, then for each
trial forks a child that runs ``zmpwalk walk`` (``zmpwalk.cli.main``, exactly the CLI's code
path) into a folder holding an earlier run, kills it with the given signal at a random moment
after it claimed the folder, and reports the exit statuses as JSON on stdout.

Usage: ``python kill_driver.py SIGNUM TRIALS ROOT SEED MAX_ROWS``.
"""

import json
import os
import random
import sys
import time
import traceback
from pathlib import Path

ARGV = ["walk", "--steps", "30", "--no-progress", "--no-plots", "--sensors", "ideal",
        "--overwrite"]  # fmt: skip


def stale_run(folder: Path) -> None:
    """An earlier run's files: what --overwrite must remove and nothing may leave behind."""
    folder.mkdir(parents=True)
    (folder / "metrics.json").write_text(json.dumps({"outcome": "completed", "stale": True}))
    (folder / "log.csv").write_text("t\n0\n")


def child(folder: Path, err: Path) -> None:
    from zmpwalk.cli import main

    code = 98
    try:
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - the child ends by os._exit
        sys.stderr = open(err, "w", buffering=1)  # noqa: SIM115
        os.dup2(sys.stderr.fileno(), 2)
        code = main([*ARGV, "--out", str(folder)])
    except BaseException:  # noqa: B036 - report anything, then leave without Python's exit
        traceback.print_exc()
    finally:
        sys.stderr.flush()
        os._exit(code)


def _logged_rows(folder: Path) -> int:
    try:
        with open(folder / "log.csv", "rb") as f:
            return max(f.read().count(b"\n") - 1, 0)
    except FileNotFoundError:
        return 0


def trial(folder: Path, err: Path, signum: int, rows: int) -> int:
    """Run one walk and kill it once its log holds ``rows`` rows (the log is flushed every 50:
    the kill lands within half a second of simulated time after that, on any machine)."""
    stale_run(folder)
    pid = os.fork()
    if pid == 0:
        child(folder, err)
    deadline = time.monotonic() + 60
    while (folder / "metrics.json").exists() and time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        time.sleep(0.005)
    while rows > 0 and _logged_rows(folder) < rows and time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        time.sleep(0.002)
    try:
        os.kill(pid, signum)
    except ProcessLookupError:
        pass
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status)


def run() -> None:
    signum, trials, root = int(sys.argv[1]), int(sys.argv[2]), Path(sys.argv[3])
    rng = random.Random(int(sys.argv[4]))
    max_rows = int(sys.argv[5])
    import zmpwalk.cli  # noqa: F401 - everything a walk imports, once, before the forks
    import zmpwalk.engine.checks  # noqa: F401
    import zmpwalk.engine.run  # noqa: F401
    import zmpwalk.sim.mujoco.robot  # noqa: F401

    results = []
    for i in range(trials):
        folder, err = root / f"run{i:02d}", root / f"run{i:02d}.err"
        rows = rng.randrange(0, max_rows + 1)
        code = trial(folder, err, signum, rows)
        results.append({"folder": str(folder), "code": code, "rows": rows,
                        "stderr": err.read_text() if err.exists() else ""})  # fmt: skip
    print(json.dumps(results))


if __name__ == "__main__":
    run()
