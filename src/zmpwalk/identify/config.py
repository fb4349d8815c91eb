"""Configuration of ``zmpwalk identify`` (``[identify]``): the experiments and their safety limits.

The defaults are bounded for a real NAO standing on both feet: CoM target steps of 5 mm (the
size of the step responses in docs/design/identification.md) and a 2 mm chirp, both far
inside the support
polygon (the ZMP moves by about the CoM offset times ``1 + (2 pi f)^2 h / g``), every excitation
starting and ending at rest, and an abort as soon as the torso tilts or the CoM strays.
"""

from __future__ import annotations

from zmpwalk.settings import ConfigError, param, section


@section
class IdentifyConfig:
    """Identification experiments on the standing robot (steps and a chirp of the CoM target)."""

    axes: str = param("xy", choices=("x", "y", "xy"), doc="axes to identify, one after the other")
    step_amplitude: float = param(
        0.005, gt=0.0, le=0.01, doc="CoM target step [m] (+a, 0, -a, 0 per axis)"
    )
    step_hold_s: float = param(2.5, ge=1.0, le=10.0, doc="hold after each step [s]")
    chirp_amplitude: float = param(
        0.002, ge=0.0, le=0.005, doc="CoM target chirp amplitude [m] (0: no chirp)"
    )
    chirp_f0_hz: float = param(0.3, gt=0.0, le=2.0, doc="chirp start frequency [Hz]")
    chirp_f1_hz: float = param(4.0, gt=0.5, le=6.0, doc="chirp end frequency [Hz]")
    chirp_duration_s: float = param(12.0, ge=4.0, le=60.0, doc="chirp length [s]")
    ramp_s: float = param(
        1.0, ge=0.2, le=5.0, doc="ramp into the stance, and the chirp's taper at either end [s]"
    )
    settle_s: float = param(1.5, ge=0.5, le=10.0, doc="rest before each axis's experiments [s]")
    tilt_limit: float = param(
        0.15, gt=0.0, le=0.5, doc="abort when the torso tilt departs from its start by more [rad]"
    )
    com_error_limit: float = param(
        0.03, gt=0.0, le=0.1, doc="abort when the measured CoM strays this far from the target [m]"
    )
    ik_iterations: int = param(
        10, ge=1, le=50, doc="torso-placement iterations: the CoM target is reached exactly"
    )
    max_delay_s: float = param(0.2, gt=0.0, le=0.3, doc="largest delay the fits consider [s]")

    def __post_init__(self) -> None:
        if self.chirp_f1_hz <= self.chirp_f0_hz:
            raise ConfigError(
                f"identify.chirp_f1_hz = {self.chirp_f1_hz!r} must exceed "
                f"identify.chirp_f0_hz = {self.chirp_f0_hz!r}"
            )
        if self.chirp_amplitude > 0 and 2 * self.ramp_s >= self.chirp_duration_s:
            raise ConfigError(
                f"identify.chirp_duration_s = {self.chirp_duration_s!r} must exceed twice "
                f"identify.ramp_s = {self.ramp_s!r} (the tapers)"
            )
