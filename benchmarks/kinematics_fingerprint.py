"""SHA-256 of many outputs of the NAO kinematics, to compare two versions to the last bit.

Usage: ``.venv/bin/python benchmarks/kinematics_fingerprint.py [--out FILE]``

Evaluates ``leg_fk``, ``leg_ik`` (exact and clipped), ``leg_ik_with_hip_yaw_pitch``,
``solve_legs`` (three policies), ``com_position``, ``com_in_foot_frame`` (flat foot, IMU
rotation, ankle offset) and a ``BodyModel`` with a mass variant and an extra mass on seeded
random joint angles, and prints how many values it wrote and the SHA-256 of their ``repr``.
Run it at two commits (``git stash``/``git checkout``): equal digests mean identical numerics.
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics as kin


def _legs(rng, rec) -> None:
    for side in kin.SIDES:
        lims = np.array([nao.JOINT_LIMITS[n] for n in nao.LEG_JOINTS[side]])
        for _ in range(300):
            q = rng.uniform(lims[:, 0] * 0.8, lims[:, 1] * 0.8)
            q[3] = abs(q[3]) + 0.05
            T = kin.leg_fk(side, q)
            rec(T)
            rec(kin.leg_fk(side, q, kin.ANKLE))
            for solve, extra, kwargs in ((kin.leg_ik, (), {}), (kin.leg_ik, (), {"clip": True}),
                                         (kin.leg_ik_with_hip_yaw_pitch, (float(q[0]) * 0.5,), {})):
                try:
                    r = solve(side, T, *extra, **kwargs)
                except ValueError as e:
                    rec(str(e))
                    continue
                rec(r.angles)
                rec([r.position_error, r.rotation_error, float(r.clipped)])


def _com(rng, rec) -> None:
    torso = kin.leg_fk("left", np.full(6, 0.1))[:3, :3]
    qs = []
    for _ in range(200):
        q = np.array([rng.uniform(*nao.JOINT_LIMITS[n]) * 0.5 for n in nao.JOINT_NAMES])
        qs.append(q)
        rec(kin.com_position(q))
        for side in kin.SIDES:
            rec(kin.com_in_foot_frame(q, side))
            rec(kin.com_in_foot_frame(q, side, torso_rotation=torso))
            rec(kin.com_in_foot_frame(q, side, foot_offset=kin.ANKLE))
    m = kin.BodyModel(mass_variant="V6_H25", extra_masses=(("torso", 0.345, (-0.03, 0.0, 0.039)),))
    for q in qs[:50]:
        rec(m.com(q))
        rot, pos = m.link_poses(q)
        rec(rot)
        rec(pos)
        rec(kin.com_in_foot_frame(dict(zip(nao.JOINT_NAMES, q, strict=True)), "left", model=m))
    rec(kin.joint_vector({"LHipYawPitch": 0.2}))


def _both_legs(rng, rec) -> None:
    for _ in range(200):
        ql, qr = rng.uniform(-0.3, 0.3, 6), rng.uniform(-0.3, 0.3, 6)
        ql[3], qr[3] = 0.8, 0.9
        T_left, T_right = kin.leg_fk("left", ql), kin.leg_fk("right", qr)
        for policy in ("mean", "left", "right"):
            s = kin.solve_legs(T_left, T_right, hip_yaw_pitch_from=policy, clip=True)
            rec(s.angles)
            rec([s.hip_yaw_pitch, s.left.position_error, s.left.rotation_error,
                 s.right.position_error, s.right.rotation_error])


def fingerprint() -> list[str]:
    """The ``repr`` of every evaluated output, in a fixed order (seeded)."""
    rng = np.random.default_rng(0)
    out: list[str] = []

    def rec(x) -> None:
        out.append(repr(x) if isinstance(x, str) else repr(np.asarray(x, dtype=float).tolist()))

    _legs(rng, rec)
    _com(rng, rec)
    _both_legs(rng, rec)
    rec([kin.HIP_OFFSET_Y, kin.HIP_OFFSET_Z, kin.THIGH_LENGTH, kin.TIBIA_LENGTH,
         kin.FOOT_HEIGHT, kin.LEG_REACH])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="also write the values, one per line, to this file")
    args = parser.parse_args()
    text = "\n".join(fingerprint())
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    print(f"{text.count(chr(10)) + 1} values, sha256 {hashlib.sha256(text.encode()).hexdigest()}")


if __name__ == "__main__":
    main()
