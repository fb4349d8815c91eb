"""Controllers of the CoM: preview control with the inverse system (paper section III) and
linear MPC on a Laguerre basis, unconstrained and constrained (section IV), with QP solvers.

Public names are imported lazily from their modules (``from zmpwalk.control import X``).
"""

from __future__ import annotations

from zmpwalk.lazy import lazy_exports

_EXPORTS = {
    "PreviewController": "zmpwalk.control.preview",
    "InverseSystem": "zmpwalk.control.inverse_system",
    "LaguerreBasis": "zmpwalk.control.laguerre",
    "LaguerreMPC": "zmpwalk.control.lmpc",
    "ConstrainedLaguerreMPC": "zmpwalk.control.constrained_lmpc",
    "QPResult": "zmpwalk.control.qp",
    "solve_qp": "zmpwalk.control.qp",
    "PreviewConfig": "zmpwalk.control.config",
    "LMPCConfig": "zmpwalk.control.config",
}

__all__, __getattr__ = lazy_exports(__name__, _EXPORTS)
