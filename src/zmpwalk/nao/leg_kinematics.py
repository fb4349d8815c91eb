"""Analytical forward and inverse kinematics of the NAO legs.

Paper section VI uses the analytical leg inverse kinematics of Kofinas, Orfanoudakis and
Lagoudakis (2014); this module derives it from the chain geometry of ``nao_parameters.json``
(through :mod:`zmpwalk.nao.description`), with the input validation shared by
:mod:`zmpwalk.nao.body_model` (:func:`check_side`, :func:`check_offset`,
:func:`check_rotation`). Import the public names from the facade :mod:`zmpwalk.nao.kinematics`.

Frames: x forward, y left, z up; the torso frame is the json's ``torso`` link frame; at zero
posture every joint frame is parallel to it. Poses are 4x4 homogeneous matrices (rotation matrix
and position), never Euler angles.

Leg chain (``s = +1`` left, ``-1`` right)::

    T = Trans(0, s HipOffsetY, -HipOffsetZ) Rot(u_s, q0) Rx(q1) Ry(q2) Trans(0, 0, -ThighLength)
        Ry(q3) Trans(0, 0, -TibiaLength) Ry(q4) Rx(q5) Trans(foot_offset)

with the hip yaw-pitch axis ``u_s = (0, 1, -s)/sqrt(2)``, i.e.
``Rot(u_s, q) = Rx(-s pi/4) Ry(q) Rx(s pi/4)``, and ``q0..q5`` = HipYawPitch, HipRoll, HipPitch,
KneePitch, AnklePitch, AnkleRoll (the order of ``nao.LEG_JOINTS[side]``). ``foot_offset`` is the
end-effector point in the ankle-roll link frame; the default is zmpwalk's foot frame, the centre
of the sole rectangle ``nao.SOLE_OFFSET_IN_ANKLE[side]`` = (0.0315, +-0.006, -0.04511) m
(Kofinas' and the URDF's sole frame, straight below the ankle, is ``nao.SOLE_FRAME_IN_ANKLE``;
the ankle-roll joint itself is ``ANKLE``).

Inverse kinematics (closed form, in the spirit of Kofinas 2014): remove the foot offset and the
hip offset, express the hip in the ankle frame; the hip-ankle distance gives the knee by the law
of cosines, the direction of the hip seen from the ankle gives ankle roll and pitch, and the
remaining rotation ``Rx(s pi/4) Rot(u_s, q0) Rx(q1) Ry(q2) = Ry(q0) Rx(q1 + s pi/4) Ry(q2)`` is a
Y-X-Y Euler decomposition, non-singular inside the hip-roll limits because
``|q1 + s pi/4| >= 0.406 rad`` there. Branches: the knee is taken >= 0 (NAO's knee allows only
-0.092 rad of hyperextension, so a pose reached with a hyperextended knee is returned with the
mirrored knee, which reaches the same pose); the other branches of hip roll and of ankle roll
differ by pi from the chosen ones, more than those joints' ranges, so inside the limits the
solution is unique. Singular configurations: the straight knee (knee = 0, the ankle pitch and hip
pitch become coupled in precision) and the surface where the hip lies in the foot's x-y plane
(ankle roll undetermined; inside the limits only with knee > ~1.3 rad and ankle pitch > ~0.5 rad,
far from walking postures).

The two HipYawPitch joints are one motor on NAO. :func:`leg_ik` returns each leg's own hip
yaw-pitch; :func:`solve_legs` imposes one common value (policy documented there) and re-solves
the legs whose own value differs with :func:`leg_ik_with_hip_yaw_pitch`, which keeps the foot
point and the sole normal exact and leaves a residual rotation about the sole normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpwalk.nao import description as nao
from zmpwalk.nao.rotations import Mat, Vec, mul, mul_rx, mul_ry, mul_t_vec, mul_vec, rotation_angle

__all__ = [
    "ANKLE",
    "SIDES",
    "HIP_OFFSET_Y",
    "HIP_OFFSET_Z",
    "THIGH_LENGTH",
    "TIBIA_LENGTH",
    "FOOT_HEIGHT",
    "LEG_REACH",
    "LegIK",
    "LegsIK",
    "leg_fk",
    "leg_ik",
    "leg_ik_with_hip_yaw_pitch",
    "solve_legs",
    "check_side",
    "check_offset",
    "check_rotation",
]

SIDES = ("left", "right")
ANKLE = np.zeros(3)
"""End-effector offset of the ankle-roll joint frame itself."""
ANKLE.setflags(write=False)

_SIGN = {"left": 1.0, "right": -1.0}
_K = nao.KINEMATIC_CONSTANTS
HIP_OFFSET_Y: float = _K["HipOffsetY"]
HIP_OFFSET_Z: float = _K["HipOffsetZ"]
THIGH_LENGTH: float = _K["ThighLength"]
TIBIA_LENGTH: float = _K["TibiaLength"]
FOOT_HEIGHT: float = _K["FootHeight"]
LEG_REACH: float = THIGH_LENGTH + TIBIA_LENGTH
"""Largest hip-joint to ankle-joint distance (straight knee) [m]."""

_LIMIT_TOL = 1e-9  # [rad] round-off allowed beyond a joint limit (clamped silently)
_POSE_TOL = 1e-6  # orthonormality tolerance of input rotation matrices
_YAW_ITERATIONS = 30  # cap of the secant loop of leg_ik_with_hip_yaw_pitch
_YAW_TOL = 1e-11  # [rad] secant tolerance on the residual yaw (point error < 1e-12 m)
_INV_SQRT2 = 1.0 / math.sqrt(2.0)


# --------------------------------------------------------------------------------------------
# Chain constants, checked once against the link table of the json
# --------------------------------------------------------------------------------------------
def _check_leg_chain() -> None:
    """Fail at import if the json's leg links do not have the structure the closed form assumes."""
    links = {ln["name"]: ln for ln in nao.load_parameters()["links"]}
    for side, s in _SIGN.items():
        names = nao.LEG_JOINTS[side]
        expected_axes = [(0.0, _INV_SQRT2, -s * _INV_SQRT2)] + [
            (1, 0, 0), (0, 1, 0), (0, 1, 0), (0, 1, 0), (1, 0, 0)
        ]
        expected_origins = [
            (0.0, s * HIP_OFFSET_Y, -HIP_OFFSET_Z), (0, 0, 0), (0, 0, 0),
            (0, 0, -THIGH_LENGTH), (0, 0, -TIBIA_LENGTH), (0, 0, 0),
        ]
        parent = "torso"
        for name, axis, origin in zip(names, expected_axes, expected_origins, strict=True):
            link = links[nao.LINK_OF_JOINT[name]]
            joint = link["joint"]
            ok = (
                link["parent"] == parent
                and np.allclose(np.asarray(joint["axis"]) / np.linalg.norm(joint["axis"]),
                                axis, atol=1e-5)
                and np.allclose(joint["origin_xyz"], origin, atol=1e-12)
                and np.allclose(joint["origin_rpy"], 0.0, atol=1e-12)
            )
            if not ok:
                raise RuntimeError(f"nao_parameters.json: leg joint {name} does not match the "
                                   "chain assumed by zmpwalk.nao.kinematics")
            parent = link["name"]


