"""The walk's start stance: the posture with the CoM above the plan's first reference ZMP."""

from __future__ import annotations

import numpy as np

from zmpwalk.config import Config
from zmpwalk.gait.plan import FootstepPlanner
from zmpwalk.nao.whole_body import WholeBodyIK, pose_matrix

__all__ = ["standing_posture"]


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
