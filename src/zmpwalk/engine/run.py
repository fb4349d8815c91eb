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
  full configuration), written however the run ends, atomically (a temporary name renamed), with
  ``"outcome"``: ``completed``, ``fell``, ``interrupted`` (SIGINT or SIGTERM, ``interrupted_by``),
  ``sim_unstable`` (the physics health check, :mod:`zmpwalk.sim.health`, stopped the run; it
  never counts as a walk) or ``error`` (with ``"error"``); ``steps_completed`` counts the steps
  landed before the end; ``files`` lists the files that exist;
- ``zmp_x.png``, ``zmp_y.png``, ``bias.png`` (:mod:`zmpwalk.engine.plots`, Figs. 11-13);
- ``walk.mp4`` with ``video=True`` (a frame every 4th tick, 25 fps, written as it goes; a
  renderer that fails costs the video, with one warning, not the walk).

A fall ends the run (``engine.fall_stop``) and is reported in the metrics (``fell``), not raised.
The folder must not hold another run (:func:`~zmpwalk.engine.harness.claim_run_dir`).
"""

from __future__ import annotations

import dataclasses
import math
import signal
import sys
import time
from collections.abc import Iterable
from datetime import datetime
from pathlib import Path
from typing import TextIO

import numpy as np

from zmpwalk.config import Config, config_to_mapping
from zmpwalk.engine import metrics as walk_metrics
from zmpwalk.engine.commands import KEY_HELP, STOP, CommandSource, ScheduleSource, Velocity
from zmpwalk.engine.harness import (
    Interrupted,
    OptionalVideo,
    ProgressBar,
    RunDirError,
    claim_run_dir,
    outcome_of,
    push_record,
    signals_deferred,
    to_json,
    warn,
    write_json_atomic,
)
from zmpwalk.engine.logcolumns import read_columns
from zmpwalk.engine.pauses import CollectorOutsideTicks
from zmpwalk.engine.record import LOG_COLUMNS
from zmpwalk.engine.runlog import BackgroundRunLog, RunLog
from zmpwalk.gait.envelope import envelope_clip, gait_for_commands
from zmpwalk.geometry import mean_angle, yaw_of
from zmpwalk.nao.disturbances import Push

__all__ = ["run_walk", "RUN_LOG_COLUMNS", "new_run_dir", "push_record", "to_json"]

RUN_LOG_COLUMNS = LOG_COLUMNS  # the fields of TickRecord, in order

OPEN_ENDED_STEPS = 16  # the first plan of a walk driven by a command source (then rolling)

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




def _heading(truth) -> float:
    """Mean yaw of the true feet [rad] (the initial walking direction)."""
    return mean_angle(yaw_of(truth.foot_rot_left), yaw_of(truth.foot_rot_right))


def _check_arguments(cfg, pushes, out: Path) -> tuple[Push, ...]:
    if not isinstance(cfg, Config):
        raise ValueError(f"cfg must be a zmpwalk.config.Config, got {type(cfg).__name__}")
    pushes = tuple(pushes)
    for p in pushes:
        if not isinstance(p, Push):
            raise ValueError(f"pushes must be Push objects (parse_push), got {type(p).__name__}")
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out {str(out)!r} exists and is not a folder")
    return pushes


@dataclasses.dataclass
class _Walk:
    """The state of one run, filled as it goes (the engine is None if the start failed)."""

    cfg: Config
    out: Path
    pushes: tuple[Push, ...]
    stream: TextIO
    engine: object = None
    robot: object = None
    rows: int = 0  # ticks logged (the log and the metrics count the same ticks)
    overrun_warned: bool = False
    error: BaseException | None = None
    heading: float = 0.0
    wall: float = 0.0
    video: OptionalVideo | None = None
    plots: bool = True
    commands: CommandSource | None = None
    target: tuple[float, float, float] | None = None
    viewer: bool = False
    view: object = None
    requested: tuple[float, float, float] | None = None  # the command line's command
    clipped: list = dataclasses.field(default_factory=list)  # clips before the walk
    start_frame: tuple[float, float, float] = (0.0, 0.0, 0.0)
    backend: object = None


def _start(cfg: Config, pushes: tuple[Push, ...], run: _Walk):
    """The backend's robot (default: the simulated NAO) standing in the start posture and the
    walk engine driving it (the viewer opened first, so that its keys reach the command source;
    a target set)."""
    from zmpwalk.engine.walk import WalkEngine, standing_posture

    backend = run.backend
    q0 = standing_posture(cfg, backend.base_posture(cfg))
    with signals_deferred():  # a signal inside an extension's import turns into an ImportError
        backend.prepare()
    robot = backend.open(cfg, q0, pushes)  # a real robot's stand-up can be interrupted
    try:
        if abs(robot.control_dt - cfg.model.ts) > 1e-12:
            raise ValueError(f"the robot runs at {robot.control_dt} s, the designs at "
                             f"model.ts = {cfg.model.ts} s")  # fmt: skip
        if (run.viewer and hasattr(robot, "open_viewer")
                and robot.open_viewer(key_callback=getattr(run.commands, "key", None))):
            print(KEY_HELP, file=run.stream)
        engine = WalkEngine(cfg, robot, q0)
        engine.open_ended = run.commands is not None
        if run.target is not None:
            engine.set_target(*run.target)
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
    overwrite: bool = False,
    plots: bool = True,
    commands: CommandSource | None = None,
    target: tuple[float, float, float] | None = None,
    viewer: bool = False,
    backend=None,
    view=None,
) -> dict:
    """Walk the simulated NAO under ``cfg`` and write the run's files to ``out_dir``.

    Args:
        cfg: the whole configuration (controller, command and steps in ``cfg.engine``; sensors,
            ground and physics in ``cfg.sensors`` / ``cfg.robot``).
        out_dir: output folder (created; :func:`~zmpwalk.engine.harness.claim_run_dir`).
        pushes: pushes on the torso during the walk.
        video: also write ``walk.mp4`` (if the renderer fails: one warning, no video,
            ``metrics["video_error"]``).
        progress: draw a progress bar on ``stream``.
        stream: where the progress bar and warnings go (default ``sys.stderr``).
        overwrite: replace another run's files in ``out_dir`` (else refused).
        plots: write the plots (``zmp_x.png``, ``zmp_y.png``, ``bias.png``).
        commands: a command source polled every tick (:mod:`zmpwalk.engine.commands`; a
            schedule, the viewer's keyboard); the walk then lasts until it stands (a schedule
            ending on 0,0,0, a stop key) or ``engine.max_duration_s``.
        target: walk to this torso pose (x, y, theta) of the start frame and stop there.
        viewer: open the live MuJoCo viewer when a display exists (its arrow keys drive the
            walk: :data:`zmpwalk.engine.commands.KEY_HELP`); headless, one message and on.
        view: the live browser view (:class:`~zmpwalk.view.live.LivePublisher`): every
            tick's record is handed to it after its truth is filled (never blocking: the view
            drops frames, never ticks).
        backend: the robot (:mod:`zmpwalk.backends`; default the simulator). Every
            design is retimed to its control period (:func:`zmpwalk.engine.period.retime`);
            truth columns are filled only where it has them (``Robot.has_truth``).

    Returns:
        The metrics (as written to ``metrics.json``), ``outcome`` "completed" or "fell".

    Raises:
        ValueError: bad arguments (before any simulation).
        RunDirError: ``out_dir`` is a file, cannot be created or holds another run.
        SimulationUnstable, KeyboardInterrupt (``Interrupted`` for SIGINT/SIGTERM) or any other
        exception of the engine or the robot: after ``metrics.json`` (``"outcome"``
        "sim_unstable", "interrupted" or "error"), the log so far and the plots are written.
    """
    out = Path(out_dir)
    pushes = _check_arguments(cfg, pushes, out)
    stream = sys.stderr if stream is None else stream
    from zmpwalk.backends import SimBackend
    from zmpwalk.engine.period import configured

    backend = SimBackend() if backend is None else backend
    if viewer and not backend.has_display():
        warn(stream, "no display for the viewer, running headless")
        viewer = False
    cfg = configured(cfg, backend)
    requested = (cfg.engine.speed, cfg.engine.lateral, cfg.engine.turn)
    cfg, commands, warnings = steered_config(cfg, commands, target, viewer)
    for message in warnings:
        warn(stream, message)
    run = _Walk(cfg, out, pushes, stream, plots=plots, commands=commands, target=target,
                viewer=viewer, backend=backend, view=view, requested=requested,
                clipped=[w for w in warnings if "clipped" in w])  # fmt: skip
    t_start = time.perf_counter()
    claimed = False
    try:
        with signals_deferred():  # once the folder is ours, any end writes its metrics
            claim_run_dir(out, overwrite)
            claimed = True
        run.engine, run.robot = _start(cfg, pushes, run)
        for message in run.engine.clip_messages:
            warn(stream, message)
        run.engine.messages.clear()
        if run.robot.has_truth:
            run.start_frame = _start_frame(run.robot.truth())
        run.heading = run.start_frame[2]
        run.video = OptionalVideo(out / FILES["video"], stream, enabled=video)
        _drive(run, progress)
    except BaseException as exc:  # noqa: B036 - recorded in metrics.json, then re-raised
        if not claimed:
            raise
        run.error = exc
    run.wall = time.perf_counter() - t_start
    _close(run)
    result = _finish(run)
    if run.error is not None:
        name = result.get("interrupted_by") or type(run.error).__name__
        warn(
            stream,
            f"walk ended by {name} after {run.rows} ticks "
            f"({result['outcome']}); log, metrics and plots so far are in {out}/",
        )
        raise run.error
    return result


def _drive(run: _Walk, progress: bool) -> None:
    """Tick the engine to the end of the plan (or the fall, ``engine.fall_stop``), logging each
    tick's record with its ground truth."""
    engine, robot, cfg = run.engine, run.robot, run.cfg
    support = walk_metrics.SupportCheck(cfg.gait.sole_length, cfg.gait.sole_width)
    fall_stop = cfg.engine.fall_stop
    max_ticks = round(cfg.engine.max_duration_s / cfg.model.ts)
    period_us = cfg.model.ts * 1e6
    bar = ProgressBar(
        min(engine.plan.n_samples, max_ticks + 400), f"walk {cfg.engine.controller}", run.stream,
        enabled=progress,
    )  # fmt: skip
    try:
        paced = getattr(run.backend, "paced", False)  # a real robot: no file I/O in the loop
        log_type = BackgroundRunLog if paced else RunLog
        log_file = run.out / FILES["log"]
        with log_type(log_file, RUN_LOG_COLUMNS) as log, CollectorOutsideTicks() as gc:
            while not engine.finished:
                if run.commands is not None or engine.k >= max_ticks:
                    _steer(engine, run.commands, engine.k >= max_ticks, run.stream)
                record = engine.tick()
                if robot.has_truth:
                    truth = robot.truth()
                    record.add_truth(truth, robot.torso_tilt(), *support.check(truth))
                else:  # a real robot: its own tilt, the time the next frame is read
                    record.t_truth, record.torso_tilt = record.t + cfg.model.ts, robot.torso_tilt()
                with signals_deferred():  # the log and the metrics count the same ticks
                    log.append(record)
                    run.rows = log.rows
                if run.view is not None:
                    run.view.publish(record)  # never blocks; the view drops frames
                if record.tick_us > period_us and not run.overrun_warned:
                    run.overrun_warned = True
                    warn(run.stream, f"tick at t = {record.t:.2f} s took {record.tick_us / 1e3:.1f}"
                         f" ms, more than the {period_us / 1e3:g} ms control period (counted in "
                         "metrics.json deadline_misses; warned once)")
                run.video.capture(robot)
                gc.between_ticks()
                if (robot.fallen and fall_stop) or robot.stop_reason:
                    break
                bar.update(engine.k, f"t {record.t:5.2f} s  step {record.step}")
    finally:
        bar.close("fell" if robot.fallen else "")