_check_leg_chain()

_LIMITS = {side: tuple(nao.JOINT_LIMITS[n] for n in nao.LEG_JOINTS[side]) for side in SIDES}
_LIMITS_TOL = {side: tuple((lo, hi, lo - _LIMIT_TOL, hi + _LIMIT_TOL) for lo, hi in _LIMITS[side])
               for side in SIDES}
_KNEE_MAX = {side: _LIMITS[side][3][1] for side in SIDES}
_HIP = {side: (0.0, _SIGN[side] * HIP_OFFSET_Y, -HIP_OFFSET_Z) for side in SIDES}
_SOLE_CENTRE = {side: tuple(nao.SOLE_OFFSET_IN_ANKLE[side].tolist()) for side in SIDES}


def _hip_yaw_pitch_rotation(side: str, q0: float) -> Mat:
    """Rotation by ``q0`` about ``u_s = (0, 1, -s)/sqrt(2)`` (Rodrigues' formula)."""
    c, sn = math.cos(q0), math.sin(q0)
    uy, uz = _INV_SQRT2, -_SIGN[side] * _INV_SQRT2
    k = 1.0 - c
    return (c, -sn * uz, sn * uy,
            sn * uz, c + k * uy * uy, k * uy * uz,
            -sn * uy, k * uy * uz, c + k * uz * uz)


