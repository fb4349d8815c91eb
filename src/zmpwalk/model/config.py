"""Configuration of the Cart-and-Table model (paper section II)."""

from __future__ import annotations

from zmpwalk.settings import param, section


@section
class ModelConfig:
    """Cart-and-Table model parameters (eqs. 1-3)."""

    ts: float = param(0.01, gt=0.0, le=0.1, doc="sampling period Ts [s] (paper: 10 ms)")
    com_height: float = param(0.26, gt=0.0, le=2.0, doc="CoM height hc [m] (NAO: ~0.26 m)")
    gravity: float = param(9.81, gt=0.0, doc="gravity g [m/s^2]")


@section
class PlantConfig:
    """The robot's commanded-to-real CoM dynamics, as identified on the robot (``[plant]``).

    The real CoM follows the commanded one through the servos' compliance: a second-order mode
    (natural frequency ``mode_hz``, damping ratio ``damping``, static gain ``dc_gain``) behind a
    pure delay ``delay_s``. ``zmpwalk identify`` measures these on a standing robot and writes
    this section; the defaults are the simulated NAO's (docs/walking.md). The balance layer is
    designed on this model instead of the ideal cart-table.
    """

    mode_hz: float = param(
        1.7, gt=0.05, le=20.0, doc="natural frequency of the compliance mode [Hz]"
    )
    damping: float = param(0.2, ge=0.0, le=3.0, doc="damping ratio of the compliance mode")
    dc_gain: float = param(1.15, gt=0.1, le=5.0, doc="static gain real CoM / commanded CoM")
    delay_s: float = param(0.04, ge=0.0, le=0.3, doc="pure delay commanded -> real CoM [s]")