def _close(run: _Walk) -> None:
    if run.video is not None:
        run.video.close()
    if run.robot is not None:
        try:
            run.robot.close()
        except Exception:  # noqa: BLE001 - a renderer that fails to close must not hide the run
            pass


def _plan(run: _Walk):
    if run.engine is not None:
        return run.engine.plan
    from zmpwalk.gait.plan import FootstepPlanner

    e = run.cfg.engine
    return FootstepPlanner(run.cfg.gait, e.steps, (e.speed, e.lateral, e.turn),
                           ts=run.cfg.model.ts).plan  # fmt: skip


def _finish(run: _Walk) -> dict:
    """Write ``metrics.json`` (atomically), then the plots, then ``metrics.json`` again with
    the files that exist; an interruption while plotting marks the run interrupted."""
    cfg, robot = run.cfg, run.robot
    fell = robot is not None and robot.fallen
    plan = _plan(run)
    columns = read_columns(run.out / FILES["log"], run.rows)
    timing = plan.timing
    result = walk_metrics.summarize_walk(
        columns,
        ss_begin=[timing.ss_begin(j) for j in range(plan.n_steps)],
        ss_end=[timing.ss_begin(j) + timing.single for j in range(plan.n_steps)],
        ts=cfg.model.ts,
        fall_time=robot.fall_time if fell else None,
        wall_time_s=run.wall,
        heading=run.heading,
    )
    if run.engine is not None:
        result.update(_poses(run.engine, columns, run.start_frame))
    result.update(_context(run, plan, columns))
    if robot is not None:
        result.update(_backend_context(run.backend, robot, columns))
    _mark(result, run)
    write_json_atomic(run.out / FILES["metrics"], result)
    if columns.rows and run.plots:
        try:
            _plots(run, columns, result)
        except KeyboardInterrupt as exc:
            run.error = run.error or exc
            _mark(result, run)
        except Exception as exc:  # noqa: BLE001 - the plots are optional: say why, go on
            warn(run.stream, f"the plots failed ({type(exc).__name__}: {exc})")
    result["files"] = _files(run.out)
    write_json_atomic(run.out / FILES["metrics"], result)
    return to_json(result)


