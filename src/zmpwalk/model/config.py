"""Configuration of the Cart-and-Table model (paper section II)."""

from __future__ import annotations

import math

from zmpwalk.settings import param, section


@section
class ModelConfig:
    """Cart-and-Table model parameters (eqs. 1-3)."""

    ts: float = param(0.01, gt=0.0, le=0.1, doc="sampling period Ts [s] (paper: 10 ms)")
    com_height: float = param(
        0.26, ge=0.206, le=0.273,
        doc="CoM height hc [m] (NAO: ~0.26 m; the simulated NAO stands in the walk stance from "
        "0.206 to 0.273 m, its joint limits)",
    )  # fmt: skip
    gravity: float = param(9.81, gt=0.0, doc="gravity g [m/s^2]")


@section
class PlantConfig:
    """The robot's commanded-to-real CoM dynamics, as identified on the robot (``[plant]``).

    The real CoM follows the commanded one through the servos' compliance (eq. P1 of
    :mod:`zmpwalk.identify.model`): a share ``fast_share`` within a first-order lag
    ``fast_lag_s`` (the legs follow their joint targets almost at once), the rest through a
    second-order mode (natural frequency ``mode_hz``, damping ratio ``damping``), all with the
    static gain ``dc_gain`` behind a pure delay ``delay_s``; ``fast_share = 0`` is the plain mode.
    ``zmpwalk identify`` measures these on a standing robot and writes this section; the
    defaults are what it identifies on the default simulated NAO (``servo_kp`` 50, realistic
    sensors, seed 0; docs/design/identification.md). The scalar keys are the forward
    (x) axis and, unless the optional ``_y`` keys say otherwise, the lateral one (:meth:`axis`).
    The balance layer is designed on this model: its ZMP lag is the model's mean lag
    (:meth:`lag_s`, eq. P2) per axis.
    """

    mode_hz: float = param(
        1.719, gt=0.05, le=20.0, doc="natural frequency of the compliance mode [Hz]"
    )
    damping: float = param(0.235, ge=0.0, le=3.0, doc="damping ratio of the compliance mode")
    dc_gain: float = param(1.232, gt=0.1, le=5.0, doc="static gain real CoM / commanded CoM")
    delay_s: float = param(0.0, ge=0.0, le=0.3, doc="pure delay commanded -> real CoM [s]")
    fast_share: float = param(
        0.169, ge=0.0, le=0.9,
        doc="share of the CoM following its command within fast_lag_s, beside the mode (0: the "
        "plain mode)",
    )  # fmt: skip
    fast_lag_s: float = param(
        0.0309, ge=0.0, le=0.3, doc="first-order time constant of the fast share [s]"
    )
    mode_hz_y: float | None = param(
        3.566, gt=0.05, le=20.0, doc="lateral (y) mode frequency [Hz] if it differs (else mode_hz)"
    )
    damping_y: float | None = param(
        0.391, ge=0.0, le=3.0, doc="lateral (y) damping ratio if it differs (else damping)"
    )
    dc_gain_y: float | None = param(
        1.070, gt=0.1, le=5.0, doc="lateral (y) static gain if it differs (else dc_gain)"
    )
    delay_s_y: float | None = param(
        0.0, ge=0.0, le=0.3, doc="lateral (y) pure delay [s] if it differs (else delay_s)"
    )
    fast_share_y: float | None = param(
        0.054, ge=0.0, le=0.9, doc="lateral (y) fast share if it differs (else fast_share)"
    )
    fast_lag_s_y: float | None = param(
        0.0108, ge=0.0, le=0.3, doc="lateral (y) fast time constant [s] if it differs "
        "(else fast_lag_s)",
    )  # fmt: skip

    def _pick(self, name: str, scalar: tuple, lateral: tuple) -> tuple:
        if name == "x":
            return scalar
        if name != "y":
            raise ValueError(f"axis must be 'x' or 'y', got {name!r}")
        return tuple(s if v is None else v for s, v in zip(scalar, lateral, strict=True))

    def axis(self, name: str) -> tuple[float, float, float, float]:
        """``(mode_hz, damping, dc_gain, delay_s)`` of axis ``"x"`` (the scalar keys) or ``"y"``
        (the ``_y`` keys where given, else the scalar ones)."""
        return self._pick(
            name, (self.mode_hz, self.damping, self.dc_gain, self.delay_s),
            (self.mode_hz_y, self.damping_y, self.dc_gain_y, self.delay_s_y),
        )  # fmt: skip

    def fast(self, name: str) -> tuple[float, float]:
        """``(fast_share, fast_lag_s)`` of axis ``"x"`` or ``"y"`` (as :meth:`axis`)."""
        return self._pick(
            name, (self.fast_share, self.fast_lag_s), (self.fast_share_y, self.fast_lag_s_y)
        )

    def lag_s(self, name: str) -> float:
        """Mean lag [s] of axis ``name`` (eq. P2): ``delay_s + fast_share fast_lag_s + (1 -
        fast_share) 2 damping / (2 pi mode_hz)``, the centroid of the impulse response (how far
        the real CoM trails a slow command)."""
        mode_hz, damping, _, delay = self.axis(name)
        share, fast_lag = self.fast(name)
        return delay + share * fast_lag + (1 - share) * 2 * damping / (2 * math.pi * mode_hz)
