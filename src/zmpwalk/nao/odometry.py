"""From the robot's own sensor frame to the walk's world frame (legged odometry).

The sensors give the CoM (from the encoders, eq. 11) and the FSR ZMP in the *level frame*: the
torso origin with world-parallel axes (see :mod:`zmpwalk.nao.interface`). The walk plan lives
in a world frame fixed to the ground. Assuming the feet in contact stand where the plan put them
(the usual legged-odometry assumption; the real robot slips a little and this error is what the
observer and the bias state absorb), the level-frame origin's world position follows from the
feet on the ground: ``offset = mean(planned feet) - mean(measured feet)``, over the feet in
contact.

:class:`LeggedOdometry` replaces that assumption while walking: the support foot's world pose is
chained over the steps from the encoders (the measured foot-to-foot transform at each change
of support) and the torso pose follows from it every tick; the engine re-anchors the plan on
the measured support foot (docs/design/walking.md, "Walking where it is sent").
"""

from __future__ import annotations

import math

import numpy as np

from zmpwalk.geometry import yaw_of
from zmpwalk.nao.interface import SensorFrame

__all__ = [
    "level_to_world_offset", "encoder_com_level", "planar_yaw", "compose_pose", "relative_pose",
    "invert_pose", "foot_to_foot", "LeggedOdometry",
]  # fmt: skip


def level_to_world_offset(
    frame: SensorFrame, planned: dict[str, np.ndarray], contact: tuple[str, ...]
) -> np.ndarray:
    """(2,) offset that maps level-frame x, y to the world: ``world = level + offset``.

    ``planned``: side -> planned world (x, y) of that sole centre; ``contact``: the sides whose
    feet are on the ground (one in single support, both in double support).
    """
    if not contact:
        raise ValueError("contact must name at least one foot on the ground")
    measured = {"left": frame.foot_pos_left, "right": frame.foot_pos_right}
    off = np.zeros(2)
    for side in contact:
        off += np.asarray(planned[side][:2]) - measured[side][:2]
    return off / len(contact)


def encoder_com_level(frame: SensorFrame, com_in_torso: np.ndarray) -> np.ndarray:
    """Encoder CoM (3,) in the level frame: the torso-frame CoM rotated by the IMU orientation."""
    return frame.imu_rot @ com_in_torso


# --------------------------------------------------------------------------------------------
# planar poses (x, y, yaw) and the encoder odometry chained over the steps
# --------------------------------------------------------------------------------------------
planar_yaw = yaw_of  # heading of a rotation's x axis in the ground plane [rad]


def compose_pose(a, b) -> np.ndarray:
    """Planar pose ``a (+) b``: ``b`` (x, y, yaw) expressed in the frame of ``a``."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]])


def relative_pose(a, b) -> np.ndarray:
    """Planar pose of ``b`` in the frame of ``a`` (``a (-) b``; the yaw difference wrapped)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, math.remainder(b[2] - a[2], 2 * math.pi)])


