"""The inverse Cart-and-Table system that realises an auxiliary ZMP (paper section III, eqs. 6-10).

Write the preview controller's input as ``u(k) = v(k) - Gx^T x(k)``; then (eq. 7)
``x(k+1) = Abar x(k) + b v(k)``, ``Abar = A - b Gx^T``. Solving ``z(k+1) = c^T x(k+1)`` for ``v``
gives the inverse system (eqs. 8-9)::

    x_inv(k+1) = A_inv x_inv(k) + b_inv z_aux(k),   A_inv = Abar - b (c^T b)^-1 c^T Abar,
    v_aux(k)   = c_inv^T x_inv(k) + d_inv z_aux(k), c_inv^T = -(c^T b)^-1 c^T Abar,
                                                    b_inv = b (c^T b)^-1, d_inv = (c^T b)^-1,

whose output ``v_aux`` added to the plant input makes the ZMP of the plant move by ``z_aux`` one
sample later. ``x_inv`` is a replica of the part of the plant state that ``v_aux`` causes
(``x_inv(k+1) = Abar x_inv(k) + b v_aux(k)``), so the ZMP shift realised at sample ``k`` is
``c^T x_inv(k)`` (:attr:`InverseSystem.zmp_shift`).

Poles. ``A_inv`` has the eigenvalues ``{0, zeta_s, zeta_u}``: ``0`` (``c^T A_inv = 0``) and the
two zeros of the Cart-and-Table from jerk to ZMP, ``zeta ~ exp(-+ omega Ts)`` with
``omega = sqrt(g / hc)`` (0.940 and 1.063 for the NAO at ``Ts`` = 10 ms). The unstable one is
the non-minimum-phase zero of the cart-table (to shift the ZMP forward the CoM must first be
accelerated, which moves the ZMP backward first). It cannot be removed by any stabilisation:
with pole placement (eq. 10) the transfer from ``z_aux`` to the realised shift is
``N (z - zeta_u)(z - zeta_s) / prod(z - p_i)``, so every design has an initial undershoot, and
faster poles buy a shorter settling time only with a larger undershoot and jerk (the integral of
the squared step error cannot drop below about ``2/omega`` = 0.33 s whatever the poles). The
default poles ``(0.85, 0.87, 0.94)`` (continuous time constants 62, 72 and 162 ms; the slow one
sits on the stable zero ``zeta_s`` and is hardly excited) settle a step of ``z_aux`` to 10 % in
0.34 s, within the paper's 0.4 s disturbance of Fig. 3, with a 70 % undershoot and a jerk of
about 1200 m/s^3 per metre of ``z_aux`` (23 m/s^3 for 2 cm, below the preview controller's own
jerk when stepping). Slower poles ``(0.90, 0.92, 0.94)`` give 0.52 s, 38 % and 480 m/s^3 per
metre; much faster ones (e.g. 0.6) settle in 0.2 s but undershoot by more than 100 %. The poles
are distinct so that the test can check them against ``scipy.signal.place_poles``;
:func:`zmpwalk.model.lq.ackermann` places them (it also accepts repeated poles).

Equilibrium. Eq. 10 as printed, ``z~_aux = z_aux - K_inv^T x_inv``, has the steady-state gain
``1 / (1 + K_inv[0])`` (the inverse system settles at ``x_inv = [s, 0, 0]``, a CoM at rest
above the realised shift ``s``). We regulate ``x_inv`` about that equilibrium instead:
``z~_aux = z_aux - K_inv^T (x_inv - [z_aux, 0, 0])``, i.e. a reference prefilter
``N = 1 + K_inv[0]``, so the realised ZMP follows ``zref + z_aux`` after the transient.

Use with the preview controller (Fig. 2): per sample, read ``shift = inv.zmp_shift``, compute
``u = ctrl.step(x, window, zmp_offset=shift) + inv.step(z_aux)``. Passing the shift to the
controller keeps its integral of the ZMP error from cancelling the auxiliary ZMP (the plant then
splits exactly into the nominal preview loop plus the inverse system's replica).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpwalk.model.cart_table import CartTable
from zmpwalk.model.lq import ackermann, spectral_radius

__all__ = ["DEFAULT_POLES", "InverseSystemMatrices", "inverse_system_matrices", "InverseSystem"]

DEFAULT_POLES: tuple[float, float, float] = (0.85, 0.87, 0.94)


@dataclass(frozen=True)
class InverseSystemMatrices:
    """``A_inv``, ``b_inv``, ``c_inv``, ``d_inv`` of eqs. 8-9 and ``Abar`` of eq. 7."""

    a_bar: np.ndarray
    a_inv: np.ndarray
    b_inv: np.ndarray
    c_inv: np.ndarray
    d_inv: float


def _check_gx(gx) -> np.ndarray:
    gx = np.asarray(gx, dtype=float)
    if gx.shape != (3,) or not np.all(np.isfinite(gx)):
        raise ValueError(f"gx must be 3 finite state-feedback gains, got {gx!r}")
    return gx


def inverse_system_matrices(model: CartTable, gx) -> InverseSystemMatrices:
    """The inverse Cart-and-Table system of eqs. 7-9 for state-feedback gain ``gx``."""
    if not isinstance(model, CartTable):
        raise ValueError(f"model must be a CartTable, got {type(model).__name__}")
    gx = _check_gx(gx)
    a, b, c = model.A, model.b, model.c
    cb = float(c @ b)
    if cb == 0.0:
        raise ValueError("c^T b = 0: the ZMP does not react to the jerk in one sample")
    a_bar = a - np.outer(b, gx)
    c_a_bar = c @ a_bar
    a_inv = a_bar - np.outer(b, c_a_bar) / cb
    return InverseSystemMatrices(
        a_bar=a_bar, a_inv=a_inv, b_inv=b / cb, c_inv=-c_a_bar / cb, d_inv=1.0 / cb
    )


def _check_poles(poles) -> np.ndarray:
    arr = np.asarray(poles, dtype=complex).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"poles must be 3 finite numbers, got {poles!r}")
    if np.max(np.abs(arr)) >= 1.0:
        raise ValueError(f"poles must lie inside the unit circle (|p| < 1), got {poles!r}")
    if np.max(np.abs(np.poly(arr).imag)) > 1e-9:
        raise ValueError(f"complex poles must come in conjugate pairs, got {poles!r}")
    return arr


class InverseSystem:
    """Pole-placement-stabilised inverse system (eqs. 8-10); per axis, stateful.

    ``step(z_aux)`` returns ``v_aux(k)``, the input to add to the preview controller's jerk so
    that the realised ZMP becomes ``zref + z_aux`` after a transient (eq. 6). See the module
    docstring for the pole choice and the equilibrium prefilter.
    """

    def __init__(self, model: CartTable, gx, poles=DEFAULT_POLES):
        self.model = model
        self.matrices = m = inverse_system_matrices(model, gx)
        self.poles = _check_poles(poles)
        self.k_inv = ackermann(m.a_inv, m.b_inv, self.poles)
        self.a_closed = m.a_inv - np.outer(m.b_inv, self.k_inv)
        if spectral_radius(self.a_closed) >= 1.0:  # pragma: no cover - guarded by _check_poles
            raise ValueError("pole placement failed to stabilise the inverse system")
        # z~ = z_aux - K^T (x_inv - [z_aux, 0, 0]) = prefilter * z_aux - K^T x_inv
        self.prefilter = 1.0 + float(self.k_inv[0])
        self._c = model.c.copy()
        self._a_inv = m.a_inv
        self._b_inv = m.b_inv
        self._c_inv = m.c_inv
        self._d_inv = m.d_inv
        self._x = np.zeros(3)

    @classmethod
    def from_config(cls, model: CartTable, gx, cfg) -> InverseSystem:
        """Build from a :class:`zmpwalk.control.config.PreviewConfig` (``inverse_poles``)."""
        return cls(model, gx, poles=cfg.inverse_poles)

    @property
    def x_inv(self) -> np.ndarray:
        """State of the inverse system (the plant-state part caused by ``v_aux``)."""
        return self._x.copy()

    @property
    def zmp_shift(self) -> float:
        """The auxiliary ZMP shift realised at the current sample, ``c^T x_inv(k)`` [m]."""
        return float(self._c @ self._x)

    def reset(self) -> None:
        """Zero the inverse system's state."""
        self._x = np.zeros(3)

    def step(self, z_aux: float) -> float:
        """``v_aux(k)`` for the auxiliary ZMP ``z_aux(k)`` [m]; advances ``x_inv`` (eqs. 8-10)."""
        if not math.isfinite(z_aux):
            raise ValueError(f"z_aux must be finite, got {z_aux!r}")
        x = self._x
        z_tilde = self.prefilter * z_aux - self.k_inv @ x  # eq. 10 about the equilibrium
        v_aux = self._c_inv @ x + self._d_inv * z_tilde  # eq. 9
        self._x = self._a_inv @ x + self._b_inv * z_tilde  # eq. 8
        return float(v_aux)

    def __repr__(self) -> str:
        return f"InverseSystem(poles={self.poles.real.tolist()}, k_inv={self.k_inv})"
