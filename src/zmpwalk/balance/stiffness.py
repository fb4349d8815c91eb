"""Online estimate of the leg servos' stiffness from what the robot measures (eqs. K1-K3).

The balance layer's load feedforward (eq. B5, ``q_des - J^T f / kp``) needs the servos'
position gain ``kp``: a robot twice as stiff as assumed gets twice the pre-deflection it needs,
and the over-compensation shows as a lateral ZMP error of 25-30 mm (docs/design/balance.md,
"Stiff and soft servos", equations K1-K4). The gain is read from the walk itself. A position
servo holding a
load torque ``tau`` (the moment of the ground force about the joint, eq. B4) settles where

    q_meas(k) - q_cmd(k - 1) = c tau(k) - c_v q_dot(k),     c = 1 / kp, c_v = kv / kp   (K1)

(the servo torque ``kp (q_cmd - q) - kv q_dot`` balancing the load; the command of tick
``k - 1`` is what the servo held until the encoders of tick ``k`` were read; the velocity
term also absorbs a command delay, ``q_dot`` times the delay). ``tau`` comes from the FSRs:
the loaded foot's measured load ``F`` (vertical in the world, into the torso frame by the IMU)
at its measured CoP, placed by the encoder kinematics (eq. B4, :func:`load_torques`) on the
knee and ankle pitch of the support leg in single support (the hip's torques carry the
neglected leg and swing-leg weights, the roll joints the double support's internal forces).
The FSRs show the load of ``fsr_delay`` ticks earlier: the encoder samples are paired with
the FSR reading that shows their tick.

Per sample ``x = (tau, -q_dot)``, the normal equations with a forgetting factor
``lambda = exp(-ts / forget_s)`` and a prior of weight ``w0`` on the nominal compliance

    A <- lambda A + x x^T,   b <- lambda b + x d;   (A + diag(w0, r)) theta = b + (w0 c0, 0)  (K2)

give ``theta = (c, c_v)`` and the estimate ``kp_hat = 1 / c`` (K3), kept within
``[stiffness] bounds`` times the nominal ``balance.joint_stiffness``. :func:`fit_compliance`
is the batch least squares of (K1) (the same solution without prior or forgetting).

A robot estimated stiffer than the nominal one is softened to it (K4), one of two ways
(``stiffness.soften_by``; ``auto``: the first where the stiffness command is a gain, the
simulator's). ``servo`` commands the leg servos a stiffness ``s = kp_nominal / kp_hat < 1``
(at least ``servo_floor``; :meth:`Robot.set_stiffness`, taken as scaling the gain to
``s kp``), so the servo is the nominal one at every instant of the tick; each sample of (K1)
then shows ``c / s`` and is divided by the ``s`` in force, which keeps ``kp_hat`` the servo's
own gain (the estimate does not chase its own softening). ``targets`` feeds the encoders'
deflection back into the targets, ``q_target + g (q_meas - q_target)``, once per tick: the
servo acts with its full gain on the motion within the tick.
"""

from __future__ import annotations

import collections
import math

import numpy as np

from zmpwalk.balance import design
from zmpwalk.balance.config import StiffnessConfig
from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics

__all__ = ["ESTIMATION_JOINTS", "load_torques", "fit_compliance", "StiffnessEstimator"]

ESTIMATION_JOINTS = (3, 4)  # knee and ankle pitch (``LEG_JOINTS`` order)


def load_torques(
    side: str, q_leg: np.ndarray, cop: np.ndarray, load: float, imu_rot: np.ndarray
) -> np.ndarray:
    """Joint torques (6,) [N m] of the ground force on a loaded leg (eq. B4 with measured data).

    ``q_leg`` (6,): the leg's encoders; ``cop`` (2,): the foot's CoP in its sole frame [m];
    ``load`` [N]: its FSR load, taken vertical in the world (``imu_rot``: torso to world).
    """
    sole = kinematics.leg_fk(side, q_leg)
    point = sole[:3, :3] @ np.array([float(cop[0]), float(cop[1]), 0.0]) + sole[:3, 3]
    force = np.asarray(imu_rot, dtype=float).T @ np.array([0.0, 0.0, float(load)])
    return design.leg_torques(side, q_leg, point, force)


def fit_compliance(tau: np.ndarray, deflection: np.ndarray, rate: np.ndarray):
    """Batch least squares of (K1): ``(c, c_v)`` from samples of ``tau``, ``q_meas - q_cmd``
    and ``q_dot`` (all (n,)); ``1 / c`` is the stiffness, ``c_v / c`` the damping."""
    x = np.column_stack((np.asarray(tau, float), -np.asarray(rate, float)))
    theta, *_ = np.linalg.lstsq(x, np.asarray(deflection, float), rcond=None)
    return float(theta[0]), float(theta[1])


