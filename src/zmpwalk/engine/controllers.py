"""The three CoM controllers behind one small interface for the walk engine.

Each adapter takes the (estimated or commanded) CoM states of both axes and the gait's reference
window and returns the jerks ``(u_x, u_y)``. They only wire the controllers of
:mod:`zmpwalk.control` to the gait's :class:`~zmpwalk.gait.plan.ReferenceWindow`; no control
maths lives here.
"""

from __future__ import annotations

import numpy as np

from zmpwalk.control.constrained_lmpc import ConstrainedLaguerreMPC
from zmpwalk.control.inverse_system import InverseSystem
from zmpwalk.control.lmpc import LaguerreMPC
from zmpwalk.control.preview import PreviewController
from zmpwalk.model.cart_table import CartTable

__all__ = [
    "CoMController",
    "PreviewAdapter",
    "LaguerreAdapter",
    "ConstrainedAdapter",
    "build_controller",
]


class CoMController:
    """``step(x (2, 3), window, zmp_error (2,)) -> u (2,)``; ``info()`` for the log."""

    name = "?"

    def reset(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def step(self, x: np.ndarray, window, zmp_error: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def info(self) -> dict:
        return {}


class PreviewAdapter(CoMController):
    """Preview control (eqs. 4-5) with the inverse system (eqs. 6-10) on both axes.

    The auxiliary ZMP is ``z_aux = -aux_gain * (zmp_error - shift)``: the sensed ZMP error
    (estimated ZMP minus reference) less the shift the inverse system is producing itself, so
    that the inverse system shifts the realised ZMP against the disturbance it sees (as in
    ``zmpwalk.figures.fig3``).
    """

    name = "preview"

    def __init__(self, model: CartTable, cfg):
        """``cfg``: the ``[preview]`` section (:class:`~zmpwalk.control.config.PreviewConfig`)."""
        self.controllers = [PreviewController.from_config(model, cfg) for _ in range(2)]
        gx = self.controllers[0].gx
        self.inverse = (
            [InverseSystem.from_config(model, gx, cfg) for _ in range(2)]
            if cfg.inverse_system
            else None
        )
        self.aux_gain = float(cfg.aux_zmp_gain)
        self.length = self.controllers[0].horizon + 1
        self._u = np.zeros(2)

    def reset(self) -> None:
        for c in self.controllers:
            c.reset()
        for inv in self.inverse or ():
            inv.reset()

    def step(self, x, window, zmp_error):
        refs = (window.zmp_x, window.zmp_y)
        for axis in range(2):
            if self.inverse is None:
                self._u[axis] = self.controllers[axis].step(x[axis], refs[axis])
            else:
                inv = self.inverse[axis]
                shift = inv.zmp_shift
                v_aux = inv.step(-self.aux_gain * (float(zmp_error[axis]) - shift))
                self._u[axis] = (
                    self.controllers[axis].step(x[axis], refs[axis], zmp_offset=shift) + v_aux
                )
        return self._u.copy()


class LaguerreAdapter(CoMController):
    """Unconstrained Laguerre LMPC (eqs. 17-27), one per axis."""

    name = "lmpc"

    def __init__(self, model: CartTable, cfg):
        """``cfg``: the ``[lmpc]`` section (:class:`~zmpwalk.control.config.LMPCConfig`)."""
        self.controllers = [LaguerreMPC.from_config(model, cfg) for _ in range(2)]
        self.length = cfg.horizon + 1
        self._u = np.zeros(2)

    def reset(self) -> None:
        for c in self.controllers:
            c.reset()

    def step(self, x, window, zmp_error):
        self._u[0] = self.controllers[0].step(x[0], window.zmp_x)
        self._u[1] = self.controllers[1].step(x[1], window.zmp_y)
        return self._u.copy()


class ConstrainedAdapter(CoMController):
    """Constrained Laguerre LMPC of both axes (eqs. 28-31): ZMP error in the rotated foot."""

    name = "lmpc-constrained"

    def __init__(self, model: CartTable, cfg):
        """``cfg``: the ``[lmpc]`` section (:class:`~zmpwalk.control.config.LMPCConfig`)."""
        self.controller = ConstrainedLaguerreMPC.from_config(model, cfg)
        self.length = cfg.horizon + 1

    def reset(self) -> None:
        self.controller.reset()

    def step(self, x, window, zmp_error):
        ux, uy = self.controller.step(x[0], x[1], window.zmp_x, window.zmp_y, window.theta)
        return np.array([ux, uy])

    def info(self) -> dict:
        sol = self.controller.last_solution
        if sol is None:
            return {}
        return {
            "qp_status": str(sol.status),
            "qp_active": int(sol.n_active),
            "qp_iterations": int(sol.iterations),
        }


def build_controller(name: str, model: CartTable, cfg) -> CoMController:
    """The controller ``name`` ("preview", "lmpc", "lmpc-constrained") from a full ``Config``."""
    if name == "preview":
        return PreviewAdapter(model, cfg.preview)
    if name == "lmpc":
        return LaguerreAdapter(model, cfg.lmpc)
    if name == "lmpc-constrained":
        return ConstrainedAdapter(model, cfg.lmpc)
    raise ValueError(f"controller must be one of preview, lmpc, lmpc-constrained, got {name!r}")
