"""``zmpwalk figures --out DIR``: the paper's figures as PNGs plus ``figures.json``."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time

from zmpwalk.engine.harness import atomic_path, make_out_dir
from zmpwalk.figures import FIGURES


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "figures",
        help="make the paper's figures from zmpwalk's own runs",
        description="Write the paper's figures as PNG files and the numbers behind them as "
        "DIR/figures.json (rewritten after every figure, so an interrupted run keeps its results). "
        f"Figures: {', '.join(FIGURES)}. Exit status: 0 done, 2 bad option, 4 output not "
        "writable, 130/143 interrupted.",
    )
    p.add_argument(
        "--out", default="figures", metavar="DIR", help="output folder (default: figures)"
    )
    p.add_argument(
        "--only",
        metavar="NAMES",
        help=f"comma-separated subset of: {', '.join(FIGURES)}",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    names = list(FIGURES)
    if args.only is not None:
        names = [n.strip() for n in args.only.split(",") if n.strip()]
        if not names:
            raise ValueError(
                f"--only {args.only!r} names no figure (comma-separated, from: "
                f"{', '.join(FIGURES)})"
            )
        unknown = [n for n in names if n not in FIGURES]
        if unknown:
            raise ValueError(
                f"--only: unknown figure {unknown[0]!r} (allowed: {', '.join(FIGURES)})"
            )
    out = make_out_dir(args.out)
    summary_path = out / "figures.json"
    summary: dict = {}
    if summary_path.exists():
        try:
            summary = json.loads(summary_path.read_text())
        except json.JSONDecodeError:
            summary = {}
    for i, name in enumerate(names, 1):
        t0 = time.perf_counter()
        print(f"[{i}/{len(names)}] {name} ...", end=" ", flush=True, file=sys.stderr)
        module = importlib.import_module(FIGURES[name])
        summary[name] = module.make(out)
        with atomic_path(summary_path) as tmp:  # never a half-written figures.json
            tmp.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
        print(
            f"done in {time.perf_counter() - t0:.1f} s -> {out / (name + '.png')}", file=sys.stderr
        )
    print(f"wrote {summary_path}")
    return 0
