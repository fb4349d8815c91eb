"""The walk engine's tick: one pass of its stages, in order, each handing a typed record on."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from zmpwalk.balance.layer import BalanceDecision
from zmpwalk.config import config_from_mapping
from zmpwalk.engine import stages
from zmpwalk.engine.stages import STAGES, Command, Estimate, Feet, Posture, Reference, Sensed


@pytest.fixture
def engine():
    from zmpwalk.backends import SimBackend
    from zmpwalk.engine.walk import WalkEngine, standing_posture

    cfg = config_from_mapping({"engine": {"steps": 3}})
    backend = SimBackend()
    q0 = standing_posture(cfg, backend.base_posture(cfg))
    robot = backend.open(cfg, q0, ())
    try:
        yield WalkEngine(cfg, robot, q0)
    finally:
        robot.close()


def test_a_tick_runs_its_stages_once_each_in_order(engine):
    called = []
    for name in STAGES:
        method = getattr(engine, f"_{name}")

        def spy(*args, _name=name, _method=method, **kwargs):
            called.append(_name)
            return _method(*args, **kwargs)

        setattr(engine, f"_{name}", spy)
    for k in range(60):  # through the start and into the first single support
        called.clear()
        engine.tick()
        assert called == list(STAGES), k


def test_each_stage_hands_on_a_typed_record(engine):
    engine.stage_trace = []
    for _ in range(60):
        engine.tick()
    types = (Sensed, Estimate, Reference, Command, BalanceDecision, Feet, Posture, np.ndarray)
    for outputs in engine.stage_trace:
        assert len(outputs) == len(STAGES)
        for out, kind in zip(outputs, types, strict=True):
            assert isinstance(out, kind)
    last = engine.stage_trace[-1]
    assert last[2].k == engine.k - 1 and last[7].shape == (26,)


def test_the_engine_writes_no_field_of_the_objects_its_stages_belong_to():
    """One way: the engine hands the balance layer, the planner and the estimator their
    inputs through calls; it assigns none of their attributes."""
    source = Path(stages.__file__).with_name("walk.py").read_text()
    writes = re.findall(r"self\.(balance|planner|estimator|controller|repetitive)\.\w+\s*=[^=]",
                        source)  # fmt: skip
    assert not writes