def _mark(result: dict, run: _Walk) -> None:
    """The outcome, and what ended the run if it did not end by itself."""
    error = run.error
    result["outcome"] = outcome_of(error, result["fell"])
    result.pop("error", None)
    result.pop("interrupted_by", None)
    if isinstance(error, KeyboardInterrupt):
        result["interrupted_by"] = (
            signal.Signals(error.signum).name if isinstance(error, Interrupted) else "SIGINT"
        )
    elif error is not None:
        result["error"] = f"{type(error).__name__}: {error}"
    if run.video is not None and run.video.enabled:
        result["video_error"] = run.video.error


def _files(out: Path) -> dict:
    return {k: v for k, v in FILES.items() if (out / v).is_file()}


def _plots(run: _Walk, columns: dict, result: dict) -> None:
    from zmpwalk.engine.plots import write_plots

    cfg = run.cfg
    label = f"{cfg.engine.controller}, {cfg.sensors.profile} sensors"
    if not run.robot.has_truth:
        label = f"{cfg.engine.controller}, {run.backend.name} robot: no ground truth"
    foot_bias = None
    if cfg.sensors.profile == "realistic":
        foot_bias = {"left": cfg.sensors.zmp_bias_left, "right": cfg.sensors.zmp_bias_right}
    write_plots(run.out, columns, label=label, fall_time=result["fall_time_s"],
                pushes=run.pushes, foot_bias=foot_bias)  # fmt: skip


