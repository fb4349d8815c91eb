"""Step timing adjustment: land the swinging foot sooner or later so its step catches the push.

The touchdown rule (:mod:`zmpwalk.balance.stepping`, S1-S2) moves the landing point by the
capture-point deviation expected at touchdown. That deviation grows with ``exp(omega t)`` while
the ankle is saturated, the landing may move only within NAO's step limits, and the foot must
get there: a late touchdown asks for more than the limits give, an early one for more foot
speed than the servos have. Quicker steps help more than longer ones; capture-point stepping
in the field (Khadiv et al.
2016, the RoboCup SPL engines) adapts the timing as well as the place. For a touchdown
``t = n ts`` from now (:func:`choose_touchdown`, T4 of docs/design/balance.md, "Step
timing"), per axis with ``e`` the deviation now,
``r`` what the ankle holds (:func:`~zmpwalk.balance.stepping.ankle_reach`), ``a`` what the
next ankle absorbs (``step_margin``):

    need(t)  = sign(e) max(r + (|e| - r) exp(omega (t + later)) - a, 0)             (S1, S2)
    left(t)  = sum over the axes of max(|need(t)| - catch, 0)                          (T4)

``catch`` is the room NAO's step limits leave the landing that catches the push
(:func:`step_room`), ``later`` how long after this touchdown that landing comes: 0 for this
swing's own landing; for a push towards the support foot (the swing foot may not cross in front
of it) the other foot's outward step, ``later`` = its double and shortest single support: the
two-step recovery, landing the swing foot early so the outward step comes sooner
(``timing_inward = "early"``). With ``"hold"`` (the default, :func:`inward_mode`;
under the Laguerre LMPCs preview control plans the held ticks, ``hold_planner``) such a push
instead keeps the single support ``timing_hold_single_s``
long: the support ankle holds the capture point at the sole's outer edge, and moving the weight
onto the inner foot first (which the outward step needs) would drive it outward at ``omega``
times its distance from that foot. Chosen is the
touchdown that leaves least uncaught among those the foot can reach at the mean speed
``timing_foot_speed`` (its landing being this swing's share, within ``room``), the nearest to
the planned touchdown on ties; a foot sent far gets a longer swing when it needs it.

The plan is not rebuilt: in single support the reference ZMP and the support rectangle are
constant, so leaving out ``n`` ticks of the single support (or holding the plan clock for
``n`` ticks) re-times the plan's reference exactly (the controllers' preview window is not
lengthened: it shows the double support at the planned time). :class:`StepClock` keeps the
walk's plan clock ahead of (or behind) real time from then on and maps the rest of the swing
onto its new duration (the foot keeps its place on the swing trajectory; no jump).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from zmpwalk.balance import stepping
from zmpwalk.gait.footsteps import Footstep, clip_to_reachable

__all__ = ["choose_touchdown", "inward_mode", "SwingWarp", "StepClock", "step_room", "retime_swing"]


@dataclasses.dataclass(frozen=True)
class SwingWarp:
    """The rest of swing ``step`` re-timed in real ticks: at real tick ``begin`` the foot is at
    phase ``phase0`` and reaches 1 at real tick ``end`` (the new touchdown)."""

    step: int
    begin: int
    phase0: float
    end: int

    def phase(self, tick: int) -> float:
        """Swing phase at real tick ``tick``, linear in the ticks from ``begin`` to ``end``."""
        span = max(self.end - self.begin, 1)
        return self.phase0 + (1.0 - self.phase0) * min(max(tick - self.begin, 0), span) / span


class StepClock:
    """The walk's plan clock when swings are re-timed.

    A shortened swing leaves out plan ticks of its single support at once (the reference and
    the support are constant there: the plan re-timed exactly); a lengthened one holds the plan
    clock for as many real ticks. ``skipped`` counts the plan ticks ahead of real time (negative
    after holds); ``warp`` maps the swing in progress onto its new duration (no jump of the
    foot). ``retimed`` lists ``(step, ticks)`` per change (negative: lengthened).
    """

    def __init__(self) -> None:
        self.skipped = 0
        self.hold = 0
        self.warp: SwingWarp | None = None
        self.retimed: list[tuple[int, int]] = []
        self.held_inward: int | None = None  # a swing held for a push towards the support foot

    def phase(self, step: int | None, tick: int, plan_phase: float | None) -> float | None:
        """The swing phase at real tick ``tick`` of swing ``step`` (the plan's if not re-timed)."""
        if plan_phase is None or self.warp is None or self.warp.step != step:
            return plan_phase
        return self.warp.phase(tick)

    def remaining(self, k: int, end: int) -> int:
        """Real ticks to the touchdown at plan tick ``end`` from plan tick ``k``."""
        return end - k + self.hold

    def retime(self, step: int, k: int, tick: int, phase_now: float, end: int, n: int) -> int:
        """Swing ``step`` (now plan tick ``k``, real tick ``tick``, phase ``phase_now``, planned
        touchdown at plan tick ``end``) lands ``n`` >= 1 real ticks from now; returns the plan
        tick to go on from (ahead of ``k`` when shortened)."""
        if n < 1 or k >= end:
            raise ValueError(f"cannot land {n} ticks from plan tick {k} (touchdown at {end})")
        change = self.remaining(k, end) - n
        if change == 0:
            return k
        plan_left = end - k
        jump = max(plan_left - n, 0)
        self.hold = max(n - plan_left, 0)
        self.skipped += jump
        self.warp = SwingWarp(step, tick, float(phase_now), tick + n)
        self.retimed.append((step, change))
        return k + jump

    def advance(self) -> int:
        """Plan ticks to advance at the end of this real tick (0 while held)."""
        if self.hold > 0:
            self.hold -= 1
            self.skipped -= 1
            return 0
        return 1


def step_room(support, target, sign, step_max: float, gait, inward=None) -> np.ndarray:
    """How far (2,) [m, >= 0] NAO's step limits let the landing ``target`` (a
    :class:`~zmpwalk.gait.footsteps.Footstep`, before any balance correction) move by up to
    ``step_max`` along ``sign`` (2,) on each world axis from ``support``
    (:func:`~zmpwalk.gait.footsteps.clip_to_reachable` with ``gait``'s limits). With ``inward``
    (2,) the unit vector towards the support foot, a move along it has no room (the swing foot
    is not moved towards the support foot)."""
    base = np.array([target.x, target.y])
    room = np.zeros(2)
    for i in range(2):
        d = np.zeros(2)
        d[i] = (1.0 if sign[i] >= 0 else -1.0) * step_max
        if inward is not None and float(d @ np.asarray(inward)) > 1e-9:
            continue
        probe = Footstep.trusted(base[0] + d[0], base[1] + d[1], target.theta, target.side)
        got, _ = clip_to_reachable(support, probe, gait)
        room[i] = max((np.array([got.x, got.y]) - base)[i] * np.sign(d[i]), 0.0)
    return room


def choose_touchdown(
    e, reach, absorb, room, catch, later, omega: float, ticks, planned: int, ts: float,
    foot, base, speed: float,
) -> int:  # fmt: skip
    """The swing's remaining ticks (one of ``ticks``, ascending) that catches the push best (T4).

    For a touchdown ``t = n ts`` from now the deviation then is (S1), the landing the touchdown
    rule asks for (S2) is ``need = sign(e) max(|e(t + later)| - absorb, 0)``; this swing's
    landing moves by it within ``room`` (2,) from ``base`` (2,), and what is not caught is
    ``max(|need| - catch, 0)`` summed over the axes (``catch`` (2,): the room of the landing
    that catches it, ``later`` (2,) [s] after this one: the other foot's step for a push
    towards the support foot). A touchdown is feasible when the foot (now at ``foot`` (2,))
    reaches its landing at the mean ``speed`` [m/s]. Chosen: the feasible touchdown that
    leaves least uncaught (to the millimetre), the nearest to the ``planned`` one on ties; if
    none is feasible, the latest one (the foot needs the time).
    """
    e = np.asarray(e, dtype=float)
    sign = np.where(e >= 0, 1.0, -1.0)
    best, best_key = None, None
    for n in ticks:
        t = n * ts
        grown = np.array([
            stepping.touchdown_deviation(e, reach, omega, t + later[i])[i] for i in range(2)
        ])  # fmt: skip
        need = stepping.capture_step(grown, absorb)
        landing = np.asarray(base, dtype=float) + sign * np.minimum(np.abs(need), room)
        if np.hypot(*(landing - np.asarray(foot, dtype=float))) > speed * t + 1e-9:
            continue
        left = float(np.sum(np.maximum(np.abs(need) - np.asarray(catch, dtype=float), 0.0)))
        key = (round(left, 3), abs(n - planned))
        if best_key is None or key < best_key:
            best, best_key = n, key
    return int(ticks[-1]) if best is None else int(best)


def retime_swing(
    clock, omega, inward, cfg, state, step, k, tick, phase, base, elapsed, foot
) -> int:
    """Re-time swing ``step`` (a :class:`~zmpwalk.gait.plan.Step`) after a push (T4): ``clock``
    the walk's :class:`StepClock`, ``omega`` the cart-table's natural frequency [1/s],
    ``inward`` the unit vector (2,) from the swing foot to the support foot (the balance
    decision's), ``cfg`` the whole configuration, ``state`` the decision's re-timing request
    (:meth:`~zmpwalk.balance.layer.BalanceLayer.timing_state`, not None: an axis asks for a
    step); now plan tick ``k``, real tick ``tick``, swing ``phase``, the landing ``base``
    before any balance correction, ``elapsed`` real ticks since lift-off, the foot at ``foot``
    (2,). Returns the plan tick to go on from."""
    bal, gait, ts = cfg.balance, cfg.gait, cfg.model.ts
    e, reach, axes = state
    e = np.where(axes, e, 0.0)
    inward = None if bal.step_inward else inward
    room = step_room(step.support, base, np.sign(e), bal.step_max, gait, inward)
    catch, later = room.copy(), np.zeros(2)
    planned = clock.remaining(k, step.ss_end)
    if inward is not None:  # towards the support foot: hold, or the other foot's outward step
        axis = int(np.argmax(np.abs(inward)))
        if axes[axis] and e[axis] * inward[axis] > 0 and room[axis] == 0.0:
            if inward_mode(bal.timing_inward, cfg.engine.controller, bal.hold_planner) == "hold":
                n = max(round(bal.timing_hold_single_s / ts) - elapsed, planned)
                clock.held_inward = step.index
                return _land_in(clock, step, k, tick, phase, planned, n)
            catch[axis] = min(bal.step_max, gait.max_feet_separation - gait.feet_separation)
            later[axis] = gait.double_support_s + bal.timing_min_single_s
    lo = max(round(bal.timing_min_left_s / ts), round(bal.timing_min_single_s / ts) - elapsed)
    hi = max(round(bal.timing_max_single_s / ts) - elapsed, planned)
    n = choose_touchdown(
        e, reach, np.full(2, bal.step_margin), bal.timing_room * room, bal.timing_room * catch,
        later, omega, range(max(min(lo, planned), 1), hi + 1), planned, ts, foot,
        np.array([base.x, base.y]), bal.timing_foot_speed,
    )  # fmt: skip
    return _land_in(clock, step, k, tick, phase, planned, n)


def inward_mode(mode: str, controller: str, hold_planner: str = "preview") -> str:
    """``balance.timing_inward`` for ``controller``: ``"auto"`` is ``"hold"``, except under the
    Laguerre LMPCs planning the held single support themselves (``hold_planner = "own"``):
    ``"early"`` (their commanded capture point is committed to the next foot by mid-swing:
    held on the support foot, the constrained QP has no solution and the relaxed plan runs
    away; with ``hold_planner = "preview"`` preview control plans the held ticks)."""
    if mode != "auto":
        return mode
    return "hold" if controller == "preview" or hold_planner == "preview" else "early"


def _land_in(clock, step, k: int, tick: int, phase: float, planned: int, n: int) -> int:
    """Swing ``step`` lands ``n`` real ticks from now (``planned``: as it stands); returns the
    plan tick to go on from."""
    if abs(n - planned) < 2:  # no churn for a tick
        return k
    return clock.retime(step.index, k, tick, phase, step.ss_end, n)