class StiffnessEstimator:
    """The recursive estimate (K2-K3) of the leg servos' stiffness, fed every tick.

    Args:
        cfg: the ``[stiffness]`` section.
        nominal: the stiffness assumed before any data [N m/rad] (``balance.joint_stiffness``).
        ts: the control period [s].
        fsr_delay: ticks by which the FSR readings lag the encoders
            (``estimation.fsr_delay_samples``).
        weight: the robot's weight [N] (samples with less total load are not used).
        servo: whether to soften through the servos' stiffness command (the engine's choice
            from ``soften_by`` and the robot): the softening is then :attr:`servo_scale`, else
            K4's targets.
    """

    def __init__(
        self, cfg: StiffnessConfig, nominal: float, ts: float, fsr_delay: int, weight: float,
        servo: bool = False,
    ):  # fmt: skip
        if not (nominal > 0 and math.isfinite(nominal)):
            raise ValueError(f"nominal stiffness must be > 0 N m/rad, got {nominal!r}")
        if fsr_delay < 0:
            raise ValueError(f"fsr_delay must be >= 0 ticks, got {fsr_delay!r}")
        self.cfg = cfg
        self.by_servo = bool(servo) and cfg.soften and cfg.soften_by != "targets"
        self.nominal = float(nominal)
        self.ts = ts
        self.weight = float(weight)
        self._lambda = math.exp(-ts / cfg.forget_s)
        self._encoders = collections.deque(maxlen=fsr_delay + 1)  # (q, imu_rot, d, q_dot, s)
        self._previous_q: np.ndarray | None = None
        self._a = [0.0, 0.0, 0.0]  # the normal equations of (K2): A (a00, a01, a11), b (b0, b1)
        self._b = [0.0, 0.0]
        self.samples = 0
        self.stiffness = self.nominal

    def update(self, q, imu_rot, q_cmd_previous, loads, cops, scale: float = 1.0) -> float:
        """One tick: the encoders ``q`` (26,) and IMU orientation (3, 3) read now, the joint
        targets (26,) commanded the tick before (None at the first tick), the FSR ``loads``
        (left, right) [N] and ``cops`` (left, right) (2,) each in its sole frame as read now
        (they show the tick ``fsr_delay`` ago), the leg stiffness ``scale`` in force since the
        tick before (:attr:`servo_scale` as sent). Returns the stiffness estimate [N m/rad]."""
        q = np.asarray(q, dtype=float)
        if q_cmd_previous is None or self._previous_q is None:
            self._previous_q = q.copy()
            self._encoders.clear()
            return self.stiffness
        rate = (q - self._previous_q) / self.ts
        self._previous_q = q.copy()
        deflection = q - np.asarray(q_cmd_previous, dtype=float)
        self._encoders.append((q, np.asarray(imu_rot, dtype=float), deflection, rate, scale))
        if len(self._encoders) < self._encoders.maxlen:
            return self.stiffness
        q_then, rot_then, d_then, rate_then, s_then = self._encoders[0]
        total = float(loads[0] + loads[1])
        if total < self.cfg.min_load * self.weight:
            return self.stiffness
        added = self.samples
        for i, side in enumerate(nao.SIDES):
            if loads[i] >= self.cfg.single_support_share * total:
                idx = nao.LEG_INDEX[side]
                tau = load_torques(side, q_then[idx], cops[i], loads[i], rot_then)
                for j in ESTIMATION_JOINTS:
                    self._add(tau[j], d_then[idx[j]], rate_then[idx[j]], s_then)
        return self._solve() if self.samples > added else self.stiffness

    def _add(self, tau: float, deflection: float, rate: float, scale: float) -> None:
        x0, x1 = float(tau) / scale, -float(rate) / scale  # the servo held s kp: c / s, c_v / s
        lam, a, b, d = self._lambda, self._a, self._b, float(deflection)
        a[0], a[1], a[2] = lam * a[0] + x0 * x0, lam * a[1] + x0 * x1, lam * a[2] + x1 * x1
        b[0], b[1] = lam * b[0] + x0 * d, lam * b[1] + x1 * d
        self.samples += 1

    def _solve(self) -> float:
        """(K2) for ``c`` (the 2x2 system by Cramer's rule) and the bounded estimate (K3)."""
        w0 = self.cfg.prior_weight
        a00, a01, a11 = self._a[0] + w0, self._a[1], self._a[2] + self.cfg.rate_ridge
        b0, b1 = self._b[0] + w0 / self.nominal, self._b[1]
        c = (b0 * a11 - a01 * b1) / (a00 * a11 - a01 * a01)  # A is positive definite
        lo, hi = (self.nominal * r for r in self.cfg.bounds)
        self.stiffness = hi if c <= 1.0 / hi else min(max(1.0 / c, lo), hi)
        return self.stiffness

    @property
    def effective(self) -> float:
        """The stiffness the robot shows with the softening applied [N m/rad]: the estimate,
        at most the softened one (``soften``; through the servos at least ``servo_floor``
        times the estimate)."""
        if self.by_servo:
            return self.stiffness * self.servo_scale
        if self.cfg.soften:
            return min(self.stiffness, self._softened)
        return self.stiffness

    @property
    def servo_scale(self) -> float:
        """The leg servos' stiffness 0-1 to command (``soften_by = "servo"`` on a robot with a
        stiffness command): ``kp_softened / kp_hat``, at least ``servo_floor``, on a robot
        stiffer than that; else 1."""
        if self.by_servo and self.stiffness > self._softened:
            return max(self._softened / self.stiffness, self.cfg.servo_floor)
        return 1.0

    @property
    def _softened(self) -> float:
        return self.nominal * (1.0 + self.cfg.soften_margin)

    def soften(self, q_target: np.ndarray, q_meas: np.ndarray, joints) -> np.ndarray:
        """Joint targets (26,) that make a stiffer servo behave like the nominal one (K4; a new
        array, or ``q_target`` itself when nothing is softened):
        ``q_target + g (q_meas - q_target)`` on ``joints`` with ``g = 1 - kp_nominal / kp_hat``
        (0 when the robot is not stiffer than the nominal). A servo ``kp (u - q)`` then holds a
        load ``tau`` at ``q - q_target = tau / kp_nominal``, as the layer was designed for."""
        if not self.cfg.soften or self.by_servo or self.stiffness <= self._softened:
            return q_target
        out = np.array(q_target, dtype=float)
        g = 1.0 - self._softened / self.stiffness
        q_meas = np.asarray(q_meas, dtype=float)
        out[joints] += g * (q_meas[joints] - out[joints])
        return out
