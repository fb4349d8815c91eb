"""A fake LoLA robot for the tests: a Unix-socket server written from the protocol notes
(``docs/reference/lola-protocol.md``) with plain ``msgpack``, independent of
``zmpwalk.lola`` (no import from it) and of ``zmpwalk lola-sim``.

Its "servos" are perfect: the measured Position is the last commanded one (LoLA's 25 joints);
FSRs carry ``weight_kg`` spread over the 8 cells; the torso is upright unless ``angles`` says
otherwise. Hooks let a test change a frame (``on_frame(n, frame_dict)``) and stop answering.
A test waits for what the server saw with :meth:`FakeLola.wait_for` (woken at every frame sent
and every reply received, bounded by a timeout), never on a sleep.
"""

from __future__ import annotations

import socket
import threading
import time

import msgpack

# the notes' joint order, written out here independently of zmpwalk.lola.protocol
NOTES_JOINTS = (
    "HeadYaw", "HeadPitch", "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll",
    "LWristYaw", "LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch",
    "LAnkleRoll", "RHipRoll", "RHipPitch", "RKneePitch", "RAnklePitch", "RAnkleRoll",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw", "LHand", "RHand",
)  # fmt: skip
NOTES_KEYS = {
    "Position": 25, "Stiffness": 25, "Current": 25, "Temperature": 25, "Status": 25,
    "Accelerometer": 3, "Gyroscope": 3, "Angles": 2, "FSR": 8, "Touch": 14, "Sonar": 2,
    "Battery": 4, "RobotConfig": 4,
}  # fmt: skip


def standing_positions() -> list[float]:
    """A plausible crouch in the notes' order (rad)."""
    q = dict.fromkeys(NOTES_JOINTS, 0.0)
    q.update(LShoulderPitch=1.57, RShoulderPitch=1.57, LShoulderRoll=0.15, RShoulderRoll=-0.15,
             LElbowRoll=-0.05, RElbowRoll=0.05)  # fmt: skip
    for side in "LR":
        q[f"{side}HipPitch"], q[f"{side}KneePitch"], q[f"{side}AnklePitch"] = -0.4, 0.8, -0.4
    return [q[n] for n in NOTES_JOINTS]


class FakeLola:
    """Serve one client at ``path``.

    Args:
        lockstep: next frame only after a reply (else a frame every ``period`` seconds).
        battery: reported charge; status: the 25 Status values; stiffness: reported at start.
        close_after: close the connection after this many frames.
        on_frame: ``f(n, frame) -> None`` may edit the frame dict before it is sent.
    """

    def __init__(self, path, *, lockstep=True, period=0.012, battery=0.9, status=None,
                 stiffness=0.0, weight_kg=5.3, close_after=None, on_frame=None):  # fmt: skip
        self.path = str(path)
        self.lockstep, self.period = lockstep, period
        self.battery, self.status = battery, status or [0] * 25
        self.stiffness = [stiffness] * 25
        self.position = standing_positions()
        self.weight_kg = weight_kg
        self.close_after, self.on_frame = close_after, on_frame
        self.sent: list[bytes] = []
        self.replies: list[dict] = []
        self.reply_frame: list[int] = []  # the frame count when each reply arrived
        self.error: BaseException | None = None
        self._listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._listener.bind(self.path)
        self._listener.listen(1)
        self._stop = False
        self._stopped = threading.Event()  # close(): wakes the real-time pacing at once
        self._cond = threading.Condition()  # notified at every frame sent and reply received
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def frame(self, n: int) -> dict:
        w = self.weight_kg / 8.0
        f = {
            "Position": list(self.position), "Stiffness": list(self.stiffness),
            "Current": [0.1] * 25, "Temperature": [35.0] * 25, "Status": list(self.status),
            "Accelerometer": [0.0, 0.0, -9.81], "Gyroscope": [0.0, 0.0, 0.0],
            "Angles": [0.0, 0.0], "FSR": [w] * 8, "Touch": [0.0] * 14, "Sonar": [0.5, 0.6],
            "Battery": [self.battery, 0.0, -1.2, 31.0],
            "RobotConfig": ["P0000074A05S94700036", "6.0.0", "P0000073A05S94700012", "6.0.0"],
        }  # fmt: skip
        if self.on_frame is not None:
            self.on_frame(n, f)
        return f

    def _apply(self, msg: dict) -> None:
        with self._cond:
            self.replies.append(msg)
            self.reply_frame.append(len(self.sent))
            if "Position" in msg:
                self.position = list(msg["Position"])
            if "Stiffness" in msg:
                self.stiffness = list(msg["Stiffness"])
            self._cond.notify_all()

    def wait_for(self, predicate, timeout: float = 5.0) -> bool:
        """Wait until ``predicate()`` is true, re-checked at every frame sent and every reply
        received, for at most ``timeout`` seconds; whether it became true."""
        with self._cond:
            return self._cond.wait_for(predicate, timeout)

    def _run(self) -> None:
        try:
            self._listener.settimeout(0.05)
            deadline = time.monotonic() + 20.0
            while True:
                try:
                    conn, _ = self._listener.accept()
                    break
                except TimeoutError:
                    if self._stop or time.monotonic() > deadline:
                        return
            conn.settimeout(0.005)
            unpacker = msgpack.Unpacker(raw=False)
            with conn:
                t_next = time.monotonic()
                while not self._stop:
                    if self.close_after is not None and len(self.sent) >= self.close_after:
                        return
                    data = msgpack.packb(self.frame(len(self.sent)), use_single_float=True)
                    conn.sendall(data)
                    with self._cond:
                        self.sent.append(data)
                        self._cond.notify_all()
                    t_next += self.period
                    got = False
                    while not self._stop:
                        if not self.lockstep and time.monotonic() >= t_next:
                            break
                        try:
                            chunk = conn.recv(65536)
                        except TimeoutError:
                            continue
                        if not chunk:
                            return
                        unpacker.feed(chunk)
                        for msg in unpacker:
                            self._apply(msg)
                            got = True
                        if got and self.lockstep:
                            break
                    if not self.lockstep:  # the robot's 12 ms clock (close() interrupts it)
                        self._stopped.wait(max(0.0, t_next - time.monotonic()))
        except BaseException as exc:  # noqa: BLE001 - reported to the test
            self.error = exc
        finally:
            self._listener.close()

    def close(self) -> None:
        self._stop = True
        self._stopped.set()
        with self._cond:
            self._cond.notify_all()
        self._thread.join(timeout=5.0)
