"""Whole-body posture for a CoM target and two foot poses (the IK step of the walk engine).

The cart-table controllers produce a CoM trajectory and the gait produces the feet; the joints
come from placing the torso so that the whole-body CoM (from the joint angles, eq. 11's
kinematic model) lands on the target, then solving both legs in closed form
(:func:`zmpwalk.nao.kinematics.solve_legs`). Because the CoM in the torso frame depends on the
leg angles, the torso placement is refined by fixed-point iteration, warm-started from the
previous tick's posture: the CoM offset changes little in 10 ms, so one iteration per tick keeps
the CoM within a fraction of a millimetre of its target (``tests/test_whole_body.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics

__all__ = ["WholeBodyIK", "PostureSolution", "pose_matrix", "yaw_rotation", "inverse_pose"]


def yaw_rotation(yaw: float, pitch: float = 0.0) -> np.ndarray:
    """``Rz(yaw) Ry(pitch)``: an upright torso turned by ``yaw`` and leaned by ``pitch``."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    return np.array([[cy * cp, -sy, cy * sp], [sy * cp, cy, sy * sp], [-sp, 0.0, cp]])


def pose_matrix(rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
    """Homogeneous 4x4 pose from a rotation matrix and a position."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = position
    return t


def inverse_pose(t: np.ndarray) -> np.ndarray:
    """Inverse of a homogeneous 4x4 rigid transform (transpose the rotation)."""
    out = np.eye(4)
    r = t[:3, :3].T
    out[:3, :3] = r
    out[:3, 3] = -r @ t[:3, 3]
    return out


@dataclass(frozen=True)
class PostureSolution:
    """Joint angles (26,), torso pose (4x4, world), and the IK's report."""

    q: np.ndarray
    torso: np.ndarray
    com_error: float
    clipped: bool
    foot_position_error: float


class WholeBodyIK:
    """Joint angles that put the CoM at a target with the feet at given poses.

    Args:
        base_posture: (26,) posture whose arm and head angles are kept (legs are overwritten).
        iterations: fixed-point iterations of the torso placement per call (>= 1).
        torso_pitch: constant forward lean of the torso [rad] (0: upright).
        body: kinematic mass model (default: the V5 masses, as the simulated robot).
    """

    def __init__(
        self,
        base_posture: np.ndarray,
        iterations: int = 1,
        torso_pitch: float = 0.0,
        body: kinematics.BodyModel | None = None,
    ):
        q = np.array(base_posture, dtype=float)
        if q.shape != (len(nao.JOINT_NAMES),) or not np.all(np.isfinite(q)):
            raise ValueError(f"base_posture must be {len(nao.JOINT_NAMES)} finite angles")
        if not isinstance(iterations, int) or iterations < 1:
            raise ValueError(f"iterations must be an integer >= 1, got {iterations!r}")
        if not math.isfinite(torso_pitch) or abs(torso_pitch) > 0.5:
            raise ValueError(f"torso_pitch must be within [-0.5, 0.5] rad, got {torso_pitch!r}")
        self.q = q
        self.iterations = iterations
        self.torso_pitch = float(torso_pitch)
        self.body = body or kinematics.BodyModel()
        self._left = nao.LEG_INDEX["left"]
        self._right = nao.LEG_INDEX["right"]

    def solve(
        self,
        com_target: np.ndarray,
        left_foot: np.ndarray,
        right_foot: np.ndarray,
        torso_yaw: float,
        support: str = "mean",
        check: bool = False,
        correct=None,
        swing: str | None = None,
        measured_torso: np.ndarray | None = None,
        blend=None,
    ) -> PostureSolution:
        """Posture for a world CoM target (3,) and world sole poses (4x4 each).

        ``support``: which leg fixes the common hip yaw-pitch (``"left"``, ``"right"``, or
        ``"mean"`` in double support); the support foot is then reached exactly. Unreachable
        foot poses are clipped to the joint limits (reported in ``clipped``) rather than
        raising, so the loop never stops on a transient. ``check`` computes the CoM reached
        by the returned posture (one more CoM evaluation, ~0.1 ms); otherwise ``com_error`` is
        NaN. ``correct(side, T) -> T``, if given, adjusts each foot's torso-frame target before
        the leg IK (the actuation-error correction of :mod:`zmpwalk.nao.actuation`).

        ``swing`` and ``measured_torso`` (4x4, world): place the swing foot relative to the
        torso pose the sensors measure instead of the commanded one. Under compliant servos the
        torso rolls and pitches over the support foot (0.05-0.15 rad here), which would carry a
        swing foot planned in the commanded torso frame centimetres off its world target (and
        into the ground early); expressed in the measured torso frame it lands where the gait
        planned it. The support leg keeps the commanded torso, which its servos push towards.
        ``blend(commanded, measured) -> 4x4``, if given, chooses the swing foot's torso frame
        between the two (``zmpwalk.engine.transitions.blend_pose`` at the swing's weight).
        """
        rot = yaw_rotation(torso_yaw, self.torso_pitch)
        q = self.q.copy()
        torso = np.eye(4)
        legs = None
        for it in range(self.iterations):
            com_local = self.body.com(q)
            torso = pose_matrix(rot, com_target - rot @ com_local)
            inv = inverse_pose(torso)
            t_left, t_right = inv @ left_foot, inv @ right_foot
            if swing is not None and measured_torso is not None:
                frame = measured_torso if blend is None else blend(torso, measured_torso)
                inv_m = inverse_pose(frame)
                if swing == "left":
                    t_left = inv_m @ left_foot
                else:
                    t_right = inv_m @ right_foot
            if correct is not None and it == self.iterations - 1:
                t_left, t_right = correct("left", t_left), correct("right", t_right)
            legs = kinematics.solve_legs(t_left, t_right, hip_yaw_pitch_from=support, clip=True)
            q[self._left] = legs.left.angles
            q[self._right] = legs.right.angles
        com_error = math.nan
        if check:
            com_error = float(np.linalg.norm(rot @ self.body.com(q) + torso[:3, 3] - com_target))
        self.q = q
        assert legs is not None
        return PostureSolution(
            q=q.copy(),
            torso=torso,
            com_error=com_error,
            clipped=legs.clipped,
            foot_position_error=float(max(legs.left.position_error, legs.right.position_error)),
        )
