"""NAO constants, the generated MuJoCo model, postures and the sensor maths (no long simulation)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zmpwalk.config.sim import RobotConfig, SensorConfig
from zmpwalk.nao import description as nao
from zmpwalk.nao.description import JOINT_INDEX
from zmpwalk.nao.disturbances import Push, constant_push, parse_push
from zmpwalk.nao.posture import (
    com_height_of_bend,
    crouch_bend,
    crouch_posture,
    default_posture,
    posture_from_mapping,
)
from zmpwalk.settings import ConfigError
from zmpwalk.sim.mujoco import mjcf, require_mujoco
from zmpwalk.sim.mujoco.sensors import (
    FSR_XY_IN_FOOT,
    FsrLayout,
    RawReadings,
    SensorModel,
    contact_cop,
    cop_from_wrench,
    distribute_to_fsrs,
    fsr_cop,
)

mujoco = require_mujoco()  # after MUJOCO_GL is chosen (headless: EGL)

README_MASS = 5.3054
README_COM = np.array([0.02118, 0.0, -0.03555])


@pytest.fixture(scope="module")
def model():
    return mjcf.load_model()


# ----------------------------------------------------------------------------- constants
def test_nao_constants_match_the_parameter_file():
    p = nao.load_parameters()
    joints = [ln["joint"] for ln in p["links"] if ln["joint"]]
    assert nao.JOINT_NAMES == tuple(j["name"] for j in joints)
    assert len(nao.JOINT_NAMES) == 26
    assert nao.LEG_JOINTS["left"] == (
        "LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll"
    )
    assert all(n in nao.JOINT_NAMES for side in nao.LEG_JOINTS.values() for n in side)
    for j in joints:
        assert nao.JOINT_LIMITS[j["name"]] == tuple(j["range"])
    assert nao.KINEMATIC_CONSTANTS["ThighLength"] == 0.1
    assert nao.KINEMATIC_CONSTANTS["TibiaLength"] == 0.1029
    assert nao.KINEMATIC_CONSTANTS["FootHeight"] == 0.04511
    assert nao.SOLE_SIZE == (0.157, 0.088)
    # the notes' foot frame: sole-rectangle centre (0.0315, +-0.006, -0.04511) from the ankle
    np.testing.assert_allclose(nao.SOLE_OFFSET_IN_ANKLE["left"], [0.0315, 0.006, -0.04511])
    np.testing.assert_allclose(nao.SOLE_OFFSET_IN_ANKLE["right"], [0.0315, -0.006, -0.04511])
    assert nao.FSR_POSITIONS["left"].shape == (4, 3)
    np.testing.assert_allclose(
        nao.FSR_POSITIONS["right"][0], p["fsr"]["RFsrFL"]["xyz_in_ankle_frame"]
    )
    assert nao.TOTAL_MASS == pytest.approx(README_MASS, rel=1e-4)
    assert nao.MIMIC_JOINTS == {"RHipYawPitch": ("LHipYawPitch", 1.0, 0.0)}
    assert nao.MOTOR_OF_JOINT["LKneePitch"]["gear_ratio"] == 130.85


def test_load_parameters_returns_independent_copies():
    a = nao.load_parameters()
    a["links"].clear()
    assert nao.load_parameters()["links"]


# -------------------------------------------------------------------------------- model
def _independent_com(q: dict[str, float]) -> np.ndarray:
    """Whole-body CoM in the torso frame by chaining the json's joint origins and axes."""
    return _independent_chain(q)[0]


def _independent_chain(q: dict[str, float]):
    """(CoM, {link: (rotation, position)}) in the torso frame, from the json alone."""
    links = nao.load_parameters()["links"]
    frames = {"torso": (np.eye(3), np.zeros(3))}
    total = np.zeros(3)
    mass = 0.0
    for ln in links:
        if ln["joint"] is None:
            rot, pos = frames["torso"]
        else:
            prot, ppos = frames[ln["parent"]]
            axis = np.asarray(ln["joint"]["axis"]) / np.linalg.norm(ln["joint"]["axis"])
            angle = q.get(ln["joint"]["name"], 0.0)
            k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            r = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
            pos = ppos + prot @ np.asarray(ln["joint"]["origin_xyz"])
            rot = prot @ r
        frames[ln["name"]] = (rot, pos)
        total += ln["mass"] * (pos + rot @ np.asarray(ln["com"]))
        mass += ln["mass"]
    return total / mass, frames