# --------------------------------------------------------------------------------------------
# Validation helpers (public entry points only)
# --------------------------------------------------------------------------------------------
def check_side(side: object) -> str:
    if side not in _SIGN:
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return side  # type: ignore[return-value]


def _check_rotation_floats(name: str, R: Mat) -> None:
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = R
    gram = (r0 * r0 + r3 * r3 + r6 * r6 - 1.0, r1 * r1 + r4 * r4 + r7 * r7 - 1.0,
            r2 * r2 + r5 * r5 + r8 * r8 - 1.0, r0 * r1 + r3 * r4 + r6 * r7,
            r0 * r2 + r3 * r5 + r6 * r8, r1 * r2 + r4 * r5 + r7 * r8)
    det = r0 * (r4 * r8 - r5 * r7) - r1 * (r3 * r8 - r5 * r6) + r2 * (r3 * r7 - r4 * r6)
    g0, g1, g2, g3, g4, g5 = gram
    if (abs(g0) > _POSE_TOL or abs(g1) > _POSE_TOL or abs(g2) > _POSE_TOL
            or abs(g3) > _POSE_TOL or abs(g4) > _POSE_TOL or abs(g5) > _POSE_TOL or det < 0.0):
        raise ValueError(f"{name} must be a rotation matrix (orthonormal, det +1)")


