"""Kalman filter that hides the FSR delay (paper section VI, "ZMP estimation using FSR").

The FSR ZMP reaches the controller ``d`` samples late. Per axis the filter tracks the ZMP with the
random-walk model driven by the observer's ZMP increments ``dz(k) = z_hat(k) - z_hat(k-1)``::

    z(k) = z(k-1) + dz(k) + w(k),   w ~ N(0, process_var)       (the increment's error)
    y(k) = z_FSR(k-d) = z(k-d) + v, v ~ N(0, measurement_var).

At sample ``k`` it receives ``dz(k)`` and ``z_FSR(k-d)``; it keeps the last ``d + 1`` increments and
its estimate ``z(k-d-1 | k-d-1)``, and

1. predicts ``z(k-d | k-d-1) = z(k-d-1 | k-d-1) + dz(k-d)``,
2. corrects with the innovation ``y~ = z_FSR(k-d) - z(k-d | k-d-1)`` and the gain ``K``:
   ``z(k-d | k-d) = z(k-d | k-d-1) + K y~``,
3. propagates ``d`` samples forward with the stored increments:
   ``z(k | k-d) = z(k-d | k-d) + sum_{j=k-d+1..k} dz(j)``,

which is the synchronised measurement fed to the observer. ``K`` comes from the scalar Riccati
recursion ``P- = P + Q``, ``K = P- / (P- + R)``, ``P = (1 - K) P-`` run from ``initial_var``; it
converges within a few samples to the steady state ``P- = (Q + sqrt(Q^2 + 4 Q R)) / 2``
(:func:`steady_state_gain`). Both axes share ``Q`` and ``R``, so one scalar recursion serves all
axes and the state is vectorised over them.

The filter estimates what the FSR measures, i.e. the ZMP plus any sensor bias; the bias is left
to the augmented observer (eqs. 37-39), as in the paper.
"""

from __future__ import annotations

import math

import numpy as np

from zmpwalk.checks import positive_number

__all__ = ["DelayKalmanFilter", "steady_state_gain"]


def steady_state_gain(process_var: float, measurement_var: float) -> float:
    """Steady-state Kalman gain of the scalar random walk with variances ``Q``, ``R``."""
    q = positive_number("process_var", process_var)
    r = positive_number("measurement_var", measurement_var)
    p_prior = 0.5 * (q + math.sqrt(q * q + 4.0 * q * r))
    return p_prior / (p_prior + r)


class DelayKalmanFilter:
    """FSR delay compensation for ``axes`` independent axes (default 2: x and y)."""

    def __init__(
        self,
        delay_samples: int = 5,
        process_var: float = 1e-6,
        measurement_var: float = 2.5e-5,
        axes: int = 2,
        initial_var: float | None = None,
    ):
        if isinstance(delay_samples, bool) or not isinstance(delay_samples, (int, np.integer)) or (
            delay_samples < 0
        ):
            raise ValueError(f"delay_samples must be an integer >= 0, got {delay_samples!r}")
        if isinstance(axes, bool) or not isinstance(axes, (int, np.integer)) or axes < 1:
            raise ValueError(f"axes must be an integer >= 1, got {axes!r}")
        self.delay_samples = int(delay_samples)
        self.axes = int(axes)
        self.process_var = positive_number("process_var", process_var)
        self.measurement_var = positive_number("measurement_var", measurement_var)
        if initial_var is None:
            initial_var = 100.0 * self.measurement_var
        self.initial_var = positive_number("initial_var", initial_var)
        self.steady_state_gain = steady_state_gain(self.process_var, self.measurement_var)
        self.reset()

    @classmethod
    def from_config(cls, cfg, axes: int = 2) -> DelayKalmanFilter:
        """Build from a :class:`zmpwalk.estimation.config.EstimationConfig`."""
        return cls(
            delay_samples=cfg.fsr_delay_samples,
            process_var=cfg.delay_process_var,
            measurement_var=cfg.delay_measurement_var,
            axes=axes,
        )

    def reset(self, z0=None) -> None:
        """Restart from ZMP ``z0`` (default zeros) with variance ``initial_var``, no increments."""
        if z0 is None:
            z = np.zeros(self.axes)
        else:
            z = np.array(z0, dtype=float).reshape(-1)
            if z.shape != (self.axes,) or not np.all(np.isfinite(z)):
                raise ValueError(f"z0 must be {self.axes} finite numbers, got {z0!r}")
        self._z = z  # z(k-d-1 | k-d-1)
        self._var = self.initial_var  # its variance
        self._increments = np.zeros((self.delay_samples + 1, self.axes))  # ring buffer
        self._head = 0  # slot that receives the next increment
        # row i: ones but at slot i (sums the ring buffer without the slot of dz(k-d))
        self._all_but = 1.0 - np.eye(self.delay_samples + 1)
        self.gain = 0.0

    @property
    def delayed_estimate(self) -> np.ndarray:
        """``z(k-d | k-d)``: the filtered ZMP at the measurement's time."""
        return self._z.copy()

    def update(self, zmp_increment, z_fsr_delayed) -> np.ndarray:
        """``z(k | k-d)`` from ``dz(k)`` and ``z_FSR(k-d)``; all of shape ``(axes,)``."""
        dz = np.asarray(zmp_increment, dtype=float).reshape(-1)
        y = np.asarray(z_fsr_delayed, dtype=float).reshape(-1)
        if dz.shape != (self.axes,):
            raise ValueError(f"zmp_increment must have {self.axes} values, got shape {dz.shape}")
        if y.shape != (self.axes,):
            raise ValueError(f"z_fsr_delayed must have {self.axes} values, got shape {y.shape}")
        if not (np.all(np.isfinite(dz)) and np.all(np.isfinite(y))):
            name = "zmp_increment" if not np.all(np.isfinite(dz)) else "z_fsr_delayed"
            raise ValueError(f"{name} must be finite")
        return self.advance_unchecked(dz, y)

    def advance_unchecked(self, dz: np.ndarray, y: np.ndarray) -> np.ndarray:
        """:meth:`update` without the input checks (``dz``, ``y``: finite, shape ``(axes,)``)."""
        buf = self._increments
        head = self._head
        buf[head] = dz  # dz(k) replaces dz(k-d-1), no longer needed
        oldest = head + 1 if head < self.delay_samples else 0  # the slot holding dz(k-d)
        self._head = oldest  # dz(k-d) is overwritten next time
        prior_var = self._var + self.process_var
        gain = prior_var / (prior_var + self.measurement_var)
        prior = self._z + buf[oldest]  # 1. predict z(k-d | k-d-1)
        self._z = prior + gain * (y - prior)  # 2. correct
        self._var = (1.0 - gain) * prior_var
        self.gain = gain
        # 3. propagate with dz(k-d+1) .. dz(k): all stored increments but the oldest
        return self._z + self._all_but[oldest] @ buf
