"""The simulated NAO behind the Robot interface: servos, FSRs, IMU, sensor model, pushes, falls."""

import math

import numpy as np
import pytest

from zmpwalk.config.sim import RobotConfig, SensorConfig
from zmpwalk.nao import description as nao
from zmpwalk.nao.description import JOINT_INDEX
from zmpwalk.nao.disturbances import Push, constant_push
from zmpwalk.nao.interface import Robot, SensorFrame
from zmpwalk.nao.posture import crouch_posture
from zmpwalk.sim.mujoco import require_mujoco
from zmpwalk.sim.mujoco.robot import MujocoNao
from zmpwalk.sim.mujoco.sensors import FSR_XY_IN_FOOT

mujoco = require_mujoco()  # after MUJOCO_GL is chosen (headless: EGL)

IDEAL = SensorConfig(profile="ideal")
G = 9.81


def _contact_wrenches_by_hand(robot: MujocoNao):
    """Per-foot contact points and forces (world) straight from MuJoCo's contact list."""
    m, d = robot.model, robot.data
    feet = {m.geom("l_foot").id: "left", m.geom("r_foot").id: "right"}
    out = {"left": ([], []), "right": ([], [])}
    buf = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom[0]), int(c.geom[1])
        side, sign = (feet[g2], 1.0) if g2 in feet else (feet.get(g1), -1.0)
        if side is None:
            continue
        mujoco.mj_contactForce(m, d, i, buf)
        frame = c.frame.reshape(3, 3)  # rows: normal, tangent 1, tangent 2
        out[side][0].append(c.pos.copy())
        out[side][1].append(sign * (buf[0] * frame[0] + buf[1] * frame[1] + buf[2] * frame[2]))
    return {s: (np.array(p), np.array(f)) for s, (p, f) in out.items()}


def _run(robot: Robot, seconds: float, posture=None):
    frames = []
    for _ in range(int(round(seconds / robot.control_dt))):
        frames.append(robot.read())
        if posture is not None:
            robot.command(posture)
        robot.step()
    return frames


@pytest.fixture(scope="module")
def standing():
    """An ideal-sensor NAO after 2 s of standing still."""
    robot = MujocoNao(sensor_cfg=IDEAL)
    _run(robot, 2.0)
    return robot


def test_mujoco_nao_is_a_robot():
    assert issubclass(MujocoNao, Robot)
    assert MujocoNao(sensor_cfg=IDEAL).control_dt == 0.01


def test_fsr_cop_equals_the_contact_force_cop_when_standing_still(standing):
    robot = standing
    frame, truth = robot.read(), robot.truth()
    hand = _contact_wrenches_by_hand(robot)
    assert len(hand["left"][0]) >= 3 and len(hand["right"][0]) >= 3  # flat on the ground
    pts = np.vstack([hand[s][0] for s in hand])
    frc = np.vstack([hand[s][1] for s in hand])
    fz = frc[:, 2].sum()
    assert fz == pytest.approx(nao.TOTAL_MASS * G, rel=1e-3)  # standing still: weight
    # contact CoP by hand, in the world, on the ground plane (forces ~vertical)
    cop_world = np.array(
        [(pts[:, 0] * frc[:, 2] - pts[:, 2] * frc[:, 0]).sum() / fz,
         (pts[:, 1] * frc[:, 2] - pts[:, 2] * frc[:, 1]).sum() / fz]
    )
    np.testing.assert_allclose(truth.zmp[:2], cop_world, atol=1e-9)
    # FSR ZMP: level frame (encoders + IMU) placed at the torso. The foot CoPs lie on the sole
    # planes, which the contacts penetrate by ~0.1 mm: with the small tangential forces that moves
    # the point by ~1 um against the CoP on z = 0.
    np.testing.assert_allclose((truth.torso_pos + frame.zmp)[:2], cop_world, atol=1e-5)
    # per foot, in the foot frame
    for side in ("left", "right"):
        p, f = hand[side]
        pos = getattr(truth, f"foot_pos_{side}")
        rot = getattr(truth, f"foot_rot_{side}")
        lp, lf = (p - pos) @ rot, f @ rot
        cop_hand = np.array(
            [(lp[:, 0] * lf[:, 2] - lp[:, 2] * lf[:, 0]).sum() / lf[:, 2].sum(),
             (lp[:, 1] * lf[:, 2] - lp[:, 2] * lf[:, 1]).sum() / lf[:, 2].sum()]
        )
        fsr = getattr(frame, f"fsr_{side}")
        assert fsr.shape == (4,) and fsr.min() > 0.0
        np.testing.assert_allclose(getattr(frame, f"cop_{side}"), cop_hand, atol=1e-9)
        np.testing.assert_allclose(getattr(truth, f"cop_{side}"), cop_hand, atol=1e-9)
        assert getattr(frame, f"load_{side}") == pytest.approx(lf[:, 2].sum(), rel=1e-9)


