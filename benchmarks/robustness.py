"""Robustness of the default walk to a robot that differs from the one it was designed on.

Each variant changes one plant key (servo stiffness and damping, command delay, a payload at
the torso, the FSR delay with the delay filter still designed for 5 samples) and walks
0.14 m/s for 20 steps with both predictive controllers over the given sensor seeds, everything
else at the defaults (the balance layer included, still designed for the nominal robot).
Writes ``benchmarks/robustness.json`` and a Markdown table. About 20 s per walk on 2 cores::

    .venv/bin/python benchmarks/robustness.py [--seeds 0 1 2] [--only servo_kp]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.run import run_walk

VARIANTS = [
    ("nominal", {}),
    *[(f"servo_kp {v:g}", {"robot.servo_kp": v}) for v in (35.0, 100.0, 200.0)],
    *[(f"servo_kv {v:g}", {"robot.servo_kv": v}) for v in (1.0, 3.0)],
    *[(f"command_delay_ticks {v}", {"robot.command_delay_ticks": v}) for v in (1, 2)],
    ("payload_kg 0.5", {"robot.payload_kg": 0.5}),
    *[(f"fsr_delay_samples {v}", {"sensors.fsr_delay_samples": v}) for v in (3, 7)],
]  # the nominal robot is servo_kp 50, servo_kv 1.5, no command delay, no payload, FSR delay 5


TRACKING_KEYS = ("zmp_rmse_m", "zmp_rmse_continuous_m", "zmp_rmse_period_mean_m",
                 "zmp_within_period_rms_m")  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--controllers", nargs="+", default=["lmpc-constrained", "preview"])
    ap.add_argument("--only", nargs="+", default=None, help="variants starting with these")
    ap.add_argument("--out", default="benchmarks/robustness.json")
    args = ap.parse_args(argv)
    variants = [v for v in VARIANTS if args.only is None or v[0].startswith(tuple(args.only))]
    results = []
    for name, keys in variants:
        for controller in args.controllers:
            for seed in args.seeds:
                data = config_to_mapping(Config())
                data["engine"].update(controller=controller, speed=0.14, steps=20)
                data["sensors"]["seed"] = seed
                for key, value in keys.items():
                    section, field = key.split(".")
                    data[section][field] = value
                cfg = config_from_mapping(data)
                with tempfile.TemporaryDirectory() as tmp:
                    m = run_walk(cfg, Path(tmp), progress=False)
                results.append({"variant": name, "controller": controller, "seed": seed,
                                "fell": m["fell"], "fall_time_s": m["fall_time_s"],
                                "steps_completed": m["steps_completed"],
                                **{k: m[k] for k in TRACKING_KEYS}})  # fmt: skip
                Path(args.out).write_text(json.dumps(results, indent=1) + "\n")
                print(f"{name} {controller} seed {seed}: fell {m['fell']}", file=sys.stderr)
    print("| variant | controller | seeds fallen | ZMP RMSE x / y [mm] (mean) | worst x / y [mm] "
          "| continuous x / y [mm] (mean) | worst x / y [mm] |")
    print("|---|---|---|---|---|---|---|")
    for name, _ in variants:
        for controller in args.controllers:
            rows = [r for r in results if r["variant"] == name and r["controller"] == controller]
            fallen = sum(r["fell"] for r in rows)
            cells = []
            for key in ("zmp_rmse_m", "zmp_rmse_continuous_m"):
                xs = [1e3 * (r.get(key) or {}).get("x", math.nan) for r in rows]
                ys = [1e3 * (r.get(key) or {}).get("y", math.nan) for r in rows]
                cells += [f"{sum(xs) / len(xs):.1f} / {sum(ys) / len(ys):.1f}",
                          f"{max(xs):.1f} / {max(ys):.1f}"]  # fmt: skip
            print(f"| {name} | {controller} | {fallen}/{len(rows)} | {' | '.join(cells)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
