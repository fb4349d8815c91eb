"""LoLA's wire format: the 896-byte msgpack sensor frame and the actuator frame (NAO v6).

Facts and their sources: ``docs/reference/lola-protocol.md`` (B-Human, Nao Devils, HULKs,
nao_lola, Bembelbots). Summary of what this module encodes:

- one msgpack map per message, no framing; the sensor frame is exactly :data:`FRAME_SIZE` bytes;
- LoLA parses an old msgpack subset only (fixmap/map16, fixstr/str8, fixarray/array16, float32,
  positive fixint): :func:`check_subset` walks a message and rejects anything else, and
  :func:`encode_actuators` / :func:`encode_sensors` produce nothing else (``msgpack`` with
  ``use_single_float=True``, plain Python floats and small ints);
- every 25-array is in :data:`LOLA_JOINTS` order: the project's 26 joints without
  ``RHipYawPitch`` (one motor drives both hip yaw-pitch joints; index 7 is copied to the right
  leg when reading, :func:`to_project_joints`, and the right one is dropped when writing,
  :func:`to_lola_joints`).

Units and signs are converted where the data enter the project (:mod:`zmpwalk.lola.frames`), not
here: this module keeps LoLA's raw values.
"""

from __future__ import annotations

from dataclasses import dataclass

import msgpack
import numpy as np

from zmpwalk.nao import description as nao

__all__ = [
    "FRAME_SIZE",
    "LOLA_JOINTS",
    "SENSOR_KEYS",
    "TOUCH_NAMES",
    "LED_LENGTHS",
    "LolaSensors",
    "LolaProtocolError",
    "decode_sensors",
    "encode_sensors",
    "encode_actuators",
    "decode_actuators",
    "check_subset",
    "to_project_joints",
    "to_lola_joints",
]

FRAME_SIZE = 896

LOLA_JOINTS: tuple[str, ...] = (
    "HeadYaw", "HeadPitch",
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw",
    "LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll",
    "RHipRoll", "RHipPitch", "RKneePitch", "RAnklePitch", "RAnkleRoll",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw", "LHand", "RHand",
)  # fmt: skip
N_LOLA = len(LOLA_JOINTS)

TOUCH_NAMES: tuple[str, ...] = (
    "ChestBoard/Button", "Head/Touch/Front", "Head/Touch/Middle", "Head/Touch/Rear",
    "LFoot/Bumper/Left", "LFoot/Bumper/Right", "LHand/Touch/Back", "LHand/Touch/Left",
    "LHand/Touch/Right", "RFoot/Bumper/Left", "RFoot/Bumper/Right", "RHand/Touch/Back",
    "RHand/Touch/Left", "RHand/Touch/Right",
)  # fmt: skip

SENSOR_KEYS: dict[str, int] = {
    "Position": N_LOLA, "Stiffness": N_LOLA, "Current": N_LOLA, "Temperature": N_LOLA,
    "Status": N_LOLA, "Accelerometer": 3, "Gyroscope": 3, "Angles": 2, "FSR": 8,
    "Touch": len(TOUCH_NAMES), "Sonar": 2, "Battery": 4, "RobotConfig": 4,
}  # fmt: skip
"""Sensor key -> array length (the 13 keys of docs/reference/lola-protocol.md)."""

LED_LENGTHS: dict[str, int] = {
    "Chest": 3, "LFoot": 3, "RFoot": 3, "LEar": 10, "REar": 10, "LEye": 24, "REye": 24,
    "Skull": 12,
}  # fmt: skip

# project index of each LoLA entry, and LoLA index of each project joint (RHipYawPitch -> 7)
_PROJECT_OF_LOLA = np.array([nao.JOINT_NAMES.index(n) for n in LOLA_JOINTS])
_LOLA_OF_PROJECT = np.array(
    [LOLA_JOINTS.index("LHipYawPitch" if n == "RHipYawPitch" else n) for n in nao.JOINT_NAMES]
)


class LolaProtocolError(ValueError):
    """A message that is not a valid LoLA frame (size, encoding, keys or lengths)."""


def to_project_joints(values) -> np.ndarray:
    """(25,) LoLA-order values -> (26,) ``nao.JOINT_NAMES`` order (RHipYawPitch = index 7)."""
    v = np.asarray(values, dtype=float)
    if v.shape != (N_LOLA,):
        raise LolaProtocolError(f"expected {N_LOLA} joint values, got shape {v.shape}")
    return v[_LOLA_OF_PROJECT]


