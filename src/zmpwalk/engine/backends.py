"""Transitional: the registry of backends is :mod:`zmpwalk.backends` (the engine takes a backend
and imports none). Kept only until the walk's run stops naming it; nothing new imports this."""

from zmpwalk.backends import LolaBackend, SimBackend, parse_robot
from zmpwalk.engine.period import configured

__all__ = ["SimBackend", "LolaBackend", "configured", "parse_robot"]