def _check_pose(name: str, pose: object) -> tuple[Mat, Vec]:
    """A 4x4 homogeneous transform -> (rotation 9-tuple, position 3-tuple)."""
    T = np.asarray(pose, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 homogeneous transform, got shape {T.shape}")
    r0, r1, r2, r3 = T.tolist()
    # a non-finite entry makes the sum non-finite (the exact test runs only if the sum is not)
    if not math.isfinite(sum(r0) + sum(r1) + sum(r2) + sum(r3)) and not all(
        math.isfinite(v) for v in r0 + r1 + r2 + r3
    ):
        raise ValueError(f"{name} must be finite, got {T!r}")
    if max(abs(r3[0]), abs(r3[1]), abs(r3[2]), abs(r3[3] - 1.0)) > 1e-12:
        raise ValueError(f"{name} must have last row (0, 0, 0, 1), got {r3}")
    R = (r0[0], r0[1], r0[2], r1[0], r1[1], r1[2], r2[0], r2[1], r2[2])
    _check_rotation_floats(f"{name}[:3, :3]", R)
    return R, (r0[3], r1[3], r2[3])


def check_rotation(name: str, rotation: object) -> np.ndarray:
    R = np.asarray(rotation, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ValueError(f"{name} must be a finite 3x3 rotation matrix, got shape {R.shape}")
    _check_rotation_floats(name, tuple(R.ravel().tolist()))
    return R


def check_offset(side: str, foot_offset: object) -> Vec:
    if foot_offset is None:
        return _SOLE_CENTRE[side]
    o = np.asarray(foot_offset, dtype=float)
    if o.shape != (3,) or not np.all(np.isfinite(o)):
        raise ValueError(f"foot_offset must be a finite 3-vector [m], got {foot_offset!r}")
    return tuple(o.tolist())


def _check_leg_angles(side: str, q: object) -> list[float]:
    a = np.asarray(q, dtype=float)
    out = a.tolist()
    if a.shape != (6,) or (not math.isfinite(sum(out)) and not np.isfinite(a).all()):
        raise ValueError(
            f"q must be 6 finite {side} leg angles {nao.LEG_JOINTS[side]} [rad], got {q!r}"
        )
    return out


def _to_matrix(R: Mat, p: Vec) -> np.ndarray:
    return np.array((R[0], R[1], R[2], p[0], R[3], R[4], R[5], p[1],
                     R[6], R[7], R[8], p[2], 0.0, 0.0, 0.0, 1.0)).reshape(4, 4)


# --------------------------------------------------------------------------------------------
# Forward kinematics
# --------------------------------------------------------------------------------------------
def _leg_fk(side: str, q, offset: Vec) -> tuple[Mat, Vec]:
    """Rotation and position of the end effector in the torso frame (no validation)."""
    q0, q1, q2, q3, q4, q5 = q
    r_thigh = mul_ry(mul_rx(_hip_yaw_pitch_rotation(side, q0), q1), q2)
    rotation = mul_rx(mul_ry(r_thigh, q3 + q4), q5)
    kx = -TIBIA_LENGTH * math.sin(q3)  # knee -> ankle in the thigh frame: (kx, 0, kz)
    kz = -THIGH_LENGTH - TIBIA_LENGTH * math.cos(q3)
    ox, oy, oz = mul_vec(rotation, offset)
    hip = _HIP[side]
    position = (hip[0] + r_thigh[0] * kx + r_thigh[2] * kz + ox,
                hip[1] + r_thigh[3] * kx + r_thigh[5] * kz + oy,
                hip[2] + r_thigh[6] * kx + r_thigh[8] * kz + oz)
    return rotation, position


def leg_fk(side: str, q, foot_offset=None) -> np.ndarray:
    """Pose (4x4) of a foot in the torso frame from the six leg angles.

    ``q`` is in the order of ``nao.LEG_JOINTS[side]`` (hip yaw-pitch first, ankle roll last).
    ``foot_offset`` is the end-effector point in the ankle-roll frame [m]; default: the sole
    centre ``nao.SOLE_OFFSET_IN_ANKLE[side]``; ``ANKLE`` gives the ankle-roll joint frame.
    No joint-limit check (forward kinematics is defined everywhere).
    """
    side = check_side(side)
    R, p = _leg_fk(side, _check_leg_angles(side, q), check_offset(side, foot_offset))
    return _to_matrix(R, p)


# --------------------------------------------------------------------------------------------
# Inverse kinematics
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class LegIK:
    """Solution of one leg.

    ``angles``: (6,) in the order of ``nao.LEG_JOINTS[side]``, inside the joint limits.
    ``clipped``: True if the target was out of reach or a joint was clamped to its limit
    (only with ``clip=True``). ``position_error`` [m] and ``rotation_error`` [rad, angle of
    ``R_target^T R_reached``] are the residuals of the end-effector pose reached by ``angles``;
    both are 0 for an exact six-joint solution.
    """

    side: str
    angles: np.ndarray
    clipped: bool
    position_error: float
    rotation_error: float


def _knee_from_distance(side: str, distance_sq: float, clip: bool) -> tuple[float, bool]:
    """Knee angle >= 0 from the hip-ankle distance (law of cosines); raise or clamp."""
    l1, l2 = THIGH_LENGTH, TIBIA_LENGTH
    cos_knee = (distance_sq - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    clipped = False
    if cos_knee > 1.0:
        if cos_knee > 1.0 + 1e-12:
            if not clip:
                raise ValueError(
                    f"{side} foot out of reach: the ankle is {math.sqrt(distance_sq):.5f} m "
                    f"from the hip joint, beyond the leg length {LEG_REACH:.5f} m"
                )
            clipped = True
        return 0.0, clipped
    knee = math.acos(max(cos_knee, -1.0))
    knee_max = _KNEE_MAX[side]
    if knee > knee_max:
        if knee > knee_max + _LIMIT_TOL:
            if not clip:
                d_min = math.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * math.cos(knee_max))
                raise ValueError(
                    f"{side} foot too close to the hip: the ankle is "
                    f"{math.sqrt(distance_sq):.5f} m from the hip joint, closer than "
                    f"{d_min:.5f} m (knee pitch beyond its limit {knee_max:.5f} rad)"
                )
            clipped = True
        knee = knee_max
    return knee, clipped


def _within(limits: tuple[float, float], a: float) -> bool:
    return limits[0] - _LIMIT_TOL <= a <= limits[1] + _LIMIT_TOL


def _enforce_limits(side: str, angles: list[float], clip: bool) -> bool:
    """Clamp ``angles`` in place to the joint limits; raise (unless ``clip``) if beyond."""
    clipped = False
    for i, (lo, hi, lo_tol, hi_tol) in enumerate(_LIMITS_TOL[side]):
        a = angles[i]
        if a < lo:
            if a < lo_tol:
                if not clip:
                    _raise_limit(side, i, a)
                clipped = True
            angles[i] = lo
        elif a > hi:
            if a > hi_tol:
                if not clip:
                    _raise_limit(side, i, a)
                clipped = True
            angles[i] = hi
    return clipped


def _raise_limit(side: str, i: int, a: float) -> None:
    lo, hi = _LIMITS[side][i]
    raise ValueError(
        f"{side} foot pose not reachable: {nao.LEG_JOINTS[side][i]} would be "
        f"{a:.5f} rad, outside its limits [{lo}, {hi}]"
    )


def _residual(side: str, angles: list[float], R: Mat, p: Vec,
              offset: Vec) -> tuple[float, float]:
    R_reached, p_reached = _leg_fk(side, angles, offset)
    dx, dy, dz = p_reached[0] - p[0], p_reached[1] - p[1], p_reached[2] - p[2]
    Rt = (R[0], R[3], R[6], R[1], R[4], R[7], R[2], R[5], R[8])
    return math.sqrt(dx * dx + dy * dy + dz * dz), rotation_angle(mul(Rt, R_reached))


def _leg_ik(side: str, R: Mat, p: Vec, offset: Vec, clip: bool) -> LegIK:
    s = _SIGN[side]
    l1, l2 = THIGH_LENGTH, TIBIA_LENGTH
    ox, oy, oz = mul_vec(R, offset)
    hip = _HIP[side]
    # hip joint centre seen from the ankle-roll frame: h = R^T (hip - ankle)
    hx, hy, hz = mul_t_vec(R, (hip[0] - p[0] + ox, hip[1] - p[1] + oy, hip[2] - p[2] + oz))
    q3, clipped = _knee_from_distance(side, hx * hx + hy * hy + hz * hz, clip)
    # h = Rx(-q5) (hx, 0, vz): the hip lies above the ankle along the sole normal (vz > 0) in
    # any normal posture; with a strongly tilted foot it can lie below (vz < 0). The two
    # branches differ by pi in ankle roll, whose range is narrower than pi: take the one inside.
    vz = math.hypot(hy, hz)
    q5 = math.atan2(hy, hz)
    if not _within(_LIMITS[side][5], q5) and _within(_LIMITS[side][5], math.atan2(-hy, -hz)):
        q5, vz = math.atan2(-hy, -hz), -vz
    # (hx, 0, vz) = Ry(-q4) w with w = (-L1 sin q3, 0, L2 + L1 cos q3) the hip seen from the
    # ankle-pitch frame at knee q3: q4 is the angle from (hx, vz) to w in the x-z plane
    wx = -l1 * math.sin(q3)
    wz = l2 + l1 * math.cos(q3)
    q4 = math.atan2(vz * wx - hx * wz, vz * wz + hx * wx)
    # remaining rotation: Rx(s pi/4) R Rx(-q5) Ry(-(q3 + q4))
    #   = Rx(s pi/4) Rot(u_s, q0) Rx(q1) Ry(q2) = Ry(q0) Rx(q1 + s pi/4) Ry(q2)
    c5, s5 = math.cos(q5), math.sin(q5)
    ct, st = math.cos(q3 + q4), math.sin(q3 + q4)
    m = mul(R, (ct, 0.0, -st, s5 * st, c5, s5 * ct, c5 * st, -s5, c5 * ct))
    c, sc = _INV_SQRT2, s * _INV_SQRT2
    n01 = m[1]
    n10, n11, n12 = c * m[3] - sc * m[6], c * m[4] - sc * m[7], c * m[5] - sc * m[8]
    n21 = sc * m[4] + c * m[7]
    # Y-X-Y Euler angles; the middle angle b = q1 + s pi/4 has the sign of s inside the limits
    b = math.atan2(s * math.hypot(n01, n21), n11)
    q0 = math.atan2(s * n01, s * n21)
    q2 = math.atan2(s * n10, -s * n12)
    angles = [q0, b - s * math.pi / 4.0, q2, q3, q4, q5]
    clipped = _enforce_limits(side, angles, clip) or clipped
    if clipped:
        pos_err, rot_err = _residual(side, angles, R, p, offset)
        return LegIK(side, np.array(angles), True, pos_err, rot_err)
    return LegIK(side, np.array(angles), False, 0.0, 0.0)


def leg_ik(side: str, T_foot, foot_offset=None, *, clip: bool = False) -> LegIK:
    """Closed-form inverse kinematics of one leg: foot pose in the torso frame -> 6 angles.

    ``T_foot`` (4x4) is the desired pose of the end effector (``foot_offset`` in the ankle-roll
    frame; default the sole centre ``nao.SOLE_OFFSET_IN_ANKLE[side]``) in the torso frame; its
    rotation block must be orthonormal to 1e-6. The hip yaw-pitch is an output (the foot
    orientation determines it). The solution has the knee >= 0 and all joints inside
    ``nao.JOINT_LIMITS``.

    Unreachable poses: by default a ``ValueError`` says why (ankle too far from or too close to
    the hip, or which joint would leave its limits and by how much). With ``clip=True`` the
    nearest solution of this construction is returned instead: the knee is clamped (a straight
    leg pointing at a too-far target), then every joint is clamped to its limits; this is not
    the exact closest reachable pose, and the residual of the reached pose is reported in the
    result (``clipped=True``).
    """
    side = check_side(side)
    R, p = _check_pose("T_foot", T_foot)
    return _leg_ik(side, R, p, check_offset(side, foot_offset), clip)


def _five_joints(side: str, A: Mat, ankle: Vec, normal: Vec,
                 clip: bool) -> tuple[list[float], Vec, bool]:
    """Hip roll, hip pitch, knee place the ankle; ankle pitch, roll align the sole normal.

    ``A`` is the hip yaw-pitch rotation; returns ``[q1..q5]``, the x axis of the reached foot
    rotation and whether the knee was clamped.
    """
    l1, l2 = THIGH_LENGTH, TIBIA_LENGTH
    hip = _HIP[side]
    # ankle seen from the hip in the frame after the hip yaw-pitch joint:
    # d = Rx(q1) Ry(q2) k(q3), with k = (-L2 sin q3, 0, -L1 - L2 cos q3)
    dx, dy, dz = mul_t_vec(A, (ankle[0] - hip[0], ankle[1] - hip[1], ankle[2] - hip[2]))
    q3, clipped = _knee_from_distance(side, dx * dx + dy * dy + dz * dz, clip)
    # Rx(q1)^T d = (dx, 0, ez): the ankle below the hip-roll axis (ez < 0) normally, above it
    # with the thigh lifted far forward; hip roll's range is narrower than pi
    q1, ez = math.atan2(dy, -dz), -math.hypot(dy, dz)
    if not _within(_LIMITS[side][1], q1) and _within(_LIMITS[side][1], math.atan2(-dy, dz)):
        q1, ez = math.atan2(-dy, dz), -ez
    kx, kz = -l2 * math.sin(q3), -l1 - l2 * math.cos(q3)
    q2 = math.atan2(kz * dx - kx * ez, kz * ez + kx * dx)  # angle from k to (dx, ez)
    # ankle pitch and roll make the sole normal exact: Ry(q4) Rx(q5) e_z = g
    r_shank = mul_ry(mul_rx(A, q1), q2 + q3)
    gx, gy, gz = mul_t_vec(r_shank, normal)
    q4 = math.atan2(gx, gz)
    q5 = math.atan2(-gy, math.hypot(gx, gz))
    # x axis of the reached foot: r_shank Ry(q4) Rx(q5) e_x = r_shank (cos q4, 0, -sin q4)
    foot_x = mul_vec(r_shank, (math.cos(q4), 0.0, -math.sin(q4)))
    return [q1, q2, q3, q4, q5], foot_x, clipped


def _leg_ik_fixed_q0(side: str, R: Mat, p: Vec, offset: Vec, q0: float,
                     clip: bool) -> LegIK:
    A = _hip_yaw_pitch_rotation(side, q0)
    normal = (R[2], R[5], R[8])  # target sole normal (z axis of the foot)
    ox, oy, oz = offset
    converged = True

    def solve(yaw: float) -> tuple[float, list[float], bool]:
        """Joints for the ankle placed as if the foot were yawed by ``yaw`` about its normal;
        returns the yaw actually reached minus ``yaw`` (zero at the consistent solution)."""
        c, s = math.cos(yaw), math.sin(yaw)
        rx, ry, rz = mul_vec(R, (ox * c - oy * s, ox * s + oy * c, oz))
        q, (fx, fy, fz), knee_clipped = _five_joints(
            side, A, (p[0] - rx, p[1] - ry, p[2] - rz), normal, clip
        )
        # R^T R_reached = Rz(reached yaw), since the normals agree; its first column:
        e00 = R[0] * fx + R[3] * fy + R[6] * fz
        e10 = R[1] * fx + R[4] * fy + R[7] * fz
        return math.remainder(math.atan2(e10, e00) - yaw, math.tau), q, knee_clipped

    # When the end effector is off the ankle's vertical (ox, oy != 0), the ankle position
    # depends on the residual yaw, which depends on the ankle position: a scalar equation
    # h(yaw) = 0, solved by the secant method (2-4 evaluations for walking poses).
    yaw0 = 0.0
    h0, q, clipped = solve(yaw0)
    if ox != 0.0 or oy != 0.0:
        yaw1 = h0
        h1, q, clipped = solve(yaw1)
        for _ in range(_YAW_ITERATIONS):
            if abs(h1) <= _YAW_TOL or h1 == h0:
                break
            yaw0, yaw1, h0 = yaw1, yaw1 - h1 * (yaw1 - yaw0) / (h1 - h0), h1
            h1, q, clipped = solve(yaw1)
        converged = abs(h1) <= _YAW_TOL
    angles = [q0, *q]
    clipped = _enforce_limits(side, angles, clip) or clipped
    pos_err, rot_err = _residual(side, angles, R, p, offset)
    if not converged and not clipped and pos_err > 1e-9:
        if not clip:
            raise ValueError(
                f"{side} foot pose not reachable with {nao.LEG_JOINTS[side][0]} = {q0:.5f} rad: "
                f"no consistent ankle position found (residual {pos_err:.2e} m)"
            )
        clipped = True
    return LegIK(side, np.array(angles), clipped, pos_err, rot_err)


def leg_ik_with_hip_yaw_pitch(side: str, T_foot, hip_yaw_pitch: float, foot_offset=None, *,
                              clip: bool = False) -> LegIK:
    """Inverse kinematics of one leg with the hip yaw-pitch imposed (the five other joints).

    With ``q0`` fixed the leg has five joints for a six-dimensional pose, so the solution is a
    best approximation with this priority: the end-effector point and the sole normal (foot
    z-axis) are exact; the foot's rotation about its normal is what is left over
    (``rotation_error``). Hip roll, hip pitch and knee place the ankle; ankle pitch and roll align
    the normal; when ``foot_offset`` is off the ankle's vertical, the ankle position depends on
    the residual yaw, so a scalar equation in that yaw is solved (secant method, a few steps).
    If ``hip_yaw_pitch`` equals the one of :func:`leg_ik`, the solution is the exact one.
    Unreachable poses and ``clip`` as in :func:`leg_ik`.
    """
    side = check_side(side)
    R, p = _check_pose("T_foot", T_foot)
    lo, hi = _LIMITS[side][0]
    if (not isinstance(hip_yaw_pitch, (int, float)) or isinstance(hip_yaw_pitch, bool)
            or not lo <= hip_yaw_pitch <= hi):
        raise ValueError(f"hip_yaw_pitch must be a number in [{lo}, {hi}] rad, "
                         f"got {hip_yaw_pitch!r}")
    return _leg_ik_fixed_q0(side, R, p, check_offset(side, foot_offset),
                            float(hip_yaw_pitch), clip)


@dataclass(frozen=True, slots=True)
class LegsIK:
    """Solution of both legs with one common hip yaw-pitch (see :func:`solve_legs`)."""

    left: LegIK
    right: LegIK
    hip_yaw_pitch: float

    @property
    def angles(self) -> np.ndarray:
        """(12,): ``nao.LEG_JOINTS['left']`` then ``nao.LEG_JOINTS['right']``."""
        return np.concatenate((self.left.angles, self.right.angles))

    @property
    def clipped(self) -> bool:
        return self.left.clipped or self.right.clipped

    def as_dict(self) -> dict[str, float]:
        """Joint name -> angle [rad] for the 12 leg joints."""
        names = nao.LEG_JOINTS["left"] + nao.LEG_JOINTS["right"]
        return dict(zip(names, self.angles.tolist(), strict=True))


_HYP_POLICIES = ("mean", "left", "right")


def solve_legs(T_left, T_right, *, foot_offset_left=None, foot_offset_right=None,
               hip_yaw_pitch_from: str = "mean", clip: bool = False) -> LegsIK:
    """Both legs' 12 angles for two foot poses in the torso frame, with one hip yaw-pitch.

    LHipYawPitch and RHipYawPitch are one motor, so the two legs (11 joints) cannot reach every
    pair of six-dimensional foot poses. Policy, chosen by ``hip_yaw_pitch_from``:

    - ``"left"`` / ``"right"``: that leg is solved exactly (:func:`leg_ik`); the other leg is
      solved with its hip yaw-pitch fixed to the same value (:func:`leg_ik_with_hip_yaw_pitch`:
      its foot point and sole normal exact, a residual yaw about the sole normal). Pass the
      support leg so that the support foot, which carries the robot, is exact.
    - ``"mean"`` (default): each leg is solved exactly; if the two hip yaw-pitch values differ,
      both legs are re-solved with their mean, which splits the residual yaw between the feet.

    When the two exact values agree (e.g. mirror-symmetric targets, or feet parallel to the
    torso) both legs are exact. Residuals are in ``result.left/right.position_error`` and
    ``rotation_error``. ``foot_offset_*`` default to the sole centres; ``clip`` as in
    :func:`leg_ik`.
    """
    R_l, p_l = _check_pose("T_left", T_left)
    R_r, p_r = _check_pose("T_right", T_right)
    o_l = check_offset("left", foot_offset_left)
    o_r = check_offset("right", foot_offset_right)
    if hip_yaw_pitch_from not in _HYP_POLICIES:
        raise ValueError(
            f"hip_yaw_pitch_from must be one of {_HYP_POLICIES}, got {hip_yaw_pitch_from!r}"
        )
    if hip_yaw_pitch_from == "left":
        left = _leg_ik("left", R_l, p_l, o_l, clip)
        q0 = float(left.angles[0])
        return LegsIK(left, _leg_ik_fixed_q0("right", R_r, p_r, o_r, q0, clip), q0)
    if hip_yaw_pitch_from == "right":
        right = _leg_ik("right", R_r, p_r, o_r, clip)
        q0 = float(right.angles[0])
        return LegsIK(_leg_ik_fixed_q0("left", R_l, p_l, o_l, q0, clip), right, q0)
    left = _leg_ik("left", R_l, p_l, o_l, clip)
    right = _leg_ik("right", R_r, p_r, o_r, clip)
    q0_l, q0_r = float(left.angles[0]), float(right.angles[0])
    if abs(q0_l - q0_r) <= 1e-12:
        return LegsIK(left, right, q0_l)
    q0 = 0.5 * (q0_l + q0_r)
    return LegsIK(_leg_ik_fixed_q0("left", R_l, p_l, o_l, q0, clip),
                  _leg_ik_fixed_q0("right", R_r, p_r, o_r, q0, clip), q0)