def test_imu_and_encoder_kinematics_at_rest(standing):
    frame, truth = standing.read(), standing.truth()
    np.testing.assert_allclose(frame.imu_rot, truth.torso_rot, atol=1e-9)
    np.testing.assert_allclose(frame.imu_acc, truth.torso_rot.T @ [0, 0, G], atol=0.05)
    np.testing.assert_allclose(frame.imu_gyro, 0.0, atol=0.01)
    np.testing.assert_allclose(frame.q, truth.q)
    for side in ("left", "right"):
        np.testing.assert_allclose(
            getattr(frame, f"foot_pos_{side}"),
            getattr(truth, f"foot_pos_{side}") - truth.torso_pos, atol=1e-9,
        )
    # the crouch: CoM at the controller's height, between the feet, feet flat
    assert truth.com[2] == pytest.approx(0.26, abs=0.003)
    mid = 0.5 * (truth.foot_pos_left + truth.foot_pos_right)
    assert abs(truth.com[0] - mid[0]) < 0.04 and abs(truth.com[1] - mid[1]) < 0.005
    assert truth.foot_pos_left[1] - truth.foot_pos_right[1] == pytest.approx(0.112, abs=0.002)


def test_stands_ten_seconds_stably():
    robot = MujocoNao()  # realistic sensors
    posture = robot.targets
    frames = _run(robot, 10.0, posture)
    truth = robot.truth()
    assert not robot.fallen and robot.fall_time is None
    assert robot.time == pytest.approx(10.0)
    assert robot.torso_tilt() < 0.05 and truth.torso_pos[2] > 0.3
    assert np.abs(robot.data.qvel).max() < 0.05  # at rest: physics stable at 1 kHz
    assert all(w.number == 0 for w in robot.data.warning)
    assert all(np.all(np.isfinite(f.zmp)) for f in frames)


def test_servos_follow_targets_within_speed_limits_and_couple_hip_yaw_pitch():
    robot = MujocoNao(sensor_cfg=IDEAL)
    q0 = robot.targets
    target = q0.copy()
    target[JOINT_INDEX["LHipYawPitch"]] = -0.2
    target[JOINT_INDEX["RHipYawPitch"]] = 0.5  # slaved: ignored, as on NAO
    target[JOINT_INDEX["HeadYaw"]] = 1.0
    robot.command(target)
    step = robot.targets - q0
    # rate limited to the joint's velocity limit
    assert step[JOINT_INDEX["HeadYaw"]] == pytest.approx(nao.VELOCITY_LIMITS["HeadYaw"] * 0.01)
    hyp_step = -nao.VELOCITY_LIMITS["LHipYawPitch"] * 0.01
    assert step[JOINT_INDEX["LHipYawPitch"]] == pytest.approx(hyp_step)
    assert step[JOINT_INDEX["RHipYawPitch"]] == pytest.approx(hyp_step)
    for _ in range(60):
        robot.command(target)
        robot.step()
    truth = robot.truth()
    assert robot.targets[JOINT_INDEX["HeadYaw"]] == pytest.approx(1.0)
    assert truth.q[JOINT_INDEX["HeadYaw"]] == pytest.approx(1.0, abs=0.02)
    left, right = truth.q[JOINT_INDEX["LHipYawPitch"]], truth.q[JOINT_INDEX["RHipYawPitch"]]
    assert left == pytest.approx(-0.2, abs=0.03)
    assert right == pytest.approx(left, abs=2e-3)
    # mapping commands, clamping to the joint range, validation
    robot.command({"HeadPitch": 5.0})
    for _ in range(30):
        robot.command({"HeadPitch": 5.0})
    assert robot.targets[JOINT_INDEX["HeadPitch"]] == nao.JOINT_LIMITS["HeadPitch"][1]
    with pytest.raises(ValueError, match="unknown joint"):
        robot.command({"LKnee": 0.1})
    with pytest.raises(ValueError, match="shape"):
        robot.command(np.zeros(12))
    with pytest.raises(ValueError, match="finite.*LKneePitch"):
        bad = robot.targets
        bad[JOINT_INDEX["LKneePitch"]] = math.nan
        robot.command(bad)


