"""The replay of one run: the scene at a chosen time, the controls, the curves and the metrics.

:class:`Replay` puts a :class:`~zmpwalk.view.data.RunData` in a viser server: a time slider,
play/pause and speed; the Figs. 11-13 curves (ZMP x, ZMP y: reference, true and estimated; the
bias estimate against the injected bias) with a cursor at the replayed time; the metrics
summary. Moving the slider (or playing) draws the scene at that tick (:meth:`Replay.show`).
"""

from __future__ import annotations

import threading
import time

import numpy as np

from zmpwalk.view.data import RunData
from zmpwalk.view.scene import MARKER_STYLE, WalkScene

__all__ = ["Replay", "CURVES", "SPEEDS", "TRAIL_S", "metrics_markdown"]

TRAIL_S = 2.0  # how far back the markers' trails reach [s]
SPEEDS = ("0.1", "0.25", "0.5", "1", "2", "4")
FRAME_S = 1.0 / 30.0  # playback frame period [s]
CURSOR_S = 0.15  # the curves' cursor is moved at most this often while playing [s]
MAX_POINTS = 1500  # points per curve sent to the page (decimated above)

# title -> ((column, label, colour), ...) [m]
CURVES = {
    "ZMP x [m]": (("zmp_ref_x", "reference", "#28aa3c"), ("zmp_true_x", "true", "#dc2828"),
                  ("zmp_est_x", "estimated", "#285ae6")),
    "ZMP y [m]": (("zmp_ref_y", "reference", "#28aa3c"), ("zmp_true_y", "true", "#dc2828"),
                  ("zmp_est_y", "estimated", "#285ae6")),
    "ZMP bias [m]": (("bias_est_x", "estimate x", "#285ae6"), ("bias_est_y", "estimate y",
                     "#e68c14"), ("bias_true_x", "injected x", "#7896e6"),
                     ("bias_true_y", "injected y", "#f0b464")),
}  # fmt: skip


def _fmt(value, scale=1.0, digits=1, unit="") -> str:
    if value is None:
        return "n/a"
    try:
        return f"{float(value) * scale:.{digits}f}{unit}"
    except (TypeError, ValueError):
        return str(value)


def metrics_markdown(m: dict) -> str:
    """The run's metrics summary as a Markdown table."""
    rmse = m.get("zmp_rmse_m") or {}
    bias = m.get("bias_estimate_m") or {}
    cmd = m.get("commanded") or {}
    rows = [
        ("outcome", f"{m.get('outcome', 'n/a')}"
         + (f" at {_fmt(m.get('fall_time_s'), digits=2)} s" if m.get("fell") else "")),
        ("robot", f"{m.get('robot', 'sim')}, {m.get('controller', '?')}, "
                  f"{m.get('sensors', '?')} sensors, {m.get('terrain', '?')}"),
        ("command", f"vx {_fmt(cmd.get('vx'), digits=3)} m/s, vy {_fmt(cmd.get('vy'), digits=3)}"
                    f" m/s, wz {_fmt(cmd.get('wz'), digits=3)} rad/s"),
        ("steps", f"{m.get('steps_completed', '?')} / {m.get('steps_planned', '?')}"),
        ("distance", _fmt(m.get("distance_m"), digits=3, unit=" m")),
        ("ZMP RMSE", f"x {_fmt(rmse.get('x'), 1e3)} mm, y {_fmt(rmse.get('y'), 1e3)} mm"),
        ("max ZMP error", _fmt(m.get("zmp_max_error_m"), 1e3, unit=" mm")),
        ("outside support", _fmt(m.get("zmp_outside_support_fraction"), 100, unit=" %")),
        ("bias estimate", f"x {_fmt(bias.get('x'), 1e3, 2)} mm, y {_fmt(bias.get('y'), 1e3, 2)}"
                          " mm"),
        ("real time", f"x{_fmt(m.get('realtime_factor'))}"),
        ("pushes", ", ".join(f"{_fmt(p.get('start_s'), digits=2)} s "
                             f"({_fmt(p['force_n'][0], digits=0)}, "
                             f"{_fmt(p['force_n'][1], digits=0)}) N"
                             for p in m.get("pushes") or []) or "none"),
    ]  # fmt: skip
    return "| | |\n|---|---|\n" + "\n".join(f"| {k} | {v} |" for k, v in rows)


def legend_html() -> str:
    items = "".join(
        f'<span style="color:rgb{colour};font-size:1.3em">&#9679;</span> {label} &nbsp;'
        for label, colour, _ in MARKER_STYLE.values()
    )
    return (f'<div style="font-size:0.8em;padding:0 0.5em">{items}<span style="color:#e61e8c">'
            "&#10140;</span> push</div>")  # fmt: skip


