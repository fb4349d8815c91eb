"""A campaign folder in the viewer: the push-survival map, each run clickable into its replay.

``zmpwalk sweep`` keeps one row per run (``results.parquet``) and no walk log (each run walks
in a temporary folder). A run's row holds what it ran (``run_spec``: the full configuration
and the push), and a walk is deterministic, so clicking a run on the map walks it again in the
simulator into ``DIR/replays/<run_key>/`` (once; later clicks read that folder) and replays
it; a run folder already there (a log kept by other means) is replayed as it is.

The map (:class:`CampaignView`): one polar disc per controller (rows) and gait phase
(columns), as in ``push_survival.png``: angle = push direction (0 deg = forward, +x),
radius = push size; one sphere per run, green if it stood, red if it fell, grey for an error;
runs at the same push (seeds) are stacked upwards.
"""

from __future__ import annotations

import json
import math
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from zmpwalk.view.data import RunFolderError, is_run_dir, load_run

__all__ = ["Campaign", "CampaignView", "load_campaign", "replay_dir"]

DISC_M = 0.5  # radius of the largest push on a disc [m]
GAP_M = 0.35  # between discs [m]
_COLOURS = {"stood": (40, 170, 60), "fell": (210, 40, 40), "error": (140, 140, 140)}


@dataclass
class Campaign:
    path: Path
    table: object  # pandas.DataFrame, one row per run
    size: str  # the push-size column


def load_campaign(path: str | Path) -> Campaign:
    """The sweep table of ``path`` (``RunFolderError`` if it has no push runs)."""
    from zmpwalk.campaign.store import read_results

    path = Path(path)
    try:
        if (path / "results.parquet").is_file():  # a finished table kept as one file
            import pandas as pd

            table = pd.read_parquet(path / "results.parquet")
        else:
            table = read_results(path)
    except (OSError, ValueError) as exc:
        raise RunFolderError(f"CAMPAIGN_DIR {str(path)!r}: cannot read its results ({exc})"
                             ) from None  # fmt: skip
    if table.empty:
        raise RunFolderError(f"CAMPAIGN_DIR {str(path)!r} holds no finished run yet")
    size = next((c for c in ("push.impulse_ns", "push.force_n") if c in table), None)
    if size is None or "push.direction_deg" not in table or "run_spec" not in table:
        raise RunFolderError(f"CAMPAIGN_DIR {str(path)!r}: its runs have no push axes "
                             "(direction and impulse or force): no survival map to show")
    return Campaign(path, table.reset_index(drop=True), size)


def replay_dir(campaign: Campaign, key: str) -> Path:
    return campaign.path / "replays" / str(key)


def _status(row) -> str:
    error = row.get("error")
    if isinstance(error, str) and error:
        return "error"
    return "fell" if bool(row.get("fell")) else "stood"


def walk_again(campaign: Campaign, row) -> Path:
    """The run of ``row`` walked again (its ``run_spec``) into :func:`replay_dir`."""
    from zmpwalk.config import config_from_mapping
    from zmpwalk.engine.run import run_walk
    from zmpwalk.sim.mujoco.disturbances import Push

    out = replay_dir(campaign, row["run_key"])
    if is_run_dir(out):
        return out
    spec = json.loads(row["run_spec"])
    cfg = config_from_mapping(spec["config"])
    pushes = []
    if spec.get("push"):
        p = spec["push"]
        duration = math.inf if p["duration_s"] in (None, "inf") else float(p["duration_s"])
        pushes.append(Push(float(p["start_s"]), duration, tuple(p["force_n"])))
    run_walk(cfg, out, pushes=pushes, progress=False, plots=False, overwrite=True)
    return out


