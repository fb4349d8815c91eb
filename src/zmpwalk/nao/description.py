"""NAO H25 V5 constants: THE one place where zmpwalk reads ``nao_parameters.json``.

Every number comes from ``zmpwalk/nao/data/nao_parameters.json`` (NAO H25 V5 from the
ros-naoqi URDF ``NaoH25V50``; SI units; inertia about the link CoM; see its ``sources``).
Frames: x forward, y left, z up; at zero posture every joint frame is parallel to the torso
frame. Positions are in metres, angles in radians, masses in kg.

Module constants (all derived once, at import):

- ``JOINT_NAMES``: the 26 joints in the parameters' link order.
- ``LEG_JOINTS``: ``{"left": (6 names), "right": (6 names)}``, hip yaw-pitch first, ankle roll last.
- ``ARM_JOINTS``, ``HEAD_JOINTS``: the same for arms (6 per side, H25) and head.
- ``JOINT_LIMITS``: name -> (lo, hi) [rad]; ``VELOCITY_LIMITS``, ``EFFORT_LIMITS``.
- ``KINEMATIC_CONSTANTS``: the Aldebaran/Kofinas link lengths (``ThighLength``, ...) [m].
- ``SOLE_SIZE``: (length, width) of the sole rectangle [m].
- ``SOLE_FRAME_IN_ANKLE``: the URDF sole frame (``l_sole``/``r_sole``) in the ankle-roll link
  frame: straight below the ankle by FootHeight.
- ``SOLE_OFFSET_IN_ANKLE``: ``{"left": xyz, "right": xyz}``, the *centre* of the sole rectangle in
  the ankle-roll link frame (0.0315, +-0.006, -0.04511); zmpwalk's foot frames sit there.
- ``SOLE_RECTANGLE``: ``{"left": (x_min, x_max, y_min, y_max), ...}`` in the URDF sole frame.
- ``FSR_NAMES`` / ``FSR_POSITIONS``: per side, 4 FSRs in the order front-left, front-right,
  rear-left, rear-right; positions (4, 3) in the ankle-roll link frame.
- ``TOTAL_MASS``: sum of the link masses (5.3054 kg).
- ``LINK_OF_JOINT`` / ``ANKLE_LINK``: the child link of each joint; the ankle-roll links.
"""

from __future__ import annotations

import functools
import json
from importlib import resources
from types import MappingProxyType
from typing import Any

import numpy as np

__all__ = [
    "load_parameters",
    "JOINT_NAMES",
    "LEG_JOINTS",
    "ARM_JOINTS",
    "HEAD_JOINTS",
    "JOINT_LIMITS",
    "VELOCITY_LIMITS",
    "EFFORT_LIMITS",
    "KINEMATIC_CONSTANTS",
    "SOLE_SIZE",
    "SOLE_FRAME_IN_ANKLE",
    "SOLE_OFFSET_IN_ANKLE",
    "SOLE_RECTANGLE",
    "FSR_NAMES",
    "FSR_POSITIONS",
    "TOTAL_MASS",
    "LINK_OF_JOINT",
    "ANKLE_LINK",
    "MIMIC_JOINTS",
    "TORSO_HEIGHT_AT_ZERO_POSTURE",
    "IMU_ACCELEROMETER_IN_TORSO",
    "IMU_GYROMETER_IN_TORSO",
    "MOTOR_OF_JOINT",
]

SIDES = ("left", "right")


@functools.cache
def _load_frozen() -> str:
    return resources.files("zmpwalk.nao").joinpath("data/nao_parameters.json").read_text()


def load_parameters() -> dict[str, Any]:
    """The parsed ``nao_parameters.json`` (a fresh copy each call; the file is read once)."""
    return json.loads(_load_frozen())


_P = load_parameters()
_LINKS = _P["links"]

JOINT_NAMES: tuple[str, ...] = tuple(ln["joint"]["name"] for ln in _LINKS if ln["joint"])

LINK_OF_JOINT: MappingProxyType = MappingProxyType(
    {ln["joint"]["name"]: ln["name"] for ln in _LINKS if ln["joint"]}
)

_LEG_SUFFIXES = ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")
_ARM_SUFFIXES = ("ShoulderPitch", "ShoulderRoll", "ElbowYaw", "ElbowRoll", "WristYaw", "Hand")

LEG_JOINTS: MappingProxyType = MappingProxyType(
    {"left": tuple("L" + s for s in _LEG_SUFFIXES), "right": tuple("R" + s for s in _LEG_SUFFIXES)}
)
ARM_JOINTS: MappingProxyType = MappingProxyType(
    {"left": tuple("L" + s for s in _ARM_SUFFIXES), "right": tuple("R" + s for s in _ARM_SUFFIXES)}
)
HEAD_JOINTS: tuple[str, ...] = ("HeadYaw", "HeadPitch")

