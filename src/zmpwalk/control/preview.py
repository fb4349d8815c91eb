"""Preview control of the ZMP (Katayama 1985; Kajita 2003), paper section III, eqs. 4-5.

:func:`preview_gains` is the pure computation of the gains from the DARE of the incremental
system; :class:`PreviewController` is the per-axis stateful control law (its state is the
integral of the ZMP error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpwalk.checks import positive_number
from zmpwalk.model.cart_table import CartTable
from zmpwalk.model.lq import dlqr, spectral_radius, weight_matrix

__all__ = ["PreviewGains", "preview_gains", "PreviewController"]


@dataclass(frozen=True)
class PreviewGains:
    """The gains of eq. 5 and the quantities they come from.

    ``gi`` integral gain, ``gx`` (3,) state-feedback gain, ``gp`` (Np,) preview gains with
    ``gp[j-1] = Gp(j)`` multiplying ``zref(k+j)``; ``p`` (4x4) the DARE solution of the
    incremental system and ``a_closed`` (4x4) its closed-loop matrix ``Ac``.
    """

    gi: float
    gx: np.ndarray
    gp: np.ndarray
    p: np.ndarray
    a_closed: np.ndarray


def _check_horizon(horizon) -> int:
    if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)):
        raise ValueError(f"horizon must be an integer >= 1, got {horizon!r}")
    if horizon < 1:
        raise ValueError(f"horizon must be >= 1, got {horizon!r}")
    return int(horizon)


def preview_gains(
    model: CartTable, horizon: int = 100, qe: float = 1.0, qx=None, r: float = 1e-6
) -> PreviewGains:
    """Gains of the preview control law (eq. 5) minimising the cost of eq. 4.

    Incremental system with state ``[e(k); dx(k)]`` and input ``du(k)``:
    ``At = [[1, c^T A], [0, A]]``, ``bt = [c^T b; b]``, ``Qt = diag(Qe, Qx)``, ``R``.
    With ``P`` the DARE solution and ``S = (R + bt^T P bt)^-1``:
    ``Gi = S bt^T P [1,0,0,0]^T``, ``Gx^T = S bt^T P [c^T A; A]``,
    ``Ac = At - bt S bt^T P At``, ``X1 = -Ac^T P [1,0,0,0]^T``, ``Gp(1) = -Gi``,
    ``Gp(j) = S bt^T X_(j-1)``, ``X_j = Ac^T X_(j-1)``.

    ``qx``: ``None`` (zero), a scalar (times identity) or a 3x3 PSD matrix.
    """
    if not isinstance(model, CartTable):
        raise ValueError(f"model must be a CartTable, got {type(model).__name__}")
    horizon = _check_horizon(horizon)
    qe = positive_number("qe", qe)
    r = positive_number("r", r)
    qx_m = weight_matrix("qx", qx, 3)
    a, b, c = model.A, model.b, model.c
    a_t = np.zeros((4, 4))
    a_t[0, 0] = 1.0
    a_t[0, 1:] = c @ a
    a_t[1:, 1:] = a
    b_t = np.concatenate(([c @ b], b))
    q_t = np.zeros((4, 4))
    q_t[0, 0] = qe
    q_t[1:, 1:] = qx_m
    k_t, p = dlqr(a_t, b_t, q_t, np.array([[r]]))
    k_t = k_t[0]
    gi, gx = float(k_t[0]), k_t[1:].copy()
    a_closed = a_t - np.outer(b_t, k_t)
    s = 1.0 / (r + b_t @ p @ b_t)
    gp = np.empty(horizon)
    gp[0] = -gi
    x_j = -a_closed.T @ p[:, 0]
    for j in range(1, horizon):
        gp[j] = s * (b_t @ x_j)
        x_j = a_closed.T @ x_j
    if spectral_radius(a_closed) >= 1.0:  # cannot happen for Qe > 0, R > 0; guard anyway
        raise ValueError("preview design is not stabilising; check qe, qx, r")
    return PreviewGains(gi=gi, gx=gx, gp=gp, p=p, a_closed=a_closed)


class PreviewController:
    """Per-axis preview controller (eq. 5):

    ``u(k) = -Gi sum_{i<=k} e(i) - Gx^T x(k) - sum_{j=1..Np} Gp(j) zref(k+j)``,
    ``e(i) = c^T x(i) - zref(i)``.

    ``step(x, zref)`` takes the (estimated) state ``x = [c, c_dot, c_ddot]`` and the reference
    window ``[zref(k), ..., zref(k+Np)]`` (length ``horizon + 1``) and returns the jerk ``u(k)``.
    The running sum of the error is the controller's state; :meth:`reset` clears it.

    ``zmp_offset`` (optional, default 0) is subtracted from the error that feeds the integral:
    with the inverse system (eqs. 6-10) pass the auxiliary ZMP the inverse system is realising
    (:attr:`InverseSystem.zmp_shift`), so the integral does not fight the intended shift of the
    ZMP (see :mod:`zmpwalk.control.inverse_system`).
    """

    def __init__(self, model: CartTable, horizon: int = 100, qe: float = 1.0, qx=None,
                 r: float = 1e-6):
        gains = preview_gains(model, horizon=horizon, qe=qe, qx=qx, r=r)
        self.model = model
        self.horizon = int(horizon)
        self.gains = gains
        self.gi: float = gains.gi
        self.gx: np.ndarray = gains.gx
        self.gp: np.ndarray = gains.gp
        self._c = model.c.copy()
        self._window = self.horizon + 1
        self._integral = 0.0
        # The law folded into two gain vectors (eq. 5): with e = c^T x - zref(k) - offset,
        #   u = -Gi (integral + e) - Gx^T x - Gp^T zref[1:]
        #     = -Gi (integral - offset) + [-(Gi c + Gx); c] . x  (first entry u, second c^T x)
        #       + [Gi, -Gp] . zref
        self._gain_x = np.ascontiguousarray(np.vstack([-(gains.gi * self._c + gains.gx), self._c]))
        self._gain_z = np.concatenate(([gains.gi], -gains.gp))
        self._gain_x_rows = tuple(tuple(float(v) for v in row) for row in self._gain_x)

    @classmethod
    def from_config(cls, model: CartTable, cfg) -> PreviewController:
        """Build from a :class:`zmpwalk.control.config.PreviewConfig`."""
        return cls(model, horizon=cfg.horizon, qe=cfg.qe, qx=cfg.qx, r=cfg.r)

    @property
    def integral(self) -> float:
        """The running sum of the ZMP error ``sum_{i<=k} e(i)`` [m]."""
        return self._integral

    def reset(self) -> None:
        """Clear the integral of the error."""
        self._integral = 0.0

    def step(self, x, zref, zmp_offset: float = 0.0) -> float:
        """Jerk ``u(k)`` for state ``x`` (3,) and reference window ``zref`` (horizon+1,)."""
        x = np.asarray(x, dtype=float)
        zref = np.asarray(zref, dtype=float)
        if x.shape != (3,):
            raise ValueError(f"x must be the state [c, c_dot, c_ddot] of shape (3,), got {x.shape}")
        if zref.shape != (self._window,):
            raise ValueError(
                f"zref must be the window [zref(k), ..., zref(k+{self.horizon})] of length "
                f"{self._window}, got shape {zref.shape}"
            )
        x0, x1, x2 = x.tolist()  # 3-vector products in plain floats (cheaper than numpy)
        (a0, a1, a2), (c0, c1, c2) = self._gain_x_rows
        ux = a0 * x0 + a1 * x1 + a2 * x2
        cx = c0 * x0 + c1 * x1 + c2 * x2
        u = ux + self._gain_z.dot(zref) - self.gi * (self._integral - zmp_offset)
        if not math.isfinite(u + cx):  # NaN/inf anywhere in the inputs reaches u
            if not np.all(np.isfinite(x)):
                raise ValueError(f"x must be finite, got {x!r}")
            if not np.all(np.isfinite(zref)):
                raise ValueError("zref must be finite (the window holds NaN or inf)")
            raise ValueError(f"zmp_offset must be finite, got {zmp_offset!r}")
        self._integral += cx - float(zref[0]) - zmp_offset
        return float(u)

    def __repr__(self) -> str:
        return f"PreviewController(horizon={self.horizon}, gi={self.gi:.6g}, gx={self.gx})"
