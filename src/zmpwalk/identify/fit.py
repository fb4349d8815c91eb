"""Fitting the second-order-plus-delay model (:mod:`zmpwalk.identify.model`) to a recording.

Three independent readings of the same data:

- :func:`fit_time_domain`: ``scipy.optimize.least_squares`` on the sampled time response to the
  whole schedule (steps and chirp), parameters ``mode_hz, damping, dc_gain, delay_s`` and a
  constant offset (a slow drift of the stance); started from the direct step reading and from a
  few delays, the best kept. This is the result written to ``plant.toml``. The same fit with
  the model's zero (``lead_s``) free is reported beside it.
- :func:`fit_frequency_domain`: the chirp's empirical transfer function (ratio of the Fourier
  transforms of response and command, bins where the command has energy) fitted with the sampled
  model's frequency response (complex error, so bins count by their gain as in the time domain;
  the RMS log error, magnitude and phase, is reported beside it).
- :func:`step_reading`: no fit at all; the four steps, normalised and averaged, read off
  directly: final value (DC gain), overshoot (damping from the logarithmic decrement), the
  spacing of the crossings of the final value (half a damped period) and the peak time
  (``t_peak = delay + pi / w_d``); and the mean lag, the area between the response and its
  final value divided by the final value (the centroid of the impulse response, model-free).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import trapezoid
from scipy.optimize import least_squares

from zmpwalk.identify.experiment import Recording
from zmpwalk.identify.fsr_delay import FsrDelay, fsr_delay
from zmpwalk.identify.model import SecondOrderDelay

__all__ = [
    "TimeFit",
    "FrequencyFit",
    "StepReading",
    "fit_time_domain",
    "fit_frequency_domain",
    "step_reading",
    "averaged_step",
    "empirical_transfer",
    "fit_percent",
    "AxisResult",
    "analyze",
]

BASELINE_S = 0.3  # the rest before a step that gives its starting level
FINAL_S = 0.5  # the end of a step's hold that gives its final level
LOWER = np.array([0.2, 0.02, 0.2, 0.0])  # mode_hz, damping, dc_gain, delay_s
UPPER = np.array([10.0, 2.0, 3.0, 0.3])
MAX_LEAD_S = 0.1  # the lead model's zero
MAX_FAST_SHARE = 0.6  # the fast part of eq. P1: at most this share ...
MIN_FAST_LAG_S, MAX_FAST_LAG_S = 0.002, 0.1  # ... with a time constant in this range


def fit_percent(y: np.ndarray, model: np.ndarray) -> float:
    """Normalised fit ``100 (1 - |y - model| / |y - mean(y)|)`` [%] (100: perfect)."""
    spread = float(np.linalg.norm(y - np.mean(y)))
    if spread == 0.0:
        return math.nan
    return 100.0 * (1.0 - float(np.linalg.norm(y - model)) / spread)


@dataclass(frozen=True)
class TimeFit:
    plant: SecondOrderDelay
    offset: float
    model: np.ndarray  # (n,) the fitted response to the whole schedule
    fit_percent: float
    residual_rms: float
    segment_fit_percent: dict[str, float]


@dataclass(frozen=True)
class FrequencyFit:
    plant: SecondOrderDelay
    f_hz: np.ndarray
    measured: np.ndarray  # complex, empirical transfer function at f_hz
    fit_percent: float  # of the time response of the chirp segment, with this plant
    rms_log_error: float  # RMS of the complex log-ratio model / measured


@dataclass(frozen=True)
class StepReading:
    t: np.ndarray  # time since the step command [s]
    response: np.ndarray  # averaged response, normalised by the step size
    dc_gain: float
    overshoot: float
    peak_time_s: float
    rise_time_s: float  # 10-90 % of the final value
    damped_hz: float
    damping: float
    mode_hz: float
    delay_s: float  # t_peak - pi / w_d
    lag_s: float  # area between the final value and the response, over the final value


    def plant(self) -> SecondOrderDelay:
        return SecondOrderDelay(self.mode_hz, self.damping, self.dc_gain, self.delay_s)


def _bounded(p: np.ndarray, max_delay: float) -> np.ndarray:
    upper = UPPER.copy()
    upper[3] = max_delay
    return np.clip(p, LOWER + 1e-9, upper - 1e-9)


MODELS = ("fast", "plain", "lead")  # the [plant] model first; see fit_time_domain
EXTRA = {  # the model's parameters beyond the mode's four: (name, start, lower, upper, scale)
    "plain": (),
    "lead": (("lead_s", 0.5 * MAX_LEAD_S, 0.0, MAX_LEAD_S, 0.01),),
    "fast": (("fast_share", 0.15, 0.0, MAX_FAST_SHARE, 0.1),
             ("fast_lag_s", 0.02, MIN_FAST_LAG_S, MAX_FAST_LAG_S, 0.01)),
}  # fmt: skip


def fit_time_domain(
    rec: Recording, start: StepReading | None, max_delay_s: float, model: str = "fast"
) -> TimeFit:
    """Least squares on the time response of the whole recording (see the module docstring).

    ``model``: ``"fast"`` (eq. P1 with its fast part: what ``[plant]`` holds), ``"plain"`` (the
    mode alone, ``fast_share = 0``) or ``"lead"`` (the mode with a zero ``lead_s``)."""
    if model not in EXTRA:
        raise ValueError(f"model must be one of {', '.join(EXTRA)}, got {model!r}")
    dt, u, y = rec.dt, rec.u, rec.y
    extra = EXTRA[model]
    names = [e[0] for e in extra]

    def plant_of(p: np.ndarray) -> SecondOrderDelay:
        return SecondOrderDelay(*p[:4], **dict(zip(names, map(float, p[4:-1]), strict=True)))

    def residual(p: np.ndarray) -> np.ndarray:
        return plant_of(p).simulate(u, dt) + p[-1] - y

    guesses = [np.array([1.7, 0.2, 1.15, 0.04])]
    if start is not None and all(map(math.isfinite, (start.mode_hz, start.damping))):
        guesses.insert(0, np.array([start.mode_hz, start.damping, start.dc_gain, start.delay_s]))
    upper = UPPER.copy()
    upper[3] = max_delay_s
    lower = np.concatenate([LOWER, [e[2] for e in extra], [-0.01]])
    upper = np.concatenate([upper, [e[3] for e in extra], [0.01]])
    scale = [1, 0.1, 0.1, 0.01] + [e[4] for e in extra] + [0.001]
    best = None
    for g in guesses:
        for delay in (g[3], 0.0, 0.5 * max_delay_s):
            p0 = _bounded(np.array([*g[:3], delay]), max_delay_s)
            p0 = np.concatenate([p0, [e[1] for e in extra], [0.0]])
            sol = least_squares(residual, p0, bounds=(lower, upper), x_scale=scale)
            if best is None or sol.cost < best.cost:
                best = sol
    assert best is not None
    plant = plant_of(best.x)
    fitted = plant.simulate(u, dt) + best.x[-1]
    seg_fit = {s.name: fit_percent(y[s.start:s.stop], fitted[s.start:s.stop])
               for s in rec.segments if s.kind != "rest"}  # fmt: skip
    return TimeFit(
        plant=plant, offset=float(best.x[-1]), model=fitted, fit_percent=fit_percent(y, fitted),
        residual_rms=float(np.sqrt(np.mean((y - fitted) ** 2))), segment_fit_percent=seg_fit,
    )  # fmt: skip


def empirical_transfer(rec: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The chirp segment's command, response (offset removed) and empirical transfer function
    ``(u, y, f_hz, H)`` over the bins holding at least 5 % of the command's peak amplitude."""
    chirp = next((s for s in rec.segments if s.kind == "chirp"), None)
    if chirp is None:
        raise ValueError("the recording has no chirp segment (identify.chirp_amplitude = 0)")
    u = rec.u[chirp.start:chirp.stop]
    base = float(np.mean(rec.y[chirp.start - int(round(BASELINE_S / rec.dt)):chirp.start]))
    y = rec.y[chirp.start:chirp.stop] - base
    uf, yf = np.fft.rfft(u), np.fft.rfft(y)
    f = np.fft.rfftfreq(len(u), rec.dt)
    keep = (np.abs(uf) >= 0.05 * np.abs(uf).max()) & (f > 0)
    return u, y, f[keep], yf[keep] / uf[keep]


