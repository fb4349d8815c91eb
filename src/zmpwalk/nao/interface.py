"""The robot interface a controller talks to: read sensors, write joint targets, step.

A controller sees only :class:`Robot` and :class:`SensorFrame`, so a real-robot backend can
replace the MuJoCo one (:class:`zmpwalk.sim.mujoco.robot.MujocoNao`) without touching it.
Ground truths (:class:`GroundTruth`) exist in simulation only, for metrics; they are kept out of
the sensor frame.

Frames (x forward, y left, z up; rotations as 3x3 matrices mapping local to parent/world):

- **foot frame** (per foot): the ankle-roll link frame moved to the sole centre
  (``nao.SOLE_OFFSET_IN_ANKLE``), on the sole plane. ``cop_left``/``cop_right`` are in it.
- **level frame**: origin at the torso origin, axes parallel to the world's (the torso
  orientation removed using the IMU orientation). The measured foot positions and the combined
  FSR ZMP are given in it, computed from the ENCODERS (forward kinematics) and the IMU
  orientation; the walk engine adds its own odometry (e.g. the support foot's world position)
  to get world coordinates. On the simulator the level frame's axes are exactly the world's.
- **world**: MuJoCo's world, the ground plane at z = 0. Ground truths are in it.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from zmpwalk.nao import description as nao

__all__ = [
    "Robot", "SensorFrame", "GroundTruth", "JointTargets", "SimulationUnstable", "stiffness_array",
]  # fmt: skip

JointTargets = Mapping[str, float] | np.ndarray


def stiffness_array(stiffness, current: np.ndarray) -> np.ndarray:
    """A stiffness command as (26,) ``nao.JOINT_NAMES`` order: a number (every joint), a mapping
    name -> value (others keep ``current``) or a (26,) array; each value within 0..1;
    ``RHipYawPitch`` follows ``LHipYawPitch`` (one motor)."""
    n = len(nao.JOINT_NAMES)
    if isinstance(stiffness, Mapping):
        out = np.array(current, dtype=float)
        for name, value in stiffness.items():
            if name not in nao.JOINT_INDEX:
                raise ValueError(
                    f"unknown joint {name!r} (allowed: {', '.join(nao.JOINT_NAMES)})"
                )
            out[nao.JOINT_INDEX[name]] = float(value)
    else:
        arr = np.asarray(stiffness, dtype=float)
        if arr.shape not in ((), (n,)):
            raise ValueError(f"stiffness must be a number, a mapping or have shape ({n},), "
                             f"got shape {arr.shape}")  # fmt: skip
        out = np.broadcast_to(arr, (n,)).copy()
    if not np.all(np.isfinite(out)) or out.min() < 0.0 or out.max() > 1.0:
        raise ValueError(f"stiffness must be within 0..1 (finite), got {out.tolist()}")
    out[nao.JOINT_INDEX["RHipYawPitch"]] = out[nao.JOINT_INDEX["LHipYawPitch"]]
    return out


@dataclass(frozen=True, slots=True)
class SensorFrame:
    """What the robot's sensors report at one control tick (after the sensor model).

    Attributes:
        t: time [s].
        q: (26,) joint encoders [rad], ``nao.JOINT_NAMES`` order.
        fsr_left, fsr_right: (4,) FSR forces [N], ``nao.FSR_NAMES`` order (FL, FR, RL, RR).
        load_left, load_right: sum of each foot's FSR forces [N].
        cop_left, cop_right: (2,) CoP [m] implied by each foot's FSRs, in its foot frame
            ((0, 0) when the foot's load is below ``SensorConfig.min_foot_load``).
        zmp: (3,) combined CoP of both feet [m] in the level frame (load-weighted foot CoPs placed
            with the measured foot poses); the torso's ground projection if both feet are
            unloaded (``load_left + load_right == 0``).
        foot_pos_left, foot_pos_right: (3,) measured foot-frame origins in the level frame [m].
        foot_rot_left, foot_rot_right: (3, 3) measured foot orientations (foot to level).
        imu_acc: (3,) accelerometer, specific force in the IMU (torso) frame [m/s^2]
            (reads +9.81 along the torso z axis at rest).
        imu_gyro: (3,) angular velocity in the IMU frame [rad/s].
        imu_rot: (3, 3) torso orientation, torso to world.
    """

    t: float
    q: np.ndarray
    fsr_left: np.ndarray
    fsr_right: np.ndarray
    load_left: float
    load_right: float
    cop_left: np.ndarray
    cop_right: np.ndarray
    zmp: np.ndarray
    foot_pos_left: np.ndarray
    foot_pos_right: np.ndarray
    foot_rot_left: np.ndarray
    foot_rot_right: np.ndarray
    imu_acc: np.ndarray
    imu_gyro: np.ndarray
    imu_rot: np.ndarray

    def joint(self, name: str) -> float:
        """Encoder reading of one joint by name."""
        try:
            return float(self.q[nao.JOINT_INDEX[name]])
        except KeyError:
            allowed = ", ".join(nao.JOINT_NAMES)
            raise ValueError(f"unknown joint {name!r} (allowed: {allowed})") from None




@dataclass(frozen=True, slots=True)
class GroundTruth:
    """Simulation-only truths at one control tick, in the world frame.

    Attributes:
        t: time [s].
        q: (26,) true joint angles [rad].
        com, com_vel: (3,) whole-body CoM position [m] and velocity [m/s].
        zmp: (3,) CoP of all foot-ground contact forces on the plane z = 0 (the ZMP on flat
            ground) [m]; NaN when no foot touches the ground (``in_contact`` False).
        in_contact: some foot carries a positive normal force.
        cop_left, cop_right: (2,) each foot's contact CoP in its foot frame [m] (NaN if unloaded).
        force_left, force_right: (3,) resultant ground force on each foot [N].
        torso_pos: (3,) torso origin [m]; torso_rot: (3, 3) torso to world.
        foot_pos_left, foot_pos_right: (3,) foot-frame origins [m] (sole centres).
        foot_rot_left, foot_rot_right: (3, 3) foot to world.
        fsr_zmp_bias: (2,) the ZMP bias [m] the sensor model put on this tick's combined FSR ZMP
            (world x, y; the load-weighted foot biases, rotated with the feet, as far as the
            FSRs can express them), before the FSR delay: the measured ZMP carries it ``d`` ticks
            later. Zeros for ideal sensors. What the observer's bias state should converge to
            where the cart-table model is exact (eq. 39).
        zmp_period: (n + 1, 2) the true ZMP (x, y) [m] at each physics step of the control
            period that ended at ``t`` (``n`` physics steps per period): row 0 at its start,
            already under this period's joint targets, row ``n`` = ``zmp[:2]``; NaN rows
            without contact. ``None`` when the backend does not resolve the period (or before
            the first period). ``zmp`` alone is one sample per period at a fixed phase: within
            a period the ZMP ramps and rings after each target step (``docs/design/walking.md``).
    """

    t: float
    q: np.ndarray
    com: np.ndarray
    com_vel: np.ndarray
    zmp: np.ndarray
    in_contact: bool
    cop_left: np.ndarray
    cop_right: np.ndarray
    force_left: np.ndarray
    force_right: np.ndarray
    torso_pos: np.ndarray
    torso_rot: np.ndarray
    foot_pos_left: np.ndarray
    foot_pos_right: np.ndarray
    foot_rot_left: np.ndarray
    foot_rot_right: np.ndarray
    fsr_zmp_bias: np.ndarray
    zmp_period: np.ndarray | None = None


class SimulationUnstable(RuntimeError):
    """The physics simulation diverged; its results from this tick on are meaningless.

    What a simulated robot's :meth:`Robot.step` raises (the check:
    :class:`zmpwalk.sim.health.PhysicsHealth`); a run records it as ``sim_unstable``.
    ``time`` is the simulated time of the check [s], ``reason`` what was seen.
    """

    def __init__(self, time: float, reason: str):
        self.time = float(time)
        self.reason = reason
        super().__init__(f"simulation unstable at t = {time:.3f} s: {reason}")


class Robot(abc.ABC):
    """A NAO that runs at a fixed control period.

    Each control tick: ``read()`` the sensors, ``command()`` joint targets, ``step()``.
    """

    joint_names: tuple[str, ...] = nao.JOINT_NAMES
    has_truth: bool = False
    """Whether :meth:`truth` exists (the simulator: yes; a real robot: no)."""
    stop_reason: str | None = None
    """Set by a backend that stopped the run by itself (e.g. a real robot's stop button)."""
    has_stiffness: bool = False
    """Whether :meth:`set_stiffness` exists (the simulator, LoLA)."""
    stiffness_is_gain: bool = False
    """Whether the stiffness command scales the servos' position gain (the simulator; NAO's
    motor boards are not documented to do that)."""

    @property
    @abc.abstractmethod
    def control_dt(self) -> float:
        """Control period [s] (0.01)."""

    @property
    @abc.abstractmethod
    def time(self) -> float:
        """Time since the start [s]."""

    @property
    @abc.abstractmethod
    def fallen(self) -> bool:
        """True once the robot has fallen (latched)."""

    @property
    @abc.abstractmethod
    def fall_time(self) -> float | None:
        """Time of the fall [s], or None."""

    @property
    @abc.abstractmethod
    def targets(self) -> np.ndarray:
        """The joint targets in force (26,), ``joint_names`` order."""

    @abc.abstractmethod
    def read(self) -> SensorFrame:
        """The sensors at the current tick."""

    @abc.abstractmethod
    def command(self, targets: JointTargets) -> None:
        """Set joint position targets: a mapping name -> angle (others keep their target) or a
        (26,) array in ``joint_names`` order."""

    @abc.abstractmethod
    def step(self) -> None:
        """Advance one control period."""

    def video_writer(self, path):
        """A writer of this robot's video to ``path`` (``capture(robot)`` each tick, ``close()``);
        only a simulator films itself."""
        raise NotImplementedError(f"{type(self).__name__} has no camera (a video needs the "
                                  "simulator)")  # fmt: skip

    def truth(self) -> GroundTruth:
        """Simulation-only ground truth of the current tick (only if :attr:`has_truth`)."""
        raise NotImplementedError(f"{type(self).__name__} has no ground truth (has_truth False)")

    @property
    def stiffness(self) -> np.ndarray:
        """The stiffness 0-1 commanded per joint (26,), ``joint_names`` order (1: full gain)."""
        return np.ones(len(self.joint_names))

    def set_stiffness(self, stiffness) -> None:
        """The servos' stiffness from the next :meth:`step`: a number, a mapping name -> value
        or a (26,) array, each within 0..1 (:func:`stiffness_array`). Only where
        :attr:`has_stiffness`."""
        raise NotImplementedError(f"{type(self).__name__} has no stiffness command")

    def command_legs(self, left: np.ndarray, right: np.ndarray) -> None:
        """Command the 6 angles of each leg (``nao.LEG_JOINTS`` order: HipYawPitch, HipRoll,
        HipPitch, KneePitch, AnklePitch, AnkleRoll); the other joints keep their targets.
        NAO has one hip yaw-pitch motor: ``RHipYawPitch`` follows ``left[0]``."""
        q = self.targets.copy()
        q[nao.LEG_INDEX["left"]] = left
        q[nao.LEG_INDEX["right"]] = right
        self.command(q)
