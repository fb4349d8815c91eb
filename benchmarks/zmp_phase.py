"""Where in the control period the true ZMP is sampled matters: its error by phase of the period.

The walk log's ``zmp_true`` (and the FSRs) take one sample per 10 ms control period, at its end;
the joint targets step at its start and the ZMP ramps and rings in between. This walks 0.14 m/s
for 20 steps (both predictive controllers, the default robot and ``robot.servo_kp = 200``),
records the simulator's ZMP at every physics step (``GroundTruth.zmp_period``), and reports the
error against the reference at each phase (0 ms: just after the target step; 10 ms: the logged
sample), the period-mean and the time-integrated RMSE; also the ZMP's jump at the target
step and how jerky the leg targets are (RMS of their first and second differences per tick).
Writes ``benchmarks/zmp_phase.json``, ``benchmarks/zmp_phase.png`` and a Markdown table; about
10-30 s per walk::

    .venv/bin/python benchmarks/zmp_phase.py [--seed 0] [--kp 50 200] [--set KEY=JSON ...]

``--set engine.swing_in_measured_torso=false`` (any ``section.key``, the value as JSON) walks a
variant; give ``--out`` another name then.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from zmpwalk.backends import SimBackend
from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.metrics import reference_at
from zmpwalk.engine.record import COL
from zmpwalk.engine.run import run_walk
from zmpwalk.engine.runlog import read_log
from zmpwalk.nao.description import JOINT_NAMES


class RecordingSim(SimBackend):
    """The simulator, keeping every tick's ``(t, zmp_period)`` after its physics step and the
    joint targets the servos held during it."""

    def __init__(self):
        self.periods: list[tuple[float, np.ndarray]] = []
        self.targets: list[np.ndarray] = []

    def open(self, cfg, posture, pushes=()):
        robot = super().open(cfg, posture, pushes)
        step = robot.step

        def recorded_step():
            step()
            truth = robot.truth()
            self.periods.append((truth.t, truth.zmp_period.copy()))
            self.targets.append(robot.applied_targets.copy())

        robot.step = recorded_step
        return robot


def phase_errors(log: dict, periods, ts: float) -> dict:
    """Per phase ``j`` of the period (``j / n`` of it after the target step), the RMSE and mean
    of (true ZMP - reference) per axis over the upright periods with contact at every step."""
    t_end = np.array([p[0] for p in periods])
    z = np.stack([p[1] for p in periods])  # (ticks, n + 1, 2)
    n = z.shape[1] - 1
    t = np.asarray(log[COL.t], float)
    ref = np.column_stack([log[COL.zmp_ref_feet_x], log[COL.zmp_ref_feet_y]]).astype(float)
    when = t_end[:, None] - ts + ts * np.arange(n + 1)[None, :] / n
    r = reference_at(t, ref, when.ravel()).reshape(z.shape)
    upright = t_end <= float(np.nanmax(np.asarray(log[COL.t_truth], float)))
    ok = upright & np.all(np.isfinite(z - r), axis=(1, 2))
    err = (z - r)[ok]
    return {
        "phase_ms": (1e3 * ts * np.arange(n + 1) / n).tolist(),
        "rmse_m": np.sqrt(np.mean(err**2, axis=0)).tolist(),  # (n + 1, 2)
        "mean_m": np.mean(err, axis=0).tolist(),
        "periods": int(ok.sum()),
    }


def target_steps(periods, targets, phase) -> dict:
    """The ZMP's jump at the target step (a period's first row minus the previous period's
    last), overall and in double / single support (``phase``: the log's gait phase per tick, 0
    double support), and the RMS first and second differences of the left leg's targets, per
    tick, over the walking part (the first and last 2 s left out)."""
    z = np.stack([p[1] for p in periods])
    q = np.stack(targets)
    n = min(len(z), len(q), len(phase))
    cut = slice(200, n - 200) if n > 600 else slice(0, n)
    z, q, phase = z[cut], q[cut], np.asarray(phase)[cut]
    jump = z[1:, 0, :] - z[:-1, -1, :]
    ok = np.all(np.isfinite(jump), axis=1)
    double = ok & (phase[1:] == 0)
    single = ok & (phase[1:] != 0)
    d1, d2 = np.diff(q, axis=0), np.diff(q, 2, axis=0)
    legs = {n: i for i, n in enumerate(JOINT_NAMES) if n.startswith("L") and
            n[1:] in ("HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")}  # fmt: skip
    return {
        "zmp_jump_rms_m": np.sqrt(np.mean(jump[ok] ** 2, axis=0)).tolist(),
        "zmp_jump_rms_double_m": np.sqrt(np.mean(jump[double] ** 2, axis=0)).tolist(),
        "zmp_jump_rms_single_m": np.sqrt(np.mean(jump[single] ** 2, axis=0)).tolist(),
        "target_rms_rad": {n: [float(np.sqrt(np.mean(d1[:, i] ** 2))),
                               float(np.sqrt(np.mean(d2[:, i] ** 2)))]
                           for n, i in legs.items()},  # fmt: skip
    }


def walk(controller: str, kp: float, seed: int, sets=()) -> dict:
    data = config_to_mapping(Config())
    data["engine"].update(controller=controller, speed=0.14, steps=20)
    data["sensors"]["seed"] = seed
    data["robot"]["servo_kp"] = kp
    for item in sets:
        key, _, value = item.partition("=")
        section, _, field = key.partition(".")
        if section not in data or not field or not value:
            raise SystemExit(f"--set wants section.key=JSON, got {item!r}")
        data[section][field] = json.loads(value)
    cfg = config_from_mapping(data)
    backend = RecordingSim()
    with tempfile.TemporaryDirectory() as tmp:
        m = run_walk(cfg, Path(tmp), progress=False, plots=False, backend=backend)
        log = read_log(Path(tmp) / "log.csv")
    out = phase_errors(log, backend.periods, cfg.robot.control_dt)
    steps = target_steps(backend.periods, backend.targets, log[COL.phase])
    out.update(steps, set=list(sets))
    keys = ("fell", "zmp_rmse_m", "zmp_rmse_continuous_m", "zmp_rmse_period_mean_m",
            "zmp_within_period_rms_m")  # fmt: skip
    return {"controller": controller, "servo_kp": kp, "seed": seed, **{k: m[k] for k in keys},
            **out}  # fmt: skip


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for row in rows:
        label = f"{row['controller']}, kp {row['servo_kp']:g}"
        rmse = 1e3 * np.asarray(row["rmse_m"])
        for k, ax in enumerate(axes):
            ax.plot(row["phase_ms"], rmse[:, k], marker="o", ms=3, label=label)
    for k, ax in enumerate(axes):
        ax.set_title(f"true ZMP error {'xy'[k]} by phase of the 10 ms control period")
        ax.set_xlabel("time after the joint-target step [ms] (10 = the logged sample)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("RMSE over the walk [mm]")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kp", type=float, nargs="+", default=[50.0, 200.0])
    ap.add_argument("--controllers", nargs="+", default=["lmpc-constrained", "preview"])
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=JSON")
    ap.add_argument("--out", default="benchmarks/zmp_phase.json")
    args = ap.parse_args(argv)
    rows = []
    for kp in args.kp:
        for controller in args.controllers:
            rows.append(walk(controller, kp, args.seed, args.set))
            Path(args.out).write_text(json.dumps(rows, indent=1) + "\n")
            print(f"{controller} kp {kp:g}: done", file=sys.stderr)
    plot(rows, Path(args.out).with_suffix(".png"))

    def xy(d) -> str:
        return f"{1e3 * d['x']:.1f} / {1e3 * d['y']:.1f}"

    print("| controller | servo_kp | at 0 ms | at 5 ms | at 10 ms (logged) | period mean "
          "| continuous | ripple within a period (RMS) | jump at the target step (RMS) "
          "| in double / single support |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        at = [r["rmse_m"][j] for j in (0, len(r["rmse_m"]) // 2, -1)]
        cells = [f"{1e3 * a[0]:.1f} / {1e3 * a[1]:.1f}" for a in at]
        print(f"| {r['controller']} | {r['servo_kp']:g} | {' | '.join(cells)} | "
              f"{xy(r['zmp_rmse_period_mean_m'])} | {xy(r['zmp_rmse_continuous_m'])} | "
              f"{xy(r['zmp_within_period_rms_m'])} | "
              f"{1e3 * r['zmp_jump_rms_m'][0]:.1f} / {1e3 * r['zmp_jump_rms_m'][1]:.1f} | "
              f"{1e3 * r['zmp_jump_rms_double_m'][0]:.1f} / "
              f"{1e3 * r['zmp_jump_rms_double_m'][1]:.1f}, "
              f"{1e3 * r['zmp_jump_rms_single_m'][0]:.1f} / "
              f"{1e3 * r['zmp_jump_rms_single_m'][1]:.1f} |")
    print("\nleft-leg targets, RMS change per tick (first / second difference) [mrad]:")
    for r in rows:
        cells = [f"{n[1:]} {1e3 * a:.1f} / {1e3 * b:.1f}" for n, (a, b) in
                 r["target_rms_rad"].items()]  # fmt: skip
        print(f"- {r['controller']}, kp {r['servo_kp']:g}: {', '.join(cells)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
