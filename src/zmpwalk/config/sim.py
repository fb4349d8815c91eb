"""Configuration of the simulated NAO: physics, servos, contacts, ground, sensors (section VI).

Backend-free (nothing of ``mujoco``): the root configuration composes it without loading the
simulator; :class:`~zmpwalk.sim.mujoco.robot.MujocoNao` reads it. Its control period
``robot.control_dt`` is the simulator's (``model.ts`` must equal it).

``[robot]`` is the MuJoCo model (physics step, position servos with a stiffness, damping and
torque limit, rotor armature, sole contact, ground, fall test) and ``[sensors]`` the sensor
model put on its ideal readings (FSR delay, noise and per-foot bias; encoder and IMU noise).
Where each default comes from (the NAO's motor table, the paper, measurements on this model,
and what is assumed) is in docs/design/simulator.md.

Plant variations for robustness studies (the controllers are not told): ``command_delay_ticks``
delays the joint targets by whole control ticks (a FIFO between :meth:`MujocoNao.command` and the
servos, as a slower command pipeline); ``payload_kg`` adds a point mass at the torso's CoM.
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
    command_delay_ticks: int = param(
        0, ge=0, le=3, doc="joint targets reach the servos this many control ticks late (0-3)"
    )
    payload_kg: float = param(
        0.0, ge=0.0, le=1.0, doc="mass rigidly added at the torso's CoM [kg] (0-1)"
    )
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
        delay = self.command_delay_ticks
        if isinstance(delay, bool) or not isinstance(delay, int):
            raise ConfigError(
                f"robot.command_delay_ticks: expected a whole number of ticks 0-3, got {delay!r}"
            )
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
        5, ge=0, le=100, doc="delay of the simulated FSRs [control ticks] (paper: about 50 ms = 5 "
        "samples); what the estimator assumes is estimation.fsr_delay_samples"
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
