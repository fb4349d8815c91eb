"""Configuration of the LoLA backend: connection, units, stiffness, safety (``[lola]``), and
its control period.

Backend-free (no socket, no ``msgpack``): the root configuration composes it;
:class:`~zmpwalk.lola.robot.LolaRobot` reads it.

Sources of the defaults: ``docs/reference/lola-protocol.md`` (teams' public code). The
watchdog deadline is Nao Devils' (resend the last command 8 ms after the frame when the
controller has not answered); the sit-down after a run of missed frames follows Nao Devils
(more than 10 dropped frames) and B-Human (sit down on a crash, then limp); the fall stiffness
follows HULKs (legs 0.3 then 0.2); the 2-2.4 s blends follow Nao Devils and B-Human.
"""

from __future__ import annotations

from zmpwalk.settings import param, section

__all__ = ["LolaConfig", "PERIOD", "DEFAULT_SOCKET"]

PERIOD = 0.012
"""LoLA's frame period on a NAO v6 [s] (83.3 Hz; docs/reference/lola-protocol.md): the LoLA
backend's control period, fixed by the robot (every design is retimed to it)."""

DEFAULT_SOCKET = "/tmp/robocup"
"""LoLA's Unix socket on the robot."""


@section
class LolaConfig:
    """The real NAO v6 through LoLA: what the backend does with the robot's frames."""

    connect_timeout_s: float = param(
        5.0, ge=0.0, le=600.0, doc="how long to wait for LoLA's socket to accept [s]"
    )
    frame_timeout_s: float = param(
        0.5, gt=0.0, le=60.0, doc="no sensor frame for this long: the connection is lost [s]"
    )
    fsr_unit: str = param(
        "kg",
        choices=("kg", "N"),
        doc="unit of LoLA's FSR values (B-Human, NAOqi: kg; nao_lola: N; unconfirmed)",
    )
    gyro_z_sign: float = param(
        1.0, choices=(1.0, -1.0), doc="sign applied to the raw gyro z (unresolved between teams)"
    )
    stiffness: float = param(1.0, gt=0.0, le=1.0, doc="joint stiffness while standing/walking")
    start_blend_s: float = param(
        2.0,
        ge=0.5,
        le=10.0,
        doc="blend from the measured posture to the stance, stiffness ramp [s]",
    )
    sit_blend_s: float = param(2.0, ge=0.5, le=10.0, doc="blend to the sitting posture [s]")
    sit_stiffness: float = param(0.5, ge=0.0, le=1.0, doc="stiffness while sitting down")
    max_joint_speed: float = param(
        7.0,
        gt=0.0,
        le=20.0,
        doc="rate limit of every joint target [rad/s] (B-Human's simulator: 400 deg/s)",
    )
    deadline_s: float = param(
        0.008,
        gt=0.0,
        le=0.012,
        doc="watchdog: no command this long after a frame: the last command is resent [s]",
    )
    max_missed_frames: int = param(
        10, ge=1, le=1000, doc="watchdog: this many missed frames in a row: sit down, go limp"
    )
    fall_tilt: float = param(
        0.6, gt=0.0, le=1.6, doc="fallen when LoLA's torso tilt (Angles) exceeds this [rad]"
    )
    min_total_load: float = param(
        5.0, ge=0.0, doc="fallen (or lifted) when both feet together carry less [N]..."
    )
    lost_load_s: float = param(0.1, gt=0.0, le=5.0, doc="...for this long [s]")
    fall_stiffness: tuple[float, float] = param(
        (0.3, 0.2), ge=0.0, le=1.0, doc="after a fall: legs, then arms/head stiffness"
    )
    min_battery: float = param(
        0.2, ge=0.0, le=1.0, doc="refuse to start below this battery charge (0-1)"
    )
    max_leg_status: int = param(
        2,
        ge=0,
        le=3,
        doc="refuse to start when a leg joint's Status exceeds this (3: critically hot)",
    )
    chest_button: bool = param(True, doc="a chest-button press stops the walk and sits down")