def invert_pose(a) -> np.ndarray:
    """The planar pose ``a^-1`` (``a (+) a^-1 = 0``)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2]])


def _foot_level(frame: SensorFrame, side: str) -> tuple[np.ndarray, np.ndarray]:
    if side == "left":
        return frame.foot_pos_left, frame.foot_rot_left
    if side == "right":
        return frame.foot_pos_right, frame.foot_rot_right
    raise ValueError(f"side must be 'left' or 'right', got {side!r}")


def foot_to_foot(frame: SensorFrame, from_side: str, to_side: str) -> np.ndarray:
    """Measured planar pose (dx, dy, dyaw) of the ``to_side`` sole in the ``from_side`` sole's
    frame, from the encoders (leg kinematics) and the IMU tilt.

    Both feet are in the level frame, whose yaw is the IMU's: the relative pose does not depend
    on it (only the tilt, which projects the kinematics onto the ground, enters).
    """
    pa, ra = _foot_level(frame, from_side)
    pb, rb = _foot_level(frame, to_side)
    a = (pa[0], pa[1], planar_yaw(ra))
    b = (pb[0], pb[1], planar_yaw(rb))
    return relative_pose(a, b)


class LeggedOdometry:
    """Torso pose (x, y, yaw) in the walk's frame from the encoders and the IMU, every tick.

    One foot at a time is the *base* of the chain: its world pose is held while it carries the
    robot. When the support passes to the other foot (:meth:`switch_support`, called by the
    engine when that foot's single support begins, i.e. at the end of the double support that
    follows its touchdown, both feet loaded), the new base's pose is the old base's composed
    with the measured foot-to-foot transform. The torso is the base composed with the measured
    torso-in-foot pose.

    ``heading="imu"`` (default): the measured feet and torso are taken in the level frame, whose
    axes carry the IMU's orientation: positions are chained through the encoders, the heading is
    the IMU's (as the whole-body IK places the swing foot with it). ``heading="encoders"``: the
    yaw is chained through the encoders too (:func:`foot_to_foot`), the IMU giving only the tilt;
    a support foot that spins on the ground is then not seen (docs/design/walking.md).

    Args:
        side: the foot the chain starts on.
        pose: its planar world pose (x, y, yaw) (the plan's start stance).
        heading: ``"imu"`` or ``"encoders"``.
    """

    def __init__(self, side: str, pose, heading: str = "imu"):
        if side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        if heading not in ("imu", "encoders"):
            raise ValueError(f"heading must be 'imu' or 'encoders', got {heading!r}")
        pose = np.asarray(pose, dtype=float)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise ValueError(f"pose must be 3 finite numbers (x, y, yaw), got {pose!r}")
        self.side = side
        self.pose = pose
        self.heading = heading
        self.switches = 0
        self._yaw0: float | None = None  # IMU heading of the walk frame's x axis

    def _level(self, frame: SensorFrame, side: str) -> np.ndarray:
        """Planar pose of a foot in the level frame, its yaw relative to the start heading."""
        p, r = _foot_level(frame, side)
        if self._yaw0 is None:
            self._yaw0 = planar_yaw(r) - self.pose[2] if side == self.side else 0.0
        return np.array([p[0], p[1], planar_yaw(r) - self._yaw0])

    def _step(self, frame: SensorFrame, side: str) -> np.ndarray:
        """World pose of ``side`` from the base."""
        if self.heading == "encoders":
            return compose_pose(self.pose, foot_to_foot(frame, self.side, side))
        base, other = self._level(frame, self.side), self._level(frame, side)
        c, s = math.cos(self._yaw0), math.sin(self._yaw0)
        dx, dy = other[0] - base[0], other[1] - base[1]
        return np.array([
            self.pose[0] + c * dx + s * dy, self.pose[1] - s * dx + c * dy,
            self.pose[2] + math.remainder(other[2] - self.pose[2], 2 * math.pi),
        ])  # fmt: skip

    def switch_support(self, frame: SensorFrame, side: str) -> np.ndarray:
        """Make ``side`` the base (no-op if it already is); returns its world pose."""
        self._level(frame, self.side)
        if side != self.side:
            self.pose = self._step(frame, side)
            self.side = side
            self.switches += 1
        return self.pose.copy()

    def foot(self, frame: SensorFrame, side: str) -> np.ndarray:
        """World pose of either foot as the encoders see it from the base."""
        self._level(frame, self.side)
        return self.pose.copy() if side == self.side else self._step(frame, side)

    def _rotation(self, frame: SensorFrame) -> tuple[np.ndarray, float]:
        """Measured base foot in the level frame, and the yaw from level to world axes."""
        p, r = _foot_level(frame, self.side)
        if self.heading == "encoders":
            return p, self.pose[2] - planar_yaw(r)
        self._level(frame, self.side)
        return p, -self._yaw0

    def torso(self, frame: SensorFrame) -> np.ndarray:
        """World planar pose (x, y, yaw) of the torso at this tick."""
        _, dyaw = self._rotation(frame)
        xy = self.to_world(frame, (0.0, 0.0))
        yaw = planar_yaw(frame.imu_rot) + dyaw
        yaw = self.pose[2] + math.remainder(yaw - self.pose[2], 2 * math.pi)
        return np.array([xy[0], xy[1], yaw])

    def to_world(self, frame: SensorFrame, level_xy) -> np.ndarray:
        """World (x, y) of a level-frame point (the encoder CoM, the FSR ZMP), through the base
        foot: ``base + Rz(dyaw) (p - measured base foot)``, ``dyaw`` the level-to-world yaw."""
        p, dyaw = self._rotation(frame)
        c, s = math.cos(dyaw), math.sin(dyaw)
        dx, dy = level_xy[0] - p[0], level_xy[1] - p[1]
        return np.array([self.pose[0] + c * dx - s * dy, self.pose[1] + s * dx + c * dy])