def _model_com(model, q: dict[str, float]) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[0:7] = (0, 0, 0, 1, 0, 0, 0)
    for name, angle in q.items():
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = angle
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return data.subtree_com[model.body("torso").id].copy()


def test_model_mass_and_zero_posture_com_are_the_parameters(model):
    assert mujoco.mj_getTotalmass(model) == pytest.approx(README_MASS, rel=1e-3)
    assert mujoco.mj_getTotalmass(model) == pytest.approx(nao.TOTAL_MASS, rel=1e-12)
    com = _model_com(model, {})
    np.testing.assert_allclose(com, README_COM, atol=1e-5)
    np.testing.assert_allclose(com, _independent_com({}), atol=1e-12)


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=26, max_size=26))
def test_model_com_equals_an_independent_chain_at_any_posture(fractions):
    model = mjcf.load_model()
    q = {}
    for name, u in zip(nao.JOINT_NAMES, fractions, strict=True):
        lo, hi = nao.JOINT_LIMITS[name]
        q[name] = lo + u * (hi - lo)
    q["RHipYawPitch"] = q["LHipYawPitch"]
    np.testing.assert_allclose(_model_com(model, q), _independent_com(q), atol=1e-10)


def test_every_joint_range_axis_and_servo_is_the_parameters(model):
    p = nao.load_parameters()
    cfg = RobotConfig()
    for ln in p["links"][1:]:
        j = ln["joint"]
        jid = model.joint(j["name"]).id
        assert model.jnt_limited[jid]
        np.testing.assert_array_equal(model.jnt_range[jid], j["range"])
        axis = np.asarray(j["axis"]) / np.linalg.norm(j["axis"])
        np.testing.assert_allclose(model.jnt_axis[jid], axis)
    assert model.nu == 25
    actuated = [model.actuator(i).name for i in range(model.nu)]
    assert "RHipYawPitch" not in actuated
    assert set(actuated) == set(nao.JOINT_NAMES) - {"RHipYawPitch"}
    for i, name in enumerate(actuated):
        assert model.actuator_trnid[i][0] == model.joint(name).id
        np.testing.assert_array_equal(model.actuator_ctrlrange[i], nao.JOINT_LIMITS[name])
        assert model.actuator_gainprm[i][0] == cfg.servo_kp
        assert model.actuator_biasprm[i][2] == -cfg.servo_kv
        assert model.actuator_forcerange[i][1] <= cfg.servo_torque_limit
    assert model.actuator_forcerange[actuated.index("LKneePitch")][1] == 5.0
    assert model.actuator_forcerange[actuated.index("HeadYaw")][1] == 2.27  # motor stall torque
    # armature = rotor inertia * gear^2
    kid = model.joint("LKneePitch").id
    assert model.dof_armature[model.jnt_dofadr[kid]] == pytest.approx(1.2e-7 * 130.85**2)


def test_hip_yaw_pitch_joints_are_coupled_by_one_equality(model):
    assert model.neq == 1
    j1, j2 = model.eq_obj1id[0], model.eq_obj2id[0]
    assert {model.joint(j1).name, model.joint(j2).name} == {"LHipYawPitch", "RHipYawPitch"}
    np.testing.assert_allclose(model.eq_data[0][:5], [0, 1, 0, 0, 0])


def _touches(model, a, b):
    return bool(model.geom_contype[a] & model.geom_conaffinity[b]) or bool(
        model.geom_contype[b] & model.geom_conaffinity[a]
    )


def test_only_the_feet_collide_and_only_with_the_ground(model):
    colliding = [
        g for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]
    ]
    names = {model.geom(g).name for g in colliding}
    assert names == {"ground", "l_foot", "r_foot"}
    lf, rf = model.geom("l_foot").id, model.geom("r_foot").id
    ground = model.geom("ground").id
    assert _touches(model, lf, ground) and _touches(model, rf, ground)
    assert not _touches(model, lf, rf)


