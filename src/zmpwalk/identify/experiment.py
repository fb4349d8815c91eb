"""Identification experiments on a standing robot, through the :class:`Robot` interface only.

The robot stands on both feet in the walk's start stance (:func:`stance`). For each axis the CoM
target of the whole-body IK (the walk's own path from a CoM to joint targets) is moved by a
schedule (:func:`axis_schedule`): rest, steps ``+a, 0, -a, 0`` each held long enough for the
compliance mode to settle, then a tapered logarithmic chirp, then rest. The measured CoM is
the encoder CoM (eq. 11) rotated by the IMU orientation and placed by legged odometry on the
two planted feet, as the walk engine measures it.

Safety (for a real robot): the robot is first ramped from wherever its encoders say it is into
the stance; all excitations are bounded (:class:`~zmpwalk.identify.config.IdentifyConfig`) and
start and end at rest; every tick the run aborts (:class:`IdentificationAborted`, after a
second holding the stance) if the robot reports a fall, the torso tilt departs from its start by
more than ``tilt_limit`` or the measured CoM strays ``com_error_limit`` from its target; an
operator's interrupt (Ctrl-C) also returns the robot to the stance before it stops.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TextIO

import numpy as np

from zmpwalk.gait.plan import FootstepPlanner
from zmpwalk.identify.config import IdentifyConfig
from zmpwalk.nao import kinematics
from zmpwalk.nao.interface import Robot, SensorFrame
from zmpwalk.nao.odometry import encoder_com_level, level_to_world_offset
from zmpwalk.nao.whole_body import WholeBodyIK, pose_matrix

if TYPE_CHECKING:  # the root configuration composes [identify]: named in annotations only
    from zmpwalk.config import Config

__all__ = [
    "Stance",
    "Segment",
    "Schedule",
    "Recording",
    "IdentificationAborted",
    "stance",
    "axis_schedule",
    "run_experiments",
]

AXES = {"x": 0, "y": 1}
HOLD_AFTER_ABORT_S = 1.0


class IdentificationAborted(RuntimeError):
    """The robot left the safe envelope during an experiment (the message says how)."""


@dataclass(frozen=True)
class Stance:
    """The standing configuration: sole poses (4x4, world), nominal CoM (3,), joint angles."""

    left: np.ndarray
    right: np.ndarray
    com: np.ndarray
    q: np.ndarray


@dataclass(frozen=True)
class Segment:
    """One experiment within an axis's schedule: ticks ``[start, stop)``.

    ``kind``: ``"rest"``, ``"step"`` (``size``: the CoM target's jump at ``start`` [m]) or
    ``"chirp"``."""

    name: str
    kind: str
    start: int
    stop: int
    size: float = 0.0


@dataclass(frozen=True)
class Schedule:
    """The CoM target offset ``u`` (n,) [m] along one axis, tick by tick, and its segments."""

    u: np.ndarray
    segments: tuple[Segment, ...]


@dataclass
class Recording:
    """What one axis's experiments measured, one row per control tick.

    ``u``: commanded CoM offset along the axis [m]; ``y``: the measured (encoder + IMU) CoM
    offset along it [m] (both relative to the stance); ``y_cross``: the measured offset along
    the other axis; ``truth``: the true CoM offset when the backend provides it (simulation),
    else None; ``tilt``: torso tilt from the IMU [rad]; ``zmp``: the FSRs' ZMP offset along the
    axis [m] (relative to the stance's CoM, placed like ``y``; as the FSRs report it, late by
    their delay). ``y[k]`` and ``zmp[k]`` are read at tick ``k`` before ``u[k]`` is
    commanded."""

    axis: str
    dt: float
    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    y_cross: np.ndarray
    tilt: np.ndarray
    segments: tuple[Segment, ...]
    truth: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)
    zmp: np.ndarray | None = None


def stance(cfg: Config, base_posture: np.ndarray, iterations: int = 20) -> Stance:
    """The walk's start stance (feet of a one-step plan, CoM ``com_height`` above its first
    reference ZMP: what :func:`zmpwalk.engine.walk.standing_posture` stands in)."""
    planner = FootstepPlanner(cfg.gait, 1, (0.0, 0.0, 0.0), ts=cfg.model.ts)
    poses = planner.plan.foot_poses(0)
    ref = planner.plan.window(0, 1)
    left = pose_matrix(poses["left"][1], poses["left"][0])
    right = pose_matrix(poses["right"][1], poses["right"][0])
    com = np.array([ref.zmp_x[0], ref.zmp_y[0], cfg.model.com_height])
    ik = WholeBodyIK(base_posture, iterations=iterations, torso_pitch=cfg.engine.torso_pitch)
    sol = ik.solve(com, left, right, 0.0, check=True)
    if sol.clipped or not sol.com_error < 1e-6:
        raise ValueError(
            f"model.com_height = {cfg.model.com_height} m cannot be reached standing "
            f"(CoM error {sol.com_error:.3g} m, joint limits hit: {sol.clipped})"
        )
    return Stance(left=left, right=right, com=com, q=sol.q)


def _ticks(seconds: float, dt: float) -> int:
    return int(round(seconds / dt))


def axis_schedule(icfg: IdentifyConfig, dt: float) -> Schedule:
    """The CoM target offset of one axis's experiments (see the module docstring)."""
    a, hold = icfg.step_amplitude, _ticks(icfg.step_hold_s, dt)
    parts: list[np.ndarray] = [np.zeros(_ticks(icfg.settle_s, dt))]
    segments = [Segment("rest", "rest", 0, len(parts[0]))]
    start = len(parts[0])
    level = 0.0
    for name, target in (("step +a", a), ("step back", 0.0), ("step -a", -a), ("step home", 0.0)):
        parts.append(np.full(hold, target))
        segments.append(Segment(name, "step", start, start + hold, size=target - level))
        start += hold
        level = target
    if icfg.chirp_amplitude > 0:
        n = _ticks(icfg.chirp_duration_s, dt)
        tc = np.arange(n) * dt
        f0, f1, dur = icfg.chirp_f0_hz, icfg.chirp_f1_hz, icfg.chirp_duration_s
        rate = math.log(f1 / f0) / dur
        phase = 2 * math.pi * f0 * (np.exp(rate * tc) - 1.0) / rate
        ramp = np.clip(np.minimum(tc, dur - tc) / icfg.ramp_s, 0.0, 1.0)
        taper = 0.5 - 0.5 * np.cos(math.pi * ramp)
        tail = _ticks(icfg.step_hold_s, dt)  # the response dies out: part of the chirp record
        parts.append(np.concatenate([icfg.chirp_amplitude * taper * np.sin(phase), np.zeros(tail)]))
        segments.append(Segment("chirp", "chirp", start, start + n + tail))
    return Schedule(u=np.concatenate(parts), segments=tuple(segments))


