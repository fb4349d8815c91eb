"""The balance layer on the simulated NAO, checked by outcome on short walks (slow)."""

import numpy as np
import pytest

from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.engine.run import run_walk
from zmpwalk.nao import description as nao
from zmpwalk.sim.mujoco.disturbances import Push

pytestmark = pytest.mark.slow


def _cfg(engine=None, balance=None, repetitive=False, gait=None) -> Config:
    """8 steps at 0.14 m/s, realistic sensors, the balance layer on; the repetitive correction
    (tests/test_repetitive.py) off unless asked for: these tests are about the layer."""
    data = config_to_mapping(Config())
    data["engine"].update({"controller": "lmpc-constrained", "speed": 0.14, "steps": 8})
    data["engine"].update(engine or {})
    data["balance"].update(balance or {})
    data["gait"].update(gait or {})
    data["repetitive"]["enabled"] = repetitive
    return config_from_mapping(data)


def test_servo_deflection_model_matches_the_simulated_robot():
    """(B4-B5): the joints of a standing robot deflect by J^T f / kp under their real load."""
    from zmpwalk.balance.design import leg_torques
    from zmpwalk.engine.walk import standing_posture
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.nao.whole_body import inverse_pose, pose_matrix
    from zmpwalk.sim.mujoco.config import SensorConfig
    from zmpwalk.sim.mujoco.robot import MujocoNao

    cfg = Config()
    q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
    q = q0.copy()
    for side in ("left", "right"):  # lean so that the CoPs leave the ankles
        q[nao.LEG_INDEX[side][4]] += 0.03
        q[nao.LEG_INDEX[side][5]] += 0.02
    with MujocoNao(cfg.robot, SensorConfig(profile="ideal"), posture=q0) as robot:
        for _ in range(300):
            robot.command(q)
            robot.step()
        tr = robot.truth()
    inv = inverse_pose(pose_matrix(tr.torso_rot, tr.torso_pos))
    for side, f, cop, rot, pos in (
        ("left", tr.force_left, tr.cop_left, tr.foot_rot_left, tr.foot_pos_left),
        ("right", tr.force_right, tr.cop_right, tr.foot_rot_right, tr.foot_pos_right),
    ):
        idx = nao.LEG_INDEX[side]
        point = pos + rot @ np.array([cop[0], cop[1], 0.0])
        tau = leg_torques(side, tr.q[idx], inv[:3, :3] @ point + inv[:3, 3], inv[:3, :3] @ f)
        predicted = tau / cfg.robot.servo_kp
        measured = tr.q[idx] - q[idx]
        # hip roll, ankle pitch and roll carry the moment: within 1.5 mrad; the knee within 5
        assert np.abs(predicted - measured)[[1, 4, 5]].max() < 1.5e-3
        assert abs(predicted[3] - measured[3]) < 5e-3


def test_balance_layer_tracks_closer_than_the_open_loop_plan(tmp_path):
    on = run_walk(_cfg(), tmp_path / "on", progress=False)
    off = run_walk(_cfg(balance={"enabled": False}, engine={"feedback_gain": 0.05}),
                   tmp_path / "off", progress=False)  # fmt: skip
    blind = run_walk(_cfg(engine={"feedback_gain": 0.0}), tmp_path / "blind", progress=False)
    assert not on["fell"] and on["steps_completed"] == 8
    assert on["zmp_rmse_m"]["x"] < 0.02 and on["zmp_rmse_m"]["y"] < 0.02
    # no balance layer (5 % of the deviation to the controllers) tracks worse on both axes
    # (seed 0: 17.3 / 23.6 vs 8.7 / 9.4 mm)
    assert off["zmp_rmse_m"]["y"] > 1.05 * on["zmp_rmse_m"]["y"]
    assert off["zmp_rmse_m"]["x"] > 1.1 * on["zmp_rmse_m"]["x"]
    # no estimate fed back (feedback_gain 0): the lateral tracking is worse (8 steps, seed 0:
    # 12.2 vs 9.4 mm; 30 steps, seeds 0-2, the repetitive correction on: 9.0 vs 7.7 mm,
    # docs/design/walking.md, "Tracking"); the open loop stays close thanks to the swing's
    # touch-down blend (docs/design/walking.md, "Executable commands")
    assert not blind["fell"]
    assert blind["zmp_rmse_m"]["y"] > 1.04 * on["zmp_rmse_m"]["y"]