def fit_frequency_domain(
    rec: Recording, start: SecondOrderDelay, max_delay_s: float
) -> FrequencyFit:
    """Fit the sampled model's frequency response to the chirp's empirical transfer function:
    the model of ``start`` (with its fast part free if it has one, eq. P1), started there."""
    u, y, f, h = empirical_transfer(rec)
    fast = start.fast_share > 0.0
    extra = EXTRA["fast"] if fast else ()
    names = [e[0] for e in extra]

    def plant_of(p: np.ndarray) -> SecondOrderDelay:
        return SecondOrderDelay(*p[:4], **dict(zip(names, map(float, p[4:]), strict=True)))

    def residual(p: np.ndarray) -> np.ndarray:
        err = plant_of(p).frequency_response(f, rec.dt) - h
        return np.concatenate([err.real, err.imag])

    def log_error(p: np.ndarray) -> float:
        ratio = plant_of(p).frequency_response(f, rec.dt) / h
        return float(np.sqrt(np.mean(np.log(np.abs(ratio)) ** 2 + np.angle(ratio) ** 2)))

    upper = UPPER.copy()
    upper[3] = max_delay_s
    lower = np.concatenate([LOWER, [e[2] for e in extra]])
    upper = np.concatenate([upper, [e[3] for e in extra]])
    p0 = _bounded(np.array([start.mode_hz, start.damping, start.dc_gain, start.delay_s]),
                  max_delay_s)  # fmt: skip
    if fast:
        p0 = np.concatenate([p0, np.clip([start.fast_share, start.fast_lag_s], lower[4:] + 1e-9,
                                         upper[4:] - 1e-9)])  # fmt: skip
    scale = [1, 0.1, 0.1, 0.01] + [e[4] for e in extra]
    sol = least_squares(residual, p0, bounds=(lower, upper), x_scale=scale)
    plant = plant_of(sol.x)
    return FrequencyFit(
        plant=plant, f_hz=f, measured=h, fit_percent=fit_percent(y, plant.simulate(u, rec.dt)),
        rms_log_error=log_error(sol.x),
    )  # fmt: skip


