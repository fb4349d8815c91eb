"""The fast whole-body CoM (backward first-moment recursion with per-branch caching) and the
cheap rotation products against independent computations."""

import math

import numpy as np
import pytest

from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics as kin
from zmpwalk.nao import rotations


def _com_from_link_poses(model: kin.BodyModel, q) -> np.ndarray:
    """sum_i m_i (p_i + R_i c_i) / M from the link frames (forward kinematics, numpy)."""
    rot, pos = model.link_poses(q)
    points = pos + np.einsum("nij,nj->ni", rot, model.com_local)
    return model.mass @ points / model.total_mass


def _random_posture(rng) -> np.ndarray:
    q = np.array([rng.uniform(*nao.JOINT_LIMITS[n]) for n in nao.JOINT_NAMES])
    q[nao.JOINT_NAMES.index("RHipYawPitch")] = q[nao.JOINT_NAMES.index("LHipYawPitch")]
    return q


@pytest.mark.parametrize("variant, extra", [
    (None, ()),
    ("V40_H25", (("torso", 0.345, (-0.030, 0.0, 0.039)), ("l_ankle", 0.1, (0.02, 0.01, -0.03)))),
])
def test_com_equals_the_link_pose_com_through_cache_hits_and_misses(variant, extra):
    model = kin.BodyModel(mass_variant=variant, extra_masses=extra)
    rng = np.random.default_rng(3)
    base = _random_posture(rng)
    legs = np.r_[nao.JOINT_NAMES.index("LHipYawPitch"):len(nao.JOINT_NAMES)]
    postures = []
    for k in range(60):
        q = base.copy()
        q[legs] = _random_posture(rng)[legs]  # legs move, arms and head stay (cache hits)
        if k % 10 == 5:
            q = _random_posture(rng)  # everything moves (misses)
        if k % 10 == 7:
            q = postures[0].copy()  # back to an earlier arm posture after a change
        postures.append(q)
    for q in postures:
        np.testing.assert_allclose(model.com(q), _com_from_link_poses(model, q), rtol=0,
                                   atol=1e-15)
    # a change by one ulp in one arm joint is seen (the cache key is the exact values)
    q = postures[-1].copy()
    before = model.com(q)
    i = nao.JOINT_NAMES.index("LShoulderRoll")
    q[i] = np.nextafter(q[i], 10.0) + 1e-3
    after = model.com(q)
    assert not np.array_equal(before, after)
    np.testing.assert_allclose(after, _com_from_link_poses(model, q), rtol=0, atol=1e-15)


def test_com_accepts_mappings_and_lists_and_rejects_bad_postures():
    model = kin.BodyModel()
    q = _random_posture(np.random.default_rng(4))
    mapping = dict(zip(nao.JOINT_NAMES, q.tolist(), strict=True))
    np.testing.assert_allclose(model.com(mapping), model.com(q), rtol=0, atol=1e-16)
    np.testing.assert_allclose(model.com(q.tolist()), model.com(q), rtol=0, atol=1e-16)
    np.testing.assert_allclose(model.com(q.astype(np.float32)),
                               _com_from_link_poses(model, q.astype(np.float32)), atol=1e-15)
    huge = np.full(26, 1e308)  # finite, but its sum overflows: still accepted
    assert np.all(np.isfinite(model.com(huge)))
    for bad in (np.full(26, np.nan), np.r_[np.zeros(25), np.inf], np.zeros(25)):
        with pytest.raises(ValueError, match="q"):
            model.com(bad)


def test_cheap_rotation_products_equal_the_full_products_bit_for_bit():
    rng = np.random.default_rng(5)
    for _ in range(200):
        m = tuple(rng.normal(size=9).tolist())
        a = float(rng.uniform(-math.pi, math.pi))
        assert rotations.mul_rx(m, a) == rotations.mul(m, rotations.rx(a))
        assert rotations.mul_ry(m, a) == rotations.mul(m, rotations.ry(a))


def test_leg_inputs_are_still_validated():
    q = np.zeros(6)
    with pytest.raises(ValueError, match="q must be 6 finite"):
        kin.leg_fk("left", np.r_[q[:5], np.nan])
    T = kin.leg_fk("left", q)
    bad = T.copy()
    bad[0, 0] = np.inf
    with pytest.raises(ValueError, match="finite"):
        kin.leg_ik("left", bad)
    skew = T.copy()
    skew[:3, :3] *= 1.01
    with pytest.raises(ValueError, match="rotation matrix"):
        kin.solve_legs(skew, kin.leg_fk("right", q))


def test_com_and_link_frame_agrees_with_link_poses_and_com():
    model = kin.BodyModel()
    q = np.random.default_rng(7).uniform(-0.3, 0.3, len(nao.JOINT_NAMES))
    rot, pos = model.link_poses(q)
    for link in ("l_ankle", "r_ankle", "torso"):
        com, R, p = model.com_and_link_frame(q, link)
        i = model.link_names.index(link)
        np.testing.assert_allclose(com, model.com(q), rtol=0, atol=1e-15)
        np.testing.assert_array_equal(np.reshape(R, (3, 3)), rot[i])
        np.testing.assert_array_equal(p, pos[i])
    with pytest.raises(ValueError, match="unknown link 'foot'"):
        model.com_and_link_frame(q, "foot")
