"""Shared linear-quadratic and pole-placement helpers (pure functions, no state).

- :func:`weight_matrix`: turn ``None`` / a scalar / a matrix into a validated symmetric PSD weight.
- :func:`dlqr`: infinite-horizon discrete LQR gain from the DARE
  (``scipy.linalg.solve_discrete_are``).
- :func:`dual_lqr_observer_gain`: the Luenberger gain as the transposed LQR gain of the dual system
  (used by eq. 12 and its bias-augmented form, eqs. 37-39).
- :func:`ackermann`: single-input pole placement by Ackermann's formula (used by eq. 10); it also
  handles repeated poles, which ``scipy.signal.place_poles`` refuses for a single input.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

__all__ = ["weight_matrix", "dlqr", "dual_lqr_observer_gain", "ackermann", "spectral_radius"]


def weight_matrix(name: str, value, n: int, *, positive: bool = False) -> np.ndarray:
    """An ``n x n`` symmetric weight from ``None`` (zeros), a scalar (times identity) or a matrix.

    Raises ``ValueError`` naming ``name`` if the value is not finite, not symmetric, or not
    positive semi-definite (positive definite if ``positive``).
    """
    if value is None:
        if positive:
            raise ValueError(f"{name} must be positive definite, got None")
        return np.zeros((n, n))
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = float(arr) * np.eye(n)
    elif arr.ndim == 1 and arr.shape == (n,):
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise ValueError(f"{name} must be a scalar, {n} diagonal entries or a {n}x{n} matrix, "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if not np.allclose(arr, arr.T, rtol=1e-10, atol=1e-14):
        raise ValueError(f"{name} must be symmetric")
    eig_min = float(np.min(np.linalg.eigvalsh(arr)))
    scale = max(1.0, float(np.max(np.abs(arr))))
    if positive and eig_min <= 0.0:
        raise ValueError(f"{name} must be positive definite (smallest eigenvalue {eig_min:g})")
    if eig_min < -1e-12 * scale:
        raise ValueError(f"{name} must be positive semi-definite (smallest eigenvalue {eig_min:g})")
    return arr


def spectral_radius(m: np.ndarray) -> float:
    """Largest eigenvalue modulus of a square matrix."""
    return float(np.max(np.abs(np.linalg.eigvals(m))))


def dlqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r) -> tuple[np.ndarray, np.ndarray]:
    """Infinite-horizon discrete LQR: ``u = -K x`` minimising ``sum x'Qx + u'Ru``.

    Returns ``(K, P)`` with ``P`` the stabilising solution of the DARE and
    ``K = (R + B'PB)^-1 B'PA``. ``b`` may be 1-D (a single input).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if b.ndim == 1:
        b = b[:, None]
    r = np.atleast_2d(np.asarray(r, dtype=float))
    p = scipy.linalg.solve_discrete_are(a, b, q, r)
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    return k, p


def dual_lqr_observer_gain(
    phi: np.ndarray, c_m: np.ndarray, q: np.ndarray, r: np.ndarray
) -> np.ndarray:
    """Observer gain ``L`` from the LQR of the dual system ``(phi^T, c_m^T, Q, R)`` (eq. 12).

    The LQR gain of the dual is ``K_d = (R + C P C^T)^-1 C P phi^T`` with ``P`` the DARE
    solution; ``L = K_d^T = phi P C^T (C P C^T + R)^-1``. It makes ``phi - L C`` stable (the
    dual of ``phi^T - C^T K_d``); it is also the steady-state Kalman predictor gain for process
    noise covariance ``Q`` and measurement noise covariance ``R``.
    """
    phi = np.asarray(phi, dtype=float)
    c_m = np.atleast_2d(np.asarray(c_m, dtype=float))
    k_dual, _ = dlqr(phi.T, c_m.T, q, r)
    return k_dual.T


def ackermann(a: np.ndarray, b: np.ndarray, poles) -> np.ndarray:
    """Gain ``k`` (1-D) with ``eig(a - b k^T) = poles`` for a single-input pair (Ackermann).

    ``k^T = [0 ... 0 1] W^-1 p(a)``, ``W = [b, ab, ..., a^(n-1) b]`` the controllability matrix and
    ``p`` the desired characteristic polynomial. ``poles`` must be closed under complex
    conjugation; repeated poles are allowed.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    n = a.shape[0]
    poles = np.asarray(poles, dtype=complex).reshape(-1)
    if poles.shape != (n,):
        raise ValueError(f"poles must hold {n} values, got {poles.size}")
    coeffs = np.poly(poles)
    if np.max(np.abs(coeffs.imag)) > 1e-9:
        raise ValueError(f"poles must come in complex-conjugate pairs, got {poles!r}")
    coeffs = coeffs.real
    w = np.column_stack([np.linalg.matrix_power(a, i) @ b for i in range(n)])
    cond = np.linalg.cond(w)
    if not math.isfinite(cond) or cond > 1e14:
        raise ValueError("the pair (a, b) is not controllable: poles cannot be placed")
    p_of_a = np.zeros_like(a)
    for coeff in coeffs:  # Horner: p(a) = (((a + c1) a + c2) a + ...)
        p_of_a = p_of_a @ a + coeff * np.eye(n)
    last_row = np.linalg.solve(w.T, np.eye(n)[-1])  # [0..0 1] W^-1
    return last_row @ p_of_a
