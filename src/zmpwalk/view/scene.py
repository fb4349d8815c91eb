"""The 3D scene of a walk in a viser server: body, feet, support polygon, markers, trails, pushes.

:class:`WalkScene` adds the scene's nodes once and :meth:`WalkScene.draw` poses them for one
instant; the replay (:mod:`zmpwalk.view.replay`) and the live view (:mod:`zmpwalk.view.live`)
both draw through it. Nodes (names are part of what the page receives):

- ``/robot``: the torso's pose in the world; its children ``/robot/boxes`` and
  ``/robot/spheres`` are the body's solids (:mod:`zmpwalk.view.body`) in the torso frame;
- ``/support``: the support polygon (convex hull of the soles on the ground, measured load);
- ``/markers/<name>`` and ``/trails/<name>`` for the names of :data:`MARKER_STYLE`;
- ``/push``: an arrow onto the torso while a push acts (length 1 cm per newton).
"""

from __future__ import annotations

import numpy as np

from zmpwalk.view.body import Body, default_body, quat_wxyz, torso_rotation

__all__ = ["WalkScene", "MARKER_STYLE", "PUSH_M_PER_N"]

# name -> (label, colour, radius [m])
MARKER_STYLE = {
    "zmp_ref": ("reference ZMP", (40, 170, 60), 0.008),
    "zmp_true": ("true ZMP", (220, 40, 40), 0.008),
    "zmp_est": ("estimated ZMP", (40, 90, 230), 0.008),
    "com": ("CoM", (240, 150, 20), 0.012),
    "capture_point": ("capture point", (150, 60, 200), 0.008),
}
PUSH_M_PER_N = 0.01
_BODY_COLOUR = (120, 134, 160)
_FOOT_COLOUR = {"l_ankle": (60, 110, 200), "r_ankle": (200, 80, 70)}


def _unit_box():
    import trimesh

    mesh = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    return np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32)


def _unit_sphere():
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    return np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32)


def _segments(points: np.ndarray) -> np.ndarray:
    """A polyline (k, 3) as line segments (k - 1, 2, 3) (NaN points left out)."""
    points = points[np.isfinite(points).all(axis=1)]
    if len(points) < 2:
        return np.zeros((1, 2, 3), np.float32)
    return np.stack([points[:-1], points[1:]], axis=1).astype(np.float32)


class WalkScene:
    """The scene's nodes in ``server`` (a :class:`viser.ViserServer`) and how to pose them."""

    def __init__(self, server, body: Body | None = None):
        self.server = server
        self.body = body or default_body()
        scene = server.scene
        scene.set_up_direction("+z")
        scene.world_axes.visible = False
        scene.add_grid("/ground", width=6.0, height=6.0, cell_size=0.1, section_size=1.0,
                       position=(1.0, 0.0, 0.0), plane_color=(245, 245, 240),
                       plane_opacity=0.6)  # fmt: skip
        self.robot = scene.add_frame("/robot", show_axes=False)
        solids = self.body.solids(np.zeros(26))
        names = self.body.model.link_names
        colours = {
            kind: np.array([_FOOT_COLOUR.get(names[i], _BODY_COLOUR) for i, *_ in items],
                           np.uint8)  # fmt: skip
            for kind, items in self.body.kinds.items()
        }
        self.solids = {}
        for kind, make in (("boxes", _unit_box), ("spheres", _unit_sphere)):
            vertices, faces = make()
            s = solids[kind]
            self.solids[kind] = scene.add_batched_meshes_simple(
                f"/robot/{kind}", vertices, faces, batched_wxyzs=s.wxyzs,
                batched_positions=s.positions, batched_scales=s.sizes,
                batched_colors=colours[kind], lod="off",
            )  # fmt: skip
        self.support = scene.add_line_segments("/support", np.zeros((1, 2, 3), np.float32),
                                               (60, 60, 60), thickness=0.003)  # fmt: skip
        self.markers, self.trails = {}, {}
        for name, (_, colour, radius) in MARKER_STYLE.items():
            self.markers[name] = scene.add_icosphere(f"/markers/{name}", radius=radius,
                                                     color=colour)  # fmt: skip
            self.trails[name] = scene.add_line_segments(
                f"/trails/{name}", np.zeros((1, 2, 3), np.float32), colour, thickness=0.002)
        self.push = scene.add_arrows("/push", np.zeros((1, 2, 3), np.float32), (230, 30, 140),
                                     shaft_radius=0.006, head_radius=0.015, head_length=0.04,
                                     visible=False)  # fmt: skip

    def draw(self, torso_pos, torso_rpy, q, contact, markers: dict, trails: dict | None = None,
             pushes=()) -> None:
        """Pose the scene: the torso at ``torso_pos`` (3,) with ``torso_rpy`` (roll, pitch,
        yaw), the joints at ``q`` (26,), the support polygon of the soles in ``contact``
        (left, right), the markers at ``markers[name]`` (3,) (NaN: hidden), their trails
        (``trails[name]``: (k, 3) polyline) and an arrow for each push force (3,) [N]."""
        R = torso_rotation(torso_rpy)
        p = np.asarray(torso_pos, dtype=float)
        frames = self.body.link_frames(q)
        solids = self.body.solids(q, frames)
        with self.server.atomic():
            self.robot.position = p
            self.robot.wxyz = quat_wxyz(R)
            for kind, handle in self.solids.items():
                handle.batched_positions = solids[kind].positions.astype(np.float32)
                handle.batched_wxyzs = solids[kind].wxyzs.astype(np.float32)
            self.support.points = self._support(frames, R, p, contact)
            for name, handle in self.markers.items():
                value = np.asarray(markers.get(name, (np.nan,) * 3), dtype=float)
                visible = bool(np.isfinite(value).all())
                if visible:
                    handle.position = value
                handle.visible = visible
            for name, points in (trails or {}).items():
                self.trails[name].points = _segments(np.asarray(points, dtype=float))
            forces = [np.asarray(f, dtype=float) for f in pushes]
            if forces:
                tips = np.repeat(p[None], len(forces), axis=0)
                tails = tips - np.array(forces) * PUSH_M_PER_N
                self.push.points = np.stack([tails, tips], axis=1).astype(np.float32)
            self.push.visible = bool(forces)

    def _support(self, frames, R, p, contact) -> np.ndarray:
        from scipy.spatial import ConvexHull, QhullError

        corners = self.body.sole_corners(None, frames)
        pts = [corners[s] @ R.T + p for s, on in zip(("left", "right"), contact, strict=True)
               if on]  # fmt: skip
        if not pts:
            return np.zeros((1, 2, 3), np.float32)
        pts = np.vstack(pts)
        try:
            hull = pts[ConvexHull(pts[:, :2]).vertices]
        except QhullError:
            return np.zeros((1, 2, 3), np.float32)
        hull[:, 2] = 0.002
        return _segments(np.vstack([hull, hull[:1]]))