def test_foot_boxes_are_the_sole_rectangle_on_the_sole_plane(model):
    for side, name in mjcf.FOOT_GEOMS.items():
        g = model.geom(name).id
        half = model.geom_size[g]
        assert (2 * half[0], 2 * half[1]) == pytest.approx(nao.SOLE_SIZE)
        centre = model.geom_pos[g]
        np.testing.assert_allclose(centre[:2], nao.SOLE_OFFSET_IN_ANKLE[side][:2])
        assert centre[2] - half[2] == pytest.approx(-nao.KINEMATIC_CONSTANTS["FootHeight"])
        assert model.geom_friction[g][0] == 1.0


def test_uneven_ground_is_seeded_bounded_and_flat_at_the_start():
    cfg = RobotConfig(ground="uneven", ground_step_height=0.01, ground_seed=3)
    xs, ys, h = mjcf.ground_cells(cfg)
    np.testing.assert_array_equal(h, mjcf.ground_cells(cfg)[2])
    other = mjcf.ground_cells(RobotConfig(ground="uneven", ground_seed=4))[2]
    assert not np.array_equal(h, other)
    assert h.min() >= 0.0 and 0.009 < h.max() <= 0.01
    assert h[np.argmin(np.abs(ys)), np.argmin(np.abs(xs))] == 0.0  # start cell flat
    # the surface MuJoCo collides with is at those heights: cast rays down onto it
    model = mjcf.load_model(cfg)
    data = mujoco.MjData(model)
    data.qpos[0] = -10.0  # the robot out of the way
    mujoco.mj_forward(model, data)
    geomid = np.zeros(1, dtype=np.int32)
    rng = np.random.default_rng(0)
    for _ in range(20):
        i, j = rng.integers(len(ys)), rng.integers(len(xs))
        x = xs[j] + rng.uniform(-0.4, 0.4) * cfg.ground_cell_size
        y = ys[i] + rng.uniform(-0.4, 0.4) * cfg.ground_cell_size
        dist = mujoco.mj_ray(model, data, np.array([x, y, 1.0]), np.array([0, 0, -1.0]),
                             None, 1, -1, geomid)
        assert 1.0 - dist == pytest.approx(h[i, j], abs=1e-9)
        hit = model.geom(geomid[0])
        assert hit.name == ("ground" if h[i, j] == 0 else f"step_{i}_{j}")
        assert _touches(model, hit.id, model.geom("l_foot").id)
        assert not _touches(model, hit.id, model.geom("ground").id)


def test_mjcf_is_generated_and_compiles_for_each_config():
    xml = mjcf.build_mjcf(RobotConfig(physics_dt=0.002, control_dt=0.01, servo_kp=40.0))
    assert 'timestep="0.002"' in xml and "<mesh" not in xml
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.actuator_gainprm[0][0] == 40.0


# ------------------------------------------------------------------------------ postures
def test_default_posture_has_arms_down_and_is_within_limits():
    q = default_posture()
    assert q[JOINT_INDEX["LShoulderPitch"]] == pytest.approx(math.pi / 2)
    assert q[JOINT_INDEX["LShoulderRoll"]] > 0 > q[JOINT_INDEX["RShoulderRoll"]]
    for name, i in JOINT_INDEX.items():
        lo, hi = nao.JOINT_LIMITS[name]
        assert lo <= q[i] <= hi
    with pytest.raises(ValueError, match="unknown joint"):
        posture_from_mapping({"LKnee": 0.1})


def test_crouch_puts_the_com_at_the_requested_height(model):
    for h in (0.24, 0.26):
        bend = crouch_bend(h)
        assert com_height_of_bend(bend) == pytest.approx(h, abs=1e-6)
        q = crouch_posture(h)
        assert q[JOINT_INDEX["LKneePitch"]] == pytest.approx(2 * bend)
        assert q[JOINT_INDEX["RHipPitch"]] == pytest.approx(-bend)
        # independent check: CoM height above the sole by the json chain
        angles = {n: q[i] for n, i in JOINT_INDEX.items()}
        com, frames = _independent_chain(angles)
        rot, pos = frames["l_ankle"]
        sole = pos + rot @ np.array([0, 0, -nao.KINEMATIC_CONSTANTS["FootHeight"]])
        assert com[2] - sole[2] == pytest.approx(h, abs=1e-6)
        np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)  # foot flat, torso upright
    with pytest.raises(ValueError, match="com_height"):
        crouch_bend(0.4)