class _Probe:
    """Measures the CoM the way the walk does and checks the safety envelope every tick."""

    def __init__(self, robot: Robot, st: Stance, icfg: IdentifyConfig):
        self.robot, self.st, self.icfg = robot, st, icfg
        self.body = kinematics.BodyModel()
        self.planned = {"left": st.left[:2, 3], "right": st.right[:2, 3]}
        self.tilt0 = self.tilt(robot.read())

    @staticmethod
    def tilt(frame: SensorFrame) -> float:
        return float(math.acos(min(1.0, max(-1.0, frame.imu_rot[2, 2]))))

    def measure(self, frame: SensorFrame) -> tuple[np.ndarray, np.ndarray]:
        """(2,) each: the measured CoM and the FSRs' ZMP as offsets from the stance's nominal
        CoM (world x, y) [m], both placed by legged odometry on the two planted feet."""
        off = level_to_world_offset(frame, self.planned, ("left", "right")) - self.st.com[:2]
        com = encoder_com_level(frame, self.body.com(frame.q))[:2] + off
        return com, np.asarray(frame.zmp, dtype=float)[:2] + off

    def check(self, frame: SensorFrame, com: np.ndarray, target: np.ndarray) -> str | None:
        """Why the run must stop now, or None."""
        if self.robot.fallen:
            return f"the robot reports a fall at t = {self.robot.fall_time:.2f} s"
        tilt = self.tilt(frame)
        if abs(tilt - self.tilt0) > self.icfg.tilt_limit:
            return (
                f"torso tilt {tilt:.3f} rad departed from its start {self.tilt0:.3f} rad by more "
                f"than identify.tilt_limit = {self.icfg.tilt_limit} rad"
            )
        err = float(np.linalg.norm(com - target))
        if err > self.icfg.com_error_limit:
            return (
                f"measured CoM {err * 1e3:.1f} mm from its target (identify.com_error_limit = "
                f"{self.icfg.com_error_limit * 1e3:.0f} mm)"
            )
        return None


