"""Leg FK and the encoder CoM (eq. 11) against MuJoCo.

The reference is a minimal MuJoCo model built here from ``nao_parameters.json`` (link bodies
with the json's joint axes, origins, masses, CoMs and inertias; no geometry), so the test does
not depend on zmpwalk's own simulation model; a second test checks that model too.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics as kin
from zmpwalk.sim.mujoco import require_mujoco

mujoco = require_mujoco()  # after MUJOCO_GL is chosen (headless: EGL)

SIDES = ("left", "right")
ANKLE_SITE = {"left": "l_ankle_site", "right": "r_ankle_site"}
CENTRE_SITE = {"left": "l_centre_site", "right": "r_centre_site"}


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def reference_mjcf(free: bool) -> str:
    """Bodies from the json's link table; sites at the ankle joints and the sole centres."""
    links = nao.load_parameters()["links"]
    children: dict[str, list[dict]] = {}
    for ln in links[1:]:
        children.setdefault(ln["parent"], []).append(ln)

    def inertial(ln) -> str:
        i = ln["inertia"]
        tensor = _f([i["ixx"], i["iyy"], i["izz"], i["ixy"], i["ixz"], i["iyz"]])
        return f'<inertial pos="{_f(ln["com"])}" mass="{ln["mass"]!r}" fullinertia="{tensor}"/>'

    def body(ln) -> str:
        j = ln["joint"]
        assert all(v == 0.0 for v in j["origin_rpy"])
        parts = [f'<body name="{ln["name"]}" pos="{_f(j["origin_xyz"])}">',
                 f'<joint name="{j["name"]}" type="hinge" axis="{_f(j["axis"])}"/>', inertial(ln)]
        for side in SIDES:
            if ln["name"] == nao.ANKLE_LINK[side]:
                parts.append(f'<site name="{ANKLE_SITE[side]}" pos="0 0 0"/>')
                parts.append(f'<site name="{CENTRE_SITE[side]}" '
                             f'pos="{_f(nao.SOLE_OFFSET_IN_ANKLE[side])}"/>')
        parts += [body(c) for c in children.get(ln["name"], [])]
        parts.append("</body>")
        return "\n".join(parts)

    torso = links[0]
    root = '<freejoint name="root"/>' if free else ""
    return f"""<mujoco model="nao_reference">
  <compiler angle="radian" inertiafromgeom="false"/>
  <worldbody>
    <body name="{torso['name']}">{root}{inertial(torso)}
      {"".join(body(c) for c in children[torso['name']])}
    </body>
  </worldbody>
</mujoco>"""


@pytest.fixture(scope="module")
def fixed_model():
    m = mujoco.MjModel.from_xml_string(reference_mjcf(free=False))
    assert m.nq == len(nao.JOINT_NAMES)
    return m


@pytest.fixture(scope="module")
def free_model():
    return mujoco.MjModel.from_xml_string(reference_mjcf(free=True))


def qpos_address(model, name) -> int:
    return int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)])


def random_posture(rng) -> np.ndarray:
    """All 26 joints uniformly inside their limits (RHipYawPitch independent: more general)."""
    lo = np.array([nao.JOINT_LIMITS[n][0] for n in nao.JOINT_NAMES])
    hi = np.array([nao.JOINT_LIMITS[n][1] for n in nao.JOINT_NAMES])
    return rng.uniform(lo, hi)


def set_posture(model, data, q, root_quat=None, root_pos=(0.0, 0.0, 0.0)):
    for name, value in zip(nao.JOINT_NAMES, q, strict=True):
        data.qpos[qpos_address(model, name)] = value
    if root_quat is not None:
        a = qpos_address(model, "root")
        data.qpos[a:a + 3] = root_pos
        data.qpos[a + 3:a + 7] = root_quat
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)


def site_pose(model, data, name):
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    return data.site_xpos[i].copy(), data.site_xmat[i].reshape(3, 3).copy()


def whole_body_com(model, data):
    torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    return data.subtree_com[torso].copy()


def leg_angles(q, side):
    index = {n: i for i, n in enumerate(nao.JOINT_NAMES)}
    return q[[index[n] for n in nao.LEG_JOINTS[side]]]