class CampaignView:
    """The survival map of a campaign in ``server``; a click replays the run."""

    def __init__(self, server, campaign: Campaign):
        self.server, self.campaign = server, campaign
        self.replay = None
        self._busy = threading.Lock()
        self._show_map()

    def _groups(self):
        t = self.campaign.table
        ctrl = t["controller"].fillna(t.get("engine.controller")) if "controller" in t \
            else t.get("engine.controller")  # fmt: skip
        ctrl = ctrl.fillna("?").astype(str) if ctrl is not None else ["?"] * len(t)
        phase = t["push.phase"].astype(str) if "push.phase" in t else \
            t["push_start_s"].map(lambda v: f"t {v:g} s")  # fmt: skip
        return list(ctrl), list(phase)

    def _show_map(self) -> None:
        server, t = self.server, self.campaign.table
        server.scene.reset()
        server.gui.reset()
        server.scene.set_up_direction("+z")
        server.scene.world_axes.visible = False
        ctrl, phase = self._groups()
        controllers = sorted(set(ctrl))
        phases = list(dict.fromkeys(phase))
        sizes = t[self.campaign.size].astype(float).to_numpy()
        scale = DISC_M / max(float(np.nanmax(sizes)), 1e-9)
        pitch = 2 * DISC_M + GAP_M
        stacks: dict[tuple, int] = {}
        stood = 0
        for i, row in t.iterrows():
            r = controllers.index(ctrl[i])
            c = phases.index(phase[i])
            centre = np.array([-r * pitch, c * pitch])
            theta = math.radians(float(row["push.direction_deg"]))
            key = (r, c, float(row["push.direction_deg"]), sizes[i])
            level = stacks.get(key, 0)
            stacks[key] = level + 1
            status = _status(row)
            stood += status == "stood"
            pos = (centre[0] + sizes[i] * scale * math.cos(theta),
                   centre[1] + sizes[i] * scale * math.sin(theta), 0.012 + 0.022 * level)
            node = server.scene.add_icosphere(f"/map/run_{i}", radius=0.01,
                                              color=_COLOURS[status], position=pos)  # fmt: skip
            node.on_click(lambda _, i=i: self.open_run(i))
        for r, name in enumerate(controllers):
            for c, ph in enumerate(phases):
                centre = (-r * pitch, c * pitch, 0.0)
                ring = np.array([[DISC_M * math.cos(a), DISC_M * math.sin(a), 0.0]
                                 for a in np.linspace(0, 2 * math.pi, 65)]) + centre
                server.scene.add_line_segments(
                    f"/map/ring_{r}_{c}", np.stack([ring[:-1], ring[1:]], 1).astype(np.float32),
                    (120, 120, 120), thickness=0.003)  # fmt: skip
                server.scene.add_label(f"/map/label_{r}_{c}", f"{name}, {ph}",
                                       position=(centre[0] + DISC_M + 0.08, centre[1], 0.0))
        rows, cols = len(controllers), len(phases)
        mid = (-(rows - 1) * pitch / 2, (cols - 1) * pitch / 2)
        server.initial_camera.position = (mid[0] - 0.2, mid[1], 1.2 + 0.7 * max(rows, cols))
        server.initial_camera.look_at = (mid[0], mid[1], 0.0)
        size = self.campaign.size.removeprefix("push.")
        gui = server.gui
        gui.add_markdown(
            f"**{self.campaign.path.name}**: {len(t)} runs, {stood} stood "
            f"({100.0 * stood / len(t):.1f} %).\n\nOne disc per controller and phase: angle = "
            f"push direction (forward = +x), radius = push {size}; green stood, red fell, grey "
            "error; seeds stacked. **Click a run to replay it** (walked again from its row, "
            "the sweep keeps no logs; needs the simulator).")  # fmt: skip
        self.status = gui.add_markdown("")

    def open_run(self, i: int) -> None:
        if not self._busy.acquire(blocking=False):
            return
        try:
            row = self.campaign.table.iloc[i]
            self.status.content = f"walking run {row['run_key']} again..."
            try:
                folder = walk_again(self.campaign, row)
                run = load_run(folder)
            except (ImportError, OSError, ValueError, RunFolderError) as exc:
                self.status.content = f"cannot replay run {row['run_key']}: {exc}"
                return
            self._show_replay(run, row)
        finally:
            self._busy.release()

    def _show_replay(self, run, row) -> None:
        from zmpwalk.view.replay import Replay

        self.close()
        self.server.scene.reset()
        self.server.gui.reset()
        back = self.server.gui.add_button("back to the survival map")
        back.on_click(lambda _: self._back())
        title = (f"run {row['run_key']}: push {row[self.campaign.size]:g} at "
                 f"{row['push.direction_deg']:g} deg, {_status(row)}")  # fmt: skip
        self.replay = Replay(self.server, run, title=title)

    def _back(self) -> None:
        self.close()
        self._show_map()

    def close(self) -> None:
        if self.replay is not None:
            self.replay.close()
            self.replay = None