def _backend_context(backend, robot, columns: dict) -> dict:
    """The robot that ran, what its backend counted, and the tracking every backend can see:
    the estimated ZMP against the reference (``zmp_rmse_estimated_m``, no truth needed)."""
    est = walk_metrics.zmp_tracking(
        np.column_stack([columns["zmp_ref_x"], columns["zmp_ref_y"]]),
        np.column_stack([columns["zmp_est_x"], columns["zmp_est_y"]]),
    )
    out = {
        "robot": backend.name,
        "has_truth": bool(robot.has_truth),
        "stop_reason": robot.stop_reason,
        "zmp_rmse_estimated_m": dict(zip("xy", est["rmse"] or (None, None), strict=True)),
    }
    if hasattr(robot, "report"):
        out[backend.name] = robot.report()
        out["missed_frames"] = out[backend.name].get("missed_frames")
    if not robot.has_truth:
        out["sensors"] = "real robot"
    return out


def _context(run: _Walk, plan, columns) -> dict:
    """What ran (command, pushes, controller statistics, files, configuration)."""
    cfg, engine = run.cfg, run.engine
    applied = next((c.applied for c in plan.command_clips), None)
    controller = getattr(engine, "controller", None)
    stats = getattr(getattr(controller, "controller", None), "stats", None)
    qp = dataclasses.asdict(stats) if dataclasses.is_dataclass(stats) else None
    clips = run.clipped + [c.message() for c in plan.command_clips if c.clipped]
    vx, vy, wz = run.requested or (cfg.engine.speed, cfg.engine.lateral, cfg.engine.turn)
    return {
        "controller": cfg.engine.controller,
        "sensors": cfg.sensors.profile,
        "terrain": cfg.robot.ground,
        "commanded": {"vx": vx, "vy": vy, "wz": wz},
        "commanded_applied": None
        if applied is None
        else {"vx": applied[0], "vy": applied[1], "wz": applied[2]},
        "clipped_commands": clips,
        "clipped_steps": sum(1 for s in plan.steps if s.clipped),
        "planned_duration_s": plan.n_samples * cfg.model.ts,
        "pushes": [push_record(p) for p in run.pushes],
        "qp": qp,
        "qp_status_counts": columns.qp_status_counts or None,
        "log_rows": columns.rows,
        "out_dir": str(run.out),
        "files": _files(run.out),
        "config": config_to_mapping(cfg),
    }


