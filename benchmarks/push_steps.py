"""Pushes at every step of a longer walk: how far one cell of ``benchmarks/pushes.py`` generalises.

``pushes.py`` pushes the fifth step of a 10-step walk once per cell (one sample). This walks
0.14 m/s for ``--walk-steps`` (14) steps and pushes it once, 0.1 s on the torso, in a separate
walk at each of ``--steps`` (3-8: alternating support feet), for each cell:

- sideways, relative to the pushed step's support foot: ``towards`` / ``away`` at the start of
  its single support (``start``, 20 ms in) and in its middle (``middle``); in the double support
  after it (``double``), ``towards`` is towards the *next* support foot (the other foot), the
  direction of the double-support cell that ``pushes.py`` calls "left, double support";
- sagittal: ``forward`` / ``backward`` in the middle of the single support.

Writes a JSON list (one row per walk: cell, step, support side, survived, fall time) and a
Markdown table of the walks survived per cell, default configuration (realistic sensors,
``sensors.seed`` 0 unless ``--seed``) or a TOML file's (``--config``)::

    .venv/bin/python benchmarks/push_steps.py [--controllers lmpc-constrained preview]
        [--cells towards:start towards:middle towards:double forward:middle]
        [--impulse 2.2] [--sagittal-impulse 2.5] [--config F.toml] [--seed 1]
        [--out benchmarks/push_steps.json]

About 5 s per walk on 2 cores (the default set: 96 walks, ~8 min); results in
docs/design/balance.md.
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

DURATION = 0.1
WAYS = ("towards", "away", "forward", "backward")
PHASES = ("start", "middle", "double")
DEFAULT_CELLS = [
    *[f"{w}:{p}" for w in ("towards", "away") for p in PHASES],
    "forward:middle",
    "backward:middle",
]


def parse_cell(text: str) -> tuple[str, str]:
    way, _, phase = text.partition(":")
    if way not in WAYS or phase not in PHASES:
        raise argparse.ArgumentTypeError(
            f"cell {text!r}: expected WAY:PHASE with WAY in {WAYS} and PHASE in {PHASES}"
        )
    if way in ("forward", "backward") and phase != "middle":
        raise argparse.ArgumentTypeError(f"cell {text!r}: sagittal cells are ':middle' only")
    return way, phase


def push_for(cfg: Config, k: int, way: str, phase: str, impulse: float) -> tuple[Push, str]:
    """The push of one walk (and the pushed step's support side)."""
    eng, ts = cfg.engine, cfg.model.ts
    plan = FootstepPlanner(cfg.gait, eng.steps, (eng.speed, 0.0, 0.0), ts=ts).plan
    step = plan.steps[k]
    start = {
        "start": step.ss_begin * ts + 0.02,
        "middle": 0.5 * (step.ss_begin + step.ss_end) * ts - 0.5 * DURATION,
        "double": step.ss_end * ts,
    }[phase]
    force = impulse / DURATION
    if way in ("forward", "backward"):
        vec = (force if way == "forward" else -force, 0.0, 0.0)
    else:
        towards_support = 1.0 if step.support.side == "left" else -1.0  # +y: the left foot
        sign = towards_support if way == "towards" else -towards_support
        if phase == "double":  # the next support is the other foot
            sign = -sign
        vec = (0.0, sign * force, 0.0)
    return Push(start=start, duration=DURATION, force=vec), step.support.side


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", nargs="+", default=["lmpc-constrained", "preview"])
    ap.add_argument("--cells", nargs="+", type=parse_cell, default=None,
                    help=f"WAY:PHASE cells (default: {' '.join(DEFAULT_CELLS)})")  # fmt: skip
    ap.add_argument("--steps", nargs="+", type=int, default=[3, 4, 5, 6, 7, 8])
    ap.add_argument("--walk-steps", type=int, default=14)
    ap.add_argument("--impulse", type=float, default=2.2, help="sideways impulse [N s]")
    ap.add_argument("--sagittal-impulse", type=float, default=2.5, help="[N s]")
    ap.add_argument("--config", default=None, help="TOML configuration to start from")
    ap.add_argument("--seed", type=int, default=None, help="sensors.seed (default: the config's)")
    ap.add_argument("--out", default="benchmarks/push_steps.json")
    args = ap.parse_args(argv)
    cells = args.cells or [parse_cell(c) for c in DEFAULT_CELLS]
    if min(args.steps) < 1 or max(args.steps) > args.walk_steps - 2:
        ap.error(f"--steps must lie in 1..{args.walk_steps - 2} (--walk-steps {args.walk_steps})")
    results = []
    for controller in args.controllers:
        data = config_to_mapping(load_config(args.config) if args.config else Config())
        data["engine"].update(controller=controller, speed=0.14, steps=args.walk_steps)
        if args.seed is not None:
            data["sensors"]["seed"] = args.seed
        cfg = config_from_mapping(data)
        for way, phase in cells:
            sagittal = way in ("forward", "backward")
            impulse = args.sagittal_impulse if sagittal else args.impulse
            for k in args.steps:
                push, side = push_for(cfg, k, way, phase, impulse)
                with tempfile.TemporaryDirectory() as tmp:
                    m = run_walk(cfg, Path(tmp), pushes=[push], progress=False, plots=False)
                results.append({
                    "controller": controller, "cell": f"{way}:{phase}", "impulse_Ns": impulse,
                    "step": k, "support": side, "push_start_s": push.start,
                    "survived": not m["fell"], "fall_time_s": m["fall_time_s"],
                    "seed": cfg.sensors.seed, "config": args.config,
                })  # fmt: skip
                Path(args.out).write_text(json.dumps(results, indent=1) + "\n")
                print(f"{controller} {way}:{phase} {impulse} N s step {k} ({side}): "
                      f"{'survived' if not m['fell'] else 'fell'}", file=sys.stderr)  # fmt: skip
    print("| controller | cell | impulse [N s] | walks survived |")
    print("|---|---|---|---|")
    seen = []
    for r in results:
        key = (r["controller"], r["cell"])
        if key in seen:
            continue
        seen.append(key)
        rows = [x for x in results if (x["controller"], x["cell"]) == key]
        print(f"| {key[0]} | {key[1]} | {rows[0]['impulse_Ns']} | "
              f"{sum(x['survived'] for x in rows)} of {len(rows)} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
