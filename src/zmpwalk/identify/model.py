"""The commanded-to-real CoM model of ``[plant]``: a second-order mode behind a pure delay.

Continuous time, per axis: ``c(s) = K w^2 / (s^2 + 2 z w s + w^2) e^{-s tau} c_cmd(s)`` with
``w = 2 pi mode_hz``, ``z = damping``, ``K = dc_gain``, ``tau = delay_s`` (optionally times a
lead ``1 + lead_s s``, a zero, which ``[plant]`` does not carry). The robot receives the
commanded CoM once per control tick and holds it (zero-order hold, from the tick it was commanded
at), and the CoM is sampled at the ticks, so the model is discretised exactly for that input
(:func:`discretize`): with ``tau = (m + f) dt`` (``m`` whole ticks, ``0 <= f < 1``) the input
changes ``f dt`` into each tick (the "modified z-transform"), which keeps the response smooth in
``tau`` for least squares.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

__all__ = ["SecondOrderDelay", "discretize"]


@dataclass(frozen=True)
class SecondOrderDelay:
    """``K w^2 (1 + lead s) / (s^2 + 2 z w s + w^2) e^{-s tau}``.

    The ``[plant]`` keys are the first four; ``lead_s`` (a zero, default 0: the plain mode) is
    the extended model ``zmpwalk identify`` also fits, for a CoM that starts faster than a pure
    mode (part of it, the legs, follows the joint targets almost at once)."""

    mode_hz: float
    damping: float
    dc_gain: float
    delay_s: float
    lead_s: float = 0.0

    @property
    def lag_s(self) -> float:
        """Mean lag of the response [s]: the centroid of the impulse response,
        ``delay_s + 2 damping / w - lead_s`` (how far the CoM trails a slow command)."""
        return self.delay_s + 2 * self.damping / (2 * math.pi * self.mode_hz) - self.lead_s

    def as_dict(self) -> dict[str, float]:
        return {
            "mode_hz": float(self.mode_hz),
            "damping": float(self.damping),
            "dc_gain": float(self.dc_gain),
            "delay_s": float(self.delay_s),
        }

    def simulate(self, u: np.ndarray, dt: float) -> np.ndarray:
        """Sampled response ``y[k]`` to the held input ``u[k]`` (from rest): ``y[k]`` is the CoM
        read at tick ``k``, before ``u[k]`` is commanded."""
        b, a = discretize(self, dt)
        return lfilter(b, a, np.asarray(u, dtype=float))

    def frequency_response(self, f_hz: np.ndarray, dt: float) -> np.ndarray:
        """Complex response of the sampled model (:func:`discretize`) at ``f_hz``."""
        b, a = discretize(self, dt)
        zi = np.exp(-2j * math.pi * np.asarray(f_hz, dtype=float) * dt)  # z^-1
        num = np.polyval(b[::-1], zi)
        den = np.polyval(a[::-1], zi)
        return num / den

    def continuous_response(self, f_hz: np.ndarray) -> np.ndarray:
        """``G(j w)`` of the continuous model (no hold, no sampling)."""
        s = 2j * math.pi * np.asarray(f_hz, dtype=float)
        w = 2 * math.pi * self.mode_hz
        g = self.dc_gain * w**2 * (1 + self.lead_s * s) / (s**2 + 2 * self.damping * w * s + w**2)
        return g * np.exp(-s * self.delay_s)


def _hold_response(w: float, zeta: float, gain: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``Phi(h) = e^{A h}`` and ``Gamma(h) = int_0^h e^{A s} ds B`` of the mode
    ``A = [[0, 1], [-w^2, -2 zeta w]]``, ``B = (0, gain w^2)``, in closed form (Sylvester's
    formula on the eigenvalues; the repeated-root limit near critical damping)."""
    a_mat = np.array([[0.0, 1.0], [-(w**2), -2 * zeta * w]])
    root = w * np.sqrt(complex(zeta**2 - 1.0))
    l1, l2 = -zeta * w + root, -zeta * w - root
    if abs(l1 - l2) > 1e-6 * w:
        e1, e2 = np.exp(l1 * h), np.exp(l2 * h)
        c0 = ((l1 * e2 - l2 * e1) / (l1 - l2)).real
        c1 = ((e1 - e2) / (l1 - l2)).real
    else:  # repeated root l: e^{A h} = e^{l h} ((1 - l h) I + h A)
        lam = -zeta * w
        c0, c1 = math.exp(lam * h) * (1 - lam * h), math.exp(lam * h) * h
    phi = c0 * np.eye(2) + c1 * a_mat
    a_inv = np.array([[-2 * zeta * w, -1.0], [w**2, 0.0]]) / w**2
    gamma = a_inv @ ((phi - np.eye(2)) @ np.array([0.0, gain * w**2]))
    return phi, gamma


def discretize(plant: SecondOrderDelay, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Transfer function ``(b, a)`` in powers of ``z^-1`` of the held, sampled, delayed model.

    State ``x = (c, c_dot)``, ``x' = A x + B u(t - tau)``. Over a tick the delayed input is the
    older command for ``f dt`` and the newer for ``(1 - f) dt``:
    ``x[k+1] = Phi(dt) x[k] + Phi(b) Gamma(a) u[k-m-1] + Gamma(b) u[k-m]`` with ``a = f dt``,
    ``b = dt - a``; ``y[k] = c[k]``.
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    w, zeta, gain = 2 * math.pi * plant.mode_hz, plant.damping, plant.dc_gain
    ticks = plant.delay_s / dt
    m = int(math.floor(ticks + 1e-12))
    f = min(max(ticks - m, 0.0), 1.0)
    phi, _ = _hold_response(w, zeta, gain, dt)
    phi_b, gamma_b = _hold_response(w, zeta, gain, dt - f * dt)
    _, gamma_a = _hold_response(w, zeta, gain, f * dt)
    g_new = gamma_b  # multiplies u[k-m]
    g_old = phi_b @ gamma_a  # multiplies u[k-m-1]
    # y = C (zI - Phi)^-1 (g_new + g_old z^-1) z^-m u with C = (1, lead) (y = c + lead c_dot):
    # C adj(zI - Phi) g = (g0 + T g1) z + (Phi01 g1 - Phi11 g0 + T (Phi10 g0 - Phi00 g1))
    den = np.array([1.0, -np.trace(phi), np.linalg.det(phi)])
    lead = plant.lead_s

    def terms(g: np.ndarray) -> tuple[float, float]:
        return (g[0] + lead * g[1],
                phi[0, 1] * g[1] - phi[1, 1] * g[0] + lead * (phi[1, 0] * g[0] - phi[0, 0] * g[1]))

    (n1, n2), (o1, o2) = terms(g_new), terms(g_old)
    num_new = np.array([0.0, n1, n2, 0.0])
    num_old = np.array([0.0, 0.0, o1, o2])
    num = np.concatenate([np.zeros(m), num_new + num_old])
    return num, den
