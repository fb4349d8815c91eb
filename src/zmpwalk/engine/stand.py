"""Standing a NAO in the crouched walking posture: the servos hold it, no balance control.

:func:`run_stand` stands the robot of a backend (:mod:`zmpwalk.backends`: the simulator or a NAO
v6 through LoLA) in the crouch (CoM at ``model.com_height`` above the soles) for a given time,
optionally pushed on the torso (the simulator), and writes to ``out_dir``:

- ``sensors.csv``: one row per control tick, flushed as it goes: FSR forces, per-foot CoPs, the
  FSR ZMP (level frame and, placed with the true torso position, world), the true ZMP, CoM, torso
  height and tilt (:data:`CSV_COLUMNS`); a robot without ground truth (a real one) leaves the
  world and truth columns empty;
- ``metrics.json``: ``robot``, ``fell``, ``fall_time_s``, ``duration_s``, ``realtime_factor``,
  CoP mean and spread (true and FSR, world; FSR, level frame), the crouch joint angles, what the
  backend counted (``lola``: frames, missed frames), the configuration;
- ``cop.png``: the FSR centre of pressure against the true one (a real robot: the FSR one);
- ``stand.mp4`` with ``video=True`` (the simulator).

A real robot is blended from its measured posture to the crouch with the stiffness ramped up
(the backend's ``open``) and sits down and goes limp at the end. The run stops
:data:`STOP_AFTER_FALL_S` after a fall, or when the robot stops by itself (a real robot's chest
button). The duration is bounded to :data:`MAX_DURATION_S`; ``metrics.json`` carries
``"outcome"`` as a walk's.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import TextIO

import numpy as np

from zmpwalk.config import Config, config_to_mapping
from zmpwalk.engine.harness import (
    OptionalVideo,
    ProgressBar,
    claim_run_dir,
    outcome_of,
    push_record,
    signals_deferred,
    to_json,
    warn,
    write_json_atomic,
)
from zmpwalk.engine.period import retime

__all__ = [
    "run_stand", "cop_stats", "CSV_COLUMNS", "STOP_AFTER_FALL_S", "LEG_JOINTS", "MAX_DURATION_S",
]  # fmt: skip

STOP_AFTER_FALL_S = 0.5
FILES = {"metrics": "metrics.json", "log": "sensors.csv", "cop": "cop.png", "video": "stand.mp4"}
MAX_DURATION_S = 600.0  # [s] of simulated standing (the log is kept in memory: 60000 rows)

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
)  # fmt: skip
_COL = {name: i for i, name in enumerate(CSV_COLUMNS)}

LEG_JOINTS = ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")


def cop_stats(values: np.ndarray) -> dict:
    """Mean and standard deviation per column of the finite rows of ``values``."""
    values = values[np.all(np.isfinite(values), axis=1)]
    if len(values) == 0:
        return {"mean": None, "std": None}
    return {"mean": values.mean(axis=0).tolist(), "std": values.std(axis=0).tolist()}


def _row(robot, view=None) -> list[float]:
    frame = robot.read()
    if view is not None:  # the live browser view: never blocks
        view.publish_frame(frame, robot.truth() if robot.has_truth else None)
    level = [frame.t, *frame.fsr_left, *frame.fsr_right, frame.load_left, frame.load_right,
             *frame.cop_left, *frame.cop_right, *frame.zmp]  # fmt: skip
    if not robot.has_truth:  # no ground truth: the world and truth columns stay empty
        return [*level, *[math.nan] * 8, robot.torso_tilt()]
    truth = robot.truth()
    zmp_fsr = truth.torso_pos + frame.zmp  # level frame placed at the true torso
    return [
        *level, zmp_fsr[0], zmp_fsr[1], truth.zmp[0], truth.zmp[1], *truth.com,
        truth.torso_pos[2], robot.torso_tilt(),
    ]  # fmt: skip


def run_stand(
    cfg: Config,
    out_dir: str | Path,
    duration: float,
    pushes=(),
    *,
    backend=None,
    video: bool = False,
    viewer: bool = False,
    view=None,
    progress: bool = True,
    stream: TextIO | None = None,
    overwrite: bool = False,
) -> dict:
    """Stand the robot of ``backend`` for ``duration`` seconds; returns the metrics.

    Args:
        cfg: the configuration (``model.com_height``, the backend's sections), retimed to the
            backend's control period.
        out_dir: output folder (created; refused if it holds another run, unless ``overwrite``).
        duration: time [s], from one control period to :data:`MAX_DURATION_S`.
        pushes: :class:`~zmpwalk.nao.disturbances.Push` objects on the torso (a backend that
            ``can_push``).
        backend: the robot (:func:`zmpwalk.backends.parse_robot`; default the simulator).
        video: also write ``stand.mp4`` (a backend that ``can_film``); viewer: show the
            backend's live viewer if a display exists; view: the live browser view
            (:class:`~zmpwalk.view.live.LivePublisher`) each tick is published to.
        progress: draw a progress bar on ``stream`` (default ``sys.stderr``).

    ``metrics.json`` is written however the run ends, with ``"outcome"`` as a walk's
    (:func:`zmpwalk.engine.run.run_walk`); an interruption, an unstable simulation or an error
    is raised after it.
    """
    if backend is None:
        from zmpwalk.backends import SimBackend

        backend = SimBackend()
    cfg = retime(cfg, backend.period(cfg))
    dt = cfg.model.ts
    if not (isinstance(duration, (int, float)) and dt <= duration <= MAX_DURATION_S):
        raise ValueError(
            f"--duration must be a number of seconds from {dt:g} (one control period) to "
            f"{MAX_DURATION_S:g}, got {duration!r}"
        )
    pushes = tuple(pushes)
    if pushes and not backend.can_push:
        raise ValueError(f"--push needs the simulator (--robot sim), not {backend.name}")
    if video and not backend.can_film:
        raise ValueError(f"--video needs the simulator (--robot sim), not {backend.name}")
    stream = sys.stderr if stream is None else stream
    out = Path(out_dir)
    posture = backend.base_posture(cfg)
    rows = np.full((int(round(duration / dt)), len(CSV_COLUMNS)), np.nan)
    state = {"robot": None, "ticks": 0, "wall_physics": 0.0, "error": None}
    t_start = time.perf_counter()
    film = OptionalVideo(out / "stand.mp4", stream, enabled=False)
    claimed = False
    try:
        with signals_deferred():  # once the folder is ours, any end writes its metrics
            claim_run_dir(out, overwrite)
            claimed = True
        film = OptionalVideo(out / "stand.mp4", stream, enabled=video)
        with signals_deferred():  # a signal inside an extension's import: an ImportError
            backend.prepare()
        state["robot"] = robot = backend.open(cfg, posture, pushes, viewer=viewer)
        bar = ProgressBar(len(rows), "stand", stream, enabled=progress)
        try:
            _hold(robot, posture, rows, out / "sensors.csv", film, bar, stream, state, view)
        finally:
            bar.close("fell" if robot.fallen else "")
    except BaseException as exc:  # noqa: B036 - recorded in metrics.json, then re-raised
        if not claimed:
            raise
        state["error"] = exc
    wall = time.perf_counter() - t_start
    film.close()
    if state["robot"] is not None:
        try:
            state["robot"].close()  # a real robot sits down and goes limp
        except Exception as exc:  # noqa: BLE001 - recorded in metrics.json, then re-raised
            state["error"] = state["error"] or exc
    data = rows[: state["ticks"]]
    metrics = _metrics(cfg, backend, state, data, posture, pushes, duration, wall)
    metrics["outcome"] = outcome_of(state["error"], metrics["fell"])
    if state["error"] is not None:
        metrics["error"] = f"{type(state['error']).__name__}: {state['error']}"
    if video:
        metrics["video_error"] = film.error
    write_json_atomic(out / "metrics.json", metrics)
    if len(data):
        t = data[:, _COL["t"]]
        true_zmp = data[:, [_COL["zmp_true_x"], _COL["zmp_true_y"]]]
        world = metrics["has_truth"]  # else the FSR CoP in the level frame, no truth beside it
        fsr = ("zmp_fsr_x", "zmp_fsr_y") if world else ("zmp_level_x", "zmp_level_y")
        fsr_zmp = data[:, [_COL[fsr[0]], _COL[fsr[1]]]]
        fall_time = metrics["fall_time_s"]
        try:
            _plot(out / "cop.png", t, fsr_zmp, true_zmp, fall_time, pushes, world)
        except Exception as exc:  # noqa: BLE001 - the plot is optional
            warn(stream, f"the plot failed ({type(exc).__name__}: {exc})")
    metrics["files"] = {k: n for k, n in FILES.items() if (out / n).is_file()}
    write_json_atomic(out / "metrics.json", metrics)
    if state["error"] is not None:
        raise state["error"]
    return to_json(metrics)


def _hold(robot, posture, rows, csv_path: Path, film, bar, stream, state, view=None) -> None:
    """Command the posture every tick, log a row per tick into ``rows`` (and the CSV);
    ``state`` counts the ticks done and the physics' wall time."""
    stop_tick = None
    with csv_path.open("w", buffering=1) as csv:
        csv.write(",".join(CSV_COLUMNS) + "\n")
        for tick in range(len(rows)):
            row = _row(robot, view)
            with signals_deferred():  # the log and the metrics count the same ticks
                csv.write(",".join(f"{v:.6g}" for v in row) + "\n")
                rows[tick] = row
                state["ticks"] = tick + 1
            film.capture(robot)
            robot.command(posture)
            t0 = time.perf_counter()
            robot.step()
            state["wall_physics"] += time.perf_counter() - t0
            if robot.fallen and stop_tick is None:
                stop_tick = tick + int(round(STOP_AFTER_FALL_S / robot.control_dt))
                warn(stream, f"fell at t = {robot.fall_time:.2f} s")
            if (stop_tick is not None and tick >= stop_tick) or robot.stop_reason:
                break
            bar.update(tick + 1, f"torso z {row[_COL['torso_z']]:.3f} m")


def _metrics(cfg, backend, state, data, posture, pushes, duration, wall) -> dict:
    from zmpwalk.nao import description as nao

    robot = state["robot"]
    fell = robot is not None and robot.fallen
    sim_time = 0.0 if robot is None else float(robot.time)
    t = data[:, _COL["t"]]
    true_zmp = data[:, [_COL["zmp_true_x"], _COL["zmp_true_y"]]]
    fsr_zmp = data[:, [_COL["zmp_fsr_x"], _COL["zmp_fsr_y"]]]
    level = data[:, [_COL["zmp_level_x"], _COL["zmp_level_y"]]]
    upright = t < robot.fall_time if fell else np.ones(len(t), dtype=bool)
    physics = state["wall_physics"]
    truth = robot is not None and robot.has_truth
    report = robot.report() if robot is not None and hasattr(robot, "report") else None
    return {
        "robot": backend.name,
        "has_truth": bool(truth),
        "fell": bool(fell),
        "fall_time_s": robot.fall_time if fell else None,
        "duration_s": sim_time,
        "requested_duration_s": float(duration),
        "ticks": int(len(data)),
        "realtime_factor": float(sim_time / wall) if wall > 0 and sim_time > 0 else None,
        "realtime_factor_step_only": float(sim_time / physics) if physics > 0 else None,
        "wall_time_s": float(wall),
        "sensors": cfg.sensors.profile if truth else "real robot",
        "ground": cfg.robot.ground if truth else None,
        "stop_reason": None if robot is None else robot.stop_reason,
        "pushes": [push_record(p) for p in pushes],
        "cop_statistics_over": "ticks before the fall (all ticks if it did not fall)",
        "cop_true_world": cop_stats(true_zmp[upright]),
        "cop_fsr_world": cop_stats(fsr_zmp[upright]),
        "cop_fsr_minus_true": cop_stats((fsr_zmp - true_zmp)[upright]),
        "cop_fsr_level": cop_stats(level[upright]),
        "com_height_mean_m": float(np.mean(data[upright, _COL["com_z"]]))
        if truth and np.any(upright)
        else None,
        "crouch_posture_rad": {
            n: float(posture[i]) for i, n in enumerate(nao.JOINT_NAMES) if n[1:] in LEG_JOINTS
        },
        **({backend.name: report} if report is not None else {}),
        "config": config_to_mapping(cfg),
    }


def _plot(path: Path, t, fsr_zmp, true_zmp, fall_time, pushes, world: bool) -> None:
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
    axes[0].set_title("Standing NAO: centre of pressure, FSR vs true (world frame)" if world
                      else "Standing NAO: FSR centre of pressure (level frame)")  # fmt: skip
    axes[1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
