"""``zmpwalk lola-sim``: the MuJoCo NAO served as a LoLA robot on a Unix socket.

The simulator speaking LoLA lives with the simulator: it drives :class:`MujocoNao` and speaks
the wire format of :mod:`zmpwalk.lola.protocol`; the LoLA backend (:mod:`zmpwalk.lola`) imports
nothing of it.

The same wire format as the NAO v6 (``docs/reference/lola-protocol.md``): one 896-byte
msgpack sensor frame per 12 ms (13 keys, LoLA's 25-joint order, FSR in kilograms, the
accelerometer with LoLA's raw sign, i.e. the negated specific force; gyroscope as the IMU frame's
rates; Angles = torso roll and pitch), one actuator frame back. What it models and what not:

- ``Position`` drives the simulated servos (``MujocoNao.command``: range and rate limits,
  ``RHipYawPitch`` follows ``LHipYawPitch``); ``Stiffness`` scales each servo's position gain
  ``kp`` (stiffness 0: limp, the motor's damping stays); other keys (LEDs, Sonar) are accepted
  and ignored;
- a missing key keeps its last value and a late or missing reply keeps the last command, as
  teams observe LoLA to do (unconfirmed for the real LoLA);
- ``Current`` is reported as 0 and ``Temperature`` 30 C, ``Status`` 0, ``Sonar`` 2.55 m: not
  modelled; ``Battery`` is ``--battery`` (charge), discharging at 1.5 A; ``Touch`` is 0 except
  the chest button during ``--press-chest-at T`` (0.3 s from simulated time T);
- pacing: real time (a frame every 12 ms of wall clock; a reply that has not arrived by the next
  frame is late, the frame goes out anyway) or ``lockstep`` (the next frame only after a reply:
  as fast as the client, for tests and fast runs);
- one client at a time; when it disconnects the robot keeps its last command and the server waits
  for the next client (in real time the physics keeps running meanwhile).
"""

from __future__ import annotations

import json
import os
import select
import socket
import time
from pathlib import Path

import msgpack
import numpy as np

from zmpwalk.config import Config
from zmpwalk.config.lola import PERIOD
from zmpwalk.lola.frames import G, roll_pitch
from zmpwalk.lola.protocol import (
    LOLA_JOINTS,
    N_LOLA,
    TOUCH_NAMES,
    LolaProtocolError,
    LolaSensors,
    decode_actuators,
    encode_sensors,
    to_lola_joints,
    to_project_joints,
)
from zmpwalk.nao import description as nao

__all__ = ["LolaSimServer"]

CHEST_PRESS_S = 0.3  # [s] how long a --press-chest-at press lasts
ROBOT_CONFIG = ("ZMPWALKLOLASIM000001", "6.0.0", "ZMPWALKLOLASIMHEAD01", "6.0.0")
_PROJECT = {n: i for i, n in enumerate(nao.JOINT_NAMES)}


