"""Unconstrained linear MPC on a Laguerre basis (paper section IV, eqs. 17-27).

The plant is the Cart-and-Table model (eqs. 1-3) with an embedded integrator (eqs. 17-18): the
state is ``x_e(k) = [Delta x(k); z(k)]`` and the input the jerk increment ``Delta u(k)``. The
future increments are a Laguerre expansion ``Delta u(k+m) = L(m)^T eta(k)`` (eq. 20), so the
predicted ZMP over the horizon is ``Z = T x_e(k) + Phi eta(k)`` (eq. 25). Minimising
``||Z_ref - Z||^2 + eta^T R_L eta`` (eq. 24) with a reference that varies over the horizon gives
``eta = (Phi^T Phi + R_L)^-1 Phi^T (Z_ref - T x_e)`` (eq. 26) and ``Delta u(k) = L(0)^T eta``
(eq. 27). Because only ``L(0)^T eta`` is applied, the law is a fixed linear map of the reference
window and the state, precomputed once: ``step`` does one dot product with the window and
three 3-element products with the state (one of them, ``k_dx . x``, kept for the next step).

The pure functions here (:func:`embedded_integrator`, :func:`prediction_matrices`,
:func:`unconstrained_gains`, :func:`closed_loop_matrix`) are shared with the constrained
controller (:mod:`zmpwalk.control.constrained_lmpc`).

Closed-loop stability. With a constant reference the nominal closed loop is
``x_e(k+1) = (A_e - b_e k_x^T) x_e(k)`` where ``k_x^T = L(0)^T (Phi^T Phi + R_L)^-1 Phi^T T``.
Too small a weight ``r`` with a short or fast-decaying basis makes its spectral radius exceed 1
(the finite-horizon law with nearly free coefficients drives the ZMP onto the reference by
accelerating the CoM away); the constructor rejects such settings. See ``docs/design/lmpc.md``.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from zmpwalk.control.laguerre import LaguerreBasis, validate_count

__all__ = [
    "LaguerreMPC",
    "DEFAULT_R",
    "embedded_integrator",
    "prediction_matrices",
    "unconstrained_gains",
    "closed_loop_matrix",
    "closed_loop_spectral_radius",
    "validate_model",
    "validate_weight",
]

#: Default weight R_L (times identity) on the Laguerre coefficients; chosen by the stability and
#: tracking study in docs/design/lmpc.md (also ``LMPCConfig.r``).
DEFAULT_R = 1e-5

#: A closed loop whose spectral radius reaches this is rejected as not (robustly) stable.
STABILITY_LIMIT = 1.0 - 1e-9
LARGE_R = 1e-3  # above this a failing stability check means r is too large (docs/design/lmpc.md)


def validate_model(model) -> None:
    """``model`` must look like :class:`zmpwalk.model.CartTable` (A 3x3, b 3, c 3, ts)."""
    try:
        shapes = (np.shape(model.A), np.shape(model.b), np.shape(model.c))
        ts = float(model.ts)
    except (AttributeError, TypeError, ValueError):
        raise ValueError(
            f"model must be a CartTable (with A, b, c, ts), got {type(model).__name__}"
        ) from None
    if shapes != ((3, 3), (3,), (3,)) or not math.isfinite(ts) or ts <= 0:
        raise ValueError(f"model must be a CartTable with A (3, 3), b (3,), c (3,), got {shapes}")


def validate_window(arr, horizon: int, name: str) -> np.ndarray:
    """``arr`` as a finite float array of ``horizon + 1`` samples, or a ValueError naming it."""
    arr = np.asarray(arr, dtype=float)
    if arr.shape != (horizon + 1,):
        raise ValueError(
            f"{name} must be a window of horizon + 1 = {horizon + 1} samples, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def validate_weight(r: float, name: str = "r") -> float:
    """A finite weight ``> 0``, else ``ValueError`` naming it."""
    if isinstance(r, bool) or not isinstance(r, numbers.Real) or not math.isfinite(r) or r <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {r!r}")
    return float(r)


def embedded_integrator(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A_e, b_e, c_e)`` of the augmented model with state ``[Delta x; z]`` (eqs. 17-18).

    ``A_e = [[A, 0], [c^T A, 1]]``, ``b_e = [b; c^T b]``, ``c_e^T = [0, 0, 0, 1]``.
    """
    a, b, c = np.asarray(model.A, float), np.asarray(model.b, float), np.asarray(model.c, float)
    ae = np.zeros((4, 4))
    ae[:3, :3] = a
    ae[3, :3] = c @ a
    ae[3, 3] = 1.0
    be = np.concatenate([b, [c @ b]])
    ce = np.array([0.0, 0.0, 0.0, 1.0])
    return ae, be, ce


