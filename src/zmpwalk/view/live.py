"""The live view: a walk (or a stand) streamed to the browser while it runs.

:class:`LivePublisher` serves the replay's scene and curves; the run's loop hands it each
tick's :class:`~zmpwalk.engine.record.TickRecord` with :meth:`LivePublisher.publish`, which only
appends the record to a bounded queue (no lock, no I/O, no waiting). A drawing thread takes the
newest record at most :data:`FRAME_HZ` times a second, and only while a page is connected, and
drops the others: the page gets frames, the loop never waits for it, and a closed or slow
browser costs nothing but frames (viser's per-client send buffer drops a slow client's
backlog). The stand harness, which has no record, hands frames with
:meth:`LivePublisher.publish_frame`.
"""

from __future__ import annotations

import collections
import math
import threading

import numpy as np

from zmpwalk.engine.record import JOINT_COLUMNS, TickRecord
from zmpwalk.view.body import sole_height
from zmpwalk.view.replay import CURVES, TRAIL_S, legend_html
from zmpwalk.view.scene import MARKER_STYLE, WalkScene

__all__ = ["LivePublisher", "FRAME_HZ", "CURVE_HZ", "CURVE_WINDOW_S"]

FRAME_HZ = 20.0  # scene updates sent to the page at most [1/s]
CURVE_HZ = 2.0  # curve updates [1/s]
CURVE_WINDOW_S = 10.0  # the curves show the last seconds [s]
_QUEUE = 4096  # records kept for the trails and curves (older ones are dropped)


def _get(rec, name: str) -> float:
    v = getattr(rec, name, math.nan)
    return float(v) if isinstance(v, (int, float)) else math.nan


def _first(*values: float) -> float:
    return next((v for v in values if math.isfinite(v)), math.nan)


