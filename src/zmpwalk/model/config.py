"""Configuration of the Cart-and-Table model (paper section II)."""

from __future__ import annotations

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

    The real CoM follows the commanded one through the servos' compliance: a second-order mode
    (natural frequency ``mode_hz``, damping ratio ``damping``, static gain ``dc_gain``) behind a
    pure delay ``delay_s``. ``zmpwalk identify`` measures these on a standing robot and writes
    this section; the defaults are an early rough reading of the simulated NAO (docs/walking.md,
    "Identifying the robot", has what ``zmpwalk identify`` measures on it). The balance layer is
    designed on this model instead of the ideal cart-table. The scalar keys are the forward (x)
    axis and, unless the optional ``_y`` keys say otherwise, the lateral one (:meth:`axis`): on
    the simulated NAO the lateral mode is about twice as fast (docs/walking.md, "Identifying the
    robot").
    """

    mode_hz: float = param(
        1.7, gt=0.05, le=20.0, doc="natural frequency of the compliance mode [Hz]"
    )
    damping: float = param(0.2, ge=0.0, le=3.0, doc="damping ratio of the compliance mode")
    dc_gain: float = param(1.15, gt=0.1, le=5.0, doc="static gain real CoM / commanded CoM")
    delay_s: float = param(0.04, ge=0.0, le=0.3, doc="pure delay commanded -> real CoM [s]")
    mode_hz_y: float | None = param(
        None, gt=0.05, le=20.0, doc="lateral (y) mode frequency [Hz] if it differs (else mode_hz)"
    )
    damping_y: float | None = param(
        None, ge=0.0, le=3.0, doc="lateral (y) damping ratio if it differs (else damping)"
    )
    dc_gain_y: float | None = param(
        None, gt=0.1, le=5.0, doc="lateral (y) static gain if it differs (else dc_gain)"
    )
    delay_s_y: float | None = param(
        None, ge=0.0, le=0.3, doc="lateral (y) pure delay [s] if it differs (else delay_s)"
    )

    def axis(self, name: str) -> tuple[float, float, float, float]:
        """``(mode_hz, damping, dc_gain, delay_s)`` of axis ``"x"`` (the scalar keys) or ``"y"``
        (the ``_y`` keys where given, else the scalar ones)."""
        scalar = (self.mode_hz, self.damping, self.dc_gain, self.delay_s)
        if name == "x":
            return scalar
        if name != "y":
            raise ValueError(f"axis must be 'x' or 'y', got {name!r}")
        lateral = (self.mode_hz_y, self.damping_y, self.dc_gain_y, self.delay_s_y)
        return tuple(s if v is None else v for s, v in zip(scalar, lateral, strict=True))