def _ramp_in(robot: Robot, q_stand: np.ndarray, seconds: float) -> None:
    """Move the joint targets from the encoders' posture to the stance (smoothstep), then hold
    the stance for the same time."""
    q0 = np.array(robot.read().q, dtype=float)
    n = max(1, _ticks(seconds, robot.control_dt))
    for k in range(1, 2 * n + 1):
        s = min(k / n, 1.0)
        robot.command(q0 + (3 * s * s - 2 * s * s * s) * (q_stand - q0))
        robot.step()


def _hold(robot: Robot, q_stand: np.ndarray) -> None:
    for _ in range(_ticks(HOLD_AFTER_ABORT_S, robot.control_dt)):
        robot.command(q_stand)
        robot.step()


def _abort(robot: Robot, q_stand: np.ndarray, reason: str) -> None:
    _hold(robot, q_stand)
    raise IdentificationAborted(f"identification aborted: {reason}; the robot holds its stance")


def _run_axis(
    robot: Robot, probe: _Probe, ik: WholeBodyIK, axis: str, schedule: Schedule,
    truth: Callable[[], np.ndarray] | None,
) -> Recording:  # fmt: skip
    st, i = probe.st, AXES[axis]
    n = len(schedule.u)
    t, y, tilt, zmp = np.zeros(n), np.zeros((n, 2)), np.zeros(n), np.zeros((n, 2))
    true = np.zeros((n, 2)) if truth is not None else None
    direction = np.zeros(2)
    direction[i] = 1.0
    for k in range(n):
        frame = robot.read()
        t[k], tilt[k] = frame.t, probe.tilt(frame)
        y[k], zmp[k] = probe.measure(frame)
        if true is not None:
            true[k] = np.asarray(truth())[:2] - st.com[:2]
        target = direction * (schedule.u[k - 1] if k else 0.0)  # what the robot was sent
        reason = probe.check(frame, y[k], target)
        if reason is not None:
            _abort(robot, st.q, f"{reason} (axis {axis}, t = {frame.t:.2f} s)")
        com = st.com.copy()
        com[i] += schedule.u[k]
        robot.command(ik.solve(com, st.left, st.right, 0.0).q)
        robot.step()
    return Recording(
        axis=axis, dt=robot.control_dt, t=t, u=schedule.u.copy(), y=y[:, i].copy(),
        y_cross=y[:, 1 - i].copy(), tilt=tilt, segments=schedule.segments,
        truth=None if true is None else true[:, i].copy(), zmp=zmp[:, i].copy(),
    )  # fmt: skip


def run_experiments(
    robot: Robot,
    cfg: Config,
    base_posture: np.ndarray,
    truth: Callable[[], np.ndarray] | None = None,
    stream: TextIO | None = None,
) -> list[Recording]:
    """Run the experiments of ``cfg.identify`` on ``robot`` (standing on both feet).

    ``base_posture``: arm and head angles to keep (the legs come from the IK); ``truth``: a
    simulation's true world CoM of the current tick (logged beside the measurement), or None.
    Raises :class:`IdentificationAborted` when the robot leaves the safe envelope.
    """
    icfg: IdentifyConfig = cfg.identify
    st = stance(cfg, base_posture)
    _ramp_in(robot, st.q, icfg.ramp_s)
    probe = _Probe(robot, st, icfg)
    ik = WholeBodyIK(st.q, iterations=icfg.ik_iterations, torso_pitch=cfg.engine.torso_pitch)
    schedule = axis_schedule(icfg, robot.control_dt)
    out = []
    for axis in icfg.axes:
        if stream is not None:
            print(
                f"  axis {axis}: steps of {icfg.step_amplitude * 1e3:.1f} mm, chirp "
                f"{icfg.chirp_amplitude * 1e3:.1f} mm {icfg.chirp_f0_hz:g}-{icfg.chirp_f1_hz:g} Hz"
                f" ({len(schedule.u) * robot.control_dt:.0f} s)",
                file=stream, flush=True,
            )  # fmt: skip
        try:
            out.append(_run_axis(robot, probe, ik, axis, schedule, truth))
        except KeyboardInterrupt:  # stopped by the operator: back to the stance, then stop
            _hold(robot, st.q)
            raise
    return out
