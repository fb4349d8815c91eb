"""One walk on the simulated NAO, start to finish, with everything it leaves behind.

:func:`run_walk` builds the robot in the standing posture, drives a
:class:`~zmpwalk.engine.walk.WalkEngine` tick by tick and writes to ``out_dir``:

- ``log.csv`` (:class:`~zmpwalk.engine.runlog.RunLog`, flushed as it goes): per control tick the
  engine's row (:data:`zmpwalk.engine.walk.LOG_COLUMNS`: reference, measured and estimated ZMP,
  CoM, jerk, bias estimate, support phase, timings) with the ground truth after the tick's
  physics step (``t_truth = t + ts``: true ZMP, CoM, feet, torso, the feet's normal forces and
  whether the true ZMP is outside the true support polygon, see :mod:`zmpwalk.engine.metrics`;
  ``bias_true_x/y``, the ZMP bias the sensor model put on the FSRs);
- ``metrics.json`` (:func:`zmpwalk.engine.metrics.summarize_walk` plus the run's context and its
  full configuration), written also when the run ends by an exception (with ``"error"``);
- ``zmp_x.png``, ``zmp_y.png``, ``bias.png`` (:mod:`zmpwalk.engine.plots`, Figs. 11-13);
- ``walk.mp4`` with ``video=True`` (a frame every 4th tick, 25 fps, written as it goes).

A fall ends the run (``engine.fall_stop``) and is reported in the metrics (``fell``), not raised.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections.abc import Iterable
from contextlib import nullcontext
from datetime import datetime
from pathlib import Path
from typing import TextIO

import numpy as np

from zmpwalk.config import Config, config_to_mapping
from zmpwalk.engine import metrics as walk_metrics
from zmpwalk.engine.progress import Progress
from zmpwalk.engine.runlog import RunLog
from zmpwalk.engine.walk import LOG_COLUMNS
from zmpwalk.geometry import mean_angle, yaw_of
from zmpwalk.sim.mujoco.disturbances import Push

__all__ = ["run_walk", "RUN_LOG_COLUMNS", "new_run_dir", "push_record", "to_json"]

RUN_LOG_COLUMNS = (
    *LOG_COLUMNS,
    "t_truth", "force_left_z", "force_right_z", "zmp_outside", "zmp_outside_m",
    "zmp_ref_feet_x", "zmp_ref_feet_y", "bias_true_x", "bias_true_y",
)  # fmt: skip

FILES = {"metrics": "metrics.json", "log": "log.csv", "zmp_x": "zmp_x.png",
         "zmp_y": "zmp_y.png", "bias": "bias.png", "video": "walk.mp4"}  # fmt: skip


def new_run_dir(prefix: str = "walk", root: str | Path = "runs") -> Path:
    """A fresh folder name ``root/prefix-YYYYmmdd-HHMMSS`` (``-2``, ``-3``... if taken)."""
    base = Path(root) / f"{prefix}-{datetime.now():%Y%m%d-%H%M%S}"
    path, i = base, 1
    while path.exists():
        i += 1
        path = base.with_name(f"{base.name}-{i}")
    return path


def push_record(p: Push) -> dict:
    """A push as JSON (the format of ``zmpwalk stand``'s metrics)."""
    return {
        "start_s": p.start,
        "duration_s": p.duration if math.isfinite(p.duration) else "inf",
        "force_n": list(p.force),
    }


def to_json(value):
    """``value`` with numpy scalars/arrays as Python numbers/lists and NaN/inf as None."""
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _heading(truth) -> float:
    """Mean yaw of the true feet [rad] (the initial walking direction)."""
    return mean_angle(yaw_of(truth.foot_rot_left), yaw_of(truth.foot_rot_right))


def _reference_on_true_feet(row: dict) -> dict:
    """The reference ZMP moved with the feet's drift: ``zmp_ref + mean(true - planned foot)``
    over the feet in contact (both in double support, the support foot otherwise).

    The plan is open-loop in the world: feet slip a few centimetres over a long walk, and the
    reference carried along with them is what the robot can track (legged odometry).
    """
    phase = int(row["phase"])
    sides = {0: ("left", "right"), 1: ("left",), 2: ("right",)}[phase]
    dx = np.mean([row[f"foot_{s}_x"] - row[f"plan_{s}_x"] for s in sides])
    dy = np.mean([row[f"foot_{s}_y"] - row[f"plan_{s}_y"] for s in sides])
    return {"zmp_ref_feet_x": row["zmp_ref_x"] + dx, "zmp_ref_feet_y": row["zmp_ref_y"] + dy}


def _columns(rows: list[dict]) -> dict[str, np.ndarray]:
    """The logged rows as numeric arrays per column (text columns left out)."""
    out: dict[str, np.ndarray] = {}
    for name in RUN_LOG_COLUMNS:
        if name == "qp_status":
            continue
        out[name] = np.array([r.get(name, math.nan) for r in rows], dtype=float)
    return out


def run_walk(
    cfg: Config,
    out_dir: str | Path,
    pushes: Iterable[Push] = (),
    video: bool = False,
    progress: bool = True,
    stream: TextIO | None = None,
    log: bool = True,
    plots: bool = True,
) -> dict:
    """Walk the simulated NAO under ``cfg`` and write the run's files to ``out_dir``.

    Args:
        cfg: the whole configuration (controller, command and steps in ``cfg.engine``; sensors,
            ground and physics in ``cfg.sensors`` / ``cfg.robot``).
        out_dir: output folder (created).
        pushes: pushes on the torso during the walk.
        video: also write ``walk.mp4``.
        progress: draw a progress bar on ``stream``.
        stream: where the progress bar and warnings go (default ``sys.stderr``).
        log: write ``log.csv`` (campaigns skip it; the metrics do not depend on it).
        plots: write the plots (campaigns skip them).

    Returns:
        The metrics (as written to ``metrics.json``).

    Raises:
        ValueError: bad arguments (before any simulation).
        Any exception of the engine or the robot, after ``metrics.json`` (with ``"error"``), the
        log so far and the plots have been written.
    """
    if not isinstance(cfg, Config):
        raise ValueError(f"cfg must be a zmpwalk.config.Config, got {type(cfg).__name__}")
    pushes = tuple(pushes)
    for p in pushes:
        if not isinstance(p, Push):
            raise ValueError(f"pushes must be Push objects (parse_push), got {type(p).__name__}")
    stream = sys.stderr if stream is None else stream
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir {str(out)!r} exists and is not a folder")
    from zmpwalk.engine.walk import WalkEngine, standing_posture
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
    robot = MujocoNao(cfg.robot, cfg.sensors, posture=q0, disturbances=pushes)
    try:
        engine = WalkEngine(cfg, robot, q0)
    except BaseException:
        robot.close()
        raise
    plan = engine.plan
    for message in engine.clip_messages:
        print(f"warning: {message}", file=stream)
    out.mkdir(parents=True, exist_ok=True)
    support = walk_metrics.SupportCheck(cfg.gait.sole_length, cfg.gait.sole_width)
    heading = _heading(robot.truth())
    fall_stop = cfg.engine.fall_stop
    bar = Progress(
        plan.n_samples, label=f"walk {cfg.engine.controller}", stream=stream, enabled=progress
    )
    rows: list[dict] = []
    error: BaseException | None = None
    t_start = time.perf_counter()
    try:
        writer = _video_writer(out / FILES["video"]) if video else nullcontext()
        run_log = RunLog(out / FILES["log"], RUN_LOG_COLUMNS) if log else nullcontext()
        with run_log as log_file, writer as frames:
            while not engine.finished:
                row = engine.tick()
                truth = robot.truth()
                outside, distance = support.check(truth)
                row.update(
                    t_truth=truth.t,
                    zmp_true_x=float(truth.zmp[0]), zmp_true_y=float(truth.zmp[1]),
                    com_true_x=float(truth.com[0]), com_true_y=float(truth.com[1]),
                    com_true_z=float(truth.com[2]),
                    foot_left_x=float(truth.foot_pos_left[0]),
                    foot_left_y=float(truth.foot_pos_left[1]),
                    foot_right_x=float(truth.foot_pos_right[0]),
                    foot_right_y=float(truth.foot_pos_right[1]),
                    torso_z=float(truth.torso_pos[2]), torso_tilt=robot.torso_tilt(),
                    force_left_z=float(truth.force_left[2]),
                    force_right_z=float(truth.force_right[2]),
                    zmp_outside=outside, zmp_outside_m=distance,
                    bias_true_x=float(truth.fsr_zmp_bias[0]),
                    bias_true_y=float(truth.fsr_zmp_bias[1]),
                )  # fmt: skip
                row.update(_reference_on_true_feet(row))
                if log_file is not None:
                    log_file.append(row)
                rows.append(row)
                if frames is not None:
                    frames.capture(robot)
                if robot.fallen and fall_stop:
                    break
                bar.update(engine.k, f"t {row['t']:5.2f} s  step {row['step']}")
    except BaseException as exc:  # noqa: B036 - recorded in metrics.json, then re-raised
        error = exc
    wall = time.perf_counter() - t_start
    bar.update(engine.k, "fell" if robot.fallen else "")
    bar.close()
    try:
        robot.close()
    except Exception:  # noqa: BLE001 - a renderer that fails to close must not hide the run
        pass

    columns = _columns(rows)
    result = walk_metrics.summarize_walk(
        columns,
        ss_begin=[s.ss_begin for s in engine.plan.steps],
        ss_end=[s.ss_end for s in engine.plan.steps],
        ts=cfg.model.ts,
        fall_time=robot.fall_time if robot.fallen else None,
        wall_time_s=wall,
        heading=heading,
    )
    result.update(_context(cfg, engine, pushes, rows, out, video))
    if not log:
        del result["files"]["log"]
    if not plots:
        for name in ("zmp_x", "zmp_y", "bias"):
            del result["files"][name]
    if error is not None:
        result["error"] = f"{type(error).__name__}: {error}"
    (out / FILES["metrics"]).write_text(
        json.dumps(to_json(result), indent=2, allow_nan=False) + "\n"
    )
    label = f"{cfg.engine.controller}, {cfg.sensors.profile} sensors"
    foot_bias = None
    if cfg.sensors.profile == "realistic":
        foot_bias = {"left": cfg.sensors.zmp_bias_left, "right": cfg.sensors.zmp_bias_right}
    try:
        if plots:
            _write_plots(out, columns, label, result["fall_time_s"], pushes, foot_bias)
    except Exception as plot_error:  # noqa: BLE001
        if error is None:
            raise
        print(f"warning: the plots failed too ({plot_error})", file=stream)
    if error is not None:
        print(
            f"walk ended by {type(error).__name__} at tick {len(rows)}; "
            f"log, metrics and plots so far are in {out}/",
            file=stream,
        )
        raise error
    return to_json(result)


def _write_plots(out: Path, columns: dict, label: str, fall_time, pushes, foot_bias) -> None:
    from zmpwalk.engine.plots import write_plots

    write_plots(out, columns, label=label, fall_time=fall_time, pushes=pushes, foot_bias=foot_bias)


def _video_writer(path: Path):
    from zmpwalk.sim.mujoco.video import VideoWriter

    return VideoWriter(path)


def _context(cfg: Config, engine, pushes, rows, out: Path, video: bool) -> dict:
    """What ran (command, pushes, controller statistics, files, configuration)."""
    plan = engine.plan
    applied = next((c.applied for c in plan.command_clips), None)
    stats = getattr(getattr(engine.controller, "controller", None), "stats", None)
    qp = dataclasses.asdict(stats) if dataclasses.is_dataclass(stats) else None
    statuses = [r.get("qp_status", "") for r in rows]
    files = {k: v for k, v in FILES.items() if k != "video" or video}
    return {
        "controller": cfg.engine.controller,
        "sensors": cfg.sensors.profile,
        "terrain": cfg.robot.ground,
        "commanded": {"vx": cfg.engine.speed, "vy": cfg.engine.lateral, "wz": cfg.engine.turn},
        "commanded_applied": None
        if applied is None
        else {"vx": applied[0], "vy": applied[1], "wz": applied[2]},
        "clipped_commands": list(engine.clip_messages),
        "clipped_steps": sum(1 for s in plan.steps if s.clipped),
        "planned_duration_s": plan.n_samples * cfg.model.ts,
        "pushes": [push_record(p) for p in pushes],
        "qp": qp,
        "qp_status_counts": {s: statuses.count(s) for s in sorted(set(statuses)) if s} or None,
        "log_rows": len(rows),
        "out_dir": str(out),
        "files": files,
        "config": config_to_mapping(cfg),
    }