# --------------------------------------------------------------------------- sensor maths
def test_contact_cop_of_vertical_forces_is_the_force_weighted_mean():
    rng = np.random.default_rng(1)
    pts = rng.uniform(-0.1, 0.1, (5, 3))
    pts[:, 2] = 0.0
    f = np.zeros((5, 3))
    f[:, 2] = rng.uniform(1, 10, 5)
    cop, fz = contact_cop(pts, f)
    np.testing.assert_allclose(cop, (f[:, 2] @ pts[:, :2]) / f[:, 2].sum(), atol=1e-14)
    assert fz == pytest.approx(f[:, 2].sum())
    assert np.all(np.isnan(contact_cop(pts, -f)[0]))


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 10**6))
def test_contact_cop_has_no_tangential_moment(seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.1, 0.1, (4, 3))
    f = rng.uniform(-2, 2, (4, 3))
    f[:, 2] = rng.uniform(1, 10, 4)
    cop, _ = contact_cop(pts, f)
    about = pts - np.array([cop[0], cop[1], 0.0])
    moment = np.cross(about, f).sum(axis=0)
    np.testing.assert_allclose(moment[:2], 0.0, atol=1e-12)
    # the same from the resultant wrench
    cop2, _ = cop_from_wrench(f.sum(axis=0), np.cross(pts, f).sum(axis=0))
    np.testing.assert_allclose(cop2, cop, atol=1e-14)


@settings(max_examples=100, deadline=None)
@given(
    st.sampled_from(["left", "right"]),
    st.floats(1.0, 60.0),
    st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4),
)
def test_fsr_distribution_inside_the_hull_is_exact_and_non_negative(side, fz, weights):
    xy = FSR_XY_IN_FOOT[side]
    w = np.asarray(weights) + 1e-3
    cop = (w / w.sum()) @ xy  # a point of the FSRs' convex hull
    forces = distribute_to_fsrs(fz, cop, xy)
    assert forces.min() >= 0.0
    assert forces.sum() == pytest.approx(fz, rel=1e-9)
    back, load = fsr_cop(forces, xy)
    np.testing.assert_allclose(back, cop, atol=1e-9)
    assert load == pytest.approx(fz)


def test_fsr_distribution_is_the_planar_elastic_solution_and_saturates_outside():
    xy = FSR_XY_IN_FOOT["left"]
    cop = np.array([0.002, -0.001])
    f = distribute_to_fsrs(20.0, cop, xy)
    # rigid plate on equal springs: forces are an affine function of the FSR positions
    design = np.column_stack([np.ones(4), xy])
    coef, *_ = np.linalg.lstsq(design, f, rcond=None)
    np.testing.assert_allclose(design @ coef, f, atol=1e-12)
    # far beyond the toe: all load on the front FSRs, CoP on the hull's front edge
    f = distribute_to_fsrs(20.0, np.array([0.07, 0.0]), xy)
    assert f.min() >= 0.0 and f[2:].sum() == pytest.approx(0.0, abs=1e-9)
    back, _ = fsr_cop(f, xy)
    assert back[0] == pytest.approx(xy[0, 0])
    assert np.all(distribute_to_fsrs(0.0, cop, xy) == 0.0)
    assert np.all(fsr_cop(np.zeros(4), xy, min_load=1.0)[0] == 0.0)


def _fsr_reference(fz, cop, xy):
    """The documented rule, computed directly: the minimum-norm solution ``pinv(A) w`` if it is
    non-negative, else SciPy's public NNLS on the moment-weighted rows."""
    from scipy.optimize import nnls

    a = np.vstack([np.ones(4), xy[:, 0], xy[:, 1]])
    w = np.array([fz, fz * cop[0], fz * cop[1]])
    f = np.linalg.pinv(a) @ w
    if f.min() >= 0.0:
        return f
    scale = np.array([1.0, 20.0, 20.0])
    return nnls(a * scale[:, None], w * scale)[0]


