"""The commanded-to-real CoM model of ``[plant]``: a fast part beside a second-order mode, behind
a pure delay.

Continuous time, per axis (eq. P1 of docs/design/identification.md)::

    c(s) = K [ a / (T_f s + 1) + (1 - a) w^2 / (s^2 + 2 z w s + w^2) ] e^{-s tau} c_cmd(s)

with ``w = 2 pi mode_hz``, ``z = damping``, ``K = dc_gain``, ``tau = delay_s``, ``a =
fast_share`` (the share of the CoM that follows its command within the first-order lag ``T_f =
fast_lag_s``: the legs, moved by the joint targets almost at once) and ``1 - a`` through the
compliance mode (the torso on the compliant joints). ``a = 0`` is the plain mode. The mode may
carry a lead ``1 + lead_s s`` (a zero, which ``[plant]`` does not carry; an alternative reading
that ``zmpwalk identify`` reports). Its mean lag, the centroid of the impulse response (eq. P2),
is ``tau + a T_f + (1 - a) (2 z / w - lead_s)``. The robot receives the
commanded CoM once per control tick and holds it (zero-order hold, from the tick it was commanded
at), and the CoM is sampled at the ticks, so the model is discretised exactly for that input
(:func:`discretize`): with ``tau = (m + f) dt`` (``m`` whole ticks, ``0 <= f < 1``) the input
changes ``f dt`` into each tick (the "modified z-transform"), which keeps the response smooth in
``tau`` for least squares; the two parts are discretised alike and added.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["SecondOrderDelay", "discretize"]


@dataclass(frozen=True)
class SecondOrderDelay:
    """``K [a / (T_f s + 1) + (1 - a) w^2 (1 + lead s) / (s^2 + 2 z w s + w^2)] e^{-s tau}``
    (eq. P1).

    The ``[plant]`` keys are all but ``lead_s``: ``mode_hz, damping, dc_gain, delay_s`` and the
    fast part ``fast_share`` (``a``), ``fast_lag_s`` (``T_f``); ``fast_share = 0`` (the default)
    is the plain mode. ``lead_s`` (a zero on the mode, default 0) is an alternative extension
    ``zmpwalk identify`` also fits and reports (docs/design/identification.md)."""

    mode_hz: float
    damping: float
    dc_gain: float
    delay_s: float
    lead_s: float = 0.0
    fast_share: float = 0.0
    fast_lag_s: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.fast_share <= 1.0:
            raise ValueError(f"fast_share must be in [0, 1], got {self.fast_share!r}")
        if not self.fast_lag_s >= 0.0:
            raise ValueError(f"fast_lag_s must be >= 0 s, got {self.fast_lag_s!r}")

    @property
    def lag_s(self) -> float:
        """Mean lag of the response [s] (eq. P2): the centroid of the impulse response,
        ``delay_s + a fast_lag_s + (1 - a) (2 damping / w - lead_s)`` (how far the CoM trails a
        slow command)."""
        a = self.fast_share
        mode = 2 * self.damping / (2 * math.pi * self.mode_hz) - self.lead_s
        return self.delay_s + a * self.fast_lag_s + (1 - a) * mode

    def as_dict(self) -> dict[str, float]:
        """The ``[plant]`` keys of one axis."""
        return {
            "mode_hz": float(self.mode_hz),
            "damping": float(self.damping),
            "dc_gain": float(self.dc_gain),
            "delay_s": float(self.delay_s),
            "fast_share": float(self.fast_share),
            "fast_lag_s": float(self.fast_lag_s),
        }

    def simulate(self, u: np.ndarray, dt: float) -> np.ndarray:
        """Sampled response ``y[k]`` to the held input ``u[k]`` (from rest): ``y[k]`` is the CoM
        read at tick ``k``, before ``u[k]`` is commanded."""
        from scipy.signal import lfilter  # here, not at the top: scipy.signal takes ~1.7 s to
        # import and the walk engine (balance.repetitive) imports this module for the model only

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
        w, a = 2 * math.pi * self.mode_hz, self.fast_share
        mode = w**2 * (1 + self.lead_s * s) / (s**2 + 2 * self.damping * w * s + w**2)
        g = self.dc_gain * ((1 - a) * mode + a / (self.fast_lag_s * s + 1))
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


def _fast_part(plant: SecondOrderDelay, dt: float, m: int, f: float):
    """``(b, a)`` of the fast part ``K a_f / (T_f s + 1)``, held, sampled and delayed as the
    mode in :func:`discretize` (``T_f = 0``: the held command itself, one tick late)."""
    gain = plant.dc_gain * plant.fast_share
    tf = plant.fast_lag_s

    def decay(h: float) -> float:
        return math.exp(-h / tf) if tf > 0 else (0.0 if h > 0 else 1.0)

    g_new = gain * (1.0 - decay(dt - f * dt))
    g_old = decay(dt - f * dt) * gain * (1.0 - decay(f * dt))
    return np.concatenate([np.zeros(m), [0.0, g_new, g_old]]), np.array([1.0, -decay(dt)])


def discretize(plant: SecondOrderDelay, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Transfer function ``(b, a)`` in powers of ``z^-1`` of the held, sampled, delayed model.

    Mode state ``x = (c, c_dot)``, ``x' = A x + B u(t - tau)``. Over a tick the delayed input is
    the older command for ``f dt`` and the newer for ``(1 - f) dt``:
    ``x[k+1] = Phi(dt) x[k] + Phi(b) Gamma(a) u[k-m-1] + Gamma(b) u[k-m]`` with ``a = f dt``,
    ``b = dt - a``; ``y[k] = c[k]``. The fast part (eq. P1) alike, its transfer function added.
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    w, zeta = 2 * math.pi * plant.mode_hz, plant.damping
    gain = plant.dc_gain * (1.0 - plant.fast_share)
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
    if plant.fast_share == 0.0:
        return num, den
    num_f, den_f = _fast_part(plant, dt, m, f)
    n = max(len(num) + 1, len(num_f) + 2)
    total = np.zeros(n)
    total[: len(num) + 1] += np.convolve(num, den_f)
    total[: len(num_f) + 2] += np.convolve(num_f, den)
    return total, np.convolve(den, den_f)
