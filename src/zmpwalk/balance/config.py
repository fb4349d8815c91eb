"""Configuration of the balance layer (``[balance]``; :mod:`zmpwalk.balance`).

The layer sits between the predictive controller's planned CoM and the joint targets. Its
defaults were chosen on the simulated NAO (docs/design/balance.md, which defines the equation
labels B1-B5, S1-S3, T4, R1-R5, K1-K4 used below); the plant it is
designed on is the ``[plant]`` section (its mean lag per axis, ``PlantConfig.lag_s``, sets the
capture-point gain).
"""

from __future__ import annotations

from zmpwalk.settings import ConfigError, param, section


@section
class BalanceConfig:
    """Capture-point feedback, foot CoP realisation, joint-load feedforward, step adjustment."""

    enabled: bool = param(True, doc="run the balance layer (off: the joints get the IK posture)")
    joint_stiffness: float = param(
        50.0, gt=0.0, le=10000.0,
        doc="leg servo stiffness the layer assumes [N m/rad] (the robot's position gain)",
    )  # fmt: skip
    load_feedforward: tuple[float, float] = param(
        (0.5, 0.5), ge=0.0, le=1.5,
        doc="fraction of the planned joint load pre-compensated (q_des - J^T f / kp, eq. B5) on "
        "the (pitch, roll) joints of the loaded legs",
    )  # fmt: skip
    dcm_damping: float = param(
        1.0, gt=0.05, le=5.0,
        doc="damping ratio of the capture-point error poles on the lagging ZMP (eq. B3)",
    )  # fmt: skip
    axis_scale: tuple[float, float] = param(
        (1.0, 1.0),
        ge=0.0,
        le=2.0,
        doc="scale of the capture-point feedback on the CoP per axis (x, y); the step "
        "adjustment always sees both",
    )
    deadzone: tuple[float, float] = param(
        (0.02, 0.0), ge=0.0, le=0.2,
        doc="capture-point error (x, y) the CoP feedback ignores [m]: in x walking's own ripple "
        "(up to ~27 mm) is left to the plan, a push is not",
    )  # fmt: skip
    zmp_gain: tuple[float, float] = param(
        (0.0, 0.0), ge=0.0, le=5.0,
        doc="feedback of the estimated ZMP error (x, y): p -= k_z (z_est - z_plan) (Kajita 2010)",
    )  # fmt: skip
    dcm_integral: float = param(
        0.0, ge=0.0, le=50.0, doc="integral gain on the capture-point error [1/s] (0 = off)"
    )
    washout_s: float = param(
        0.0, ge=0.0, le=100.0,
        doc="time constant of the slow part of the estimated deviation left to the plan [s] "
        "(odometry offsets, not balance errors; 0 = feed back all of it)",
    )  # fmt: skip
    cop_margin: float = param(
        0.01, ge=0.0, le=0.04, doc="the commanded CoP stays this far inside the sole edges [m]"
    )
    plan_feedback: float = param(
        0.0, ge=0.0, le=1.0,
        doc="fraction of the (feedback_gain-scaled) estimated deviation the predictive "
        "controller plans from (0: it plans on its own commanded state)",
    )  # fmt: skip
    step_adjustment: bool = param(
        True, doc="move the swinging foot onto the capture point when the ankles cannot hold it"
    )
    step_trigger: float = param(
        0.08, ge=0.0, le=0.3,
        doc="stepping starts when the capture point asks for a CoP this far outside the "
        "support sole [m] (walks reach ~30 mm on flat ground, more on rough ground, on their own)",
    )  # fmt: skip
    step_max: float = param(
        0.06, ge=0.0, le=0.2, doc="largest step adjustment per axis [m] (NAO limits still apply)"
    )
    step_margin: float = param(
        0.02, ge=0.0, le=0.1,
        doc="capture-point error at touchdown the next foot's ankle absorbs without stepping [m]",
    )  # fmt: skip
    step_excess: tuple[float, float] = param(
        (0.01, 0.02), ge=0.0, le=0.3,
        doc="touchdown rule: step when the capture-point deviation exceeds what the support "
        "ankle can hold by this much (x, y) [m] (30-step walks on rough ground reach up to "
        "21 mm in x and 14 mm in y on their own; docs/design/balance.md, \"Push recovery by "
        "stepping\")",
    )  # fmt: skip
    step_lead_s: tuple[float, float] = param(
        (0.0, 0.04), ge=0.0, le=0.2,
        doc="touchdown rule: from step_lead_phase of the swing on, the trigger compares the "
        "deviation this far ahead (x, y) [s], extrapolated at its measured rate while it grows "
        "(a push still acting) and not towards the support foot, with step_excess (0: the "
        "deviation now; a push in the swing's second half then crosses the trigger before "
        "step_freeze; eq. S3 of docs/design/balance.md)",
    )  # fmt: skip
    step_lead_phase: float = param(
        0.5, ge=0.0, le=1.0,
        doc="touchdown rule: the swing phase from which the trigger looks step_lead_s ahead "
        "[0-1] (earlier, where a push in the double support is caught, it steps on the "
        "deviation now)",
    )  # fmt: skip
    step_reach: tuple[float, float] = param(
        (0.5, 0.75), ge=0.0, le=1.0,
        doc="touchdown rule: the share (x, y) of the sole's CoP travel from the plan's ZMP the "
        "support ankle is trusted to hold (the CoP lags the demand by ~40 ms and the foot rolls "
        "at its edge; y 0.75 of the travel from a reference gait.zmp_offset_y inward)",
    )  # fmt: skip
    step_inward: bool = param(
        False,
        doc="touchdown rule: the landing correction may move the swing foot towards the "
        "support foot (off: only the outward and sagittal parts are stepped)",
    )
    step_relax_s: float = param(
        0.05, ge=0.0, le=1.0,
        doc="touchdown rule: the landing correction follows what the deviation at touchdown "
        "still needs, low-passed with this time constant [s], never beyond the largest "
        "correction of the swing; a larger one moves it at once (0: the largest correction is "
        "held until the foot lands; docs/design/balance.md, \"Push recovery by stepping\")",
    )  # fmt: skip
    push_hold_s: float = param(
        0.3, ge=0.0, le=5.0,
        doc="after the step rule stepped, the predictive controller gets no sensed ZMP error for "
        "this long [s] (preview's inverse system would shift the ZMP against the ankle that "
        "resists the push; 0 = off; 0.3: preview's mid-swing sagittal pushes; "
        "docs/design/balance.md)",
    )
    landing_replan: str = param(
        "off", choices=("off", "offset", "estimate"),
        doc="when a corrected step lands, move the commanded CoM on the corrected axes: by the "
        "landing correction ('offset': the plan is translated with its footholds) or onto the "
        "estimate ('estimate': position and velocity), so the plan does not pull the robot back",
    )  # fmt: skip
    landing_ramp_s: float = param(
        0.1, ge=0.0, le=1.0,
        doc="the landing replan's move of the commanded CoM is spread over this time [s] "
        "(first order: this is its time constant)",
    )
    step_timing: bool = param(
        True,
        doc="re-time the swing after a push: the touchdown (sooner or later, within "
        "timing_min/max_single_s) whose landing, within NAO's step limits and reachable at "
        "timing_foot_speed, catches the capture point best (balance/timing.py, T4); pushes "
        "towards the support foot: timing_inward",
    )  # fmt: skip
    timing_inward: str = param(
        "auto", choices=("auto", "hold", "early"),
        doc="step timing, a push towards the support foot (the swing foot may not cross it): "
        "'hold' keeps the single support for timing_hold_single_s while the support ankle "
        "holds the capture point at the sole's outer edge (loading the inner foot would drive "
        "it outward); 'early' lands the swing foot as early as allowed for the other foot's "
        "outward step (the two-step recovery); 'auto': hold, except under the Laguerre LMPCs "
        "with hold_planner = 'own' (their plan cannot stay on a lengthened single support: "
        "early; docs/design/balance.md, \"Step timing\")",
    )  # fmt: skip
    hold_planner: str = param(
        "preview", choices=("preview", "own"),
        doc="who plans the CoM while a single support is held after a push towards the "
        "support foot: preview control (with its inverse system) on the held plan, whatever "
        "engine.controller is (the Laguerre LMPCs' plan runs away on a held plan clock), or the "
        "selected controller itself",
    )  # fmt: skip
    timing_hold_single_s: float = param(
        0.5, gt=0.0, le=2.0,
        doc="step timing: the single support's length when timing_inward = 'hold' [s] (the "
        "planned one is gait.single_support_s)",
    )  # fmt: skip
    timing_axes: str = param(
        "y", choices=("x", "y", "xy"),
        doc="step timing: the axes whose capture-point deviation may re-time a swing (with "
        "the gyro damping the ankles and the landing place catch the sagittal pushes; "
        "docs/design/balance.md, \"Step timing\")",
    )  # fmt: skip
    timing_excess: float = param(
        0.03, ge=0.0, le=0.3,
        doc="step timing: a swing is re-timed only where the capture-point deviation exceeds "
        "what the support ankle holds by this much [m] (the touchdown rule steps from "
        "step_excess; smaller deviations are left to the landing place and the next steps)",
    )  # fmt: skip
    timing_min_single_s: float = param(
        0.2, gt=0.0, le=2.0,
        doc="step timing: shortest single support a shortened swing may have [s] (the "
        "servos' speed limits; the planned one is gait.single_support_s)",
    )  # fmt: skip
    timing_max_single_s: float = param(
        0.4, gt=0.0, le=2.0,
        doc="step timing: longest single support a lengthened swing may have [s] (a foot sent "
        "far gets the time to get there)",
    )  # fmt: skip
    timing_min_left_s: float = param(
        0.1, ge=0.0, le=1.0,
        doc="step timing: the touchdown is never moved closer to now than this [s]",
    )  # fmt: skip
    timing_foot_speed: float = param(
        0.4, gt=0.0, le=5.0,
        doc="step timing: the swing foot's mean speed over the rest of a shortened swing, to "
        "the farthest landing the step rule may ask for, is at most this [m/s] (0.14 m/s walks "
        "swing at ~0.33 m/s; faster, the servos' speed limits leave the foot short)",
    )  # fmt: skip
    timing_room: float = param(
        0.8, gt=0.0, le=1.0,
        doc="step timing: the share of the step limits' room (T4) the re-timed landing plans "
        "to use (the rest is slack for the deviation's growth beyond the model)",
    )  # fmt: skip
    step_freeze: float = param(
        0.75, ge=0.0, le=1.0, doc="swing phase after which the landing point is kept [0-1]"
    )


