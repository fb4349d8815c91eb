"""Gait generation: footstep planning, phase timing, ZMP reference, swing-foot trajectories.

- :mod:`zmpwalk.gait.footsteps`: :class:`Footstep` (planar sole-centre pose), NAO step limits,
  command clipping, reachability, adaptive step correction (eqs. 35-36).
- :mod:`zmpwalk.gait.plan`: :func:`plan_walk` / :class:`FootstepPlanner` giving a
  :class:`WalkPlan` with the reference ZMP and the support rectangles per sample (sec. IV-D,
  Fig. 7) and the contact state per tick.
- :mod:`zmpwalk.gait.swing`: Bezier, B-spline and SE(3) minimum-jerk swing trajectories (sec. V,
  eqs. 32-34).
"""

from zmpwalk.gait.config import GaitConfig
from zmpwalk.gait.footsteps import (
    CommandClip,
    Footstep,
    clip_command,
    clip_to_reachable,
    command_limits,
    correct_step,
    next_footstep,
    soles_overlap,
)
from zmpwalk.gait.plan import (
    FootState,
    FootstepPlanner,
    Phase,
    PhaseTiming,
    ReferenceWindow,
    Step,
    WalkPlan,
    plan_walk,
    standing_stance,
)
from zmpwalk.gait.swing import METHODS, SwingTrajectory, swing_pose, swing_velocity

__all__ = [
    "GaitConfig",
    "CommandClip",
    "Footstep",
    "clip_command",
    "clip_to_reachable",
    "command_limits",
    "correct_step",
    "next_footstep",
    "soles_overlap",
    "FootState",
    "FootstepPlanner",
    "Phase",
    "PhaseTiming",
    "ReferenceWindow",
    "Step",
    "WalkPlan",
    "plan_walk",
    "standing_stance",
    "METHODS",
    "SwingTrajectory",
    "swing_pose",
    "swing_velocity",
]
