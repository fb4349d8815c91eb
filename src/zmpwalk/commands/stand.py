"""``zmpwalk stand``: the simulated NAO stands under its servos in the crouched walking posture.

No balance control: the servos hold the crouch (CoM at ``model.com_height`` above the soles).
Optional pushes on the torso (``--push T,FX,FY,DURATION``, repeatable; DURATION may be ``inf``
for a constant push as in the paper's Fig. 14). Writes to ``--out DIR``:

- ``sensors.csv``: one row per control tick (10 ms), flushed as it goes: FSR forces, per-foot
  CoPs, the FSR ZMP (level frame and, placed with the true torso position, world), the true ZMP,
  CoM, torso height and tilt;
- ``metrics.json``: ``fell``, ``fall_time_s``, ``duration_s``, ``realtime_factor``, CoP mean and
  spread (true and FSR), the crouch joint angles, the configuration;
- ``cop.png``: the FSR centre of pressure against the true one;
- ``stand.mp4`` with ``--video``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from zmpwalk.commands._options import add_config_option, add_push_option, base_config, parse_pushes
from zmpwalk.config import config_to_mapping

STOP_AFTER_FALL_S = 0.5

CSV_COLUMNS = (
    "t",
    *(f"fsr_l{i}" for i in range(4)),
    *(f"fsr_r{i}" for i in range(4)),
    "load_l", "load_r",
    "cop_l_x", "cop_l_y", "cop_r_x", "cop_r_y",
    "zmp_level_x", "zmp_level_y", "zmp_level_z",
    "zmp_fsr_x", "zmp_fsr_y",
    "zmp_true_x", "zmp_true_y",
    "com_x", "com_y", "com_z",
    "torso_z", "tilt",
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "stand",
        help="stand the simulated NAO in its crouched walking posture (optionally pushed)",
        description="Stand the simulated NAO under its joint servos in the crouched walking "
        "posture (CoM at model.com_height) and log its sensors; no balance control.",
    )
    p.add_argument("--duration", type=float, default=10.0, help="simulated time [s] (default 10)")
    p.add_argument("--out", default="runs/stand", metavar="DIR", help="output folder")
    add_push_option(p)
    p.add_argument(
        "--sensors", choices=("ideal", "realistic"), help="sensor profile (default: config's)"
    )
    p.add_argument("--ground", choices=("flat", "uneven"), help="ground (default: config's)")
    add_config_option(p)
    p.add_argument("--video", action="store_true", help="also write DIR/stand.mp4")
    p.add_argument("--viewer", action="store_true", help="show mujoco.viewer if a display exists")
    p.set_defaults(func=run)


def _stats(values: np.ndarray) -> dict:
    values = values[np.all(np.isfinite(values), axis=1)]
    if len(values) == 0:
        return {"mean": None, "std": None}
    return {"mean": values.mean(axis=0).tolist(), "std": values.std(axis=0).tolist()}


def run(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise ValueError(f"--duration must be a positive number of seconds, got {args.duration!r}")
    pushes = parse_pushes(args.push)
    cfg = base_config(args.config)
    if args.sensors:
        sensors = dataclasses.replace(cfg.sensors, profile=args.sensors)
        cfg = dataclasses.replace(cfg, sensors=sensors)
    if args.ground:
        cfg = dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, ground=args.ground))

    from zmpwalk.nao import description as nao
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    posture = crouch_posture(cfg.model.com_height)
    robot = MujocoNao(cfg.robot, cfg.sensors, posture=posture, disturbances=pushes,
                      viewer=args.viewer)
    video = None
    if args.video:
        from zmpwalk.sim.mujoco.video import VideoWriter

        video = VideoWriter(out / "stand.mp4")

    n_ticks = int(round(args.duration / robot.control_dt))
    rows: list[list[float]] = []
    csv_path = out / "sensors.csv"
    stop_tick = None
    wall_physics = 0.0
    t_start = time.perf_counter()
    with csv_path.open("w", buffering=1) as csv:
        csv.write(",".join(CSV_COLUMNS) + "\n")
        for tick in range(n_ticks):
            frame = robot.read()
            truth = robot.truth()
            zmp_fsr = truth.torso_pos + frame.zmp  # level frame placed at the true torso
            row = [
                frame.t, *frame.fsr_left, *frame.fsr_right, frame.load_left, frame.load_right,
                *frame.cop_left, *frame.cop_right, *frame.zmp, zmp_fsr[0], zmp_fsr[1],
                truth.zmp[0], truth.zmp[1], *truth.com, truth.torso_pos[2], robot.torso_tilt(),
            ]
            rows.append(row)
            csv.write(",".join(f"{v:.6g}" for v in row) + "\n")
            if video is not None:
                video.capture(robot)
            robot.command(posture)
            t0 = time.perf_counter()
            robot.step()
            wall_physics += time.perf_counter() - t0
            if robot.fallen and stop_tick is None:
                stop_tick = tick + int(round(STOP_AFTER_FALL_S / robot.control_dt))
                print(f"  fell at t = {robot.fall_time:.2f} s", file=sys.stderr)
            if stop_tick is not None and tick >= stop_tick:
                break
            if (tick + 1) % 100 == 0:
                print(
                    f"  t = {robot.time:5.2f} / {args.duration:.2f} s  torso z = "
                    f"{truth.torso_pos[2]:.3f} m  tilt = {robot.torso_tilt():.3f} rad  "
                    f"real-time x{robot.time / (time.perf_counter() - t_start):.1f}",
                    file=sys.stderr,
                )
    wall = time.perf_counter() - t_start
    if video is not None:
        video.close()
    robot.close()

    data = np.array(rows)
    col = {name: i for i, name in enumerate(CSV_COLUMNS)}
    t = data[:, col["t"]]
    true_zmp = data[:, [col["zmp_true_x"], col["zmp_true_y"]]]
    fsr_zmp = data[:, [col["zmp_fsr_x"], col["zmp_fsr_y"]]]
    upright = t < robot.fall_time if robot.fallen else np.ones(len(t), dtype=bool)
    metrics = {
        "fell": bool(robot.fallen),
        "fall_time_s": robot.fall_time,
        "duration_s": float(robot.time),
        "requested_duration_s": float(args.duration),
        "realtime_factor": float(robot.time / wall),
        "realtime_factor_step_only": float(robot.time / wall_physics),
        "wall_time_s": float(wall),
        "sensors": cfg.sensors.profile,
        "ground": cfg.robot.ground,
        "pushes": [
            {
                "start_s": p.start,
                "duration_s": p.duration if math.isfinite(p.duration) else "inf",
                "force_n": list(p.force),
            }
            for p in pushes
        ],
        "cop_statistics_over": "ticks before the fall (all ticks if it did not fall)",
        "cop_true_world": _stats(true_zmp[upright]),
        "cop_fsr_world": _stats(fsr_zmp[upright]),
        "cop_fsr_minus_true": _stats((fsr_zmp - true_zmp)[upright]),
        "com_height_mean_m": float(np.mean(data[upright, col["com_z"]])),
        "crouch_posture_rad": {
            n: float(posture[i]) for i, n in enumerate(nao.JOINT_NAMES) if n[1:] in _LEG_NAMES
        },
        "config": config_to_mapping(cfg),
    }
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, allow_nan=False) + "\n")
    _plot(out / "cop.png", t, fsr_zmp, true_zmp, robot.fall_time, pushes)
    print(
        f"{f'FELL at {robot.fall_time:.2f} s' if robot.fallen else 'stood'} for "
        f"{robot.time:.2f} s (real-time x{metrics['realtime_factor']:.1f}); wrote {out}/",
        file=sys.stderr,
    )
    return 0


_LEG_NAMES = {"HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll"}


def _plot(path: Path, t, fsr_zmp, true_zmp, fall_time, pushes) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for k, (ax, axis) in enumerate(zip(axes, "xy", strict=True)):
        ax.plot(t, true_zmp[:, k] * 1000, label="true CoP (contact forces)", lw=1.6)
        ax.plot(t, fsr_zmp[:, k] * 1000, label="FSR CoP (sensor model)", lw=1.0, alpha=0.85)
        ax.set_ylabel(f"{axis} [mm]")
        for p in pushes:
            ax.axvspan(p.start, min(p.end, t[-1]), color="orange", alpha=0.15)
        if fall_time is not None:
            ax.axvline(fall_time, color="red", ls="--", lw=1)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title("Standing NAO: centre of pressure, FSR vs true (world frame)")
    axes[1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
