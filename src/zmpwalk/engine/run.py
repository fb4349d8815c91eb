"""One walk on the simulated NAO, start to finish, with everything it leaves behind.

:func:`run_walk` builds the robot in the standing posture, drives a
:class:`~zmpwalk.engine.walk.WalkEngine` tick by tick and writes to ``out_dir``:

- ``log.csv`` (:class:`~zmpwalk.engine.runlog.RunLog`, flushed as it goes): per control tick its
  :class:`~zmpwalk.engine.record.TickRecord` (the engine's part: reference, measured and estimated
  ZMP, CoM, jerk, bias estimate, support phase, timings) with the ground truth after the tick's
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
from zmpwalk.engine.harness import ProgressBar, push_record, to_json
from zmpwalk.engine.record import LOG_COLUMNS, TEXT_COLUMNS, TickRecord
from zmpwalk.engine.runlog import RunLog
from zmpwalk.sim.mujoco.disturbances import Push

__all__ = ["run_walk", "RUN_LOG_COLUMNS", "new_run_dir", "push_record", "to_json"]

RUN_LOG_COLUMNS = LOG_COLUMNS  # the fields of TickRecord, in order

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


def _yaw(rot: np.ndarray) -> float:
    return math.atan2(rot[1, 0], rot[0, 0])


def _heading(truth) -> float:
    """Mean yaw of the true feet [rad] (the initial walking direction)."""
    a, b = _yaw(truth.foot_rot_left), _yaw(truth.foot_rot_right)
    return a + 0.5 * math.remainder(b - a, 2 * math.pi)


def _columns(records: list[TickRecord]) -> dict[str, np.ndarray]:
    """The logged records as numeric arrays per column (text columns left out)."""
    return {
        name: np.array([getattr(r, name) for r in records], dtype=float)
        for name in RUN_LOG_COLUMNS
        if name not in TEXT_COLUMNS
    }


def _check_arguments(cfg, pushes, out: Path) -> tuple[Push, ...]:
    if not isinstance(cfg, Config):
        raise ValueError(f"cfg must be a zmpwalk.config.Config, got {type(cfg).__name__}")
    pushes = tuple(pushes)
    for p in pushes:
        if not isinstance(p, Push):
            raise ValueError(f"pushes must be Push objects (parse_push), got {type(p).__name__}")
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir {str(out)!r} exists and is not a folder")
    return pushes


def _start(cfg: Config, pushes: tuple[Push, ...]):
    """The simulated NAO standing in the start posture and the walk engine driving it."""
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
    return engine, robot


def run_walk(
    cfg: Config,
    out_dir: str | Path,
    pushes: Iterable[Push] = (),
    video: bool = False,
    progress: bool = True,
    stream: TextIO | None = None,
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

    Returns:
        The metrics (as written to ``metrics.json``).

    Raises:
        ValueError: bad arguments (before any simulation).
        Any exception of the engine or the robot, after ``metrics.json`` (with ``"error"``), the
        log so far and the plots have been written.
    """
    out = Path(out_dir)
    pushes = _check_arguments(cfg, pushes, out)
    stream = sys.stderr if stream is None else stream
    engine, robot = _start(cfg, pushes)
    for message in engine.clip_messages:
        print(f"warning: {message}", file=stream)
    out.mkdir(parents=True, exist_ok=True)
    heading = _heading(robot.truth())
    bar = ProgressBar(
        engine.plan.n_samples, f"walk {cfg.engine.controller}", stream, enabled=progress
    )
    t_start = time.perf_counter()
    records, error = _drive(engine, robot, out, video, bar)
    wall = time.perf_counter() - t_start
    bar.close("fell" if robot.fallen else "")
    try:
        robot.close()
    except Exception:  # noqa: BLE001 - a renderer that fails to close must not hide the run
        pass
    columns = _columns(records)
    result = walk_metrics.summarize_walk(
        columns,
        ss_begin=[s.ss_begin for s in engine.plan.steps],
        ss_end=[s.ss_end for s in engine.plan.steps],
        ts=cfg.model.ts,
        fall_time=robot.fall_time if robot.fallen else None,
        wall_time_s=wall,
        heading=heading,
    )
    result.update(_context(cfg, engine, pushes, records, out, video))
    if error is not None:
        result["error"] = f"{type(error).__name__}: {error}"
    (out / FILES["metrics"]).write_text(
        json.dumps(to_json(result), indent=2, allow_nan=False) + "\n"
    )
    _plots_after(cfg, out, columns, result, pushes, error, stream)
    if error is not None:
        print(
            f"walk ended by {type(error).__name__} at tick {len(records)}; "
            f"log, metrics and plots so far are in {out}/",
            file=stream,
        )
        raise error
    return to_json(result)


def _drive(engine, robot, out: Path, video: bool, bar: ProgressBar):
    """Tick the engine to the end of the plan (or the fall, ``engine.fall_stop``), logging each
    tick's record with its ground truth; returns ``(records, exception or None)``."""
    cfg = engine.cfg
    support = walk_metrics.SupportCheck(cfg.gait.sole_length, cfg.gait.sole_width)
    fall_stop = cfg.engine.fall_stop
    records: list[TickRecord] = []
    try:
        writer = _video_writer(out / FILES["video"]) if video else nullcontext()
        with RunLog(out / FILES["log"], RUN_LOG_COLUMNS) as log, writer as frames:
            while not engine.finished:
                record = engine.tick()
                truth = robot.truth()
                record.add_truth(truth, robot.torso_tilt(), *support.check(truth))
                log.append(record)
                records.append(record)
                if frames is not None:
                    frames.capture(robot)
                if robot.fallen and fall_stop:
                    break
                bar.update(engine.k, f"t {record.t:5.2f} s  step {record.step}")
    except BaseException as exc:  # noqa: B036 - recorded in metrics.json, then re-raised
        return records, exc
    return records, None


def _plots_after(cfg, out: Path, columns, result, pushes, error, stream) -> None:
    label = f"{cfg.engine.controller}, {cfg.sensors.profile} sensors"
    foot_bias = None
    if cfg.sensors.profile == "realistic":
        foot_bias = {"left": cfg.sensors.zmp_bias_left, "right": cfg.sensors.zmp_bias_right}
    try:
        _write_plots(out, columns, label, result["fall_time_s"], pushes, foot_bias)
    except Exception as plot_error:  # noqa: BLE001
        if error is None:
            raise
        print(f"warning: the plots failed too ({plot_error})", file=stream)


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
    statuses = [r.qp_status for r in rows]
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
