"""Simulators: the model-level Cart-and-Table bench and its scenarios, and the MuJoCo NAO.

The MuJoCo backend is the subpackage :mod:`zmpwalk.sim.mujoco` (optional: ``zmpwalk[sim]``).
"""

from zmpwalk.sim.cart_table_sim import (
    CartTableSim,
    Disturbance,
    MeasurementModel,
    SimLog,
    reference_window,
    simulate,
)

__all__ = [
    "CartTableSim",
    "Disturbance",
    "MeasurementModel",
    "SimLog",
    "reference_window",
    "simulate",
]
