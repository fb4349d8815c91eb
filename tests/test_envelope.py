"""The walking envelope's clip: monotone, direction kept, the fast gait beyond the default."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zmpwalk.config import config_from_mapping
from zmpwalk.engine.run import steered_config
from zmpwalk.gait import GaitConfig
from zmpwalk.gait.envelope import budget, envelope_clip, fast_gait
from zmpwalk.gait.footsteps import command_limits

GAITS = {"default": GaitConfig(), "fast": fast_gait(GaitConfig())}
axis = st.floats(-3.0, 3.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(v=st.tuples(axis, axis, axis), scale=st.floats(1.0, 5.0), gait=st.sampled_from(list(GAITS)))
def test_the_clip_keeps_the_direction_and_a_larger_request_never_gives_less(v, scale, gait):
    cfg = GAITS[gait]
    a = envelope_clip(*v, cfg).applied
    b = envelope_clip(*(scale * c for c in v), cfg).applied
    lim = command_limits(cfg)
    # inside the envelope, on its edge when clipped
    assert budget(cfg, a) <= 1.0 + 1e-9
    assert a[0] <= lim["vx_max"] + 1e-9 and a[0] >= lim["vx_min"] - 1e-9
    assert abs(a[1]) <= lim["vy_max"] + 1e-9 and abs(a[2]) <= lim["wz_max"] + 1e-9
    # the direction of the request (a positive multiple of it)
    n = math.sqrt(sum(c * c for c in v))
    if n > 1e-9:
        k = sum(x * c for x, c in zip(a, v, strict=True)) / (n * n)
        assert k > 0 and all(abs(x - k * c) < 1e-9 for x, c in zip(a, v, strict=True))
    # monotone: along the same direction, at least as much of every axis
    assert all(abs(y) >= abs(x) - 1e-12 for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("speed, lateral, turn, gait, applied", [
    (0.20, 0.0, 0.0, "default", (0.20, 0.0, 0.0)),
    (0.30, 0.0, 0.0, "fast", (0.30, 0.0, 0.0)),
    (0.35, 0.0, 0.0, "fast", (0.30, 0.0, 0.0)),  # beyond: the fast gait's edge, not 0.22
    (0.0, 0.23, 0.0, "fast", (0.0, 0.15, 0.0)),
    (0.0, 0.0, 3.0, "fast", (0.0, 0.0, 1.0)),
])  # fmt: skip
def test_one_command_beyond_the_default_envelope_walks_the_fast_gait(
    speed, lateral, turn, gait, applied
):
    cfg = config_from_mapping({"engine": {"speed": speed, "lateral": lateral, "turn": turn}})
    out, _, warnings = steered_config(cfg, None, None, False)
    assert (out.gait.single_support_s == cfg.gait.fast_single_support_s) == (gait == "fast")
    got = (out.engine.speed, out.engine.lateral, out.engine.turn)
    assert got == pytest.approx(applied)
    assert bool(warnings) == (got != pytest.approx((speed, lateral, turn)))
