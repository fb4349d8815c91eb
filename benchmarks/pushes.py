"""Pushes on the walking NAO: which 0.1 s torso pushes a 0.14 m/s walk survives.

For each controller, direction (forward, backward, left, right) and phase of the pushed step
(start of single support, middle of single support, the double support after it) the walk
(default configuration, realistic sensors, seed 0 unless ``--seed``, 10 steps) is pushed once
with the target impulse (2.5 N s forward/backward, 2.2 N s sideways); if it
survives, once more with ``--step`` more, otherwise with ``--step`` less. Writes
``benchmarks/pushes.json`` and a Markdown table of the largest impulse survived (``<x`` = fell
at every impulse tried, the smallest being ``x``). About 1 minute per controller and direction
on 2 cores::

    .venv/bin/python benchmarks/pushes.py [--controllers preview lmpc-constrained]
        [--feedback-gain 0] [--no-balance] [--directions forward left] [--config F.toml]
        [--seed 1]

``--config`` starts from a TOML file's configuration (as ``zmpwalk walk --config``; the
controller, speed and steps are still set here) to measure a variant.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from zmpwalk.config import Config, config_from_mapping, config_to_mapping, load_config
from zmpwalk.engine.run import run_walk
from zmpwalk.gait.plan import FootstepPlanner
from zmpwalk.nao.disturbances import Push

DIRECTIONS = {"forward": (1, 0), "backward": (-1, 0), "left": (0, 1), "right": (0, -1)}
TARGET = {"forward": 2.5, "backward": 2.5, "left": 2.2, "right": 2.2}  # N s
PUSHED_STEP = 4  # the fifth step: the walk is in its stride
DURATION = 0.1


def phase_times(cfg: Config) -> dict[str, float]:
    """Start times [s] of the pushes at the three phases of the pushed step."""
    eng = cfg.engine
    plan = FootstepPlanner(cfg.gait, eng.steps, (eng.speed, eng.lateral, eng.turn), ts=cfg.model.ts)
    step = plan.plan.steps[PUSHED_STEP]
    ts = cfg.model.ts
    return {
        "single support start": step.ss_begin * ts + 0.02,
        "single support middle": 0.5 * (step.ss_begin + step.ss_end) * ts - 0.5 * DURATION,
        "double support": step.ss_end * ts,
    }


def pushed_walk(cfg: Config, t: float, direction: str, impulse: float) -> dict:
    dx, dy = DIRECTIONS[direction]
    force = impulse / DURATION
    push = Push(start=t, duration=DURATION, force=(dx * force, dy * force, 0.0))
    with tempfile.TemporaryDirectory() as tmp:
        return run_walk(cfg, Path(tmp), pushes=[push], progress=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", nargs="+", default=["lmpc-constrained", "preview"])
    ap.add_argument("--directions", nargs="+", default=list(DIRECTIONS), choices=list(DIRECTIONS))
    ap.add_argument("--feedback-gain", type=float, default=None, help="engine.feedback_gain")
    ap.add_argument(
        "--no-balance",
        action="store_true",
        help="the previous default for comparison: no balance layer, feedback_gain 0.05",
    )
    ap.add_argument("--step", type=float, default=0.5, help="impulse increment [N s]")
    ap.add_argument("--config", default=None, help="TOML configuration to start from")
    ap.add_argument("--seed", type=int, default=None, help="sensors.seed (default: the config's)")
    ap.add_argument("--out", default="benchmarks/pushes.json")
    args = ap.parse_args(argv)
    results = []
    for controller in args.controllers:
        data = config_to_mapping(load_config(args.config) if args.config else Config())
        data["engine"].update(controller=controller, speed=0.14, steps=10)
        if args.no_balance:
            data["balance"]["enabled"] = False
            data["engine"]["feedback_gain"] = 0.05
        if args.feedback_gain is not None:
            data["engine"]["feedback_gain"] = args.feedback_gain
        if args.seed is not None:
            data["sensors"]["seed"] = args.seed
        cfg = config_from_mapping(data)
        for direction in args.directions:
            for phase, t in phase_times(cfg).items():
                tried = {}
                impulse = TARGET[direction]
                m = pushed_walk(cfg, t, direction, impulse)
                tried[impulse] = not m["fell"]
                nxt = impulse + args.step if tried[impulse] else impulse - args.step
                m2 = pushed_walk(cfg, t, direction, nxt)
                tried[round(nxt, 3)] = not m2["fell"]
                survived = [i for i, ok in tried.items() if ok]
                best = max(survived) if survived else None
                row = {"controller": controller, "direction": direction, "phase": phase,
                       "push_start_s": t, "tried": {str(k): v for k, v in tried.items()},
                       "largest_survived_Ns": best, "target_Ns": TARGET[direction],
                       "target_survived": tried[TARGET[direction]],
                       "feedback_gain": cfg.engine.feedback_gain,
                       "balance": cfg.balance.enabled}  # fmt: skip
                results.append(row)
                Path(args.out).write_text(json.dumps(results, indent=1) + "\n")
                print(f"{controller} {direction} {phase}: {tried}", file=sys.stderr)
    print(
        "| controller | direction | phase | target [N s] | target survived "
        "| largest survived [N s] |"
    )
    print("|---|---|---|---|---|---|")
    for r in results:
        best = r["largest_survived_Ns"]
        low = min(float(k) for k in r["tried"])
        text = f"{best:.1f}" if best is not None else f"<{low:.1f}"
        print(f"| {r['controller']} | {r['direction']} | {r['phase']} | {r['target_Ns']} | "
              f"{'yes' if r['target_survived'] else 'no'} | {text} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
