"""Small 3x3 rotation algebra on plain floats, for the NAO kinematics.

A 3x3 matrix is a row-major 9-tuple (:data:`Mat`), a vector a 3-tuple (:data:`Vec`): for
matrices this small, Python arithmetic is several times faster than numpy calls, and the engine
solves both legs and the encoder CoM every 10 ms. Used by :mod:`zmpwalk.nao.leg_kinematics` and
:mod:`zmpwalk.nao.body_model`.
"""

from __future__ import annotations

import math

__all__ = [
    "Mat",
    "Vec",
    "IDENTITY",
    "mul",
    "mul_vec",
    "mul_t_vec",
    "mul_rx",
    "mul_ry",
    "rx",
    "ry",
    "rz",
    "rpy_matrix",
    "axis_rotation",
    "axis_kind",
    "rotate_about",
    "rotation_angle",
]

Mat = tuple[float, float, float, float, float, float, float, float, float]
Vec = tuple[float, float, float]
IDENTITY: Mat = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def mul(a: Mat, b: Mat) -> Mat:
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = b
    return (
        a0 * b0 + a1 * b3 + a2 * b6, a0 * b1 + a1 * b4 + a2 * b7, a0 * b2 + a1 * b5 + a2 * b8,
        a3 * b0 + a4 * b3 + a5 * b6, a3 * b1 + a4 * b4 + a5 * b7, a3 * b2 + a4 * b5 + a5 * b8,
        a6 * b0 + a7 * b3 + a8 * b6, a6 * b1 + a7 * b4 + a8 * b7, a6 * b2 + a7 * b5 + a8 * b8,
    )


def mul_vec(a: Mat, v: Vec) -> Vec:
    x, y, z = v
    return (a[0] * x + a[1] * y + a[2] * z, a[3] * x + a[4] * y + a[5] * z,
            a[6] * x + a[7] * y + a[8] * z)


def mul_t_vec(a: Mat, v: Vec) -> Vec:
    """``a^T v``."""
    x, y, z = v
    return (a[0] * x + a[3] * y + a[6] * z, a[1] * x + a[4] * y + a[7] * z,
            a[2] * x + a[5] * y + a[8] * z)


def mul_rx(m: Mat, a: float) -> Mat:
    """``m Rx(a)`` (the terms of :func:`mul` that are not products with 0 or 1)."""
    m0, m1, m2, m3, m4, m5, m6, m7, m8 = m
    c, s = math.cos(a), math.sin(a)
    return (m0, m1 * c + m2 * s, m2 * c - m1 * s,
            m3, m4 * c + m5 * s, m5 * c - m4 * s,
            m6, m7 * c + m8 * s, m8 * c - m7 * s)


def mul_ry(m: Mat, a: float) -> Mat:
    """``m Ry(a)`` (the terms of :func:`mul` that are not products with 0 or 1)."""
    m0, m1, m2, m3, m4, m5, m6, m7, m8 = m
    c, s = math.cos(a), math.sin(a)
    return (m0 * c - m2 * s, m1, m0 * s + m2 * c,
            m3 * c - m5 * s, m4, m3 * s + m5 * c,
            m6 * c - m8 * s, m7, m6 * s + m8 * c)


def rx(a: float) -> Mat:
    c, s = math.cos(a), math.sin(a)
    return (1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)


def ry(a: float) -> Mat:
    c, s = math.cos(a), math.sin(a)
    return (c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)


def rz(a: float) -> Mat:
    c, s = math.cos(a), math.sin(a)
    return (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


def rpy_matrix(rpy) -> Mat:
    """URDF fixed rotation ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (float(v) for v in rpy)
    return mul(mul(rz(y), ry(p)), rx(r))


def axis_rotation(axis: Vec):
    """A function angle -> rotation about the unit ``axis`` (fast paths for x, y, z)."""
    for unit, rot in (((1.0, 0.0, 0.0), rx), ((0.0, 1.0, 0.0), ry), ((0.0, 0.0, 1.0), rz)):
        if max(abs(a - b) for a, b in zip(axis, unit, strict=True)) < 1e-12:
            return rot
    ux, uy, uz = axis

    def rodrigues(q: float) -> Mat:
        c, s = math.cos(q), math.sin(q)
        k = 1.0 - c
        return (c + k * ux * ux, k * ux * uy - s * uz, k * ux * uz + s * uy,
                k * ux * uy + s * uz, c + k * uy * uy, k * uy * uz - s * ux,
                k * ux * uz - s * uy, k * uy * uz + s * ux, c + k * uz * uz)

    return rodrigues


def axis_kind(axis: Vec) -> int:
    """0, 1, 2 for the unit x, y, z axes; 3 for any other unit axis."""
    for kind, unit in enumerate(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))):
        if max(abs(a - b) for a, b in zip(axis, unit, strict=True)) < 1e-12:
            return kind
    return 3


def rotate_about(kind: int, axis: Vec, a: float, x: float, y: float, z: float) -> Vec:
    """``Rot(axis, a) (x, y, z)``; ``kind`` from :func:`axis_kind`."""
    c, s = math.cos(a), math.sin(a)
    if kind == 0:
        return x, c * y - s * z, s * y + c * z
    if kind == 1:
        return c * x + s * z, y, c * z - s * x
    if kind == 2:
        return c * x - s * y, s * x + c * y, z
    ux, uy, uz = axis  # Rodrigues: v c + (u x v) s + u (u . v) (1 - c)
    d = (ux * x + uy * y + uz * z) * (1.0 - c)
    return (x * c + (uy * z - uz * y) * s + ux * d, y * c + (uz * x - ux * z) * s + uy * d,
            z * c + (ux * y - uy * x) * s + uz * d)


def rotation_angle(R: Mat) -> float:
    """Angle of a rotation matrix, accurate also near 0 (from its skew part)."""
    sx, sy, sz = R[7] - R[5], R[2] - R[6], R[3] - R[1]
    return math.atan2(0.5 * math.sqrt(sx * sx + sy * sy + sz * sz),
                      0.5 * (R[0] + R[4] + R[8] - 1.0))

