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
from zmpwalk.gait.timeline import Phase, PhaseTiming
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

    The plan holds its steps and samples them on demand (design note ``docs/design/tick.md``,
    "The rolling plan"): :meth:`window` computes the reference and support geometry of the ticks
    asked for from the closed-form timeline (:class:`PhaseTiming`) and the few steps they
    cover, so its cost depends on the window's length, never on the walk's. ``steps`` may hold
    only the first steps of a longer walk (``n_steps`` in all, the planner adds the rest as the
    walk goes); a window or a foot state of a tick whose steps are not planned yet is an error.

    Whole-plan arrays (length ``n_samples``, sampled once when first read, for plots and tests;
    they need every step): ``zmp_x``, ``zmp_y``, ``theta``, ``cos_theta``, ``sin_theta``,
    ``center_x``, ``center_y``, ``phase``, ``step_of``, ``times``; the same as a window by
    :attr:`reference`.
    """

    def __init__(
        self,
        cfg: GaitConfig,
        timing: PhaseTiming,
        start: tuple[Footstep, Footstep],
        steps: Sequence[Step],
        command_clips: Sequence[CommandClip] = (),
        n_steps: int | None = None,
    ):
        if not steps:
            raise ValueError("a walk plan needs at least one step")
        self.cfg = cfg
        self.timing = timing
        self.ts = timing.ts
        self.start_stance = start
        self.steps: tuple[Step, ...] = tuple(steps)
        self.command_clips: tuple[CommandClip, ...] = tuple(command_clips)
        self.n_steps = len(self.steps) if n_steps is None else int(n_steps)
        if self.n_steps < len(self.steps):
            raise ValueError(f"n_steps = {self.n_steps} < the {len(self.steps)} steps planned")
        self.n_samples = timing.n_samples(self.n_steps)
        self._smooth = cfg.zmp_transition == "smooth"
        self._buffer: tuple[int, int, dict[str, np.ndarray]] | None = None
        self._whole: dict[str, np.ndarray] | None = None
        #: the swing trajectories built so far, by step (:meth:`trajectory`)
        self.trajectories: dict[int, SwingTrajectory] = {}
        self._stand1 = None

    # ---------------------------------------------------------------- the timeline, closed form
    @property
    def complete(self) -> bool:
        """Every step of the walk is planned (the final stance is known)."""
        return len(self.steps) == self.n_steps

    @property
    def final_stance(self) -> tuple[Footstep, Footstep]:
        """(left, right) soles after the closing step (needs every step planned)."""
        if not self.complete:
            raise ValueError(
                f"the final stance needs all {self.n_steps} steps; {len(self.steps)} are planned"
            )
        last = self.steps[-1]
        return (last.target, last.support) if last.target.side == "left" else (
            last.support, last.target)  # fmt: skip

    def locate(self, k: int) -> tuple[int, int, int, float]:
        """(segment, step in progress or next, step in single support or -1, blend weight) of
        tick ``k`` (0 <= k < n_samples), from the timeline alone (:func:`sample_layout`'s
        segments: stand, shift, per step single and double support, final stand)."""
        tm, n = self.timing, self.n_steps
        base = tm.initial_stand + tm.initial_shift
        if k < tm.initial_stand:
            return 0, 0, -1, 1.0
        if k < base:
            return 1, 0, -1, self._blend(k - tm.initial_stand, tm.initial_shift)
        period = tm.single + tm.double
        j = min((k - base) // period, n - 1)
        local = k - base - j * period
        if local < tm.single:
            return 2 + 2 * j, j, j, 1.0
        if j < n - 1:
            return 3 + 2 * j, j + 1, -1, self._blend(local - tm.single, tm.double)
        if local < tm.single + tm.final_shift:
            return 3 + 2 * j, -1, -1, self._blend(local - tm.single, tm.final_shift)
        return 2 + 2 * n, -1, -1, 1.0

    def _blend(self, i: int, length: int) -> float:
        w = (i + 1) / max(length, 1)
        return w * w * (3.0 - 2.0 * w) if self._smooth else w

    def phase_at(self, k: int) -> Phase:
        """Contact phase of tick ``k``."""
        j = self.locate(self.check_tick(k))[2]
        if j < 0:
            return Phase.DOUBLE
        side = self._step(j).support.side
        return Phase.LEFT_SUPPORT if side == "left" else Phase.RIGHT_SUPPORT

    def step_index_at(self, k: int) -> int:
        """The step in progress at tick ``k`` (in double support the next one; -1: none left)."""
        return self.locate(self.check_tick(k))[1]

    def first_step_after(self, k: int) -> int:
        """The first step whose single support begins after tick ``k`` (``n_steps``: none)."""
        tm = self.timing
        base = tm.initial_stand + tm.initial_shift
        if k < base:
            return 0
        return min((k - base) // (tm.single + tm.double) + 1, self.n_steps)

    def _step(self, j: int) -> Step:
        if j >= len(self.steps):
            raise ValueError(
                f"step {j} is not planned yet ({len(self.steps)} of {self.n_steps} steps are): "
                "the planner's horizon is shorter than the window asked for"
            )
        return self.steps[j]

    # ---------------------------------------------------------------- sampling
    def _ends(self, segment: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(begin, end) values (zmp_x, zmp_y, center_x, center_y, theta) of a segment."""
        n = self.n_steps
        if segment <= 1:
            stand0 = self._stand0()
            return stand0, (stand0 if segment == 0 else self._support_values(0))
        if segment == 2 + 2 * n:
            stand1 = self._final_values()
            return stand1, stand1
        j, double = divmod(segment - 2, 2)
        begin = self._support_values(j)
        if not double:
            return begin, begin
        return begin, (self._support_values(j + 1) if j + 1 < n else self._final_values())

    def _support_values(self, j: int) -> tuple[float, ...]:
        sup = self._step(j).support
        return (*_zmp_point(sup, self.cfg), sup.x, sup.y, sup.theta)

    def _stand0(self) -> tuple[float, ...]:
        left0, right0 = self.start_stance
        mid = _mid_pose(left0, right0)
        first = self._step(0).support  # the stance yaw continuous with the first support's
        return (*_mid_zmp(left0, right0, self.cfg), mid[0], mid[1],
                first.theta + wrap_angle(mid[2] - first.theta))  # fmt: skip

    def _final_values(self) -> tuple[float, ...]:
        if self._stand1 is None:
            left1, right1 = self.final_stance
            last = self.steps[-1].support
            mid = _mid_pose(left1, right1)
            self._stand1 = (*_mid_zmp(left1, right1, self.cfg), mid[0], mid[1],
                            last.theta + wrap_angle(mid[2] - last.theta))  # fmt: skip
        return self._stand1

    def _segment(self, seg: int) -> tuple[int, int, bool]:
        """(first tick, length, blended) of segment ``seg``."""
        tm, n = self.timing, self.n_steps
        if seg == 0:
            return 0, tm.initial_stand, False
        if seg == 1:
            return tm.initial_stand, tm.initial_shift, True
        if seg == 2 + 2 * n:
            start = tm.ss_begin(n - 1) + tm.single + tm.final_shift
            return start, self.n_samples - start, False
        j, double = divmod(seg - 2, 2)
        if not double:
            return tm.ss_begin(j), tm.single, False
        return tm.ss_begin(j) + tm.single, tm.double if j + 1 < n else tm.final_shift, True

    def _sample(self, k0: int, k1: int) -> dict[str, np.ndarray]:
        """The arrays of ticks ``k0 .. k1 - 1`` (within the plan): the segments they cross
        (:meth:`locate`), each one's values blended between its two ends by the timeline's
        weights, all ticks at once."""
        n = self.n_steps
        begins, ends, starts, lengths, counts, blended, codes, steps_of = ([] for _ in range(8))
        k = k0
        seg = self.locate(k0)[0]
        while k < k1:
            start, length, blend = self._segment(seg)
            if length <= 0:  # an empty stand
                seg += 1
                continue
            stop = min(start + length, k1)
            b, e = self._ends(seg)
            begins.append(b)
            ends.append(e)
            starts.append(start)
            lengths.append(length if blend else 0)
            counts.append(stop - k)
            j, double = divmod(seg - 2, 2)
            code, step_of = int(Phase.DOUBLE), 0
            if seg >= 2:
                if seg == 2 + 2 * n or (double and j == n - 1):
                    step_of = -1
                elif double:
                    step_of = j + 1
                else:
                    step_of = j
                    side = self._step(j).support.side
                    code = int(Phase.LEFT_SUPPORT if side == "left" else Phase.RIGHT_SUPPORT)
            codes.append(code)
            steps_of.append(step_of)
            k = stop
            seg += 1
        counts = np.array(counts)
        t = np.arange(k0, k1)
        start = np.repeat(starts, counts)
        length = np.repeat(lengths, counts)
        weight = np.where(length > 0, (t - start + 1) / np.maximum(length, 1), 1.0)
        if self._smooth:
            weight = np.where(length > 0, weight * weight * (3.0 - 2.0 * weight), 1.0)
        begin = np.repeat(np.array(begins), counts, axis=0)
        values = begin + weight[:, None] * (np.repeat(np.array(ends), counts, axis=0) - begin)
        if not np.all(np.isfinite(values)):
            raise ValueError("walk plan: non-finite reference (check the command and start)")
        th = values[:, 4]
        arrays = {
            "zmp_x": values[:, 0], "zmp_y": values[:, 1], "theta": th, "cos_theta": np.cos(th),
            "sin_theta": np.sin(th), "center_x": values[:, 2], "center_y": values[:, 3],
            "phase": np.repeat(np.array(codes, dtype=np.int8), counts),
            "step_of": np.repeat(np.array(steps_of, dtype=np.int32), counts),
        }  # fmt: skip
        out = {}
        for name, arr in arrays.items():
            arr = np.ascontiguousarray(arr)
            arr.flags.writeable = False
            out[name] = arr
        return out

    _NAMES = ("zmp_x", "zmp_y", "theta", "cos_theta", "sin_theta", "center_x", "center_y",
              "phase")  # fmt: skip

    def _whole_plan(self) -> dict[str, np.ndarray]:
        if self._whole is None:
            if not self.complete:
                raise ValueError(
                    f"the whole plan needs all {self.n_steps} steps; {len(self.steps)} are planned"
                )
            self._whole = self._sample(0, self.n_samples)
            times = np.arange(self.n_samples) * self.ts
            times.flags.writeable = False
            self._whole["times"] = times
        return self._whole

    def __getattr__(self, name: str):
        if name in WalkPlan._NAMES or name in ("step_of", "times"):
            return self._whole_plan()[name]
        raise AttributeError(f"'WalkPlan' object has no attribute {name!r}")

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

        The samples come from a buffer of the plan sampled from ``k`` to one step period beyond
        the window (:meth:`_sample`), computed when a window leaves it: about once a step.
        """
        k = self.check_tick(k)
        if isinstance(length, bool) or not isinstance(length, (int, np.integer)) or length < 1:
            raise ValueError(f"length must be an integer >= 1, got {length!r}")
        end = k + int(length)
        if end > self.n_samples and not extend:
            raise ValueError(
                f"horizon k + length = {end} is longer than the plan ({self.n_samples} "
                "samples); pass extend=True to repeat the final stance"
            )
        inside = min(end, self.n_samples)
        buf = self._buffer
        if buf is None or k < buf[0] or inside > buf[1]:
            if self._whole is not None:
                buf = (0, self.n_samples, self._whole)
            else:
                tm = self.timing
                upto = min(self.n_samples, max(inside, k + int(length) + tm.single + tm.double))
                upto = self._plannable(inside, upto)
                buf = (k, upto, self._sample(k, upto))
            self._buffer = buf
        b0, arrays = buf[0], buf[2]
        fields = {name: arrays[name][k - b0 : inside - b0] for name in WalkPlan._NAMES}
        if end > self.n_samples:
            tail = self._final_values()
            pad = end - self.n_samples
            last = {"zmp_x": tail[0], "zmp_y": tail[1], "center_x": tail[2],
                    "center_y": tail[3], "theta": tail[4], "cos_theta": math.cos(tail[4]),
                    "sin_theta": math.sin(tail[4]), "phase": int(Phase.DOUBLE)}  # fmt: skip
            for name in WalkPlan._NAMES:
                arr = np.concatenate((fields[name], np.full(pad, last[name],
                                                            dtype=fields[name].dtype)))
                arr.flags.writeable = False
                fields[name] = arr
        return ReferenceWindow(
            k0=k, sole_length=self.cfg.sole_length, sole_width=self.cfg.sole_width, **fields
        )

    def _plannable(self, needed: int, upto: int) -> int:
        """``upto`` cut back to the ticks the planned steps can sample (at least ``needed``)."""
        if self.complete:
            return upto
        # a double support after step j needs step j + 1's support: sample up to its swing
        last = len(self.steps) - 1
        limit = self.timing.ss_begin(last) + self.timing.single
        return max(needed, min(upto, limit))

    def shifted(self, j: int, dx: float, dy: float) -> WalkPlan:
        """This plan with step ``j``'s landing pose and every later footstep moved by (dx, dy).

        The reference moves with them: not before step ``j`` lands, by the blend weight in the
        double support that follows, fully afterwards. Not for the last step (whose landing
        moves only half the final stance). Costs the planned steps after ``j``.
        """
        if not 0 <= j < self.n_steps - 1 or j >= len(self.steps):
            raise ValueError(f"j must be a planned step index in [0, {self.n_steps - 1}), "
                             f"got {j!r}")  # fmt: skip

        dx, dy = float(dx), float(dy)
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"shift must be finite, got ({dx!r}, {dy!r})")

        def move(f: Footstep) -> Footstep:
            return Footstep.trusted(f.x + dx, f.y + dy, f.theta, f.side)

        steps = list(self.steps[:j])
        for st in self.steps[j:]:
            steps.append(Step(
                st.index, st.swing_side,
                st.support if st.index <= j else move(st.support),
                st.start if st.index <= j + 1 else move(st.start),
                move(st.target), st.command, st.ss_begin, st.ss_end, st.clipped,
            ))  # fmt: skip
        out = WalkPlan(self.cfg, self.timing, self.start_stance, steps, self.command_clips,
                       self.n_steps)  # fmt: skip
        out.trajectories.update({i: t for i, t in self.trajectories.items() if j - 2 <= i < j})
        return out

    def trajectory(self, step_index: int) -> SwingTrajectory:
        """Swing trajectory of a step with the configured method and height (built once)."""
        traj = self.trajectories.get(step_index)
        if traj is None:
            st = self._step(step_index)
            traj = SwingTrajectory(
                st.start.matrix(), st.target.matrix(), self.cfg.swing_trajectory,
                self.cfg.swing_height,
            )  # fmt: skip
            self.trajectories[step_index] = traj
        return traj

    def foot_state(self, k: int) -> FootState:
        """Contact state at tick ``k`` (see :class:`FootState`)."""
        k = self.check_tick(k)
        _, j, support, _ = self.locate(k)
        if j < 0:
            left, right = self.final_stance
            return FootState(k, Phase.DOUBLE, left, right, None, None, None, None, None, None,
                             None)  # fmt: skip
        st = self._step(j)
        feet = {st.support.side: st.support, st.swing_side: st.start}
        if support < 0:  # before step j: its support and swing-start feet are down
            return FootState(
                k, Phase.DOUBLE, feet["left"], feet["right"], None, None, None, None, None, None,
                j,
            )  # fmt: skip
        code = Phase.LEFT_SUPPORT if st.support.side == "left" else Phase.RIGHT_SUPPORT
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


def first_swing_side(command: Sequence[float]) -> str:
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
    until: int | None = None,
) -> list[Step]:
    """The steps of a walk (pure function): ``commands[j]`` per step, ``corrections[j] =
    (ex, ey, kp)`` the step correction of step ``j`` (eq. 36); steps ``len(kept) .. until - 1``
    (default: to the last command) are planned from the state the ``kept`` steps leave."""
    steps = list(kept)
    if steps:
        feet = {steps[-1].target.side: steps[-1].target, steps[-1].support.side: steps[-1].support}
        swing = other_side(steps[-1].swing_side)
    else:
        feet = {"left": start[0], "right": start[1]}
        swing = first_swing_side(commands[0])
    for j in range(len(steps), len(commands) if until is None else min(until, len(commands))):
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

    ``horizon_ticks``: plan the steps only as far as ``horizon_ticks`` beyond the latest tick
    the planner was told of (:meth:`advance`, called every tick by the walk engine), and add
    steps as the walk goes (the rolling plan, ``docs/design/tick.md``); every change then costs
    the steps within that horizon, not the walk's. ``None`` (the default) plans every step at
    once.
    """

    def __init__(
        self,
        cfg: GaitConfig | None = None,
        n_steps: int = 30,
        command: Sequence[float] = (0.0, 0.0, 0.0),
        ts: float = 0.01,
        start: tuple[Footstep, Footstep] | None = None,
        horizon_ticks: int | None = None,
    ):
        self.cfg = GaitConfig() if cfg is None else cfg
        if not isinstance(self.cfg, GaitConfig):
            raise ValueError(f"cfg must be a GaitConfig, got {type(cfg).__name__}")
        self.n_steps = _check_n_steps(n_steps)
        if horizon_ticks is not None and (
            isinstance(horizon_ticks, bool) or not isinstance(horizon_ticks, (int, np.integer))
            or horizon_ticks < 1
        ):  # fmt: skip
            raise ValueError(
                f"horizon_ticks must be None or an integer >= 1, got {horizon_ticks!r}"
            )
        self.horizon_ticks = None if horizon_ticks is None else int(horizon_ticks)
        self.timing = PhaseTiming.from_config(self.cfg, ts)
        self.start = _check_stance(start) or standing_stance(cfg=self.cfg)
        if len(command) != 3:
            raise ValueError(f"command must be (vx, vy, wz), got {command!r}")
        clip = clip_command(*command, self.cfg)
        self._clips = [clip]
        self.stop_ramp_steps = self.cfg.stop_ramp_steps  # 0 once the walk is open-ended
        self.per_step = False  # True once per-step commands were given (set_step_commands)
        self._k = 0  # the latest tick the planner was told of
        walking = start_ramp([clip.applied] * (self.n_steps - 1), self.cfg.start_ramp_steps)
        self._commands = stop_ramp(walking, self.stop_ramp_steps) + [(0.0, 0.0, 0.0)]
        self._corrections: dict[int, tuple[float, float, float]] = {}
        self._steps = build_steps(self.cfg, self.timing, self.start, self._commands, {},
                                  until=self.planned_steps(0))  # fmt: skip
        self._plan = self._sampled(self._steps)

    @property
    def plan(self) -> WalkPlan:
        return self._plan

    @property
    def steps(self) -> tuple[Step, ...]:
        """The steps planned so far (all of them without a horizon)."""
        return tuple(self._steps)

    @property
    def commands(self) -> Sequence[tuple[float, float, float]]:
        """The command of every step of the walk (after clipping and ramps); not copied (read
        only: :meth:`replace_commands` changes them)."""
        return self._commands

    def step_list(self) -> Sequence[Step]:
        """The steps planned so far, not copied (for a planner built on this one: read only)."""
        return self._steps

    def replace_commands(
        self, first: int, commands: Sequence[tuple[float, float, float]],
        per_step: bool | None = None,
    ) -> None:  # fmt: skip
        """The commands of steps ``first ..`` replaced by ``commands`` (the walk then has
        ``first + len(commands)`` steps; the last command should be the closing (0, 0, 0));
        those steps are replanned. ``per_step``: the commands came per step (walking to a
        target: no stop ramp is undone on them)."""
        self._commands = self._commands[:first] + [tuple(float(v) for v in c) for c in commands]
        self.n_steps = len(self._commands)
        if per_step is not None:
            self.per_step = bool(per_step)
        self._replan(first)

    def cancel_stop_ramp(self, first: int) -> bool:
        """Steps ``first ..`` get their commands back in full (no ramp-down before the closing
        step, ``gait.stop_ramp_steps``); per-step commands are kept as given. Returns whether
        the commands changed."""
        if not self.stop_ramp_steps or self.per_step or first >= self.n_steps - 1:
            return False
        n_walking = self.n_steps - 1
        for j in range(first, n_walking):
            f = stop_factor(j, n_walking, self.stop_ramp_steps)
            self._commands[j] = tuple(v / f for v in self._commands[j])
        self.stop_ramp_steps = 0
        self._replan(first)
        return True

    def _sampled(self, steps: Sequence[Step]) -> WalkPlan:
        """The plan of ``steps``; the swing trajectories of the current plan's steps that did
        not change are kept (a re-anchoring rebuilds the steps, rarely the swing in progress)."""
        plan = WalkPlan(self.cfg, self.timing, self.start, steps, self._clips, self.n_steps)
        old = getattr(self, "_plan", None)
        if old is not None:
            first = self.first_unstarted(self._k) - 2  # the swings still to come or in progress
            for i, traj in old.trajectories.items():
                if first <= i < len(steps) and i < len(old.steps):
                    a, b = old.steps[i], steps[i]
                    if a is b or (a.start == b.start and a.target == b.target):
                        plan.trajectories[i] = traj
        return plan

    def planned_steps(self, k: int) -> int:
        """How many steps the plan holds at tick ``k``: every step without a horizon, else
        those whose single support begins by ``k + horizon_ticks`` and one more (a window
        through a double support needs the next support)."""
        if self.horizon_ticks is None:
            return self.n_steps
        return min(self.first_unstarted(k + self.horizon_ticks) + 1, self.n_steps)

    def advance(self, k: int) -> bool:
        """Tell the planner the walk is at tick ``k``: the steps that came within the horizon
        are planned (a few Step objects, about once a step). Returns whether the plan grew."""
        self._k = max(self._k, int(k))
        until = self.planned_steps(self._k)
        if until <= len(self._steps):
            return False
        self._grow(until)
        return True

    def _grow(self, until: int) -> None:
        self._steps = build_steps(self.cfg, self.timing, self.start, self._commands,
                                  self._corrections, self._steps, until)  # fmt: skip
        self._plan = self._sampled(self._steps)

    def _replan(self, first: int) -> None:
        self._steps = build_steps(
            self.cfg,
            self.timing,
            self.start,
            self._commands,
            self._corrections,
            self._steps[:first],
            max(first, self.planned_steps(self._k)),
        )
        self._plan = self._sampled(self._steps)

    def first_unstarted(self, k: int) -> int:
        """The first step whose single support has not begun at tick ``k`` (``n_steps``: none),
        from the timeline alone."""
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"k must be an integer tick >= 0, got {k!r}")
        tm = self.timing
        base = tm.initial_stand + tm.initial_shift
        if k < base:
            return 0
        return min((int(k) - base) // (tm.single + tm.double) + 1, self.n_steps)

    def set_command(self, vx: float, vy: float, wz: float, k: int = 0) -> CommandClip:
        """New walk command from tick ``k`` on: replans the steps not yet started at ``k``.

        Returns the clipping report (also appended to ``plan.command_clips``). The closing step
        stays last; a command arriving after it has begun changes nothing.
        """
        clip = clip_command(vx, vy, wz, self.cfg)
        first = self.first_unstarted(k)
        self._k = max(self._k, int(k))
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
        _, j, support, _ = plan.locate(k)
        if support < 0:  # double support: no foot swings
            return None
        if len(zmp_error_xy) != 2:
            raise ValueError(f"zmp_error_xy must hold 2 values (x, y), got {len(zmp_error_xy)}")
        ex, ey = zmp_error_xy
        support = self._steps[j].support
        nominal, _ = next_footstep(support, self._commands[j], self.cfg)
        corrected = correct_step(nominal, (ex, ey), kp, support, self.cfg)
        self._corrections[j] = (float(ex), float(ey), float(kp))
        current = self._steps[j].target
        if corrected.theta != current.theta or j == self.n_steps - 1:
            self._replan(j)
        else:
            self._plan = self._plan.shifted(j, corrected.x - current.x, corrected.y - current.y)
            self._steps = list(self._plan.steps)
        return self._steps[j].target

    def window(self, k: int, length: int, extend: bool = True) -> ReferenceWindow:
        return self._plan.window(k, length, extend)

    def foot_state(self, k: int) -> FootState:
        return self._plan.foot_state(k)