class _Curve:
    """One uPlot chart with a cursor: a series drawn only across the replayed tick."""

    def __init__(self, gui, title: str, t: np.ndarray, series: list[tuple[np.ndarray, str, str]]):
        step = max(1, int(np.ceil(len(t) / MAX_POINTS)))
        self.t = np.asarray(t[::step], dtype=float)
        self.values = [np.asarray(v[::step], dtype=float) for v, _, _ in series]
        finite = np.concatenate([v[np.isfinite(v)] for v in self.values] or [np.zeros(1)])
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
        pad = 0.05 * (hi - lo) if hi > lo else 0.01
        self.lo, self.hi = lo - pad, hi + pad
        self.cursor = np.full(len(self.t), np.nan)
        self.index = -1
        import viser.uplot as up

        specs = [up.Series(label="t [s]")]
        specs += [up.Series(label=label, stroke=colour, width=1.5) for _, label, colour in series]
        specs.append(up.Series(label="now", stroke="#000000", width=1.0, points={"show": False}))
        self.handle = gui.add_uplot(
            data=self._data(), series=tuple(specs), title=title, aspect=1.8,
            scales={"x": {"time": False}, "y": {"range": [self.lo, self.hi]}},
            legend={"show": True, "live": False},
        )  # fmt: skip

    def _data(self) -> tuple[np.ndarray, ...]:
        return (self.t, *self.values, self.cursor)

    def move(self, t: float) -> None:
        i = int(np.clip(np.searchsorted(self.t, t), 0, max(len(self.t) - 2, 0)))
        if i == self.index or len(self.t) < 2:
            return
        self.cursor[:] = np.nan
        self.cursor[i], self.cursor[i + 1] = self.lo, self.hi
        self.index = i
        self.handle.data = self._data()


class Replay:
    """A run replayed in ``server``; :meth:`show` draws one tick, :meth:`play` starts."""

    def __init__(self, server, run: RunData, title: str | None = None, scene: WalkScene | None
                 = None, gui_root=None):  # fmt: skip
        self.server, self.run = server, run
        self.scene = scene or WalkScene(server)
        self.index = -1
        self._playing = threading.Event()
        self._stop = threading.Event()
        self._last_cursor = 0.0
        self._lock = threading.Lock()
        gui = server.gui if gui_root is None else gui_root
        name = title or run.path.name
        gui.add_markdown(f"**{name}** · {run.n} ticks, {run.t[-1] - run.t[0]:.2f} s")
        self.slider = gui.add_slider("time [s]", min=float(run.t[0]), max=float(run.t[-1]),
                                     step=run.ts, initial_value=float(run.t[0]))  # fmt: skip
        self.play_button = gui.add_button("play", icon=None)
        self.speed = gui.add_dropdown("speed", SPEEDS, initial_value="1")
        gui.add_html(legend_html())
        self.curves = []
        with gui.add_folder("curves (Figs. 11-13)"):
            for title_, cols in CURVES.items():
                series = [(run.columns.get(c, np.full(run.n, np.nan)), label, colour)
                          for c, label, colour in cols]  # fmt: skip
                self.curves.append(_Curve(gui, title_, run.t, series))
        with gui.add_folder("metrics", expand_by_default=False):
            gui.add_markdown(metrics_markdown(run.metrics))
        self.slider.on_update(lambda _: self.show_time(self.slider.value))
        self.play_button.on_click(lambda _: self.toggle())
        x, y, _ = run.torso_pos[0]
        server.initial_camera.position = (x + 0.5, y - 0.75, 0.45)
        server.initial_camera.look_at = (x + 0.05, y, 0.18)
        self.show(0, cursor=True)
        self._thread = threading.Thread(target=self._loop, name="zmpwalk-replay", daemon=True)
        self._thread.start()

    def state(self, i: int) -> dict:
        """What :meth:`show` draws at tick ``i``."""
        run = self.run
        k0 = run.index_at(run.t[i] - TRAIL_S)
        t = float(run.t[i])
        return {
            "torso_pos": run.torso_pos[i], "torso_rpy": run.torso_rpy[i], "q": run.q[i],
            "contact": run.contact[i],
            "markers": {name: m[i] for name, m in run.markers.items()},
            "trails": {name: m[k0:i + 1] for name, m in run.markers.items()},
            "pushes": [p["force_n"] for p in run.pushes_at(t)],
        }  # fmt: skip

    def show(self, i: int, cursor: bool = True) -> None:
        with self._lock:
            i = int(np.clip(i, 0, self.run.n - 1))
            if i != self.index:
                self.scene.draw(**self.state(i))
                self.index = i
            if cursor:
                for c in self.curves:
                    c.move(float(self.run.t[i]))

    def show_time(self, t: float) -> None:
        now = time.monotonic()
        cursor = not self._playing.is_set() or now - self._last_cursor >= CURSOR_S
        if cursor:
            self._last_cursor = now
        self.show(self.run.index_at(float(t)), cursor=cursor)

    def toggle(self) -> None:
        if self._playing.is_set():
            self._playing.clear()
            self.play_button.label = "play"
            self.show(self.index, cursor=True)
        else:
            if self.index >= self.run.n - 1:
                self.slider.value = float(self.run.t[0])
            self.play_button.label = "pause"
            self._playing.set()

    def _loop(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            if not self._playing.wait(0.5):
                last = time.monotonic()
                continue
            self._stop.wait(FRAME_S)
            now = time.monotonic()
            t = self.slider.value + (now - last) * float(self.speed.value)
            last = now
            if t >= self.run.t[-1]:
                t = float(self.run.t[-1])
                self.toggle()
            self.slider.value = round(t / self.run.ts) * self.run.ts

    def close(self) -> None:
        self._stop.set()
        self._playing.set()
