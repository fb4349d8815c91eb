"""Walk plans: footstep sequence, phase timing, ZMP reference and support geometry per sample.

Timeline of a plan (ticks of ``ts``; all phases are whole numbers of ticks):

1. ``initial_stand_s``: both feet down, reference ZMP at the stance centre;
2. ``initial_shift_s``: double support, the ZMP moves onto the first support foot;
3. for every step: single support (``single_support_s``) on the support foot while the other
   foot swings, then double support (``double_support_s``) moving the ZMP to the landed foot;
   the last step is a closing step that puts the feet side by side, and its double support is
   ``final_shift_s`` moving the ZMP back to the stance centre;
4. ``final_stand_s``: standing, ZMP at the stance centre.

Support geometry per sample, in the form of the constrained LMPC (section IV-D, Fig. 7): the
reference ZMP ``zmp_x, zmp_y``, the support orientation ``theta`` and the centre of the
foot-sized support rectangle ``center_x, center_y``. In single support the rectangle is the
support sole; in double support it is a moving sole whose centre and yaw are interpolated from
the previous support foot to the next with the same weight as the reference ZMP. The reference
ZMP in a sole is the sole centre shifted by ``zmp_offset_x`` forward and ``zmp_offset_y`` inward.
``theta`` is continuous (not wrapped to [-pi, pi)).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from zmpwalk.gait.config import GaitConfig
from zmpwalk.gait.footsteps import (
    CommandClip,
    Footstep,
    clip_command,
    correct_step,
    next_footstep,
    other_side,
)
from zmpwalk.gait.ramps import start_ramp, stop_factor, stop_ramp
from zmpwalk.gait.swing import SwingTrajectory
from zmpwalk.gait.timeline import Phase, PhaseTiming, phase_codes, sample_layout
from zmpwalk.geometry import convex_hull, wrap_angle

__all__ = [
    "Phase",
    "PhaseTiming",
    "Step",
    "ReferenceWindow",
    "FootState",
    "WalkPlan",
    "plan_walk",
    "build_steps",
    "FootstepPlanner",
    "standing_stance",
]


@dataclasses.dataclass(frozen=True)
class Step:
    """One swing: the ``swing_side`` foot leaves ``start`` and lands on ``target``."""

    index: int
    swing_side: str
    support: Footstep
    start: Footstep
    target: Footstep
    command: tuple[float, float, float]
    ss_begin: int
    ss_end: int
    clipped: tuple[str, ...] = ()


@dataclasses.dataclass(frozen=True)
class ReferenceWindow:
    """Reference and support geometry for ticks ``k0 .. k0 + len - 1`` (read-only arrays).

    ``zmp_x, zmp_y``: reference ZMP [m]; ``theta``: support rectangle yaw [rad] (with
    ``cos_theta``, ``sin_theta`` precomputed); ``center_x, center_y``: centre of the support
    rectangle [m] of size ``sole_length`` x ``sole_width``; ``phase``: :class:`Phase` codes.
    """

    k0: int
    zmp_x: np.ndarray
    zmp_y: np.ndarray
    theta: np.ndarray
    cos_theta: np.ndarray
    sin_theta: np.ndarray
    center_x: np.ndarray
    center_y: np.ndarray
    phase: np.ndarray
    sole_length: float
    sole_width: float

    def __len__(self) -> int:
        return int(self.zmp_x.shape[0])


@dataclasses.dataclass(frozen=True)
class FootState:
    """Contact state at one tick.

    ``left``/``right``: the ground poses of the feet (the swing foot's lift-off pose while it
    swings). In single support ``swing_side``, ``swing_start``, ``swing_target``,
    ``swing_phase`` (``s = (k - ss_begin) / n_single`` in [0, 1)) and ``trajectory`` describe the
    swing; in double support they are ``None`` and ``both_on_ground`` is true. ``step_index`` is the
    step in progress or, in double support, the next step (``None`` once no step is left).
    """

    k: int
    phase: Phase
    left: Footstep
    right: Footstep
    support: Footstep | None
    swing_side: str | None
    swing_start: Footstep | None
    swing_target: Footstep | None
    swing_phase: float | None
    trajectory: SwingTrajectory | None
    step_index: int | None

    @property
    def both_on_ground(self) -> bool:
        return self.phase == Phase.DOUBLE

    def sole_matrices(self) -> dict[str, np.ndarray]:
        """4x4 world pose of each sole centre at this tick, the swing foot on its trajectory."""
        out = {"left": self.left.matrix(), "right": self.right.matrix()}
        if self.swing_side is not None:
            out[self.swing_side] = self.trajectory.matrix(self.swing_phase)
        return out


def standing_stance(
    x: float = 0.0, y: float = 0.0, theta: float = 0.0, cfg: GaitConfig | None = None
) -> tuple[Footstep, Footstep]:
    """Left and right sole centres of the standing stance about the walk frame (x, y, theta)."""
    cfg = GaitConfig() if cfg is None else cfg
    centre = Footstep(x, y, theta, "left")
    half = 0.5 * cfg.feet_separation
    return centre.compose(0.0, half, 0.0, "left"), centre.compose(0.0, -half, 0.0, "right")


def _zmp_point(foot: Footstep, cfg: GaitConfig) -> tuple[float, float]:
    return foot.point(cfg.zmp_offset_x, -foot.sign * cfg.zmp_offset_y)


def _mid_zmp(left: Footstep, right: Footstep, cfg: GaitConfig) -> tuple[float, float]:
    (ax, ay), (bx, by) = _zmp_point(left, cfg), _zmp_point(right, cfg)
    return (0.5 * (ax + bx), 0.5 * (ay + by))


def _mid_pose(a: Footstep, b: Footstep) -> tuple[float, float, float]:
    dth = wrap_angle(b.theta - a.theta)
    return (0.5 * (a.x + b.x), 0.5 * (a.y + b.y), a.theta + 0.5 * dth)


class WalkPlan:
    """An immutable walk plan sampled every ``ts`` (build it with :func:`plan_walk`).

    Whole-plan arrays (length ``n_samples``): ``zmp_x``, ``zmp_y``, ``theta``, ``cos_theta``,
    ``sin_theta``, ``center_x``, ``center_y``, ``phase``, ``times``; the same as a window by
    :attr:`reference`.
    """

    def __init__(
        self,
        cfg: GaitConfig,
        timing: PhaseTiming,
        start: tuple[Footstep, Footstep],
        steps: Sequence[Step],
        command_clips: Sequence[CommandClip] = (),
    ):
        if not steps:
            raise ValueError("a walk plan needs at least one step")
        self.cfg = cfg
        self.timing = timing
        self.ts = timing.ts
        self.start_stance = start
        self.steps: tuple[Step, ...] = tuple(steps)
        self.command_clips: tuple[CommandClip, ...] = tuple(command_clips)
        last = self.steps[-1]
        self.final_stance = (
            (last.target, last.support)
            if last.target.side == "left"
            else (last.support, last.target)
        )
        self.n_samples = timing.n_samples(len(self.steps))
        self._fill()
        self._trajectories: dict[int, SwingTrajectory] = {}

    # ---------------------------------------------------------------- construction of arrays
    def _fill(self) -> None:
        cfg, n = self.cfg, self.n_samples
        layout = sample_layout(self.timing, len(self.steps), cfg.zmp_transition == "smooth")
        # per segment: start and end values of (zmp_x, zmp_y, center_x, center_y, theta)
        left0, right0 = self.start_stance
        last = self.steps[-1]
        left1, right1 = self.final_stance
        mid0 = _mid_pose(left0, right0)
        mid1 = _mid_pose(left1, right1)
        # keep the stance yaws continuous with the first and last supports' (unwrapped) yaws
        first = self.steps[0].support
        mid0 = (mid0[0], mid0[1], first.theta + wrap_angle(mid0[2] - first.theta))
        mid1 = (mid1[0], mid1[1], last.support.theta + wrap_angle(mid1[2] - last.support.theta))
        stand0 = (*_mid_zmp(left0, right0, cfg), *mid0)
        stand1 = (*_mid_zmp(left1, right1, cfg), *mid1)
        supports = [(*_zmp_point(st.support, cfg), st.support.x, st.support.y, st.support.theta)
                    for st in self.steps]  # fmt: skip
        begin = [stand0, stand0]
        finish = [stand0, supports[0]]
        for j, sup in enumerate(supports):
            begin += [sup, sup]
            finish += [sup, supports[j + 1] if j + 1 < len(supports) else stand1]
        begin.append(stand1)
        finish.append(stand1)
        begin_arr = np.array(begin)[layout.segment]
        finish_arr = np.array(finish)[layout.segment]
        values = begin_arr + layout.weight[:, None] * (finish_arr - begin_arr)
        th = values[:, 4]
        arrays = {
            "zmp_x": values[:, 0], "zmp_y": values[:, 1], "theta": th, "cos_theta": np.cos(th),
            "sin_theta": np.sin(th), "center_x": values[:, 2], "center_y": values[:, 3],
            "phase": phase_codes(layout, self.steps),
        }  # fmt: skip
        for name, arr in arrays.items():
            if arr.shape != (n,) or not np.all(np.isfinite(arr)):
                raise ValueError(f"walk plan: non-finite {name} (check the command and start)")
            arr = np.ascontiguousarray(arr)
            arr.flags.writeable = False
            setattr(self, name, arr)
        self.step_of = layout.step_of
        self.times = layout.times
        self._tail = {name: getattr(self, name)[-1] for name in arrays}
        self._names = tuple(arrays)

    # ---------------------------------------------------------------- queries
    @property
    def duration_s(self) -> float:
        return self.n_samples * self.ts

    @property
    def footsteps(self) -> tuple[Footstep, ...]:
        """Every sole placement in order: the two start feet, then each step's landing pose."""
        return (*self.start_stance, *(s.target for s in self.steps))

    @property
    def clipped(self) -> bool:
        """True if the command or any step was clipped to the limits."""
        return any(c.clipped for c in self.command_clips) or any(s.clipped for s in self.steps)

    @property
    def reference(self) -> ReferenceWindow:
        """The whole plan as one window."""
        return self.window(0, self.n_samples, extend=False)

    def check_tick(self, k: int) -> int:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise ValueError(f"k must be an integer tick, got {k!r}")
        if not 0 <= k < self.n_samples:
            raise ValueError(f"k = {k} is outside the plan (0 <= k < {self.n_samples})")
        return int(k)

    def window(self, k: int, length: int, extend: bool = True) -> ReferenceWindow:
        """Reference ZMP and support geometry for ticks ``k .. k + length - 1``.

        Past the plan's end the window repeats the final stance if ``extend`` (the tail of the
        horizon at the end of a walk); with ``extend=False`` a window reaching past the end is a
        ``ValueError``. A start ``k`` outside the plan is always a ``ValueError``.
        """
        k = self.check_tick(k)
        if isinstance(length, bool) or not isinstance(length, (int, np.integer)) or length < 1:
            raise ValueError(f"length must be an integer >= 1, got {length!r}")
        end = k + int(length)
        fields = {}
        if end <= self.n_samples:
            for name in self._names:
                fields[name] = getattr(self, name)[k:end]
        else:
            if not extend:
                raise ValueError(
                    f"horizon k + length = {end} is longer than the plan ({self.n_samples} "
                    "samples); pass extend=True to repeat the final stance"
                )
            pad = end - self.n_samples
            for name in self._names:
                arr = np.concatenate(
                    (
                        getattr(self, name)[k:],
                        np.full(pad, self._tail[name], dtype=getattr(self, name).dtype),
                    )
                )
                arr.flags.writeable = False
                fields[name] = arr
        return ReferenceWindow(
            k0=k, sole_length=self.cfg.sole_length, sole_width=self.cfg.sole_width, **fields
        )

    def shifted(self, j: int, dx: float, dy: float) -> WalkPlan:
        """This plan with step ``j``'s landing pose and every later footstep moved by (dx, dy).

        The reference moves with them: not before step ``j`` lands, by the blend weight in the
        double support that follows, fully afterwards. Not for the last step (whose landing
        moves only half the final stance).
        """
        if not 0 <= j < len(self.steps) - 1:
            raise ValueError(f"j must be a step index in [0, {len(self.steps) - 1}), got {j!r}")

        dx, dy = float(dx), float(dy)
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"shift must be finite, got ({dx!r}, {dy!r})")

        def move(f: Footstep) -> Footstep:
            return Footstep._unchecked(f.x + dx, f.y + dy, f.theta, f.side)

        steps = list(self.steps[:j])
        for st in self.steps[j:]:
            steps.append(Step(
                st.index, st.swing_side,
                st.support if st.index <= j else move(st.support),
                st.start if st.index <= j + 1 else move(st.start),
                move(st.target), st.command, st.ss_begin, st.ss_end, st.clipped,
            ))  # fmt: skip
        out = object.__new__(WalkPlan)
        out.__dict__.update(self.__dict__)
        out.steps = tuple(steps)
        last = out.steps[-1]
        out.final_stance = (
            (last.target, last.support)
            if last.target.side == "left"
            else (last.support, last.target)
        )
        layout = sample_layout(self.timing, len(steps), self.cfg.zmp_transition == "smooth")
        seg = 3 + 2 * j  # the double support after step j
        ramp = np.where(
            layout.segment > seg, 1.0, np.where(layout.segment == seg, layout.weight, 0.0)
        )
        for name, delta in (("zmp_x", dx), ("zmp_y", dy), ("center_x", dx), ("center_y", dy)):
            arr = getattr(self, name) + delta * ramp
            arr.flags.writeable = False
            setattr(out, name, arr)
        out._tail = {name: getattr(out, name)[-1] for name in self._names}
        out._trajectories = {i: t for i, t in self._trajectories.items() if i < j}
        return out

    def trajectory(self, step_index: int) -> SwingTrajectory:
        """Swing trajectory of a step with the configured method and height (built once)."""
        traj = self._trajectories.get(step_index)
        if traj is None:
            st = self.steps[step_index]
            traj = SwingTrajectory(
                st.start.matrix(), st.target.matrix(), self.cfg.swing_trajectory,
                self.cfg.swing_height,
            )  # fmt: skip
            self._trajectories[step_index] = traj
        return traj

    def foot_state(self, k: int) -> FootState:
        """Contact state at tick ``k`` (see :class:`FootState`)."""
        k = self.check_tick(k)
        j = int(self.step_of[k])
        code = Phase(int(self.phase[k]))
        if j < 0:
            left, right = self.final_stance
            return FootState(k, code, left, right, None, None, None, None, None, None, None)
        st = self.steps[j]
        if code == Phase.DOUBLE:  # before step j: its support and swing-start feet are down
            feet = {st.support.side: st.support, st.swing_side: st.start}
            return FootState(
                k, code, feet["left"], feet["right"], None, None, None, None, None, None, j
            )
        feet = {st.support.side: st.support, st.swing_side: st.start}
        s = (k - st.ss_begin) / (st.ss_end - st.ss_begin)
        return FootState(
            k, code, feet["left"], feet["right"], st.support, st.swing_side, st.start,
            st.target, s, self.trajectory(j), j,
        )  # fmt: skip

    def feet_on_ground(self, k: int) -> tuple[Footstep, ...]:
        """Soles in contact at tick ``k``."""
        fs = self.foot_state(k)
        return (fs.support,) if fs.support is not None else (fs.left, fs.right)

    def support_polygon(self, k: int) -> np.ndarray:
        """(n, 2) counter-clockwise vertices of the support polygon at tick ``k``."""
        corners = [
            f.corners(self.cfg.sole_length, self.cfg.sole_width) for f in self.feet_on_ground(k)
        ]
        return convex_hull(np.vstack(corners))

    def foot_poses(
        self, k: int, method: str | None = None, height: float | None = None
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Pose ``(p (3,), R (3, 3))`` of each sole centre at tick ``k``, swing foot included."""
        fs = self.foot_state(k)
        out = {}
        for f in (fs.left, fs.right):
            out[f.side] = (np.array([f.x, f.y, 0.0]), f.rotation())
        if fs.swing_side is not None:
            traj = fs.trajectory
            if method is not None or height is not None:
                traj = SwingTrajectory(
                    fs.swing_start.matrix(), fs.swing_target.matrix(),
                    self.cfg.swing_trajectory if method is None else method,
                    self.cfg.swing_height if height is None else height,
                )  # fmt: skip
            out[fs.swing_side] = traj.pose(fs.swing_phase)
        return out


def _check_stance(start) -> tuple[Footstep, Footstep]:
    if start is None:
        return None
    if len(start) != 2 or not all(isinstance(f, Footstep) for f in start):
        raise ValueError("start must be None or a (left, right) pair of Footstep")
    left, right = start
    if left.side != "left" or right.side != "right":
        raise ValueError("start must be ordered (left foot, right foot)")
    return left, right


def _check_n_steps(n_steps: int) -> int:
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    return int(n_steps)


def _first_swing_side(command: Sequence[float]) -> str:
    vx, vy, wz = command
    if vy != 0.0:
        return "left" if vy > 0 else "right"
    if wz != 0.0:
        return "left" if wz > 0 else "right"
    return "left"


def build_steps(
    cfg: GaitConfig,
    timing: PhaseTiming,
    start: tuple[Footstep, Footstep],
    commands: Sequence[tuple[float, float, float]],
    corrections: dict[int, tuple[float, float, float]],
    kept: Sequence[Step] = (),
) -> list[Step]:
    """The steps of a walk (pure function): ``commands[j]`` per step, ``corrections[j] =
    (ex, ey, kp)`` the step correction of step ``j`` (eq. 36); steps ``len(kept) ..`` are planned
    from the state the ``kept`` steps leave."""
    steps = list(kept)
    if steps:
        feet = {steps[-1].target.side: steps[-1].target, steps[-1].support.side: steps[-1].support}
        swing = other_side(steps[-1].swing_side)
    else:
        feet = {"left": start[0], "right": start[1]}
        swing = _first_swing_side(commands[0])
    for j in range(len(steps), len(commands)):
        support = feet[other_side(swing)]
        target, reasons = next_footstep(support, commands[j], cfg)
        if j in corrections:
            ex, ey, kp = corrections[j]
            target = correct_step(target, (ex, ey), kp, support, cfg)
        begin = timing.ss_begin(j)
        steps.append(
            Step(j, swing, support, feet[swing], target, commands[j], begin, begin + timing.single,
                 reasons)
        )  # fmt: skip
        feet[swing] = target
        swing = other_side(swing)
    return steps


def plan_walk(
    command: Sequence[float],
    n_steps: int,
    cfg: GaitConfig | None = None,
    ts: float = 0.01,
    start: tuple[Footstep, Footstep] | None = None,
) -> WalkPlan:
    """Plan ``n_steps`` steps for the walk command ``(vx, vy, wz)`` [m/s, m/s, rad/s].

    The first ``n_steps - 1`` steps follow the (clipped, see ``plan.command_clips``) command, the
    last one closes the feet to a standing stance. ``start`` is the (left, right) stance the robot
    stands on (default: :func:`standing_stance` at the origin).
    """
    return FootstepPlanner(cfg, n_steps, command, ts=ts, start=start).plan


class FootstepPlanner:
    """Stateful planner: follows a walk command that may change at any tick.

    ``set_command`` replans every step whose single support has not begun; ``correct_step``
    applies the adaptive step correction (eq. 36) to the step in swing. ``plan`` is the current
    :class:`WalkPlan`; ``window`` and ``foot_state`` delegate to it.
    """

    def __init__(
        self,
        cfg: GaitConfig | None = None,
        n_steps: int = 30,
        command: Sequence[float] = (0.0, 0.0, 0.0),
        ts: float = 0.01,
        start: tuple[Footstep, Footstep] | None = None,
    ):
        self.cfg = GaitConfig() if cfg is None else cfg
        if not isinstance(self.cfg, GaitConfig):
            raise ValueError(f"cfg must be a GaitConfig, got {type(cfg).__name__}")
        self.n_steps = _check_n_steps(n_steps)
        self.timing = PhaseTiming.from_config(self.cfg, ts)
        self.start = _check_stance(start) or standing_stance(cfg=self.cfg)
        if len(command) != 3:
            raise ValueError(f"command must be (vx, vy, wz), got {command!r}")
        clip = clip_command(*command, self.cfg)
        self._clips = [clip]
        self.stop_ramp_steps = self.cfg.stop_ramp_steps  # 0 once the walk is open-ended
        self.per_step = False  # True once per-step commands were given (set_step_commands)
        walking = start_ramp([clip.applied] * (self.n_steps - 1), self.cfg.start_ramp_steps)
        self._commands = stop_ramp(walking, self.stop_ramp_steps) + [(0.0, 0.0, 0.0)]
        self._corrections: dict[int, tuple[float, float, float]] = {}
        self._steps = build_steps(self.cfg, self.timing, self.start, self._commands, {})
        self._plan = WalkPlan(self.cfg, self.timing, self.start, self._steps, self._clips)

    @property
    def plan(self) -> WalkPlan:
        return self._plan

    def _replan(self, first: int) -> None:
        self._steps = build_steps(
            self.cfg,
            self.timing,
            self.start,
            self._commands,
            self._corrections,
            self._steps[:first],
        )
        self._plan = WalkPlan(self.cfg, self.timing, self.start, self._steps, self._clips)

    def _first_unstarted(self, k: int) -> int:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"k must be an integer tick >= 0, got {k!r}")
        for st in self._steps:
            if st.ss_begin > k:
                return st.index
        return len(self._steps)

    def set_command(self, vx: float, vy: float, wz: float, k: int = 0) -> CommandClip:
        """New walk command from tick ``k`` on: replans the steps not yet started at ``k``.

        Returns the clipping report (also appended to ``plan.command_clips``). The closing step
        stays last; a command arriving after it has begun changes nothing.
        """
        clip = clip_command(vx, vy, wz, self.cfg)
        first = self._first_unstarted(k)
        self._clips.append(clip)
        n_walking = self.n_steps - 1
        for j in range(first, n_walking):
            f = stop_factor(j, n_walking, self.stop_ramp_steps)
            self._commands[j] = tuple(v * f for v in clip.applied)
        for j in [j for j in self._corrections if j >= first]:
            del self._corrections[j]
        self._replan(first)
        return clip

    def correct_step(self, k: int, zmp_error_xy: Sequence[float], kp: float | None = None):
        """Eq. 36 for the step swinging at tick ``k``: target = nominal + Kp z_e (bounded).

        The correction replaces any earlier one of the same step (it is not cumulative: eq. 36
        offsets the nominal reference) and the later steps follow the new landing pose. Returns
        the corrected target, or ``None`` when no foot swings at ``k``. Cheap enough for every
        tick: the later steps and the reference are shifted, not replanned (the stepping rule is
        translation invariant; the result equals a full replan).
        """
        kp = self.cfg.step_correction_gain if kp is None else kp
        plan = self._plan
        k = plan.check_tick(k)
        if plan.phase[k] == Phase.DOUBLE:
            return None
        j = int(plan.step_of[k])
        if len(zmp_error_xy) != 2:
            raise ValueError(f"zmp_error_xy must hold 2 values (x, y), got {len(zmp_error_xy)}")
        ex, ey = zmp_error_xy
        support = self._steps[j].support
        nominal, _ = next_footstep(support, self._commands[j], self.cfg)
        corrected = correct_step(nominal, (ex, ey), kp, support, self.cfg)
        self._corrections[j] = (float(ex), float(ey), float(kp))
        current = self._steps[j].target
        if corrected.theta != current.theta or j == len(self._steps) - 1:
            self._replan(j)
        else:
            self._plan = self._plan.shifted(j, corrected.x - current.x, corrected.y - current.y)
            self._steps = list(self._plan.steps)
        return self._steps[j].target

    def window(self, k: int, length: int, extend: bool = True) -> ReferenceWindow:
        return self._plan.window(k, length, extend)

    def foot_state(self, k: int) -> FootState:
        return self._plan.foot_state(k)
