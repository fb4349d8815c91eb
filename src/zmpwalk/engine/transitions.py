"""Continuous commands across changes of support (docs/design/walking.md, "Executable commands").

The frame the swing foot is placed in: the *measured* torso (IMU + support-leg kinematics,
``engine.swing_in_measured_torso``) during single support, the *commanded* one otherwise. The two
differ by the torso's sway on the compliant servos (up to ~0.1 rad, a few centimetres at the
foot), so switched in one tick the swing leg's joint targets would jump at lift-off and
touch-down: :func:`swing_frame_weight` ramps the measured frame in over the first ``blend`` of the
swing and out over its last ``blend``; :func:`blend_pose` interpolates the two torso poses.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["swing_frame_weight", "blend_pose"]


def _smoothstep(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def swing_frame_weight(s: float, lift_off: float, touch_down: float = 0.0) -> float:
    """Weight (0-1) of the measured torso frame for the swing foot at swing phase ``s`` (0-1).

    Smoothstep from 0 at lift-off to 1 at ``s = lift_off``, 1 in mid-swing, back to 0 at
    touch-down (``s = 1``) from ``s = 1 - touch_down``; a 0 keeps the measured frame at that end
    (it switches in one tick). Both fractions must lie in [0, 0.5].
    """
    for name, value in (("lift_off", lift_off), ("touch_down", touch_down)):
        if not (0.0 <= value <= 0.5):
            raise ValueError(f"{name} must lie in [0, 0.5], got {value!r}")
    w = 1.0
    if lift_off > 0.0:
        w = _smoothstep(s / lift_off)
    if touch_down > 0.0:
        w = min(w, _smoothstep((1.0 - s) / touch_down))
    return w


def blend_pose(commanded: np.ndarray, measured: np.ndarray, weight: float) -> np.ndarray:
    """The pose (4x4) ``weight`` of the way from ``commanded`` to ``measured`` (4x4 each):
    positions interpolated linearly, rotations along the geodesic ``R_c exp(w log(R_c^T R_m))``."""
    if weight >= 1.0:
        return measured
    if weight <= 0.0:
        return commanded
    out = np.eye(4)
    rc = commanded[:3, :3]
    rel = Rotation.from_matrix(rc.T @ measured[:3, :3]).as_rotvec()
    out[:3, :3] = rc @ Rotation.from_rotvec(weight * rel).as_matrix()
    out[:3, 3] = commanded[:3, 3] + weight * (measured[:3, 3] - commanded[:3, 3])
    return out