def to_lola_joints(values) -> np.ndarray:
    """(26,) project-order values -> (25,) LoLA order (``RHipYawPitch`` dropped: LoLA drives
    both hip yaw-pitch joints from ``LHipYawPitch``)."""
    v = np.asarray(values, dtype=float)
    if v.shape != (len(nao.JOINT_NAMES),):
        raise LolaProtocolError(f"expected {len(nao.JOINT_NAMES)} joint values, got {v.shape}")
    return v[_PROJECT_OF_LOLA]


@dataclass(frozen=True, slots=True)
class LolaSensors:
    """One sensor frame as LoLA sends it (raw units and signs, LoLA joint order)."""

    position: np.ndarray  # (25,) rad
    stiffness: np.ndarray  # (25,) 0..1
    current: np.ndarray  # (25,) A
    temperature: np.ndarray  # (25,) deg C
    status: np.ndarray  # (25,) int: 0 normal .. 3 critically hot
    accelerometer: np.ndarray  # (3,) m/s^2, raw sign (upright z ~ -9.81)
    gyroscope: np.ndarray  # (3,) rad/s
    angles: np.ndarray  # (2,) torso roll, pitch [rad]
    fsr: np.ndarray  # (8,) left FL FR RL RR, right FL FR RL RR [kg]
    touch: np.ndarray  # (14,) 0/1, TOUCH_NAMES order
    sonar: np.ndarray  # (2,) m
    battery: np.ndarray  # (4,) charge 0-1, status bits, current A, temperature
    robot_config: tuple[str, ...]  # body id, body version, head id, head version


# --------------------------------------------------------------------------------- subset check
def _check(data: bytes, i: int, depth: int) -> int:
    """Check the value starting at ``data[i]``; return the index after it."""
    if depth > 8:
        raise LolaProtocolError("msgpack nesting deeper than 8")
    if i >= len(data):
        raise LolaProtocolError("truncated msgpack message")
    b = data[i]
    if b <= 0x7F:  # positive fixint
        return i + 1
    if 0x80 <= b <= 0x8F or b == 0xDE:  # fixmap / map16
        n, i = (b & 0x0F, i + 1) if b != 0xDE else (int.from_bytes(data[i + 1 : i + 3]), i + 3)
        for _ in range(2 * n):
            i = _check(data, i, depth + 1)
        return i
    if 0x90 <= b <= 0x9F or b == 0xDC:  # fixarray / array16
        n, i = (b & 0x0F, i + 1) if b != 0xDC else (int.from_bytes(data[i + 1 : i + 3]), i + 3)
        for _ in range(n):
            i = _check(data, i, depth + 1)
        return i
    if 0xA0 <= b <= 0xBF:  # fixstr
        return i + 1 + (b & 0x1F)
    if b == 0xD9:  # str8
        return i + 2 + data[i + 1]
    if b == 0xCA:  # float32
        return i + 5
    raise LolaProtocolError(
        f"msgpack type byte 0x{b:02x} at offset {i} is outside the subset LoLA parses "
        "(fixmap/map16, fixstr/str8, fixarray/array16, float32, positive fixint)"
    )


def check_subset(data: bytes) -> None:
    """Raise :class:`LolaProtocolError` unless ``data`` is exactly one msgpack value made of the
    types LoLA parses."""
    end = _check(bytes(data), 0, 0)
    if end != len(data):
        raise LolaProtocolError(f"{len(data) - end} trailing bytes after the msgpack message")


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).ravel()]


