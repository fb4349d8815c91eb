"""``zmpwalk sweep SPEC.toml --out DIR``: a campaign of walks on a Dask cluster.

The spec (docs/guide/campaigns.md) names a base configuration, axes over config keys and pushes;
every combination (or N random samples) is one run. Rows go to ``DIR/results.parquet`` as runs
finish; the same command on the same DIR runs only what is missing. Reports (``summary.json``
and the plots) are written at the end. The work is in :mod:`zmpwalk.campaign`.

Exit status: 0 when every run has a row without error, 1 if some run failed, 2 for a bad spec
or options (nothing runs then), 130 when interrupted (finished rows are kept).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a campaign of walks (axes over config keys, pushes) on a Dask cluster",
        description="Run every walk of a campaign spec (docs/guide/campaigns.md) as a Dask task, "
        "append one row per run to DIR/results.parquet as they finish, and write "
        "DIR/summary.json and the push-survival and tracking plots. Re-running the same "
        "command on the same DIR runs only the missing runs.",
    )
    p.add_argument("spec", metavar="SPEC.toml", help="campaign spec")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (results, report)")
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes (default: one per core; 0: no Dask, run in this process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="use an existing Dask cluster, e.g. tcp://10.0.0.5:8786 (instead of local workers)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-report", action="store_true", help="skip summary.json and the plots")
    p.add_argument("--dry-run", action="store_true", help="check the spec, count the runs, stop")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from zmpwalk.campaign.runner import run_sweep
    from zmpwalk.campaign.spec import load_spec

    if args.workers is not None and args.workers < 0:
        raise ValueError(f"--workers must be >= 0, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise ValueError("--workers and --scheduler exclude each other (the cluster has its own)")
    spec = load_spec(args.spec)
    if args.dry_run:
        print(f"sweep: {args.spec} is valid: {len(spec.runs)} runs over "
              f"{', '.join(spec.axis_names) or 'no axes'}")  # fmt: skip
        return 0
    outcome = run_sweep(spec, Path(args.out), workers=args.workers, scheduler=args.scheduler,
                        progress=not args.no_progress, stream=sys.stderr)  # fmt: skip
    if not args.no_report:
        from zmpwalk.campaign.report import write_report

        files = write_report(spec, Path(args.out))
        print(f"sweep: report in {args.out}/: {' '.join(files)}")
    print(
        f"sweep: {outcome.total} runs; {outcome.already_done} were done before, {outcome.ran} "
        f"ran now ({outcome.failed} failed) in {outcome.wall_s:.1f} s"
    )
    if outcome.interrupted:
        print("sweep: interrupted; the finished rows are kept: run the same command to resume",
              file=sys.stderr)  # fmt: skip
        return 130
    return 1 if outcome.failed else 0
