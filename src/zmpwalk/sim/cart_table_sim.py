"""Model-level simulator: the Cart-and-Table plant in x and y, with disturbances and sensors.

This is the test bench for every controller: it steps the plant of eqs. 1-3 for both axes,
applies additive disturbances over time windows, and produces measurements as the robot would
(encoder CoM and FSR ZMP, eq. 11) with optional Gaussian noise, a constant ZMP bias and an FSR
delay in samples.

Disturbance kinds (per axis, over ``[start_s, end_s)``):

- ``"force"``: a horizontal force [N] on the CoM of a body of mass ``mass``; it accelerates the
  CoM, i.e. adds ``w = [Ts^2/2, Ts, 0] * F/m`` to the state each sample (a push).
- ``"zmp"``: an offset [m] added to the realised ZMP (an unmodelled moment, uneven ground).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from zmpwalk.model.cart_table import CartTable

__all__ = [
    "Disturbance",
    "MeasurementModel",
    "CartTableSim",
    "SimLog",
    "simulate",
    "reference_window",
]

_AXES = {"x": 0, "y": 1}


@dataclass(frozen=True)
class Disturbance:
    """An additive disturbance on one axis over the time window ``[start_s, end_s)``."""

    axis: str
    start_s: float
    end_s: float
    magnitude: float
    kind: str = "force"

    def __post_init__(self) -> None:
        if self.axis not in _AXES:
            raise ValueError(f"Disturbance.axis must be 'x' or 'y', got {self.axis!r}")
        if self.kind not in ("force", "zmp"):
            raise ValueError(f"Disturbance.kind must be 'force' or 'zmp', got {self.kind!r}")
        vals = (self.start_s, self.end_s, self.magnitude)
        if not np.all(np.isfinite(vals)):
            raise ValueError(f"Disturbance start_s, end_s, magnitude must be finite, got {vals}")
        if self.end_s < self.start_s:
            raise ValueError(
                f"Disturbance.end_s ({self.end_s}) must be >= start_s ({self.start_s})"
            )

    def active(self, t: float) -> bool:
        return self.start_s <= t < self.end_s


@dataclass(frozen=True)
class MeasurementModel:
    """How the sensors corrupt the true signals (eq. 11's ``y_m = [c_ENC; z_FSR]``).

    ``zmp_delay_samples``: the FSR ZMP arrives this many samples late (paper: 5 = 50 ms).
    ``zmp_bias``: constant (x, y) offset of the FSR ZMP [m]. Noise is Gaussian, standard
    deviations in metres.
    """

    com_noise_std: float = 0.0
    zmp_noise_std: float = 0.0
    zmp_delay_samples: int = 0
    zmp_bias: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("com_noise_std", "zmp_noise_std"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"MeasurementModel.{name} must be finite and >= 0, got {v!r}")
        if not isinstance(self.zmp_delay_samples, int) or self.zmp_delay_samples < 0:
            raise ValueError(
                "MeasurementModel.zmp_delay_samples must be an int >= 0, "
                f"got {self.zmp_delay_samples!r}"
            )
        if len(self.zmp_bias) != 2 or not np.all(np.isfinite(self.zmp_bias)):
            raise ValueError(
                f"MeasurementModel.zmp_bias must be 2 finite numbers, got {self.zmp_bias!r}"
            )


class CartTableSim:
    """Both axes of the Cart-and-Table plant, stepped at the model's ``ts``.

    ``state`` is the true state, shape (2, 3): row 0 the x axis, row 1 the y axis.
    """

    def __init__(
        self,
        model: CartTable,
        disturbances: Sequence[Disturbance] = (),
        measurement: MeasurementModel | None = None,
        mass: float = 5.3,
        seed: int | None = 0,
        x0: np.ndarray | None = None,
    ):
        if not np.isfinite(mass) or mass <= 0:
            raise ValueError(f"mass must be > 0, got {mass!r}")
        self.model = model
        self.disturbances = tuple(disturbances)
        self.measurement = measurement or MeasurementModel()
        self.mass = float(mass)
        self.rng = np.random.default_rng(seed)
        self._w_force = np.array([model.ts**2 / 2.0, model.ts, 0.0]) / self.mass
        self.k = 0
        self.state = np.zeros((2, 3)) if x0 is None else np.array(x0, dtype=float).reshape(2, 3)
        if not np.all(np.isfinite(self.state)):
            raise ValueError("x0 must be finite")
        self._zmp_queue: deque[np.ndarray] = deque()

    @property
    def t(self) -> float:
        return self.k * self.model.ts

    def _active(self, kind: str) -> np.ndarray:
        out = np.zeros(2)
        t = self.t
        for d in self.disturbances:
            if d.kind == kind and d.active(t):
                out[_AXES[d.axis]] += d.magnitude
        return out

    def zmp(self) -> np.ndarray:
        """True (realised) ZMP (x, y) at the current sample, eq. 3 plus any ZMP disturbance."""
        return self.state @ self.model.c + self._active("zmp")

    def com(self) -> np.ndarray:
        return self.state[:, 0].copy()

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """(encoder CoM, FSR ZMP), each shape (2,), at the current sample (eq. 11).

        Call once per sample: the FSR delay line advances on every call.
        """
        m = self.measurement
        com = self.com() + (self.rng.normal(0.0, m.com_noise_std, 2) if m.com_noise_std else 0.0)
        zmp_now = self.zmp() + np.asarray(m.zmp_bias)
        if m.zmp_noise_std:
            zmp_now = zmp_now + self.rng.normal(0.0, m.zmp_noise_std, 2)
        self._zmp_queue.append(zmp_now)
        while len(self._zmp_queue) > m.zmp_delay_samples + 1:
            self._zmp_queue.popleft()
        return com, self._zmp_queue[0].copy()

    def step(self, u: Sequence[float]) -> None:
        """Apply the jerk inputs (u_x, u_y) for one sample (eq. 2) plus disturbances."""
        u = np.asarray(u, dtype=float)
        if u.shape != (2,) or not np.all(np.isfinite(u)):
            raise ValueError(f"u must be 2 finite jerks (u_x, u_y), got {u!r}")
        force = self._active("force")
        a = self.model.A
        self.state = self.state @ a.T + np.outer(u, self.model.b) + np.outer(force, self._w_force)
        self.k += 1


@dataclass
class SimLog:
    """Time series of a closed-loop run on the model-level simulator (rows are samples)."""

    t: np.ndarray
    state: np.ndarray  # (n, 2, 3)
    zmp: np.ndarray  # (n, 2) true ZMP
    zref: np.ndarray  # (n, 2)
    u: np.ndarray  # (n, 2) jerk applied at each sample
    extra: dict = field(default_factory=dict)

    @property
    def com(self) -> np.ndarray:
        return self.state[:, :, 0]

    def zmp_rmse(self, start: int = 0) -> np.ndarray:
        e = self.zmp[start:] - self.zref[start:]
        return np.sqrt(np.mean(e**2, axis=0))

    def max_abs_jerk(self, start: int = 0) -> np.ndarray:
        return np.max(np.abs(self.u[start:]), axis=0)


def reference_window(zref: np.ndarray, k: int, length: int) -> np.ndarray:
    """``[zref(k), ..., zref(k+length-1)]``, holding the last value past the end of ``zref``."""
    n = len(zref)
    idx = np.minimum(np.arange(k, k + length), n - 1)
    return zref[idx]


def simulate(
    sim: CartTableSim,
    policy: Callable[[int, CartTableSim], Sequence[float]],
    zref: np.ndarray,
    n_steps: int | None = None,
) -> SimLog:
    """Run ``policy(k, sim) -> (u_x, u_y)`` in closed loop for ``n_steps`` samples.

    ``zref`` (n, 2) is the reference ZMP logged alongside (the policy reads its own windows).
    The log row k holds the state and ZMP at sample k and the input applied at k.
    """
    zref = np.asarray(zref, dtype=float)
    if zref.ndim != 2 or zref.shape[1] != 2:
        raise ValueError(f"zref must have shape (n, 2), got {zref.shape}")
    n = len(zref) if n_steps is None else int(n_steps)
    if n < 1:
        raise ValueError(f"n_steps must be >= 1, got {n}")
    ts = np.empty(n)
    states = np.empty((n, 2, 3))
    zmps = np.empty((n, 2))
    us = np.empty((n, 2))
    for k in range(n):
        ts[k] = sim.t
        states[k] = sim.state
        zmps[k] = sim.zmp()
        u = policy(k, sim)
        us[k] = u
        sim.step(u)
    zr = reference_window(zref, 0, n)
    return SimLog(t=ts, state=states, zmp=zmps, zref=zr, u=us)