def test_command_legs_sets_the_twelve_leg_angles():
    robot = MujocoNao(sensor_cfg=IDEAL)
    before = robot.targets
    left = np.array([0.0, 0.01, -0.45, 0.9, -0.45, -0.01])
    right = np.array([0.0, -0.01, -0.46, 0.92, -0.46, 0.01])
    robot.command_legs(left, right)
    after = robot.targets
    np.testing.assert_allclose(after[[JOINT_INDEX[n] for n in nao.LEG_JOINTS["left"]]], left)
    np.testing.assert_allclose(after[[JOINT_INDEX[n] for n in nao.LEG_JOINTS["right"]]], right)
    arms = [JOINT_INDEX[n] for n in nao.ARM_JOINTS["left"]]
    np.testing.assert_array_equal(after[arms], before[arms])


def _sway(robot: MujocoNao, seconds: float):
    """Sway the ankles (pitch and roll) to move the ZMP; returns (ideal, measured) frames."""
    base = robot.targets
    ideal, measured = [], []
    for k in range(int(round(seconds / robot.control_dt))):
        ideal.append(robot.read_ideal())
        measured.append(robot.read())
        t = k * robot.control_dt
        q = base.copy()
        for name in ("LAnklePitch", "RAnklePitch"):
            q[JOINT_INDEX[name]] += 0.03 * math.sin(2 * math.pi * 0.5 * t)
        for name in ("LAnkleRoll", "RAnkleRoll", "LHipRoll", "RHipRoll"):
            q[JOINT_INDEX[name]] += 0.015 * math.sin(2 * math.pi * 0.35 * t)
        robot.command(q)
        robot.step()
    return ideal, measured


def _within_hull(cop: np.ndarray, side: str, margin: float = 0.0) -> bool:
    xy = FSR_XY_IN_FOOT[side]
    lo, hi = xy.min(axis=0) + margin, xy.max(axis=0) - margin
    return bool(np.all(cop >= lo) and np.all(cop <= hi))


def test_realistic_fsr_zmp_lags_by_the_delay_and_carries_the_bias():
    bias = {"left": np.array([0.003, 0.004]), "right": np.array([-0.002, -0.005])}
    delay = 5
    cfg = SensorConfig(profile="realistic", fsr_delay_samples=delay, fsr_noise_std=0.0,
                       zmp_bias_left=tuple(bias["left"]), zmp_bias_right=tuple(bias["right"]))
    robot = MujocoNao(sensor_cfg=cfg)
    ideal, measured = _sway(robot, 4.0)
    assert not robot.fallen
    n = len(ideal)
    for side in ("left", "right"):
        a = np.array([getattr(f, f"cop_{side}") for f in ideal])
        b = np.array([getattr(f, f"cop_{side}") for f in measured])
        assert np.ptp(a[:, 0]) > 0.015 and np.ptp(a[:, 1]) > 0.015  # the sway moves the CoP
        # each measured CoP is the ideal one `delay` ticks earlier plus the bias (where the
        # biased CoP stays inside the FSRs' rectangle, i.e. the FSRs can represent it)
        inside = [
            k for k in range(delay, n) if _within_hull(a[k - delay] + bias[side], side, 0.004)
        ]
        assert len(inside) > 0.5 * (n - delay)
        for k in inside:
            np.testing.assert_allclose(b[k], a[k - delay] + bias[side], atol=1e-9)
        # and not the current one
        assert np.abs(b[delay:] - bias[side] - a[delay:]).max() > 5e-3
    # the combined ZMP: the delayed, biased foot CoPs and loads placed with the current measured
    # foot poses, so its bias is load-weighted (support-phase dependent)
    checked = 0
    for k in range(delay, n):
        src, now = ideal[k - delay], measured[k]
        if not all(_within_hull(getattr(src, f"cop_{s}") + bias[s], s, 0.004) for s in bias):
            continue
        points = [
            getattr(now, f"foot_pos_{s}")
            + getattr(now, f"foot_rot_{s}")[:, :2] @ (getattr(src, f"cop_{s}") + bias[s])
            for s in ("left", "right")
        ]
        loads = np.array([src.load_left, src.load_right])
        expected = (loads[0] * points[0] + loads[1] * points[1]) / loads.sum()
        np.testing.assert_allclose(now.zmp, expected, atol=1e-9)
        checked += 1
    assert checked > 0.3 * n
    # with FSR noise on, the delayed, biased CoP carries the bias on average
    noisy = MujocoNao(sensor_cfg=SensorConfig(
        profile="realistic", fsr_delay_samples=delay, fsr_noise_std=0.3,
        zmp_bias_left=tuple(bias["left"]), zmp_bias_right=tuple(bias["right"]), seed=2))
    ideal, measured = _sway(noisy, 4.0)
    a = np.array([f.cop_left for f in ideal])
    b = np.array([f.cop_left for f in measured])
    keep = [k for k in range(delay, n) if _within_hull(a[k - delay] + bias["left"], "left", 0.004)]
    offset = np.mean([b[k] - a[k - delay] for k in keep], axis=0)
    np.testing.assert_allclose(offset, bias["left"], atol=3e-4)
    # the ideal profile reads the ideal sensors
    plain = MujocoNao(sensor_cfg=IDEAL)
    i2, m2 = _sway(plain, 0.5)
    assert all(np.array_equal(x.zmp, y.zmp) for x, y in zip(i2, m2, strict=True))


