"""The stages of one walk-engine tick and what each hands to the next (``docs/design/tick.md``).

A tick of :class:`~zmpwalk.engine.walk.WalkEngine` is one pass through :data:`STAGES`, in that
order; each stage reads the outputs of the stages before it (and the state its own object keeps
from tick to tick) and returns a frozen record, so a tick can be timed stage by stage and
replayed from its inputs. The balance stage's own records are
:class:`~zmpwalk.balance.layer.BalanceInput` and :class:`~zmpwalk.balance.layer.BalanceDecision`.

What crosses from one tick to the next is explicit: the commanded CoM state, the joint targets
sent, whether the ankles held the last ZMP, and the states the estimator, the gait (plan and
plan clock) and the balance layer keep in their own objects. Within a tick the balance stage
decides the swing's landing correction and re-timing on this tick's deviation, and the feet
stage after it puts them into the plan (so the step rule answers a push in the same tick).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from zmpwalk.gait.footsteps import Footstep
from zmpwalk.gait.plan import FootState, ReferenceWindow, WalkPlan
from zmpwalk.nao.interface import SensorFrame

__all__ = ["STAGES", "Sensed", "Estimate", "Reference", "Command", "Feet", "Posture"]

#: the stages of a tick, in the order they run
STAGES = ("sense", "estimate", "reference", "control", "balance", "feet", "posture", "servo")


@dataclasses.dataclass(frozen=True)
class Sensed:
    """``sense``: the robot's sensor frame of this tick."""

    frame: SensorFrame


@dataclasses.dataclass(frozen=True)
class Estimate:
    """``estimate``: measurements in the walk's world frame (legged odometry) and the estimated
    CoM state. ``com_enc`` (2,) the encoder CoM, ``zmp_meas`` (2,) the FSR ZMP, ``x_est``
    (2, 3) and ``zmp_est`` (2,) the estimator's state for this tick (before this tick's
    update), ``odometry_torso`` (x, y, yaw) of the torso; at a change of support
    ``support_switched`` and ``measured_support`` (the new support foot as odometry has it;
    None when the plan is not anchored on it)."""

    com_enc: np.ndarray
    zmp_meas: np.ndarray
    x_est: np.ndarray
    zmp_est: np.ndarray
    odometry_torso: np.ndarray
    support_switched: bool
    measured_support: Footstep | None


@dataclasses.dataclass(frozen=True)
class Reference:
    """``reference``: the plan at tick ``k`` (re-anchored at a change of support): its
    reference window for the controllers, the feet now (``feet``) and the reference ZMP
    ``zref`` (2,) of this tick."""

    k: int
    plan: WalkPlan
    window: ReferenceWindow
    feet: FootState
    zref: np.ndarray


@dataclasses.dataclass(frozen=True)
class Command:
    """``control``: the CoM jerk ``u`` (2,), the commanded CoM state ``x_cmd`` (2, 3) it gives
    for the next tick, the state the sensors of this tick answer to (``x_sensed``), the
    deviation the balance layer acts on (``feedback_gain (x_est - x_cmd)``, the estimator
    updated) and the controller's time [us]."""

    u: np.ndarray
    x_cmd: np.ndarray
    x_sensed: np.ndarray
    deviation: np.ndarray
    controller_us: float


@dataclasses.dataclass(frozen=True)
class Feet:
    """``feet``: the plan's contact state for the next tick after the swing's correction and
    re-timing (``next``), its sole poses (4x4, world) and the support the IK keeps under the
    torso (``"mean"`` in double support)."""

    next: FootState
    soles: dict
    support: str


@dataclasses.dataclass(frozen=True)
class Posture:
    """``posture``: the whole-body IK's joint angles ``q`` (26,) for the commanded CoM
    (``com_target`` (3,), the repetitive correction's ``com_offset`` (2, 3) in it), the torso
    pose it solved for (4x4) and whether a leg target was out of reach (``clipped``)."""

    q: np.ndarray
    torso: np.ndarray
    com_target: np.ndarray
    com_offset: np.ndarray
    clipped: bool
