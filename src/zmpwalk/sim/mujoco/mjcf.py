"""MJCF of the NAO H25 V5, generated in code from ``nao_parameters.json`` (no committed XML).

The model:

- a free-floating torso and one body per joint (26 hinges: head 2, arms 2 x 6, legs 2 x 6), each
  with the json's mass, CoM and full inertia tensor (about the CoM; ``inertiafromgeom="false"``,
  so the geometry never changes the mass properties), joint axis, origin and range; the torso
  carries ``RobotConfig.payload_kg`` more, as a point mass at its CoM;
- ``RHipYawPitch`` slaved to ``LHipYawPitch`` by a joint equality (one physical motor) and a single
  actuator on ``LHipYawPitch``: 25 position servos (kp, kv, torque limit of
  :class:`~zmpwalk.config.sim.RobotConfig`) with armature = rotor inertia x gear ratio^2;
- primitive geometry only: B-Human's collision primitives as visual geoms (no contacts), and
  for each foot a collision box of the sole rectangle (``SOLE_SIZE``, centred at
  ``SOLE_OFFSET_IN_ANKLE``, bottom face on the sole plane): only feet touch the ground;
- sites: ``imu`` (accelerometer position; accelerometer, gyro and orientation sensors),
  ``l_sole``/``r_sole`` (foot frames at the sole centre), the 8 FSR points;
- ground: a plane, plus for uneven ground a grid of static boxes, random small steps
  (:func:`ground_cells`, seeded).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from zmpwalk.config.sim import RobotConfig
from zmpwalk.nao import description as nao
from zmpwalk.sim.mujoco import require_mujoco

mujoco = require_mujoco()

__all__ = [
    "build_mjcf",
    "load_model",
    "actuated_joints",
    "joint_armature",
    "joint_torque_limit",
    "ground_cells",
    "FOOT_GEOMS",
    "SOLE_SITES",
    "GROUND_GEOM",
    "FOOT_BOX_HALF_HEIGHT",
    "GROUND_X",
    "GROUND_Y",
]

FOOT_GEOMS = {"left": "l_foot", "right": "r_foot"}
SOLE_SITES = {"left": "l_sole", "right": "r_sole"}
GROUND_GEOM = "ground"
FOOT_BOX_HALF_HEIGHT = 0.01
GROUND_X = (-0.4, 3.6)  # extent of the uneven ground's step cells along x [m] (walks go +x)
GROUND_Y = (-0.5, 0.5)  # ... and along y [m]

# Colours (visual only).
_RGBA = {"body": "0.85 0.85 0.88 1", "joint": "0.35 0.35 0.4 1", "foot": "0.2 0.45 0.8 1"}


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def actuated_joints() -> tuple[str, ...]:
    """Joints that carry a servo: all of ``JOINT_NAMES`` except the slaved ``RHipYawPitch``."""
    return tuple(j for j in nao.JOINT_NAMES if j not in nao.MIMIC_JOINTS)


def joint_armature(joint: str, cfg: RobotConfig) -> float:
    """Reflected rotor inertia ``rotor_inertia x gear_ratio^2`` [kg m^2] of ``joint``."""
    motor = nao.MOTOR_OF_JOINT.get(joint)
    if motor is None:
        return cfg.armature_other
    rotor = cfg.rotor_inertia_remax24 if motor["motor"] == "REMax24" else cfg.rotor_inertia_remax17
    return rotor * motor["gear_ratio"] ** 2


def joint_torque_limit(joint: str, cfg: RobotConfig) -> float:
    """Servo torque limit: ``min(cfg.servo_torque_limit, stall torque of the joint's motor)``.

    Joints outside the motor table (WristYaw, Hand) use their json ``effort_limit``.
    """
    motor = nao.MOTOR_OF_JOINT.get(joint)
    if motor is None:
        return min(cfg.servo_torque_limit, nao.EFFORT_LIMITS[joint])
    return min(cfg.servo_torque_limit, motor["stall_torque"])


def ground_cells(cfg: RobotConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The uneven ground's step cells: centres ``x`` (nx,), ``y`` (ny,) and heights (ny, nx) [m].

    Square cells of side ``ground_cell_size`` tile ``GROUND_X`` x ``GROUND_Y``; each is a box whose
    top lies at a height uniform in ``[0, ground_step_height]`` (seeded by ``ground_seed``) above
    the ground plane z = 0, except cells overlapping the disc of radius ``ground_flat_radius``
    about the start position (the origin), which stay at 0 so the robot starts flat.
    """
    size = cfg.ground_cell_size
    xs = np.arange(GROUND_X[0] + size / 2, GROUND_X[1], size)
    ys = np.arange(GROUND_Y[0] + size / 2, GROUND_Y[1], size)
    rng = np.random.default_rng(cfg.ground_seed)
    heights = rng.uniform(0.0, cfg.ground_step_height, (len(ys), len(xs)))
    xx, yy = np.meshgrid(xs, ys)
    # distance from the origin to the nearest point of each cell
    dx = np.maximum(np.abs(xx) - size / 2, 0.0)
    dy = np.maximum(np.abs(yy) - size / 2, 0.0)
    heights[np.hypot(dx, dy) < cfg.ground_flat_radius] = 0.0
    return xs, ys, heights


def _add_inertial(body: ET.Element, link: dict, payload: float = 0.0) -> None:
    """The link's mass properties; ``payload`` [kg] is a point mass at the link's CoM (the CoM
    and the inertia about it are unchanged, the mass grows)."""
    i = link["inertia"]
    ET.SubElement(
        body,
        "inertial",
        pos=_fmt(link["com"]),
        mass=f"{link['mass'] + payload:.9g}",
        fullinertia=_fmt([i["ixx"], i["iyy"], i["izz"], i["ixy"], i["ixz"], i["iyz"]]),
    )


def _visual_primitive(body: ET.Element, link_name: str, prims: dict) -> bool:
    """Add B-Human's primitive for ``link_name`` (mirrored for the right side) as a visual geom."""
    mirror = link_name[0] in "Rr" and link_name not in prims
    key = link_name
    if mirror:
        key = ("L" if link_name[0] == "R" else "l") + link_name[1:]
    prim = prims.get(key)
    if prim is None:
        return False
    pos = list(prim["pos"])
    rpy = list(prim.get("rpy", (0.0, 0.0, 0.0)))
    if mirror:
        pos[1] = -pos[1]
        rpy[2] = -rpy[2]
    attrs = {
        "type": prim["type"],
        "pos": _fmt(pos),
        "contype": "0",
        "conaffinity": "0",
        "group": "1",
        "rgba": _RGBA["body"],
    }
    if prim["type"] == "sphere":
        attrs["size"] = f"{prim['radius']:.9g}"
    else:
        attrs["size"] = _fmt(np.asarray(prim["size"]) / 2.0)
        attrs["euler"] = _fmt(rpy)
    ET.SubElement(body, "geom", **attrs)
    return True


def _foot(body: ET.Element, side: str, cfg: RobotConfig) -> None:
    length, width = nao.SOLE_SIZE
    centre = np.array(nao.SOLE_OFFSET_IN_ANKLE[side], dtype=float)
    ET.SubElement(
        body,
        "geom",
        name=FOOT_GEOMS[side],
        type="box",
        size=_fmt([length / 2, width / 2, FOOT_BOX_HALF_HEIGHT]),
        pos=_fmt(centre + [0.0, 0.0, FOOT_BOX_HALF_HEIGHT]),
        contype="2",
        conaffinity="1",
        condim=str(cfg.contact_condim),
        friction=_fmt([cfg.friction, cfg.torsional_friction, 0.0001]),
        rgba=_RGBA["foot"],
        group="0",
    )
    ET.SubElement(body, "site", name=SOLE_SITES[side], pos=_fmt(centre), size="0.005")
    for name, p in zip(nao.FSR_NAMES[side], nao.FSR_POSITIONS[side], strict=True):
        ET.SubElement(
            body, "site", name=name, pos=_fmt(p), size="0.004", rgba="1 0.3 0.1 1", group="2"
        )


def build_mjcf(cfg: RobotConfig | None = None) -> str:
    """The NAO's MJCF as a string, from ``nao_parameters.json`` and ``cfg``: the scene (options,
    assets, light, ground), the kinematic tree of bodies, then the mimic joints, the position
    servos and the IMU sensors."""
    cfg = RobotConfig() if cfg is None else cfg
    params = nao.load_parameters()
    root = ET.Element("mujoco", model="nao_h25_v5")
    world = _add_scene(root, cfg)
    _add_robot(world, params, cfg)
    _add_servos_and_sensors(root, cfg)
    return ET.tostring(root, encoding="unicode")


def _add_scene(root: ET.Element, cfg: RobotConfig) -> ET.Element:
    """Compiler, options, visual, assets and the world body with light and ground; returns the
    world body."""
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(
        root,
        "option",
        timestep=f"{cfg.physics_dt:.9g}",
        integrator=cfg.integrator,
        cone="pyramidal",
    )
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth="1280", offheight="720")
    ET.SubElement(visual, "headlight", ambient="0.4 0.4 0.4", diffuse="0.6 0.6 0.6")

    asset = ET.SubElement(root, "asset")
    ET.SubElement(
        asset, "texture", name="grid", type="2d", builtin="checker", width="256", height="256",
        rgb1="0.55 0.6 0.65", rgb2="0.45 0.5 0.55",
    )
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="8 8", reflectance="0")

    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", pos="0 0 3", dir="0 0 -1", directional="true")
    ground_attrs = {
        "name": GROUND_GEOM,
        "contype": "1",
        "conaffinity": "2",
        "condim": str(cfg.contact_condim),
        "friction": _fmt([cfg.friction, cfg.torsional_friction, 0.0001]),
        "material": "grid",
    }
    ET.SubElement(world, "geom", type="plane", size="0 0 0.05", **ground_attrs)
    if cfg.ground == "uneven":
        xs, ys, heights = ground_cells(cfg)
        half = cfg.ground_cell_size / 2
        attrs = {k: v for k, v in ground_attrs.items() if k not in ("name", "material")}
        for i, y in enumerate(ys):
            for j, x in enumerate(xs):
                h = heights[i, j]
                if h <= 0.0:
                    continue
                shade = 0.45 + 8.0 * h
                ET.SubElement(  # static world geoms: cheaper than a body of 600 geoms
                    world, "geom", name=f"step_{i}_{j}", type="box",
                    size=_fmt([half, half, h / 2]), pos=_fmt([x, y, h / 2]),
                    rgba=f"{shade:.3f} {shade:.3f} {shade + 0.05:.3f} 1", **attrs,
                )
    return world