def test_constant_push_shifts_the_zmp_by_the_static_moment_balance():
    force = 3.0
    robot = MujocoNao(sensor_cfg=IDEAL, disturbances=[constant_push((force, 0.0, 0.0), 0.5)])
    _run(robot, 3.0)
    assert not robot.fallen
    truth = robot.truth()
    torso_com = robot.data.xipos[robot.model.body("torso").id]  # where xfrc_applied acts
    # statics about the ZMP: M g (com_x - zmp_x) + F z_push = 0  (ground at z = 0)
    predicted = truth.com[0] + force * torso_com[2] / (nao.TOTAL_MASS * G)
    assert truth.zmp[0] == pytest.approx(predicted, abs=5e-4)
    assert truth.zmp[0] - truth.com[0] > 0.015


def test_a_strong_push_makes_it_fall_and_the_interface_reports_it():
    robot = MujocoNao(sensor_cfg=IDEAL, disturbances=[Push(0.5, 0.1, (60.0, 0.0, 0.0))])
    frames = _run(robot, 0.49)
    assert not robot.fallen
    for _ in range(200):
        robot.step()
        if robot.fallen:
            break
    assert robot.fallen
    assert 0.6 < robot.fall_time < 2.5
    truth = robot.truth()
    assert truth.torso_pos[2] < 0.2 or robot.torso_tilt() > 0.6
    fall_time = robot.fall_time
    robot.step()
    assert robot.fallen and robot.fall_time == fall_time  # latched
    assert isinstance(frames[0], SensorFrame)


def test_a_gentle_push_is_withstood():
    robot = MujocoNao(sensor_cfg=IDEAL, disturbances=[Push(0.5, 0.1, (0.0, 15.0, 0.0))])
    _run(robot, 2.0)
    assert not robot.fallen
    assert robot.torso_tilt() < 0.1


def test_stands_on_uneven_ground():
    cfg = RobotConfig(ground="uneven", ground_step_height=0.005, ground_seed=1)
    robot = MujocoNao(robot_cfg=cfg, sensor_cfg=IDEAL)
    _run(robot, 1.5)
    assert not robot.fallen
    frame = robot.read()
    assert frame.load_left + frame.load_right == pytest.approx(nao.TOTAL_MASS * G, rel=0.02)


def test_reset_and_bad_arguments():
    robot = MujocoNao(sensor_cfg=IDEAL)
    _run(robot, 0.2)
    robot.reset(crouch_posture(0.25))
    assert robot.time == 0.0 and not robot.fallen
    assert robot.truth().com[2] == pytest.approx(0.25, abs=1e-3)
    with pytest.raises(ValueError, match="posture"):
        robot.reset(np.zeros(5))
    with pytest.raises(ValueError, match="Push"):
        robot.add_disturbance("push")
    with pytest.raises(ValueError, match="RobotConfig"):
        MujocoNao(robot_cfg=SensorConfig())


