"""Pushes on the simulated NAO's torso: :mod:`zmpwalk.nao.disturbances` (backend-free, so the
engine and the CLI name a push without loading the simulator), named here too."""

from zmpwalk.nao.disturbances import MAX_PUSH_FORCE_N, Push, constant_push, parse_push

__all__ = ["Push", "constant_push", "parse_push", "MAX_PUSH_FORCE_N"]
