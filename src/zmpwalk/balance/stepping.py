"""Push recovery by stepping: an early capture-point deviation and where the next foot must land.

Three parts (equations S1-S3 of docs/design/balance.md, "Push recovery by stepping"):

- :class:`EncoderCapturePoint`: the capture-point deviation ``e = xi - xi_cmd`` (B1) from the
  encoder CoM (eq. 11, legged odometry) and its velocity by a two-tick difference, without the
  estimator. The estimated state registers a push 60-100 ms late (the FSR delay filter and the
  observer trust the model's jerk); the joint encoders see the body move within a tick.
- :func:`touchdown_deviation` and :func:`capture_step`: while the ankle holds the CoP at the sole
  edge, the deviation grows from the excess over what the ankle can hold (S1), and the foot is
  placed on the deviation expected at touchdown less what the next ankle absorbs (S2).
- the plan then absorbs the push (:meth:`~zmpwalk.balance.layer.BalanceLayer.landing_jump`):
  once the adjusted foot lands, the commanded CoM state is moved onto the estimate, so the
  predictive controller plans from where the robot is rather than pulling it back to its plan.

Notation as in :mod:`zmpwalk.balance.design`: ``omega = sqrt(g/h)``; per axis ``e`` the
capture-point deviation from the plan and ``dp`` the ZMP's deviation from the plan, with
``e_dot = omega (e - dp)``. With the CoP held at its limit ``dp_max`` (same sign as ``e``)

    e(t) = dp_max + (e0 - dp_max) exp(omega t)          for |e0| > |dp_max|        (S1)

and the foot lands at the offset ``sign(e) max(|e(t_td)| - absorb, 0)`` from its planned
target (S2): the next support then holds the remaining ``absorb`` with its ankle. The rule
steps when ``|e|`` exceeds what the ankle holds by ``step_excess``; from ``step_lead_phase`` of
the swing on it compares the deviation ``lead`` ahead instead, at its measured rate while that
rate grows ``|e|`` (a push still acting, which S1 does not model):

    e_ahead = e + e_dot_measured lead                                                 (S3)
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "EncoderCapturePoint", "touchdown_deviation", "capture_step", "ankle_reach", "lead_deviation",
]


class EncoderCapturePoint:
    """Capture-point deviation (2,) from the encoder CoM, by a two-tick velocity difference.

    ``update(c_enc, x_cmd)`` takes the encoder CoM (2,) [m, world] of this tick and the commanded
    CoM state (2, 3) of the same instant; returns ``e = (c - c_cmd) + (v - v_cmd) / omega``
    where ``v = (c_k - c_{k-2}) / (2 ts)`` (zero until two readings exist).
    """

    def __init__(self, omega: float, ts: float):
        if not (omega > 0 and ts > 0):
            raise ValueError(f"omega and ts must be > 0, got {omega!r}, {ts!r}")
        self.omega = float(omega)
        self.ts = float(ts)
        self.reset()

    def reset(self) -> None:
        self._history: list[np.ndarray] = []
        self._rebase = False
        self.deviation = np.zeros(2)

    def rebase(self) -> None:
        """The encoder CoM's base (the odometry's support foot) moves before the next reading:
        that reading's jump is not motion. The earlier readings are moved by the jump between
        the next reading and its extrapolation at the last velocity, so the velocity goes on
        (a jump of the base would read as a velocity spike, and a spike as a push)."""
        self._rebase = True

    def _shift_history(self, c: np.ndarray) -> None:
        h = self._history
        if len(h) >= 2:
            predicted = h[-1] + (h[-1] - h[-2])
            self._history = [x + (c - predicted) for x in h]
        elif h:
            self._history = [x + (c - h[-1]) for x in h]

    def update(self, com_enc: np.ndarray, x_cmd: np.ndarray) -> np.ndarray:
        c = np.asarray(com_enc, dtype=float)[:2]
        if self._rebase:
            self._shift_history(c)
            self._rebase = False
        self._history = (self._history + [c])[-3:]
        x_cmd = np.asarray(x_cmd, dtype=float)
        if len(self._history) < 3:
            self.deviation = c - x_cmd[:, 0]
            return self.deviation
        v = (self._history[-1] - self._history[0]) / (2.0 * self.ts)
        self.deviation = (c - x_cmd[:, 0]) + (v - x_cmd[:, 1]) / self.omega
        return self.deviation


def ankle_reach(p_plan: np.ndarray, sole: np.ndarray, half: tuple[float, float], direction):
    """How far (2,) [m, >= 0] the CoP can move from the plan's ZMP ``p_plan`` (2,) towards
    ``sign(direction)`` on each world axis inside the sole rectangle (pose ``sole`` 4x4,
    half sizes ``half`` already less the CoP margin), one axis at a time."""
    p = np.asarray(p_plan, dtype=float)
    rot = sole[:2, :2]
    out = np.zeros(2)
    for i in range(2):
        d = np.zeros(2)
        d[i] = 1.0 if direction[i] >= 0 else -1.0
        local = rot.T @ (p - sole[:2, 3])
        dl = rot.T @ d
        # largest s >= 0 with |local + s dl| <= half on both sole axes
        s = math.inf
        for j in range(2):
            if abs(dl[j]) > 1e-12:
                bound = (half[j] if dl[j] > 0 else -half[j]) - local[j]
                s = min(s, max(bound / dl[j], 0.0))
        out[i] = 0.0 if not math.isfinite(s) else s
    return out


def touchdown_deviation(e: np.ndarray, reach: np.ndarray, omega: float, time_left: float):
    """Capture-point deviation (2,) at touchdown ``time_left`` [s] from now (S1).

    ``e`` (2,) the deviation now, ``reach`` (2,) >= 0 how far the ankle can move the CoP towards
    it (:func:`ankle_reach`). Where ``|e| <= reach`` the ankle holds it (the deviation stays
    ``e``, the feedback shrinks it); beyond, the excess grows with ``exp(omega t)``.
    """
    e = np.asarray(e, dtype=float)
    reach = np.asarray(reach, dtype=float)
    excess = np.maximum(np.abs(e) - reach, 0.0)
    grown = np.minimum(np.abs(e), reach) + excess * math.exp(omega * max(time_left, 0.0))
    return np.sign(e) * grown


def capture_step(e_touchdown: np.ndarray, absorb: np.ndarray) -> np.ndarray:
    """Landing offset (2,) [m] from the planned target for the deviation at touchdown (S2):
    ``sign(e) max(|e| - absorb, 0)``, ``absorb`` (2,) the CoP travel left to the next ankle."""
    e = np.asarray(e_touchdown, dtype=float)
    return np.sign(e) * np.maximum(np.abs(e) - np.asarray(absorb, dtype=float), 0.0)


def lead_deviation(e: np.ndarray, recent, ts: float, lead_s) -> np.ndarray:
    """The deviation (2,) ``lead_s`` (2,) [s] ahead of ``e`` (2,) for the step trigger (S3):
    ``e + e_dot lead_s`` per axis where the rate ``e_dot`` (the two-tick difference of the last
    three deviations ``recent``, oldest first, ``ts`` [s] apart) grows ``|e|``; ``e`` elsewhere
    (a deviation that shrinks or holds is not extrapolated)."""
    e = np.asarray(e, dtype=float)
    lead = np.asarray(lead_s, dtype=float)
    if len(recent) < 3 or not lead.any():
        return e
    rate = (np.asarray(recent[-1]) - np.asarray(recent[0])) / (2.0 * ts)
    growing = np.sign(rate) == np.sign(e)
    return np.where(growing, e + rate * lead, e)
