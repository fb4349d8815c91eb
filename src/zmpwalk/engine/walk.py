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
   correction (section VI), add the balance stabilizer's IMU feedback to the support ankle
   (:mod:`zmpwalk.nao.stabilizer`, off by default) and command the joints; step the robot.

The engine only wires the packages together; the maths lives in ``model``, ``control``,
``estimation``, ``gait`` and ``robot``.
"""

from __future__ import annotations

import time

import numpy as np

from zmpwalk.config import Config
from zmpwalk.engine.controllers import build_controller
from zmpwalk.engine.record import LOG_COLUMNS, TickRecord
from zmpwalk.estimation.observer import EstimatorChain
from zmpwalk.gait.plan import FootstepPlanner
from zmpwalk.geometry import mean_angle, yaw_of
from zmpwalk.model.cart_table import CartTable
from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics
from zmpwalk.nao.actuation import ActuationCorrection
from zmpwalk.nao.interface import Robot
from zmpwalk.nao.odometry import encoder_com_level, level_to_world_offset
from zmpwalk.nao.stabilizer import BalanceStabilizer
from zmpwalk.nao.whole_body import WholeBodyIK, pose_matrix

__all__ = ["WalkEngine", "LOG_COLUMNS", "standing_posture"]


def standing_posture(cfg: Config, base_posture: np.ndarray) -> np.ndarray:
    """Joint angles of the start stance with the CoM at ``com_height`` above the reference ZMP.

    Starting with the CoM right above the plan's first reference ZMP means the controllers start
    at equilibrium (a CoM 2 cm off its reference would ask for a violent first correction).
    """
    planner = FootstepPlanner(cfg.gait, 1, (0.0, 0.0, 0.0), ts=cfg.model.ts)
    plan = planner.plan
    poses = plan.foot_poses(0)
    ref = plan.window(0, 1)
    ik = WholeBodyIK(base_posture, iterations=20, torso_pitch=cfg.engine.torso_pitch)
    sol = ik.solve(
        np.array([ref.zmp_x[0], ref.zmp_y[0], cfg.model.com_height]),
        pose_matrix(poses["left"][1], poses["left"][0]),
        pose_matrix(poses["right"][1], poses["right"][0]),
        0.0,
        check=True,
    )
    if sol.clipped or not sol.com_error < 1e-6:
        raise ValueError(
            f"model.com_height = {cfg.model.com_height} m cannot be reached standing "
            f"(CoM error {sol.com_error:.3g} m, joint limits hit: {sol.clipped})"
        )
    return sol.q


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
        self.planner = FootstepPlanner(
            cfg.gait, eng.steps, (eng.speed, eng.lateral, eng.turn), ts=cfg.model.ts
        )
        self.clip_messages = [c.message() for c in self.planner.plan.command_clips if c.clipped]
        self.estimator = EstimatorChain(self.model, cfg.estimation)
        self.body = kinematics.BodyModel()
        self.ik = WholeBodyIK(
            base_posture, iterations=eng.ik_iterations, torso_pitch=eng.torso_pitch
        )
        self.actuation = ActuationCorrection(eng.actuation_gamma)
        self.stabilizer = BalanceStabilizer(
            eng.stabilizer_gyro, eng.stabilizer_tilt, (eng.torso_pitch, 0.0),
            support_only=eng.stabilizer_support_only,
        )  # fmt: skip
        self.window_length = self.controller.length
        self.k = 0
        frame = robot.read()
        fs = self.plan.foot_state(0)
        off = level_to_world_offset(frame, self._planned(fs), ("left", "right"))
        com0 = encoder_com_level(frame, self.body.com(frame.q))[:2] + off
        self.x_cmd = np.zeros((2, 3))
        self.x_cmd[:, 0] = com0
        self.estimator.reset(self.x_cmd)
        self.u = np.zeros(2)
        self._kappa = cfg.engine.feedback_gain
        self._command_from_controlled = cfg.engine.command_from == "controlled"

    @property
    def plan(self):
        return self.planner.plan

    @property
    def finished(self) -> bool:
        return self.k >= self.plan.n_samples

    @staticmethod
    def _planned(fs) -> dict[str, np.ndarray]:
        return {
            "left": np.array([fs.left.x, fs.left.y]),
            "right": np.array([fs.right.x, fs.right.y]),
        }

    def _measured_torso(self, frame, support) -> np.ndarray:
        """Torso pose in the world: orientation from the IMU, position from the support foot's
        planned pose and the support leg's encoder kinematics (legged odometry)."""
        foot_in_torso = kinematics.leg_fk(support.side, frame.q[nao.LEG_INDEX[support.side]])
        rot = frame.imu_rot
        foot_world = support.matrix()
        pos = foot_world[:3, 3] - rot @ foot_in_torso[:3, 3]
        return pose_matrix(rot, pos)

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

    def tick(self) -> TickRecord:
        """Run one control period; returns the record of this tick (its truth fields unset)."""
        if self.finished:
            raise ValueError("the walk plan is finished; build a new engine to walk again")
        t_start = time.perf_counter()
        k, plan, robot = self.k, self.plan, self.robot
        frame = robot.read()
        fs = plan.foot_state(k)
        window = plan.window(k, self.window_length)
        contact = ("left", "right") if fs.both_on_ground else (fs.support.side,)
        # --- measurements in the world frame (legged odometry)
        off = level_to_world_offset(frame, self._planned(fs), contact)
        com_enc = encoder_com_level(frame, self.body.com(frame.q))[:2] + off
        zmp_meas = frame.zmp[:2] + off
        # --- estimation and control
        x_est = self.estimator.state
        zmp_est = self.estimator.zmp
        zref = np.array([window.zmp_x[0], window.zmp_y[0]])
        x_ctrl = self.x_cmd + self._kappa * (x_est - self.x_cmd)
        t0 = time.perf_counter()
        u = self.controller.step(x_ctrl, window, zmp_est - zref)
        controller_us = (time.perf_counter() - t0) * 1e6
        if not np.all(np.isfinite(u)):
            raise FloatingPointError(
                f"controller returned a non-finite jerk {u} at t = {k * self.model.ts:.2f} s"
            )
        self.u = u
        self.estimator.update(u, com_enc, zmp_meas)
        x_from = x_ctrl if self._command_from_controlled else self.x_cmd
        self.x_cmd = x_from @ self.model.A.T + np.outer(u, self.model.b)
        # --- feet: step correction (eq. 36) and the poses for the next tick
        if self.cfg.gait.step_correction_gain > 0 and not fs.both_on_ground:
            z_next = self.estimator.zmp
            ref_next = np.array([window.zmp_x[1], window.zmp_y[1]])
            self.planner.correct_step(k, z_next - ref_next)
        k_next = min(k + 1, self.plan.n_samples - 1)
        fs_next = self.plan.foot_state(k_next)
        soles = fs_next.sole_matrices()
        t_left, t_right = soles["left"], soles["right"]
        support = "mean" if fs_next.both_on_ground else fs_next.support.side
        yaw = mean_angle(yaw_of(t_left), yaw_of(t_right))
        com_target = np.array([self.x_cmd[0, 0], self.x_cmd[1, 0], self.cfg.model.com_height])
        swing, measured_torso = None, None
        if (
            self.cfg.engine.swing_in_measured_torso
            and not fs_next.both_on_ground
            and not fs.both_on_ground
        ):
            swing = fs_next.swing_side
            measured_torso = self._measured_torso(frame, fs.support)
        sol = self.ik.solve(
            com_target, t_left, t_right, yaw, support, correct=self._correct(frame),
            swing=swing, measured_torso=measured_torso,
        )  # fmt: skip
        q_cmd = sol.q
        if self.stabilizer.enabled:
            q_cmd = self.stabilizer.apply(q_cmd.copy(), frame.imu_gyro, frame.imu_rot, support)
        tick_us = (time.perf_counter() - t_start) * 1e6  # the engine's work, without the physics
        robot.command(q_cmd)
        robot.step()
        self.k += 1
        info = self.controller.info()
        bias = self.estimator.bias
        return TickRecord(
            t=k * self.model.ts, phase=int(fs.phase),
            step=-1 if fs.step_index is None else fs.step_index,
            zmp_ref_x=zref[0], zmp_ref_y=zref[1],
            zmp_meas_x=zmp_meas[0], zmp_meas_y=zmp_meas[1],
            zmp_est_x=zmp_est[0], zmp_est_y=zmp_est[1],
            com_enc_x=com_enc[0], com_enc_y=com_enc[1],
            com_est_x=x_est[0, 0], com_est_y=x_est[1, 0],
            com_cmd_x=self.x_cmd[0, 0], com_cmd_y=self.x_cmd[1, 0],
            jerk_x=u[0], jerk_y=u[1], bias_est_x=bias[0], bias_est_y=bias[1],
            load_left=frame.load_left, load_right=frame.load_right,
            controller_us=controller_us, tick_us=tick_us,
            qp_active=info.get("qp_active", 0), qp_status=info.get("qp_status", ""),
            ik_clipped=int(sol.clipped),
            plan_left_x=fs.left.x, plan_left_y=fs.left.y,
            plan_right_x=fs.right.x, plan_right_y=fs.right.y,
        )  # fmt: skip
