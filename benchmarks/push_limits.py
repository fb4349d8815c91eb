"""Physical push limits of the cells of ``benchmarks/pushes.py``: what an ankle alone could take.

For each controller, sideways direction and phase of the pushed step, the unpushed walk
(default configuration, realistic sensors, seed 0, 10 steps, as ``pushes.py``) gives the true
CoM and its velocity at the push's start and the outer sole edge of the support (the edge in
the push's direction: the support foot's in single support, the foot pushed towards in double
support). Two bounds of the 0.1 s push that the CoP at that edge can still stop, with no step:

- ``lip_Ns``: the linear inverted pendulum (constant height, no angular momentum), CoP at the
  edge from the push's start: the capture point ``xi = c + c_dot / omega`` after the push,
  ``xi_T = e + (xi_0 - e) exp(omega T) + J (exp(omega T) - 1) / (m omega^2 T)`` for an
  impulse ``J`` spread over ``T``, must not pass the edge ``e``;
- ``rigid_Ns``: the robot as one rigid body pivoting on the edge (mass, CoM height, its roll
  inertia about the CoM from the MuJoCo model), pushed at the torso's centre of mass (where
  ``pushes.py`` pushes: 8.5 cm above the robot's CoM here): it falls if the CoM passes over the
  edge (integrated, 0.1 ms steps).

Neither counts the CoP's lag behind the command (~40-50 ms: about 0.75 x),
the servos' compliance or what a step could add; a pushed walk that survives more than a bound
used something else (the step, the other foot). Pushes away from the support foot can be
caught by the swing foot's step; their bound is printed for completeness. Writes
``benchmarks/push_limits.json`` and a Markdown table (under a minute)::

    .venv/bin/python benchmarks/push_limits.py [--controllers preview lmpc-constrained]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import pushes  # noqa: E402  (the cells and their times)

from zmpwalk.config import Config, config_from_mapping, config_to_mapping  # noqa: E402
from zmpwalk.engine.run import run_walk  # noqa: E402
from zmpwalk.nao import description  # noqa: E402

SIDEWAYS = {"left": 1.0, "right": -1.0}


def model_inertia() -> tuple[float, float, float]:
    """(mass [kg], roll inertia about the CoM [kg m^2], torso CoM height above the robot's CoM
    [m]) of the simulated NAO at its model's rest posture."""
    import mujoco

    from zmpwalk.sim.mujoco.mjcf import load_model

    m = load_model()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")  # the floating base
    com = d.subtree_com[torso]  # the whole robot's CoM
    inertia = 0.0
    for i in range(1, m.nbody):
        rot = d.ximat[i].reshape(3, 3)
        r = d.xipos[i] - com
        inertia += (rot @ np.diag(m.body_inertia[i]) @ rot.T)[0, 0]
        inertia += m.body_mass[i] * (r[1] ** 2 + r[2] ** 2)
    mass = m.body_subtreemass[torso]
    return float(mass), float(inertia), float(d.xipos[torso][2] - com[2])


def lip_limit(d: float, v: float, h: float, mass: float, g: float, dur: float) -> float:
    """Largest impulse [N s] of a push of ``dur`` s on a linear inverted pendulum of height
    ``h`` whose CoM is ``d`` inside the edge moving out at ``v``, CoP at the edge throughout."""
    w = math.sqrt(g / h)
    margin = d - v / w  # capture point inside the edge
    return max(margin * math.exp(w * dur) * mass * w * w * dur / (math.exp(w * dur) - 1), 0.0)


def rigid_falls(j, d, v, h, hp, mass, inertia, g, dur, dt=1e-4) -> bool:
    """A rigid body (CoM ``d`` inside the pivot, height ``h``, moving out at ``v``) pushed by
    ``j`` N s over ``dur`` s at height ``hp``: does its CoM pass over the pivot?"""
    r = math.hypot(d, h)
    phi = -math.atan2(d, h)  # the CoM's angle from the vertical through the pivot
    ip = inertia + mass * r * r
    rate = mass * h * v / ip
    t = 0.0
    while t < 2.0:
        torque = mass * g * r * math.sin(phi) + (j / dur * hp if t < dur else 0.0)
        rate += torque / ip * dt
        phi += rate * dt
        t += dt
        if phi >= 0.0:
            return True
        if t > dur and rate < 0.0:
            return False
    return False


def rigid_limit(d, v, h, hp, mass, inertia, g, dur) -> float:
    lo, hi = 0.0, 10.0
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if rigid_falls(mid, d, v, h, hp, mass, inertia, g, dur) else (mid, hi)
    return lo


def unpushed_log(cfg: Config) -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        run_walk(cfg, Path(tmp), progress=False, plots=False)
        with open(Path(tmp) / "log.csv", newline="") as f:
            return list(csv.DictReader(f))


def cell_limits(cfg: Config, rows: list[dict], mass, inertia, above) -> list[dict]:
    t = np.array([float(r["t_truth"]) for r in rows])
    col = {k: np.array([float(r[k]) for r in rows]) for k in
           ("com_true_y", "com_true_z", "foot_left_y", "foot_right_y")}  # fmt: skip
    vy = np.gradient(col["com_true_y"], t)
    g, dur = cfg.model.gravity, pushes.DURATION
    sole = description.SOLE_RECTANGLE
    out = []
    for phase, t0 in pushes.phase_times(cfg).items():
        i = int(np.argmin(np.abs(t - t0)))
        h = float(col["com_true_z"][i])
        for direction, s in SIDEWAYS.items():
            # the outer edge of the foot on the push's side (its sole rectangle's y bound)
            edge = (col["foot_left_y"][i] + sole["left"][3] if s > 0
                    else col["foot_right_y"][i] + sole["right"][2])  # fmt: skip
            d = s * (edge - col["com_true_y"][i])
            v = s * vy[i]
            out.append({
                "controller": cfg.engine.controller, "direction": direction, "phase": phase,
                "push_start_s": t0, "com_inside_edge_m": d, "com_velocity_out_m_s": v,
                "lip_Ns": lip_limit(d, v, h, mass, g, dur),
                "rigid_Ns": rigid_limit(d, v, h, h + above, mass, inertia, g, dur),
            })  # fmt: skip
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", nargs="+", default=["lmpc-constrained", "preview"])
    ap.add_argument("--out", default="benchmarks/push_limits.json")
    args = ap.parse_args(argv)
    mass, inertia, above = model_inertia()
    results = []
    for controller in args.controllers:
        data = config_to_mapping(Config())
        data["engine"].update(controller=controller, speed=0.14, steps=10)
        cfg = config_from_mapping(data)
        results += cell_limits(cfg, unpushed_log(cfg), mass, inertia, above)
    Path(args.out).write_text(json.dumps(
        {"mass_kg": mass, "roll_inertia_kg_m2": inertia, "torso_com_above_com_m": above,
         "cells": results}, indent=1) + "\n")  # fmt: skip
    print(f"mass {mass:.3f} kg, roll inertia {inertia:.4f} kg m^2, push {above * 100:.1f} cm "
          "above the CoM")  # fmt: skip
    print(
        "| controller | direction | phase | CoM inside the edge [mm] | CoM velocity out "
        "[m/s] | LIP bound [N s] | rigid-body bound [N s] |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in results:
        print(f"| {r['controller']} | {r['direction']} | {r['phase']} | "
              f"{r['com_inside_edge_m'] * 1e3:.0f} | {r['com_velocity_out_m_s']:+.2f} | "
              f"{r['lip_Ns']:.2f} | {r['rigid_Ns']:.2f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
