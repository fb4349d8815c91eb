"""The record of one control tick of a walk: the single definition of the walk log's columns.

:class:`TickRecord` is what :meth:`zmpwalk.engine.walk.WalkEngine.tick` returns (the engine's
part: reference, measured and estimated ZMP, CoM, jerk, bias estimate, support phase, timings)
and what the run harness completes with the ground truth after the tick's physics step
(:meth:`TickRecord.add_truth`: true ZMP, CoM, feet, torso, normal forces, support-polygon check,
the injected FSR bias). The walk log's columns (``log.csv``) are its fields, in field order;
metrics, plots and figures read the columns through :data:`COL` (``COL.zmp_true_x`` is the
column name ``"zmp_true_x"``; a misspelt name raises ``AttributeError``), so no module types a
column name of its own.

Timing: the engine's fields are of tick ``k`` (``t = k ts``), the truth fields of the instant
after its physics step (``t_truth = t + ts``), see :mod:`zmpwalk.engine.metrics`.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass

import numpy as np

from zmpwalk.nao.description import JOINT_NAMES

__all__ = [
    "TickRecord", "COL", "LOG_COLUMNS", "ENGINE_COLUMNS", "TRUTH_COLUMNS", "TEXT_COLUMNS",
    "JOINT_COLUMNS", "POSTURE_COLUMNS", "posture_fields", "period_moments", "period_weights",
]  # fmt: skip

NAN = math.nan


@dataclass(slots=True)
class TickRecord:
    """One row of the walk log (units SI: m, s, N, rad, m/s^3; timings in microseconds).

    Fields marked *truth* are filled by :meth:`add_truth` (NaN until then); the others by the
    engine. ``phase`` is the gait phase code (:class:`zmpwalk.gait.plan.Phase`), ``step`` the step
    in progress (-1: none), ``qp_status`` the constrained LMPC's solver status (text).
    """

    t: float = NAN
    phase: int = -1
    step: int = -1
    zmp_ref_x: float = NAN
    zmp_ref_y: float = NAN
    zmp_true_x: float = NAN  # truth
    zmp_true_y: float = NAN  # truth
    zmp_meas_x: float = NAN
    zmp_meas_y: float = NAN
    zmp_est_x: float = NAN
    zmp_est_y: float = NAN
    com_true_x: float = NAN  # truth
    com_true_y: float = NAN  # truth
    com_true_z: float = NAN  # truth
    com_enc_x: float = NAN
    com_enc_y: float = NAN
    com_est_x: float = NAN
    com_est_y: float = NAN
    com_cmd_x: float = NAN
    com_cmd_y: float = NAN
    jerk_x: float = NAN
    jerk_y: float = NAN
    bias_est_x: float = NAN
    bias_est_y: float = NAN
    foot_left_x: float = NAN  # truth
    foot_left_y: float = NAN  # truth
    foot_right_x: float = NAN  # truth
    foot_right_y: float = NAN  # truth
    load_left: float = NAN
    load_right: float = NAN
    torso_z: float = NAN  # truth
    torso_tilt: float = NAN  # truth
    controller_us: float = NAN
    tick_us: float = NAN
    qp_active: int = 0
    qp_status: str = ""
    ik_clipped: int = 0
    plan_left_x: float = NAN
    plan_left_y: float = NAN
    plan_right_x: float = NAN
    plan_right_y: float = NAN
    t_truth: float = NAN  # truth
    force_left_z: float = NAN  # truth
    force_right_z: float = NAN  # truth
    zmp_outside: float = NAN  # truth: 1.0 outside the true support polygon, 0.0 inside
    zmp_outside_m: float = NAN  # truth: distance outside it
    zmp_ref_feet_x: float = NAN  # truth: the reference carried with the feet's drift
    zmp_ref_feet_y: float = NAN  # truth
    bias_true_x: float = NAN  # truth: the FSR ZMP bias the sensor model injected
    bias_true_y: float = NAN  # truth
    # columns added later come after the original ones (scripts may read by position)
    odom_x: float = NAN  # the engine's legged odometry: torso pose in the walk's frame
    odom_y: float = NAN
    odom_yaw: float = NAN
    cmd_vx: float = NAN  # the command of the step in progress (applied, after clipping)
    cmd_vy: float = NAN
    cmd_wz: float = NAN
    torso_x: float = NAN  # truth: the torso's planar pose (world)
    torso_y: float = NAN  # truth
    torso_yaw: float = NAN  # truth
    com_offset_x: float = NAN  # the repetitive correction added to the commanded CoM (world)
    com_offset_y: float = NAN
    stiffness_est: float = NAN  # the balance layer's servo stiffness estimate [N m/rad] (eq. K3)
    stiffness_scale: float = 1.0  # the leg servos' stiffness command (soften_by = "servo")
    # truth over the control period that ended at t_truth (period_moments; NaN if unresolved)
    zmp_period_mean_x: float = NAN  # truth: the true ZMP's time mean over the period
    zmp_period_mean_y: float = NAN  # truth
    zmp_period_std_x: float = NAN  # truth: its standard deviation within the period
    zmp_period_std_y: float = NAN  # truth
    zmp_period_ramp_x: float = NAN  # truth: its least-squares change across the period
    zmp_period_ramp_y: float = NAN  # truth
    # the measured posture (what a replay draws the body with; every backend has it): the
    # torso's roll and pitch from the IMU and the joint encoders, one column per joint of
    # zmpwalk.nao.description.JOINT_NAMES (POSTURE_COLUMNS; posture_fields fills them)
    imu_roll: float = NAN  # torso roll from the IMU orientation (x-y-z Euler, world) [rad]
    imu_pitch: float = NAN  # torso pitch from the IMU orientation [rad]
    q_HeadYaw: float = NAN
    q_HeadPitch: float = NAN
    q_LShoulderPitch: float = NAN
    q_LShoulderRoll: float = NAN
    q_LElbowYaw: float = NAN
    q_LElbowRoll: float = NAN
    q_LWristYaw: float = NAN
    q_LHand: float = NAN
    q_RShoulderPitch: float = NAN
    q_RShoulderRoll: float = NAN
    q_RElbowYaw: float = NAN
    q_RElbowRoll: float = NAN
    q_RWristYaw: float = NAN
    q_RHand: float = NAN
    q_LHipYawPitch: float = NAN
    q_LHipRoll: float = NAN
    q_LHipPitch: float = NAN
    q_LKneePitch: float = NAN
    q_LAnklePitch: float = NAN
    q_LAnkleRoll: float = NAN
    q_RHipYawPitch: float = NAN
    q_RHipRoll: float = NAN
    q_RHipPitch: float = NAN
    q_RKneePitch: float = NAN
    q_RAnklePitch: float = NAN
    q_RAnkleRoll: float = NAN

    @staticmethod
    def posture(q, imu_rot) -> dict[str, float]:
        """The posture columns of one tick as keyword arguments
        (``TickRecord(..., **TickRecord.posture(q, rot))``): the measured joint angles ``q``
        (26,) in ``JOINT_NAMES`` order and the torso's roll and pitch from the IMU orientation
        ``imu_rot`` (3, 3), torso to world (``R = Rz(yaw) Ry(pitch) Rx(roll)``)."""
        r20, r21, r22 = float(imu_rot[2][0]), float(imu_rot[2][1]), float(imu_rot[2][2])
        out = dict(zip(JOINT_COLUMNS, np.asarray(q, dtype=float).tolist(), strict=True))
        out["imu_roll"] = math.atan2(r21, r22)
        out["imu_pitch"] = math.asin(max(-1.0, min(1.0, -r20)))
        return out

    def add_truth(self, truth, torso_tilt: float, outside: float, distance: float) -> None:
        """Fill the truth fields from a :class:`~zmpwalk.nao.interface.GroundTruth` taken after
        the tick's physics step, the torso tilt and the support check ``(outside, distance)``
        (:class:`zmpwalk.engine.metrics.SupportCheck`)."""
        self.t_truth = truth.t
        self.zmp_true_x, self.zmp_true_y = float(truth.zmp[0]), float(truth.zmp[1])
        self.com_true_x, self.com_true_y = float(truth.com[0]), float(truth.com[1])
        self.com_true_z = float(truth.com[2])
        self.foot_left_x = float(truth.foot_pos_left[0])
        self.foot_left_y = float(truth.foot_pos_left[1])
        self.foot_right_x = float(truth.foot_pos_right[0])
        self.foot_right_y = float(truth.foot_pos_right[1])
        self.torso_z, self.torso_tilt = float(truth.torso_pos[2]), torso_tilt
        self.force_left_z = float(truth.force_left[2])
        self.force_right_z = float(truth.force_right[2])
        self.zmp_outside, self.zmp_outside_m = outside, distance
        self.bias_true_x = float(truth.fsr_zmp_bias[0])
        self.bias_true_y = float(truth.fsr_zmp_bias[1])
        self.torso_x, self.torso_y = float(truth.torso_pos[0]), float(truth.torso_pos[1])
        self.torso_yaw = math.atan2(truth.torso_rot[1, 0], truth.torso_rot[0, 0])
        if truth.zmp_period is not None:
            mean, std, ramp = period_moments(truth.zmp_period)
            self.zmp_period_mean_x, self.zmp_period_mean_y = float(mean[0]), float(mean[1])
            self.zmp_period_std_x, self.zmp_period_std_y = float(std[0]), float(std[1])
            self.zmp_period_ramp_x, self.zmp_period_ramp_y = float(ramp[0]), float(ramp[1])
        self._carry_reference_with_feet()

    def _carry_reference_with_feet(self) -> None:
        """``zmp_ref_feet = zmp_ref + mean(true - planned foot)`` over the feet in contact (both
        in double support, the support foot otherwise).

        The plan is open-loop in the world: feet slip a few centimetres over a long walk, and the
        reference carried along with them is what the robot can track (legged odometry).
        """
        feet = {
            "left": (self.foot_left_x - self.plan_left_x, self.foot_left_y - self.plan_left_y),
            "right": (self.foot_right_x - self.plan_right_x, self.foot_right_y - self.plan_right_y),
        }
        sides = {0: ("left", "right"), 1: ("left",), 2: ("right",)}[int(self.phase)]
        self.zmp_ref_feet_x = self.zmp_ref_x + np.mean([feet[s][0] for s in sides])
        self.zmp_ref_feet_y = self.zmp_ref_y + np.mean([feet[s][1] for s in sides])

    def values(self) -> tuple:
        """The field values in column order (:data:`LOG_COLUMNS`)."""
        return dataclasses.astuple(self)


def period_weights(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Trapezoid weights ``w`` (n + 1,) (sum 1) over ``n + 1`` equally spaced samples of one
    period, both ends included, and the samples' place in the period ``s`` (n + 1,), from -1/2
    at its start to +1/2 at its end."""
    if n < 1:
        raise ValueError(f"a period needs n >= 1 intervals, got {n!r}")
    w = np.full(n + 1, 1.0 / n)
    w[[0, -1]] *= 0.5
    return w, np.linspace(-0.5, 0.5, n + 1)


