"""The LoLA backend over a real Unix socket against a fake LoLA robot (tests/fake_lola.py, written
from the protocol notes with plain msgpack, independent of ``zmpwalk.lola`` and ``lola-sim``)."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import msgpack
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from fake_lola import NOTES_JOINTS, FakeLola, standing_positions  # noqa: E402

from zmpwalk.backends import LolaBackend, parse_robot  # noqa: E402
from zmpwalk.config import Config  # noqa: E402
from zmpwalk.config.lola import LolaConfig  # noqa: E402
from zmpwalk.engine.run import run_walk  # noqa: E402
from zmpwalk.lola.protocol import (  # noqa: E402
    LolaProtocolError,
    check_subset,
    decode_sensors,
    to_lola_joints,
    to_project_joints,
)
from zmpwalk.lola.robot import LolaConnectionError, LolaRobot  # noqa: E402
from zmpwalk.lola.safety import LolaSafetyError  # noqa: E402
from zmpwalk.nao import description as nao  # noqa: E402

# B-Human's NAO v6 limits from the notes [deg], right rolls mirrored
NOTES_LIMITS_DEG = {
    "HeadYaw": (-119.5, 119.5), "HeadPitch": (-38.5, 29.5), "LShoulderRoll": (-18, 76),
    "RShoulderRoll": (-76, 18), "LElbowRoll": (-88.5, -2), "RElbowRoll": (2, 88.5),
    "LHipYawPitch": (-65.62, 42.44), "LHipRoll": (-21.74, 45.29), "RHipRoll": (-45.29, 21.74),
    "LHipPitch": (-88, 27.73), "RHipPitch": (-88, 27.73), "LKneePitch": (-5.29, 121.04),
    "RKneePitch": (-5.90, 121.47), "LAnklePitch": (-68.15, 52.86),
    "RAnklePitch": (-67.97, 53.40), "LAnkleRoll": (-22.79, 44.06), "RAnkleRoll": (-44.06, 22.80),
}  # fmt: skip
FAST = LolaConfig(start_blend_s=0.5, sit_blend_s=0.5, connect_timeout_s=5.0)


@pytest.fixture
def sock(tmp_path):
    return str(tmp_path / "lola.sock")


def _served(sock, **kw):
    return FakeLola(sock, **kw)


def test_every_sensor_key_parsed_units_signs_and_joint_order(sock):
    positions = [0.01 * (i + 1) for i in range(25)]  # a distinct value per LoLA joint

    def edit(n, f):
        f["Position"] = positions
        f["Accelerometer"] = [0.5, -0.25, -9.81]
        f["Gyroscope"] = [0.1, -0.2, 0.3]
        f["Angles"] = [0.05, -0.1]
        f["FSR"] = [0.5, 0.25, 0.125, 1.0, 0.75, 0.5, 0.25, 2.0]
        f["Touch"] = [0.0] * 13 + [1.0]
        f["Temperature"] = [30.0 + i for i in range(25)]

    fake = _served(sock, on_frame=edit)
    try:
        robot = LolaRobot(sock, FAST)
        frame, raw = robot.read(), robot.raw()
        robot.close()
    finally:
        fake.close()
    sent = msgpack.unpackb(fake.sent[0])
    for key in sent:  # every key: decoded values equal what the fake sent (float32)
        got = getattr(raw, {"FSR": "fsr", "RobotConfig": "robot_config"}.get(key, key.lower()))
        if key == "RobotConfig":
            assert list(got) == sent[key]
        else:
            np.testing.assert_allclose(got, sent[key], rtol=1e-6)
    for i, name in enumerate(NOTES_JOINTS):  # joint order by name
        assert frame.joint(name) == pytest.approx(positions[i], rel=1e-6)
    assert frame.joint("RHipYawPitch") == frame.joint("LHipYawPitch")  # coupled hip: index 7
    assert frame.joint("RHipYawPitch") == pytest.approx(positions[7], rel=1e-6)
    kg = np.array(sent["FSR"])
    np.testing.assert_allclose(frame.fsr_left, kg[:4] * 9.81, rtol=1e-6)  # kg -> N
    np.testing.assert_allclose(frame.fsr_right, kg[4:] * 9.81, rtol=1e-6)
    assert frame.load_left == pytest.approx(kg[:4].sum() * 9.81, rel=1e-6)
    np.testing.assert_allclose(frame.imu_acc, [-0.5, 0.25, 9.81], rtol=1e-6)  # negated
    np.testing.assert_allclose(frame.imu_gyro, [0.1, -0.2, 0.3], rtol=1e-6)
    rot = frame.imu_rot  # roll 0.05, pitch -0.1, yaw 0 at the first frame
    assert math.atan2(rot[2, 1], rot[2, 2]) == pytest.approx(0.05, rel=1e-5)
    assert math.asin(-rot[2, 0]) == pytest.approx(-0.1, rel=1e-5)
    assert raw.touch[13] == 1.0 and raw.robot_config[0] == "P0000074A05S94700036"


def test_joint_order_round_trip_and_bad_frames():
    q26 = np.arange(26, dtype=float)
    q26[nao.JOINT_NAMES.index("RHipYawPitch")] = q26[nao.JOINT_NAMES.index("LHipYawPitch")]
    q25 = to_lola_joints(q26)
    assert [nao.JOINT_NAMES[int(v)] for v in q25] == list(NOTES_JOINTS)
    np.testing.assert_array_equal(to_project_joints(q25), q26)
    with pytest.raises(LolaProtocolError, match="896"):
        decode_sensors(b"\x80" * 10)
    with pytest.raises(LolaProtocolError, match="subset"):
        check_subset(msgpack.packb({"Position": [0.1] * 25}, use_single_float=False))  # float64


def test_stand_up_ramps_stiffness_and_actuator_frames_stay_in_limits(sock):
    fake = _served(sock, stiffness=0.0)
    goal = np.zeros(26)  # straight legs, arms forward: every joint must move
    goal[nao.JOINT_NAMES.index("LKneePitch")] = 3.0  # beyond the knee's limit: must be clipped
    knee = NOTES_JOINTS.index("LKneePitch")
    try:
        with LolaRobot(sock, FAST) as robot:
            robot.stand_up(goal)
            # the fake server records each reply in its own thread, so the one that completes
            # the ramp may still be on its way when stand_up returns: wait for it (at most 2 s)
            fake.wait_for(
                lambda: any(m["Stiffness"][knee] >= 1.0 - 1e-6 for m in fake.replies), 2.0
            )
            got = list(fake.replies)
            full = [i for i, m in enumerate(got) if m["Stiffness"][knee] >= 1.0 - 1e-6]
            assert full, "the stiffness ramp never reached 1"
            n_stand = full[0] + 1
    finally:
        fake.close()
    assert fake.error is None
    lo = {n: math.radians(a) for n, (a, _) in NOTES_LIMITS_DEG.items()}
    hi = {n: math.radians(b) for n, (_, b) in NOTES_LIMITS_DEG.items()}
    previous = np.array(standing_positions())
    speed = np.array([min(FAST.max_joint_speed, nao.VELOCITY_LIMITS[n]) for n in NOTES_JOINTS])
    stiffness = []
    for msg in fake.replies:
        assert len(msg["Position"]) == 25 and len(msg["Stiffness"]) == 25
        pos = np.array(msg["Position"])
        for i, name in enumerate(NOTES_JOINTS):
            if name in lo:
                assert lo[name] - 1e-6 <= pos[i] <= hi[name] + 1e-6, name
        if max(msg["Stiffness"]) > 0:  # the rate limit (limp frames may jump to the measurement)
            assert np.all(np.abs(pos - previous) <= speed * 0.012 + 1e-5)
        previous = pos
        stiffness.append(msg["Stiffness"][knee])
        assert len(msg["Chest"]) == 3
    ramp = np.array(stiffness[:n_stand])
    assert ramp[0] < 0.1 and ramp[n_stand - 1] == pytest.approx(1.0)
    assert np.all(np.diff(ramp) >= -1e-7)  # monotonic ramp over the blend
    assert n_stand >= round(FAST.start_blend_s / 0.012)
    knee = NOTES_JOINTS.index("LKneePitch")
    assert fake.replies[n_stand - 1]["Position"][knee] < math.radians(121.04)  # clipped
    assert stiffness[-1] == 0.0  # close(): sat down and went limp


def test_every_actuator_frame_keeps_to_lolas_msgpack_subset(sock):
    fake = _served(sock)
    try:
        with LolaRobot(sock, FAST) as robot:
            for _ in range(5):
                robot.command(robot.read().q)
                robot.step()
    finally:
        fake.close()
    raw_replies = [msgpack.packb(m, use_single_float=True) for m in fake.replies]
    assert raw_replies
    for data in raw_replies:
        check_subset(data)  # the re-encoded replies, and the decoded types
    for msg in fake.replies:
        assert set(msg) <= {"Position", "Stiffness", "Chest"}
        assert all(isinstance(v, float) for key in msg for v in msg[key])


def test_watchdog_resends_a_slow_tick_and_sits_down_a_stalled_engine(sock):
    fake = _served(sock, lockstep=False, stiffness=1.0)
    try:
        robot = LolaRobot(sock, FAST)
        for _ in range(10):
            robot.command(robot.read().q)
            robot.step()
        n_before = robot.counters["missed_frames"]
        robot.command(robot.read().q)
        sent = len(fake.sent)  # one slow tick: 2 frames pass without a command
        assert fake.wait_for(lambda: len(fake.sent) >= sent + 2)
        robot.step()
        slow = robot.counters["missed_frames"] - n_before
        assert slow >= 1 and robot.stop_reason is None
        with robot._cond:  # the whole process stalls (I/O thread included): frames queue up
            sent = len(fake.sent)
            assert fake.wait_for(lambda: len(fake.sent) >= sent + 4)
        for _ in range(3):
            robot.command(robot.read().q)
            robot.step()
        assert robot.counters["stale_frames"] >= 2  # answered at once, the engine got the newest
        assert robot.stop_reason is None
        replies_before_stall = len(fake.replies)
        frames_before_stall = len(fake.sent)
        # the engine stalls: after max_missed_frames frames the watchdog sits the robot down
        assert fake.wait_for(lambda: "watchdog" in (robot.stop_reason or ""))
        assert len(fake.replies) - replies_before_stall >= len(fake.sent) - frames_before_stall - 1
        assert fake.wait_for(lambda: max(fake.replies[-1]["Stiffness"]) == 0.0)  # sat, limp
        last = fake.replies[-1]
        robot.close()
    finally:
        fake.close()
    assert max(last["Stiffness"]) == 0.0  # limp after sitting
    sitting = [m for m in fake.replies if max(m["Stiffness"]) == pytest.approx(0.5)]
    assert sitting, "the robot sat down at the sit stiffness before going limp"
    knee = NOTES_JOINTS.index("LKneePitch")
    assert sitting[-1]["Position"][knee] > 1.5  # knees bent to the sitting posture


def test_chest_button_stops_the_walk_and_keeps_the_files(sock, tmp_path):
    press_at = 300  # frames: after the stand-up (42 frames), during the walk
    fake = _served(sock, on_frame=lambda n, f: f["Touch"].__setitem__(0, float(n >= press_at)))
    cfg = dataclasses.replace(Config(), lola=FAST)
    cfg = dataclasses.replace(cfg, engine=dataclasses.replace(cfg.engine, steps=10))
    try:
        m = run_walk(cfg, tmp_path / "run", progress=False, backend=LolaBackend(sock))
    finally:
        fake.close()
    assert m["stop_reason"] == "chest button pressed"
    assert m["robot"] == "lola" and m["has_truth"] is False
    assert m["log_rows"] < 300 and m["lola"]["frames"] > press_at
    saved = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert saved["stop_reason"] == "chest button pressed"
    header = (tmp_path / "run" / "log.csv").read_text().splitlines()[0].split(",")
    assert "zmp_true_x" in header  # same columns; truth left empty (NaN) without a simulator
    assert max(fake.replies[-1]["Stiffness"]) == 0.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"battery": 0.05}, "battery at 5 %"), ({"status": [0] * 9 + [3] + [0] * 15}, "LHipPitch")],
)
def test_refuses_to_start_on_low_battery_or_hot_leg(sock, kwargs, message):
    fake = _served(sock, **kwargs)
    try:
        with pytest.raises(LolaSafetyError, match=message):
            LolaRobot(sock, FAST)
    finally:
        fake.close()
    assert fake.replies == []  # nothing was commanded


def test_cli_low_battery_is_a_clear_error(sock, tmp_path, capsys):
    from zmpwalk.cli import main

    fake = _served(sock, battery=0.1)
    try:
        status = main(["walk", "--robot", f"lola:{sock}", "--out", str(tmp_path / "r"),
                       "--no-progress"])  # fmt: skip
    finally:
        fake.close()
    assert status == 2
    assert "battery at 10 %" in capsys.readouterr().err


def test_dropped_connection_is_a_clear_error_and_keeps_log_and_metrics(sock, tmp_path):
    # the server closes after 260 frames; how many of them the stand-up takes varies with the
    # threads' timing (with 200, 99 walking ticks were seen once under load)
    fake = _served(sock, close_after=260)
    cfg = dataclasses.replace(Config(), lola=FAST)
    try:
        with pytest.raises(LolaConnectionError, match="closed the connection"):
            run_walk(cfg, tmp_path / "run", progress=False, backend=LolaBackend(sock))
    finally:
        fake.close()
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert "LolaConnectionError" in m["error"]
    rows = (tmp_path / "run" / "log.csv").read_text().splitlines()
    # the ticks before the drop are all kept, and the metrics count the same ticks (how many
    # frames the stand-up and the engine's set-up take depends on the machine's load)
    assert len(rows) > 1 and m["log_rows"] == len(rows) - 1 == m["ticks"]


def test_parse_robot_and_no_server():
    assert parse_robot("sim").name == "sim"
    assert parse_robot("lola").path == "/tmp/robocup"
    assert parse_robot("lola:/x/y").path == "/x/y"
    with pytest.raises(ValueError, match="unknown robot"):
        parse_robot("nao")
    with pytest.raises(LolaConnectionError, match="cannot connect"):
        LolaRobot("/nonexistent/lola.sock", dataclasses.replace(FAST, connect_timeout_s=0.0))


@pytest.mark.parametrize(
    ("edit", "reason"),
    [(lambda f: f.__setitem__("Angles", [0.0, 0.9]), "tilt"),
     (lambda f: f.__setitem__("FSR", [0.0] * 8), "feet carry")],
)
def test_fall_lowers_the_stiffness(sock, edit, reason):
    fall_at = 20
    fake = _served(sock, stiffness=1.0, on_frame=lambda n, f: edit(f) if n >= fall_at else None)
    try:
        robot = LolaRobot(sock, FAST)
        while not robot.fallen and len(fake.sent) < 200:
            robot.command(robot.read().q)
            robot.step()
        legs, arms = FAST.fall_stiffness
        knee = NOTES_JOINTS.index("LKneePitch")
        assert fake.wait_for(lambda: fake.replies[-1]["Stiffness"][knee] == pytest.approx(legs))
        after_fall = list(fake.replies)
        robot.close()
    finally:
        fake.close()
    assert robot.fallen and reason in robot.stop_reason
    last = after_fall[-1]["Stiffness"]
    assert last[NOTES_JOINTS.index("LKneePitch")] == pytest.approx(legs)
    assert last[NOTES_JOINTS.index("LShoulderPitch")] == pytest.approx(arms)
    assert max(fake.replies[-1]["Stiffness"]) == 0.0  # limp at the end
