"""Configuration of gait generation (paper sections IV-D and V).

The paper gives neither the phase durations nor NAO's stepping limits; the defaults below are
chosen and documented here.

Timing. A step (one swing plus the following double support) lasts
``single_support_s + double_support_s`` = 0.30 + 0.06 = 0.36 s (17 % double support; on the
simulated NAO a 0.06 s double support walked 0.21 m/s reliably where 0.08-0.10 s fell, measured
over three sensor seeds). At the
paper's top speed of 0.21 m/s the feet are then 0.21 * 0.36 = 0.0756 m apart in x, inside NAO's
0.08 m limit and well short of the 0.105 m steps that drove the hip pitch to its limit at a CoM
height of 0.26 m (docs/design/walking.md). NAO's own walk uses step periods of
0.42-0.6 s; the shorter period is what makes 0.21 m/s possible with short steps.

Limits. A footstep is the planar pose of the SOLE CENTRE (the centre of the 0.157 x 0.088 m sole
rectangle, (0.0315, +-0.006) m from the ankle). The limits are those of NAO's own footstep
clipping (ros-naoqi ``nao_apps/nao_footstep_clipping.py``: ``max_step_x = 0.08``,
``min_step_x = -0.04``, ``min_step_y = 0.088``, ``max_step_y = 0.16``, ``max_step_theta = 0.5``),
measured there between ankle frames; between sole centres the lateral bounds grow by 2 * 0.006
(0.100 and 0.172 m). The turn limit is set to 0.4 rad, between NAOqi's default ``MaxStepTheta``
(0.349 rad) and the clipping bound (0.5 rad).
"""

from __future__ import annotations

from zmpwalk.nao import description as nao
from zmpwalk.settings import ConfigError, param, section


