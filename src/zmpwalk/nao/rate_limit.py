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
  their own (the lateral placement is not delayed by a binding knee).

``margin`` (0-1] scales the limits (headroom for the servos' own dynamics).
"""

from __future__ import annotations

import numpy as np

from zmpwalk.nao import description as nao

__all__ = ["JointRateLimiter", "RATE_LIMIT_MODES"]

RATE_LIMIT_MODES = ("off", "joint", "leg", "sagittal")

_HYP = (nao.JOINT_INDEX["LHipYawPitch"], nao.JOINT_INDEX["RHipYawPitch"])


class JointRateLimiter:
    """Rate limit of commanded joint targets (26,) at ``dt`` per command.

    Args:
        mode: one of :data:`RATE_LIMIT_MODES` (``"off"``: targets pass unchanged).
        dt: the control period [s].
        margin: fraction of the joints' ``velocity_limit`` allowed (0 < margin <= 1).
        start: the targets in force before the first command (26,).
    """

    def __init__(self, mode: str, dt: float, margin: float, start: np.ndarray):
        if mode not in RATE_LIMIT_MODES:
            raise ValueError(f"mode must be one of {', '.join(RATE_LIMIT_MODES)}, got {mode!r}")
        if not (0.0 < margin <= 1.0):
            raise ValueError(f"margin must lie in (0, 1], got {margin!r}")
        if not dt > 0:
            raise ValueError(f"dt must be > 0 s, got {dt!r}")
        self.mode = mode
        self.step = margin * dt * np.array([nao.VELOCITY_LIMITS[n] for n in nao.JOINT_NAMES])
        self._lo = np.array([nao.JOINT_LIMITS[n][0] for n in nao.JOINT_NAMES])
        self._hi = np.array([nao.JOINT_LIMITS[n][1] for n in nao.JOINT_NAMES])
        self.last = np.clip(np.array(start, dtype=float), self._lo, self._hi)
        self.last[_HYP[1]] = self.last[_HYP[0]]
        self.active = 0  # ticks on which the limit changed the request
        self.scale = {side: 1.0 for side in nao.SIDES}  # last leg scale factors ("leg")

    def limit(self, q: np.ndarray) -> np.ndarray:
        """The targets (26,) to command for the request ``q`` (26,), within range and rate."""
        want = np.clip(np.array(q, dtype=float), self._lo, self._hi)
        want[_HYP[1]] = want[_HYP[0]]
        if self.mode == "off":
            self.last = want
            return want
        delta = want - self.last
        out_step = np.clip(delta, -self.step, self.step)
        if self.mode == "sagittal":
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
