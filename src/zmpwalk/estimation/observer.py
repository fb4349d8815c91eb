"""Luenberger observers of the Cart-and-Table state (paper eqs. 11-12 and 37-39), per axis.

Both observers are predictors (eq. 12): ``update(u(k), y_m(k))`` returns ``x_hat(k+1)`` from
``x_hat(k)``, the jerk applied at ``k`` and the measurement ``y_m(k)``::

    x_hat(k+1) = A x_hat(k) + b u(k) + L_obs (y_m(k) - C_m x_hat(k)).

Measurements (eq. 11): ``y_m = [c_ENC; z_FSR]``, the encoder CoM and the FSR ZMP,
``C_m = [[1, 0, 0], [1, 0, -hc/g]]``. :class:`BiasObserver` adds a constant ZMP bias to the
state (eqs. 37-39): ``x~ = [c, c_dot, c_ddot, z_bias]``, ``A~ = blkdiag(A, 1)``,
``b~ = [b; 0]``, ``C~_m = [[1, 0, 0, 0], [1, 0, -hc/g, 1]]``.

Gain design. ``L_obs`` is the transposed LQR gain of the dual system ``(Phi^T, C_m^T, Q, R)``
(:func:`zmpwalk.model.lq.dual_lqr_observer_gain`), i.e. the steady-state Kalman predictor gain
for process covariance ``Q`` and measurement covariance ``R``. The paper designs it on
``Phi = A - b Gx^T`` (eq. 12's text), but its observer predicts with ``A`` and the true input, so
the estimation error obeys ``e(k+1) = (A - L_obs C_m) e(k)`` whatever the controller: only a design
on ``Phi = A`` guarantees that this is stable. For the NAO's preview gains the paper's design
gives ``spectral_radius(A - L C)`` of 1.004 to 1.06 for ``q`` from 0.01 to 100 (an unstable
observer; see the tests), so by default (``gx=None``) we design on ``A``. Passing ``gx`` selects
the paper's design and raises ``ValueError`` if the resulting ``A - L C`` is not stable.

Weights. ``Q`` is the process covariance per sample: a scalar ``q`` is the variance of an
unmodelled jerk [(m/s^3)^2] entering where the input does, ``Q = q b b^T`` (a 3x3 matrix is used
as given). Shaping ``Q`` by ``b`` makes the three error components converge at similar rates; a
scaled identity leaves a slow velocity/acceleration error mode (time constant ~5 s for
``1e-8 I``). ``R = diag(r_com, r_zmp)`` are the measurement variances; the defaults assume 1 mm
(encoder kinematics) and 5 mm (FSR) standard deviations. The default ``q = 0.1`` puts the
estimation error poles at ``|lambda|`` 0.93-0.965 (the CoM and ZMP errors caused by an initial
error of 2 cm, 0.1 m/s or 0.5 m/s^2 fall below 0.5 mm within ~1.1 s) and averages the FSR noise.
A much larger ``q`` passes the noise on to the controller (whose ``Gx`` is large), and with a
50 ms FSR delay the whole loop destabilises for ``q`` of order 100. The bias state's random-walk
variance ``q_bias`` (1e-9 m^2 per sample) keeps the bias a slowly varying quantity (time
constant 1.6 s), not a copy of the innovation.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from zmpwalk.estimation.config import EstimationConfig
from zmpwalk.model.cart_table import CartTable
from zmpwalk.model.lq import dual_lqr_observer_gain, spectral_radius, weight_matrix

__all__ = [
    "LuenbergerObserver",
    "BiasObserver",
    "EstimatorChain",
    "DEFAULT_Q",
    "DEFAULT_Q_BIAS",
    "DEFAULT_R",
]

_DEFAULTS = EstimationConfig()  # one owner of the default weights: the [estimation] section
DEFAULT_Q = _DEFAULTS.observer_q
DEFAULT_Q_BIAS = _DEFAULTS.observer_q_bias
DEFAULT_R = (_DEFAULTS.observer_r_com, _DEFAULTS.observer_r_zmp)


def _check_r(r) -> np.ndarray:
    arr = np.asarray(r, dtype=float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ValueError(f"r must be two positive variances (r_com, r_zmp), got {r!r}")
    return np.diag(arr)


def _process_covariance(q, b: np.ndarray) -> np.ndarray:
    """``Q = q b b^T`` for a scalar jerk variance ``q > 0``; a 3x3 PSD matrix as given."""
    if np.ndim(q) == 0:
        if isinstance(q, bool) or not isinstance(q, (int, float, np.floating, np.integer)):
            raise ValueError(f"q must be a positive jerk variance or a 3x3 matrix, got {q!r}")
        if not (math.isfinite(q) and q > 0.0):
            raise ValueError(f"q must be finite and > 0, got {q!r}")
        return float(q) * np.outer(b, b)
    return weight_matrix("q", q, 3)


def _check_gx(gx) -> np.ndarray | None:
    if gx is None:
        return None
    gx = np.asarray(gx, dtype=float)
    if gx.shape != (3,) or not np.all(np.isfinite(gx)):
        raise ValueError(f"gx must be None or 3 finite state-feedback gains, got {gx!r}")
    return gx


class _PredictorObserver:
    """Common machinery: ``x(k+1) = A x + b u + L (y - C x)`` with a validated design."""

    _n: int

    @property
    def n_states(self) -> int:
        """Length of the state vector (3, or 4 with the ZMP bias)."""
        return self._n

    def _setup(self, a, b, c_m, phi, q, r, x0) -> None:
        self.A = a
        self.b = b
        self.c_m = c_m
        self.q = q
        self.r = r
        try:
            self.gain = dual_lqr_observer_gain(phi, c_m, q, r)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ValueError(
                f"no stabilising observer gain for these weights (q and r; {exc})"
            ) from None
        self.error_matrix = a - self.gain @ c_m
        rho = spectral_radius(self.error_matrix)
        if rho >= 1.0 and phi is a:  # cannot happen for a design on A; guard anyway
            raise ValueError(f"the observer is unstable (spectral radius of A - L C = {rho:.4f})")
        if rho >= 1.0:
            raise ValueError(
                f"gx: the observer designed on A - b gx^T gives an unstable estimation error "
                f"(spectral radius of A - L C = {rho:.4f} >= 1); design on A (gx=None) instead"
            )
        self.spectral_radius = rho
        # x(k+1) = F x + b u + L y, F = A - L C precomputed
        self._f = self.error_matrix
        self._l = self.gain
        self._b = b
        self.reset(x0)

    def reset(self, x0=None) -> None:
        """Restart from ``x0`` (default zeros)."""
        if x0 is None:
            self._x = np.zeros(self._n)
            return
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (self._n,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be {self._n} finite numbers, got {x0!r}")
        self._x = x0.copy()

    @property
    def x_hat(self) -> np.ndarray:
        """The current estimate ``x_hat(k)`` (predicted from data up to ``k-1``)."""
        return self._x.copy()

    @property
    def predicted_measurement(self) -> np.ndarray:
        """``C_m x_hat(k)``: the expected ``[c_ENC, z_FSR]`` at the current sample."""
        return self.c_m @ self._x

    def update(self, u: float, y_m) -> np.ndarray:
        """One step of eq. 12: ``x_hat(k+1)`` from ``u(k)`` and ``y_m(k) = [c_ENC, z_FSR]``."""
        y = np.asarray(y_m, dtype=float)
        if y.shape != (2,):
            raise ValueError(f"y_m must be [c_ENC, z_FSR] of shape (2,), got {y.shape}")
        x_next = self._f @ self._x + self._b * u + self._l @ y
        if not np.all(np.isfinite(x_next)):
            if not math.isfinite(u):
                raise ValueError(f"u must be finite, got {u!r}")
            raise ValueError(f"y_m must be finite, got {y!r}")
        self._x = x_next
        return x_next.copy()


class LuenbergerObserver(_PredictorObserver):
    """Observer of ``[c, c_dot, c_ddot]`` from the encoder CoM and the FSR ZMP (eqs. 11-12).

    ``q``: process covariance (a jerk variance, ``Q = q b b^T``, or a 3x3 matrix), ``r``: the two
    measurement variances ``(r_com, r_zmp)``; ``gx``: ``None`` to design on ``A`` (default) or
    the preview gain to use the paper's design on ``A - b gx^T`` (checked for stability).
    """

    _n = 3

    def __init__(self, model: CartTable, gx=None, q=DEFAULT_Q, r=DEFAULT_R, x0=None):
        if not isinstance(model, CartTable):
            raise ValueError(f"model must be a CartTable, got {type(model).__name__}")
        self.model = model
        gx = _check_gx(gx)
        q_m = _process_covariance(q, model.b)
        r_m = _check_r(r)
        a, b = model.A, model.b
        c_m = np.vstack(([1.0, 0.0, 0.0], model.c))
        phi = a if gx is None else a - np.outer(b, gx)
        self._setup(a, b, c_m, phi, q_m, r_m, x0)

    @classmethod
    def from_config(cls, model: CartTable, cfg, gx=None) -> LuenbergerObserver:
        """Build from a :class:`zmpwalk.estimation.config.EstimationConfig`."""
        return cls(model, gx=gx, q=cfg.observer_q, r=(cfg.observer_r_com, cfg.observer_r_zmp))

    @property
    def state(self) -> np.ndarray:
        """Estimated CoM state ``[c, c_dot, c_ddot]`` for the controller."""
        return self._x.copy()

    @property
    def zmp(self) -> float:
        """Estimated ZMP ``c^T x_hat``."""
        return float(self.model.c @ self._x)


class BiasObserver(_PredictorObserver):
    """Observer of ``[c, c_dot, c_ddot, z_bias]`` with a constant FSR ZMP bias (eqs. 37-39).

    ``q``: process covariance of the CoM states (as for :class:`LuenbergerObserver`), ``q_bias``:
    random-walk variance of the bias [m^2]; ``r``: ``(r_com, r_zmp)``. The ZMP measurement is
    ``z + z_bias``; :attr:`zmp` is the bias-free estimate and :attr:`bias` the estimated bias.
    """

    _n = 4

    def __init__(self, model: CartTable, gx=None, q=DEFAULT_Q, q_bias=DEFAULT_Q_BIAS,
                 r=DEFAULT_R, x0=None):
        if not isinstance(model, CartTable):
            raise ValueError(f"model must be a CartTable, got {type(model).__name__}")
        self.model = model
        gx = _check_gx(gx)
        q3 = _process_covariance(q, model.b)
        if isinstance(q_bias, bool) or not isinstance(q_bias, (int, float)) or not (
            math.isfinite(q_bias) and q_bias > 0
        ):
            raise ValueError(f"q_bias must be a finite number > 0, got {q_bias!r}")
        q_m = np.zeros((4, 4))
        q_m[:3, :3] = q3
        q_m[3, 3] = float(q_bias)
        r_m = _check_r(r)
        a = np.eye(4)
        a[:3, :3] = model.A  # eq. 38
        b = np.concatenate((model.b, [0.0]))
        c_m = np.array([[1.0, 0.0, 0.0, 0.0], [*model.c, 1.0]])  # eq. 39 and the measurement
        phi = a if gx is None else a - np.outer(b, np.concatenate((gx, [0.0])))
        self._setup(a, b, c_m, phi, q_m, r_m, x0)

    @classmethod
    def from_config(cls, model: CartTable, cfg, gx=None) -> BiasObserver:
        """Build from a :class:`zmpwalk.estimation.config.EstimationConfig`."""
        return cls(model, gx=gx, q=cfg.observer_q, q_bias=cfg.observer_q_bias,
                   r=(cfg.observer_r_com, cfg.observer_r_zmp))

    @property
    def state(self) -> np.ndarray:
        """Estimated CoM state ``[c, c_dot, c_ddot]`` for the controller."""
        return self._x[:3].copy()

    @property
    def bias(self) -> float:
        """Estimated FSR ZMP bias [m]."""
        return float(self._x[3])

    @property
    def zmp(self) -> float:
        """Estimated (bias-free) ZMP ``c^T x_hat[:3]``."""
        return float(self.model.c @ self._x[:3])


class EstimatorChain:
    """The paper's estimation scheme (Fig. 10) for both axes: FSR delay filter + observers.

    Per sample ``k``: the controllers read :attr:`state` (``x_hat(k)``, shape (2, 3)), apply
    ``u(k)``, and :meth:`update` is given ``u(k)``, the encoder CoM and the (delayed) FSR ZMP. The
    observer's predicted FSR reading ``C_m x_hat`` supplies the increments ``dz(k)`` of the
    :class:`~zmpwalk.estimation.delay_filter.DelayKalmanFilter`, whose synchronised output
    ``z(k|k-d)`` replaces the FSR ZMP in ``y_m`` (section VI). ``cfg.bias_state`` selects
    :class:`BiasObserver` (eqs. 37-39) or :class:`LuenbergerObserver`; ``cfg.delay_filter``
    switches the delay filter (off: the raw FSR reading is used as if it were current).

    Both axes share the observer's ``A``, ``b``, ``C_m`` and gain ``L``, so the chain runs them
    stacked: the rows of one (2, n + 3) buffer ``[x_hat^T | u | c_ENC | z_sync]`` are advanced by
    one product with ``[F^T; b^T; L^T]`` (``F = A - L C_m``), which is eq. 12 for both axes at
    once (equal to two :class:`LuenbergerObserver`/:class:`BiasObserver` runs up to rounding;
    ``tests/test_observer_chain_fast.py``).
    """

    def __init__(self, model: CartTable, cfg=None, gx=None):
        from zmpwalk.estimation.config import EstimationConfig
        from zmpwalk.estimation.delay_filter import DelayKalmanFilter

        cfg = EstimationConfig() if cfg is None else cfg
        self.cfg = cfg
        self._cls = BiasObserver if cfg.bias_state else LuenbergerObserver
        self.design = self._cls.from_config(model, cfg, gx=gx)  # the per-axis observer design
        obs = self.design
        n = obs.n_states
        self._n = n
        # x(k+1)^T = [x^T, u, y^T] @ [F^T; b^T; L^T]; one more column gives the predicted FSR
        # reading C_m[1] x(k+1) of the new estimate
        self._fsr_row = obs.c_m[1].copy()
        step = np.vstack((obs.error_matrix.T, obs.b[None, :], obs.gain.T))
        self._step_matrix = np.column_stack((step, step @ self._fsr_row))
        self._zmp_row = model.c.copy()  # bias-free ZMP c^T x[:3]
        self._buffer = np.zeros((2, n + 3))  # [x_hat^T | u | c_ENC | z_sync] per axis
        self.delay_filter = DelayKalmanFilter.from_config(cfg, axes=2) if cfg.delay_filter else None
        self.reset()

    @property
    def observers(self) -> list[_PredictorObserver]:
        """Per-axis observers (x, y) holding the current estimates (new objects, a snapshot)."""
        out = []
        for axis in range(2):
            obs = copy.copy(self.design)
            obs.reset(self._buffer[axis, : self._n])
            out.append(obs)
        return out

    def reset(self, state=None) -> None:
        """Restart the observers from ``state`` (2, 3) (default zeros, zero bias)."""
        if state is not None:
            state = np.asarray(state, dtype=float)
            if state.shape != (2, 3) or not np.all(np.isfinite(state)):
                raise ValueError(f"state must be a finite (2, 3) array, got {state!r}")
        self._buffer[:] = 0.0
        if state is not None:
            self._buffer[:, :3] = state
        self._predicted = self._buffer[:, : self._n] @ self._fsr_row  # C_m[1] x_hat(k)
        self._previous = self._predicted
        if self.delay_filter is not None:
            self.delay_filter.reset(self._previous)

    @property
    def state(self) -> np.ndarray:
        """Estimated CoM states, shape (2, 3): rows x and y."""
        return self._buffer[:, :3].copy()

    @property
    def zmp(self) -> np.ndarray:
        """Estimated (bias-free) ZMP (x, y)."""
        return self._buffer[:, :3] @ self._zmp_row

    @property
    def bias(self) -> np.ndarray:
        """Estimated FSR ZMP bias (x, y); zeros without the bias state."""
        if self._n == 4:
            return self._buffer[:, 3].copy()
        return np.zeros(2)

    def update(self, u, com_enc, zmp_fsr) -> np.ndarray:
        """Advance with ``u(k)``, ``c_ENC(k)`` and ``z_FSR(k-d)`` (each (2,)); returns ``state``."""
        u = np.asarray(u, dtype=float)
        com_enc = np.asarray(com_enc, dtype=float)
        zmp_fsr = np.asarray(zmp_fsr, dtype=float)
        if u.shape != (2,) or com_enc.shape != (2,) or zmp_fsr.shape != (2,) or not (
            math.isfinite(u[0] + u[1] + com_enc[0] + com_enc[1] + zmp_fsr[0] + zmp_fsr[1])
        ):
            for name, arr in (("u", u), ("com_enc", com_enc), ("zmp_fsr", zmp_fsr)):
                if arr.shape != (2,) or not np.all(np.isfinite(arr)):
                    raise ValueError(f"{name} must be 2 finite numbers (x, y), got {arr!r}")
        buf, n = self._buffer, self._n
        if self.delay_filter is not None:
            predicted = self._predicted
            z_sync = self.delay_filter.advance_unchecked(predicted - self._previous, zmp_fsr)
            self._previous = predicted
        else:
            z_sync = zmp_fsr
        buf[:, n] = u
        buf[:, n + 1] = com_enc
        buf[:, n + 2] = z_sync
        out = buf @ self._step_matrix  # (2, n + 1): x_hat(k+1)^T and C_m[1] x_hat(k+1)
        buf[:, :n] = out[:, :n]
        self._predicted = out[:, n]
        return buf[:, :3].copy()
