"""Configuration of the walk engine (the 100 Hz loop).

``feedback_gain``: the controllers act on ``x_cmd + gain (x_est - x_cmd)``, the commanded model
state corrected by a fraction of the estimated deviation of the real CoM (a two-degree-of-freedom
form of the paper's Fig. 10: for the linear controllers, ``u(x_cmd + g d) = u(x_cmd) - g K d``).
The paper feeds back the estimate itself (``gain = 1``). On the simulated NAO that loop is
unstable: the real CoM follows the commanded one through the servos' compliance and a ~1.3 Hz
whole-body rocking mode, and gains designed for the cart-table (preview Gx ~ 2.3e4) excite it;
walks fall within 1-3 s for gains of 0.3 and 1.0 (docs/walking.md).

The default 0.05 keeps a margin below the onset of a limit cycle at the gait's two-step period
(0.72 s, 1.4 Hz, next to that mode). With gain 0 the estimated deviation is a periodic +-11 mm
(the real CoM lags the command); feeding it back amplifies it (19 mm at 0.05, 24 mm at 0.07) and
from ~0.08 it grows step after step until the ZMP saturates at the sole edges (40-60 mm at 0.1 in
every walk; in sideways walks of both LMPCs the torso rocked up to 0.4-0.6 rad and 3 of 12 runs
fell after their last step). Pushes of 8-16 N for 0.1 s gave the same outcomes at 0, 0.05 and 0.1.

``command_from``: how the next commanded CoM state is formed. ``"model"`` integrates the jerk
into a model state of its own, ``x_cmd <- A x_cmd + b u``; with a gain near 1 that integrator
runs open loop next to the estimate and walks fall within 1-3 s (docs/walking.md).
``"controlled"`` propagates the state the controller acted on, ``x_cmd <- A x_ctrl + b u``; with
``feedback_gain = 1`` this is the paper's ``A x_est + b u`` (the IK target is one model step
ahead of the estimate).

``stabilizer_*``: a balance damping inner loop (:mod:`zmpwalk.nao.stabilizer`): the support
ankle's pitch/roll targets get ``k_gyro * torso rate + k_tilt * torso tilt error`` from the IMU.
It damps the body's ~1.7 Hz lean on the compliant ankle servos. Measured (docs/walking.md): with
``command_from = "controlled"``, ``feedback_gain = 1``, gyro (0.03, 0.03) and tilt (1, 1) the
constrained LMPC walks (0.14 m/s straight, sideways, turning: 3/3 seeds; 0.21 m/s: 2/3); preview
control and the unconstrained LMPC still fall at gains above ~0.3. With the ``"model"`` command
and gain 0.1 the stabilizer made the default walks fall, so the defaults keep it off.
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
        0.05,
        ge=0.0,
        le=1.0,
        doc="state the controllers act on: x_cmd + gain (x_est - x_cmd); 1 = the estimate (paper)",
    )
    command_from: str = param(
        "model",
        choices=("model", "controlled"),
        doc="next commanded CoM state: A x_cmd + b u (model integrator) or A x_ctrl + b u (the "
        "controlled state propagated one step; with feedback_gain 1 the paper's A x_est + b u)",
    )
    stabilizer_gyro: tuple[float, float] = param(
        (0.0, 0.0),
        ge=-1.0,
        le=1.0,
        doc="balance stabilizer: ankle (pitch, roll) per torso gyro rate [rad per rad/s] (0 = off)",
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
    actuation_gamma: float = param(
        0.0, ge=0.0, le=1.0, doc="actuation error correction gamma (section VI; 0 = off)"
    )
    swing_in_measured_torso: bool = param(
        True, doc="place the swing foot relative to the measured torso pose (IMU + support leg)"
    )
    torso_pitch: float = param(0.0, ge=-0.3, le=0.3, doc="constant torso lean [rad]")
    ik_iterations: int = param(1, ge=1, le=10, doc="torso-placement iterations per tick")
    fall_stop: bool = param(True, doc="end the run at the first tick the robot is fallen")