@section
class RepetitiveConfig:
    """Repetitive correction of the commanded CoM (``[repetitive]``, eqs. R1-R4,
    :mod:`zmpwalk.balance.repetitive`): the ZMP error that repeats from step to step, learned
    from the FSRs after every step and cancelled through the plant model of ``[plant]``."""

    enabled: bool = param(True, doc="learn and apply the correction (off: the plan's CoM as is)")
    gain: tuple[float, float] = param(
        (0.5, 0.3), gt=0.0, le=1.0,
        doc="learning gain (x, y) of eq. R4 per step (1: one-step model inverse)",
    )  # fmt: skip
    leak: float = param(
        0.1, ge=0.0, lt=1.0,
        doc="forgetting per update: C <- (1 - leak) C - gain E / H (bounds what non-repeating "
        "errors, e.g. rough ground, accumulate)",
    )  # fmt: skip
    consistency: float = param(
        0.5, ge=0.0, le=10.0,
        doc="scale of eq. R5's repeatability weight: an update counts 1 / (1 + (m / scale)^2) "
        "for a relative miss m of the predicted step error (0 = every update in full)",
    )  # fmt: skip
    model: str = param(
        "mode", choices=("mode", "full"),
        doc="plant model of eq. R3: the [plant] compliance mode alone, or with its fast share "
        "(the full eq. P1; the default 30-step walk tracks 14.7 / 10.4 mm RMS with it, "
        "11.1 / 8.4 with the mode alone)",
    )  # fmt: skip
    max_hz: float = param(
        12.0, gt=0.0, le=50.0,
        doc="highest harmonic learned [Hz] (the plant model is trusted up to about here)",
    )  # fmt: skip
    limit_m: float = param(
        0.02, gt=0.0, le=0.05, doc="largest commanded-CoM offset per axis [m] (anti-windup)"
    )
    gate_m: float = param(
        0.09, gt=0.0, le=0.3,
        doc="a step whose ZMP error exceeds this anywhere [m] is not learned from (a push)",
    )  # fmt: skip
    fade_s: float = param(
        0.1, gt=0.0, le=2.0, doc="time constant of the offset's fade-out after the last step [s]"
    )
    blend_ticks: int = param(
        10, ge=1, le=1000, doc="ticks over which a newly learned profile replaces the old one"
    )


