"""Walking outcomes of the simulated NAO: the acceptance walks and the estimation ablation.

Runs every case with the default configuration (realistic sensors: FSR delay 50 ms, noise,
per-foot ZMP bias) over several sensor-noise seeds, and writes ``benchmarks/walks.json`` plus a
Markdown table on stdout (quoted in the README and docs/design/walking.md). Each run's folder
is kept
under ``runs/walks/<case>-seed<N>`` (two processes with different ``--only`` do not share
one). About 25 minutes on 2 cores (``--only`` runs a subset)::

    .venv/bin/python benchmarks/walks.py [--seeds 0 1 2 3 4] [--only rough ablation]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.run import run_walk

_PV14 = {"controller": "preview", "speed": 0.14, "steps": 30}

CASES = [
    # commanded 0.15: at 0.14 the walk averages 0.1397 m/s (the first step's start-up counts)
    ("preview, straight 30 steps", {"controller": "preview", "speed": 0.15, "steps": 30}, {}),
    (
        "lmpc-constrained, straight 0.14 m/s 30 steps",
        {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30},
        {},
    ),
    ("lmpc, straight 30 steps", {"controller": "lmpc", "speed": 0.14, "steps": 30}, {}),
    (
        "lmpc-constrained, straight 30 steps",
        {"controller": "lmpc-constrained", "speed": 0.21, "steps": 30},
        {},
    ),
    (
        "lmpc-constrained, sideways 20 steps",
        {"controller": "lmpc-constrained", "speed": 0.0, "lateral": 0.05, "steps": 20},
        {},
    ),
    (
        "lmpc-constrained, turning 20 steps",
        {"controller": "lmpc-constrained", "speed": 0.0, "turn": 0.3, "steps": 20},
        {},
    ),
    (
        "lmpc, sideways 20 steps",
        {"controller": "lmpc", "speed": 0.0, "lateral": 0.05, "steps": 20},
        {},
    ),
    (
        "preview, sideways 20 steps",
        {"controller": "preview", "speed": 0.0, "lateral": 0.05, "steps": 20},
        {},
    ),
    (
        "preview, turning 20 steps",
        {"controller": "preview", "speed": 0.0, "turn": 0.3, "steps": 20},
        {},
    ),
    (
        "ablation: lmpc-constrained 0.14, no delay filter",
        {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30},
        {"delay_filter": False},
    ),
    (
        "ablation: lmpc-constrained 0.14, no bias state",
        {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30},
        {"bias_state": False},
    ),
    (
        "ablation: lmpc-constrained 0.14, neither",
        {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30},
        {"delay_filter": False, "bias_state": False},
    ),
    (
        "ablation: lmpc-constrained 0.14, full estimation",
        {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30},
        {},
    ),
    # preview control is the controller whose inverse system is fed the estimated ZMP error
    ("ablation: preview 0.14, full estimation", _PV14, {}),
    ("ablation: preview 0.14, no delay filter", _PV14, {"delay_filter": False}),
    ("ablation: preview 0.14, no bias state", _PV14, {"bias_state": False}),
    ("ablation: preview 0.14, neither", _PV14, {"delay_filter": False, "bias_state": False}),
    (
        "ablation: lmpc-constrained 0.14, feedback_gain 0 (open loop on the plan)",
        {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30, "feedback_gain": 0.0},
        {},
    ),
    (
        "ablation: preview 0.14, feedback_gain 0 (open loop on the plan)",
        {**_PV14, "feedback_gain": 0.0},
        {},
    ),
    (
        "ablation: lmpc-constrained 0.14, no balance layer (previous default, gain 0.05)",
        {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30, "feedback_gain": 0.05,
         "balance.enabled": False},
        {},
    ),
    (
        "ablation: preview 0.14, no balance layer (previous default, gain 0.05)",
        {**_PV14, "feedback_gain": 0.05, "balance.enabled": False},
        {},
    ),
]

# The paper's closed loop made to walk: the estimate fed back in full, the command propagated
# from it (A x_est + b u) and the balance stabilizer on the support ankle
# (docs/design/walking.md, "The paper's loop").
PAPER_LOOP = {
    "anchor_on_odometry": False,  # as configs/paper-loop.toml: re-anchored, these walks fell
    "feedback_gain": 1.0,
    "command_from": "controlled",
    "stabilizer_gyro": (0.03, 0.03),
    "stabilizer_tilt": (1.0, 1.0),
    "balance.enabled": False,  # the paper's loop has no balance layer
}
PAPER_LOOP_ESTIMATION = {"observer_q": 0.1}  # as configs/paper-loop.toml
_LC14 = {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30, **PAPER_LOOP}
_PL = PAPER_LOOP_ESTIMATION
CASES += [
    ("paper loop: lmpc-constrained 0.14, full estimation", _LC14, _PL),
    ("paper loop: lmpc-constrained 0.14, no delay filter", _LC14, {**_PL, "delay_filter": False}),
    ("paper loop: lmpc-constrained 0.14, no bias state", _LC14, {**_PL, "bias_state": False}),
    (
        "paper loop: lmpc-constrained 0.14, neither",
        _LC14,
        {**_PL, "delay_filter": False, "bias_state": False},
    ),
    ("paper loop: lmpc-constrained 0.21, straight 30 steps", {**_LC14, "speed": 0.21}, _PL),
    (
        "paper loop: lmpc-constrained, sideways 20 steps",
        {**_LC14, "speed": 0.0, "lateral": 0.05, "steps": 20},
        _PL,
    ),
    (
        "paper loop: lmpc-constrained, turning 20 steps",
        {**_LC14, "speed": 0.0, "turn": 0.3, "steps": 20},
        _PL,
    ),
    ("paper loop: preview 0.14", {**_LC14, "controller": "preview"}, _PL),
]

# rough ground (robot.ground = "uneven": seeded random steps up to 5 mm; --terrain rough); the
# ground seed follows the sensor seed
ROUGH = {"ground": "uneven"}
CASES += [
    ("rough: lmpc-constrained 0.14, 30 steps",
     {"controller": "lmpc-constrained", "speed": 0.14, "steps": 30}, {}, ROUGH),
    ("rough: lmpc-constrained 0.21, 30 steps",
     {"controller": "lmpc-constrained", "speed": 0.21, "steps": 30}, {}, ROUGH),
    ("rough: preview 0.14, 30 steps", _PV14, {}, ROUGH),
]  # fmt: skip

KEYS = ("fell", "fall_time_s", "steps_completed", "mean_speed_mps", "zmp_rmse_m",
        "zmp_rmse_continuous_m", "zmp_rmse_period_mean_m", "zmp_within_period_rms_m",
        "zmp_max_error_m", "zmp_max_error_stop_m", "zmp_outside_support_fraction",
        "max_abs_jerk", "bias_estimate_m", "bias_injected_m", "bias_error_m",
        "controller_step_us", "realtime_factor")  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4],
                    help="sensor seeds of the acceptance walks")
    ap.add_argument("--other-seeds", type=int, nargs="+", default=[0, 1, 2],
                    help="seeds of the ablation, paper-loop and rough-ground cases")
    ap.add_argument("--out", default="benchmarks/walks.json")
    ap.add_argument(
        "--only", nargs="+",
        help="re-run only the cases whose names contain one of these (the others' rows are kept "
        "from --out)",
    )  # fmt: skip
    args = ap.parse_args(argv)
    results = []
    out_path = Path(args.out)
    chosen = [c for c in CASES if not args.only or any(o in c[0] for o in args.only)]
    if not chosen:
        ap.error(f"--only {' '.join(args.only)} matches no case (cases: "
                 f"{'; '.join(c[0] for c in CASES)})")  # fmt: skip
    if args.only and out_path.exists():  # the other cases' rows are kept
        names = {c[0] for c in chosen}
        results = [r for r in json.loads(out_path.read_text()) if r["case"] not in names]
    for name, engine, estimation, *robot in chosen:
        other = name.startswith(("ablation", "paper loop", "rough"))
        for seed in args.other_seeds if other else args.seeds:
            data = config_to_mapping(Config())
            data["engine"].update({k: v for k, v in engine.items() if "." not in k})
            data["balance"].update(
                {k.split(".", 1)[1]: v for k, v in engine.items() if k.startswith("balance.")}
            )
            data["estimation"].update(estimation)
            data["sensors"]["seed"] = seed
            if robot:
                data["robot"].update(robot[0], ground_seed=seed)
            cfg = config_from_mapping(data)
            slug = "".join(ch if ch.isalnum() or ch in ".-" else "-" for ch in name)
            folder = Path("runs/walks") / f"{slug}-seed{seed}"  # one per case and seed
            m = run_walk(cfg, folder, progress=False, overwrite=True)  # this script owns it
            row = {"case": name, "seed": seed, **{k: m.get(k) for k in KEYS}}
            results.append(row)
            out_path.write_text(json.dumps(results, indent=1) + "\n")  # as it goes
            print(
                f"{name} seed {seed}: fell {m['fell']} steps {m['steps_completed']}",
                file=sys.stderr,
            )
    print(
        "| case | seeds fallen | steps | mean speed [m/s] | ZMP RMSE x / y [mm] "
        "| continuous x / y [mm] | max jerk x / y | bias est. x / y [mm] "
        "| bias injected x / y [mm] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, *_ in CASES:
        rows = [r for r in results if r["case"] == name]
        if not rows:
            continue

        def avg(key, axis=None, rows=rows):
            vals = [r.get(key) if axis is None else (r.get(key) or {}).get(axis) for r in rows]
            vals = [v for v in vals if v is not None]
            return sum(vals) / len(vals) if vals else float("nan")

        fallen = sum(r["fell"] for r in rows)
        rmse = f"{1e3 * avg('zmp_rmse_m', 'x'):.1f} / {1e3 * avg('zmp_rmse_m', 'y'):.1f}"
        cont = (f"{1e3 * avg('zmp_rmse_continuous_m', 'x'):.1f} / "
                f"{1e3 * avg('zmp_rmse_continuous_m', 'y'):.1f}")  # fmt: skip
        jerk = f"{avg('max_abs_jerk', 'x'):.1f} / {avg('max_abs_jerk', 'y'):.1f}"
        bias = f"{1e3 * avg('bias_estimate_m', 'x'):.2f} / {1e3 * avg('bias_estimate_m', 'y'):.2f}"
        inj = f"{1e3 * avg('bias_injected_m', 'x'):.2f} / {1e3 * avg('bias_injected_m', 'y'):.2f}"
        print(
            f"| {name} | {fallen}/{len(rows)} | {avg('steps_completed'):.1f} | "
            f"{avg('mean_speed_mps'):.3f} | {rmse} | {cont} | {jerk} | {bias} | {inj} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
