"""Bounded ticks however long the walk: the engine tick and the memory of long walks.

Walks of 30, 300 and 3000 steps at 0.21 m/s and an open-ended walk on a 10-minute random command
schedule (a new command every 1-4 s, ``zmpwalk.bench.engine.random_schedule``), each as its own
``zmpwalk walk --no-plots`` process (default configuration, realistic sensors,
``engine.max_duration_s`` 3600 s so that no walk is stopped early): per walk the
engine tick (``tick_us`` of its ``log.csv``: median, p99, p99.9, max), the ticks at the first
tick of each single support (the re-anchoring), the deadline misses against the 10 ms period
and the process's peak resident memory. Ratios are to the 30-step walk of the same run (this
machine is shared: absolute times vary 2-5x from day to day). Writes
``benchmarks/long_walks.json`` and prints a Markdown table::

    .venv/bin/python benchmarks/long_walks.py [--steps 30 300 3000] [--schedule-s 600]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from zmpwalk.bench.engine import random_schedule


def _walk(args: list[str], out: Path) -> dict:
    """One ``zmpwalk walk`` process: its metrics, its log's tick statistics, its peak RSS."""
    cmd = [sys.executable, "-m", "zmpwalk", "walk", *args, "--out", str(out), "--overwrite",
           "--no-plots", "--no-progress"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read()
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {err[-500:]}")
    metrics = json.loads((out / "metrics.json").read_text())
    log = pd.read_csv(out / "log.csv", usecols=["tick_us", "phase"])
    tick, phase = log["tick_us"].to_numpy(), log["phase"].to_numpy()
    change = np.r_[False, (phase[1:] != 0) & (phase[:-1] == 0)]
    q = np.percentile(tick, (50, 99, 99.9))
    return {
        "ticks": int(len(tick)), "steps": metrics["steps_completed"], "fell": metrics["fell"],
        "median_us": float(q[0]), "p99_us": float(q[1]), "p999_us": float(q[2]),
        "max_us": float(tick.max()), "max_over_median": float(tick.max() / q[0]),
        "support_change_median_us": float(np.median(tick[change])) if change.any() else None,
        "support_change_max_us": float(tick[change].max()) if change.any() else None,
        "deadline_misses": metrics["deadline_misses"],
        "peak_rss_mb": usage.ru_maxrss / 1024.0,
        "realtime_factor": metrics["realtime_factor"],
    }  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, nargs="+", default=[30, 300, 3000])
    ap.add_argument("--schedule-s", type=float, default=600.0)
    ap.add_argument("--out", default="benchmarks/long_walks.json")
    args = ap.parse_args(argv)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        long = tmp / "long.toml"  # a walk may last an hour (the default stops one at 120 s)
        long.write_text("[engine]\nmax_duration_s = 3600.0\n")
        for n in args.steps:
            print(f"walking {n} steps at 0.21 m/s", file=sys.stderr, flush=True)
            rows[f"{n} steps"] = _walk(["--steps", str(n), "--speed", "0.21", "--config",
                                        str(long)], tmp / f"w{n}")  # fmt: skip
        if args.schedule_s > 0:
            path = tmp / "schedule.csv"
            with path.open("w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["t", "vx", "vy", "wz"])
                for t, cmd in random_schedule(args.schedule_s, seed=0):
                    w.writerow([f"{t:.2f}", *cmd])
            print(f"walking a {args.schedule_s:g} s command schedule", file=sys.stderr, flush=True)
            rows[f"{args.schedule_s:g} s schedule"] = _walk(
                ["--commands", str(path), "--config", str(long)], tmp / "schedule")
    base = rows[f"{args.steps[0]} steps"]
    for r in rows.values():
        r["median_ratio"] = r["median_us"] / base["median_us"]
        r["p99_ratio"] = r["p99_us"] / base["p99_us"]
        r["rss_over_first_mb"] = r["peak_rss_mb"] - base["peak_rss_mb"]
    Path(args.out).write_text(json.dumps(rows, indent=1) + "\n")
    print("| walk | ticks | median / p99 / p99.9 / max [us] | vs first walk (median, p99) | "
          "max / median | at the change of support (median / max) [us] | deadline misses | "
          "peak RSS [MB] (vs first) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        sc = r["support_change_median_us"], r["support_change_max_us"]
        print(f"| {name} | {r['ticks']} | {r['median_us']:.0f} / {r['p99_us']:.0f} / "
              f"{r['p999_us']:.0f} / {r['max_us']:.0f} | {r['median_ratio']:.2f}, "
              f"{r['p99_ratio']:.2f} | {r['max_over_median']:.1f} | "
              f"{sc[0]:.0f} / {sc[1]:.0f} | {r['deadline_misses']} | "
              f"{r['peak_rss_mb']:.0f} ({r['rss_over_first_mb']:+.0f}) |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