def prediction_matrices(
    ae: np.ndarray, be: np.ndarray, ce: np.ndarray, basis: LaguerreBasis, horizon: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(T, Phi)`` of ``Z = T x_e + Phi eta`` over samples ``m = 1..horizon`` (eqs. 21-25).

    Row ``m-1`` of ``T`` is ``c_e^T A_e^m``; row ``m-1`` of ``Phi`` is
    ``phi(m)^T = sum_{i=0}^{m-1} c_e^T A_e^(m-i-1) b_e L(i)^T``, computed with the recursion
    ``S(m+1) = A_e S(m) + b_e L(m)^T``, ``phi(m)^T = c_e^T S(m)``.
    """
    horizon = validate_count(horizon, "horizon")
    seq = basis.sequence(horizon)
    t_rows = np.empty((horizon, 4))
    phi = np.empty((horizon, basis.n))
    power = np.eye(4)
    s = np.zeros((4, basis.n))
    for m in range(1, horizon + 1):
        power = power @ ae
        s = ae @ s + np.outer(be, seq[m - 1])
        t_rows[m - 1] = ce @ power
        phi[m - 1] = ce @ s
    return t_rows, phi


def unconstrained_gains(
    phi: np.ndarray, t_rows: np.ndarray, r: float, l0: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gains of the unconstrained law (eqs. 26-27): ``(K, k_z, k_x)``.

    ``K = (Phi^T Phi + r I)^-1 Phi^T`` maps ``Z_ref - T x_e`` to ``eta``;
    ``Delta u(k) = k_z . Z_ref - k_x . x_e`` with ``k_z = K^T L(0)`` and ``k_x = T^T k_z``.
    """
    n = phi.shape[1]
    hessian = phi.T @ phi + r * np.eye(n)
    gain = np.linalg.solve(hessian, phi.T)
    kz = gain.T @ l0
    kx = t_rows.T @ kz
    return gain, kz, kx


def closed_loop_matrix(ae: np.ndarray, be: np.ndarray, kx: np.ndarray) -> np.ndarray:
    """Nominal closed loop ``A_e - b_e k_x^T`` of the unconstrained law, constant reference."""
    return ae - np.outer(be, kx)


def closed_loop_spectral_radius(model, horizon: int, n: int, alpha: float, r: float) -> float:
    """Spectral radius of :func:`closed_loop_matrix` for these settings (< 1: stable)."""
    ae, be, ce = embedded_integrator(model)
    basis = LaguerreBasis(alpha, n)
    t_rows, phi = prediction_matrices(ae, be, ce, basis, horizon)
    _, _, kx = unconstrained_gains(phi, t_rows, validate_weight(r), basis.L0)
    return float(np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(ae, be, kx)))))


