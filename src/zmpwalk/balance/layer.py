"""The balance layer's per-tick state: capture-point feedback to a CoP realised on the servos.

One stage of the walk engine's tick (``docs/design/tick.md``): :meth:`BalanceLayer.update`
takes a :class:`BalanceInput` (what the tick sensed, planned and commanded) and returns a
:class:`BalanceDecision` (the ZMP to realise, the landing correction and the re-timing request
for the swing, the commanded CoM's correction after a corrected landing, whether the ankles
hold); :meth:`BalanceLayer.realise` turns the decided ZMP into joint targets on the whole-body
IK's posture. The engine writes none of the layer's fields. From the commanded CoM state
``x_cmd`` (the predictive controller's plan, integrated by the engine) and the estimated
deviation ``d = x_est - x_cmd`` (delay filter + bias observer, scaled by
``engine.feedback_gain``):

1. the ZMP to realise: the plan's cart-table ZMP plus the capture-point feedback,
   ``p = p_cmd + k (xi(d)) + k_i sum(xi(d)) Ts`` (eqs. 3, B1-B3; ``k`` per axis from the
   ``[plant]`` model's mean lag, eq. P2);
2. kept inside the support: clipped to the support sole (single support) or shared between the
   feet (double support), ``cop_margin`` inside the edges;
3. realised by the joints: the IK posture minus the servo deflection the ground force at that CoP
   will cause, ``q_des - J^T f / kp`` (eqs. B4-B5), for the five pitch/roll joints of each
   loaded leg (the shared hip yaw-pitch is left alone).

:meth:`step_offset` gives the swinging foot's landing correction when the ankle cannot hold
the capture point: the touchdown rule on the encoder capture point
(:meth:`observe`), the deviation expected at touchdown with the CoP at the sole edge, less what
the next support can absorb (:mod:`zmpwalk.balance.stepping`, S1-S2).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from zmpwalk.balance import design, stepping
from zmpwalk.balance.config import BalanceConfig
from zmpwalk.nao import description as nao
from zmpwalk.nao.whole_body import inverse_pose

__all__ = ["BalanceLayer", "BalanceInput", "BalanceDecision", "Swing"]


@dataclasses.dataclass(frozen=True)
class Swing:
    """The swing in progress at this tick: its ``step`` index, ``phase`` in [0, 1] (re-timed
    swings: the warped phase) and ``time_left`` [s] to its touchdown."""

    step: int
    phase: float
    time_left: float


@dataclasses.dataclass(frozen=True)
class BalanceInput:
    """What the balance stage reads (world frame, SI units).

    ``com_enc`` (2,): the encoder CoM of this tick; ``x_sensed`` (2, 3): the commanded CoM
    state the sensors of this tick answer to (before this tick's integration);
    ``encoder_gain``: ``engine.feedback_gain`` (0: no sensor reaches the layer);
    ``support_switched``: the legged odometry moved its base to a new support foot this tick;
    ``x_cmd`` (2, 3): the commanded CoM state for the next tick and ``deviation`` (2, 3) the
    estimated one, ``feedback_gain (x_est - x_cmd)``; ``both_on_ground``: this tick is in double
    support; ``swing``: the swing in progress (None in double support); ``landing_applied``
    (2,): the landing correction the plan took for the last corrected swing (what the step
    limits let through).
    """

    com_enc: np.ndarray
    x_sensed: np.ndarray
    encoder_gain: float
    support_switched: bool
    x_cmd: np.ndarray
    deviation: np.ndarray
    both_on_ground: bool
    swing: Swing | None
    landing_applied: np.ndarray


@dataclasses.dataclass(frozen=True)
class BalanceDecision:
    """What the balance stage decides this tick.

    ``zmp_demand`` (2,): the ZMP to realise (plan plus capture-point feedback, B1-B3);
    ``com_correction`` (2, 3): added to the commanded CoM state (a corrected step landed:
    ``landing_replan``), zeros otherwise; ``step_offset`` (2,) or None: the swing's landing
    correction (S1-S3; None: keep the landing); ``retime``: (deviation (2,), ankle reach (2,),
    axes (2,) bool) when the swing should be re-timed (T4), else None; ``inward`` (2,): unit
    vector from the swing foot towards the support foot (None: no swing); ``saturated``: the
    support ankle could not hold the capture point at the last :meth:`BalanceLayer.realise`
    (the tick before); ``hold_feedback``: the next tick's controller
    gets no sensed ZMP error (a push being recovered, ``push_hold_s``).
    """

    zmp_demand: np.ndarray
    com_correction: np.ndarray
    step_offset: np.ndarray | None
    retime: tuple | None
    inward: np.ndarray | None
    saturated: bool
    hold_feedback: bool

_PITCH_ROLL = slice(1, 6)  # leg joints carrying the load: all but the shared hip yaw-pitch
_IS_PITCH = np.array([False, True, False, True, True, False])  # LEG_JOINTS order


class BalanceLayer:
    """Capture-point feedback (B1-B3) realised as a foot CoP through the joints (B4-B5).

    Args:
        cfg: the ``[balance]`` section.
        lag_s: the plant's ZMP lag ``T`` [s] of (B2), one for both axes or ``(x, y)``: the
            ``[plant]`` model's mean lag per axis (``PlantConfig.lag_s``, eq. P2).
        com_height, gravity, ts: the cart-table's ``h``, ``g`` and sampling period.
        mass: the robot's total mass [kg] (the load the legs carry).
        sole_half: half length and half width of the sole [m].
    """

    def __init__(
        self, cfg: BalanceConfig, lag_s, com_height: float, gravity: float, ts: float,
        mass: float, sole_half: tuple[float, float],
    ):  # fmt: skip
        if not (mass > 0 and math.isfinite(mass)):
            raise ValueError(f"mass must be > 0 kg, got {mass!r}")
        self.cfg = cfg
        self.omega = math.sqrt(gravity / com_height)
        lags = np.broadcast_to(np.asarray(lag_s, dtype=float), (2,))
        self.gain = np.array([design.dcm_gain(self.omega, t, cfg.dcm_damping) for t in lags])
        self._axis = np.asarray(cfg.axis_scale, dtype=float)
        self._zmp_gain = np.asarray(cfg.zmp_gain, dtype=float)
        self._deadzone = np.asarray(cfg.deadzone, dtype=float)
        self.h_over_g = com_height / gravity
        self.gravity = gravity
        self.ts = ts
        self.mass = float(mass)
        self.stiffness = cfg.joint_stiffness  # what the load feedforward (B5) assumes; the
        # engine sets the online estimate here ([stiffness], zmpwalk.balance.stiffness)
        self.half = (
            max(sole_half[0] - cfg.cop_margin, 0.0),
            max(sole_half[1] - cfg.cop_margin, 0.0),
        )
        self.encoder_xi = stepping.EncoderCapturePoint(self.omega, ts)
        self.reset()

    def reset(self) -> None:
        self.encoder_xi.reset()
        self._support = None  # (sole pose 4x4, plan ZMP (2,), side) in single support
        self._encoder_gain = 1.0
        self._deviations: list[np.ndarray] = []  # the step rule's last 3 deviations (its rate)
        self._landing = (None, np.zeros(2))  # (swing step, its correction) until it lands
        self._ramp_left = None  # the part of a landing replan still to apply (2, 3)
        self._recovering = 0  # ticks left of a push recovery (the touchdown rule stepped)
        self.applied = np.zeros(2)  # the landing correction the plan took (set by the engine)
        self.xi_error = np.zeros(2)
        self.integral = np.zeros(2)
        self.slow = np.zeros(2)
        self.zmp_demand = np.full(2, math.nan)
        self.zmp_plan = np.full(2, math.nan)
        self.zmp_full = np.full(2, math.nan)
        self.zmp_target = np.full(2, math.nan)
        self.saturated = False
        self.saturated_axes = np.zeros(2, dtype=bool)
        self._held = (None, np.zeros(2))  # (step index, largest landing correction so far)
        self._need_filtered = (None, np.zeros(2))  # (step index, low-passed need: step_relax_s)

    def zmp_command(self, x_cmd: np.ndarray, deviation: np.ndarray) -> np.ndarray:
        """The ZMP to realise (2,): plan (eq. 3) plus capture-point PI feedback (B1-B3)."""
        xi = design.capture_point(deviation, self.omega)
        if self.cfg.washout_s > 0.0:  # high-pass: the slow part is the estimate's offset
            self.slow += (xi - self.slow) * min(self.ts / self.cfg.washout_s, 1.0)
            xi = xi - self.slow
        self.xi_error = xi
        xi = xi - np.clip(xi, -self._deadzone, self._deadzone)
        if self.cfg.dcm_integral > 0.0:
            self.integral += self.xi_error * self.ts
        p = design.cart_table_zmp(x_cmd, self.h_over_g, 1.0)
        feedback = self.gain * xi + self.cfg.dcm_integral * self.integral
        feedback -= self._zmp_gain * design.cart_table_zmp(deviation, self.h_over_g, 1.0)
        self.zmp_plan = p
        self.zmp_full = p + self.gain * self.xi_error  # what the capture point asks for
        self.zmp_demand = p + self._axis * feedback
        return self.zmp_demand

    def _cops(self, p: np.ndarray, soles: dict, contact: tuple[str, ...], loads) -> dict:
        """Per loaded foot: (load fraction, CoP in the world (2,)) for a total ZMP ``p``.

        In double support the load fraction is the measured one (``loads`` (left, right) [N],
        the FSR totals) when given: a foot that has not landed yet must not be bent for a load
        it does not carry (it would land on its edge).
        """
        if len(contact) == 1:
            side = contact[0]
            return {side: (1.0, design.clip_to_sole(p, soles[side], *self.half))}
        w, cop_l, cop_r = design.double_support_split(
            p, soles["left"][:2, 3], soles["right"][:2, 3]
        )
        if loads is not None and loads[0] + loads[1] > 1.0:
            w = float(loads[0] / (loads[0] + loads[1]))
        return {
            "left": (w, design.clip_to_sole(cop_l, soles["left"], *self.half)),
            "right": (1.0 - w, design.clip_to_sole(cop_r, soles["right"], *self.half)),
        }

    def realise(
        self, q: np.ndarray, torso: np.ndarray, soles: dict, contact: tuple[str, ...],
        x_cmd: np.ndarray, zmp_demand: np.ndarray, loads, stiffness: float,
    ) -> np.ndarray:  # fmt: skip
        """Joint targets (26,) realising the decided ZMP ``zmp_demand`` (2,) from the IK
        posture ``q`` (26,): kept inside the support (clipped to the sole, or shared between
        the feet), then each loaded leg bent for the servo deflection its load will cause
        (B4-B5, with the joint ``stiffness`` [N m/rad] the load feedforward assumes: the online
        estimate, :mod:`zmpwalk.balance.stiffness`). Also notes whether the support ankle can
        hold the capture point (``saturated``; the support the next :meth:`update`'s step rule
        reads).

        ``torso`` (4x4, world): the commanded torso pose ``q`` was solved for; ``soles``: world
        poses (4x4) of the sole centres; ``contact``: the loaded feet; ``x_cmd`` (2, 3) the
        commanded CoM state (after the decision's correction); ``loads`` (left, right) [N],
        the FSR totals (the double support's load split).
        """
        self.stiffness = stiffness
        cops = self._cops(zmp_demand, soles, contact, loads)
        total = sum(w * c for w, c in cops.values())
        self.zmp_target = total
        self.saturated = False  # can the support's ankle hold the capture point?
        self.saturated_axes = np.zeros(2, dtype=bool)
        self._support = None
        if len(contact) == 1:
            self._support = (soles[contact[0]], self.zmp_plan, contact[0])
            held = design.clip_to_sole(self.zmp_full, soles[contact[0]], *self.half)
            self.saturated_axes = np.abs(held - self.zmp_full) > self.cfg.step_trigger
            self.saturated = bool(self.saturated_axes.any())
        inv = inverse_pose(torso)
        com = x_cmd[:, 0]
        out = q.copy()
        ff_pitch, ff_roll = self.cfg.load_feedforward
        scale = np.where(_IS_PITCH, ff_pitch, ff_roll) / self.stiffness
        for side, (w, cop) in cops.items():
            if w <= 1e-3:
                continue
            fz = w * self.mass * self.gravity
            f_world = np.array([*(fz / self.gravity / self.h_over_g * (com - cop)), fz])
            point = np.array([cop[0], cop[1], soles[side][2, 3]])
            idx = nao.LEG_INDEX[side]
            tau = design.leg_torques(
                side, q[idx], inv[:3, :3] @ point + inv[:3, 3], inv[:3, :3] @ f_world
            )
            out[idx[_PITCH_ROLL]] -= (scale * tau)[_PITCH_ROLL]
        return out

    def update(self, inp: BalanceInput) -> BalanceDecision:
        """The balance stage of one tick (:class:`BalanceInput` -> :class:`BalanceDecision`):
        the encoder capture point (S1 on its deviation), the swing's re-timing request (T4) and
        landing correction (S1-S3) on the support the last :meth:`realise` held, the commanded
        CoM's correction after a corrected landing, and the ZMP to realise (B1-B3)."""
        if inp.support_switched:  # the encoder CoM's base moves (balance/stepping.py)
            self.encoder_xi.rebase()
        self.observe(inp.com_enc, inp.x_sensed, inp.encoder_gain)
        self.applied = np.asarray(inp.landing_applied, dtype=float)
        retime = offset = None
        if inp.swing is not None:
            retime = self.timing_state()
            offset = self.step_offset(inp.swing.step, inp.swing.phase, inp.swing.time_left)
        inward = self.inward()
        jump = self.landing_ramp(inp.both_on_ground, inp.deviation)
        correction = np.zeros((2, 3)) if jump is None else jump
        demand = self.zmp_command(inp.x_cmd + correction, inp.deviation - correction)
        return BalanceDecision(
            zmp_demand=demand.copy(), com_correction=correction, step_offset=offset,
            retime=retime, inward=inward, saturated=self.saturated,
            hold_feedback=self._recovering > 1,  # the next tick's observe counts one down
        )  # fmt: skip

    def observe(self, com_enc: np.ndarray, x_cmd: np.ndarray, gain: float = 1.0) -> None:
        """Feed this tick's encoder CoM (2,) [m, world] and commanded CoM state (2, 3): the
        early capture-point deviation of the step rule (it sees a push within a tick), scaled
        by ``gain`` (``engine.feedback_gain``: 0 = no sensor reaches the layer)."""
        self.encoder_xi.update(com_enc, x_cmd)
        self._encoder_gain = float(gain)
        self._deviations = (self._deviations + [self._step_deviation().copy()])[-3:]
        self._recovering = max(self._recovering - 1, 0)

    @property
    def recovering(self) -> bool:
        """Whether a push is being recovered: the step rule stepped within ``push_hold_s``."""
        return self._recovering > 0

    def _step_deviation(self) -> np.ndarray:
        return self._encoder_gain * self.encoder_xi.deviation

    def _reach(self, lead: bool = False):
        """(deviation e (2,), what the support ankle holds (2,), axes stepping (2,) bool); with
        ``lead`` the axes step on the deviation ``step_lead_s`` ahead (S3), except where it
        points towards the support foot (unless ``step_inward``: the landing does not move
        there, and an earlier trigger would only cut the predictive controller's feedback)."""
        sole, p_plan, _ = self._support
        e = self._step_deviation()
        reach = np.asarray(self.cfg.step_reach) * stepping.ankle_reach(p_plan, sole, self.half, e)
        ahead = e
        if lead:
            lead_s = np.asarray(self.cfg.step_lead_s, dtype=float)
            if not self.cfg.step_inward:
                lead_s = np.where(e * self.inward() > 0.0, 0.0, lead_s)
            ahead = stepping.lead_deviation(e, self._deviations, self.ts, lead_s)
        return e, reach, np.abs(ahead) > reach + np.asarray(self.cfg.step_excess)

    def inward(self) -> np.ndarray | None:
        """Unit vector (2,) from the swinging foot towards the support foot (None: no swing)."""
        if self._support is None:
            return None
        sole, _, side = self._support
        return sole[:2, 1] * (1.0 if side == "left" else -1.0)

    def timing_state(self):
        """(deviation e (2,), what the support ankle holds (2,), axes (2,) bool) for the step
        timing (``balance.step_timing``, :mod:`~zmpwalk.balance.timing`): the axes of
        ``timing_axes`` where the deviation exceeds the ankle's hold by ``timing_excess`` and
        the touchdown rule steps; ``None`` when no axis does (or no foot swings)."""
        cfg = self.cfg
        if not (cfg.step_timing and cfg.step_adjustment) or self._support is None:
            return None
        e, reach, axes = self._reach()
        axes = axes & (np.abs(e) > reach + cfg.timing_excess)
        axes = axes & np.array(["x" in cfg.timing_axes, "y" in cfg.timing_axes])
        return (e, reach, axes) if axes.any() else None

    def _touchdown_offset(self, time_left: float, swing_phase: float):
        """(offset (2,), axes stepping (2,) bool) of the touchdown rule (S1-S2); the trigger
        looks ``step_lead_s`` ahead from ``step_lead_phase`` of the swing on (S3)."""
        if self._support is None:
            return np.zeros(2), np.zeros(2, dtype=bool)
        sole, _, side = self._support
        e, reach, axes = self._reach(lead=swing_phase >= self.cfg.step_lead_phase)
        e_td = stepping.touchdown_deviation(e, reach, self.omega, time_left)
        offset = stepping.capture_step(e_td, np.full(2, self.cfg.step_margin))
        if not self.cfg.step_inward:  # the swing foot is not moved towards the support foot
            inward = sole[:2, 1] * (1.0 if side == "left" else -1.0)
            along = float(offset @ inward)
            if along > 0.0:
                offset = offset - along * inward
        return offset, axes

    def step_offset(self, step: int, swing_phase: float, time_left: float) -> np.ndarray | None:
        """Landing correction (2,) [m] of the swinging foot, or ``None`` to keep the landing.

        Before ``step_freeze`` of the swing, the touchdown rule: where the capture-point
        deviation (from ``step_lead_phase`` on: ``step_lead_s`` ahead, S3) exceeds what the
        support ankle can hold by ``step_excess``, the deviation expected at touchdown less
        ``step_margin`` (:mod:`~zmpwalk.balance.stepping`, S1-S2). Bounded by ``step_max``; the
        largest correction of swing ``step`` is held until it lands, or with ``step_relax_s`` > 0
        shrinks to what is still needed (:meth:`_relaxed`).
        """
        if not self.cfg.step_adjustment or swing_phase > self.cfg.step_freeze:
            return None
        held_step, held = self._held
        if held_step != step:
            held = np.zeros(2)
        grown, axes = self._touchdown_offset(time_left, swing_phase)
        need = np.clip(grown, -self.cfg.step_max, self.cfg.step_max)
        raised = np.zeros(2, dtype=bool)
        if axes.any():
            self._recovering = int(round(self.cfg.push_hold_s / self.ts))
            grown = np.where(axes, need, 0.0)
            raised = np.abs(grown) > np.abs(held)
            held = np.where(raised, grown, held)  # never step back
        self._held = (step, held)
        landing = held
        if self.cfg.step_relax_s > 0.0 and held.any():
            landing = self._relaxed(step, held, need, raised)
        self._landing = (step, landing)
        return landing

    def _relaxed(self, step: int, held, need, raised) -> np.ndarray:
        """The landing correction ``held`` (2,) (the largest so far) shrunk to what the deviation
        at touchdown still needs (``need`` (2,), S1-S2 without the trigger), low-passed over
        ``step_relax_s`` (the need flickers by the exp(omega t) amplification of the deviation's
        tick-to-tick noise): never beyond ``held``, nothing against its sign; on the axes
        ``raised`` (2,) this tick (a deviation beyond what the swing stepped for) at once."""
        need = np.where(np.sign(need) == np.sign(held), need, 0.0)
        last_step, filtered = self._need_filtered
        if last_step != step:
            filtered = held.copy()
        filtered = np.where(raised, held, filtered)
        filtered = filtered + (need - filtered) * min(self.ts / self.cfg.step_relax_s, 1.0)
        self._need_filtered = (step, filtered)
        return np.where(np.abs(filtered) < np.abs(held), filtered, held)

    def landing_ramp(self, both_on_ground: bool, deviation: np.ndarray) -> np.ndarray | None:
        """This tick's share (2, 3) of the landing jump (:meth:`landing_jump`), spread over
        ``landing_ramp_s`` (a jump of the commanded CoM is a step of the joint targets), or
        ``None``."""
        jump = self.landing_jump(both_on_ground, deviation)
        if jump is not None:
            self._ramp_left = jump
        left = self._ramp_left
        if left is None:
            return None
        n = max(int(round(self.cfg.landing_ramp_s / self.ts)), 1)
        share = left / n  # first order: the same share of what is left each tick
        self._ramp_left = left - share
        if np.abs(self._ramp_left).max() < 1e-5:
            self._ramp_left = None
        return share

    def landing_jump(self, both_on_ground: bool, deviation: np.ndarray) -> np.ndarray | None:
        """At the first double-support tick after a corrected step (``landing_replan``): the
        jump (2, 3) of the commanded CoM state on the corrected axes, by the correction
        (``"offset"``: the plan translated with its footholds) or onto the estimate
        (``"estimate"``: ``deviation`` (2, 3), the scaled ``x_est - x_cmd``, position and
        velocity), so the plan does not pull the robot back. ``None`` otherwise."""
        step, held = self._landing
        if not both_on_ground or step is None:
            return None
        self._landing = (None, np.zeros(2))
        axes = held != 0.0
        applied, self.applied = self.applied, np.zeros(2)
        if self.cfg.landing_replan == "off" or not axes.any():
            return None
        jump = np.zeros((2, 3))
        if self.cfg.landing_replan == "offset":  # by what the step limits let through
            jump[axes, 0] = applied[axes]
        else:
            jump[axes, :2] = np.asarray(deviation, dtype=float)[axes, :2]
        return jump
