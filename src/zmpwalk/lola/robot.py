"""The real NAO v6 behind :class:`~zmpwalk.nao.interface.Robot`: a LoLA client.

LoLA pushes a sensor frame every 12 ms on a Unix socket and expects one actuator frame back
(``docs/reference/lola-protocol.md``). The robot's frames are the clock: :meth:`step` sends
the tick's command and blocks until the next frame arrives, so the walk engine runs at the
robot's pace, not the computer's.

Threads: an I/O thread owns the socket. For every frame it receives it (1) decodes it and
integrates the yaw, (2) checks the chest button and the fall monitor, (3) waits until
``lola.deadline_s`` after the frame's arrival for the engine's command and sends it, or resends
the last command and counts a *missed frame* (Nao Devils' watchdog); frames that queued up
while the process was stalled are answered at once with the last command (``stale_frames``)
so that the engine always works on the newest frame; after
``lola.max_missed_frames`` missed frames in a row (a stalled engine) it sits the robot down and
lets it go limp by itself. Every outgoing target goes through
:func:`zmpwalk.lola.safety.clip_targets` (joint limits and rate limit), whoever produced it.

Modes of the I/O thread: ``command`` (the engine's targets), ``hold`` (after :meth:`stand_up`
until the next :meth:`step`: the stance is held while the engine builds its designs, not counted
as missed), ``sit`` (blend to the sitting posture
at ``lola.sit_stiffness``, then ``limp``: stiffness 0, positions = measured), ``fallen``
(measured positions at ``lola.fall_stiffness``). A chest-button press in ``command`` mode, the
watchdog, or :meth:`close` switch to ``sit``; the engine sees :attr:`stop_reason`.

The chest LED is the status light: green walking, orange a frame was missed in the last second,
yellow sitting down, red fallen, off limp.
"""

from __future__ import annotations

import select
import socket
import threading
import time
from collections.abc import Mapping

import numpy as np

from zmpwalk.config.lola import DEFAULT_SOCKET, PERIOD, LolaConfig
from zmpwalk.lola import safety
from zmpwalk.lola.frames import FrameBuilder
from zmpwalk.lola.protocol import (
    FRAME_SIZE,
    N_LOLA,
    LolaSensors,
    decode_sensors,
    encode_actuators,
    to_lola_joints,
    to_project_joints,
)
from zmpwalk.nao import description as nao
from zmpwalk.nao.interface import JointTargets, Robot, SensorFrame, stiffness_array

__all__ = ["LolaRobot", "LolaConnectionError", "DEFAULT_SOCKET", "PERIOD"]

_JOINT_INDEX = {n: i for i, n in enumerate(nao.JOINT_NAMES)}
_LEDS = {"green": (0.0, 1.0, 0.0), "orange": (1.0, 0.4, 0.0), "yellow": (1.0, 1.0, 0.0),
         "red": (1.0, 0.0, 0.0), "off": (0.0, 0.0, 0.0)}  # fmt: skip


class LolaConnectionError(ConnectionError):
    """LoLA's socket cannot be reached, closed, or stopped sending frames."""


def _connect(path: str, timeout: float) -> socket.socket:
    deadline = time.monotonic() + timeout
    while True:
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.connect(path)
            return sock
        except (FileNotFoundError, ConnectionRefusedError) as exc:
            sock.close()
            if time.monotonic() >= deadline:
                raise LolaConnectionError(
                    f"cannot connect to LoLA at {path!r} ({exc.strerror}) within "
                    f"{timeout:g} s: is LoLA (or zmpwalk lola-sim --socket {path}) running?"
                ) from None
            time.sleep(0.05)