class LaguerreMPC:
    """Unconstrained Laguerre LMPC of one axis (eqs. 17-27).

    ``step(x, zref)`` takes the 3-state ``x = [c, c_dot, c_ddot]`` at sample ``k`` and the
    reference window ``zref = [z_ref(k), ..., z_ref(k+horizon)]`` (length ``horizon + 1``, the
    same convention as :class:`zmpwalk.control.PreviewController`; ``zref[0]`` is the current
    sample and does not enter the cost, which starts at ``k+1``), and returns the jerk
    ``u(k) = u(k-1) + Delta u(k)``. The controller keeps the previous state and input to form
    ``Delta x(k) = x(k) - x(k-1)``. After construction or :meth:`reset` the previous input is 0
    and the previous state is the one consistent with it, ``x(k-1) = A^-1 x(k)``.

    Attributes: ``basis`` (:class:`LaguerreBasis`), ``Ae``, ``be``, ``ce`` (eqs. 17-18),
    ``T`` (horizon x 4), ``Phi`` (horizon x n) (eq. 25), ``H = Phi^T Phi + r I``,
    ``gain`` (n x horizon, eq. 26), ``kz``, ``kx`` (the law), ``spectral_radius`` of the nominal
    closed loop.

    Raises ``ValueError`` at construction for bad arguments and for settings whose nominal
    closed loop is unstable (spectral radius >= 1).
    """

    def __init__(
        self,
        model,
        horizon: int = 100,
        n: int = 15,
        alpha: float = 0.8,
        r: float = DEFAULT_R,
    ):
        validate_model(model)
        self.model = model
        self.horizon = validate_count(horizon, "horizon")
        self.basis = LaguerreBasis(alpha, n)
        self.n = self.basis.n
        self.alpha = self.basis.alpha
        self.r = validate_weight(r)
        self.Ae, self.be, self.ce = embedded_integrator(model)
        self.T, self.Phi = prediction_matrices(self.Ae, self.be, self.ce, self.basis, self.horizon)
        self.H = self.Phi.T @ self.Phi + self.r * np.eye(self.n)
        self.gain, self.kz, self.kx = unconstrained_gains(self.Phi, self.T, self.r, self.basis.L0)
        self.closed_loop = closed_loop_matrix(self.Ae, self.be, self.kx)
        self.spectral_radius = float(np.max(np.abs(np.linalg.eigvals(self.closed_loop))))
        if not self.spectral_radius < STABILITY_LIMIT:
            # a tiny r makes the loop too aggressive; a large one leaves the ZMP uncontrolled
            advice = (
                "decrease r (this weight leaves the ZMP error uncontrolled)"
                if self.r >= LARGE_R
                else "increase r, or increase alpha or n"
            )
            raise ValueError(
                f"r={self.r:g}, alpha={self.alpha:g}, n={self.n}, horizon={self.horizon} give an "
                f"unstable closed loop on the nominal model (spectral radius "
                f"{self.spectral_radius:.6f} >= 1): {advice} (see docs/design/lmpc.md for the "
                "stable range)"
            )
        # Delta u = kz . zref[1:] - kdx . (x - x_prev) - kzz * c . x
        #         = kz . zref[1:] - k_now . x + kdx . x_prev
        c = np.asarray(model.c, float)
        self._kdx = self.kx[:3].copy()
        self._k_now = self._kdx + self.kx[3] * c
        self._a_inv = np.linalg.inv(np.asarray(model.A, float))
        self._b = np.asarray(model.b, float)
        # one product per step: rows [k_now, k_dx, k_dx A^-1] . x give the terms of x now, of x
        # as the next step's x_prev, and of x_prev = A^-1 x on the first step
        self._gain_x = np.ascontiguousarray(
            np.vstack([self._k_now, self._kdx, self._kdx @ self._a_inv])
        )
        self._gain_z = np.concatenate(([0.0], self.kz))  # kz . zref[1:] on the whole window
        self._gain_x_rows = tuple(tuple(float(v) for v in row) for row in self._gain_x)
        self._x_prev_list = (0.0, 0.0, 0.0)  # x(k-1)
        self._prev_term = 0.0  # k_dx . x_prev
        self._u_prev = 0.0
        self._started = False

    @classmethod
    def from_config(cls, model, cfg) -> LaguerreMPC:
        """Build from a :class:`zmpwalk.control.config.LMPCConfig` (horizon, n, alpha, r)."""
        return cls(model, horizon=cfg.horizon, n=cfg.n, alpha=cfg.alpha, r=cfg.r)

    def reset(self) -> None:
        """Forget the previous state and input (next ``step`` starts from ``u(k-1) = 0``)."""
        self._x_prev_list = (0.0, 0.0, 0.0)
        self._prev_term = 0.0
        self._u_prev = 0.0
        self._started = False

    @property
    def u_prev(self) -> float:
        """The last jerk returned by :meth:`step` (0 after :meth:`reset`)."""
        return self._u_prev

    def coefficients(self, xe: np.ndarray, zref: np.ndarray) -> np.ndarray:
        """The optimal Laguerre coefficients ``eta`` (eq. 26) for augmented state ``xe``."""
        xe = np.asarray(xe, dtype=float)
        if xe.shape != (4,) or not np.all(np.isfinite(xe)):
            raise ValueError(f"xe must be 4 finite numbers [dx, z], got shape {xe.shape}")
        zref = self._check_window(zref, "zref")
        return self.gain @ (zref[1:] - self.T @ xe)

    def step(self, x: np.ndarray, zref: np.ndarray) -> float:
        """Jerk ``u(k) = u(k-1) + L(0)^T eta(k)`` for state ``x`` and window ``zref`` (eq. 27)."""
        x = np.asarray(x, dtype=float)
        zref = np.asarray(zref, dtype=float)
        if x.shape != (3,):
            raise ValueError(f"x must be the 3-state [c, c_dot, c_ddot], got shape {x.shape}")
        if zref.shape != (self.horizon + 1,):
            raise ValueError(
                f"zref must be a window of horizon + 1 = {self.horizon + 1} samples, "
                f"got shape {zref.shape}"
            )
        x0, x1, x2 = x.tolist()  # 3-vector products in plain floats (cheaper than numpy)
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._gain_x_rows
        now = a0 * x0 + a1 * x1 + a2 * x2
        as_prev = b0 * x0 + b1 * x1 + b2 * x2
        prev = self._prev_term if self._started else c0 * x0 + c1 * x1 + c2 * x2
        u = self._u_prev + (self._gain_z.dot(zref) - now + prev)
        if not math.isfinite(u + zref[0]):  # NaN/inf anywhere in x or zref[1:] propagates to u
            self._check_state(x, "x")
            self._check_window(zref, "zref")
            raise ValueError("the control law produced a non-finite jerk")
        self._x_prev_list = (x0, x1, x2)
        self._prev_term = as_prev
        self._u_prev = float(u)
        self._started = True
        return self._u_prev

    def _check_state(self, x, name: str) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (3,):
            raise ValueError(f"{name} must be the 3-state [c, c_dot, c_ddot], got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{name} must be finite, got {x}")
        return x

    def _check_window(self, zref, name: str) -> np.ndarray:
        return validate_window(zref, self.horizon, name)

    def __repr__(self) -> str:
        return (
            f"LaguerreMPC(horizon={self.horizon}, n={self.n}, alpha={self.alpha}, r={self.r:g}, "
            f"spectral_radius={self.spectral_radius:.4f})"
        )