# ----------------------------------------------------------------------------- sensor frames
def decode_sensors(data: bytes) -> LolaSensors:
    """Parse one 896-byte sensor frame (keys by name; every key of :data:`SENSOR_KEYS` needed)."""
    if len(data) != FRAME_SIZE:
        raise LolaProtocolError(f"a LoLA sensor frame has {FRAME_SIZE} bytes, got {len(data)}")
    try:
        msg = msgpack.unpackb(data, raw=False)
    except (msgpack.ExtraData, ValueError) as exc:
        raise LolaProtocolError(f"sensor frame is not one msgpack map: {exc}") from None
    if not isinstance(msg, dict):
        raise LolaProtocolError(f"sensor frame is a {type(msg).__name__}, not a map")
    missing = [k for k in SENSOR_KEYS if k not in msg]
    if missing:
        raise LolaProtocolError(f"sensor frame lacks {', '.join(missing)}")
    for key, n in SENSOR_KEYS.items():
        if not isinstance(msg[key], (list, tuple)) or len(msg[key]) != n:
            raise LolaProtocolError(f"sensor key {key} must hold {n} values")

    def arr(key: str) -> np.ndarray:
        a = np.array(msg[key], dtype=float)
        a.setflags(write=False)
        return a

    return LolaSensors(
        position=arr("Position"),
        stiffness=arr("Stiffness"),
        current=arr("Current"),
        temperature=arr("Temperature"),
        status=np.array(msg["Status"], dtype=int),
        accelerometer=arr("Accelerometer"),
        gyroscope=arr("Gyroscope"),
        angles=arr("Angles"),
        fsr=arr("FSR"),
        touch=arr("Touch"),
        sonar=arr("Sonar"),
        battery=arr("Battery"),
        robot_config=tuple(str(s) for s in msg["RobotConfig"]),
    )


def encode_sensors(s: LolaSensors) -> bytes:
    """A sensor frame as LoLA sends it (for simulated and fake robots): float32 arrays, Status
    as positive fixints, RobotConfig strings; 896 bytes with 20-character ids and 5-character
    versions (as the real robot's serials, e.g. ``P0000074A05S94700036``, ``6.0.0``)."""
    status = [int(v) for v in np.asarray(s.status).ravel()]
    if any(not 0 <= v <= 127 for v in status):
        raise LolaProtocolError("Status values must be positive fixints (0..127)")
    msg = {
        "Stiffness": _floats(s.stiffness),
        "Position": _floats(s.position),
        "Temperature": _floats(s.temperature),
        "Current": _floats(s.current),
        "Battery": _floats(s.battery),
        "Accelerometer": _floats(s.accelerometer),
        "Gyroscope": _floats(s.gyroscope),
        "Angles": _floats(s.angles),
        "Sonar": _floats(s.sonar),
        "FSR": _floats(s.fsr),
        "Touch": _floats(s.touch),
        "Status": status,
        "RobotConfig": [str(v) for v in s.robot_config],
    }
    data = msgpack.packb(msg, use_single_float=True)
    if len(data) != FRAME_SIZE:
        raise LolaProtocolError(
            f"encoded sensor frame has {len(data)} bytes, not {FRAME_SIZE} (RobotConfig ids must "
            "have 20 characters and versions 5)"
        )
    return data


# ---------------------------------------------------------------------------- actuator frames
def encode_actuators(
    position, stiffness, leds: dict[str, list[float]] | None = None
) -> bytes:
    """An actuator frame: ``Position`` and ``Stiffness`` (25 each, LoLA order) plus optional LED
    keys (:data:`LED_LENGTHS`), float32 only."""
    pos, stiff = _floats(position), _floats(stiffness)
    if len(pos) != N_LOLA or len(stiff) != N_LOLA:
        raise LolaProtocolError(f"Position and Stiffness need {N_LOLA} values each")
    msg: dict[str, list[float]] = {"Position": pos, "Stiffness": stiff}
    for key, values in (leds or {}).items():
        if LED_LENGTHS.get(key) != len(values):
            raise LolaProtocolError(f"LED key {key!r} needs {LED_LENGTHS.get(key)} values")
        msg[key] = _floats(values)
    return msgpack.packb(msg, use_single_float=True)


def decode_actuators(msg: dict) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(Position, Stiffness)`` (25,) of a decoded actuator map; None for a missing key (LoLA
    keeps its last value, as teams observe)."""
    if not isinstance(msg, dict):
        raise LolaProtocolError(f"actuator frame is a {type(msg).__name__}, not a map")
    out = []
    for key in ("Position", "Stiffness"):
        v = msg.get(key)
        if v is not None and (not isinstance(v, (list, tuple)) or len(v) != N_LOLA):
            raise LolaProtocolError(f"actuator key {key} must hold {N_LOLA} values")
        out.append(None if v is None else np.array(v, dtype=float))
    return out[0], out[1]