def _start_frame(truth) -> tuple[float, float, float]:
    """The start frame: the true feet's midpoint, x along their mean yaw."""
    return (
        0.5 * (truth.foot_pos_left[0] + truth.foot_pos_right[0]),
        0.5 * (truth.foot_pos_left[1] + truth.foot_pos_right[1]),
        _heading(truth),
    )


def steered_config(
    cfg: Config, commands: CommandSource | None, target, viewer: bool
) -> tuple[Config, CommandSource | None, list[str]]:
    """The configuration a steered walk runs with, its command source, and the warnings.

    With a command source, a target or the viewer the walk's length comes from them
    (``engine.max_duration_s`` at most) and the engine starts from a zero command; the gait is
    the default one if every known command fits its timing, else the fast one
    (:func:`zmpwalk.gait.envelope.gait_for_commands`; a keyboard can ask anything). A command
    or schedule value beyond the envelope gives a clip warning here, before the walk.
    """
    from zmpwalk.engine.commands import KeyboardSource

    if target is not None:
        values = tuple(float(v) for v in target)
        if len(values) != 3 or not all(math.isfinite(v) for v in values):
            raise ValueError(f"target must be 3 finite numbers (x, y, theta), got {target!r}")
    if viewer and commands is None:
        commands = KeyboardSource()
    if commands is None and target is None:
        # one command: the fast gait when it is beyond the default envelope, clipped (its
        # direction kept) to the fast gait's: a larger request never walks slower
        eng = cfg.engine
        command = (eng.speed, eng.lateral, eng.turn)
        gait = gait_for_commands(cfg.gait, [command])
        clip = envelope_clip(*command, gait)  # the axes share the envelope's budget
        if not clip.clipped:
            return dataclasses.replace(cfg, gait=gait), None, []
        vx, vy, wz = clip.applied
        engine = dataclasses.replace(cfg.engine, speed=vx, lateral=vy, turn=wz)
        return dataclasses.replace(cfg, gait=gait, engine=engine), None, [clip.message()]
    known = commands.commands if isinstance(commands, ScheduleSource) else []
    live = commands is not None and not isinstance(commands, ScheduleSource)
    gait = gait_for_commands(cfg.gait, [tuple(c) for c in known], live=live)
    warnings = []
    for t, v in getattr(commands, "rows", []):
        clip = envelope_clip(*v, gait)
        if clip.clipped:
            warnings.append(f"--commands t = {t:g} s: {clip.message()}")
    # a rolling horizon of steps when commands arrive while walking (WalkEngine.open_ended)
    steps = OPEN_ENDED_STEPS if commands is not None else 2
    engine = dataclasses.replace(cfg.engine, speed=0.0, lateral=0.0, turn=0.0, steps=steps)
    return dataclasses.replace(cfg, gait=gait, engine=engine), commands, warnings


def _steer(engine, commands, out_of_time: bool, stream) -> None:
    """One poll of the command source (and the stop at the maximum duration)."""
    if out_of_time:
        if not engine.planner.stopped:
            warn(stream, "the walk reached engine.max_duration_s: stopping")
            engine.stop()
        return
    cmd = commands.poll(engine.ticks * engine.model.ts)
    if cmd is STOP:
        engine.stop()
    elif isinstance(cmd, Velocity):
        engine.set_command(cmd.vx, cmd.vy, cmd.wz)
        if isinstance(commands, ScheduleSource):  # its clips were reported before the walk
            engine.messages.clear()
        for message in engine.messages:
            warn(stream, f"t = {engine.ticks * engine.model.ts:.2f} s: {message}")
        engine.messages.clear()


def _poses(engine, columns: dict, start_frame) -> dict:
    torso = np.column_stack([columns["torso_x"], columns["torso_y"], columns["torso_yaw"]])
    if len(torso) == 0:
        odometry = (math.nan, math.nan, math.nan)
    else:
        odometry = (columns["odom_x"][-1], columns["odom_y"][-1], columns["odom_yaw"][-1])
    return walk_metrics.pose_metrics(torso, engine.commanded_pose(), odometry, start_frame)
