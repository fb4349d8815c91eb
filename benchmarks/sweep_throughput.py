"""Campaign throughput on this machine: runs per minute, plain loop vs Dask with 1 and 2 workers.

Takes ``--runs N`` runs drawn (fixed seed) from a campaign spec (default: the push campaign,
benchmarks/push_campaign.toml) and runs the same runs three ways, each into a fresh folder:

- ``loop``: :func:`zmpwalk.campaign.task.run_task` in a plain loop in this process (what a
  hand-written script would do; rows stored the same way);
- ``dask-1`` / ``dask-2``: ``zmpwalk sweep`` on a LocalCluster of 1 / 2 single-threaded
  worker processes (cluster start-up and shutdown included).

Also times a LocalCluster start-up and shutdown alone. Writes ``benchmarks/sweep_throughput.json``
and prints a Markdown table (quoted in docs/guide/campaigns.md)::

    .venv/bin/python benchmarks/sweep_throughput.py [--runs 16]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import random
import resource
import sys
import tempfile
import time
from pathlib import Path

from zmpwalk.campaign import load_spec, run_sweep
from zmpwalk.campaign.store import read_results


def _cluster_startup(n: int) -> float:
    import logging

    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, dashboard_address=None,
                           silence_logs=logging.ERROR)  # fmt: skip
    client = Client(cluster)
    client.close()
    cluster.close()
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default="benchmarks/push_campaign.toml")
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--out", default="benchmarks/sweep_throughput.json")
    args = ap.parse_args(argv)
    spec = load_spec(args.spec)
    spec.runs = random.Random(0).sample(spec.runs, min(args.runs, len(spec.runs)))
    results = {"machine": {"cpu": platform.processor() or platform.machine(),
                           "python": platform.python_version()},
               "spec": args.spec, "runs": len(spec.runs), "modes": {}}  # fmt: skip
    results["load_average_before"] = os.getloadavg()
    for mode, workers in (("loop", 0), ("dask-1", 1), ("dask-2", 2)):
        with tempfile.TemporaryDirectory(prefix="zmpwalk-throughput-") as tmp:
            t0 = time.perf_counter()
            outcome = run_sweep(spec, tmp, workers=workers, progress=False, stream=io.StringIO())
            wall = time.perf_counter() - t0
            table = read_results(tmp)
        task = table["task_wall_s"].astype(float)
        results["modes"][mode] = {
            "workers": workers, "wall_s": wall, "runs_per_min": 60 * len(spec.runs) / wall,
            "failed": outcome.failed, "task_wall_s_mean": float(task.mean()),
            "task_wall_s_sum": float(task.sum()), "fell": int(table["fell"].sum()),
        }  # fmt: skip
        print(f"{mode}: {wall:.1f} s for {len(spec.runs)} runs", file=sys.stderr)
    results["load_average_after"] = os.getloadavg()
    results["cluster_startup_s"] = {str(n): _cluster_startup(n) for n in (1, 2)}
    # peak memory of this process, which ran the loop's walks (ru_maxrss: KiB on Linux)
    results["loop_peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    Path(args.out).write_text(json.dumps(results, indent=1) + "\n")
    loop = results["modes"]["loop"]
    print(f"{len(spec.runs)} runs of {args.spec} (random sample, seed 0)\n")
    print("| mode | workers | wall [s] | runs / min | mean task time [s] | vs loop |")
    print("|---|---:|---:|---:|---:|---:|")
    for mode, r in results["modes"].items():
        print(f"| {mode} | {r['workers']} | {r['wall_s']:.1f} | {r['runs_per_min']:.1f} | "
              f"{r['task_wall_s_mean']:.2f} | {loop['wall_s'] / r['wall_s']:.2f}x |")  # fmt: skip
    start = results["cluster_startup_s"]
    print(f"\nLocalCluster start + shutdown: {start['1']:.1f} s (1 worker), "
          f"{start['2']:.1f} s (2 workers); loop process peak RSS "
          f"{results['loop_peak_rss_mib']:.0f} MiB; load average before / after "
          f"{results['load_average_before'][0]:.1f} / {results['load_average_after'][0]:.1f} "
          "(1 min; the machine is shared)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
