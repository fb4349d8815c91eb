"""Independent planar geometry for the gait tests (no code shared with zmpwalk.gait)."""

from __future__ import annotations

import numpy as np


def rectangle(x: float, y: float, theta: float, length: float, width: float) -> np.ndarray:
    """(4, 2) corners of a rectangle centred at (x, y) with yaw theta."""
    c, s = np.cos(theta), np.sin(theta)
    axis_x = np.array([c, s]) * length / 2
    axis_y = np.array([-s, c]) * width / 2
    centre = np.array([x, y])
    return np.array([centre + axis_x + axis_y, centre - axis_x + axis_y,
                     centre - axis_x - axis_y, centre + axis_x - axis_y])  # fmt: skip


def _orient(a, b, c) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _on_segment(pt, a, b, tol: float) -> bool:
    """``pt`` (known to be collinear with a-b) lies within the segment's bounding box."""
    return (min(a[0], b[0]) - tol <= pt[0] <= max(a[0], b[0]) + tol
            and min(a[1], b[1]) - tol <= pt[1] <= max(a[1], b[1]) + tol)  # fmt: skip


def _segments_cross(p1, p2, q1, q2, tol: float = 1e-12) -> bool:
    """Segments p1-p2 and q1-q2 share a point (crossing, touching or overlapping collinearly).

    An orientation within ``tol`` (relative to the segments' lengths) counts as collinear: the
    rounding of points that lie on one line gives orientations of either sign, which strict sign
    tests take for a crossing (two parallel feet side by side have collinear front edges).
    """
    scale = max(np.ptp(np.array([p1, p2, q1, q2]), axis=0).max(), 1e-300)
    eps = tol * scale * scale
    d = [_orient(q1, q2, p1), _orient(q1, q2, p2), _orient(p1, p2, q1), _orient(p1, p2, q2)]
    sign = [0 if abs(v) <= eps else (1 if v > 0 else -1) for v in d]
    if sign[0] * sign[1] < 0 and sign[2] * sign[3] < 0:
        return True  # a proper crossing
    ends = ((p1, q1, q2), (p2, q1, q2), (q1, p1, p2), (q2, p1, p2))
    return any(
        s == 0 and _on_segment(pt, a, b, tol * scale)
        for s, (pt, a, b) in zip(sign, ends, strict=True)
    )


def inside_convex(point, poly: np.ndarray, tol: float = 0.0) -> bool:
    """Point in a convex polygon given counter-clockwise (within tol of its edges)."""
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        edge = b - a
        cross = edge[0] * (point[1] - a[1]) - edge[1] * (point[0] - a[0])
        if cross < -tol * np.linalg.norm(edge):
            return False
    return True


def polygons_intersect(p: np.ndarray, q: np.ndarray) -> bool:
    """Convex polygons (counter-clockwise) share a point: crossing edges or containment."""
    for i in range(len(p)):
        for j in range(len(q)):
            if _segments_cross(p[i], p[(i + 1) % len(p)], q[j], q[(j + 1) % len(q)]):
                return True
    return inside_convex(p[0], q) or inside_convex(q[0], p)


def _point_segment(pt, a, b) -> float:
    ab = b - a
    t = np.clip(np.dot(pt - a, ab) / np.dot(ab, ab), 0.0, 1.0)
    return float(np.linalg.norm(pt - (a + t * ab)))


def polygon_distance(p: np.ndarray, q: np.ndarray) -> float:
    """Euclidean distance of two convex polygons (0 if they intersect)."""
    if polygons_intersect(p, q):
        return 0.0
    best = np.inf
    for poly_a, poly_b in ((p, q), (q, p)):
        for pt in poly_a:
            for j in range(len(poly_b)):
                best = min(best, _point_segment(pt, poly_b[j], poly_b[(j + 1) % len(poly_b)]))
    return best


def relative_pose(base, other) -> tuple[float, float, float]:
    """Pose of ``other`` in the frame of ``base`` (objects with x, y, theta)."""
    c, s = np.cos(base.theta), np.sin(base.theta)
    rot = np.array([[c, -s], [s, c]])
    d = rot.T @ np.array([other.x - base.x, other.y - base.y])
    dth = np.arctan2(np.sin(other.theta - base.theta), np.cos(other.theta - base.theta))
    return float(d[0]), float(d[1]), float(dth)


# --- the helpers themselves, on cases worked by hand ----------------------------------------


def test_rectangles_side_by_side_have_the_gap_between_them():
    a = rectangle(0.0, 0.0, 0.0, 0.157, 0.088)
    b = rectangle(0.0, 0.1, 0.0, 0.157, 0.088)
    assert not polygons_intersect(a, b)
    assert abs(polygon_distance(a, b) - 0.012) < 1e-12


def test_collinear_segments_apart_do_not_cross():
    # four points on one line whose rounded orientations have the signs of a proper crossing
    p1 = (-0.026413381052036757, 0.10062315148562187)
    p2 = (0.02497105702993487, 0.07013675703623899)
    q1, q2 = (0.07719063640094764, 0.03915487314084801), (0.08757886321778918, 0.03299153668745195)
    assert not _segments_cross(p1, p2, q1, q2)
    assert not _segments_cross(q1, q2, p1, p2)


def test_touching_and_overlapping_segments_share_a_point():
    assert _segments_cross((0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (2.0, 1.0))  # a shared end
    assert _segments_cross((0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 1.0))  # an end on the other
    assert _segments_cross((0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (3.0, 0.0))  # collinear overlap
    assert not _segments_cross((0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0))  # collinear apart
    assert not _segments_cross((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0))  # parallel


def test_parallel_feet_side_by_side_do_not_overlap():
    for theta in np.linspace(-np.pi, np.pi, 73):
        c, s = np.cos(theta), np.sin(theta)
        a = rectangle(0.3 * c, 0.3 * s, theta, 0.157, 0.088)
        b = rectangle(0.3 * c - 0.1 * s, 0.3 * s + 0.1 * c, theta, 0.157, 0.088)
        assert not polygons_intersect(a, b)
        assert abs(polygon_distance(a, b) - 0.012) < 1e-9


def test_crossed_rectangles_intersect_without_corner_inside():
    a = rectangle(0.0, 0.0, 0.0, 1.0, 0.1)
    b = rectangle(0.0, 0.0, np.pi / 2, 1.0, 0.1)  # a plus sign: no corner inside the other
    assert polygons_intersect(a, b)
    assert polygon_distance(a, b) == 0.0


def test_rotated_rectangle_distance_and_containment():
    a = rectangle(0.0, 0.0, 0.0, 2.0, 2.0)
    b = rectangle(3.0, 0.0, np.pi / 4, np.sqrt(2), np.sqrt(2))  # a diamond, left tip at x = 2
    assert abs(polygon_distance(a, b) - 1.0) < 1e-12
    assert inside_convex((0.5, 0.5), a) and not inside_convex((1.5, 0.0), a)