@pytest.mark.parametrize("side", ["left", "right"])
def test_fsr_layout_and_distribute_equal_the_pinv_or_nnls_rule(side):
    xy = FSR_XY_IN_FOOT[side]
    layout = FsrLayout(xy)
    rng = np.random.default_rng(11)
    fallback = 0
    for _ in range(1000):
        # inside the FSRs' hull, near its edges and outside it
        cop = rng.uniform((-0.085, -0.04), (0.06, 0.035))
        fz = float(rng.uniform(0.05, 80.0))
        ref = _fsr_reference(fz, cop, xy)
        fallback += bool((layout.pinv @ [fz, fz * cop[0], fz * cop[1]]).min() < 0.0)
        np.testing.assert_allclose(layout.distribute(fz, cop[0], cop[1]), ref, rtol=0,
                                   atol=1e-12 * fz)
        np.testing.assert_allclose(distribute_to_fsrs(fz, cop, xy), ref, rtol=0, atol=1e-12 * fz)
        np.testing.assert_array_equal(layout.distribute(fz, cop[0], cop[1]),
                                      distribute_to_fsrs(fz, cop, xy, layout.pinv))
        f = ref.tolist()
        cx, cy, load = layout.cop(f)
        back, load_ref = fsr_cop(ref, xy)
        np.testing.assert_allclose((cx, cy, load), (*back, load_ref), rtol=1e-12, atol=1e-15)
    assert 100 < fallback < 900  # both branches were exercised
    assert np.all(layout.distribute(0.0, 0.0, 0.0) == 0.0)
    with pytest.raises(ValueError, match="fsr_xy"):
        FsrLayout(np.zeros((4, 3)))


def _raw(t, fl, fr):
    return RawReadings(
        t=t, q=np.zeros(26), fsr_left=np.asarray(fl, float), fsr_right=np.asarray(fr, float),
        imu_acc=np.array([0, 0, 9.81]), imu_gyro=np.zeros(3), imu_quat=np.array([1.0, 0, 0, 0]),
    )


def test_sensor_model_delays_and_biases_the_fsrs():
    cfg = SensorConfig(
        profile="realistic", fsr_delay_samples=3, fsr_noise_std=0.0, encoder_noise_std=0.0,
        gyro_noise_std=0.0, acc_noise_std=0.0, zmp_bias_left=(0.004, -0.002),
        zmp_bias_right=(-0.001, 0.003),
    )
    model = SensorModel(cfg)
    xy_l, xy_r = FSR_XY_IN_FOOT["left"], FSR_XY_IN_FOOT["right"]
    inputs, outputs = [], []
    for k in range(12):
        cop_l = np.array([0.002 * k - 0.01, 0.001 * k - 0.005])
        cop_r = np.array([0.0, -0.001 * k])
        fl = distribute_to_fsrs(20.0 + k, cop_l, xy_l)
        fr = distribute_to_fsrs(30.0 - k, cop_r, xy_r)
        inputs.append((cop_l, cop_r, fl.sum(), fr.sum()))
        outputs.append(model.apply(_raw(0.01 * k, fl, fr)))
    for k in range(12):
        src = inputs[max(k - 3, 0)]
        out = outputs[k]
        cl, load_l = fsr_cop(out.fsr_left, xy_l)
        cr, load_r = fsr_cop(out.fsr_right, xy_r)
        np.testing.assert_allclose(cl, src[0] + [0.004, -0.002], atol=1e-12)
        np.testing.assert_allclose(cr, src[1] + [-0.001, 0.003], atol=1e-12)
        assert load_l == pytest.approx(src[2]) and load_r == pytest.approx(src[3])
    ideal = SensorModel(SensorConfig(profile="ideal"))
    raw = _raw(0.0, [1, 2, 3, 4], [4, 3, 2, 1])
    assert ideal.apply(raw) is raw