@section
class GaitConfig:
    """Footstep planning, phase timing and swing-foot trajectories."""

    # --- phase timing ------------------------------------------------------------------------
    single_support_s: float = param(
        0.30, gt=0.0, le=5.0, doc="single-support duration [s] (chosen: 0.21 m/s fits NAO limits)"
    )
    double_support_s: float = param(
        0.06, gt=0.0, le=5.0, doc="double-support duration between steps [s] (chosen, 17 %)"
    )
    initial_stand_s: float = param(
        0.5, ge=0.0, le=10.0, doc="standing time with the ZMP between the feet before walking [s]"
    )
    initial_shift_s: float = param(
        0.4, gt=0.0, le=5.0, doc="initial double support moving the ZMP onto the first support [s]"
    )
    final_shift_s: float = param(
        0.4, gt=0.0, le=5.0, doc="final double support moving the ZMP back between the feet [s]"
    )
    final_stand_s: float = param(
        0.5, ge=0.0, le=10.0, doc="standing time with the ZMP between the feet after walking [s]"
    )
    zmp_transition: str = param(
        "linear",
        choices=("linear", "smooth"),
        doc="ZMP reference in double support: linear or smoothstep (zero rate at both ends)",
    )
    start_ramp_steps: int = param(
        3, ge=0, le=10,
        doc="the first steps of a walk from standing ramp up to the command: step j of the "
        "first n follows (j + 1) / (n + 1) of it (0 = full command at once)",
    )  # fmt: skip
    stop_ramp_steps: int = param(
        2, ge=0, le=10,
        doc="the last steps of a walk of a fixed number of steps ramp down before its closing "
        "step: the j-th from the end (j = 1..n) follows j / (n + 1) of its command, on top of the "
        "start ramp (0 = full command up to the closing step; open-ended walks never ramp down)",
    )  # fmt: skip
    # --- NAO geometry and stepping limits (sole centres) --------------------------------------
    feet_separation: float = param(
        0.112, gt=0.0, le=0.5, doc="lateral distance of the sole centres when standing [m]"
    )
    min_feet_separation: float = param(
        0.100, gt=0.0, le=0.5, doc="min lateral sole-centre distance [m] (NAO 0.088 + 2*0.006)"
    )
    max_feet_separation: float = param(
        0.172, gt=0.0, le=0.5, doc="max lateral sole-centre distance [m] (NAO 0.16 + 2*0.006)"
    )
    max_step_x: float = param(
        0.08, gt=0.0, le=0.3, doc="max forward step, swing vs support sole centre [m] (NAO 0.08)"
    )
    max_step_x_backward: float = param(
        0.04, ge=0.0, le=0.3, doc="max backward step, swing vs support sole centre [m] (NAO 0.04)"
    )
    max_step_theta: float = param(
        0.4, ge=0.0, le=1.0, doc="max turn of the swing foot vs the support foot [rad]"
    )
    max_turn_rate: float = param(
        0.45,
        ge=0.0,
        le=3.0,
        doc="max turn rate command wz [rad/s]: the fastest turn the default walk survives "
        "(docs/design/walking.md; the step limit alone would allow max_step_theta / "
        "(2 step period))",
    )
    sole_gap: float = param(
        0.005, ge=0.0, le=0.05, doc="min clearance between the two sole rectangles [m]"
    )
    zmp_offset_x: float = param(
        0.0, ge=-0.07, le=0.07, doc="reference ZMP ahead of the sole centre [m]"
    )
    zmp_offset_y: float = param(
        0.01,
        ge=-0.04,
        le=0.04,
        doc="reference ZMP inward of the sole centre (toward the other foot) [m]: the CoM then "
        "sways less towards the support foot's outer edge (pushes towards the support foot; "
        "docs/design/balance.md, \"The reference ZMP 10 mm inward\")",
    )
    # --- swing foot (section V) ---------------------------------------------------------------
    swing_height: float = param(
        0.035, ge=0.0, le=0.1, doc="swing-foot lift height [m] (2 cm scuffed; NAO allows 4 cm)"
    )
    swing_trajectory: str = param(
        "min_jerk", choices=("bezier", "bspline", "min_jerk"), doc="swing-foot trajectory (sec. V)"
    )
    step_correction_gain: float = param(0.0, ge=0.0, le=2.0, doc="Kp of eq. 36")
    step_correction_max: float = param(
        0.03, ge=0.0, le=0.2, doc="bound on the eq. 36 shift of the swing target per axis [m]"
    )

    # --- walking where it is sent (gait/anchoring.py, gait/envelope.py) -----------------------
    anchor_weights: tuple[float, float, float] = param(
        (1.0, 0.0, 1.0), ge=0.0, le=1.0,
        doc="how far the plan's support foot is moved onto the measured one at each change of "
        "support: (forward, lateral, yaw); 0 keeps the plan's pose on that axis (lateral 1 "
        "tracks a 0.05 m/s sideways walk 7.7 mm RMS in y instead of 7.5, "
        "docs/design/walking.md)",
    )  # fmt: skip
    anchored: bool = param(
        True,
        doc="walks with this timing re-anchor the plan on odometry (engine.anchor_on_odometry)",
    )
    fast_anchored: bool = param(
        False,
        doc="the fast gait re-anchors too (off: its 0.04 s double support can end before the "
        "landing foot is down, and a support foot measured in the air misplaces the plan; "
        "at 0.30 m/s anchored walks fall on some sensor seeds, docs/design/walking.md)",
    )
    anchor_gate_m: float = param(
        0.06, gt=0.0, le=0.5,
        doc="a measured support foot farther than this from the plan is not trusted (a foot "
        "not yet down at the change of support): the plan keeps it and odometry assumes it [m] "
        "(a pushed step landing 3-6 cm short is trusted: docs/design/balance.md, \"Step "
        "timing\")",
    )  # fmt: skip
    anchor_gate_rad: float = param(
        0.15, gt=0.0, le=1.0, doc="the same gate on the support foot's yaw [rad]"
    )
    path_gain: float = param(
        1.0, ge=0.0, le=1.0,
        doc="pull of each new step's target back toward the commanded (nominal) footstep, after "
        "the plan is re-anchored on the measured support foot (0: re-anchor only)",
    )  # fmt: skip
    path_max_shift_m: float = param(
        0.03, ge=0.0, le=0.1, doc="bound on that pull per step and axis [m]"
    )
    path_max_turn_rad: float = param(0.1, ge=0.0, le=0.5, doc="bound on that pull's yaw [rad]")
    target_speed_x: float = param(
        0.15, gt=0.0, le=1.0, doc="walking to a target: forward speed budget [m/s] (gait/target.py)"
    )
    target_speed_y: float = param(
        0.05, gt=0.0, le=1.0, doc="walking to a target: sideways speed budget [m/s]"
    )
    target_turn: float = param(0.3, gt=0.0, le=3.0, doc="walking to a target: turn budget [rad/s]")
    max_speed_x: float = param(0.30, gt=0.0, le=1.0, doc="envelope: forward speed cap [m/s]")
    max_speed_x_backward: float = param(
        0.10, gt=0.0, le=1.0, doc="envelope: backward speed cap [m/s]"
    )
    max_speed_y: float = param(0.15, gt=0.0, le=1.0, doc="envelope: sideways speed cap [m/s]")
    max_turn: float = param(1.0, gt=0.0, le=3.0, doc="envelope: turn rate cap [rad/s]")
    fast_single_support_s: float = param(
        0.18, gt=0.0, le=5.0,
        doc="single support of the fast gait, used when a command needs more than this timing "
        "reaches (gait/envelope.py) [s]",
    )  # fmt: skip
    fast_double_support_s: float = param(
        0.04, gt=0.0, le=5.0, doc="double support of the fast gait [s]"
    )
    fast_max_feet_separation: float = param(
        0.18, gt=0.0, le=0.5, doc="max lateral sole-centre distance of the fast gait [m]"
    )
    fast_max_step_theta: float = param(
        0.45, ge=0.0, le=1.0, doc="max turn of the swing foot vs the support, fast gait [rad]"
    )

    def __post_init__(self) -> None:
        if not self.min_feet_separation <= self.feet_separation <= self.max_feet_separation:
            raise ConfigError(
                f"feet_separation = {self.feet_separation!r} must lie between "
                f"min_feet_separation = {self.min_feet_separation!r} and "
                f"max_feet_separation = {self.max_feet_separation!r}"
            )
        if self.min_feet_separation - self.sole_width < self.sole_gap:
            raise ConfigError(
                f"min_feet_separation = {self.min_feet_separation!r} must be at least sole_width + "
                f"sole_gap = {self.sole_width + self.sole_gap!r} so parallel feet never touch"
            )
        if abs(self.zmp_offset_x) >= self.sole_length / 2:
            raise ConfigError(f"zmp_offset_x = {self.zmp_offset_x!r} must lie inside the sole")
        if abs(self.zmp_offset_y) >= self.sole_width / 2:
            raise ConfigError(f"zmp_offset_y = {self.zmp_offset_y!r} must lie inside the sole")

    @property
    def sole_length(self) -> float:
        """Sole length [m]: the NAO's, from :data:`zmpwalk.nao.description.SOLE_SIZE`."""
        return nao.SOLE_SIZE[0]

    @property
    def sole_width(self) -> float:
        """Sole width [m]: the NAO's, from :data:`zmpwalk.nao.description.SOLE_SIZE`."""
        return nao.SOLE_SIZE[1]

    @property
    def step_period_s(self) -> float:
        """Duration of one step: single support plus the following double support [s]."""
        return self.single_support_s + self.double_support_s
