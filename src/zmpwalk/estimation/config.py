"""Configuration of the state estimators (paper sections III and VI)."""

from __future__ import annotations

from zmpwalk.settings import param, section


@section
class EstimationConfig:
    """Luenberger observer (eqs. 11-12, 37-39) and FSR delay Kalman filter (section VI).

    The paper gives no observer or filter weights; the defaults are documented in
    :mod:`zmpwalk.estimation.observer` and :mod:`zmpwalk.estimation.delay_filter`.
    """

    observer_q: float = param(
        1.0,
        gt=0.0,
        doc="Q_obs = q b b^T of the observer's dual LQR: unmodelled jerk variance [(m/s^3)^2]",
    )
    observer_r_com: float = param(
        1e-6, gt=0.0, doc="R_obs on the encoder CoM measurement [m^2] (1 mm std)"
    )
    observer_r_zmp: float = param(
        2.5e-5, gt=0.0, doc="R_obs on the FSR ZMP measurement [m^2] (5 mm std)"
    )
    observer_q_bias: float = param(
        1e-9, gt=0.0, doc="random-walk weight of the ZMP bias state (eqs. 37-39) [m^2]"
    )
    bias_state: bool = param(True, doc="estimate a constant ZMP bias (eqs. 37-39)")
    delay_filter: bool = param(True, doc="Kalman filter compensating the FSR delay (section VI)")
    fsr_delay_samples: int = param(
        5,
        ge=0,
        le=50,
        doc="FSR delay d [samples] the delay filter is designed for (paper: 5 = 50 ms); the "
        "robot's own delay is a property of the robot (sensors.fsr_delay_samples in simulation)",
    )
    delay_process_var: float = param(
        1e-6, gt=0.0, doc="delay filter: variance of the observer's ZMP increment error [m^2]"
    )
    delay_measurement_var: float = param(
        2.5e-5, gt=0.0, doc="delay filter: variance of the FSR ZMP noise [m^2] (5 mm std)"
    )