class LolaSimServer:
    """A simulated NAO v6 behind a LoLA socket at ``path``.

    Args:
        cfg: configuration of the simulated robot and its sensors, designed for 12 ms
            (:func:`zmpwalk.engine.period.retime`); ``cfg.robot.control_dt`` must be 0.012.
        path: the Unix socket to listen on (replaced if it exists as a socket).
        lockstep: advance one frame per received reply instead of real time.
        battery: the reported battery charge (0-1).
        chest_press_at: press the chest button at this simulated time [s] for 0.3 s (to
            rehearse the stop).
        posture: the joint angles (26,) the simulated robot starts in (``zmpwalk lola-sim``:
            the walk's start stance, :func:`zmpwalk.engine.stance.standing_posture`); default
            the crouch with the CoM at ``model.com_height``.
    """

    def __init__(self, cfg: Config, path: str, lockstep: bool = False, battery: float = 1.0,
                 chest_press_at: float | None = None, posture=None):  # fmt: skip
        from zmpwalk.nao.posture import crouch_posture
        from zmpwalk.sim.mujoco.robot import MujocoNao

        if abs(cfg.robot.control_dt - PERIOD) > 1e-12:
            raise ValueError(f"lola-sim runs at LoLA's 12 ms: robot.control_dt must be 0.012, "
                             f"got {cfg.robot.control_dt}")  # fmt: skip
        if not 0.0 <= battery <= 1.0:
            raise ValueError(f"--battery must be within 0..1, got {battery}")
        self.cfg, self.path, self.lockstep, self.battery = cfg, str(path), lockstep, battery
        self.chest_press_at = chest_press_at
        q0 = crouch_posture(cfg.model.com_height) if posture is None else np.array(posture)
        self.robot = MujocoNao(cfg.robot, cfg.sensors, posture=q0)
        self._stiffness = np.ones(N_LOLA)
        self._position = to_lola_joints(q0)
        self.stats = {
            "mode": "lockstep" if lockstep else "realtime", "frames_sent": 0,
            "frame_bytes": [], "replies": 0, "late_frames": 0, "bad_replies": 0, "clients": 0,
            "max_overrun_ms": 0.0, "sim_fell": False, "sim_fall_time_s": None,
        }  # fmt: skip
        self._stop = False

    # ------------------------------------------------------------------ frames
    def sensor_frame(self) -> LolaSensors:
        """The current state as LoLA would report it (raw units and signs)."""
        f = self.robot.read()
        roll, pitch = roll_pitch(f.imu_rot)
        touch = np.zeros(len(TOUCH_NAMES))
        at = self.chest_press_at
        if at is not None and at <= self.robot.time < at + CHEST_PRESS_S:
            touch[0] = 1.0  # ChestBoard/Button
        return LolaSensors(
            position=to_lola_joints(f.q),
            stiffness=self._stiffness.copy(),
            current=np.zeros(N_LOLA),
            temperature=np.full(N_LOLA, 30.0),
            status=np.zeros(N_LOLA, dtype=int),
            accelerometer=-np.asarray(f.imu_acc),
            gyroscope=np.asarray(f.imu_gyro),
            angles=np.array([roll, pitch]),
            fsr=np.concatenate([f.fsr_left, f.fsr_right]) / G,
            touch=touch,
            sonar=np.array([2.55, 2.55]),
            battery=np.array([self.battery, 0.0, -1.5, 30.0]),
            robot_config=ROBOT_CONFIG,
        )

    def _apply(self, message: dict) -> None:
        position, stiffness = decode_actuators(message)
        if position is not None:
            if not np.all(np.isfinite(position)):
                raise LolaProtocolError("Position must be finite")
            self._position = position
        if stiffness is not None:
            self._stiffness = np.clip(stiffness, 0.0, 1.0)
        q = self.robot.targets
        for i, name in enumerate(LOLA_JOINTS):
            q[_PROJECT[name]] = self._position[i]
        q[_PROJECT["RHipYawPitch"]] = q[_PROJECT["LHipYawPitch"]]
        self.robot.command(q)
        self.robot.set_stiffness(to_project_joints(self._stiffness))

    def _step(self) -> None:
        self.robot.step()
        if self.robot.fallen and not self.stats["sim_fell"]:
            self.stats["sim_fell"] = True
            self.stats["sim_fall_time_s"] = self.robot.fall_time

    def _send(self, conn: socket.socket) -> None:
        data = encode_sensors(self.sensor_frame())
        conn.sendall(data)
        self.stats["frames_sent"] += 1
        if len(data) not in self.stats["frame_bytes"]:
            self.stats["frame_bytes"].append(len(data))

    # ------------------------------------------------------------------ serving
    def serve(self, clients: int | None = None, duration: float | None = None,
              stats_path: str | None = None) -> dict:  # fmt: skip
        """Serve until ``clients`` clients have come and gone, ``duration`` simulated seconds
        have passed, or :meth:`stop` / Ctrl-C; returns (and writes to ``stats_path``) the
        statistics."""
        p = Path(self.path)
        if p.exists() or p.is_symlink():
            if not p.is_socket():
                raise ValueError(f"--socket {self.path!r} exists and is not a socket")
            p.unlink()
        listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        listener.bind(self.path)
        listener.listen(1)
        try:
            while not self._stop and (clients is None or self.stats["clients"] < clients):
                if duration is not None and self.robot.time >= duration:
                    break
                conn = self._accept(listener, duration)
                if conn is None:
                    continue
                self.stats["clients"] += 1
                with conn:
                    self._session(conn, duration)
        except KeyboardInterrupt:
            pass
        finally:
            listener.close()
            if os.path.exists(self.path):
                os.unlink(self.path)
            self.stats["sim_time_s"] = self.robot.time
            self.robot.close()
            if stats_path:
                Path(stats_path).write_text(json.dumps(self.stats, indent=2) + "\n")
        return self.stats

    def stop(self) -> None:
        self._stop = True

    def _accept(self, listener: socket.socket, duration: float | None) -> socket.socket | None:
        """The next client; in real time the physics keeps running (last command) meanwhile."""
        period = self.cfg.robot.control_dt
        next_tick = time.monotonic() + period
        while not self._stop:
            timeout = None if self.lockstep else max(0.0, next_tick - time.monotonic())
            ready, _, _ = select.select([listener], [], [], 0.2 if timeout is None else timeout)
            if ready:
                conn, _ = listener.accept()
                return conn
            if not self.lockstep:
                self._step()
                next_tick += period
                if duration is not None and self.robot.time >= duration:
                    return None
        return None

    def _session(self, conn: socket.socket, duration: float | None) -> None:
        """Frames to one client until it disconnects."""
        unpacker = msgpack.Unpacker(raw=False)
        period = self.cfg.robot.control_dt
        next_tick = time.monotonic()
        while not self._stop:
            if duration is not None and self.robot.time >= duration:
                return
            try:
                self._send(conn)
            except OSError:
                return
            next_tick += period
            replied = False
            while True:  # replies until the next tick (real time) or the first one (lockstep)
                # past the tick (e.g. this process was not scheduled): still take what has arrived
                timeout = None if self.lockstep else max(0.0, next_tick - time.monotonic())
                ready, _, _ = select.select([conn], [], [], timeout)
                if not ready:
                    break
                chunk = conn.recv(65536)
                if not chunk:
                    return  # client gone: keep the last command, wait for the next client
                unpacker.feed(chunk)
                for message in unpacker:
                    try:
                        self._apply(message)
                        self.stats["replies"] += 1
                        replied = True
                    except LolaProtocolError:
                        self.stats["bad_replies"] += 1
                if replied and self.lockstep:
                    break
            if not replied:
                self.stats["late_frames"] += 1
            self._step()
            if not self.lockstep:
                overrun = (time.monotonic() - next_tick) * 1e3
                self.stats["max_overrun_ms"] = max(self.stats["max_overrun_ms"], overrun)
                if overrun > period * 1e3:  # far behind (e.g. the machine is loaded): catch up
                    next_tick = time.monotonic()