def averaged_step(rec: Recording) -> tuple[np.ndarray, np.ndarray]:
    """The step segments' responses, each from its starting level and divided by its size,
    averaged: ``(t since the command, response)``."""
    nb = int(round(BASELINE_S / rec.dt))
    steps = [s for s in rec.segments if s.kind == "step" and s.size != 0.0]
    if not steps:
        raise ValueError("the recording has no steps")
    n = min(s.stop - s.start for s in steps)
    resp = [(rec.y[s.start:s.start + n] - rec.y[s.start - nb:s.start].mean()) / s.size
            for s in steps]  # fmt: skip
    return np.arange(n) * rec.dt, np.mean(resp, axis=0)


def _crossings(t: np.ndarray, r: np.ndarray, level: float) -> np.ndarray:
    d = r - level
    idx = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)
    return t[idx] + d[idx] / (d[idx] - d[idx + 1]) * (t[idx + 1] - t[idx])


def _peak(t: np.ndarray, r: np.ndarray, k: int) -> tuple[float, float]:
    """Parabola through samples ``k - 1, k, k + 1``: (time, value) of the extremum."""
    if k <= 0 or k >= len(r) - 1:
        return float(t[k]), float(r[k])
    a, b, c = r[k - 1], r[k], r[k + 1]
    den = a - 2 * b + c
    shift = 0.0 if den == 0 else 0.5 * (a - c) / den
    return float(t[k] + shift * (t[1] - t[0])), float(b - 0.25 * (a - c) * shift)


def step_reading(rec: Recording) -> StepReading:
    """Read the averaged step response directly (no model fit; see the module docstring)."""
    t, r = averaged_step(rec)
    final = float(r[-int(round(FINAL_S / rec.dt)):].mean())
    cross = _crossings(t, r, final)
    nan = math.nan
    if len(cross) < 2 or final <= 0:
        return StepReading(t, r, final, nan, nan, nan, nan, nan, nan, nan, nan)
    tp, rp = _peak(t, r, int(np.argmax(r[: int(np.searchsorted(t, cross[1]))])))
    overshoot = (rp - final) / final
    half_period = float(cross[1] - cross[0])
    wd = math.pi / half_period
    lg = math.log(overshoot) if overshoot > 0 else nan
    zeta = -lg / math.sqrt(math.pi**2 + lg**2) if overshoot > 0 else nan
    wn = wd / math.sqrt(1 - zeta**2) if math.isfinite(zeta) else nan
    rises = [_crossings(t, r, q * final) for q in (0.1, 0.9)]
    rise = float(rises[1][0] - rises[0][0]) if all(len(c) for c in rises) else nan
    return StepReading(
        t=t, response=r, dc_gain=final, overshoot=overshoot, peak_time_s=tp,
        rise_time_s=rise, damped_hz=wd / (2 * math.pi), damping=zeta,
        mode_hz=wn / (2 * math.pi), delay_s=tp - math.pi / wd,
        lag_s=float(trapezoid(1.0 - r / final, dx=rec.dt)),
    )  # fmt: skip


@dataclass(frozen=True)
class AxisResult:
    """Everything identified on one axis."""

    recording: Recording
    step: StepReading
    time: TimeFit  # eq. P1 with its fast part: what [plant] holds
    frequency: FrequencyFit | None
    time_with_lead: TimeFit  # the mode with a zero instead: an alternative, not in [plant]
    time_plain: TimeFit  # the mode alone (fast_share 0): what [plant] held before
    fsr_delay: FsrDelay | None = None  # the FSRs' delay (identify/fsr_delay.py)


def analyze(rec: Recording, max_delay_s: float, h_over_g: float | None = None) -> AxisResult:
    """The three readings of one axis (the frequency fit only if the schedule had a chirp), the
    time fits of the two alternative models, and with ``h_over_g`` (the cart-table's h / g) the
    FSRs' delay where the recording has their ZMP."""
    step = step_reading(rec)
    time_fit = fit_time_domain(rec, step, max_delay_s)
    has_chirp = any(s.kind == "chirp" for s in rec.segments)
    freq = fit_frequency_domain(rec, time_fit.plant, max_delay_s) if has_chirp else None
    return AxisResult(
        recording=rec, step=step, time=time_fit, frequency=freq,
        time_with_lead=fit_time_domain(rec, step, max_delay_s, model="lead"),
        time_plain=fit_time_domain(rec, step, max_delay_s, model="plain"),
        fsr_delay=None if h_over_g is None
        else fsr_delay(rec, h_over_g, max(1, int(round(max_delay_s / rec.dt)))),
    )  # fmt: skip