def test_sensor_model_reports_the_bias_it_really_applied():
    """Inside the FSR hull the applied shift is the configured bias; a CoP pushed past the hull
    is clipped to it, and the reported shift is what the biased forces show (independently:
    the CoP of the output forces minus the CoP of the input forces)."""
    bias_l, bias_r = (0.004, -0.002), (0.03, 0.0)  # the right one pushes past the hull's toe
    cfg = SensorConfig(
        profile="realistic", fsr_delay_samples=0, fsr_noise_std=0.0, encoder_noise_std=0.0,
        gyro_noise_std=0.0, acc_noise_std=0.0, zmp_bias_left=bias_l, zmp_bias_right=bias_r,
    )
    model = SensorModel(cfg)
    xy_l, xy_r = FSR_XY_IN_FOOT["left"], FSR_XY_IN_FOOT["right"]
    toe = xy_r[:, 0].max()
    cop_r = np.array([toe - 0.01, 0.0])  # 1 cm behind the front FSRs
    fl = distribute_to_fsrs(20.0, np.array([0.0, 0.0]), xy_l)
    fr = distribute_to_fsrs(25.0, cop_r, xy_r)
    out = model.apply(_raw(0.0, fl, fr))
    applied = model.applied_bias
    np.testing.assert_allclose(applied[0], bias_l, atol=1e-12)
    shown = fsr_cop(out.fsr_right, xy_r)[0] - fsr_cop(fr, xy_r)[0]
    np.testing.assert_allclose(applied[1], shown, atol=1e-12)
    assert applied[1][0] == pytest.approx(0.01, abs=1e-9)  # only up to the hull
    unloaded = model.apply(_raw(0.01, fl, np.zeros(4)))
    assert unloaded.fsr_right.sum() == 0.0 and not model.applied_bias[1].any()
    ideal = SensorModel(SensorConfig(profile="ideal"))
    ideal.apply(_raw(0.0, fl, fr))
    assert not ideal.applied_bias.any()


def test_sensor_model_noise_has_the_configured_spread():
    cfg = SensorConfig(profile="realistic", fsr_delay_samples=0, zmp_bias_left=(0.0, 0.0),
                       zmp_bias_right=(0.0, 0.0), fsr_noise_std=0.3, encoder_noise_std=0.001,
                       gyro_noise_std=0.02, acc_noise_std=0.05, seed=7)
    model = SensorModel(cfg)
    raw = _raw(0.0, [5, 5, 5, 5], [5, 5, 5, 5])
    outs = [model.apply(raw) for _ in range(3000)]
    fsr = np.array([o.fsr_left for o in outs]) - 5.0
    q = np.array([o.q for o in outs])
    gyro = np.array([o.imu_gyro for o in outs])
    assert fsr.std() == pytest.approx(0.3, rel=0.05) and abs(fsr.mean()) < 0.02
    assert q.std() == pytest.approx(0.001, rel=0.05)
    assert gyro.std() == pytest.approx(0.02, rel=0.05)
    again = SensorModel(cfg).apply(raw)  # seeded: reproducible
    np.testing.assert_array_equal(again.fsr_left, outs[0].fsr_left)


# ------------------------------------------------------------------------------ configs
def test_robot_config_rejects_bad_values():
    with pytest.raises(ConfigError, match="control_dt"):
        RobotConfig(physics_dt=0.003, control_dt=0.01)
    with pytest.raises(ConfigError, match="ground"):
        RobotConfig(ground="rocky")
    with pytest.raises(ConfigError, match="profile"):
        SensorConfig(profile="noisy")
    with pytest.raises(ConfigError, match="zmp_bias_left"):
        SensorConfig(zmp_bias_left=(0.2, 0.0))
    assert RobotConfig().substeps == 10


def test_pushes_validate_and_parse():
    p = parse_push("1.5,20,-5,0.2")
    assert p == Push(1.5, 0.2, (20.0, -5.0, 0.0))
    assert p.active(1.5) and p.active(1.69) and not p.active(1.7) and not p.active(1.4)
    assert p.changes_within(1.49, 1.5) and not p.changes_within(1.5, 1.6)
    c = constant_push((3.0, 0.0, 0.0), start=1.0)
    assert c.active(1e6) and math.isinf(parse_push("0,1,0,inf").duration)
    for bad in ("1,2,3", "a,1,2,3", "-1,1,1,1", "1,1,1,0", "1,nan,1,1"):
        with pytest.raises(ValueError, match="push"):
            parse_push(bad)
