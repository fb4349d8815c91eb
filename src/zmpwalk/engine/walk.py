"""The walk engine: the paper's whole system as one 100 Hz loop (sections III-VII, Fig. 10).

Each tick ``k``:

1. read the robot's sensors (encoders, FSRs, IMU) — delayed, noisy and biased as configured;
2. map the encoder CoM (eq. 11) and the FSR ZMP into the walk's world frame by legged odometry
   (:mod:`zmpwalk.nao.odometry`);
3. take the estimated CoM state from the estimator chain (FSR-delay Kalman filter and the
   bias-augmented observer, eqs. 37-39, :class:`zmpwalk.estimation.EstimatorChain`);
4. run the chosen controller on that state with the gait's reference window ``[k, k + Np]``
   (preview control with the inverse system, or unconstrained / constrained Laguerre LMPC);
5. integrate the jerk into the commanded CoM state (eq. 2; from the model state of its own or,
   ``engine.command_from = "controlled"``, from the state the controller acted on: the paper's
   ``A x_est + b u`` at ``feedback_gain = 1``) and feed the estimator;
6. apply the adaptive step correction (eq. 36) to the swinging foot, take both feet's poses
   for the next tick from the gait (swing trajectory of section V);
7. solve the whole-body IK (torso placement + analytical leg IK) with the actuation-error
   correction (section VI); the balance layer (:mod:`zmpwalk.balance`, on by default) turns the
   posture into joint targets realising the planned ZMP plus its capture-point feedback on the
   estimated deviation, and moves the swinging foot in step 6 when the ankles cannot hold it;
   add the balance stabilizer's IMU feedback to the support ankle (:mod:`zmpwalk.nao.stabilizer`),
   make a robot stiffer than the nominal one act as it (:mod:`zmpwalk.balance.stiffness`, the
   servo stiffness estimated every tick, the leg servos' stiffness command lowered), optionally
   keep the targets within the servos' speed limits (:mod:`zmpwalk.nao.rate_limit`) and command
   the joints; step the robot. The swing foot's
   frame and the balance layer's per-leg loads change continuously across the changes of
   support (:mod:`zmpwalk.engine.transitions`).

The engine only wires the packages together; the maths lives in ``model``, ``control``,
``estimation``, ``gait`` and ``robot``.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from zmpwalk.balance.layer import BalanceDecision, BalanceInput, BalanceLayer, Swing
from zmpwalk.balance.repetitive import RepetitiveCorrection, measured_local, step_phase
from zmpwalk.balance.stiffness import StiffnessEstimator
from zmpwalk.balance.timing import StepClock, retime_swing
from zmpwalk.config import Config
from zmpwalk.engine.controllers import build_controller
from zmpwalk.engine.record import LOG_COLUMNS, TickRecord
from zmpwalk.engine.stages import Command, Estimate, Feet, Posture, Reference, Sensed
from zmpwalk.engine.stance import standing_posture
from zmpwalk.engine.transitions import blend_pose, swing_frame_weight
from zmpwalk.estimation.observer import EstimatorChain
from zmpwalk.gait.anchoring import SteeredPlanner
from zmpwalk.gait.footsteps import Footstep
from zmpwalk.gait.target import steps_to_target
from zmpwalk.geometry import mean_angle, yaw_of
from zmpwalk.model.cart_table import CartTable
from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics
from zmpwalk.nao.actuation import ActuationCorrection
from zmpwalk.nao.interface import Robot
from zmpwalk.nao.odometry import (
    LeggedOdometry,
    compose_pose,
    encoder_com_level,
    invert_pose,
    level_to_world_offset,
    relative_pose,
)
from zmpwalk.nao.rate_limit import JointRateLimiter
from zmpwalk.nao.stabilizer import BalanceStabilizer
from zmpwalk.nao.whole_body import WholeBodyIK, pose_matrix

__all__ = ["WalkEngine", "LOG_COLUMNS", "standing_posture"]

_SOFTENED = np.concatenate([nao.LEG_INDEX[s] for s in nao.SIDES])  # the leg joints (K4)


def _step_at(plan, k: int):
    """The step in progress at tick ``k`` (in double support: the next one; None after the last)."""
    j = plan.step_index_at(k)
    return None if j < 0 else plan.steps[j]


class WalkEngine:
    """The 100 Hz walking loop on a :class:`~zmpwalk.nao.interface.Robot`.

    Args:
        cfg: the whole configuration (controller, gait, estimation, engine switches).
        robot: the robot to drive, standing in its initial posture with the feet's midpoint at
            the walk frame's origin (as :class:`~zmpwalk.sim.mujoco.robot.MujocoNao` starts).
        base_posture: the robot's initial joint angles (26,); arms and head keep them.
    """

    def __init__(self, cfg: Config, robot: Robot, base_posture: np.ndarray):
        if abs(robot.control_dt - cfg.model.ts) > 1e-12:
            raise ValueError(
                f"the robot runs every {robot.control_dt!r} s but model.ts = {cfg.model.ts!r} s: "
                "set model.ts (and robot.control_dt) to the robot's control period"
            )
        self.cfg = cfg
        self.robot = robot
        eng = cfg.engine
        self.model = CartTable.from_config(cfg.model)
        self.controller = build_controller(eng.controller, self.model, cfg)
        self.hold_planner = None  # plans the CoM on a single support held for an inward push
        if cfg.balance.enabled and cfg.balance.hold_planner == "preview" and (
            eng.controller != "preview"
        ):
            self.hold_planner = build_controller("preview", self.model, cfg)
        gait = cfg.gait
        if cfg.balance.enabled and cfg.balance.step_adjustment:  # room for both corrections
            gait = dataclasses.replace(
                gait, step_correction_max=gait.step_correction_max + cfg.balance.step_max
            )
        self.window_length = self.controller.length
        if self.hold_planner is not None:
            self.window_length = max(self.window_length, self.hold_planner.length)
        # the rolling plan: steps planned as far as the longest window and two steps beyond
        # (re-timed swings read ahead of the clock; docs/design/tick.md, "The rolling plan")
        period = round((cfg.gait.single_support_s + cfg.gait.double_support_s) / cfg.model.ts)
        self.planner = SteeredPlanner(
            gait, eng.steps, (eng.speed, eng.lateral, eng.turn), ts=cfg.model.ts,
            horizon_ticks=self.window_length + 2 * period,
        )  # fmt: skip
        self.clip_messages = [c.message() for c in self.planner.plan.command_clips if c.clipped]
        self.estimator = EstimatorChain(self.model, cfg.estimation)
        self.body = kinematics.BodyModel()
        self.ik = WholeBodyIK(
            base_posture, iterations=eng.ik_iterations, torso_pitch=eng.torso_pitch
        )
        self.actuation = ActuationCorrection(eng.actuation_gamma)
        self.rate_limiter = None  # joint targets within the servos' speed limits (nao/rate_limit)
        if eng.rate_limit != "off":
            self.rate_limiter = JointRateLimiter(
                eng.rate_limit, cfg.model.ts, eng.rate_margin, base_posture, eng.rate_weights
            )
        self.stabilizer = BalanceStabilizer(
            eng.stabilizer_gyro, eng.stabilizer_tilt, (eng.torso_pitch, 0.0),
            support_only=eng.stabilizer_support_only, limit=eng.stabilizer_limit,
        )  # fmt: skip
        self.k = 0  # the plan's tick (ahead of real time by clock.skipped after shortened steps)
        self.ticks = 0  # real ticks walked
        self.clock = StepClock()  # step timing adjustment (balance/timing.py)
        self._swing_began = (None, 0)  # (step, real tick its swing began)
        self._switched_at = -1  # the plan tick of the last change of support handled
        frame = robot.read()
        feet_now = self.plan.foot_state(0)
        first = self.plan.steps[0].support
        self.odometry = LeggedOdometry(
            first.side, (first.x, first.y, first.theta), heading=eng.odometry_heading
        )
        self._anchor = eng.anchor_on_odometry and cfg.gait.anchored
        left, right = self.planner.start
        centre = (
            0.5 * (left.x + right.x), 0.5 * (left.y + right.y), mean_angle(left.theta, right.theta)
        )  # fmt: skip
        self.torso_in_stance = relative_pose(centre, self.odometry.torso(frame))
        self.target: tuple[float, float, float] | None = None
        self.messages: list[str] = []  # clip warnings of commands given while walking
        self.rejected_anchors = 0  # touchdowns measured too far from the plan to be trusted
        self.open_ended = False  # a rolling horizon of steps (commands arriving while walking)
        level_to_world = level_to_world_offset(frame, self._planned(feet_now), ("left", "right"))
        com0 = encoder_com_level(frame, self.body.com(frame.q))[:2] + level_to_world
        self.x_cmd = np.zeros((2, 3))
        self.x_cmd[:, 0] = com0
        self.estimator.reset(self.x_cmd)
        self._feedback_gain = cfg.engine.feedback_gain
        self._command_from_controlled = cfg.engine.command_from == "controlled"
        self.balance = None
        self._last_shift = None
        self._uncorrected = (None, None)  # (step, its target before any correction)
        self._landing_applied = np.zeros(2)  # the last corrected swing's landing correction
        self._hold_feedback = False  # the balance layer recovers a push: no sensed ZMP error
        self._ankles_saturated = False  # the support ankle could not hold the last ZMP
        self._frame = None  # this tick's sensor frame
        self.stage_trace: list | None = None  # a list: each tick appends its stages' outputs
        self._plan_feedback_gain = self._feedback_gain
        if cfg.balance.enabled:
            self.balance = BalanceLayer(
                cfg.balance, (cfg.plant.lag_s("x"), cfg.plant.lag_s("y")), cfg.model.com_height,
                cfg.model.gravity, cfg.model.ts, self.body.total_mass,
                (0.5 * cfg.gait.sole_length, 0.5 * cfg.gait.sole_width),
            )  # fmt: skip
            self._plan_feedback_gain = self._feedback_gain * cfg.balance.plan_feedback
        self.repetitive = None
        if cfg.repetitive.enabled:
            self.repetitive = RepetitiveCorrection(
                cfg.repetitive, cfg.plant, cfg.model.com_height, cfg.model.gravity, cfg.model.ts
            )
        self._fsr_delay = cfg.estimation.fsr_delay_samples
        self.stiffness = None  # the servo stiffness estimate the load feedforward uses (K1-K3)
        self._q_sent = None  # the joint targets commanded last tick
        if self.balance is not None and cfg.stiffness.enabled:
            self.stiffness = StiffnessEstimator(
                cfg.stiffness, cfg.balance.joint_stiffness, cfg.model.ts, self._fsr_delay,
                self.body.total_mass * cfg.model.gravity, servo=robot.has_stiffness
                and (cfg.stiffness.soften_by == "servo" or robot.stiffness_is_gain),
            )  # fmt: skip
        self._servo_scale = 1.0  # the leg stiffness command, relative to the walk's start
        if self.stiffness is not None and self.stiffness.by_servo:
            self._leg_stiffness = robot.stiffness[_SOFTENED]

    @property
    def plan(self):
        return self.planner.plan

    @property
    def finished(self) -> bool:
        return self.k >= self.plan.n_samples

    @staticmethod
    def _planned(feet_now) -> dict[str, np.ndarray]:
        return {
            "left": np.array([feet_now.left.x, feet_now.left.y]),
            "right": np.array([feet_now.right.x, feet_now.right.y]),
        }

    def _measured_torso(self, frame, support) -> np.ndarray:
        """Torso pose in the world: orientation from the IMU, position from the support foot's
        pose (the odometry's when the plan is anchored on it, else the plan's) and the support
        leg's encoder kinematics (legged odometry)."""
        torso_T_sole = kinematics.leg_fk(support.side, frame.q[nao.LEG_INDEX[support.side]])
        world_R_torso = frame.imu_rot
        world_T_sole = support.matrix()
        if self._anchor and self.odometry.side == support.side:  # where odometry has the foot
            x, y, th = self.odometry.pose
            world_T_sole = Footstep.trusted(float(x), float(y), float(th), support.side).matrix()
        world_p_torso = world_T_sole[:3, 3] - world_R_torso @ torso_T_sole[:3, 3]
        return pose_matrix(world_R_torso, world_p_torso)

    def _correct(self, frame):
        """The actuation-error correction for this tick, fed with the encoder leg poses."""
        if self.actuation.gamma == 0.0:
            return None
        measured = {
            side: kinematics.leg_fk(side, frame.q[nao.LEG_INDEX[side]]) for side in nao.SIDES
        }

        def correct(side: str, target: np.ndarray) -> np.ndarray:
            return self.actuation.correct(side, target, measured[side])

        return correct

    # ---------------------------------------------------------------- the stages of a tick
    def _sense(self) -> Sensed:
        """Stage ``sense``: read the robot."""
        return Sensed(self.robot.read())

    def _estimate(self, sensed: Sensed) -> Estimate:
        """Stage ``estimate``: legged odometry (its base moved to the new support foot at a
        change of support), the encoder CoM and the FSR ZMP in the world frame, the servo
        stiffness estimate, and the estimated CoM state of this tick."""
        frame, k, plan = sensed.frame, self.k, self.plan
        switched, measured = self._switch_support(frame, k, plan)
        feet_now = plan.foot_state(k)
        com_level = encoder_com_level(frame, self.body.com(frame.q))[:2]
        if self._anchor:  # through the odometry's support foot
            com_enc = self.odometry.to_world(frame, com_level)
            zmp_meas = self.odometry.to_world(frame, frame.zmp[:2])
        else:  # the feet in contact where the open-loop plan has them
            contact = ("left", "right") if feet_now.both_on_ground else (feet_now.support.side,)
            level_to_world = level_to_world_offset(frame, self._planned(feet_now), contact)
            com_enc = com_level + level_to_world
            zmp_meas = frame.zmp[:2] + level_to_world
        if self.stiffness is not None:  # eqs. K1-K3 on the targets sent last tick
            self.stiffness.update(
                frame.q, frame.imu_rot, self._q_sent, (frame.load_left, frame.load_right),
                (frame.cop_left, frame.cop_right), self._servo_scale,
            )  # fmt: skip
        return Estimate(com_enc, zmp_meas, self.estimator.state, self.estimator.zmp,
                        self.odometry.torso(frame), switched, measured)  # fmt: skip

    def _switch_support(self, frame, k: int, plan) -> tuple[bool, Footstep | None]:
        """At the first tick of a single support: move the odometry's base to the support foot
        (the foot-to-foot transform measured at the end of the double support, both feet
        loaded); returns (switched, the support foot as measured for the plan to anchor on, or
        None). A touchdown measured too far from the plan (``gait.anchor_gate_*``: not a foot
        on the ground) counts as landed where planned."""
        if k == 0 or k == self._switched_at or plan.phase_at(k) == 0 or plan.phase_at(k - 1) != 0:
            return False, None
        self._switched_at = k  # a held plan clock (a lengthened swing) sees this tick again
        step = _step_at(plan, k)
        base, switches = self.odometry.pose, self.odometry.switches
        pose = self.odometry.switch_support(frame, step.support.side)
        planned = step.support
        if not self._anchor:
            return True, None
        if self.odometry.switches == switches:  # the first step: the base did not change
            return True, planned
        # the measured step vs the planned one (the plan's previous support is the old base's)
        gait = self.cfg.gait
        before = plan.steps[step.index - 1].support
        meas = relative_pose(base, pose)
        want = relative_pose(
            (before.x, before.y, before.theta), (planned.x, planned.y, planned.theta)
        )
        if (
            math.hypot(meas[0] - want[0], meas[1] - want[1]) > gait.anchor_gate_m
            or abs(meas[2] - want[2]) > gait.anchor_gate_rad
        ):  # not a foot on the ground (a late touchdown): assume it landed as planned
            self.odometry.pose = compose_pose(base, want)
            self.rejected_anchors += 1
            pose = self.odometry.pose
        return True, Footstep(float(pose[0]), float(pose[1]), float(pose[2]), planned.side)

    def _reference(self, estimate: Estimate) -> Reference:
        """Stage ``reference`` (the gait): the plan grown to its horizon and re-anchored on
        the measured support foot at a change of support; the window, feet and reference ZMP
        of tick ``k``."""
        k = self.k
        if self.open_ended:
            self.planner.extend(k)
        self.planner.advance(k)
        if estimate.measured_support is not None:
            self.planner.anchor(k, estimate.measured_support)
        plan = self.plan
        window = plan.window(k, self.window_length)
        return Reference(k, plan, window, plan.foot_state(k),
                         np.array([window.zmp_x[0], window.zmp_y[0]]))  # fmt: skip

    def _control(self, estimate: Estimate, ref: Reference) -> Command:
        """Stage ``control``: the CoM jerk from the predictive controller (the hold planner's
        while a swing is held for a push towards the support foot), the estimator fed with it,
        the repetitive correction's learning, and the commanded CoM state for the next tick
        (eq. 2)."""
        x_est = estimate.x_est
        x_ctrl = self.x_cmd + self._plan_feedback_gain * (x_est - self.x_cmd)
        zmp_error = estimate.zmp_est - ref.zref
        if self.balance is not None and self._hold_feedback:  # a push is being recovered
            zmp_error = np.zeros(2)
        t0 = time.perf_counter()
        u = self.controller.step(x_ctrl, ref.window, zmp_error)  # also while held: its state
        if (self.hold_planner is not None and self.clock.hold > 0
                and self.clock.held_inward == ref.feet.step_index):  # fmt: skip
            held = ref.plan.window(ref.k, self.hold_planner.length)
            u = self.hold_planner.step(x_ctrl, held, zmp_error)
        controller_us = (time.perf_counter() - t0) * 1e6
        if not np.all(np.isfinite(u)):
            raise FloatingPointError(
                f"controller returned a non-finite jerk {u} at t = {ref.k * self.model.ts:.2f} s"
            )
        self.estimator.update(u, estimate.com_enc, estimate.zmp_meas)
        if self.repetitive is not None:
            self._learn_repetitive(ref.k, ref.zref)
        x_from = x_ctrl if self._command_from_controlled else self.x_cmd
        x_cmd = x_from @ self.model.A.T + np.outer(u, self.model.b)
        deviation = self._feedback_gain * (self.estimator.state - x_cmd)
        return Command(u, x_cmd, self.x_cmd, deviation, controller_us)

    def _balance(self, estimate: Estimate, ref: Reference, cmd: Command) -> BalanceDecision | None:
        """Stage ``balance`` (:meth:`zmpwalk.balance.layer.BalanceLayer.update`)."""
        if self.balance is None:
            return None
        feet_now, swing = ref.feet, None
        if not feet_now.both_on_ground:
            st = ref.plan.steps[feet_now.step_index]
            phase = self.clock.phase(feet_now.step_index, self.ticks, feet_now.swing_phase)
            swing = Swing(st.index, phase, self.clock.remaining(ref.k, st.ss_end) * self.model.ts)
        return self.balance.update(BalanceInput(
            com_enc=estimate.com_enc, x_sensed=cmd.x_sensed, encoder_gain=self._feedback_gain,
            support_switched=estimate.support_switched, x_cmd=cmd.x_cmd,
            deviation=cmd.deviation, both_on_ground=feet_now.both_on_ground, swing=swing,
            landing_applied=self._landing_applied,
        ))  # fmt: skip

    def _feet(self, estimate: Estimate, ref: Reference, decision) -> Feet:
        """Stage ``feet`` (the gait): the swing re-timed and its landing corrected (eq. 36 on
        the estimated ZMP error, plus the balance layer's step), then the feet of the next
        tick on the plan clock."""
        feet_now = ref.feet
        if not feet_now.both_on_ground:
            self._correct_step(ref, estimate, decision)
        feet_next = self._next_foot_state()
        support = "mean" if feet_next.both_on_ground else feet_next.support.side
        return Feet(feet_next, feet_next.sole_matrices(), support)

    def _correct_step(self, ref: Reference, estimate: Estimate, decision) -> None:
        """Move the swinging foot: eq. 36 on the predicted ZMP error (``gait.step_correction_*``)
        plus the balance layer's capture-point step; none once the landing is frozen."""
        feet_now, k = ref.feet, ref.k
        shift = np.zeros(2)
        if self.cfg.gait.step_correction_gain > 0:
            z_next = self.estimator.zmp
            ref_next = np.array([ref.window.zmp_x[1], ref.window.zmp_y[1]])
            bound = self.cfg.gait.step_correction_max
            kp = self.cfg.gait.step_correction_gain
            shift += np.clip(kp * (z_next - ref_next), -bound, bound)
        elif decision is None:
            return
        if decision is not None:
            k = self._retime(k, feet_now, decision)
            offset = decision.step_offset
            if offset is not None and offset.any():  # stepping on a push: the walk keeps
                self.planner.cancel_stop_ramp(k)  # its full steps to the end
            if offset is None:
                return
            shift += offset
        key = (feet_now.step_index, float(shift[0]), float(shift[1]))
        if key != self._last_shift:  # unchanged: the plan already has it
            j = feet_now.step_index
            if self._last_shift is None or self._last_shift[0] != j:
                self._uncorrected = (j, self.plan.steps[j].target)
                if not shift.any():  # a swing's first tick without a correction: nothing to do
                    self._last_shift = key
                    self._landing_applied = np.zeros(2)
                    return
            self._last_shift = key
            target = self.planner.correct_step(k, shift, kp=1.0)
            if decision is not None and target is not None:  # what the limits let through
                first = self._uncorrected[1]
                self._landing_applied = np.array([target.x - first.x, target.y - first.y])

    def _retime(self, k: int, feet_now, decision) -> int:
        """Step timing (``balance.step_timing``, :func:`~zmpwalk.balance.timing.retime_swing`):
        land the swing sooner or later when that catches the capture point better; returns the
        plan tick to go on from (``self.k`` moves with it)."""
        st = self.plan.steps[feet_now.step_index]
        if self._swing_began[0] != st.index:
            self._swing_began = (st.index, self.ticks)
        phase = self.clock.phase(st.index, self.ticks, feet_now.swing_phase)
        if phase > self.cfg.balance.step_freeze or decision.retime is None:
            return k  # no axis asks for a step: nothing to re-time (the usual tick)
        self.planner.cancel_stop_ramp(k)  # pushed: the walk keeps its full steps to the end
        base = self._uncorrected[1] if self._uncorrected[0] == st.index else st.target
        self.k = retime_swing(
            self.clock, self.balance.omega, decision.inward, self.cfg, decision.retime, st, k,
            self.ticks, phase, base,
            self.ticks - self._swing_began[1], feet_now.trajectory.matrix(phase)[:2, 3],
        )  # fmt: skip
        return self.k

    def _next_foot_state(self):
        """The plan's contact state at the next tick, on the plan clock (held while a swing is
        lengthened) with a re-timed swing's phase (:class:`~zmpwalk.balance.timing.StepClock`)."""
        step_k = 0 if self.clock.hold > 0 else 1
        feet_next = self.plan.foot_state(min(self.k + step_k, self.plan.n_samples - 1))
        warped = self.clock.phase(feet_next.step_index, self.ticks + 1, feet_next.swing_phase)
        if warped != feet_next.swing_phase:
            feet_next = dataclasses.replace(feet_next, swing_phase=warped)
        return feet_next

    def _posture(self, sensed: Sensed, ref: Reference, feet: Feet, decision) -> Posture:
        """Stage ``posture``: the whole-body IK (torso placement and analytical leg IK, the
        actuation-error correction) for the commanded CoM, the balance layer's correction and
        the repetitive correction's offset in it, on the next tick's feet."""
        frame = sensed.frame
        world_T_left_sole, world_T_right_sole = feet.soles["left"], feet.soles["right"]
        yaw = mean_angle(yaw_of(world_T_left_sole), yaw_of(world_T_right_sole))
        com_target = np.array([self.x_cmd[0, 0], self.x_cmd[1, 0], self.cfg.model.com_height])
        offset = np.zeros((2, 3))
        if self.repetitive is not None:
            offset = self.repetitive.offset(step_phase(self.plan, feet.next.k))
            com_target[:2] += offset[:, 0]
        swing, measured_torso, blend = self._swing_frame(frame, ref.feet, feet.next)
        sol = self.ik.solve(
            com_target, world_T_left_sole, world_T_right_sole, yaw, feet.support,
            correct=self._correct(frame),
            swing=swing, measured_torso=measured_torso, blend=blend,
        )  # fmt: skip
        return Posture(sol.q, sol.torso, com_target, offset, bool(sol.clipped))

    def _servo(self, sensed: Sensed, feet: Feet, posture: Posture, decision) -> np.ndarray:
        """Stage ``servo``: the targets sent. The balance layer's ZMP realised on the posture
        (B4-B5), the ankle stabilizer's IMU feedback, the softening of a robot stiffer than the
        nominal one (K4) and the servos' speed limits (each when enabled)."""
        frame, q_cmd, support = sensed.frame, posture.q, feet.support
        if decision is not None:
            contact = ("left", "right") if feet.next.both_on_ground else (support,)
            stiffness = self.balance.stiffness if self.stiffness is None else (
                self.stiffness.effective)  # fmt: skip
            q_cmd = self.balance.realise(
                q_cmd, posture.torso, feet.soles, contact, self.x_cmd, decision.zmp_demand,
                (frame.load_left, frame.load_right), stiffness,
            )  # fmt: skip
            self._ankles_saturated = self.balance.saturated
        if self.stabilizer.enabled:
            q_cmd = self.stabilizer.apply(q_cmd.copy(), frame.imu_gyro, frame.imu_rot, support)
        if self.stiffness is not None:
            self._soften_servos()
            q_cmd = self.stiffness.soften(q_cmd, frame.q, _SOFTENED)
        if self.rate_limiter is not None:
            q_cmd = self.rate_limiter.limit(q_cmd, swing=feet.next.swing_side)
        return q_cmd

    def _soften_servos(self) -> None:
        """The leg servos' stiffness command lowered to the nominal robot's (K4, when softened
        through the servos)."""
        scale = self.stiffness.servo_scale  # 1 unless softened through the servos
        if scale != self._servo_scale and (abs(scale - self._servo_scale) > 1e-3 or scale == 1):
            stiffness = self.robot.stiffness
            stiffness[_SOFTENED] = self._leg_stiffness * scale
            self.robot.set_stiffness(stiffness)
            self._servo_scale = scale

    def _learn_repetitive(self, k: int, zref: np.ndarray) -> None:
        """Feed the repetitive correction: this tick's reference, and the FSR ZMP of this tick
        (bias estimate removed), relative to the measured support foot, as the ZMP of the sample
        ``fsr_delay_samples`` earlier it shows; samples where the balance layer's ankles were
        saturated (a push) are not learned."""
        rep, frame = self.repetitive, self._frame
        rep.record(k, zref, step_phase(self.plan, k))
        j = k - self._fsr_delay
        ph = rep.phase_of(j)
        if ph is None:
            return
        foot_rot = frame.foot_rot_left if ph.side == "left" else frame.foot_rot_right
        foot_pos = frame.foot_pos_left if ph.side == "left" else frame.foot_pos_right
        zmp = frame.zmp[:2] - np.asarray(self.estimator.bias)  # the level frame has world axes
        local = measured_local(zmp, foot_pos, yaw_of(foot_rot), ph.sign)
        rep.observe(j, local, not self._ankles_saturated)

    def _swing_frame(self, frame, feet_now, feet_next):
        """(swing side, measured torso pose, frame blend) for the IK's swing foot, or Nones.

        ``engine.swing_frame_blend = (0, 0)``: the measured torso frame from the second tick of
        the single support on; else ramped in and/or out over the swing
        (:func:`~zmpwalk.engine.transitions.swing_frame_weight`).
        """
        eng = self.cfg.engine
        if not eng.swing_in_measured_torso or feet_next.both_on_ground:
            return None, None, None
        if eng.swing_frame_blend[0] == 0.0:
            if feet_now.both_on_ground:
                return None, None, None
            if eng.swing_frame_blend[1] == 0.0:
                return feet_next.swing_side, self._measured_torso(frame, feet_now.support), None
        w = swing_frame_weight(feet_next.swing_phase, *eng.swing_frame_blend)

        def blend(commanded, measured):
            return blend_pose(commanded, measured, w)

        return feet_next.swing_side, self._measured_torso(frame, feet_next.support), blend

    # ---------------------------------------------------------------- walking where it is sent
    def set_command(self, vx: float, vy: float, wz: float):
        """New walk command [m/s, m/s, rad/s] for the steps not yet started.

        Clipped to the envelope of this walk's gait (the clip message is appended to
        :attr:`messages` and :attr:`clip_messages`); returns the
        :class:`~zmpwalk.gait.footsteps.CommandClip`. After :meth:`stop` it changes nothing.
        """
        clip = self.planner.set_command(vx, vy, wz, self.k)
        if clip.clipped:
            self.clip_messages.append(clip.message())
            self.messages.append(clip.message())
        return clip

    def stop(self) -> int:
        """End the walk standing: the next step that can still change closes the feet; the plan
        then finishes with the final double support and stand. Returns the walk's step count."""
        return self.planner.stop(self.k)

    def set_target(self, x: float, y: float, theta: float) -> int:
        """Walk to the torso pose (x, y, theta) [m, m, rad] of the start frame and stop there
        (omnidirectional, within the gait's limits). Returns the walk's step count."""
        values = tuple(float(v) for v in (x, y, theta))
        if not all(np.isfinite(values)):
            raise ValueError(f"target must be finite (x, y, theta), got {(x, y, theta)!r}")
        stance = compose_pose(values, invert_pose(self.torso_in_stance))
        nominal = self.planner.nominal_planner.steps
        first = self.planner.first_unstarted(self.k)
        if first >= len(nominal):
            raise ValueError("the walk is closing its last step; a target can no longer be set")
        st = nominal[first]
        feet = {st.support.side: st.support, st.swing_side: st.start}
        commands = steps_to_target(
            (feet["left"], feet["right"]), stance, self.cfg.gait,
            first_swing=st.swing_side if first > 0 else None,
        )  # fmt: skip
        self.planner.set_step_commands(commands, self.k)
        self.target = values
        return self.planner.n_steps

    def commanded_pose(self) -> tuple[float, float, float]:
        """The torso pose (start frame) the commands ask for at the end of the walk: the target
        if one is set, else the nominal plan's final stance composed with the torso's offset in
        the start stance (the nominal plan integrates the applied commands step by step)."""
        if self.target is not None:
            return self.target
        left, right = self.planner.nominal_final_stance()
        centre = (0.5 * (left.x + right.x), 0.5 * (left.y + right.y),
                  mean_angle(left.theta, right.theta))  # fmt: skip
        return tuple(float(v) for v in compose_pose(centre, self.torso_in_stance))

    def tick(self) -> TickRecord:
        """Run one control period, the stages of :data:`~zmpwalk.engine.stages.STAGES` in order;
        returns the record of this tick (its truth fields unset)."""
        if self.finished:
            raise ValueError("the walk plan is finished; build a new engine to walk again")
        t_start = time.perf_counter()
        trace = self.stage_trace
        sensed = self._sense()
        self._frame = sensed.frame
        estimate = self._estimate(sensed)
        ref = self._reference(estimate)
        cmd = self._control(estimate, ref)
        self.x_cmd = cmd.x_cmd
        decision = self._balance(estimate, ref, cmd)
        if decision is not None:
            self.x_cmd = self.x_cmd + decision.com_correction
            self._hold_feedback = decision.hold_feedback
        feet = self._feet(estimate, ref, decision)
        posture = self._posture(sensed, ref, feet, decision)
        q_cmd = self._servo(sensed, feet, posture, decision)
        if trace is not None:
            trace.append((sensed, estimate, ref, cmd, decision, feet, posture, q_cmd))
        tick_us = (time.perf_counter() - t_start) * 1e6  # the engine's work, without the physics
        self.robot.command(q_cmd)
        self._q_sent = q_cmd
        self.robot.step()
        t_real = self.ticks * self.model.ts
        self.k += self.clock.advance()
        self.ticks += 1
        return self._record(t_real, sensed.frame, estimate, ref, cmd, posture, tick_us)

    def _record(self, t_real, frame, estimate, ref, cmd, posture, tick_us) -> TickRecord:
        info = self.controller.info()
        bias = self.estimator.bias
        feet_now, u = ref.feet, cmd.u
        x_est, zmp_est, zmp_meas, com_enc = (estimate.x_est, estimate.zmp_est,
                                             estimate.zmp_meas, estimate.com_enc)  # fmt: skip
        step = _step_at(ref.plan, ref.k)
        command = (0.0, 0.0, 0.0) if step is None else step.command
        odom, offset = estimate.odometry_torso, posture.com_offset
        return TickRecord(
            t=t_real, phase=int(feet_now.phase),
            step=-1 if feet_now.step_index is None else feet_now.step_index,
            zmp_ref_x=ref.zref[0], zmp_ref_y=ref.zref[1],
            zmp_meas_x=zmp_meas[0], zmp_meas_y=zmp_meas[1],
            zmp_est_x=zmp_est[0], zmp_est_y=zmp_est[1],
            com_enc_x=com_enc[0], com_enc_y=com_enc[1],
            com_est_x=x_est[0, 0], com_est_y=x_est[1, 0],
            com_cmd_x=self.x_cmd[0, 0], com_cmd_y=self.x_cmd[1, 0],
            jerk_x=u[0], jerk_y=u[1], bias_est_x=bias[0], bias_est_y=bias[1],
            load_left=frame.load_left, load_right=frame.load_right,
            controller_us=cmd.controller_us, tick_us=tick_us,
            qp_active=info.get("qp_active", 0), qp_status=info.get("qp_status", ""),
            ik_clipped=int(posture.clipped),
            plan_left_x=feet_now.left.x, plan_left_y=feet_now.left.y,
            plan_right_x=feet_now.right.x, plan_right_y=feet_now.right.y,
            odom_x=odom[0], odom_y=odom[1], odom_yaw=odom[2],
            cmd_vx=command[0], cmd_vy=command[1], cmd_wz=command[2],
            com_offset_x=offset[0, 0], com_offset_y=offset[1, 0],
            stiffness_est=math.nan if self.stiffness is None else self.stiffness.stiffness,
            stiffness_scale=self._servo_scale,
            **TickRecord.posture(frame.q, frame.imu_rot),
        )  # fmt: skip
