"""Cost of the FSR load split of the simulated NAO (``FsrLayout.distribute``) and its NNLS fallback.

Usage: ``.venv/bin/python benchmarks/fsr_split.py [--walk-steps 4]``

Prints the time per call of :meth:`FsrLayout.distribute` on its two branches (minimum-norm
split; non-negative least squares when that split has a negative force), of
``SensorModel.apply`` with the realistic profile and biased CoPs near the sole edge, how many
calls of a walk on the simulated NAO take the fallback, a SHA-256 of the forces of 20000
random loads and CoPs, to compare two versions of the code to the last bit, and, where the CoP
is inside the FSRs' hull but the split falls back, which end of the segment of equilibrium
forces the fallback returns (the minimum-energy end, nearest the planar split, or the far end).
"""

from __future__ import annotations

import argparse
import hashlib
import timeit

import numpy as np

from zmpwalk.config.sim import SensorConfig
from zmpwalk.sim.mujoco.sensors import (
    FSR_XY_IN_FOOT,
    FsrLayout,
    RawReadings,
    SensorModel,
    fsr_matrix,
)


def _cases(layout: FsrLayout, n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    fz = rng.uniform(0.05, 80.0, n)
    cop = rng.uniform((-0.12, -0.07), (0.1, 0.07), (n, 2))
    fallback = (np.c_[fz, fz * cop[:, 0], fz * cop[:, 1]] @ layout.pinv.T).min(axis=1) < 0.0
    return [(float(f), float(x), float(y)) for f, (x, y) in zip(fz, cop, strict=True)], fallback


def _per_call_us(fn, calls: int, repeat: int = 7) -> float:
    return min(timeit.repeat(fn, number=1, repeat=repeat)) / calls * 1e6


def _walk_fallbacks(steps: int) -> tuple[int, int, int]:
    """(ticks, distribute calls, fallback calls) of a walk with ideal sensors."""
    from zmpwalk.bench.engine import time_engine_walk

    counts = [0, 0]
    original = FsrLayout.distribute

    def counting(self, fz, cop_x, cop_y):
        counts[0] += 1
        counts[1] += bool(fz > 0.0 and (self.pinv @ [fz, fz * cop_x, fz * cop_y]).min() < 0.0)
        return original(self, fz, cop_x, cop_y)

    FsrLayout.distribute = counting
    try:
        eng = time_engine_walk(steps, 1, max_ticks=None)
    finally:
        FsrLayout.distribute = original
    return len(eng["loop"]), counts[0], counts[1]


def _segment_ends(layout: FsrLayout, cases, fallback) -> tuple[int, int, float]:
    """(near, far, max |near - returned| / load) over the fallback cases with an exact split."""
    a = fsr_matrix(layout.fsr_xy)
    null = np.linalg.svd(a)[2][-1]  # the equilibrium forces: f0 + t null, t in [lo, hi]
    near = far = 0
    worst = 0.0
    for (fz, x, y), fb in zip(cases, fallback, strict=True):
        if not fb:
            continue
        f0 = layout.pinv @ [fz, fz * x, fz * y]
        t = -f0 / null
        lo, hi = t[null > 0].max(initial=-np.inf), t[null < 0].min(initial=np.inf)
        if lo > hi:
            continue  # CoP outside the hull: the least-squares solution is unique
        t_near, t_far = (lo, hi) if abs(lo) < abs(hi) else (hi, lo)
        got = layout.distribute(fz, x, y)
        f_near = f0 + t_near * null
        near += bool(np.abs(got - f_near).max() <= 1e-9 * fz)
        far += bool(np.abs(got - (f0 + t_far * null)).max() <= 1e-9 * fz)
        worst = max(worst, float(np.abs(got - f_near).max()) / fz)
    return near, far, worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--walk-steps", type=int, default=4,
                        help="steps of the walk that counts the fallback calls (0: skip)")
    args = parser.parse_args()
    layout = FsrLayout(FSR_XY_IN_FOOT["left"])
    cases, fallback = _cases(layout, 20000)
    digest = hashlib.sha256(b"".join(layout.distribute(*c).tobytes() for c in cases))
    print(f"forces of {len(cases)} random loads/CoPs ({int(fallback.sum())} on the fallback): "
          f"sha256 {digest.hexdigest()[:16]}")
    near, far, worst = _segment_ends(layout, cases, fallback)
    print(f"CoP inside the hull, fallback taken: {near + far} cases; the fallback returns the "
          f"minimum-energy end in {near}, the far end in {far}; up to {worst:.0%} of the load "
          "on one FSR from the minimum-energy split")
    for label, mask in (("minimum-norm split", ~fallback), ("NNLS fallback", fallback)):
        sel = [c for c, m in zip(cases, mask, strict=True) if m][:300]
        us = _per_call_us(lambda sel=sel: [layout.distribute(*c) for c in sel], len(sel))
        print(f"FsrLayout.distribute, {label}: {us:.1f} us per call")
    cfg = SensorConfig(profile="realistic", zmp_bias_left=(0.02, 0.01),
                       zmp_bias_right=(0.02, -0.01))
    right = FsrLayout(FSR_XY_IN_FOOT["right"])
    raw = RawReadings(0.0, np.zeros(26), layout.distribute(20.0, 0.05, 0.02),
                      right.distribute(25.0, 0.04, -0.02), np.zeros(3), np.zeros(3),
                      np.array([1.0, 0.0, 0.0, 0.0]))
    model = SensorModel(cfg)
    us = _per_call_us(lambda: [model.apply(raw) for _ in range(200)], 200)
    print(f"SensorModel.apply (realistic, biased CoPs near the edge): {us:.1f} us per call")
    if args.walk_steps > 0:
        ticks, calls, fallbacks = _walk_fallbacks(args.walk_steps)
        print(f"walk of {args.walk_steps} steps (ideal sensors): {ticks} ticks, {calls} "
              f"distribute calls, {fallbacks} on the NNLS fallback "
              f"({fallbacks / max(ticks, 1):.2f} per tick)")


if __name__ == "__main__":
    main()