def test_sideways_push_survived_with_the_balance_layer(tmp_path):
    """1.6 N s to the left at the start of step 5's single support (as benchmarks/pushes.py):
    the balance layer survives it (without the layer, the controllers on 5 % of the deviation,
    the same walk falls).
    This case's threshold lies between 1.6 and 1.8 N s for lateral gains 1.58-1.76; at 1.7 the
    outcome flips with the gain (docs/design/balance.md)."""
    cfg = _cfg(engine={"steps": 10})
    step = cfg.gait.initial_stand_s + cfg.gait.initial_shift_s + 4 * cfg.gait.step_period_s
    assert step + 0.02 == pytest.approx(2.36)  # the benchmark's push time
    push = Push(start=2.36, duration=0.1, force=(0.0, 16.0, 0.0))
    m = run_walk(cfg, tmp_path / "on", pushes=[push], progress=False)
    assert not m["fell"] and m["steps_completed"] == 10


def test_forward_push_at_the_target_impulse_survived_by_stepping_early(tmp_path):
    """2.5 N s forward (the target impulse) at the start of step 5's single support: the
    default walk, as benchmarks/pushes.py runs it (the repetitive correction on), survives it by
    the touchdown step rule on the encoder capture point (docs/design/balance.md, "Push recovery
    by stepping"). The rule also survives the same push backward without the ankles' gyro
    damping (docs/design/balance.md, "Gyro damping on the support ankle"), here on a walk with
    the single-support reference ZMP at the sole centre (``gait.zmp_offset_y`` 0) and the
    lateral reach trusted in full (``step_reach`` (0.5, 1.0)); the default walk without the
    damping survives it too. The undamped robot is pushed backward, not forward: the encoder
    capture point keeps its velocity across a change of support, and the undamped robot loses
    the forward push (docs/design/balance.md, "Step timing")."""
    push = Push(start=2.36, duration=0.1, force=(25.0, 0.0, 0.0))
    m = run_walk(_cfg(engine={"steps": 10}, repetitive=True), tmp_path / "default",
                 pushes=[push], progress=False, plots=False)  # fmt: skip
    assert not m["fell"] and m["steps_completed"] == 10
    undamped = {"steps": 10, "stabilizer_gyro": (0.0, 0.0)}
    then = {"gait": {"zmp_offset_y": 0.0}, "balance": {"step_reach": (0.5, 1.0)}}
    push = Push(start=2.36, duration=0.1, force=(-25.0, 0.0, 0.0))
    cfg = _cfg(engine=undamped, repetitive=True, **then)
    m = run_walk(cfg, tmp_path / "touchdown", pushes=[push], progress=False, plots=False)
    assert not m["fell"] and m["steps_completed"] == 10


def test_forward_push_mid_swing_survived_by_a_landing_that_relaxes(tmp_path):
    """2.5 N s forward in the middle of step 5's single support (preview control, as
    benchmarks/pushes.py, seed 0): the touchdown rule asks for a full step_max step at the next
    lift-off, while the plan is still catching up with the pushed robot; the deviation then
    falls back inside what the ankle holds. Holding that largest correction (``step_relax_s``
    0) sends the foot 17 cm from where it lifted off: it strikes the ground short and the walk
    falls; the default lets the landing follow the need and survives (docs/design/balance.md, "Push
    recovery by stepping")."""
    from zmpwalk.gait.plan import FootstepPlanner

    cfg = _cfg(engine={"steps": 10, "controller": "preview"}, repetitive=True)
    eng, ts = cfg.engine, cfg.model.ts
    step = FootstepPlanner(cfg.gait, eng.steps, (eng.speed, 0.0, 0.0), ts=ts).plan.steps[4]
    push = Push(start=0.5 * (step.ss_begin + step.ss_end) * ts - 0.05, duration=0.1,
                force=(25.0, 0.0, 0.0))  # fmt: skip
    m = run_walk(cfg, tmp_path / "relaxed", pushes=[push], progress=False, plots=False)
    assert not m["fell"] and m["steps_completed"] == 10


def test_late_sideways_push_survived_by_a_trigger_that_looks_ahead(tmp_path):
    """2.25 N s to the right, starting in the middle of the left foot's single support and
    running into the swing's last 50 ms (the push campaign's ``single_mid``, seed 0): on the
    deviation of now the touchdown rule's trigger comes at 77 % of the swing, after
    ``step_freeze``; the right foot lands where it was planned and the walk falls over its outer
    edge. Looking 40 ms ahead at the deviation's rate (``step_lead_s``, the default) the trigger
    comes before the freeze and the walk survives (docs/design/balance.md, eq.
    S3)."""
    from zmpwalk.gait.plan import FootstepPlanner

    cfg = _cfg(repetitive=True)
    eng, ts = cfg.engine, cfg.model.ts
    step = FootstepPlanner(cfg.gait, eng.steps, (eng.speed, 0.0, 0.0), ts=ts).plan.steps[5]
    assert step.support.side == "left"
    push = Push(start=0.5 * (step.ss_begin + step.ss_end) * ts, duration=0.1,
                force=(0.0, -22.5, 0.0))  # fmt: skip
    m = run_walk(cfg, tmp_path / "ahead", pushes=[push], progress=False, plots=False)
    assert not m["fell"] and m["steps_completed"] == 8


