"""Can the servos execute the engine's commands? Rate clipping, target jumps and tracking.

For each case and seed, walks the simulated NAO (realistic sensors) and measures, besides the
run's ``metrics.json`` (``zmp_rmse_m``, ``outcome``):

- **clipping**: per leg joint, the fraction of ticks on which the simulator's rate limiter
  (``MujocoNao.command``: a target moves at most ``velocity_limit * control_dt`` per tick)
  changed the range-clipped request, and the fraction on which any leg joint was clipped;
- **swing-target jump**: the largest tick-to-tick change [mm] of a foot's target in the torso
  frame (forward kinematics of the IK's leg angles), over the whole walk (the swing foot moves
  ~6 mm per tick at most at these speeds, so anything well above is a jump between frames);
- **offset jump**: the largest tick-to-tick change [rad] of the balance layer's joint offsets
  (commanded targets minus the IK posture).

Instrumentation wraps ``MujocoNao.command`` and ``WholeBodyIK.solve`` in this process only.
Writes ``--out`` (JSON, as it goes) and a Markdown table on stdout::

    .venv/bin/python benchmarks/executable.py [--seeds 0 1 2] [--set engine.rate_limit='"leg"']
        [--only 0.21] [--steps 30] [--label "leg limit: "] [--append] [--out F] [--table]

(``benchmarks/executable.json`` holds the runs quoted in docs/design/walking.md, "Executable
commands"; the ``offset jump`` column is only meaningful with ``engine.rate_limit = "off"``: the
engine's limiter's lag counts in it otherwise.)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.run import run_walk
from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics
from zmpwalk.nao.whole_body import WholeBodyIK
from zmpwalk.sim.mujoco.robot import MujocoNao

CASES = [
    ("lmpc-constrained 0.14", {"controller": "lmpc-constrained", "speed": 0.14}, {}),
    ("lmpc-constrained 0.21", {"controller": "lmpc-constrained", "speed": 0.21}, {}),
    ("preview 0.14", {"controller": "preview", "speed": 0.14}, {}),
    ("rough: lmpc-constrained 0.14", {"controller": "lmpc-constrained", "speed": 0.14},
     {"ground": "uneven"}),
    ("rough: lmpc-constrained 0.21", {"controller": "lmpc-constrained", "speed": 0.21},
     {"ground": "uneven"}),
]  # fmt: skip

LEG_NAMES = [n for s in nao.SIDES for n in nao.LEG_JOINTS[s]]
LEG_IDX = np.array([nao.JOINT_INDEX[n] for n in LEG_NAMES])


class Probe:
    """Per-tick records of the commands (installed as class-level wrappers)."""

    def __init__(self):
        self.clipped: list[np.ndarray] = []
        self.feet: list[np.ndarray] = []
        self.ik_q: np.ndarray | None = None
        self.offsets: list[np.ndarray] = []

    def install(self):
        probe = self
        command, solve = MujocoNao.command, WholeBodyIK.solve

        def command_probe(robot, targets):
            new = np.array(targets, dtype=float)
            new[robot._right_hyp] = new[robot._left_hyp]
            want = np.clip(new, robot._lo, robot._hi)
            command(robot, targets)
            probe.clipped.append(np.abs(robot.targets[LEG_IDX] - want[LEG_IDX]) > 1e-9)
            if probe.ik_q is not None:
                probe.offsets.append(new[LEG_IDX] - probe.ik_q[LEG_IDX])

        def solve_probe(ik, *args, **kwargs):
            sol = solve(ik, *args, **kwargs)
            probe.ik_q = sol.q
            probe.feet.append(np.array([
                kinematics.leg_fk(s, sol.q[nao.LEG_INDEX[s]])[:3, 3] for s in nao.SIDES
            ]))  # fmt: skip
            return sol

        MujocoNao.command, WholeBodyIK.solve = command_probe, solve_probe
        return lambda: (setattr(MujocoNao, "command", command),
                        setattr(WholeBodyIK, "solve", solve))  # fmt: skip

    def summary(self) -> dict:
        clipped = np.array(self.clipped)
        feet = np.array(self.feet)
        jumps = np.linalg.norm(np.diff(feet, axis=0), axis=2) if len(feet) > 1 else np.zeros(1)
        off = np.array(self.offsets)
        off_jump = np.abs(np.diff(off, axis=0)).max() if len(off) > 1 else 0.0
        return {
            "ticks": len(clipped),
            "clip_any": float(clipped.any(axis=1).mean()),
            "clip_joint": {n: float(clipped[:, i].mean()) for i, n in enumerate(LEG_NAMES)},
            "foot_jump_max_mm": 1e3 * float(jumps.max()),
            "foot_jump_p99_mm": 1e3 * float(np.percentile(jumps, 99)),
            "offset_jump_max_rad": float(off_jump),
        }


def _set(data: dict, assignment: str) -> None:
    key, _, text = assignment.partition("=")
    section, _, name = key.partition(".")
    if not name or section not in data:
        raise SystemExit(f"--set {assignment!r}: expected SECTION.KEY=VALUE")
    value = json.loads(text) if text not in ("true", "false") else text == "true"
    data[section][name] = tuple(value) if isinstance(value, list) else value


def run_case(engine: dict, robot: dict, seed: int, steps: int, sets, folder: Path) -> dict:
    data = config_to_mapping(Config())
    data["engine"].update(engine, steps=steps)
    data["sensors"]["seed"] = seed
    if robot:
        data["robot"].update(robot, ground_seed=seed)
    for assignment in sets:
        _set(data, assignment)
    cfg = config_from_mapping(data)
    probe = Probe()
    uninstall = probe.install()
    try:
        m = run_walk(cfg, folder, progress=False, overwrite=True, plots=False)
    finally:
        uninstall()
    return {"outcome": m["outcome"], "fell": m["fell"], "zmp_rmse_m": m["zmp_rmse_m"],
            **probe.summary()}  # fmt: skip


def _table(results: list[dict]) -> None:
    short = ["HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll"]
    print("| case | fallen | any leg joint clipped | hip roll / hip pitch / knee / ankle pitch / "
          "ankle roll (L+R mean) | max foot-target jump [mm] | max offset jump [rad] "
          "| ZMP RMSE x / y [mm] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for name in dict.fromkeys(r["case"] for r in results):
        rows = [r for r in results if r["case"] == name]

        def mean(f, rows=rows):
            return float(np.mean([f(r) for r in rows]))

        joints = " / ".join(
            f"{100 * mean(lambda r, j=j: 0.5 * (r['clip_joint']['L' + j] + r['clip_joint']['R' + j])):.0f}"  # noqa: E501
            for j in short
        )
        print(
            f"| {name} | {sum(r['fell'] for r in rows)}/{len(rows)} "
            f"| {100 * mean(lambda r: r['clip_any']):.0f} % | {joints} % "
            f"| {max(r['foot_jump_max_mm'] for r in rows):.1f} "
            f"| {max(r['offset_jump_max_rad'] for r in rows):.3f} "
            f"| {1e3 * mean(lambda r: r['zmp_rmse_m']['x']):.1f} / "
            f"{1e3 * mean(lambda r: r['zmp_rmse_m']['y']):.1f} |"
        )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--only", nargs="+", help="run only the cases whose names contain one of these")
    ap.add_argument("--set", nargs="+", default=[], metavar="SECTION.KEY=VALUE",
                    help="config keys for every run (JSON values)")  # fmt: skip
    ap.add_argument("--label", default="", help="prefix of the case names in the output")
    ap.add_argument("--out", default="benchmarks/executable.json")
    ap.add_argument("--append", action="store_true", help="add to --out instead of replacing it")
    ap.add_argument("--table", action="store_true", help="only print the table of --out")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.table:
        _table(json.loads(out.read_text()))
        return 0
    results = json.loads(out.read_text()) if args.append and out.exists() else []
    chosen = [c for c in CASES if not args.only or any(o in c[0] for o in args.only)]
    for name, engine, robot in chosen:
        for seed in args.seeds:
            folder = Path("runs/executable") / f"{len(results):03d}"
            row = run_case(engine, robot, seed, args.steps, args.set, folder)
            results.append({"case": f"{args.label}{name}", "seed": seed, "set": args.set, **row})
            out.write_text(json.dumps(results, indent=1) + "\n")
            print(f"{args.label}{name} seed {seed}: {row['outcome']}, clipped "
                  f"{100 * row['clip_any']:.0f} %, jump {row['foot_jump_max_mm']:.1f} mm, "
                  f"rmse {1e3 * row['zmp_rmse_m']['x']:.1f} / {1e3 * row['zmp_rmse_m']['y']:.1f}",
                  file=sys.stderr)  # fmt: skip
    _table(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