def test_total_mass_and_zero_posture_com_match_mujoco(fixed_model):
    data = mujoco.MjData(fixed_model)
    set_posture(fixed_model, data, np.zeros(26))
    model = kin.BodyModel()
    assert model.total_mass == pytest.approx(float(fixed_model.body_subtreemass[1]), abs=1e-12)
    assert model.total_mass == pytest.approx(nao.TOTAL_MASS, abs=1e-12)
    np.testing.assert_allclose(kin.com_position({}), whole_body_com(fixed_model, data), atol=1e-14)


def test_leg_fk_matches_mujoco_for_random_postures(fixed_model):
    data = mujoco.MjData(fixed_model)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(300):
        q = random_posture(rng)
        set_posture(fixed_model, data, q)
        for side in SIDES:
            for site, offset in ((ANKLE_SITE[side], kin.ANKLE), (CENTRE_SITE[side], None)):
                p, R = site_pose(fixed_model, data, site)
                T = kin.leg_fk(side, leg_angles(q, side), offset)
                worst = max(worst, float(np.abs(T[:3, 3] - p).max()),
                            float(np.abs(T[:3, :3] - R).max()))
    assert worst < 1e-12


def test_link_poses_match_mujoco_bodies(fixed_model):
    data = mujoco.MjData(fixed_model)
    rng = np.random.default_rng(6)
    body_model = kin.BodyModel()
    for _ in range(50):
        q = random_posture(rng)
        set_posture(fixed_model, data, q)
        rot, pos = body_model.link_poses(q)
        for i, name in enumerate(body_model.link_names):
            b = mujoco.mj_name2id(fixed_model, mujoco.mjtObj.mjOBJ_BODY, name)
            np.testing.assert_allclose(pos[i], data.xpos[b], atol=1e-12)
            np.testing.assert_allclose(rot[i], data.xmat[b].reshape(3, 3), atol=1e-12)


def test_encoder_com_matches_mujoco_subtree_com(fixed_model):
    data = mujoco.MjData(fixed_model)
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(500):
        q = random_posture(rng)
        set_posture(fixed_model, data, q)
        reference = whole_body_com(fixed_model, data)
        worst = max(worst, float(np.abs(kin.com_position(q) - reference).max()))
        as_dict = dict(zip(nao.JOINT_NAMES, q, strict=True))
        np.testing.assert_allclose(kin.com_position(as_dict), reference, atol=1e-12)
    assert worst < 1e-12


def test_com_in_foot_frame_matches_mujoco(fixed_model):
    data = mujoco.MjData(fixed_model)
    rng = np.random.default_rng(8)
    for _ in range(200):
        q = random_posture(rng)
        set_posture(fixed_model, data, q)
        com = whole_body_com(fixed_model, data)
        for side in SIDES:
            p, R = site_pose(fixed_model, data, CENTRE_SITE[side])
            np.testing.assert_allclose(kin.com_in_foot_frame(q, side), R.T @ (com - p), atol=1e-12)
            p, R = site_pose(fixed_model, data, ANKLE_SITE[side])
            np.testing.assert_allclose(kin.com_in_foot_frame(q, side, foot_offset=kin.ANKLE),
                                       R.T @ (com - p), atol=1e-12)


def quat_of(R) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R).ravel())
    return quat


def random_rotation(rng, scale) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(-scale, scale)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_com_in_foot_frame_with_imu_orientation_matches_mujoco_world(free_model):
    """Torso placed in the MuJoCo world with orientation R (the 'IMU'): foot -> CoM in world
    coordinates, expressed in the foot's heading frame (z up, x along the foot's horizontal x)."""
    data = mujoco.MjData(free_model)
    rng = np.random.default_rng(9)
    for _ in range(200):
        q = random_posture(rng)
        R_torso = random_rotation(rng, 0.6)
        set_posture(free_model, data, q, root_quat=quat_of(R_torso),
                    root_pos=rng.uniform(-1, 1, size=3))
        com = whole_body_com(free_model, data)
        for side in SIDES:
            p, R_foot_world = site_pose(free_model, data, CENTRE_SITE[side])
            heading = math.atan2(R_foot_world[1, 0], R_foot_world[0, 0])
            c, s = math.cos(heading), math.sin(heading)
            Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
            expected = Rz.T @ (com - p)
            got = kin.com_in_foot_frame(q, side, torso_rotation=R_torso)
            np.testing.assert_allclose(got, expected, atol=1e-12)