class LolaRobot(Robot):
    """A NAO v6 driven through LoLA at ``path`` (default ``/tmp/robocup``).

    Connecting reads the first frame and runs the start checks
    (:func:`~zmpwalk.lola.safety.preflight`: battery, leg temperatures), raising
    :class:`~zmpwalk.lola.safety.LolaSafetyError` with what to do. Until the first
    :meth:`command` the robot is answered with its own measured angles and stiffness (nothing
    moves). Use :meth:`stand_up` before walking and :meth:`close` (or ``with``) at the end: it
    sits the robot down and lets it go limp.
    """

    has_truth = False
    has_stiffness = True  # LoLA's Stiffness (not documented as a gain: stiffness_is_gain False)

    def __init__(self, path: str = DEFAULT_SOCKET, cfg: LolaConfig | None = None,
                 min_foot_load: float = 1.0):  # fmt: skip
        self.cfg = LolaConfig() if cfg is None else cfg
        if not isinstance(self.cfg, LolaConfig):
            raise ValueError(f"cfg must be a LolaConfig, got {type(self.cfg).__name__}")
        self.path = str(path)
        self._builder = FrameBuilder(PERIOD, self.cfg.fsr_unit, self.cfg.gyro_z_sign,
                                     min_foot_load)  # fmt: skip
        self._max_step = safety.max_steps(self.cfg.max_joint_speed, PERIOD)
        self._fall = safety.FallMonitor(self.cfg.fall_tilt, self.cfg.min_total_load,
                                        self.cfg.lost_load_s, PERIOD)  # fmt: skip
        self._cond = threading.Condition()
        self._sock = _connect(self.path, self.cfg.connect_timeout_s)
        self._sock.settimeout(self.cfg.frame_timeout_s)
        self._n = 0  # frames received
        self._t0_frame = 0
        self._raw: LolaSensors | None = None
        self._yaw = 0.0
        self._frame_cache: tuple[int, SensorFrame] | None = None
        self._pending: tuple[np.ndarray, np.ndarray] | None = None
        self._last_sent: tuple[np.ndarray, np.ndarray] | None = None
        self._mode = "command"
        self._sit: dict | None = None
        self._error: BaseException | None = None
        self._closing = False
        self.stop_reason: str | None = None
        self.sit_reason: str | None = None
        self._fall_time: float | None = None
        self._button_was = False
        self.counters = {"frames": 0, "missed_frames": 0, "longest_missed_run": 0,
                         "frame_gaps": 0, "max_frame_gap_ms": 0.0,
                         "stale_frames": 0}  # fmt: skip
        self._missed_run = 0
        self._last_miss_frame = -(10**9)
        self._last_arrival: float | None = None
        try:
            first = self._receive()
            safety.preflight(first, self.cfg.min_battery, self.cfg.max_leg_status)
        except BaseException:
            self._sock.close()
            raise
        self._accept_frame(first)
        self._target = to_project_joints(first.position)
        self._stiffness = np.array(first.stiffness, dtype=float)
        self._io = threading.Thread(target=self._io_loop, name="lola-io", daemon=True)
        self._io.start()

    # ------------------------------------------------------------------ Robot interface
    @property
    def control_dt(self) -> float:
        return PERIOD

    @property
    def time(self) -> float:
        """Time of the latest frame [s], counted in LoLA frames from the end of
        :meth:`stand_up` (the walk's t = 0), negative before."""
        return (self._n - 1 - self._t0_frame) * PERIOD

    @property
    def fallen(self) -> bool:
        return self._fall_time is not None

    @property
    def fall_time(self) -> float | None:
        return self._fall_time

    @property
    def targets(self) -> np.ndarray:
        return self._target.copy()

    @property
    def battery(self) -> float:
        """Battery charge of the latest frame (0-1)."""
        return float(self._raw.battery[0])

    def read(self) -> SensorFrame:
        """The latest frame (encoders, FSR, IMU) in the project's joints, units and signs."""
        with self._cond:
            self._raise_if_failed()
            n, raw, yaw = self._n, self._raw, self._yaw
            cached = self._frame_cache
        if cached is not None and cached[0] == n:
            return cached[1]
        frame = self._builder.build(raw, (n - 1 - self._t0_frame) * PERIOD, yaw)
        self._frame_cache = (n, frame)
        return frame

    def raw(self) -> LolaSensors:
        """The latest frame as LoLA sent it (battery, touch, temperatures, status, ...)."""
        return self._raw

    def torso_tilt(self) -> float:
        """Angle between the torso's z axis and the vertical, from LoLA's Angles [rad]."""
        roll, pitch = (float(a) for a in self._raw.angles)
        return float(np.arccos(np.clip(np.cos(roll) * np.cos(pitch), -1.0, 1.0)))

    def command(self, targets: JointTargets) -> None:
        """Joint targets (26, or a name -> angle mapping); ``RHipYawPitch`` is ignored (LoLA
        drives it from ``LHipYawPitch``). Sent at the next :meth:`step`, clipped to the limits
        and the rate limit."""
        if isinstance(targets, Mapping):
            new = self._target.copy()
            for name, value in targets.items():
                if name not in _JOINT_INDEX:
                    raise ValueError(f"unknown joint {name!r} (allowed: "
                                     f"{', '.join(nao.JOINT_NAMES)})")  # fmt: skip
                new[_JOINT_INDEX[name]] = float(value)
        else:
            new = np.array(targets, dtype=float)
            if new.shape != (len(nao.JOINT_NAMES),):
                raise ValueError(f"targets must be a mapping or have shape "
                                 f"({len(nao.JOINT_NAMES)},), got {new.shape}")  # fmt: skip
        if not np.all(np.isfinite(new)):
            bad = [nao.JOINT_NAMES[i] for i in np.flatnonzero(~np.isfinite(new))]
            raise ValueError(f"joint targets must be finite (bad: {', '.join(bad)})")
        new[_JOINT_INDEX["RHipYawPitch"]] = new[_JOINT_INDEX["LHipYawPitch"]]
        self._target = new

    @property
    def stiffness(self) -> np.ndarray:
        return to_project_joints(self._stiffness)

    def set_stiffness(self, stiffness) -> None:
        """Stiffness 0-1 per joint (a number, a mapping name -> value or (26,) in
        ``joint_names`` order; :func:`~zmpwalk.nao.interface.stiffness_array`), sent from the
        next step as LoLA's ``Stiffness``."""
        self._stiffness = to_lola_joints(stiffness_array(stiffness, self.stiffness))

    def step(self) -> None:
        """Hand the command to the I/O thread for the current frame; block until the next one."""
        with self._cond:
            self._raise_if_failed()
            if self._mode == "hold":
                self._mode = "command"
            n_read = self._n
            self._pending = (to_lola_joints(self._target), self._stiffness.copy())
            self._cond.notify_all()
            ok = self._cond.wait_for(
                lambda: self._n > n_read or self._error is not None,
                timeout=self.cfg.frame_timeout_s + 0.1,
            )
            self._raise_if_failed()
            if not ok:
                raise LolaConnectionError(
                    f"no LoLA frame for {self.cfg.frame_timeout_s:g} s after frame {n_read}"
                )

    # ------------------------------------------------------------------ start and stop
    def stand_up(self, posture: np.ndarray, duration: float | None = None) -> None:
        """Blend from the measured posture to ``posture`` (26,) (cosine, ``lola.start_blend_s``)
        while the stiffness ramps linearly from the measured one to ``lola.stiffness``."""
        duration = self.cfg.start_blend_s if duration is None else float(duration)
        goal = np.array(posture, dtype=float)
        start = self.read().q.copy()
        s0 = to_project_joints(self._raw.stiffness)
        n = max(1, int(round(duration / PERIOD)))
        for i in range(1, n + 1):
            if self.stop_reason is not None or self.fallen:
                return
            self.command(safety.cosine_blend(start, goal, i / n))
            self.set_stiffness(s0 + (self.cfg.stiffness - s0) * (i / n))
            self.step()
        with self._cond:
            self._t0_frame = self._n - 1
            if self._mode == "command":  # hold the stance (not a miss) until the next step()
                self._mode = "hold"

    def sit_down(self, reason: str = "sit down requested") -> None:
        """Ask the I/O thread to sit the robot down and go limp (returns at once)."""
        with self._cond:
            self._start_sit(reason)

    def close(self) -> None:
        """Sit down and go limp (unless fallen or already limp), then disconnect."""
        if getattr(self, "_io", None) is None:
            return
        if self._io.is_alive():
            with self._cond:
                if self._mode in ("command", "hold"):
                    self._start_sit("end of run", stop=False)
                self._cond.wait_for(
                    lambda: self._mode in ("limp", "fallen") or self._error is not None,
                    timeout=self.cfg.sit_blend_s + 1.0,
                )
                if self._mode == "fallen":  # protective stiffness while falling, limp at the end
                    self._mode = "limp"
                n_limp = self._n + 2  # at least one limp command sent before leaving
                self._cond.wait_for(
                    lambda: self._n >= n_limp or self._error is not None,
                    timeout=self.cfg.frame_timeout_s,
                )
                self._closing = True
            self._io.join(timeout=self.cfg.frame_timeout_s + 0.5)
        self._sock.close()
        self._io = None

    def __enter__(self) -> LolaRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def report(self) -> dict:
        """What the backend counted (for metrics.json): frames, missed frames, stop reason."""
        return {
            **self.counters,
            "socket": self.path,
            "stop_reason": self.stop_reason,
            "sit_reason": self.sit_reason,
            "fall_reason": self._fall.reason,
            "battery_at_end": float(self._raw.battery[0]),
            "robot_config": list(self._raw.robot_config),
        }

    # ------------------------------------------------------------------ I/O thread
    def _raise_if_failed(self) -> None:
        if self._error is not None:
            raise self._error

    def _receive(self) -> LolaSensors:
        buf = bytearray()
        try:
            while len(buf) < FRAME_SIZE:
                chunk = self._sock.recv(FRAME_SIZE - len(buf))
                if not chunk:
                    raise LolaConnectionError(
                        f"LoLA closed the connection after {self._n} frames"
                    )
                buf += chunk
        except TimeoutError:
            raise LolaConnectionError(
                f"no LoLA frame for {self.cfg.frame_timeout_s:g} s after frame {self._n}"
            ) from None
        except OSError as exc:
            if isinstance(exc, LolaConnectionError):
                raise
            raise LolaConnectionError(f"LoLA connection lost: {exc}") from None
        return decode_sensors(bytes(buf))

    def _accept_frame(self, raw: LolaSensors) -> None:
        """Book-keeping of a new frame (under the lock): counters, yaw, button, fall."""
        now = time.monotonic()
        if self._last_arrival is not None:
            gap = (now - self._last_arrival) * 1e3
            self.counters["max_frame_gap_ms"] = max(self.counters["max_frame_gap_ms"], gap)
            if gap > 1.1 * PERIOD * 1e3:
                self.counters["frame_gaps"] += 1
        self._last_arrival = now
        self._yaw = self._builder.integrate(raw)
        self._raw = raw
        self._n += 1
        self.counters["frames"] = self._n
        pressed = bool(raw.touch[0] > 0.5)
        active = self._mode in ("command", "hold")
        if pressed and not self._button_was and self.cfg.chest_button and active:
            self._start_sit("chest button pressed")
        self._button_was = pressed
        roll, pitch = (float(a) for a in raw.angles)
        load = float(raw.fsr.sum()) * self._builder.fsr_scale
        if self._fall_time is None and self._fall.update(roll, pitch, load):
            self._fall_time = self.time
            self._mode = "fallen"
            self.stop_reason = self.stop_reason or f"fall detected: {self._fall.reason}"

    def _start_sit(self, reason: str, stop: bool = True) -> None:
        if self._mode not in ("command", "hold"):
            return
        if stop:
            self.stop_reason = self.stop_reason or reason
        self.sit_reason = reason
        start = self._last_sent[0] if self._last_sent is not None else self._raw.position
        self._sit = {"start": np.array(start), "frame": self._n,
                     "frames": max(1, int(round(self.cfg.sit_blend_s / PERIOD)))}  # fmt: skip
        self._mode = "sit"
        self._cond.notify_all()

    def _io_loop(self) -> None:
        try:
            while True:
                arrival = time.monotonic()
                with self._cond:
                    position, stiffness, light = self._answer(arrival)
                self._send(position, stiffness, light)
                raw = self._receive()
                while self._frame_waiting():  # behind (a stall): answer stale frames at once
                    with self._cond:
                        self._accept_frame(raw)
                        self.counters["stale_frames"] += 1
                        position, stiffness, light = self._answer_stale()
                    self._send(position, stiffness, light)
                    raw = self._receive()
                with self._cond:
                    self._accept_frame(raw)
                    self._cond.notify_all()
                    if self._closing:
                        return
        except BaseException as exc:  # noqa: BLE001 - handed to the engine thread
            with self._cond:
                self._error = exc if isinstance(exc, Exception) else LolaConnectionError(str(exc))
                self._cond.notify_all()

    def _frame_waiting(self) -> bool:
        """A whole next frame is already in the socket (the client fell behind LoLA)."""
        if not select.select([self._sock], [], [], 0.0)[0]:
            return False
        try:
            return len(self._sock.recv(FRAME_SIZE, socket.MSG_PEEK)) == FRAME_SIZE
        except OSError:
            return False

    def _answer_stale(self) -> tuple[np.ndarray, np.ndarray, str]:
        """A frame the engine will never see: in ``command`` mode the last command again (not a
        watchdog miss: the engine gets the newest frame instead), else the mode's own answer."""
        if self._mode == "command":
            measured = np.asarray(self._raw.position, dtype=float)
            position, stiffness = self._last_sent or (measured, self._raw.stiffness)
            return position, stiffness, "orange"
        return self._answer(time.monotonic())

    def _answer(self, arrival: float) -> tuple[np.ndarray, np.ndarray, str]:
        """The actuator command for the current frame (under the lock)."""
        measured = np.asarray(self._raw.position, dtype=float)
        if self._mode == "command":
            deadline = arrival + self.cfg.deadline_s
            self._cond.wait_for(
                lambda: self._pending is not None or self._mode != "command",
                timeout=max(0.0, deadline - time.monotonic()),
            )
        if self._mode == "command":
            if self._pending is not None:
                position, stiffness = self._pending
                self._pending = None
                self._missed_run = 0
            else:
                self._count_miss()
                position, stiffness = self._last_sent or (measured, self._raw.stiffness)
            if self._mode == "command":
                recent = self._n - self._last_miss_frame < round(1.0 / PERIOD)
                return position, stiffness, "orange" if recent else "green"
        if self._mode == "hold":
            position, stiffness = self._last_sent or (measured, self._raw.stiffness)
            return position, stiffness, "green"
        if self._mode == "fallen":
            legs, arms = self.cfg.fall_stiffness
            return measured, np.where(safety.LEG_MASK, legs, arms), "red"
        if self._mode == "sit":
            sit = self._sit
            s = (self._n - sit["frame"]) / sit["frames"]
            goal = np.where(safety.LEG_MASK, safety.SIT_POSTURE, sit["start"])
            if s < 1.0:
                stiff = np.full(N_LOLA, self.cfg.sit_stiffness)
                return safety.cosine_blend(sit["start"], goal, s), stiff, "yellow"
            self._mode = "limp"
            self._cond.notify_all()
        return measured, np.zeros(N_LOLA), "off"

    def _count_miss(self) -> None:
        self.counters["missed_frames"] += 1
        self._missed_run += 1
        self._last_miss_frame = self._n
        self.counters["longest_missed_run"] = max(
            self.counters["longest_missed_run"], self._missed_run
        )
        if self._missed_run >= self.cfg.max_missed_frames:
            self._start_sit(
                f"watchdog: {self._missed_run} frames in a row without a command from the "
                "controller (it stalled); sitting down"
            )

    def _send(self, position: np.ndarray, stiffness: np.ndarray, light: str) -> None:
        limp = not np.any(stiffness > 0.0)
        previous = None if (limp or self._last_sent is None) else self._last_sent[0]
        if previous is None and not limp:
            previous = np.asarray(self._raw.position, dtype=float)
        position = safety.clip_targets(position, previous, self._max_step)
        stiffness = np.clip(np.asarray(stiffness, dtype=float), 0.0, 1.0)
        data = encode_actuators(position, stiffness, {"Chest": list(_LEDS[light])})
        try:
            self._sock.sendall(data)
        except OSError as exc:
            raise LolaConnectionError(f"LoLA connection lost while sending: {exc}") from None
        self._last_sent = (position, stiffness)