def test_sideways_push_survived_by_re_timing_the_step(tmp_path):
    """2.2 N s to the right (the sideways target impulse) in the double support after step 5,
    before the right foot swings (preview control, as benchmarks/pushes.py): the default walk
    re-times that swing (balance/timing.py) and survives; with the step timing off it falls
    (docs/design/balance.md, "Step timing")."""
    cfg = _cfg(engine={"steps": 10, "controller": "preview"}, repetitive=True)
    gait = cfg.gait
    start = gait.initial_stand_s + gait.initial_shift_s + 4 * gait.step_period_s
    push = Push(start=start + gait.single_support_s, duration=0.1, force=(0.0, -22.0, 0.0))
    m = run_walk(cfg, tmp_path / "timed", pushes=[push], progress=False, plots=False)
    assert not m["fell"] and m["steps_completed"] == 10


@pytest.mark.parametrize("controller, phase, newtons", [
    ("preview", "middle", 25.0),
    ("lmpc-constrained", "start", 22.0),
])  # fmt: skip
def test_push_towards_the_support_foot_survived_by_holding_the_single_support(
    tmp_path, controller, phase, newtons
):
    """A push to the right in the fifth step's single support on the right foot (as
    benchmarks/pushes.py; preview: 2.5 N s in its middle, the constrained LMPC: 2.2 N s at its
    start, where each controller's two timings differ): the swing foot may not cross, the default
    (``timing_inward = "auto"``: hold) keeps the single support while the right ankle holds the
    capture point and survives; landing the swing foot early for a two-step recovery
    (``"early"``) moves the weight onto the inner foot and falls (docs/design/balance.md, "Step
    timing"). Under the constrained LMPC the held ticks are planned by preview control
    (``hold_planner``); planning them itself, the LMPC lands early (``auto``) and falls."""
    from zmpwalk.gait.plan import FootstepPlanner

    cfg = _cfg(engine={"steps": 10, "controller": controller}, repetitive=True)
    eng, ts = cfg.engine, cfg.model.ts
    plan = FootstepPlanner(cfg.gait, eng.steps, (eng.speed, 0.0, 0.0), ts=ts).plan
    step = plan.steps[4]
    assert step.support.side == "right"
    middle = 0.5 * (step.ss_begin + step.ss_end) * ts - 0.05
    start = step.ss_begin * ts + 0.02 if phase == "start" else middle
    push = Push(start=start, duration=0.1, force=(0.0, -newtons, 0.0))
    m = run_walk(cfg, tmp_path / "hold", pushes=[push], progress=False, plots=False)
    assert not m["fell"] and m["steps_completed"] == 10


def test_a_pushed_walk_keeps_its_full_steps_to_the_stop(tmp_path, monkeypatch):
    """2.2 N s to the left in the middle of the eighth step's single support on the left foot
    (constrained LMPC, 10 steps): the push towards the support foot is held and survived, and
    the push cancels the stop ramp, so the walk goes its full length: the commanded end pose
    and the robot's true one are about a step's ramp share (2/3 + 1/3 of vx T, ~5 cm) further
    than with the ramp kept (docs/design/walking.md, "The stop"). The walk with the ramp kept
    stands too."""
    from zmpwalk.gait import anchoring
    from zmpwalk.gait.plan import FootstepPlanner

    cfg = _cfg(engine={"steps": 10, "controller": "lmpc-constrained"}, repetitive=True)
    eng, ts = cfg.engine, cfg.model.ts
    plan = FootstepPlanner(cfg.gait, eng.steps, (eng.speed, 0.0, 0.0), ts=ts).plan
    step = plan.steps[7]
    assert step.support.side == "left"
    start = 0.5 * (step.ss_begin + step.ss_end) * ts - 0.05
    push = Push(start=start, duration=0.1, force=(0.0, 22.0, 0.0))
    full = run_walk(cfg, tmp_path / "default", pushes=[push], progress=False, plots=False)
    assert not full["fell"] and full["steps_completed"] == 10
    monkeypatch.setattr(anchoring.SteeredPlanner, "cancel_stop_ramp", lambda self, k: False)
    ramped = run_walk(cfg, tmp_path / "ramped", pushes=[push], progress=False, plots=False)
    assert not ramped["fell"]
    share = eng.speed * cfg.gait.step_period_s  # the ramp takes 1/3 + 2/3 of one step's advance
    for key in ("final_pose_commanded", "final_pose_true"):
        gained = full[key][0] - ramped[key][0]
        assert 0.6 * share < gained < 1.4 * share, (key, gained, share)