def _add_robot(world: ET.Element, params: dict, cfg: RobotConfig) -> None:
    """The torso (free joint, IMU sites) and every link as a body with its hinge joint."""
    prims = {
        k: v for k, v in params["suggested_collision_primitives"].items() if isinstance(v, dict)
    }
    links = params["links"]
    bodies: dict[str, ET.Element] = {}
    torso_link = links[0]
    torso = ET.SubElement(world, "body", name=torso_link["name"], pos=_fmt([0, 0, 0.4]))
    ET.SubElement(torso, "freejoint", name="root")
    _add_inertial(torso, torso_link, payload=cfg.payload_kg)
    _visual_primitive(torso, "torso", prims)
    imu = nao.IMU_ACCELEROMETER_IN_TORSO
    ET.SubElement(torso, "site", name="imu", pos=_fmt(imu), size="0.006", group="2")
    ET.SubElement(
        torso, "site", name="imu_gyro", pos=_fmt(nao.IMU_GYROMETER_IN_TORSO), size="0.004",
        group="2",
    )
    bodies[torso_link["name"]] = torso

    for link in links[1:]:
        joint = link["joint"]
        parent = bodies[link["parent"]]
        body = ET.SubElement(parent, "body", name=link["name"], pos=_fmt(joint["origin_xyz"]))
        if any(abs(v) > 0 for v in joint["origin_rpy"]):
            body.set("euler", _fmt(joint["origin_rpy"]))
        _add_inertial(body, link)
        ET.SubElement(
            body,
            "joint",
            name=joint["name"],
            type="hinge",
            axis=_fmt(joint["axis"]),
            range=_fmt(joint["range"]),
            armature=f"{joint_armature(joint['name'], cfg):.9g}",
        )
        if not _visual_primitive(body, link["name"], prims):
            ET.SubElement(
                body, "geom", type="sphere", size="0.015", pos=_fmt(link["com"]),
                contype="0", conaffinity="0", group="1", rgba=_RGBA["joint"],
            )
        for side, ankle in nao.ANKLE_LINK.items():
            if link["name"] == ankle:
                _foot(body, side, cfg)
        bodies[link["name"]] = body


