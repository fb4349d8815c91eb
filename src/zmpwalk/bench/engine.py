"""The closed loop on the simulated NAO: one engine tick, the real-time factor, physics alone.

- ``engine.tick``: the row's ``tick_us`` of :meth:`zmpwalk.engine.walk.WalkEngine.tick`, the
  engine's own work per tick (sensors read, odometry, estimation, planning, control, swing, IK),
  without the physics step.
- ``sim.realtime_factor``: simulated time / wall time of the whole loop (engine tick including
  ``robot.step()``, i.e. physics at 1 kHz and the sensor model), ideal sensors.
- ``sim.physics_step``: ``MujocoNao.step()`` alone (10 ms of physics) with fixed joint targets.

The engine runs with the default configuration (constrained LMPC, exact solver) and ideal
sensors. While the engine is still being tuned the robot may fall early: the figures then cover
the ticks that ran, and the row's notes say so.
"""

from __future__ import annotations

import cProfile
import dataclasses
import io
import pstats
import time

import numpy as np

from zmpwalk.bench.timing import Samples

__all__ = [
    "bench_config", "time_engine_walk", "time_long_walk", "time_command_schedule",
    "random_schedule", "time_physics", "profile_engine",
]  # fmt: skip


def bench_config(steps: int):
    """The default :class:`~zmpwalk.config.Config` with ideal sensors and ``steps`` steps, as
    the simulator runs it (:func:`~zmpwalk.engine.period.configured`: the estimator designed
    for the ideal sensors' FSR delay, none, as ``zmpwalk walk --sensors ideal`` does)."""
    from zmpwalk.backends import SimBackend
    from zmpwalk.config import Config
    from zmpwalk.engine.period import configured

    cfg = Config()
    cfg = dataclasses.replace(
        cfg,
        sensors=dataclasses.replace(cfg.sensors, profile="ideal"),
        engine=dataclasses.replace(cfg.engine, steps=int(steps)),
    )
    return configured(cfg, SimBackend())


def _start(cfg):
    from zmpwalk.engine.walk import WalkEngine, standing_posture
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
    robot = MujocoNao(cfg.robot, cfg.sensors, posture=q0)
    return WalkEngine(cfg, robot, q0), robot, q0


def _walk(engine, robot, max_ticks, on_tick=None) -> str:
    """Tick until the plan ends, the robot falls or ``max_ticks``; returns why it stopped."""
    clock = time.perf_counter_ns
    n = 0
    while not engine.finished:
        if max_ticks is not None and n >= max_ticks:
            return f"stopped after {n} ticks (tick limit)"
        t0 = clock()
        try:
            row = engine.tick()
        except Exception as exc:  # report the state of the engine, do not hide it
            return f"engine raised {type(exc).__name__} at t = {robot.time:.2f} s: {exc}"
        t1 = clock()
        n += 1
        if on_tick is not None:
            on_tick(row, t1 - t0)
        if robot.fallen and engine.cfg.engine.fall_stop:
            return f"robot FELL at t = {robot.fall_time:.2f} s"
    return "plan finished"


def time_engine_walk(
    steps: int, walks: int = 1, warmup: int = 5, max_ticks: int | None = None
) -> dict:
    """Walk ``steps`` steps with the engine on :class:`MujocoNao`, ``walks`` times; per tick.

    Returns ``{"tick": Samples (tick_us), "controller": Samples (controller_us), "loop": Samples
    (wall time of engine.tick() incl. physics), "sim_time_s", "wall_time_s",
    "realtime_factor", "planned_s", "stops", ...}``. The first ``warmup`` ticks of each walk are
    excluded from the samples and from the real-time factor. Tags: the tick's QP had active rows.
    """
    if walks < 1:
        raise ValueError(f"walks must be >= 1, got {walks!r}")
    cfg = bench_config(steps)
    out = {"tick": Samples(), "controller": Samples(), "loop": Samples()}
    stops, ran, planned, dt = [], [], 0.0, cfg.robot.control_dt
    for _ in range(walks):
        engine, robot, _ = _start(cfg)
        count = [0]

        def on_tick(row, loop_ns, count=count):
            count[0] += 1
            if count[0] <= warmup:
                return
            tag = bool(row.qp_active)
            out["tick"].add(int(round(row.tick_us * 1000)), tag)
            out["controller"].add(int(round(row.controller_us * 1000)), tag)
            out["loop"].add(loop_ns, tag)

        stops.append(_walk(engine, robot, max_ticks, on_tick))
        ran.append(robot.time)
        planned = engine.plan.n_samples * dt
        robot.close()
    timed = len(out["loop"])
    wall = float(np.sum(out["loop"].select())) / 1e6
    sim_time = timed * dt
    out.update(
        walks=walks,
        sim_time_s=sim_time,
        wall_time_s=wall,
        realtime_factor=sim_time / wall if wall > 0 else float("nan"),
        planned_s=planned,
        ran_s=ran,
        stops=stops,
        stop="; ".join(sorted(set(stops))),
        controller_name=cfg.engine.controller,
        solver=cfg.lmpc.solver,
    )
    return out