def period_moments(samples) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time mean, standard deviation and least-squares ramp of a signal sampled ``n + 1``
    times across one period (rows: samples, both ends; columns: axes), trapezoid-integrated.

    The ramp is the slope of the weighted least-squares line through the samples times the
    period, ``sum w (z - mean) s / sum w s^2``: the line's change from the period's start to
    its end. NaN columns when a sample is NaN. With them and a reference linear across the
    period, :func:`zmpwalk.engine.metrics.period_squared_error` integrates the squared error.
    """
    z = np.asarray(samples, dtype=float)
    if z.ndim != 2 or len(z) < 2:
        raise ValueError(f"samples must be (n + 1, axes) with n >= 1, got shape {z.shape}")
    w, s = period_weights(len(z) - 1)
    mean = w @ z
    dev = z - mean
    std = np.sqrt(np.maximum(w @ dev**2, 0.0))
    ramp = (w * s) @ dev / (w @ s**2)
    return mean, std, ramp


LOG_COLUMNS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(TickRecord))
_TRUTH_ONLY = (
    "zmp_true_", "com_true_", "foot_left_", "foot_right_", "torso_", "t_truth", "force_",
    "zmp_outside", "zmp_ref_feet_", "bias_true_", "zmp_period_",
)  # fmt: skip
TRUTH_COLUMNS: tuple[str, ...] = tuple(c for c in LOG_COLUMNS if c.startswith(_TRUTH_ONLY))
ENGINE_COLUMNS: tuple[str, ...] = tuple(c for c in LOG_COLUMNS if c not in TRUTH_COLUMNS)
JOINT_COLUMNS: tuple[str, ...] = tuple(sys.intern(f"q_{name}") for name in JOINT_NAMES)
POSTURE_COLUMNS: tuple[str, ...] = ("imu_roll", "imu_pitch", *JOINT_COLUMNS)
# interned: keyword arguments with the parameters' own string objects are matched at once
if not set(JOINT_COLUMNS) <= set(LOG_COLUMNS):  # the fields above follow the robot description
    raise RuntimeError("TickRecord's q_* fields must be the joints of zmpwalk.nao.description")


posture_fields = TickRecord.posture

TEXT_COLUMNS: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(TickRecord) if f.type in ("str", str)
)


class _Columns:
    """Column names as attributes (``COL.zmp_true_x == "zmp_true_x"``), checked against
    :class:`TickRecord`'s fields; ``COL.axis("zmp_true", "x")`` for per-axis columns."""

    __slots__ = ()

    def __getattr__(self, name: str) -> str:
        if name in LOG_COLUMNS:
            return name
        raise AttributeError(f"the walk log has no column {name!r}")

    def axis(self, stem: str, axis: str) -> str:
        return getattr(self, f"{stem}_{axis}")


COL = _Columns()