def test_render_frame_and_video(tmp_path):
    from zmpwalk.sim.mujoco.video import VideoWriter

    robot = MujocoNao(sensor_cfg=IDEAL)
    path = tmp_path / "clip.mp4"
    with VideoWriter(path, every=2, size=(320, 240)) as video:
        for _ in range(6):
            video.capture(robot)
            robot.step()
    assert video.frames == 3
    assert path.stat().st_size > 1000
    img = robot.render_frame(160, 120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8 and img.std() > 5
    with pytest.raises(ValueError, match="frame size"):
        robot.render_frame(4000, 10)
    robot.close()


def test_step_is_bit_identical_to_plain_mj_step_and_a_forward_pass():
    """step() skips work (sensors in the substeps, the first substep's position/velocity stages
    that the previous forward pass computed): the physics and the readings must not change."""
    pushes = [Push(start=0.035, duration=0.052, force=(6.0, -4.0, 0.0)),
              Push(start=0.2, duration=0.1, force=(0.0, 5.0, 0.0))]
    robot = MujocoNao(sensor_cfg=IDEAL, disturbances=pushes)
    m = robot.model
    ref = mujoco.MjData(m)
    mujoco.mj_copyData(ref, m, robot.data)
    torso = m.body("torso").id
    flags = m.opt.disableflags
    rng = np.random.default_rng(2)
    q0 = robot.targets
    for _ in range(40):
        robot.command(q0 + rng.normal(size=26) * 0.03)
        ref.ctrl[:] = robot.data.ctrl
        for _ in range(robot.cfg.substeps):  # the plain sequence
            total = np.zeros(3)
            for p in pushes:
                if p.active(ref.time):
                    total += p.force
            ref.xfrc_applied[torso, :3] = total
            mujoco.mj_step(m, ref)
        mujoco.mj_forward(m, ref)
        robot.step()
        d = robot.data
        for name in ("qpos", "qvel", "qacc", "sensordata", "cfrc_ext", "site_xpos", "xmat"):
            np.testing.assert_array_equal(getattr(d, name), getattr(ref, name), err_msg=name)
        assert d.time == ref.time
        assert m.opt.disableflags == flags  # the sensor stage is enabled again


def test_stiffness_scales_the_servo_gain_as_a_lower_kp_would():
    """Stiffness 0.5 on kp 100 servos is the kp 50 robot, bit for bit (the servo torque
    ``s kp (q* - q) - kv q_dot``); a reset restores stiffness 1."""
    q0 = crouch_posture(0.26)
    half = MujocoNao(RobotConfig(servo_kp=100.0), SensorConfig(profile="ideal"), posture=q0)
    ref = MujocoNao(RobotConfig(servo_kp=50.0), SensorConfig(profile="ideal"), posture=q0)
    assert half.has_stiffness and np.all(half.stiffness == 1.0)
    half.set_stiffness(0.5)
    target = q0.copy()
    target[nao.LEG_INDEX["left"][3]] += 0.2  # a knee step: the servo's gain shows in its rise
    for robot in (half, ref):
        robot.command(target)
        for _ in range(30):
            robot.step()
    assert np.array_equal(half.data.qpos, ref.data.qpos)
    half.set_stiffness({"LKneePitch": 0.25, "LHipYawPitch": 0.8})
    s = half.stiffness
    assert s[JOINT_INDEX["LKneePitch"]] == 0.25 and s[JOINT_INDEX["RKneePitch"]] == 0.5
    assert s[JOINT_INDEX["RHipYawPitch"]] == 0.8  # one motor
    half.reset(q0)
    assert np.all(half.stiffness == 1.0)
    assert np.allclose(half.model.actuator_gainprm[:, 0], 100.0)


@pytest.mark.parametrize("bad, match", [(1.5, "within 0..1"), (np.full(26, np.nan), "0..1"),
                                        ({"Nose": 0.5}, "unknown joint"),
                                        (np.ones(3), "shape")])  # fmt: skip
def test_bad_stiffness_is_refused(bad, match):
    robot = MujocoNao(RobotConfig(), SensorConfig(profile="ideal"))
    with pytest.raises(ValueError, match=match):
        robot.set_stiffness(bad)
    assert np.all(robot.stiffness == 1.0)