class LivePublisher:
    """A live viewer on ``host:port`` (``port`` 0: any free one; ``PortInUse`` if taken).

    Args:
        cfg: the run's configuration (``model.com_height``/``gravity`` for the capture point,
            ``sensors.min_foot_load`` for the support polygon); None: the defaults.
        pushes: the run's pushes (:class:`~zmpwalk.sim.mujoco.disturbances.Push`), drawn while
            they act.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 8080, cfg=None, pushes=(),
                 title: str = "live walk"):  # fmt: skip
        from zmpwalk.view.server import start_server

        self.server = start_server(host, port)
        self.host = host
        model = getattr(cfg, "model", None)
        self.omega = math.sqrt(getattr(model, "gravity", 9.81) / getattr(model, "com_height", 0.26))
        self.min_load = float(getattr(getattr(cfg, "sensors", None), "min_foot_load", 1.0))
        self.pushes = [(float(p.start), float(p.duration), tuple(p.force)) for p in pushes]
        self.scene = WalkScene(self.server)
        gui = self.server.gui
        gui.add_markdown(f"**{title}** (live; frames are dropped, never ticks)")
        self.status = gui.add_markdown("waiting for the first tick")
        gui.add_html(legend_html())
        self.curves = {}
        with gui.add_folder("curves (Figs. 11-13)"):
            import viser.uplot as up

            for name, cols in CURVES.items():
                series = (up.Series(label="t [s]"),
                          *(up.Series(label=lab, stroke=c, width=1.5) for _, lab, c in cols))
                empty = tuple(np.zeros(2) for _ in range(len(cols) + 1))
                self.curves[name] = (cols, gui.add_uplot(data=empty, series=series, title=name,
                                                         aspect=1.8, scales={"x": {"time": False}}))
        self.server.initial_camera.position = (0.5, -0.75, 0.45)
        self.server.initial_camera.look_at = (0.05, 0.0, 0.18)
        self._queue: collections.deque = collections.deque(maxlen=_QUEUE)
        self._wake = threading.Event()
        self._stop = threading.Event()
        self.published = 0
        self.drawn = 0
        self._thread = threading.Thread(target=self._loop, name="zmpwalk-live", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        from zmpwalk.view.server import url_of

        return url_of(self.server, self.host)

    def publish(self, record) -> None:
        """Hand one tick's record to the viewer; never blocks (the queue drops the oldest)."""
        self._queue.append(record)
        self.published += 1

    def publish_frame(self, frame, truth=None) -> None:
        """Hand one tick of a robot frame (:class:`~zmpwalk.nao.interface.Frame`) and its
        ground truth (or None) to the viewer, for loops without a :class:`TickRecord`."""
        rec = TickRecord(t=float(frame.t), load_left=float(frame.load_left),
                         load_right=float(frame.load_right),
                         **TickRecord.posture(frame.q, frame.imu_rot))  # fmt: skip
        if truth is not None:
            rec.torso_x, rec.torso_y, rec.torso_z = (float(v) for v in truth.torso_pos)
            rec.torso_yaw = math.atan2(truth.torso_rot[1, 0], truth.torso_rot[0, 0])
            rec.zmp_true_x, rec.zmp_true_y = float(truth.zmp[0]), float(truth.zmp[1])
            rec.com_true_x, rec.com_true_y, rec.com_true_z = (float(v) for v in truth.com)
        self.publish(rec)

    def close(self) -> None:
        """Stop drawing and serving."""
        self._stop.set()
        self._wake.set()
        self._thread.join(timeout=2.0)
        self.server.stop()

    # the drawing thread -----------------------------------------------------------------
    def _loop(self) -> None:
        period, curve_period = 1.0 / FRAME_HZ, 1.0 / CURVE_HZ
        next_curve = 0.0
        import time

        while not self._stop.wait(period):
            if not self._queue or not self.server.get_clients():
                continue
            records = list(self._queue)  # a snapshot; the loop goes on appending
            try:
                self._draw(records)
                now = time.monotonic()
                if now >= next_curve:
                    next_curve = now + curve_period
                    self._draw_curves(records)
            except Exception:  # noqa: BLE001 - the viewer must never stop the walk
                continue
            self.drawn += 1

    def _markers(self, recs) -> np.ndarray:
        """(k, 5, 3): the markers of ``recs`` in :data:`MARKER_STYLE` order."""
        out = np.full((len(recs), len(MARKER_STYLE), 3), np.nan)
        t = np.array([r.t for r in recs])
        com = np.array([[_first(_get(r, "com_true_x"), _get(r, "com_est_x")),
                         _first(_get(r, "com_true_y"), _get(r, "com_est_y"))] for r in recs])
        com_z = np.array([_first(_get(r, "com_true_z"), 9.81 / self.omega**2) for r in recs])
        vel = np.gradient(com, t, axis=0) if len(recs) > 2 and np.ptp(t) > 0 else 0 * com
        for k, r in enumerate(recs):
            out[k, 0, :2] = _get(r, "zmp_ref_x"), _get(r, "zmp_ref_y")
            out[k, 1, :2] = _get(r, "zmp_true_x"), _get(r, "zmp_true_y")
            out[k, 2, :2] = _get(r, "zmp_est_x"), _get(r, "zmp_est_y")
        out[:, :3, 2] = 0.0
        out[:, 3, :2], out[:, 3, 2] = com, com_z
        out[:, 4, :2], out[:, 4, 2] = com + vel / self.omega, 0.0
        return out

    def _draw(self, records) -> None:
        rec = records[-1]
        k0 = next((k for k in range(len(records) - 1, -1, -1)
                   if records[k].t < rec.t - TRAIL_S), -1) + 1  # fmt: skip
        recent = records[k0:]
        q = np.array([_get(rec, c) for c in JOINT_COLUMNS])
        if not np.isfinite(q).all():
            return
        rpy = np.array([_first(_get(rec, "imu_roll"), 0.0), _first(_get(rec, "imu_pitch"), 0.0),
                        _first(_get(rec, "torso_yaw"), _get(rec, "odom_yaw"), 0.0)])
        z = _first(_get(rec, "torso_z"), -sole_height(q, rpy))
        pos = np.array([_first(_get(rec, "torso_x"), _get(rec, "odom_x"), 0.0),
                        _first(_get(rec, "torso_y"), _get(rec, "odom_y"), 0.0), z])
        markers = self._markers(recent)
        names = list(MARKER_STYLE)
        t = float(rec.t)
        forces = [f for start, dur, f in self.pushes if start <= t < start + dur]
        self.scene.draw(
            pos, rpy, q, (_get(rec, "load_left") > self.min_load,
                          _get(rec, "load_right") > self.min_load),
            {n: markers[-1, j] for j, n in enumerate(names)},
            {n: markers[:, j] for j, n in enumerate(names)}, forces,
        )  # fmt: skip
        self.status.content = f"t = {t:.2f} s, step {int(_get(rec, 'step'))}"

    def _draw_curves(self, records) -> None:
        t_end = records[-1].t
        recs = [r for r in records if r.t >= t_end - CURVE_WINDOW_S][::2]
        if len(recs) < 2:
            return
        t = np.array([r.t for r in recs])
        for cols, handle in self.curves.values():
            handle.data = (t, *(np.array([_get(r, c) for r in recs]) for c, _, _ in cols))