JOINT_INDEX: MappingProxyType = MappingProxyType({n: i for i, n in enumerate(JOINT_NAMES)})
"""Joint name -> index in :data:`JOINT_NAMES` (the order of every 26-vector of joint angles)."""
LEG_INDEX: MappingProxyType = MappingProxyType(
    {side: np.array([JOINT_INDEX[n] for n in names]) for side, names in LEG_JOINTS.items()}
)
"""Side -> indices (6,) of that leg's joints, :data:`LEG_JOINTS` order (read-only arrays)."""
for _idx in LEG_INDEX.values():
    _idx.flags.writeable = False

_JOINTS = [ln["joint"] for ln in _LINKS if ln["joint"]]
JOINT_LIMITS: MappingProxyType = MappingProxyType(
    {j["name"]: (float(j["range"][0]), float(j["range"][1])) for j in _JOINTS}
)
VELOCITY_LIMITS: MappingProxyType = MappingProxyType(
    {j["name"]: float(j["velocity_limit"]) for j in _JOINTS}
)
EFFORT_LIMITS: MappingProxyType = MappingProxyType(
    {j["name"]: float(j["effort_limit"]) for j in _JOINTS}
)
MIMIC_JOINTS: MappingProxyType = MappingProxyType(
    {
        j["name"]: (
            j["mimic"]["joint"], float(j["mimic"]["multiplier"]), float(j["mimic"]["offset"])
        )
        for j in _JOINTS
        if j.get("mimic")
    }
)
"""Joint -> (driving joint, multiplier, offset): RHipYawPitch = LHipYawPitch (one motor)."""

KINEMATIC_CONSTANTS: MappingProxyType = MappingProxyType(
    {
        k: float(v)
        for k, v in _P["kinematic_constants"].items()
        if not k.startswith("_") and isinstance(v, (int, float))
    }
)
TORSO_HEIGHT_AT_ZERO_POSTURE: float = KINEMATIC_CONSTANTS["torso_origin_height_at_zero_posture"]

_SOLE = _P["sole"]
SOLE_SIZE: tuple[float, float] = (float(_SOLE["length"]), float(_SOLE["width"]))
SOLE_RECTANGLE: MappingProxyType = MappingProxyType(
    {s: tuple(float(_SOLE[s][k]) for k in ("x_min", "x_max", "y_min", "y_max")) for s in SIDES}
)
_FOOT_HEIGHT = KINEMATIC_CONSTANTS["FootHeight"]
SOLE_FRAME_IN_ANKLE: np.ndarray = np.array([0.0, 0.0, -_FOOT_HEIGHT])
SOLE_FRAME_IN_ANKLE.setflags(write=False)


def _sole_centre(side: str) -> np.ndarray:
    x0, x1, y0, y1 = SOLE_RECTANGLE[side]
    c = np.array([(x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.0]) + SOLE_FRAME_IN_ANKLE
    c.setflags(write=False)
    return c


SOLE_OFFSET_IN_ANKLE: MappingProxyType = MappingProxyType({s: _sole_centre(s) for s in SIDES})

FSR_NAMES: MappingProxyType = MappingProxyType(
    {
        "left": ("LFsrFL", "LFsrFR", "LFsrRL", "LFsrRR"),
        "right": ("RFsrFL", "RFsrFR", "RFsrRL", "RFsrRR"),
    }
)


def _fsr_positions(side: str) -> np.ndarray:
    a = np.array([_P["fsr"][n]["xyz_in_ankle_frame"] for n in FSR_NAMES[side]], dtype=float)
    a.setflags(write=False)
    return a


FSR_POSITIONS: MappingProxyType = MappingProxyType({s: _fsr_positions(s) for s in SIDES})

ANKLE_LINK: MappingProxyType = MappingProxyType(
    {"left": LINK_OF_JOINT["LAnkleRoll"], "right": LINK_OF_JOINT["RAnkleRoll"]}
)

TOTAL_MASS: float = float(sum(ln["mass"] for ln in _LINKS))

IMU_ACCELEROMETER_IN_TORSO: tuple[float, ...] = tuple(_P["imu"]["accelerometer_xyz_in_torso"])
IMU_GYROMETER_IN_TORSO: tuple[float, ...] = tuple(_P["imu"]["gyrometer_xyz_in_torso"])


def _motor_of_joint() -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for key, m in _P["motors"].items():
        if key.startswith("_"):
            continue
        parts = key.split("_")
        info = {
            "gear_ratio": float(parts[-1]),
            "no_load_speed": float(m["no_load_speed"]),
            "stall_torque": float(m["stall_torque"]),
            "nominal_torque": float(m["nominal_torque"]),
            "motor": parts[1],
        }
        for suffix in m["joints"]:
            for name in (suffix, "L" + suffix, "R" + suffix):
                if name in LINK_OF_JOINT:
                    out[name] = info
    return out


MOTOR_OF_JOINT: MappingProxyType = MappingProxyType(_motor_of_joint())
"""Joint -> motor data of the Aldebaran V3.x motor table (``gear_ratio``, ``stall_torque``,
``nominal_torque``, ``no_load_speed``, ``motor`` type). Wrist yaw and hand are not in the table."""
