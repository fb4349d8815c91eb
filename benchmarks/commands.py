"""Walking where it is sent: pose accuracy, odometry, a target, random command schedules, the
envelope. Writes ``benchmarks/commands.json`` and a Markdown table on stdout (quoted
in docs/design/walking.md); every run's folder is kept under ``runs/commands/``.
Defaults, realistic sensors, three sensor seeds; about 8 minutes on 2 cores, one process::

    .venv/bin/python benchmarks/commands.py [--seeds 0 1 2] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import random
import sys
from pathlib import Path

import numpy as np

from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.commands import ScheduleSource, Velocity
from zmpwalk.engine.metrics import segment_speed_errors
from zmpwalk.engine.run import run_walk
from zmpwalk.gait.config import GaitConfig

# name -> (engine keys, kind); kind: "steps" | "target" | "schedule"
CASES = {
    "forward 0.21 m/s, 30 steps": ({"speed": 0.21, "steps": 30}, "steps"),
    "sideways 0.05 m/s, 20 steps": ({"speed": 0.0, "lateral": 0.05, "steps": 20}, "steps"),
    "turning 0.3 rad/s, 20 steps": ({"speed": 0.0, "turn": 0.3, "steps": 20}, "steps"),
    "target 1.0, 0.5, 1.57": ({}, "target"),
    "random schedule 60 s": ({}, "schedule"),
    "envelope: forward 0.30 m/s, 30 steps": ({"speed": 0.30, "steps": 30}, "envelope"),
    "envelope: sideways 0.15 m/s, 20 steps": (
        {"speed": 0.0, "lateral": 0.15, "steps": 20}, "envelope"),
    "envelope: turning 1.0 rad/s, 20 steps": ({"speed": 0.0, "turn": 1.0, "steps": 20}, "envelope"),
    "envelope: backward 0.10 m/s, 20 steps": ({"speed": -0.10, "steps": 20}, "envelope"),
}  # fmt: skip
TARGET = (1.0, 0.5, 1.57)
SCHEDULE_S = 60.0


def random_schedule(seed: int, gait: GaitConfig, duration: float = SCHEDULE_S) -> list:
    """A new command every 2-4 s inside the envelope (the shared budget of
    :func:`zmpwalk.gait.envelope.envelope_clip`: a random direction, a random fraction of it),
    from ``seed``; the last row (at ``duration``) is 0,0,0: stop."""
    rng = random.Random(seed)
    rows, t = [], 0.0
    while t < duration:
        w = [rng.random() for _ in range(3)]
        share = rng.uniform(0.3, 1.0) / sum(w)
        vx_lim = gait.max_speed_x if rng.random() < 0.8 else gait.max_speed_x_backward
        sign = [1 if vx_lim == gait.max_speed_x else -1, rng.choice((-1, 1)), rng.choice((-1, 1))]
        v = [s * f * share * lim for s, f, lim in
             zip(sign, w, (vx_lim, gait.max_speed_y, gait.max_turn), strict=True)]  # fmt: skip
        rows.append((round(t, 2), Velocity(*(round(x, 4) for x in v))))
        t += rng.uniform(2.0, 4.0)
    rows.append((duration, Velocity(0.0, 0.0, 0.0)))
    return rows


def _config(engine: dict, seed: int) -> Config:
    data = config_to_mapping(Config())
    data["engine"].update(engine)
    data["sensors"]["seed"] = seed
    return config_from_mapping(data)


def _log(path: Path) -> dict:
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) if r[k] else math.nan for r in rows])
            for k in ("t", "torso_x", "torso_y", "torso_yaw", "step")}  # fmt: skip


def run_case(name: str, seed: int, root: Path) -> dict:
    engine, kind = CASES[name]
    cfg = _config(engine, seed)
    slug = "".join(c if c.isalnum() or c in ".-" else "_" for c in name)
    out = root / f"{slug}-seed{seed}"
    kwargs: dict = {}
    if kind == "target":
        kwargs["target"] = TARGET
    schedule = None
    if kind == "schedule":
        schedule = random_schedule(seed, cfg.gait)
        kwargs["commands"] = ScheduleSource(schedule)
    m = run_walk(cfg, out, progress=False, overwrite=True, **kwargs)
    rec = {k: m.get(k) for k in (
        "fell", "fall_time_s", "steps_completed", "steps_planned", "mean_speed_mps",
        "final_pose_true", "final_pose_commanded", "final_pose_odometry", "pose_error_m",
        "odometry_error_m", "yaw_error_rad", "odometry_yaw_error_rad", "walked_m", "zmp_rmse_m",
        "duration_s", "clipped_commands")}  # fmt: skip
    rec["seed"] = seed
    rec["gait"] = {k: m["config"]["gait"][k] for k in ("single_support_s", "double_support_s")}
    cmd = np.array(rec["final_pose_commanded"][:2])
    rec["commanded_displacement_m"] = float(np.linalg.norm(cmd))
    if kind == "schedule":
        log = _log(out / "log.csv")
        ends = [t for t, _ in schedule[1:]]
        segments = [(t, t1, tuple(v)) for (t, v), t1 in zip(schedule, ends, strict=False)]
        applied = [(t0, t1, _applied(m, v)) for t0, t1, v in segments]
        period = cfg.gait.fast_single_support_s + cfg.gait.fast_double_support_s
        errs = segment_speed_errors(
            log["t"], np.column_stack([log["torso_x"], log["torso_y"], log["torso_yaw"]]),
            applied, skip_s=2 * period,
        )  # fmt: skip
        rec["schedule"] = [[t, list(v)] for t, v in schedule]
        rec["segments"] = errs
        rec["mean_speed_error_mps"] = float(np.mean([e["speed_error_mps"] for e in errs]))
        rec["mean_turn_error_radps"] = float(np.mean([e["turn_error_radps"] for e in errs]))
        rec["mean_commanded_speed_mps"] = float(
            np.mean([math.hypot(*e["commanded"][:2]) for e in errs])
        )
    return rec


def _applied(metrics: dict, v) -> tuple:
    """The command as the envelope clip applied it (what the robot was asked to do)."""
    from zmpwalk.config import config_from_mapping as cfm
    from zmpwalk.gait.envelope import envelope_clip

    gait = cfm(metrics["config"]).gait
    return envelope_clip(*v, gait).applied


def summarize(name: str, runs: list[dict]) -> dict:
    def mean(key):
        vals = [r[key] for r in runs if r.get(key) is not None]
        return float(np.mean(vals)) if vals else None

    def worst(key, f=abs):
        vals = [f(r[key]) for r in runs if r.get(key) is not None]
        return float(np.max(vals)) if vals else None

    disp = mean("commanded_displacement_m")
    out = {
        "case": name,
        "fallen": sum(bool(r["fell"]) for r in runs),
        "seeds": len(runs),
        "steps": mean("steps_completed"),
        "mean_speed_mps": mean("mean_speed_mps"),
        "pose_error_m_max": worst("pose_error_m"),
        "pose_error_pct_max": None if not disp or disp < 0.2 else
        100 * worst("pose_error_m") / disp,
        "yaw_error_deg_max": None if worst("yaw_error_rad") is None else
        math.degrees(worst("yaw_error_rad")),
        "odometry_error_m_max": worst("odometry_error_m"),
        "odometry_error_pct_max": None if not disp or disp < 0.2 else
        100 * worst("odometry_error_m") / disp,
        "odometry_yaw_error_deg_max": math.degrees(worst("odometry_yaw_error_rad")),
        "odometry_error_pct_of_path_max": float(np.max(
            [100 * r["odometry_error_m"] / r["walked_m"] for r in runs if r.get("walked_m")]
        )),
        "commanded_displacement_m": disp,
    }  # fmt: skip
    engine = CASES.get(name, ({}, ""))[0]
    axis = next((i for i, key in enumerate(("speed", "lateral", "turn")) if engine.get(key)), None)
    if axis is not None:  # the speed achieved: the command scaled by true / commanded travel
        cmd = engine[("speed", "lateral", "turn")[axis]]
        def travel(r):  # the true yaw unwrapped about the commanded one
            if axis == 2:
                return r["final_pose_commanded"][2] + r["yaw_error_rad"]
            return r["final_pose_true"][axis]

        ratios = [travel(r) / r["final_pose_commanded"][axis] for r in runs
                  if not r["fell"] and r["final_pose_commanded"][axis]]  # fmt: skip
        out["commanded"] = cmd
        out["achieved"] = float(cmd * np.mean(ratios)) if ratios else None
    if any("mean_speed_error_mps" in r for r in runs):
        out["mean_speed_error_mps"] = mean("mean_speed_error_mps")
        out["mean_turn_error_radps"] = mean("mean_turn_error_radps")
        out["mean_commanded_speed_mps"] = mean("mean_commanded_speed_mps")
    return out


def _fmt(v, f=".3f"):
    return "n/a" if v is None else format(v, f)


def _achieved(r: dict) -> str:
    if r.get("achieved") is None:
        return "-"
    return f"{r['achieved']:.3f} ({r['commanded']:g})"


def table(rows: list[dict]) -> str:
    lines = [
        "| case | fallen | steps | achieved (commanded) [m/s, rad/s] | pose error max [mm] "
        "(% of commanded) | "
        "yaw error max [deg] | odometry error max [mm] (% of commanded; % of torso path) | "
        "odometry yaw max [deg] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        pct = "" if r["pose_error_pct_max"] is None else f" ({r['pose_error_pct_max']:.1f} %)"
        opct = r["odometry_error_pct_max"]
        opct = f" ({'-' if opct is None else f'{opct:.1f} %'}; "
        opct += f"{r['odometry_error_pct_of_path_max']:.1f} %)"
        lines.append(
            f"| {r['case']} | {r['fallen']}/{r['seeds']} | {_fmt(r['steps'], '.1f')} | "
            f"{_achieved(r)} | {_fmt(r['pose_error_m_max'] * 1e3, '.1f')}{pct} | "
            f"{_fmt(r['yaw_error_deg_max'], '.2f')} | "
            f"{_fmt(r['odometry_error_m_max'] * 1e3, '.1f')}{opct} | "
            f"{_fmt(r['odometry_yaw_error_deg_max'], '.2f')} |"
        )
    for r in rows:
        if "mean_speed_error_mps" in r:
            lines.append(
                f"\n{r['case']}: mean speed error per segment {r['mean_speed_error_mps']:.3f} m/s"
                f" (commanded {r['mean_commanded_speed_mps']:.3f} m/s on average), turn rate "
                f"error {r['mean_turn_error_radps']:.3f} rad/s"
            )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--only", nargs="+", help="case names (substring match)")
    ap.add_argument("--json", default=str(Path(__file__).with_name("commands.json")))
    ap.add_argument(
        "--summarize", action="store_true",
        help="only rebuild the summary and the table from the runs already in --json",
    )  # fmt: skip
    args = ap.parse_args(argv)
    if args.summarize:
        data = json.loads(Path(args.json).read_text())
        results = [summarize(name, recs) for name, recs in data["runs"].items()]
        data["summary"] = results
        Path(args.json).write_text(json.dumps(data, indent=2) + "\n")
        print(table(results))
        return 0
    root = Path("runs/commands")
    names = [n for n in CASES if not args.only or any(o in n for o in args.only)]
    runs: dict = {}
    if args.only and Path(args.json).is_file():  # keep the other cases' runs
        runs = {n: r for n, r in json.loads(Path(args.json).read_text())["runs"].items()
                if n not in names}  # fmt: skip
    for name in names:
        runs[name] = []
        for seed in args.seeds:
            rec = run_case(name, seed, root)
            runs[name].append(rec)
            print(f"{name}, seed {seed}: fell {rec['fell']}, pose error "
                  f"{rec['pose_error_m']:.4f} m, odometry {rec['odometry_error_m']:.4f} m",
                  file=sys.stderr)  # fmt: skip
    runs = {n: runs[n] for n in CASES if n in runs}
    results = [summarize(n, r) for n, r in runs.items()]
    Path(args.json).write_text(json.dumps({"summary": results, "runs": runs}, indent=2) + "\n")
    print(table(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
