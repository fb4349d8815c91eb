"""The FSRs' delay, read off an identification recording (``zmpwalk identify``).

The estimator's delay filter and the repetitive correction are designed for the FSR delay
``estimation.fsr_delay_samples``; a design 40-50 ms off the robot's delay makes the walk fall
(docs/design/walking.md, "The FSR delay the estimator assumes"; equations D1-D2 of
docs/design/identification.md), and a real NAO's delay through LoLA is
not documented. The identification's steps and chirp move the standing robot's CoM; the ZMP
that motion makes is, on the cart-table model (eq. 3),

    p(k) = c(k) - (h / g) c''(k)                                                  (D1)

from the encoder CoM ``c`` (read without delay), while the FSRs report it ``d`` ticks late.
Both signals get the same zero-phase low-pass (``cutoff_hz``: the double difference of the
encoder CoM is noise otherwise; a zero-phase filter shifts neither), and the delay is the lag
that leaves the least RMS residual between the FSR ZMP and the delayed ``p`` after removing a
constant offset (the FSR bias):

    d = argmin_l  rms_k( z(k) - p(k - l) - mean(z - p(. - l)) ),  l = 0 .. max_ticks    (D2)

``scipy.signal`` (Butterworth, ``filtfilt``). The cart-table ZMP is not the multi-body one: on
the simulated NAO the sagittal reading comes out one tick late (6 for 5; the lateral 5),
which is why the lateral axis is the one written to the configuration when it was identified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpwalk.identify.experiment import Recording

__all__ = ["FsrDelay", "fsr_delay"]

EDGE_S = 0.3  # the filter's transients at both ends are left out of the residual


@dataclass(frozen=True)
class FsrDelay:
    """The FSR delay read off one axis: ``ticks`` (D2) and the residual RMS [m] per candidate
    lag ``0 .. len(residual_rms) - 1``; ``contrast``: the residual at the worse neighbour of the
    minimum over the minimum (1: no minimum at all, flat data)."""

    ticks: int
    dt: float
    residual_rms: np.ndarray
    contrast: float

    @property
    def seconds(self) -> float:
        return self.ticks * self.dt


def fsr_delay(
    rec: Recording, h_over_g: float, max_ticks: int, cutoff_hz: float = 5.0
) -> FsrDelay | None:
    """The FSR delay of recording ``rec`` (D1-D2), or None if it has no FSR ZMP.

    Args:
        rec: one axis's recording (``rec.zmp``: the FSR ZMP along the axis).
        h_over_g: the cart-table's ``h / g`` [s^2].
        max_ticks: the largest delay considered [ticks].
        cutoff_hz: the zero-phase low-pass applied to both signals [Hz].
    """
    from scipy import signal

    if rec.zmp is None:
        return None
    if not (h_over_g > 0 and math.isfinite(h_over_g)):
        raise ValueError(f"h_over_g must be a positive number of s^2, got {h_over_g!r}")
    if max_ticks < 1:
        raise ValueError(f"max_ticks must be >= 1, got {max_ticks!r}")
    nyquist = 0.5 / rec.dt
    if not 0.0 < cutoff_hz < nyquist:
        raise ValueError(f"cutoff_hz must lie in (0, {nyquist:g}) Hz, got {cutoff_hz!r}")
    edge = int(round(EDGE_S / rec.dt))
    if len(rec.y) < 2 * edge + max_ticks + 10:
        raise ValueError(f"recording of {len(rec.y)} ticks too short for delays up to "
                         f"{max_ticks} ticks")  # fmt: skip
    b, a = signal.butter(2, cutoff_hz / nyquist)
    c = signal.filtfilt(b, a, rec.y)
    z = signal.filtfilt(b, a, rec.zmp)
    p = c - h_over_g * np.gradient(np.gradient(c, rec.dt), rec.dt)  # (D1)
    rms = np.empty(max_ticks + 1)
    for lag in range(max_ticks + 1):
        diff = z[edge + max_ticks:-edge] - p[edge + max_ticks - lag:len(p) - edge - lag]
        rms[lag] = float(np.sqrt(np.mean((diff - diff.mean()) ** 2)))
    best = int(np.argmin(rms))
    neighbours = [rms[i] for i in (best - 1, best + 1) if 0 <= i <= max_ticks]
    contrast = float(min(neighbours) / rms[best]) if rms[best] > 0 else math.inf
    return FsrDelay(ticks=best, dt=rec.dt, residual_rms=rms, contrast=contrast)