@section
class StiffnessConfig:
    """Online estimate of the leg servos' stiffness (``[stiffness]``, eqs. K1-K3,
    :mod:`zmpwalk.balance.stiffness`): the balance layer's load feedforward (eq. B5) then uses
    the estimate instead of ``balance.joint_stiffness``, which becomes its prior."""

    enabled: bool = param(
        True, doc="estimate the stiffness from encoders and FSRs while walking (off: the "
        "feedforward assumes balance.joint_stiffness)",
    )  # fmt: skip
    prior_weight: float = param(
        45.0, ge=0.0, le=1e6,
        doc="weight of the prior balance.joint_stiffness in eq. K2 [N^2 m^2] (about 20 samples "
        "of the support knee's and ankle's 1.5 N m)",
    )  # fmt: skip
    forget_s: float = param(
        20.0, gt=0.0, le=1e4, doc="time constant of the estimate's forgetting (eq. K2) [s]"
    )
    rate_ridge: float = param(
        1e-3, gt=0.0, le=1e3,
        doc="ridge on the velocity term of eq. K2 [(rad/s)^2] (keeps it solvable at rest)",
    )  # fmt: skip
    single_support_share: float = param(
        0.95, gt=0.5, le=1.0,
        doc="a foot is used when it carries this share of the total FSR load (single support)",
    )  # fmt: skip
    min_load: float = param(
        0.6, ge=0.0, le=2.0,
        doc="samples with a total FSR load below this share of the robot's weight are skipped "
        "(impacts, a foot leaving the ground)",
    )  # fmt: skip
    soften: bool = param(
        True, doc="on a robot stiffer than balance.joint_stiffness, feed the encoders' "
        "deflection back into the leg targets so the servos act as the nominal stiffness (K4)",
    )  # fmt: skip
    soften_by: str = param(
        "auto", choices=("auto", "servo", "targets"),
        doc="how a stiffer robot is softened: servo lowers the leg servos' stiffness command "
        "(their gain at every instant), targets feeds the deflection back into the targets once "
        "per tick (K4: within the tick the servo keeps its full gain); auto: servo where the "
        "robot's stiffness command is known to scale the gain (the simulator), else targets "
        "(a real NAO: its boards' stiffness is not documented as a gain)",
    )  # fmt: skip
    servo_floor: float = param(
        0.25, gt=0.0, le=1.0,
        doc="the lowest leg stiffness commanded (soften_by = servo): a robot estimated stiffer "
        "than 1 / servo_floor times the softened gain stays stiffer (safety: a real NAO whose "
        "Stiffness limits torque rather than scaling the gain must still carry its weight)",
    )  # fmt: skip
    soften_margin: float = param(
        0.3, ge=0.0, le=10.0,
        doc="soften only a robot estimated stiffer than balance.joint_stiffness by more than "
        "this share, down to that (the estimate is 7-20 % high on the simulated robots)",
    )  # fmt: skip
    bounds: tuple[float, float] = param(
        (0.5, 8.0), gt=0.0, le=100.0,
        doc="the estimate is kept within (low, high) times balance.joint_stiffness (a wrong "
        "estimate cannot scale the load feedforward by more than 2x up or 8x down)",
    )  # fmt: skip

    def __post_init__(self) -> None:
        if not self.bounds[0] < self.bounds[1]:
            raise ConfigError(
                f"stiffness.bounds: expected (low, high) with low < high, got {self.bounds!r}"
            )
