"""The live view's hooks in the run harnesses: every tick reaches the view, after its truth."""

from __future__ import annotations

import math

from zmpwalk.config import config_from_mapping
from zmpwalk.engine.run import run_walk
from zmpwalk.engine.stand import run_stand


class _View:
    def __init__(self):
        self.records, self.frames = [], []

    def publish(self, record):
        self.records.append(record)

    def publish_frame(self, frame, truth=None):
        self.frames.append((frame, truth))


def test_a_walk_hands_every_tick_to_the_view_with_its_truth(tmp_path):
    view = _View()
    cfg = config_from_mapping({"engine": {"steps": 2}})
    m = run_walk(cfg, tmp_path / "w", progress=False, plots=False, view=view)
    assert len(view.records) == m["ticks"] > 0
    assert all(math.isfinite(r.zmp_true_x) for r in view.records)  # published after add_truth
    assert [r.t for r in view.records] == sorted(r.t for r in view.records)


def test_a_stand_hands_every_frame_to_the_view(tmp_path):
    view = _View()
    cfg = config_from_mapping({})
    m = run_stand(cfg, tmp_path / "s", 0.2, progress=False, view=view)
    assert len(view.frames) == m["ticks"] == 20
    assert all(truth is not None for _, truth in view.frames)
