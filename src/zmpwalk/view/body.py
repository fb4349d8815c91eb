"""The NAO's body for the viewer: simple solids on the links of the backend-free robot model.

The solids are the robot description's collision primitives (``suggested_collision_primitives``
of ``nao_parameters.json``: boxes for the thighs, shins, feet, arms and torso, spheres for the
head and hips; the right side mirrored), placed on the link frames that
:class:`zmpwalk.nao.body_model.BodyModel` computes from the joint angles. No simulator and no
mesh is needed, so a LoLA run replays as a simulated one does.

Frames: :meth:`Body.solids` gives every solid's pose in the torso frame; the torso's pose in the
world (:func:`torso_rotation`) carries them all (the viewer's ``/robot`` node).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from zmpwalk.nao import description as nao
from zmpwalk.nao.body_model import BodyModel

__all__ = ["Body", "Solids", "torso_rotation", "sole_height", "quat_wxyz"]

_SOLE_LINKS = {"left": "l_ankle", "right": "r_ankle"}


@dataclass(frozen=True)
class Solids:
    """Poses of one kind of solid in the torso frame: centres (m, 3), orientations as
    quaternions w, x, y, z (m, 4) and sizes (m, 3) (full extents of a box; a sphere's
    diameter on each axis)."""

    positions: np.ndarray
    wxyzs: np.ndarray
    sizes: np.ndarray


def quat_wxyz(rot: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) as unit quaternions (..., 4), scalar first."""
    xyzw = Rotation.from_matrix(np.asarray(rot).reshape(-1, 3, 3)).as_quat()
    return np.roll(xyzw, 1, axis=-1).reshape(*np.shape(rot)[:-2], 4)


def torso_rotation(rpy) -> np.ndarray:
    """The torso's orientation ``Rz(yaw) Ry(pitch) Rx(roll)`` (3, 3)."""
    roll, pitch, yaw = (float(v) for v in rpy)
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()


def _rpy_matrix(rpy) -> np.ndarray:
    return Rotation.from_euler("ZYX", [rpy[2], rpy[1], rpy[0]]).as_matrix()


class Body:
    """The solids of the NAO's links and the soles' corners, posed from joint angles."""

    def __init__(self, model: BodyModel | None = None):
        self.model = model or BodyModel()
        links = self.model.link_names
        index = {name: i for i, name in enumerate(links)}
        prims = nao.load_parameters()["suggested_collision_primitives"]
        boxes, spheres = [], []
        for link in links:
            mirrored = link[0] == "R" or link.startswith("r_")
            source = ("L" + link[1:] if link[0] == "R" else "l_" + link[2:]) if mirrored else link
            prim = prims.get(source)
            if not isinstance(prim, dict):
                continue
            pos = np.array(prim["pos"], dtype=float)
            rpy = np.array(prim.get("rpy", (0.0, 0.0, 0.0)), dtype=float)
            if mirrored:  # the description's mirror rule: negate y and the z-rotation
                pos[1], rpy[2] = -pos[1], -rpy[2]
            if prim["type"] == "box":
                boxes.append((index[link], pos, _rpy_matrix(rpy), np.array(prim["size"], float)))
            elif prim["type"] == "sphere":
                spheres.append((index[link], pos, np.eye(3), np.full(3, 2 * prim["radius"])))
        self.kinds = {"boxes": boxes, "spheres": spheres}
        rect = nao.SOLE_RECTANGLE
        sole = np.asarray(nao.SOLE_FRAME_IN_ANKLE, dtype=float).reshape(-1)[:3]
        self._soles = {}
        for side, link in _SOLE_LINKS.items():
            x0, x1, y0, y1 = rect[side]
            corners = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]], float)
            self._soles[side] = (index[link], corners + sole)

    def link_frames(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Every link's rotation (27, 3, 3) and origin (27, 3) in the torso frame."""
        return self.model.link_poses(np.asarray(q, dtype=float))

    def solids(self, q, frames=None) -> dict[str, Solids]:
        """The boxes and spheres posed for joint angles ``q`` (torso frame)."""
        rot, pos = self.link_frames(q) if frames is None else frames
        out = {}
        for kind, items in self.kinds.items():
            link = np.array([i for i, *_ in items], dtype=int)
            local_p = np.array([p for _, p, _, _ in items])
            local_r = np.array([r for _, _, r, _ in items])
            R = rot[link]
            positions = pos[link] + np.einsum("nij,nj->ni", R, local_p)
            out[kind] = Solids(positions, quat_wxyz(R @ local_r),
                               np.array([s for *_, s in items]))  # fmt: skip
        return out

    def sole_corners(self, q, frames=None) -> dict[str, np.ndarray]:
        """The four corners (4, 3) of each sole rectangle in the torso frame."""
        rot, pos = self.link_frames(q) if frames is None else frames
        return {side: pos[i] + corners @ rot[i].T for side, (i, corners) in self._soles.items()}


_BODY: Body | None = None


def default_body() -> Body:
    global _BODY
    if _BODY is None:
        _BODY = Body()
    return _BODY


def sole_height(q, rpy) -> float:
    """The world height of the lowest sole corner with the torso at the origin, tilted by
    ``rpy`` (roll, pitch, yaw) [m]: minus the torso height that stands the body on the
    ground."""
    corners = np.vstack(list(default_body().sole_corners(q).values()))
    return float(np.min(corners @ torso_rotation(rpy).T, axis=0)[2])
