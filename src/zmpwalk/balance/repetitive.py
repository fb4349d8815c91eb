"""Repetitive ZMP correction: learn, step by step, the commanded-CoM offset that cancels the
walk's repeatable ZMP error (equations R1-R5 of
docs/design/balance.md, "Repetitive correction").

On the compliant robot most of the ZMP tracking error repeats from step to step: it is the
robot's own response to the planned motion (the compliance mode, the swing leg), the same in
every step of a steady gait. Indexed by the tick within the step (``b = 0 .. N-1``, double
support first, ``N = n_double + n_single``) and expressed in the support foot's frame, with the
lateral axis mirrored for right-foot steps (so a left and a right step look alike), the error
``e(b)`` of one step is a periodic signal; the lateral one, un-mirrored, is *anti*periodic over a
step (it changes sign from a left to a right step). It is therefore carried by a few harmonics:

    x: k = 1, 2, ... (period N ticks);   y: k = 1/2, 3/2, ... (antiperiodic)           (R1)

at ``omega_k = 2 pi k / (N ts)`` (the constant ``k = 0`` is left out: a constant CoM offset
is absorbed by the footsteps, which land relative to the real body). With the coefficients of
one step's error

    E_k = (1/N) sum_b e(b) exp(-2 pi i k b / N)                                       (R2)

and the plant's response ``H(omega)`` from commanded CoM to real ZMP (the cart-table ZMP
``1 + (h/g) omega^2`` of the real CoM, which follows the commanded one through the identified
compliance mode, ``[plant]``):

    H(omega) = (1 + h omega^2 / g) G(i omega)                                          (R3)

with ``G`` the identified commanded-to-real CoM model (eq. P1, :mod:`zmpwalk.identify.model`):
``K [a / (T_f s + 1) + (1 - a) w_n^2 / (s^2 + 2 zeta w_n s + w_n^2)] exp(-s T)``, by default
its compliance mode alone (``a = 0``, ``[repetitive] model``: what was measured to learn best),

the learned correction of the commanded CoM is updated after every complete step as

    C_k <- (1 - leak) C_k - w gain E_k / H(omega_k)                                  (R4)

with ``w`` (R5, :func:`repeatability_weight`) the weight of how well the model predicted this
step's error, and applied, each tick, as
``d(b) = sum_k m_k Re(C_k exp(2 pi i k b / N))`` (``m_k = 2``: each
coefficient stands for its conjugate too), rotated and mirrored back into the world. The
update converges where the model's phase is within 90 degrees of the robot's; its magnitude only
sets the speed. The measured ZMP is the FSRs' (delayed by ``estimation.fsr_delay_samples``,
re-aligned with the reference of the instant it shows, the bias estimate removed): the learning
needs no ground truth.

Pure maths: :func:`harmonics`, :func:`plant_response`, :func:`coefficients`, :func:`synthesize`.
:class:`RepetitiveCorrection` is the per-tick state the walk engine drives.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from zmpwalk.balance.config import RepetitiveConfig
from zmpwalk.identify.model import SecondOrderDelay

__all__ = [
    "harmonics",
    "plant_response",
    "plant_model",
    "coefficients",
    "repeatability_weight",
    "synthesize",
    "StepPhase",
    "step_phase",
    "measured_local",
    "RepetitiveCorrection",
]

_AXES = ("x", "y")


def harmonics(n_bins: int, ts: float, max_hz: float, antiperiodic: bool) -> np.ndarray:
    """The harmonic numbers ``k`` of (R1) up to ``max_hz``: 1, 2, ... or 1/2, 3/2, ... (cycles
    per ``n_bins`` ticks of ``ts``); empty if even the first is above ``max_hz``."""
    if n_bins < 2:
        raise ValueError(f"n_bins must be >= 2, got {n_bins!r}")
    f_step = 1.0 / (n_bins * ts)
    first = 0.5 if antiperiodic else 1.0
    top = min(max_hz / f_step, n_bins / 2.0 - 0.5)  # below the bins' Nyquist limit
    count = int(math.floor(top - first + 1e-9)) + 1
    return first + np.arange(max(count, 0), dtype=float)


def plant_response(
    omega: np.ndarray, com_height: float, gravity: float, model: SecondOrderDelay
) -> np.ndarray:
    """``H(omega)`` of (R3): real ZMP per commanded CoM at the angular frequencies ``omega``,
    for the commanded-to-real CoM ``model`` (eq. P1)."""
    w = np.asarray(omega, dtype=float)
    return (1.0 + com_height / gravity * w**2) * model.continuous_response(w / (2.0 * math.pi))


def plant_model(plant, axis: str, fast: bool = True) -> SecondOrderDelay:
    """The ``[plant]`` section's model (eq. P1) of ``axis`` ("x" or "y"); ``fast`` False: the
    compliance mode alone (its fast share left out)."""
    share, lag = plant.fast(axis) if fast else (0.0, 0.0)
    return SecondOrderDelay(*plant.axis(axis), fast_share=share, fast_lag_s=lag)


def repeatability_weight(error, predicted, scale: float) -> float:
    """Weight (0, 1] of a step's update (R5): ``1 / (1 + (m / scale)^2)`` with ``m`` the
    relative miss of the model's prediction of this step's error coefficients,
    ``|E - E_pred| / max(|E|, 1 mm)``. A repeating error the model predicts keeps the full gain;
    one that is not the last step's again (rough ground) is learned from little. ``scale`` 0 or
    no prediction yet: 1."""
    if predicted is None or scale <= 0.0:
        return 1.0
    miss = float(np.linalg.norm(error - predicted)) / max(float(np.linalg.norm(error)), 1e-3)
    return 1.0 / (1.0 + (miss / scale) ** 2)


def coefficients(signal: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """``E_k`` of (R2) for the samples ``signal`` (N,) of one period (or antiperiod)."""
    f = np.asarray(signal, dtype=float)
    b = np.arange(f.shape[0])
    return np.exp(-2j * math.pi * np.outer(ks, b) / f.shape[0]) @ f / f.shape[0]


def synthesize(coeffs: np.ndarray, ks: np.ndarray, n_bins: int, ts: float) -> np.ndarray:
    """The correction and its first two time derivatives at the bins, shape (3, n_bins):
    ``d(b) = sum_k 2 Re(C_k exp(2 pi i k b / N))`` (R4's applied signal), ``d_dot``, ``d_ddot``."""
    b = np.arange(n_bins)
    phasors = np.asarray(coeffs)[:, None] * np.exp(2j * math.pi * np.outer(ks, b) / n_bins)
    iw = 1j * 2.0 * math.pi * np.asarray(ks) / (n_bins * ts)
    return np.stack([2.0 * np.real(np.sum(phasors * iw[:, None] ** o, axis=0)) for o in range(3)])


@dataclasses.dataclass(frozen=True)
class StepPhase:
    """Where a sample sits in the gait: its step, bin ``b`` (tick in the step, double support
    first), the step's tick counts, the support side and lateral mirror sign (+1 left support,
    -1 right) and the planned support foot's pose (x, y [m], yaw [rad], world)."""

    step: int
    bin: int
    n_double: int
    n_single: int
    side: str
    sign: float
    x: float
    y: float
    yaw: float

    def local(self, point: np.ndarray) -> np.ndarray:
        """A world point (2,) in this support foot's planned frame, lateral axis mirrored."""
        return _to_local(np.asarray(point, dtype=float) - (self.x, self.y), self.yaw, self.sign)


def step_phase(plan, j: int) -> StepPhase | None:
    """The :class:`StepPhase` of sample ``j`` of ``plan`` (a :class:`~zmpwalk.gait.plan.WalkPlan`),
    or ``None`` outside the walking steps (standing, the first step's start-up, the final shift)."""
    if j < 0 or j >= plan.n_samples:
        return None
    s = plan.step_index_at(j)
    if s < 1 or s >= len(plan.steps):
        return None
    st = plan.steps[s]
    n_double = plan.timing.double
    n_single = st.ss_end - st.ss_begin
    b = j - st.ss_begin + n_double
    if not 0 <= b < n_double + n_single:
        return None
    sup = st.support
    sign = 1.0 if sup.side == "left" else -1.0
    return StepPhase(s, b, n_double, n_single, sup.side, sign, sup.x, sup.y, sup.theta)


def _to_local(v: np.ndarray, yaw: float, sign: float) -> np.ndarray:
    """A vector (2,) rotated into a frame of yaw ``yaw``, its lateral part times ``sign``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] + s * v[1], (-s * v[0] + c * v[1]) * sign])


def measured_local(zmp: np.ndarray, foot_pos: np.ndarray, foot_yaw: float, sign: float):
    """The measured ZMP (2,) in the measured support foot's frame, lateral axis mirrored: the
    ZMP and the foot pose in any common frame (the robot's level frame)."""
    return _to_local(np.asarray(zmp[:2], dtype=float) - foot_pos[:2], foot_yaw, sign)


def _to_world(local: np.ndarray, ph: StepPhase) -> np.ndarray:
    """(2, ...) support-frame, mirrored values to the world frame."""
    c, s = math.cos(ph.yaw), math.sin(ph.yaw)
    lx, ly = local[0], local[1] * ph.sign
    return np.array([c * lx - s * ly, s * lx + c * ly])


class _Profile:
    """The learned coefficients of one step timing (``n_bins`` ticks), both axes."""

    def __init__(self, n_bins: int, ts: float, cfg: RepetitiveConfig, response):
        self.n_bins = n_bins
        self.ks = {ax: harmonics(n_bins, ts, cfg.max_hz, ax == "y") for ax in _AXES}
        w = {ax: 2.0 * math.pi * self.ks[ax] / (n_bins * ts) for ax in _AXES}
        self.inverse = {ax: 1.0 / response(ax, w[ax]) for ax in _AXES}  # 1 / H (R3)
        self.coeffs = {ax: np.zeros(len(self.ks[ax]), complex) for ax in _AXES}
        self.values = np.zeros((3, n_bins, 2))  # (derivative, bin, axis) in the support frame
        self.previous = self.values.copy()
        self.predicted: dict[str, np.ndarray | None] = {ax: None for ax in _AXES}
        self.weights = {ax: 1.0 for ax in _AXES}  # the last update's repeatability weights
        self.updates = 0

    def update(self, errors: np.ndarray, cfg: RepetitiveConfig, ts: float) -> None:
        """(R2)-(R5) for one step's local errors (n_bins, 2); the signal kept within
        ``cfg.limit_m``."""
        self.previous = self.values.copy()
        for a, ax in enumerate(_AXES):
            ks = self.ks[ax]
            if ks.size == 0:
                continue
            e = coefficients(errors[:, a], ks)
            w = repeatability_weight(e, self.predicted[ax], cfg.consistency)
            old = self.coeffs[ax]
            new = (1.0 - cfg.leak) * old - w * cfg.gain[a] * e * self.inverse[ax]
            values = synthesize(new, ks, self.n_bins, ts)
            peak = float(np.max(np.abs(values[0])))
            if peak > cfg.limit_m:  # anti-windup: the coefficients shrink with the signal
                new = new * (cfg.limit_m / peak)
                values *= cfg.limit_m / peak
            self.coeffs[ax] = new
            self.predicted[ax] = e + (new - old) / self.inverse[ax]  # the model's next error
            self.weights[ax] = w
            self.values[:, :, a] = values
        self.updates += 1


class RepetitiveCorrection:
    """The learned commanded-CoM offset of the walk (R1-R4): observe the ZMP error of each tick,
    learn after each complete step, give the offset for any sample.

    Args:
        cfg: the ``[repetitive]`` section.
        plant: the ``[plant]`` section (the model (R3) is built on, per axis).
        com_height, gravity, ts: the cart-table's ``h``, ``g`` and sampling period.
    """

    def __init__(self, cfg: RepetitiveConfig, plant, com_height: float, gravity: float, ts: float):
        self.cfg = cfg
        self.ts = ts
        self._models = {ax: plant_model(plant, ax, cfg.model == "full") for ax in _AXES}
        self._h_g = (com_height, gravity)
        self._profiles: dict[int, _Profile] = {}
        self._history: dict[int, tuple[np.ndarray, StepPhase | None]] = {}
        self._errors: dict[int, np.ndarray] = {}
        self._step: int | None = None
        self._step_valid = True
        self._current: StepPhase | None = None  # the phase of the last observed sample
        self._blend: tuple[int, int] | None = None  # (profile bins, ticks since its update)
        self._last = np.zeros((2, 3))
        self.skipped = 0  # steps not learned from (a disturbance, a gap in the data)

    def profile(self, ph: StepPhase) -> _Profile:
        n = ph.n_double + ph.n_single
        if n not in self._profiles:
            self._profiles[n] = _Profile(n, self.ts, self.cfg, self._response)
        return self._profiles[n]

    @property
    def updates(self) -> int:
        return sum(p.updates for p in self._profiles.values())

    def amplitude(self) -> tuple[float, float]:
        """Largest learned offset per axis [m] over the profiles (for the run's metrics)."""
        peaks = [np.max(np.abs(p.values[0]), axis=0) for p in self._profiles.values()]
        return tuple(float(v) for v in np.max(peaks, axis=0)) if peaks else (0.0, 0.0)

    def record(self, k: int, reference: np.ndarray, ph: StepPhase | None) -> None:
        """The reference ZMP (world, (2,)) the controller tracks at sample ``k``; kept relative
        to the planned support foot (the error is measured relative to the real foot)."""
        self._history[k] = (None if ph is None else ph.local(reference), ph)
        self._history.pop(k - 64, None)

    def _response(self, axis: str, omega: np.ndarray) -> np.ndarray:
        return plant_response(omega, *self._h_g, self._models[axis])

    def phase_of(self, j: int) -> StepPhase | None:
        """The recorded :class:`StepPhase` of sample ``j`` (None if not recorded or standing)."""
        entry = self._history.get(j)
        return None if entry is None else entry[1]

    def observe(self, j: int, zmp_local: np.ndarray, valid: bool = True) -> None:
        """The (bias-free) ZMP measured for sample ``j`` (the FSR delay already undone by the
        caller) in the measured support foot's frame, lateral axis mirrored
        (:func:`measured_local`); ``valid`` False marks a disturbed sample (its step is not
        learned)."""
        entry = self._history.get(j)
        if entry is None or entry[1] is None:
            return
        reference, ph = entry
        if self._step is not None and ph.step != self._step:
            self._learn()
        if ph.step != self._step:
            self._step, self._step_valid, self._errors = ph.step, True, {}
        self._current = ph
        if not (valid and np.all(np.isfinite(zmp_local))):
            self._step_valid = False
            return
        error = np.asarray(zmp_local, dtype=float) - reference
        if np.max(np.abs(error)) > self.cfg.gate_m:
            self._step_valid = False
        self._errors[ph.bin] = error

    def _learn(self) -> None:
        ph = self._current
        prof = self.profile(ph)
        if not self._step_valid or len(self._errors) != prof.n_bins:
            self.skipped += 1
            return
        errors = np.array([self._errors[b] for b in range(prof.n_bins)])
        prof.update(errors, self.cfg, self.ts)
        self._blend = (prof.n_bins, 0)

    def offset(self, ph: StepPhase | None) -> np.ndarray:
        """The commanded-CoM offset (2, 3) (rows x, y; position, velocity, acceleration; world)
        for a sample at ``ph``. Outside the walking steps the last offset decays with time
        constant ``fade_s`` (no jump when the walk stops)."""
        if ph is None:
            self._last = self._last * math.exp(-self.ts / self.cfg.fade_s)
            self._last[:, 1:] = 0.0
            return self._last.copy()
        prof = self.profile(ph)
        local = prof.values[:, ph.bin, :]
        if self._blend is not None and self._blend[0] == prof.n_bins:
            n, ticks = self._blend
            w = min(1.0, (ticks + 1) / self.cfg.blend_ticks)
            local = w * local + (1.0 - w) * prof.previous[:, ph.bin, :]
            self._blend = None if w >= 1.0 else (n, ticks + 1)
        self._last = _to_world(local.T, ph)
        return self._last.copy()
