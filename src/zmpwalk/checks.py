"""Argument checks shared by the algorithms: a bad value raises ``ValueError`` naming it."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["positive_number"]


def positive_number(name: str, value) -> float:
    """``value`` as a float if it is a finite real number > 0; ``ValueError`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return value
