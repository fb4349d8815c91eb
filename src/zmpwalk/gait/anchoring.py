"""A plan anchored on the measured feet that follows commands arriving while it walks.

Two plans are kept side by side:

- the **nominal** plan: the open-loop :class:`~zmpwalk.gait.plan.FootstepPlanner` of the commands
  actually applied (after clipping), from the start stance: where the commands ask the feet to
  go (``final_pose_commanded`` in the metrics comes from its final stance);
- the **anchored** plan, the one the engine walks: at every change of support (the engine's
  :meth:`SteeredPlanner.anchor`, with the support foot's pose measured by legged odometry) the
  steps from that one on are rebuilt relative to the measured support foot. The nominal steps
  are moved rigidly onto it (``D = measured (+) nominal^-1``, so what the controllers see starts
  from where the foot really is and the error does not accumulate in the reference), and the
  target of the step that begins is pulled back toward its nominal pose by ``path_gain`` (the
  shift bounded per step by ``path_max_shift_m`` / ``path_max_turn_rad`` and the landing kept
  reachable), which closes the loop on where the walk goes: a robot that lands its feet 8 mm
  long per step ends where it was sent instead of 9 % beyond.

``set_command`` (new velocity for the steps not yet started), ``stop`` (the next feasible step
closes the feet and the walk ends standing) and ``set_step_commands`` (a whole per-step command
list, used for walking to a target pose: :mod:`zmpwalk.gait.target`) change the nominal plan;
the anchored plan follows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from zmpwalk.gait.config import GaitConfig
from zmpwalk.gait.envelope import envelope_clip
from zmpwalk.gait.footsteps import CommandClip, Footstep, clip_to_reachable
from zmpwalk.gait.footsteps import correct_step as _correct_step
from zmpwalk.gait.plan import FootstepPlanner, Step, WalkPlan, build_steps

__all__ = [
    "transform_footstep", "blend_footstep", "partial_anchor", "anchored_steps", "SteeredPlanner",
]  # fmt: skip


def transform_footstep(pose: Footstep, old: Footstep, new: Footstep) -> Footstep:
    """``pose`` moved by the rigid motion that takes ``old`` onto ``new`` (yaw kept continuous)."""
    dth = new.theta - old.theta
    c, s = math.cos(dth), math.sin(dth)
    ex, ey = pose.x - old.x, pose.y - old.y
    return Footstep.trusted(
        new.x + c * ex - s * ey, new.y + s * ex + c * ey, pose.theta + dth, pose.side
    )


def blend_footstep(
    a: Footstep, b: Footstep, gain: float, max_shift: float, max_turn: float
) -> Footstep:
    """``a`` moved toward ``b`` by ``gain`` (0: ``a``, 1: ``b``), the move bounded per axis."""
    dx = min(max(gain * (b.x - a.x), -max_shift), max_shift)
    dy = min(max(gain * (b.y - a.y), -max_shift), max_shift)
    dth = min(max(gain * (b.theta - a.theta), -max_turn), max_turn)
    return Footstep.trusted(a.x + dx, a.y + dy, a.theta + dth, a.side)


def anchored_steps(
    nominal: Sequence[Step],
    kept: Sequence[Step],
    support: Footstep,
    cfg: GaitConfig,
    start: tuple[Footstep, Footstep],
) -> list[Step]:
    """Steps ``len(kept) ..`` of ``nominal`` rebuilt on the measured ``support`` (pure function).

    The first rebuilt step starts from ``support`` (the pose of its support foot as measured, or
    as the kept steps left it); its target is the nominal target moved rigidly with the support
    and then pulled back toward the nominal pose (``cfg.path_gain``, bounded; the closing step's
    yaw is not pulled, so the walk ends on parallel feet), kept reachable; the later steps
    follow that target rigidly.
    """
    first = len(kept)
    steps = list(kept)
    if first >= len(nominal):
        return steps
    nom = nominal[first]
    if support.side != nom.support.side:
        raise ValueError(
            f"step {first} stands on the {nom.support.side} foot, got a {support.side} support"
        )
    if steps:
        swing_start = steps[-1].support
    else:
        swing_start = start[0] if nom.swing_side == "left" else start[1]
    moved = transform_footstep(nom.target, nom.support, support)
    # the closing step keeps the feet parallel (a standing stance): no pull on its yaw
    closing = first == len(nominal) - 1
    max_turn = 0.0 if closing else cfg.path_max_turn_rad
    pulled = blend_footstep(moved, nom.target, cfg.path_gain, cfg.path_max_shift_m, max_turn)
    target, reasons = clip_to_reachable(support, pulled, cfg)
    steps.append(
        Step(nom.index, nom.swing_side, support, swing_start, target, nom.command, nom.ss_begin,
             nom.ss_end, tuple(dict.fromkeys(nom.clipped + reasons)))
    )  # fmt: skip
    prev_nominal, prev = nom.target, target
    for nom in nominal[first + 1 :]:
        target = transform_footstep(nom.target, prev_nominal, prev)
        steps.append(
            Step(nom.index, nom.swing_side, steps[-1].target, steps[-1].support, target,
                 nom.command, nom.ss_begin, nom.ss_end, nom.clipped)
        )  # fmt: skip
        prev_nominal, prev = nom.target, target
    return steps


def partial_anchor(planned: Footstep, measured: Footstep, cfg: GaitConfig) -> Footstep:
    """The support pose the plan is anchored on: ``planned`` moved toward ``measured`` by
    ``cfg.anchor_weights`` (forward, lateral in the planned foot's frame; yaw)."""
    wx, wy, wth = cfg.anchor_weights
    c, s = math.cos(planned.theta), math.sin(planned.theta)
    ex, ey = measured.x - planned.x, measured.y - planned.y
    fx, fy = wx * (c * ex + s * ey), wy * (-s * ex + c * ey)
    return Footstep.trusted(
        planned.x + c * fx - s * fy, planned.y + s * fx + c * fy,
        planned.theta + wth * (measured.theta - planned.theta), planned.side,
    )  # fmt: skip


def _moved_after(later: Sequence[Step], j: int, dx: float, dy: float) -> list[Step]:
    """The steps after step ``j`` following its landing moved by (dx, dy), as
    :meth:`~zmpwalk.gait.plan.WalkPlan.shifted` moves them: their supports and targets, and the
    swing starts from step ``j + 2`` on (step ``j + 1`` swings the foot that supported ``j``)."""

    def move(f: Footstep) -> Footstep:
        return Footstep.trusted(f.x + dx, f.y + dy, f.theta, f.side)

    return [
        Step(st.index, st.swing_side, move(st.support),
             move(st.start) if st.index > j + 1 else st.start, move(st.target), st.command,
             st.ss_begin, st.ss_end, st.clipped)  # fmt: skip
        for st in later
    ]


class _NominalPlanner(FootstepPlanner):
    """The nominal plan: its steps are rebuilt on every change, its sampled
    :class:`WalkPlan` only when asked for (the walk itself runs on the anchored plan)."""

    def _replan(self, first: int) -> None:
        self._steps = build_steps(
            self.cfg, self.timing, self.start, self._commands, self._corrections,
            self._steps[:first], max(first, self.planned_steps(self._k)),
        )  # fmt: skip
        self._plan = None

    def _grow(self, until: int) -> None:
        self._steps = build_steps(self.cfg, self.timing, self.start, self._commands,
                                  self._corrections, self._steps, until)  # fmt: skip
        self._plan = None

    @property
    def plan(self) -> WalkPlan:
        if self._plan is None:
            self._plan = self._sampled(self._steps)
        return self._plan

    def final_stance(self) -> tuple[Footstep, Footstep]:
        """(left, right) soles the commands end on: every step planned (costs the steps not
        planned yet, once; for the end of a walk, not for its ticks)."""
        steps = build_steps(self.cfg, self.timing, self.start, self._commands,
                            self._corrections, self._steps)  # fmt: skip
        last = steps[-1]
        return (last.target, last.support) if last.target.side == "left" else (
            last.support, last.target)  # fmt: skip


class SteeredPlanner(FootstepPlanner):
    """A :class:`FootstepPlanner` whose plan is anchored on measured feet and can be steered.

    ``plan`` is the anchored plan (the one to walk), ``nominal`` the open-loop plan of the
    applied commands. Same arguments as :class:`FootstepPlanner`; with ``horizon_ticks`` both
    plans roll: each change rebuilds the steps within the horizon only.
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
        self.nominal_planner = _NominalPlanner(cfg, n_steps, command, ts=ts, start=start,
                                               horizon_ticks=horizon_ticks)  # fmt: skip
        super().__init__(cfg, n_steps, command, ts=ts, start=start, horizon_ticks=horizon_ticks)
        self.stopped = False

    @property
    def nominal(self) -> WalkPlan:
        return self.nominal_planner.plan

    def nominal_final_stance(self) -> tuple[Footstep, Footstep]:
        """Where the applied commands put the feet at the end of the walk (open loop)."""
        return self.nominal_planner.final_stance()

    # ------------------------------------------------------------------ rebuilding
    def _nominal_steps(self) -> Sequence[Step]:
        nom = self.nominal_planner
        nom.advance(self._k)
        return nom.step_list()

    def _replan(self, first: int) -> None:
        """Steps ``first ..`` rebuilt on the current plan's support of step ``first``."""
        nominal = self._nominal_steps()
        first = min(first, self.nominal_planner.n_steps)
        kept = self._steps[:first]
        if first < len(nominal):
            if first == 0:  # nothing walked yet: the start stance (the first swing may change)
                support = nominal[0].support
            elif first < len(self._steps):
                support = self._steps[first].support
            else:  # the plan grew: the support is where the last kept step landed
                support = kept[-1].target
            self._rebuild(kept, support)
        else:
            self._steps = list(kept)
            self._plan = self._sampled(self._steps)

    def _rebuild(self, kept: Sequence[Step], support: Footstep) -> None:
        steps = anchored_steps(self._nominal_steps(), kept, support, self.cfg, self.start)
        for j, (ex, ey, kp) in sorted(self._corrections.items()):
            if j >= len(kept) and j < len(steps):
                st = steps[j]
                target = _correct_step(st.target, (ex, ey), kp, st.support, self.cfg)
                steps[j] = Step(st.index, st.swing_side, st.support, st.start, target, st.command,
                                st.ss_begin, st.ss_end, st.clipped)  # fmt: skip
                steps[j + 1 :] = _moved_after(steps[j + 1 :], j, target.x - st.target.x,
                                              target.y - st.target.y)  # fmt: skip
        self._steps = steps
        self._commands = self.nominal_planner.commands  # shared, not copied (read only here)
        self._plan = self._sampled(self._steps)

    def _grow(self, until: int) -> None:
        """The steps that came within the horizon, following the last planned one rigidly as
        :func:`anchored_steps` places the steps after the first rebuilt one."""
        nominal = self._nominal_steps()
        steps = list(self._steps)
        for j in range(len(steps), min(until, len(nominal))):
            nom = nominal[j]
            target = transform_footstep(nom.target, nominal[j - 1].target, steps[-1].target)
            steps.append(
                Step(nom.index, nom.swing_side, steps[-1].target, steps[-1].support, target,
                     nom.command, nom.ss_begin, nom.ss_end, nom.clipped)
            )  # fmt: skip
        self._steps = steps
        self._plan = self._sampled(self._steps)

    def anchor(self, k: int, support: Footstep) -> None:
        """Re-anchor the plan on the measured pose of the support foot of the step whose single
        support begins at tick ``k`` (that step and every later one planned are rebuilt)."""
        j = self.first_unstarted(k - 1) if k > 0 else 0
        if j >= len(self._steps) or self._steps[j].ss_begin != k:
            raise ValueError(f"no single support begins at tick {k}")
        self._k = max(self._k, int(k))
        self._rebuild(self._steps[:j], partial_anchor(self._steps[j].support, support, self.cfg))

    # ------------------------------------------------------------------ steering
    def set_command(self, vx: float, vy: float, wz: float, k: int = 0) -> CommandClip:
        """New command for the steps not yet started at tick ``k``, clipped to the envelope
        (:func:`~zmpwalk.gait.envelope.envelope_clip`; the report is returned)."""
        clip = envelope_clip(vx, vy, wz, self.cfg)
        if self.stopped:
            self._clips.append(clip)
            return clip
        self._k = max(self._k, int(k))
        self.nominal_planner.set_command(*clip.applied, k)
        self._clips.append(clip)
        self._replan(self.first_unstarted(k))
        return clip

    def set_step_commands(self, commands: Sequence[tuple[float, float, float]], k: int = 0):
        """Per-step commands for the steps not yet started at ``k`` (the last one must be the
        closing step, (0, 0, 0)); the walk gets as many steps as that needs. Commands are
        assumed within the limits (:func:`~zmpwalk.gait.footsteps.clip_command`)."""
        first = self.first_unstarted(k)
        self._k = max(self._k, int(k))
        nom = self.nominal_planner
        commands = [tuple(float(v) for v in c) for c in commands]
        if not commands or commands[-1] != (0.0, 0.0, 0.0):
            raise ValueError("step commands must end with the closing step's (0, 0, 0)")
        nom.replace_commands(first, commands, per_step=True)
        self.n_steps = nom.n_steps
        self._replan(first)

    def cancel_stop_ramp(self, k: int) -> bool:
        """The steps not started at tick ``k`` get their commands back in full: no ramp-down
        before the closing step (``gait.stop_ramp_steps``) for an open-ended walk, or for one
        recovering from a push (the steps are its room to step). Per-step commands are kept
        as they were given. Returns whether the plan changed."""
        nom = self.nominal_planner
        if self.stopped or not nom.stop_ramp_steps or nom.per_step:  # the usual call: cheap
            return False
        first = self.first_unstarted(k)
        if not nom.cancel_stop_ramp(first):
            return False
        self._replan(first)
        return True

    def extend(self, k: int, ahead: int = 6, more: int = 10) -> bool:
        """Rolling horizon of an open-ended walk: when fewer than ``ahead`` steps are planned
        beyond the first one not started at ``k``, the closing step becomes a walking step with
        the last command and ``more`` steps follow (then a closing step again), so that a
        walk's planning cost stays bounded by its horizon. Returns whether it extended."""
        if self.stopped:
            return False
        self.cancel_stop_ramp(k)  # an open-ended walk does not ramp down at its horizon
        first = self.first_unstarted(k)
        nom = self.nominal_planner
        if first >= nom.n_steps - 1 or first + ahead < nom.n_steps - 1:
            return False
        last = nom.commands[-2] if nom.n_steps > 1 else (0.0, 0.0, 0.0)
        nom.replace_commands(first, [last] * (nom.n_steps - 1 - first + more + 1)
                             + [(0.0, 0.0, 0.0)])  # fmt: skip
        self.n_steps = nom.n_steps
        self._replan(first)
        return True

    def stop(self, k: int) -> int:
        """End the walk standing: the first step not started at ``k`` becomes the closing step
        (or the one after it when that step is already the closing one). Returns the number of
        steps of the walk."""
        first = self.first_unstarted(k)
        nom = self.nominal_planner
        n = max(first + 1, 1)
        if n < nom.n_steps:
            nom.replace_commands(n - 1, [(0.0, 0.0, 0.0)])
            self.n_steps = nom.n_steps
            self._replan(n - 1)
        self.stopped = True
        return self.n_steps
