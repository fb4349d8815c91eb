"""Configuration of the walk engine (the 100 Hz loop): which controller, the command, the stages.

``feedback_gain``: the share of the estimated deviation ``d = x_est - x_cmd`` of the real CoM
that is fed back (``1`` = the estimate drives everything, ``0`` = open loop on the plan). With the
balance layer on (``[balance] enabled``, the default) ``gain * d`` drives the balance layer
(:mod:`zmpwalk.balance`) and the predictive controller plans on
``x_cmd + gain * balance.plan_feedback * d``; with it off the controllers act on
``x_cmd + gain * d`` (a two-degree-of-freedom form of the paper's Fig. 10: for the linear
controllers ``u(x_cmd + g d) = u(x_cmd) - g K d``; ``1`` with ``command_from = "controlled"`` is
the paper's loop). ``command_from`` chooses how the next
commanded CoM state is formed: ``"model"`` integrates the jerk into a model state of its own
(``x_cmd <- A x_cmd + b u``), ``"controlled"`` propagates the state the controller acted on
(``x_cmd <- A x_ctrl + b u``; with gain 1 the paper's ``A x_est + b u``). ``stabilizer_*``: the IMU
damping loop on the support ankle (:mod:`zmpwalk.nao.stabilizer`). Why the defaults are what they
are, with the measurements behind them: docs/design/walking.md ("The defaults and their
reasons", "The paper's loop").
"""

from __future__ import annotations

from zmpwalk.settings import param, section


@section
class EngineConfig:
    """Which controller runs, how the walk is commanded, which stages are on."""

    controller: str = param(
        "lmpc-constrained",
        choices=("preview", "lmpc", "lmpc-constrained"),
        doc="controller driving the CoM",
    )
    speed: float = param(0.21, ge=-1.0, le=1.0, doc="forward velocity command vx [m/s]")
    lateral: float = param(0.0, ge=-1.0, le=1.0, doc="lateral velocity command vy [m/s]")
    turn: float = param(0.0, ge=-3.0, le=3.0, doc="turn rate command wz [rad/s]")
    steps: int = param(30, ge=1, le=10000, doc="number of steps (the last one closes the feet)")
    feedback_gain: float = param(
        1.0,
        ge=0.0,
        le=1.0,
        doc="share of the estimated deviation x_est - x_cmd fed back (to the balance layer, or "
        "without it to the controllers); 1 = the estimate drives everything, 0 = open loop",
    )
    command_from: str = param(
        "model",
        choices=("model", "controlled"),
        doc="next commanded CoM state: A x_cmd + b u (model integrator) or A x_ctrl + b u (the "
        "controlled state propagated one step; with feedback_gain 1 the paper's A x_est + b u)",
    )
    stabilizer_gyro: tuple[float, float] = param(
        (0.03, 0.05),
        ge=-1.0,
        le=1.0,
        doc="balance stabilizer: ankle (pitch, roll) per torso gyro rate [rad per rad/s] (0 = off; "
        "the default damps the compliance mode: docs/design/balance.md, \"Gyro damping on the "
        "support ankle\")",
    )
    stabilizer_tilt: tuple[float, float] = param(
        (0.0, 0.0),
        ge=-5.0,
        le=5.0,
        doc="balance stabilizer: ankle (pitch, roll) per torso tilt error [rad/rad] (0 = off)",
    )
    stabilizer_support_only: bool = param(
        True, doc="balance stabilizer: in single support, act on the support ankle only"
    )
    stabilizer_limit: float = param(
        0.15, gt=0.0, le=0.5,
        doc="balance stabilizer: largest ankle pitch / roll offset it applies [rad] (a safety "
        "bound: walks stay far below it)",
    )  # fmt: skip
    actuation_gamma: float = param(
        0.0, ge=0.0, le=1.0, doc="actuation error correction gamma (section VI; 0 = off)"
    )
    swing_in_measured_torso: bool = param(
        True, doc="place the swing foot relative to the measured torso pose (IMU + support leg)"
    )
    swing_frame_blend: tuple[float, float] = param(
        (0.0, 0.2), ge=0.0, le=0.5,
        doc="fractions of the swing over which the swing foot's frame ramps from the commanded "
        "to the measured torso after lift-off, and back before touch-down (0: it switches in "
        "one tick at that end; docs/design/walking.md, \"Executable commands\": with the "
        "touch-down blend y tracks 7.7 mm RMS at 0.14 m/s (constrained LMPC, 30 steps), 8.8 mm "
        "without)",
    )  # fmt: skip
    rate_limit: str = param(
        "off", choices=("off", "joint", "leg", "sagittal", "weighted"),
        doc="the engine keeps its joint targets within the NAO's speed limits: off (the servos "
        "cut what exceeds them), joint by joint, each leg scaled as one, each leg's pitch "
        "chain scaled as one, or the swing leg's foot motion fitted by weighted least squares "
        "within the limits (nao/rate_limit.py)",
    )  # fmt: skip
    rate_weights: tuple[float, float, float, float, float, float] = param(
        (1.0, 1.0, 0.3, 0.04, 0.04, 0.04), ge=0.0, le=100.0,
        doc="engine.rate_limit = weighted: weights of the swing foot's (x, y, z) [1/m] and "
        "(roll, pitch, yaw) [1/rad] motion; the smaller gives way first",
    )  # fmt: skip
    rate_margin: float = param(
        1.0, gt=0.0, le=1.0, doc="fraction of the joints' velocity_limit engine.rate_limit allows"
    )
    torso_pitch: float = param(0.0, ge=-0.3, le=0.3, doc="constant torso lean [rad]")
    ik_iterations: int = param(1, ge=1, le=10, doc="torso-placement iterations per tick")
    fall_stop: bool = param(True, doc="end the run at the first tick the robot is fallen")
    anchor_on_odometry: bool = param(
        True,
        doc="re-anchor the plan on the support foot measured by legged odometry at each change "
        "of support, and map the CoM / ZMP through it (false: the open-loop plan, its steps "
        "where they were planned)",
    )
    odometry_heading: str = param(
        "imu", choices=("imu", "encoders"),
        doc="legged odometry's heading: the IMU's orientation, or chained through the encoders",
    )  # fmt: skip
    max_duration_s: float = param(
        120.0, gt=0.0, le=3600.0,
        doc="longest walk driven by --commands, --target or --viewer [s]; it then stops standing",
    )  # fmt: skip