def _add_servos_and_sensors(root: ET.Element, cfg: RobotConfig) -> None:
    """The mimic-joint equalities, one position servo per actuated joint, the IMU sensors."""
    equality = ET.SubElement(root, "equality")
    for slave, (master, mult, offset) in nao.MIMIC_JOINTS.items():
        ET.SubElement(
            equality, "joint", name=f"mimic_{slave}", joint1=slave, joint2=master,
            polycoef=_fmt([offset, mult, 0, 0, 0]), solref="0.005 1",
        )

    actuator = ET.SubElement(root, "actuator")
    for name in actuated_joints():
        lo, hi = nao.JOINT_LIMITS[name]
        tau = joint_torque_limit(name, cfg)
        ET.SubElement(
            actuator, "position", name=name, joint=name, kp=f"{cfg.servo_kp:.9g}",
            kv=f"{cfg.servo_kv:.9g}", ctrlrange=_fmt([lo, hi]), forcerange=_fmt([-tau, tau]),
        )

    sensor = ET.SubElement(root, "sensor")
    ET.SubElement(sensor, "accelerometer", name="imu_acc", site="imu")
    ET.SubElement(sensor, "gyro", name="imu_gyro", site="imu_gyro")
    ET.SubElement(sensor, "framequat", name="imu_quat", objtype="site", objname="imu")


def load_model(cfg: RobotConfig | None = None) -> mujoco.MjModel:
    """Compile :func:`build_mjcf`."""
    cfg = RobotConfig() if cfg is None else cfg
    return mujoco.MjModel.from_xml_string(build_mjcf(cfg))
