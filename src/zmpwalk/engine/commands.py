"""Where walk commands come from while the robot walks: a schedule, a keyboard, anything else.

A :class:`CommandSource` is polled by the run loop once per control tick (``poll(t)``, ``t`` the
walk's time [s]) and returns a new :class:`Velocity`, :data:`STOP` or ``None`` (nothing new). The
run loop hands velocities to :meth:`zmpwalk.engine.walk.WalkEngine.set_command` (clipped to the
envelope with a warning) and ``STOP`` to :meth:`~zmpwalk.engine.walk.WalkEngine.stop` (the walk
ends standing at the next feasible step). A joystick or a network peer is one more class with a
``poll`` method.

- :class:`ScheduleSource`: a CSV schedule (header ``t,vx,vy,wz``; times [s] from the start,
  sorted; ``vx, vy`` [m/s], ``wz`` [rad/s]); the command of a row holds until the next row;
  after the last row the walk stops if that row is ``0,0,0`` and walks on otherwise (until the
  run's maximum duration). Bad input (unknown or missing columns, non-numbers, NaN or infinite
  values, unsorted or negative times) raises ``ValueError`` naming the line, before any walk.
- :class:`KeyboardSource`: fed by the MuJoCo viewer's key callback (:data:`KEY_HELP`).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

__all__ = [
    "Velocity",
    "STOP",
    "CommandSource",
    "ScheduleSource",
    "KeyboardSource",
    "read_schedule",
    "SCHEDULE_COLUMNS",
    "KEY_HELP",
]

SCHEDULE_COLUMNS = ("t", "vx", "vy", "wz")


@dataclasses.dataclass(frozen=True)
class Velocity:
    """A walk command: ``vx``, ``vy`` [m/s], ``wz`` [rad/s] in the robot's walk frame."""

    vx: float
    vy: float
    wz: float

    def __iter__(self):
        return iter((self.vx, self.vy, self.wz))


class _Stop:
    def __repr__(self) -> str:
        return "STOP"


STOP = _Stop()  # end the walk standing at the next feasible step


@runtime_checkable
class CommandSource(Protocol):
    """Anything that can be polled for a new command each control tick."""

    def poll(self, t: float) -> Velocity | _Stop | None:
        """A new command at walk time ``t`` [s], :data:`STOP`, or ``None`` if nothing new."""


def read_schedule(path: str | Path) -> list[tuple[float, Velocity]]:
    """Rows ``(t, Velocity)`` of a CSV schedule, validated (see the module docstring)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ValueError(f"--commands {path}: file not found") from None
    except OSError as exc:
        raise ValueError(f"--commands {path}: cannot read ({exc})") from None
    reader = csv.reader(line for line in text.splitlines() if line.strip())
    header = next(reader, None)
    if header is None:
        raise ValueError(f"--commands {path}: empty file (expected the header t,vx,vy,wz)")
    header = [h.strip() for h in header]
    unknown = [h for h in header if h not in SCHEDULE_COLUMNS]
    missing = [c for c in SCHEDULE_COLUMNS if c not in header]
    if unknown or missing or len(header) != len(set(header)):
        raise ValueError(
            f"--commands {path}: header must be t,vx,vy,wz"
            + (f"; unknown column(s) {', '.join(unknown)}" if unknown else "")
            + (f"; missing {', '.join(missing)}" if missing else "")
        )
    index = {name: header.index(name) for name in SCHEDULE_COLUMNS}
    rows: list[tuple[float, Velocity]] = []
    for line_no, fields in enumerate(reader, start=2):
        if len(fields) != len(header):
            raise ValueError(
                f"--commands {path}, line {line_no}: {len(fields)} values, expected {len(header)}"
            )
        values = {}
        for name, i in index.items():
            try:
                values[name] = float(fields[i])
            except ValueError:
                raise ValueError(
                    f"--commands {path}, line {line_no}: {name} = {fields[i].strip()!r} is not "
                    "a number"
                ) from None
            if not math.isfinite(values[name]):
                raise ValueError(
                    f"--commands {path}, line {line_no}: {name} = {fields[i].strip()} must be "
                    "finite"
                )
        t = values["t"]
        if t < 0:
            raise ValueError(f"--commands {path}, line {line_no}: t = {t} must be >= 0")
        if rows and t <= rows[-1][0]:
            raise ValueError(
                f"--commands {path}, line {line_no}: times must increase (t = {t} after "
                f"{rows[-1][0]})"
            )
        rows.append((t, Velocity(values["vx"], values["vy"], values["wz"])))
    if not rows:
        raise ValueError(f"--commands {path}: no commands after the header")
    return rows


class ScheduleSource:
    """Commands from a time schedule: rows ``(t, Velocity)`` sorted by time (or a CSV path)."""

    def __init__(self, rows: Sequence[tuple[float, Velocity]] | str | Path):
        if isinstance(rows, (str, Path)):
            rows = read_schedule(rows)
        self.rows = [(float(t), Velocity(*v)) for t, v in rows]
        if not self.rows:
            raise ValueError("a schedule needs at least one row")
        times = [t for t, _ in self.rows]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError("schedule times must increase")
        self._next = 0

    @property
    def commands(self) -> list[Velocity]:
        return [v for _, v in self.rows]

    @property
    def end_time(self) -> float:
        return self.rows[-1][0]

    @property
    def stops(self) -> bool:
        """Whether the schedule ends the walk (its last row is 0, 0, 0)."""
        return tuple(self.rows[-1][1]) == (0.0, 0.0, 0.0)

    def poll(self, t: float) -> Velocity | _Stop | None:
        out = None
        while self._next < len(self.rows) and self.rows[self._next][0] <= t + 1e-9:
            out = self.rows[self._next][1]
            self._next += 1
        if out is not None and self._next == len(self.rows) and self.stops:
            return STOP
        return out


KEY_HELP = (
    "viewer keys: Up/Down vx +-0.05 m/s, Left/Right wz +-0.2 rad/s, "
    "',' / '.' vy +-0.05 m/s, Space: zero command, Backspace or S: stop (stand)"
)

# GLFW key codes (what the MuJoCo viewer's key_callback receives)
_KEYS = {
    265: ("vx", 0.05),  # up
    264: ("vx", -0.05),  # down
    263: ("wz", 0.2),  # left
    262: ("wz", -0.2),  # right
    44: ("vy", 0.05),  # ,
    46: ("vy", -0.05),  # .
}
_ZERO_KEY = 32  # space
_STOP_KEYS = (259, 83)  # backspace, S


class KeyboardSource:
    """Commands from key presses (GLFW key codes, as the MuJoCo viewer's ``key_callback`` gives
    them; :data:`KEY_HELP`). Thread-safe: the viewer calls :meth:`key` from its own thread."""

    def __init__(self):
        self._lock = threading.Lock()
        self._command = Velocity(0.0, 0.0, 0.0)
        self._pending: Velocity | _Stop | None = None

    def key(self, keycode: int) -> None:
        """Handle one key press."""
        with self._lock:
            if keycode in _STOP_KEYS:
                self._pending = STOP
                return
            if keycode == _ZERO_KEY:
                self._command = Velocity(0.0, 0.0, 0.0)
            elif keycode in _KEYS:
                axis, step = _KEYS[keycode]
                values = dataclasses.asdict(self._command)
                values[axis] = round(values[axis] + step, 6)
                self._command = Velocity(**values)
            else:
                return
            if self._pending is not STOP:
                self._pending = self._command

    def poll(self, t: float) -> Velocity | _Stop | None:
        with self._lock:
            out, self._pending = self._pending, None
        return out
