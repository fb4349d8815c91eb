"""benchmarks/push_limits.py: the two ankle-only push bounds against independent computations."""

import importlib.util
import math
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "push_limits.py"
_SPEC = importlib.util.spec_from_file_location("push_limits", _PATH)
push_limits = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(push_limits)

M, G, H, T = 5.3, 9.81, 0.26, 0.1


def _lip_captured(j, d, v, dt=1e-5):
    """Integrate the LIP (CoM ``d`` inside the edge, moving out at ``v``), CoP at the edge, the
    push ``j`` spread over ``T``; captured if the capture point is inside the edge after it."""
    w2 = G / H
    x, xd, t = -d, v, 0.0  # position relative to the edge, outward positive
    while t < T:
        xd += (w2 * x + j / T / M) * dt
        x += xd * dt
        t += dt
    return x + xd / math.sqrt(w2) < 0.0


@pytest.mark.parametrize("d, v", [(0.09, 0.17), (0.11, -0.08), (0.05, 0.0)])
def test_lip_bound_matches_a_direct_integration(d, v):
    j = push_limits.lip_limit(d, v, H, M, G, T)
    assert _lip_captured(0.99 * j, d, v) and not _lip_captured(1.01 * j, d, v)


def test_rigid_bound_of_a_small_lean_is_the_lip_bound():
    """A point mass (no inertia of its own) pushed at its CoM, 1 cm inside the pivot: the rigid
    pendulum is the LIP to first order, and falling over the pivot is leaving capture."""
    d, v = 0.01, 0.0
    rigid = push_limits.rigid_limit(d, v, H, H, M, 0.0, G, T)
    assert rigid == pytest.approx(push_limits.lip_limit(d, v, H, M, G, T), rel=0.02)


def test_pushing_higher_or_a_body_with_inertia_changes_the_rigid_bound_as_physics_says():
    base = push_limits.rigid_limit(0.09, 0.1, H, H, M, 0.0, G, T)
    assert push_limits.rigid_limit(0.09, 0.1, H, H + 0.08, M, 0.0, G, T) < base  # more torque
    assert push_limits.rigid_limit(0.09, 0.1, H, H, M, 0.16, G, T) > base  # more to spin up