def test_imu_variant_ignores_imu_yaw_and_equals_flat_foot_variant_when_consistent():
    rng = np.random.default_rng(10)
    for _ in range(50):
        q = random_posture(rng)
        for side in SIDES:
            R_foot = kin.leg_fk(side, leg_angles(q, side))[:3, :3]
            flat = kin.com_in_foot_frame(q, side)
            # torso orientation that puts this foot flat with heading 0, then any world yaw
            yaw = rng.uniform(-3, 3)
            Rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0],
                           [0, 0, 1.0]])
            np.testing.assert_allclose(
                kin.com_in_foot_frame(q, side, torso_rotation=Rz @ R_foot.T), flat, atol=1e-12
            )
            tilted = random_rotation(rng, 0.3)
            a = kin.com_in_foot_frame(q, side, torso_rotation=tilted)
            b = kin.com_in_foot_frame(q, side, torso_rotation=Rz @ tilted)
            np.testing.assert_allclose(a, b, atol=1e-12)


def test_mimic_default_and_bad_joint_vectors():
    q = kin.joint_vector({"LHipYawPitch": -0.3, "LKneePitch": 0.5})
    index = {n: i for i, n in enumerate(nao.JOINT_NAMES)}
    assert q[index["RHipYawPitch"]] == -0.3 and q[index["LKneePitch"]] == 0.5
    assert np.count_nonzero(q) == 3
    with pytest.raises(ValueError, match="unknown joint 'LKnee'"):
        kin.com_position({"LKnee": 0.1})
    with pytest.raises(ValueError, match="26 angles"):
        kin.com_position(np.zeros(25))
    with pytest.raises(ValueError, match="finite"):
        kin.com_position(np.full(26, np.nan))
    with pytest.raises(ValueError, match="torso_rotation"):
        kin.com_in_foot_frame({}, "left", torso_rotation=2 * np.eye(3))
    with pytest.raises(ValueError, match="mass_variant"):
        kin.BodyModel(mass_variant="H21_V33")


def test_mass_variant_and_extra_mass_shift_the_com_as_mujoco_does():
    """A model with Kofinas' battery added: compare with MuJoCo given the same extra body."""
    battery = ("torso", 0.345, (-0.030, 0.0, 0.039))
    xml = reference_mjcf(free=False).replace(
        '<body name="torso">',
        '<body name="torso"><body name="battery" pos="-0.03 0 0.039">'
        '<inertial pos="0 0 0" mass="0.345" diaginertia="1e-6 1e-6 1e-6"/></body>',
    )
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    body_model = kin.BodyModel(extra_masses=(battery,))
    rng = np.random.default_rng(12)
    for _ in range(20):
        q = random_posture(rng)
        set_posture(m, d, q)
        np.testing.assert_allclose(kin.com_position(q, body_model), whole_body_com(m, d),
                                   atol=1e-12)
    v4 = kin.BodyModel(mass_variant="V40_H25")
    assert v4.total_mass == pytest.approx(
        nao.load_parameters()["total_mass"]["V4_H25_sum_of_links"], abs=1e-4
    )


def test_against_zmpwalk_simulation_model():
    """The project's own MuJoCo NAO (zmpwalk.sim.mujoco.mjcf) agrees with the kinematics too."""
    from zmpwalk.sim.mujoco import mjcf

    model = mjcf.load_model()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(13)
    for _ in range(100):
        q = random_posture(rng)
        set_posture(model, data, q, root_quat=(1.0, 0.0, 0.0, 0.0))
        np.testing.assert_allclose(kin.com_position(q), whole_body_com(model, data), atol=1e-12)
        for side in SIDES:
            p, R = site_pose(model, data, mjcf.SOLE_SITES[side])
            T = kin.leg_fk(side, leg_angles(q, side))
            np.testing.assert_allclose(T[:3, 3], p, atol=1e-12)
            np.testing.assert_allclose(T[:3, :3], R, atol=1e-12)
