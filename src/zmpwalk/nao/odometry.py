"""From the robot's own sensor frame to the walk's world frame (legged odometry).

The sensors give the CoM (from the encoders, eq. 11) and the FSR ZMP in the *level frame*: the
torso origin with world-parallel axes (see :mod:`zmpwalk.nao.interface`). The walk plan lives
in a world frame fixed to the ground. Assuming the feet in contact stand where the plan put them
(the usual legged-odometry assumption; the real robot slips a little and this error is what the
observer and the bias state absorb), the level-frame origin's world position follows from the
feet on the ground: ``offset = mean(planned feet) - mean(measured feet)``, over the feet in
contact.
"""

from __future__ import annotations

import numpy as np

from zmpwalk.nao.interface import SensorFrame

__all__ = ["level_to_world_offset", "encoder_com_level"]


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
