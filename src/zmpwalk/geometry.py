"""Planar geometry shared by the gait, the engine and the metrics: angles, yaw, soles, hulls.

Frames: x forward, y left, z up; angles in radians; rotations as matrices mapping local to world.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_angle", "yaw_of", "mean_angle", "sole_corners", "convex_hull"]

_TWO_PI = 2.0 * math.pi


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped to [-pi, pi)."""
    return (angle + math.pi) % _TWO_PI - math.pi


def yaw_of(rotation: np.ndarray) -> float:
    """Heading [rad] of a (3, 3) or (2, 2) rotation: the angle of its x axis in the x-y plane."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


def mean_angle(a: float, b: float) -> float:
    """The angle halfway between ``a`` and ``b`` along the shorter arc (not wrapped)."""
    return a + 0.5 * wrap_angle(b - a)


def sole_corners(position, rotation, length: float, width: float, margin: float = 0.0):
    """(4, 2) ground-plane corners of a sole rectangle centred on a foot frame, counter-clockwise.

    Args:
        position: (2,) or (3,) foot-frame origin (the sole centre) [m].
        rotation: (2, 2) or (3, 3) foot-to-world rotation matching ``position``; a tilted foot's
            rectangle is projected onto the ground plane.
        length, width: sole size [m]; ``margin`` grows each side [m].
    """
    hl, hw = length / 2.0 + margin, width / 2.0 + margin
    rot = np.asarray(rotation, dtype=float)
    if rot.shape == (2, 2):
        local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    else:
        local = np.array([[hl, hw, 0.0], [-hl, hw, 0.0], [-hl, -hw, 0.0], [hl, -hw, 0.0]])
    return (local @ rot.T + np.asarray(position, dtype=float))[:, :2]


def convex_hull(points) -> np.ndarray:
    """Counter-clockwise convex hull (m, 2) of planar points (Andrew's monotone chain).

    Collinear and repeated points are dropped; fewer than three distinct points come back as
    they are (sorted). ``scipy.spatial.ConvexHull`` gives the same vertices but costs about 4x as
    much on the 4-8 sole corners hulled here every tick (docs/guide/benchmarks.md).
    """
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, dtype=float).reshape(-1, 2)})
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)
