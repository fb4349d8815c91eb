"""The NAO's whole-body kinematic tree and centre of mass (the encoder CoM ``c_ENC``, eq. 11).

:class:`BodyModel` holds the 27 links of ``nao_parameters.json`` with their masses;
:func:`com_position` and :func:`com_in_foot_frame` are the observer's CoM measurement (paper
section III). Import the public names from the facade :mod:`zmpwalk.nao.kinematics`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from zmpwalk.nao import description as nao
from zmpwalk.nao.leg_kinematics import check_offset, check_rotation, check_side
from zmpwalk.nao.rotations import (
    IDENTITY,
    Mat,
    Vec,
    axis_kind,
    axis_rotation,
    mul,
    mul_t_vec,
    mul_vec,
    rotate_about,
    rpy_matrix,
    rz,
)

__all__ = ["BodyModel", "joint_vector", "com_position", "com_in_foot_frame"]

_SIMPLE_MASS_VARIANTS = ("V33_H25", "V40_H25", "V6_H25")


class BodyModel:
    """The NAO's 27 links as a kinematic tree with masses, for link poses and the CoM.

    Built once from ``nao.load_parameters()`` (torso = root, 26 hinge joints with the json's
    axes and origins; this is independent of the closed-form leg chain of
    :mod:`zmpwalk.nao.leg_kinematics`, which uses the ``kinematic_constants``). ``mass_variant``
    replaces the mass and CoM of the listed links with one of the json's ``mass_variants``
    ("V33_H25", "V40_H25", "V6_H25"); default: the V5 link masses (5.3054 kg, no battery).
    ``extra_masses`` adds point masses ``(link name, mass [kg], position in that link's frame
    [m])``, e.g. Kofinas' battery
    ``("torso", 0.345, (-0.030, 0.0, 0.039))``.
    """

    def __init__(self, mass_variant: str | None = None,
                 extra_masses: tuple[tuple[str, float, tuple[float, float, float]], ...] = ()):
        params = nao.load_parameters()
        links = params["links"]
        if mass_variant is not None:
            if mass_variant not in _SIMPLE_MASS_VARIANTS:
                raise ValueError(f"mass_variant must be None or one of {_SIMPLE_MASS_VARIANTS}, "
                                 f"got {mass_variant!r}")
            variant = params["mass_variants"][mass_variant]
            for ln in links:
                if ln["name"] in variant:
                    ln["mass"] = variant[ln["name"]]["mass"]
                    ln["com"] = variant[ln["name"]]["com"]
        if links[0]["parent"] is not None:
            raise RuntimeError("nao_parameters.json: the first link must be the root (torso)")
        self.link_names: tuple[str, ...] = tuple(ln["name"] for ln in links)
        self._link_index = {name: i for i, name in enumerate(self.link_names)}
        joint_index = {name: i for i, name in enumerate(nao.JOINT_NAMES)}
        mass = [float(ln["mass"]) for ln in links]
        com = [tuple(float(v) for v in ln["com"]) for ln in links]
        for entry in extra_masses:
            link, m, pos = entry
            if link not in self._link_index or not m > 0.0 or len(pos) != 3:
                raise ValueError("extra_masses entries must be (link name, mass > 0, (x, y, z)), "
                                 f"got {entry!r}")
            i = self._link_index[link]
            com[i] = tuple((mass[i] * a + m * float(b)) / (mass[i] + m)
                           for a, b in zip(com[i], pos, strict=True))
            mass[i] += m
        # per non-root link: (parent index, joint index, origin, fixed rotation or None,
        # joint rotation function)
        chain = []
        for i, ln in enumerate(links[1:], start=1):
            par = self._link_index[ln["parent"]]
            if par >= i:
                raise RuntimeError("nao_parameters.json: links must be listed parents first")
            j = ln["joint"]
            axis = np.asarray(j["axis"], dtype=float)
            axis = tuple((axis / np.linalg.norm(axis)).tolist())
            fixed = rpy_matrix(j["origin_rpy"])
            chain.append((par, joint_index[j["name"]], tuple(float(v) for v in j["origin_xyz"]),
                          None if fixed == IDENTITY else fixed, axis_rotation(axis)))
        self._chain = tuple(chain)
        self.mass = np.array(mass)
        self.com_local = np.array(com)
        self.total_mass = float(self.mass.sum())
        self._mass_fraction = tuple(m / self.total_mass for m in mass)
        self._com = tuple(com)
        self._setup_moments(links, mass, com)

    def _setup_moments(self, links, mass: list[float], com: list[Vec]) -> None:
        """Tables of :meth:`com`'s backward recursion over the tree (see :meth:`_moment`).

        Per branch (a subtree hanging from the torso): the slice or indices of its joints (the
        cache key), whether it is a simple chain, and its links, children first, as ``(link,
        parent, joint, axis kind, axis, fixed rotation or None, subtree mass * origin, parent's
        own first moment m c (zeros for the torso))``.
        """
        n = len(links)
        subtree_mass = list(mass)
        for i in range(n - 1, 0, -1):
            subtree_mass[self._chain[i - 1][0]] += subtree_mass[i]
        self._mass_moment = tuple(tuple(m * c for c in cm) for m, cm in zip(mass, com,
                                                                              strict=True))
        root_child = [0] * n  # the torso child whose branch holds link i
        for i in range(1, n):
            par = self._chain[i - 1][0]
            root_child[i] = i if par == 0 else root_child[par]
        branches = []
        for top in range(1, n):
            if root_child[top] != top:
                continue
            members = [i for i in range(1, n) if root_child[i] == top]
            steps = []
            for i in reversed(members):
                par, joint, origin, fixed, _ = self._chain[i - 1]
                axis = np.asarray(links[i]["joint"]["axis"], dtype=float)
                axis = tuple((axis / np.linalg.norm(axis)).tolist())
                steps.append((i, par, joint, axis_kind(axis), axis, fixed,
                              tuple(subtree_mass[i] * o for o in origin),
                              (0.0, 0.0, 0.0) if par == 0 else self._mass_moment[par]))
            is_chain = all(self._chain[i - 1][0] == (0 if k == 0 else members[k - 1])
                           for k, i in enumerate(members))
            joints = [self._chain[i - 1][1] for i in members]
            key = (slice(joints[0], joints[-1] + 1)
                   if joints == list(range(joints[0], joints[-1] + 1)) else tuple(joints))
            if is_chain:  # compact steps: (joint, kind, ux, uy, uz, fixed, M o + parent's m c)
                steps = [(joint, kind, *axis, fixed,
                          *(a + b for a, b in zip(m_origin, parent_moment, strict=True)))
                         for _, _, joint, kind, axis, fixed, m_origin, parent_moment in steps]
                steps.insert(0, self._mass_moment[members[-1]])  # the chain's last link's m c
            branches.append((key, is_chain, tuple(steps)))
        self._branches = tuple(branches)
        self._branch_cache: list[tuple | None] = [None] * len(branches)

    def _moment(self, q: list[float]) -> Vec:
        """First moment of mass ``sum_i m_i x_i`` of the whole body in the torso frame.

        Backward recursion over the tree (no 3x3 matrix products): the first moment of link
        ``i``'s subtree about its own origin, in its own frame, is ``S_i = m_i c_i +
        sum_children (M_j o_j + F_j Rot_j(q_j) S_j)`` (``M_j`` subtree mass, ``o_j``, ``F_j``
        the child joint's origin and fixed rotation). Each branch hanging from the torso is
        cached on its exact joint values, so branches whose joints did not move (arms and head
        while walking) cost one tuple comparison; the result is exact for any ``q``.
        """
        mx, my, mz = self._mass_moment[0]
        cache = self._branch_cache
        for b, (joints, is_chain, steps) in enumerate(self._branches):
            key = q[joints] if type(joints) is slice else [q[j] for j in joints]
            hit = cache[b]
            if hit is not None and hit[0] == key:
                cx, cy, cz = hit[1]
            elif is_chain:  # rotate_about inlined: the encoder CoM misses the cache
                x, y, z = steps[0]
                for k in range(1, len(steps)):
                    joint, kind, ux, uy, uz, fixed, ax, ay, az = steps[k]
                    a = q[joint]
                    c, sn = math.cos(a), math.sin(a)
                    if kind == 0:
                        y, z = c * y - sn * z, sn * y + c * z
                    elif kind == 1:
                        x, z = c * x + sn * z, c * z - sn * x
                    elif kind == 2:
                        x, y = c * x - sn * y, sn * x + c * y
                    else:
                        x, y, z = rotate_about(kind, (ux, uy, uz), a, x, y, z)
                    if fixed is not None:
                        x, y, z = mul_vec(fixed, (x, y, z))
                    x, y, z = x + ax, y + ay, z + az
                cx, cy, cz = x, y, z
                cache[b] = (key, (cx, cy, cz))
            else:
                acc: dict[int, Vec] = {}
                cx = cy = cz = 0.0
                for i, par, joint, kind, axis, fixed, m_origin, _ in steps:
                    x, y, z = self._mass_moment[i]
                    extra = acc.pop(i, None)
                    if extra is not None:
                        x, y, z = x + extra[0], y + extra[1], z + extra[2]
                    x, y, z = rotate_about(kind, axis, q[joint], x, y, z)
                    if fixed is not None:
                        x, y, z = mul_vec(fixed, (x, y, z))
                    x, y, z = x + m_origin[0], y + m_origin[1], z + m_origin[2]
                    if par == 0:
                        cx, cy, cz = cx + x, cy + y, cz + z
                    else:
                        prev = acc.get(par, (0.0, 0.0, 0.0))
                        acc[par] = (prev[0] + x, prev[1] + y, prev[2] + z)
                cache[b] = (key, (cx, cy, cz))
            mx, my, mz = mx + cx, my + cy, mz + cz
        return mx, my, mz

    def _poses(self, q: list[float]) -> tuple[list[Mat], list[Vec]]:
        rot: list[Mat] = [IDENTITY]
        pos: list[Vec] = [(0.0, 0.0, 0.0)]
        for par, joint, origin, fixed, joint_rotation in self._chain:
            R = rot[par]
            ox, oy, oz = mul_vec(R, origin)
            p = pos[par]
            pos.append((p[0] + ox, p[1] + oy, p[2] + oz))
            if fixed is not None:
                R = mul(R, fixed)
            rot.append(mul(R, joint_rotation(q[joint])))
        return rot, pos

    def _com_of(self, rot: list[Mat], pos: list[Vec]) -> Vec:
        cx = cy = cz = 0.0
        for R, p, c, w in zip(rot, pos, self._com, self._mass_fraction, strict=True):
            x, y, z = c
            cx += w * (p[0] + R[0] * x + R[1] * y + R[2] * z)
            cy += w * (p[1] + R[3] * x + R[4] * y + R[5] * z)
            cz += w * (p[2] + R[6] * x + R[7] * y + R[8] * z)
        return cx, cy, cz

    def link_poses(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Rotations (n, 3, 3) and origins (n, 3) of every link frame in the torso frame.

        ``q``: joint angles, a mapping or an array in ``nao.JOINT_NAMES`` order (see
        :func:`joint_vector`). Link order: :attr:`link_names`.
        """
        rot, pos = self._poses(joint_vector(q).tolist())
        return np.array(rot).reshape(-1, 3, 3), np.array(pos)

    def com_and_link_frame(self, q, link: str) -> tuple[Vec, Mat, Vec]:
        """Whole-body CoM and one link's frame in the torso frame, from one pass over the tree.

        ``q``: see :func:`joint_vector`; ``link``: a json link name (:attr:`link_names`).
        Returns ``(com, rotation, origin)`` as plain tuples (a rotation is a row-major 9-tuple,
        :data:`zmpwalk.nao.rotations.Mat`), for :func:`com_in_foot_frame`.
        """
        i = self._link_index.get(link)
        if i is None:
            raise ValueError(f"unknown link {link!r}; links are {self.link_names}")
        rot, pos = self._poses(joint_vector(q).tolist())
        return self._com_of(rot, pos), rot[i], pos[i]

    def com(self, q) -> np.ndarray:
        """Whole-body CoM (3,) in the torso frame for joint angles ``q`` (see
        :func:`joint_vector`)."""
        mx, my, mz = self._moment(_joint_list(q))
        inv = 1.0 / self.total_mass
        return np.array((mx * inv, my * inv, mz * inv))


_DEFAULT_MODEL: BodyModel | None = None


def _default_model() -> BodyModel:
    global _DEFAULT_MODEL
    if _DEFAULT_MODEL is None:
        _DEFAULT_MODEL = BodyModel()
    return _DEFAULT_MODEL


_JOINT_INDEX = nao.JOINT_INDEX


def joint_vector(q) -> np.ndarray:
    """All 26 joint angles as an array in ``nao.JOINT_NAMES`` order.

    ``q``: an array of 26 angles, or a mapping joint name -> angle [rad]. Joints missing from
    the mapping are at 0 (zero posture: arms forward, head straight), except ``RHipYawPitch``,
    which follows ``LHipYawPitch`` (one motor) when only the latter is given.
    """
    n = len(nao.JOINT_NAMES)
    if isinstance(q, Mapping):
        out = np.zeros(n)
        for name, value in q.items():
            if name not in _JOINT_INDEX:
                raise ValueError(f"unknown joint {name!r} in q; joints are {nao.JOINT_NAMES}")
            out[_JOINT_INDEX[name]] = value
        if "RHipYawPitch" not in q and "LHipYawPitch" in q:
            out[_JOINT_INDEX["RHipYawPitch"]] = out[_JOINT_INDEX["LHipYawPitch"]]
    else:
        out = np.array(q, dtype=float)
        if out.shape != (n,):
            raise ValueError(f"q must be a mapping joint -> angle or an array of {n} angles in "
                             f"nao.JOINT_NAMES order, got shape {out.shape}")
    if not np.isfinite(out).all():
        raise ValueError("q must contain finite angles")
    return out


def _joint_list(q) -> list[float]:
    """``joint_vector(q).tolist()``, with a fast path for a finite (26,) array."""
    if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (len(_JOINT_INDEX),):
        out = q.tolist()
        if math.isfinite(sum(out)):  # any inf or NaN makes the sum non-finite
            return out
    return joint_vector(q).tolist()


def com_position(q, model: BodyModel | None = None) -> np.ndarray:
    """Whole-body centre of mass (3,) in the torso frame from the joint angles [m].

    ``q``: mapping or 26-array, see :func:`joint_vector`. ``model``: default :class:`BodyModel`
    (V5 masses). This is the kinematic part of the encoder CoM ``c_ENC`` (eq. 11).
    """
    return (model or _default_model()).com(q)


def com_in_foot_frame(q, side: str, *, foot_offset=None, torso_rotation=None,
                      model: BodyModel | None = None) -> np.ndarray:
    """Encoder CoM ``c_ENC`` (eq. 11): the CoM relative to a (support) foot from joint angles.

    The foot frame is the ankle-roll link frame moved to ``foot_offset`` (default: the sole
    centre ``nao.SOLE_OFFSET_IN_ANKLE[side]``).

    - Without ``torso_rotation``: the CoM in the foot frame, i.e. the support foot is assumed
      flat on the ground and the torso orientation follows from the leg's joint angles.
    - With ``torso_rotation`` (3x3, torso orientation in the world, e.g. from the IMU): the
      vector foot -> CoM is rotated into the world with the measured torso orientation and
      expressed in the foot's *heading* frame (z vertical, x the horizontal projection of the
      foot's x axis). The world yaw of ``torso_rotation`` cancels out, so an IMU with roll and
      pitch only (any yaw) is enough. If ``torso_rotation`` equals the orientation the flat-foot
      assumption implies, both variants agree.
    """
    side = check_side(side)
    offset = check_offset(side, foot_offset)
    (cx, cy, cz), R_foot, p_ankle = (model or _default_model()).com_and_link_frame(
        q, nao.ANKLE_LINK[side])
    ox, oy, oz = mul_vec(R_foot, offset)
    v = (cx - p_ankle[0] - ox, cy - p_ankle[1] - oy, cz - p_ankle[2] - oz)  # foot -> CoM, torso
    if torso_rotation is None:
        return np.array(mul_t_vec(R_foot, v))
    R_torso = tuple(check_rotation("torso_rotation", torso_rotation).ravel().tolist())
    R_world_foot = mul(R_torso, R_foot)
    heading = math.atan2(R_world_foot[3], R_world_foot[0])
    return np.array(mul_t_vec(rz(heading), mul_vec(R_torso, v)))
