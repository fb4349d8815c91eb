"""The acceptance walks at the NAO v6 period (12 ms) next to the 10 ms defaults, on the simulator.

Every design at 12 ms is :func:`zmpwalk.engine.period.retime` of the defaults (the same as
``configs/nao-v6-12ms.toml``). Writes ``benchmarks/walks_12ms.json`` and a Markdown table on
stdout (in docs/guide/real-nao.md); run folders under ``runs/walks_12ms/``. About 2 minutes on
2 cores::

    .venv/bin/python benchmarks/walks_12ms.py [--seeds 0 1 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from zmpwalk.config import Config
from zmpwalk.engine.period import retime
from zmpwalk.engine.run import run_walk

CASES = [
    ("lmpc-constrained 0.14 m/s, 30 steps", {"speed": 0.14, "steps": 30}),
    ("lmpc-constrained 0.21 m/s, 30 steps", {"speed": 0.21, "steps": 30}),
    ("lmpc-constrained sideways 0.05 m/s, 20 steps", {"speed": 0.0, "lateral": 0.05, "steps": 20}),
    ("lmpc-constrained turning 0.3 rad/s, 20 steps", {"speed": 0.0, "turn": 0.3, "steps": 20}),
    ("preview 0.14 m/s, 30 steps", {"controller": "preview", "speed": 0.14, "steps": 30}),
]
KEYS = ("fell", "fall_time_s", "steps_completed", "steps_planned", "mean_speed_mps",
        "zmp_rmse_m", "max_abs_jerk", "engine_tick_us")  # fmt: skip


def _config(period: float, engine: dict, seed: int) -> Config:
    cfg = retime(Config(), period)
    return dataclasses.replace(
        cfg,
        engine=dataclasses.replace(cfg.engine, **engine),
        sensors=dataclasses.replace(cfg.sensors, seed=seed),
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--periods", type=float, nargs="+", default=[0.012, 0.01])
    ap.add_argument("--out", default="benchmarks/walks_12ms.json")
    args = ap.parse_args(argv)
    results = []
    for name, engine in CASES:
        for period in args.periods:
            for seed in args.seeds:
                folder = Path("runs/walks_12ms") / f"{len(results):03d}"
                m = run_walk(_config(period, engine, seed), folder, progress=False)
                results.append({"case": name, "period_s": period, "seed": seed,
                                **{k: m.get(k) for k in KEYS}})  # fmt: skip
                Path(args.out).write_text(json.dumps(results, indent=1) + "\n")
                print(f"{name} {period * 1e3:.0f} ms seed {seed}: fell {m['fell']} "
                      f"steps {m['steps_completed']}", file=sys.stderr)  # fmt: skip
    print("| case | period | seeds fallen | steps | mean speed [m/s] | ZMP RMSE x / y [mm] "
          "| engine tick median [us] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for name, _ in CASES:
        for period in args.periods:
            rows = [r for r in results if r["case"] == name and r["period_s"] == period]

            def avg(get, rows=rows):
                vals = [v for v in map(get, rows) if v is not None]
                return sum(vals) / len(vals) if vals else float("nan")

            print(f"| {name} | {period * 1e3:.0f} ms | {sum(r['fell'] for r in rows)}/{len(rows)} "
                  f"| {avg(lambda r: r['steps_completed']):.1f} "
                  f"| {avg(lambda r: r['mean_speed_mps']):.3f} "
                  f"| {1e3 * avg(lambda r: r['zmp_rmse_m']['x']):.1f} / "
                  f"{1e3 * avg(lambda r: r['zmp_rmse_m']['y']):.1f} "
                  f"| {avg(lambda r: r['engine_tick_us']['median']):.0f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
