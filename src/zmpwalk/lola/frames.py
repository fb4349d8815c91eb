"""From LoLA's raw sensor frame to the :class:`~zmpwalk.nao.interface.SensorFrame` the walk
engine reads, with the backend-free NAO code only (analytical leg kinematics, FSR geometry).

Conversions (``docs/reference/lola-protocol.md``):

- joints: LoLA's 25 -> the project's 26 (``RHipYawPitch`` = ``LHipYawPitch``, one motor);
- FSR: kilograms -> newtons (``* G``; ``lola.fsr_unit = "N"`` if a robot reports newtons),
  LoLA's per-foot order FL, FR, RL, RR is the project's ``nao.FSR_NAMES`` order;
- accelerometer: negated (every team does; upright raw z is about -9.81, the project's specific
  force reads +9.81 along the torso z axis);
- gyroscope: as is for x, y; z times ``lola.gyro_z_sign`` (unresolved between teams);
- torso orientation ``imu_rot``: roll and pitch from LoLA's ``Angles`` (its own attitude
  estimate), yaw integrated from the gyroscope (NAO has no magnetometer; the world frame is the
  robot's heading at the first frame, as the simulator starts at yaw 0). The yaw rate is the
  z-y-x Euler rate ``(sin(roll) w_y + cos(roll) w_z) / cos(pitch)``; it drifts with the gyro
  bias, which only turns the level frame (the walk's odometry re-anchors positions on the feet).

Then as the MuJoCo backend does: foot poses in the level frame from the encoders (``leg_fk``
rotated by ``imu_rot``), per-foot CoP from the FSR positions, the load-weighted combined ZMP.
"""

from __future__ import annotations

import math

import numpy as np

from zmpwalk.lola.protocol import LolaSensors, to_project_joints
from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics
from zmpwalk.nao.interface import SensorFrame

__all__ = ["FrameBuilder", "G", "FSR_XY_IN_FOOT", "rotation_rpy", "roll_pitch"]

G = 9.81  # [m/s^2]: kilograms-force to newtons
_LEG = {s: np.array([nao.JOINT_NAMES.index(n) for n in nao.LEG_JOINTS[s]]) for s in nao.SIDES}


FSR_XY_IN_FOOT = {
    s: nao.FSR_POSITIONS[s][:, :2] - nao.SOLE_OFFSET_IN_ANKLE[s][:2] for s in nao.SIDES
}
"""FSR positions (4, 2) in each foot frame (sole centre), from the NAO description (the same
geometry the simulator's sensor model uses; derived here so this backend needs no simulator)."""


def fsr_cop(forces: np.ndarray, fsr_xy: np.ndarray, min_load: float) -> tuple[np.ndarray, float]:
    """CoP (2,) of FSR ``forces`` (4,) at ``fsr_xy`` and their load; (0, 0) below ``min_load``."""
    load = float(np.sum(forces))
    if load <= max(min_load, 0.0):
        return np.zeros(2), load
    return (forces @ fsr_xy) / load, load


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` (3, 3)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def roll_pitch(rot: np.ndarray) -> tuple[float, float]:
    """Roll and pitch [rad] of a rotation matrix (z-y-x Euler angles)."""
    return (
        math.atan2(rot[2, 1], rot[2, 2]),
        math.asin(max(-1.0, min(1.0, -rot[2, 0]))),
    )


class FrameBuilder:
    """Turns successive :class:`LolaSensors` into :class:`SensorFrame` (keeps the yaw)."""

    def __init__(self, dt: float, fsr_unit: str = "kg", gyro_z_sign: float = 1.0,
                 min_foot_load: float = 1.0):  # fmt: skip
        if fsr_unit not in ("kg", "N"):
            raise ValueError(f"fsr_unit must be 'kg' or 'N', got {fsr_unit!r}")
        self.dt = float(dt)
        self.fsr_scale = G if fsr_unit == "kg" else 1.0
        self._gyro_sign = np.array([1.0, 1.0, float(gyro_z_sign)])
        self._min_load = float(min_foot_load)
        self.yaw = 0.0
        self._started = False

    def integrate(self, raw: LolaSensors) -> float:
        """Feed EVERY frame (also those the controller skips): the yaw [rad] at this frame,
        integrated over one period from the previous one (0 at the first)."""
        gyro = raw.gyroscope * self._gyro_sign
        roll, pitch = float(raw.angles[0]), float(raw.angles[1])
        if self._started:
            cp = max(math.cos(pitch), 1e-3)
            self.yaw += self.dt * (math.sin(roll) * gyro[1] + math.cos(roll) * gyro[2]) / cp
        self._started = True
        return self.yaw

    def build(self, raw: LolaSensors, t: float, yaw: float) -> SensorFrame:
        """The :class:`SensorFrame` of ``raw`` at time ``t`` with the torso yaw ``yaw``."""
        gyro = raw.gyroscope * self._gyro_sign
        roll, pitch = float(raw.angles[0]), float(raw.angles[1])
        rot = rotation_rpy(roll, pitch, yaw)
        q = to_project_joints(raw.position)
        fsr = np.asarray(raw.fsr, dtype=float) * self.fsr_scale
        fsr_side = {"left": fsr[:4], "right": fsr[4:]}
        pos, frot, cop, load = {}, {}, {}, {}
        for side in nao.SIDES:
            foot = kinematics.leg_fk(side, q[_LEG[side]])
            pos[side] = rot @ foot[:3, 3]
            frot[side] = rot @ foot[:3, :3]
            cop[side], load[side] = fsr_cop(fsr_side[side], FSR_XY_IN_FOOT[side], self._min_load)
        loaded = [s for s in nao.SIDES if load[s] > self._min_load]
        if loaded:
            total = sum(load[s] for s in loaded)
            zmp = sum(
                load[s] * (pos[s] + frot[s][:, :2] @ cop[s]) for s in loaded
            ) / total
        else:  # nothing on the ground: the torso's projection at the feet's height
            zmp = np.array([0.0, 0.0, 0.5 * (pos["left"][2] + pos["right"][2])])
        return SensorFrame(
            t=t,
            q=q,
            fsr_left=fsr_side["left"],
            fsr_right=fsr_side["right"],
            load_left=float(load["left"]),
            load_right=float(load["right"]),
            cop_left=cop["left"],
            cop_right=cop["right"],
            zmp=np.asarray(zmp, dtype=float),
            foot_pos_left=pos["left"],
            foot_pos_right=pos["right"],
            foot_rot_left=frot["left"],
            foot_rot_right=frot["right"],
            imu_acc=-np.asarray(raw.accelerometer, dtype=float),
            imu_gyro=gyro,
            imu_rot=rot,
        )
