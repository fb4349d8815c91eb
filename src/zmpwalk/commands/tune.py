"""``zmpwalk tune SPEC.toml --out DIR``: search config keys over batches of walks, prove the
best on walks the search did not see.

The spec (docs/tuning.md) names the keys and ranges to search, the objectives and constraints
(statistics of the walks' metrics), and the search and proof batches (each like a ``zmpwalk
sweep`` spec). Each trial runs its batch as Dask tasks; the study lives in ``DIR/study.journal``
and the same command continues it. The work is in :mod:`zmpwalk.tune`.

Exit status: 0 when the study has its trials and a chosen configuration, 1 when no trial met
the constraints, 2 for a bad spec or options (nothing runs then), 130/143 when interrupted
(finished trials are kept).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "tune",
        help="search config keys (Optuna) over batches of walks on a Dask cluster",
        description="Run an Optuna study over the config keys and ranges of a tuning spec "
        "(docs/tuning.md): each trial runs the spec's search walks as Dask tasks and is scored "
        "on their metrics; the chosen configuration and the base one are then run on the "
        "held-out proof walks. Writes DIR/best.toml, DIR/trials.parquet, the plots and "
        "DIR/summary.json; the same command on the same DIR continues the study.",
    )
    p.add_argument("spec", metavar="SPEC.toml", help="tuning spec")
    p.add_argument("--out", metavar="DIR", required=True, help="study folder (kept, resumable)")
    p.add_argument(
        "--trials",
        type=int,
        metavar="N",
        help="finished trials the study should have (default: the spec's "
        "study.trials); a larger N on the same DIR runs only the new ones",
    )
    p.add_argument(
        "--workers", type=int, metavar="N", help="local worker processes (default: one per core)"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="use an existing Dask cluster, e.g. tcp://10.0.0.5:8786",
    )
    p.add_argument(
        "--no-proof", action="store_true", help="skip the held-out runs (the report without them)"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--dry-run", action="store_true", help="check the spec, count walks, stop")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from zmpwalk.tune import load_tune_spec, run_tune

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise ValueError("--workers and --scheduler exclude each other (the cluster has its own)")
    if args.trials is not None and args.trials < 1:
        raise ValueError(f"--trials must be >= 1, got {args.trials}")
    spec = load_tune_spec(args.spec)
    walks = {name: len(b.runs) for name, b in spec.search_runs.items()}
    if args.dry_run:
        proof = {name: len(b.runs) for name, b in
                 spec.batches(_base(spec), "proof").items()}  # fmt: skip
        print(
            f"tune: {args.spec} is valid: {len(spec.params)} keys, "
            f"{len(spec.objectives)} objective(s), {len(spec.constraints)} constraint(s); "
            f"{sum(walks.values())} search walks per trial "
            f"({', '.join(f'{k} {v}' for k, v in walks.items())}), "
            f"{sum(proof.values())} proof walks per configuration; sampler {spec.sampler}"
        )
        return 0
    outcome = run_tune(spec, Path(args.out), trials=args.trials, workers=args.workers,
                       scheduler=args.scheduler, progress=not args.no_progress,
                       stream=sys.stderr, proof=not args.no_proof)  # fmt: skip
    print(
        f"tune: {outcome.ran} trials ran now ({outcome.complete} complete, {outcome.pruned} "
        f"pruned, {outcome.failed} failed), {outcome.done_before} were done before; "
        f"{outcome.walks_run} walks run, {outcome.walks_reused} reused, "
        f"{outcome.wall_s:.1f} s"
    )
    if outcome.interrupted:
        print(
            "tune: interrupted; the finished trials are kept: run the same command to continue",
            file=sys.stderr,
        )
        return outcome.exit_code
    import json

    summary = json.loads((Path(args.out) / "summary.json").read_text())
    best = summary.get("best")
    if best is None:
        print("tune: no complete trial met the constraints; no best.toml", file=sys.stderr)
        return 1
    print(
        f"tune: best trial {best['trial']}: "
        + ", ".join(f"{k} = {v:.4g}" for k, v in best["values"].items())
        + f"; {args.out}/best.toml"
    )
    proof = summary.get("proof")
    if proof:
        for o in spec.objectives:
            b, d = proof["best"]["objectives"][o.name], proof["defaults"]["objectives"][o.name]
            print(f"tune: held out, {o.name}: best {_fmt(b)} vs base configuration {_fmt(d)}")
        for batch, pair in proof["paired"].items():
            print(f"tune: held out, {batch}: {pair['gained']} walks gained, {pair['lost']} lost")
    return 0


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def _base(spec):
    from zmpwalk.config import config_from_mapping

    return config_from_mapping(spec.base)
