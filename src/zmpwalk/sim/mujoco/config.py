"""Configuration of the simulated NAO: physics, servos, ground, sensors (paper section VI).

Sources of the defaults:

- physics 1 kHz, ``implicitfast``, servos kp 50 N m/rad, +-5 N m: measured in the project's
  shared notes on this NAO model (``nao-sim-facts.md``: kp 30 was too soft; 5 N m lies between
  the leg motors' nominal 1.61-2.47 N m and stall 7.78-11.97 N m torques of the Aldebaran
  motor table in ``nao_parameters.json``). Each joint's limit is
  ``min(servo_torque_limit, stall torque of its motor)`` (arms and head: 2.27-2.61 N m stall).
- Servo damping kv 1.5 N m s/rad (the notes used 0.6): the back-EMF damping of a geared DC motor
  seen at the joint is ``k_t^2 / R * N^2``; for the legs' maxon RE-max 24 (torque constant of
  order 10 mN m/A, winding resistance of order 3 ohm) and NAO's reductions 130.85 and 201.3 this
  is 0.6-1.6 N m s/rad, before the motor board's derivative term. With 0.6 the standing robot
  has a lightly damped (damping ratio ~0.07) whole-body rocking mode near 1.3 Hz that any
  sensor feedback excites; 1.5 damps it (measured: walks that fell with 0.6 complete).
- Sole contact: ``condim`` 4 adds torsional friction (0.02 m), the resistance of a rubber sole
  patch to spinning; with sliding friction only, a sole rolled onto an edge spun about its
  vertical by up to 1 rad within a few fast steps.
- Armature = rotor inertia x gear ratio^2 (gear ratios from the json ``motors`` table). The rotor
  inertias are ASSUMED (order of the maxon catalogue values for 24 mm and 17 mm ironless motors;
  no NAO source gives them).
- Fall test (torso height < 0.20 m or tilt > 0.6 rad): nao-sim-facts.md.
- Sensors: FSR delay 50 ms = 5 samples (paper, section VI "ZMP Estimation using FSR");
  ZMP bias a few mm, different per leg (paper Fig. 13: -5..+4 mm in y); noise levels assumed.
"""

from __future__ import annotations

from zmpwalk.settings import ConfigError, param, section


@section
class RobotConfig:
    """MuJoCo NAO: physics time step, joint servos, contacts, ground and fall test."""

    physics_dt: float = param(0.001, gt=0.0, le=0.01, doc="physics time step [s]")
    control_dt: float = param(
        0.01, gt=0.0, le=0.1, doc="control period: servo targets and sensors [s] (100 Hz)"
    )
    integrator: str = param(
        "implicitfast",
        choices=("implicitfast", "implicit", "Euler", "RK4"),
        doc="MuJoCo integrator",
    )
    servo_kp: float = param(50.0, gt=0.0, doc="servo position gain [N m/rad]")
    servo_kv: float = param(1.5, ge=0.0, doc="servo damping [N m s/rad] (motor back-EMF)")
    servo_torque_limit: float = param(5.0, gt=0.0, doc="servo torque limit [N m]")
    rotor_inertia_remax24: float = param(
        1.2e-7, ge=0.0, doc="rotor inertia of the leg motors (maxon RE-max 24) [kg m^2] (assumed)"
    )
    rotor_inertia_remax17: float = param(
        1.0e-8, ge=0.0, doc="rotor inertia of the arm/head motors (RE-max 17) [kg m^2] (assumed)"
    )
    armature_other: float = param(
        1e-4, ge=0.0, doc="armature of WristYaw/Hand (no motor data) [kg m^2] (assumed)"
    )
    friction: float = param(1.0, gt=0.0, le=5.0, doc="sliding friction foot-ground")
    contact_condim: int = param(
        4, choices=(3, 4), doc="contact dimensions: 3 sliding only, 4 adds torsional friction"
    )
    torsional_friction: float = param(
        0.02, ge=0.0, le=0.2, doc="torsional friction of the sole contact [m] (rubber sole patch)"
    )
    fall_height: float = param(0.20, gt=0.0, doc="fallen when the torso origin is lower [m]")
    fall_tilt: float = param(0.6, gt=0.0, le=3.2, doc="fallen when the torso tilts more [rad]")
    ground: str = param("flat", choices=("flat", "uneven"), doc="flat plane or random steps")
    ground_step_height: float = param(
        0.005, ge=0.0, le=0.05, doc="uneven ground: max height of a step cell above the plane [m]"
    )
    ground_cell_size: float = param(
        0.08, gt=0.005, le=1.0, doc="uneven ground: side of a constant-height cell [m]"
    )
    ground_flat_radius: float = param(
        0.15, ge=0.0, doc="uneven ground: flat patch around the start position [m]"
    )
    ground_seed: int = param(0, ge=0, doc="uneven ground: random seed")

    def __post_init__(self) -> None:
        ratio = self.control_dt / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ConfigError(
                f"robot.control_dt = {self.control_dt!r} must be a whole multiple of "
                f"robot.physics_dt = {self.physics_dt!r}"
            )

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return int(round(self.control_dt / self.physics_dt))


@section
class SensorConfig:
    """Sensor model on top of the ideal simulated sensors (what the paper fights, section VI).

    ``ideal`` ignores every field below ``seed``; ``realistic`` applies them: the FSR forces are
    biased so that each foot's centre of pressure shifts by its ZMP bias (so the bias of the
    combined ZMP depends on the support phase), delayed by ``fsr_delay_samples`` control ticks and
    corrupted by Gaussian noise; the encoders and the IMU get Gaussian noise.
    """

    profile: str = param("realistic", choices=("ideal", "realistic"), doc="sensor profile")
    seed: int = param(0, ge=0, doc="random seed of the sensor noise")
    fsr_delay_samples: int = param(
        5, ge=0, le=100, doc="FSR delay [control ticks] (paper: about 50 ms = 5 samples)"
    )
    fsr_noise_std: float = param(0.3, ge=0.0, doc="Gaussian noise on each FSR force [N] (assumed)")
    zmp_bias_left: tuple[float, float] = param(
        (0.002, 0.003), ge=-0.05, le=0.05, doc="CoP bias (x, y) of the left foot [m] (Fig. 13)"
    )
    zmp_bias_right: tuple[float, float] = param(
        (-0.001, -0.005), ge=-0.05, le=0.05, doc="CoP bias (x, y) of the right foot [m] (Fig. 13)"
    )
    encoder_noise_std: float = param(
        0.0005, ge=0.0, doc="Gaussian noise on each joint encoder [rad] (12-bit: 0.0015 rad/step)"
    )
    gyro_noise_std: float = param(0.01, ge=0.0, doc="Gaussian noise on the gyro [rad/s] (assumed)")
    acc_noise_std: float = param(
        0.05, ge=0.0, doc="Gaussian noise on the accelerometer [m/s^2] (assumed)"
    )
    min_foot_load: float = param(
        1.0, ge=0.0, doc="a foot's CoP is reported only above this FSR load [N]"
    )
