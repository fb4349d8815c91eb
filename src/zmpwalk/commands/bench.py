"""``zmpwalk bench [--quick] [--skip-sim] [--json FILE]``: time the controllers, the QP solvers
and the closed loop in one run, print a table (with each figure's fraction of the 10 ms control
period and the targets met or missed) and optionally write the results as JSON.

See ``docs/guide/benchmarks.md`` for the method and the figures measured on the project's machine.
"""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="benchmark the controllers, QP solvers and the simulated closed loop",
        description="Median, p99 and max time per call of the preview, Laguerre LMPC and "
        "constrained Laguerre LMPC steps (penalty and exact solvers) over a recorded walking run "
        "with pushes, the same QPs handed to daqp, quadprog and osqp, conventional LMPC, one "
        "engine tick and the real-time factor of the simulated NAO.",
    )
    p.add_argument("--quick", action="store_true",
                   help="short run (~30 s or less; for smoke tests), fewer calls")  # fmt: skip
    p.add_argument("--skip-sim", action="store_true",
                   help="skip the closed loop on the simulated NAO (engine tick, real-time factor)")
    p.add_argument("--json", metavar="FILE", help="also write the results to FILE (JSON)")
    p.add_argument("--no-notes", action="store_true", help="print the table without the notes")
    p.add_argument("--markdown", action="store_true",
                   help="print the table and the targets as Markdown "
                   "(for docs/guide/benchmarks.md)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from zmpwalk.bench import FULL, QUICK, format_table, format_targets, run_benchmarks, write_json
    from zmpwalk.bench.report import format_markdown

    report = run_benchmarks(QUICK if args.quick else FULL, skip_sim=args.skip_sim)
    m = report["machine"]
    print(f"zmpwalk bench{' --quick' if args.quick else ''}: {m['cpu']}, {m['cores']} cores, "
          f"Python {m['python']}, numpy {m['numpy']} ({m['blas'].get('name', '?')}); "
          f"{report['duration_s']:.0f} s")  # fmt: skip
    print(f"scenario: {report['scenario']}")
    print()
    if args.markdown:
        print(format_markdown(report))
    else:
        print(format_table(report, notes=not args.no_notes))
        print()
        print(format_targets(report))
    if args.json:
        path = write_json(report, args.json)
        print(f"wrote {path}", file=sys.stderr)
    return 0
