"""What one tick of the constrained Laguerre LMPC did, and the counts over a run (eqs. 28-31).

Returned by :class:`zmpwalk.control.constrained_lmpc.ConstrainedLaguerreMPC`
(``last_solution``, ``stats``); the statuses are explained in that module's docstring.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

__all__ = ["LMPCSolution", "LMPCStats"]


class LMPCSolution(NamedTuple):
    """Outcome of one tick of :class:`ConstrainedLaguerreMPC`.

    ``status``: ``"unconstrained"`` (the unconstrained optimum satisfies every row; no QP was
    solved), ``"optimal"`` (exact solver), ``"feasible"`` (penalty method converged),
    ``"fallback_relaxed"`` or ``"fallback_unconstrained"`` (see the module docstring).
    ``qp_status``: the solver's status (``None`` if no QP was solved). ``iterations``: solver
    iterations (0 without a QP). ``active_rows``: indices of the two-sided rows at a bound
    (``0..Np-1`` the long side, ``Np..2Np-1`` the wide side; predicted sample
    ``m = index % Np + 1``).
    ``max_violation`` [m]: largest excursion of the predicted ZMP error beyond the rectangle for the
    applied ``eta``. ``objective``: ``eta^T H eta + f^T eta``; ``cost``: the horizon cost
    ``||Z_ref - Z||^2 + eta^T R_L eta`` (objective plus the constant). ``fallback``: whether a
    fallback was used. ``relaxation`` [m]: the margin the rectangle was grown by
    (``"fallback_relaxed"``; 0 otherwise).
    """

    status: str
    qp_status: str | None
    iterations: int
    active_rows: np.ndarray
    max_violation: float
    objective: float
    cost: float
    fallback: bool
    relaxation: float = 0.0

    @property
    def n_active(self) -> int:
        return int(len(self.active_rows))


@dataclass
class LMPCStats:
    """Cumulative counts since construction or :meth:`ConstrainedLaguerreMPC.reset_stats`."""

    ticks: int = 0
    unconstrained: int = 0  # ticks where the unconstrained optimum satisfied every row
    qp_solves: int = 0  # ticks where the unconstrained optimum violated some row
    active_ticks: int = 0  # ticks that ended with at least one row at its bound
    fallbacks: int = 0
    fallback_relaxed: int = 0
    fallback_unconstrained: int = 0
    infeasible: int = 0  # QP statuses seen
    iteration_limit: int = 0
    failed: int = 0
    orientation_updates: int = 0  # ticks whose orientation window differed from the previous
    constraint_builds: int = 0  # A_c (re)builds: on a new window, only when a QP is needed
    max_iterations: int = 0
    max_active: int = 0
    max_violation: float = 0.0
    statuses: dict = field(default_factory=dict)
