"""Joint targets the servos can follow: the commanded rate kept within the NAO's speed limits.

A NAO servo (and the simulated one, :mod:`zmpwalk.sim.mujoco.robot`) moves its target at most
``velocity_limit * dt`` per control period; a request beyond that is cut joint by joint, which
bends the leg's motion off its path (a knee cut while the hip is not lowers the swing foot).
:class:`JointRateLimiter` limits the engine's own commands first, so that what it commands is what
the servos execute and its next command starts from there:

- ``"joint"``: each joint on its own (what the servos would do; for comparison);
- ``"leg"``: each leg's five or six joints scaled by one factor, the largest that keeps every
  joint of that leg within its limit: the leg moves along the direction of its IK step (the foot
  stays on its path, late) instead of being bent off it. The shared hip yaw-pitch (one motor)
  is cut to the tighter of the two legs. Arms and head are cut joint by joint;
- ``"sagittal"``: the pitch chain of each leg (hip pitch, knee, ankle pitch) scaled by one
  factor (the foot stays on its path in the sagittal plane), the roll and yaw joints cut on
  their own (the lateral placement is not delayed by a binding knee);
- ``"weighted"``: the swing leg's step is the bounded least-squares fit of its foot motion:
  ``min || W (J dq - e) ||`` subject to each ``|dq_j| <= velocity_limit_j dt`` (and the joint
  range), with ``e`` the foot pose change (position, rotation vector, torso frame) the IK asks for
  and ``J`` the leg's Jacobian there (numerical, five joints, the shared hip yaw-pitch as the
  support leg sets it); ``W = diag(weights)`` says which part of the foot's motion gives way
  first when a joint cannot follow (by default the height). Where no joint exceeds its limit the
  IK's angles pass unchanged; the support leg and the double support are cut joint by joint.

``margin`` (0-1] scales the limits (headroom for the servos' own dynamics).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear
from scipy.spatial.transform import Rotation

from zmpwalk.nao import description as nao
from zmpwalk.nao.leg_kinematics import leg_fk

__all__ = ["JointRateLimiter", "RATE_LIMIT_MODES"]

RATE_LIMIT_MODES = ("off", "joint", "leg", "sagittal", "weighted")

_HYP = (nao.JOINT_INDEX["LHipYawPitch"], nao.JOINT_INDEX["RHipYawPitch"])


class JointRateLimiter:
    """Rate limit of commanded joint targets (26,) at ``dt`` per command.

    Args:
        mode: one of :data:`RATE_LIMIT_MODES` (``"off"``: targets pass unchanged).
        dt: the control period [s].
        margin: fraction of the joints' ``velocity_limit`` allowed (0 < margin <= 1).
        start: the targets in force before the first command (26,).
    """

    def __init__(
        self, mode: str, dt: float, margin: float, start: np.ndarray,
        weights=(1.0, 1.0, 0.3, 0.04, 0.04, 0.04),
    ):  # fmt: skip
        if mode not in RATE_LIMIT_MODES:
            raise ValueError(f"mode must be one of {', '.join(RATE_LIMIT_MODES)}, got {mode!r}")
        if not (0.0 < margin <= 1.0):
            raise ValueError(f"margin must lie in (0, 1], got {margin!r}")
        if not dt > 0:
            raise ValueError(f"dt must be > 0 s, got {dt!r}")
        self.mode = mode
        self.weights = np.array(weights, dtype=float)
        if self.weights.shape != (6,) or not np.all(self.weights >= 0):
            raise ValueError(f"weights must be 6 numbers >= 0 (x, y, z, roll, pitch, yaw), got "
                             f"{weights!r}")  # fmt: skip
        self.step = margin * dt * np.array([nao.VELOCITY_LIMITS[n] for n in nao.JOINT_NAMES])
        self._lo = np.array([nao.JOINT_LIMITS[n][0] for n in nao.JOINT_NAMES])
        self._hi = np.array([nao.JOINT_LIMITS[n][1] for n in nao.JOINT_NAMES])
        self.last = np.clip(np.array(start, dtype=float), self._lo, self._hi)
        self.last[_HYP[1]] = self.last[_HYP[0]]
        self.active = 0  # ticks on which the limit changed the request
        self.scale = {side: 1.0 for side in nao.SIDES}  # last leg scale factors ("leg")

    def _swing_step(self, side: str, want: np.ndarray, hyp_step: float) -> np.ndarray:
        """The weighted least-squares step (6,) of the swing leg ``side`` (``"weighted"``)."""
        idx = nao.LEG_INDEX[side]
        base = self.last[idx].copy()
        base[0] += hyp_step
        goal, here = leg_fk(side, want[idx]), leg_fk(side, base)
        err = np.concatenate([
            goal[:3, 3] - here[:3, 3],
            Rotation.from_matrix(goal[:3, :3] @ here[:3, :3].T).as_rotvec(),
        ])  # fmt: skip
        jac = np.empty((6, 5))
        eps = 1e-5
        for j in range(5):
            q = base.copy()
            q[j + 1] += eps
            t = leg_fk(side, q)
            rot = Rotation.from_matrix(t[:3, :3] @ here[:3, :3].T).as_rotvec()
            jac[:, j] = np.concatenate([t[:3, 3] - here[:3, 3], rot]) / eps
        step = self.step[idx[1:]]
        lo = np.maximum(-step, self._lo[idx[1:]] - base[1:])
        hi = np.minimum(step, self._hi[idx[1:]] - base[1:])
        w = self.weights
        fit = lsq_linear(w[:, None] * jac, w * err, bounds=(lo, np.maximum(hi, lo)))
        out = np.empty(6)
        out[0] = hyp_step
        out[1:] = np.clip(fit.x, lo, hi)
        return out

    def limit(self, q: np.ndarray, swing: str | None = None) -> np.ndarray:
        """The targets (26,) to command for the request ``q`` (26,), within range and rate.

        ``swing``: the leg in the air (``"weighted"`` fits its step; None in double support)."""
        want = np.clip(np.array(q, dtype=float), self._lo, self._hi)
        want[_HYP[1]] = want[_HYP[0]]
        if self.mode == "off":
            self.last = want
            return want
        delta = want - self.last
        out_step = np.clip(delta, -self.step, self.step)
        if self.mode == "weighted" and swing is not None:
            idx = nao.LEG_INDEX[swing]
            if np.any(np.abs(delta[idx]) > self.step[idx]):
                out_step[idx] = self._swing_step(swing, want, float(out_step[_HYP[0]]))
            out_step[_HYP[1]] = out_step[_HYP[0]]
        elif self.mode == "sagittal":
            ratio = np.abs(delta) / self.step
            for side in nao.SIDES:
                idx = nao.LEG_INDEX[side][2:5]
                worst = float(ratio[idx].max())
                self.scale[side] = 1.0 if worst <= 1.0 else 1.0 / worst
                out_step[idx] = self.scale[side] * delta[idx]
        elif self.mode == "leg":
            ratio = np.abs(delta) / self.step
            for side in nao.SIDES:
                idx = nao.LEG_INDEX[side]
                worst = float(ratio[idx].max())
                factor = 1.0 if worst <= 1.0 else 1.0 / worst
                self.scale[side] = factor
                out_step[idx] = factor * delta[idx]
            hyp = min(self.scale.values()) * delta[_HYP[0]]
            out_step[list(_HYP)] = hyp
        if np.any(np.abs(out_step - delta) > 1e-12):
            self.active += 1
        self.last = self.last + out_step
        return self.last.copy()