def time_long_walk(steps: int, speed: float = 0.21) -> dict:
    """One walk of ``steps`` steps at ``speed`` [m/s] (default gait, ideal sensors): the
    engine tick over the whole walk, its changes of support included (the rolling plan keeps
    them bounded: ``docs/design/tick.md``). Returns ``{"tick": Samples, "ticks", "stop",
    "support_change": Samples}`` (the first single-support tick of each step)."""
    cfg = bench_config(steps)
    cfg = dataclasses.replace(cfg, engine=dataclasses.replace(cfg.engine, speed=float(speed)))
    engine, robot, _ = _start(cfg)
    out = {"tick": Samples(), "support_change": Samples()}
    last = [0]

    def on_tick(row, loop_ns):
        ns = int(round(row.tick_us * 1000))
        out["tick"].add(ns)
        if row.phase != 0 and last[0] == 0:
            out["support_change"].add(ns)
        last[0] = row.phase

    return _timed(engine, robot, on_tick, out)


def random_schedule(duration_s: float, seed: int = 0) -> list[tuple[float, tuple]]:
    """A command every 1-4 s for ``duration_s`` [s] over the default gait's envelope (vx
    -0.1..0.2 m/s, vy +-0.08 m/s, wz +-0.4 rad/s), each axis kept or zeroed at random; the
    last row stops the walk."""
    rng = np.random.default_rng(seed)
    rows, t = [], 0.0
    while t < duration_s:
        keep = rng.random(3) < (0.9, 0.4, 0.4)
        cmd = np.array([rng.uniform(-0.1, 0.2), rng.uniform(-0.08, 0.08), rng.uniform(-0.4, 0.4)])
        rows.append((t, tuple(float(v) for v in np.where(keep, cmd, 0.0))))
        t += float(rng.uniform(1.0, 4.0))
    rows.append((float(duration_s), (0.0, 0.0, 0.0)))
    return rows


def time_command_schedule(duration_s: float, seed: int = 0) -> dict:
    """An open-ended walk driven by :func:`random_schedule` (default gait, ideal sensors): the
    engine tick while commands change as it walks. Returns ``{"tick": Samples, "ticks",
    "stop", "commands"}``."""
    from zmpwalk.engine.run import OPEN_ENDED_STEPS

    cfg = bench_config(OPEN_ENDED_STEPS)
    engine, robot, _ = _start(cfg)
    engine.open_ended = True
    schedule = random_schedule(duration_s, seed)
    out = {"tick": Samples(), "commands": len(schedule)}
    pending = list(schedule)

    def on_tick(row, loop_ns):
        out["tick"].add(int(round(row.tick_us * 1000)))
        t = engine.ticks * engine.model.ts
        while pending and pending[0][0] <= t:
            _, cmd = pending.pop(0)
            if pending:
                engine.set_command(*cmd)
            else:
                engine.stop()

    return _timed(engine, robot, on_tick, out)


def _timed(engine, robot, on_tick, out: dict) -> dict:
    """Walk to the end with ``on_tick`` after each tick and the collector's slack-time work
    between ticks, as ``zmpwalk walk`` runs; ``out`` with the reason it stopped and the ticks."""
    gc_guard = _collector()
    with gc_guard:
        out["stop"] = _walk(engine, robot, None, _each_tick(on_tick, gc_guard))
    out["ticks"] = len(out["tick"])
    robot.close()
    return out


def _collector():
    from zmpwalk.engine.pauses import CollectorOutsideTicks

    return CollectorOutsideTicks()


def _each_tick(on_tick, gc_guard):
    """``on_tick`` followed by the collector's slack-time work, as ``zmpwalk walk`` runs."""

    def both(row, loop_ns):
        on_tick(row, loop_ns)
        gc_guard.between_ticks()

    return both


def time_physics(calls: int, warmup: int = 10) -> dict:
    """``MujocoNao.step()`` with the joint targets held at the standing posture."""
    cfg = bench_config(1)
    from zmpwalk.engine.walk import standing_posture
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.mujoco.robot import MujocoNao

    q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
    robot = MujocoNao(cfg.robot, cfg.sensors, posture=q0)
    robot.command(q0)
    for _ in range(warmup):
        robot.step()
    s = Samples()
    clock = time.perf_counter_ns
    for _ in range(calls):
        t0 = clock()
        robot.step()
        t1 = clock()
        s.add(t1 - t0)
    wall = float(np.sum(s.select())) / 1e6
    fallen = robot.fallen
    robot.close()
    return {
        "step": s,
        "realtime_factor": calls * robot.control_dt / wall,
        "fallen": fallen,
        "substeps": cfg.robot.substeps,
        "physics_dt": cfg.robot.physics_dt,
    }


def profile_engine(steps: int = 4, max_ticks: int | None = None, top: int = 30) -> str:
    """cProfile of the engine's ticks over a short walk: the top functions by cumulative time.

    The profile covers whole ``engine.tick()`` calls, so ``MujocoNao.step`` (physics, which
    ``tick_us`` excludes) appears in it as its own entry.
    """
    cfg = bench_config(steps)
    engine, robot, _ = _start(cfg)
    for _ in range(5):  # warm-up outside the profile
        engine.tick()
    prof = cProfile.Profile()
    prof.enable()
    stop = _walk(engine, robot, max_ticks)
    prof.disable()
    ticks = engine.k - 5
    robot.close()
    buf = io.StringIO()
    stats = pstats.Stats(prof, stream=buf)
    stats.strip_dirs().sort_stats("cumulative").print_stats(top)
    return f"{ticks} profiled ticks ({stop})\n" + buf.getvalue()
