"""The walk through LoLA: ``zmpwalk lola-sim`` in real time vs lockstep, and the per-tick cost of
the LoLA layer (decode the 896-byte frame, build the SensorFrame, encode the reply).

For each mode and seed: start ``zmpwalk lola-sim --seed S [--lockstep] --clients 1``, run
``zmpwalk walk --robot lola:SOCKET --speed V --steps N``, and collect the walk's metrics (no
ground truth on that side: fall detected by the backend, steps, estimated-ZMP tracking, missed
frames) and the server's statistics (its ground truth: did the simulated robot fall; frames
without a reply in time). Writes ``benchmarks/lola_modes.json`` and Markdown tables on stdout
(docs/guide/real-nao.md). About 2 minutes (the real-time runs take their simulated time)::

    .venv/bin/python benchmarks/lola_modes.py [--seeds 0 1 2] [--steps 30] [--speed 0.21]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _walk(mode: str, seed: int, steps: int, speed: float, root: Path) -> dict:
    sock, stats = root / f"{mode}-{seed}.sock", root / f"{mode}-{seed}.json"
    server_cmd = [sys.executable, "-m", "zmpwalk", "lola-sim", "--socket", str(sock),
                  "--seed", str(seed), "--clients", "1", "--stats", str(stats)]  # fmt: skip
    if mode == "lockstep":
        server_cmd.append("--lockstep")
    server = subprocess.Popen(server_cmd, stderr=subprocess.DEVNULL)
    out = root / f"walk-{mode}-{seed}"
    try:
        t0 = time.perf_counter()
        walk = subprocess.run(
            [sys.executable, "-m", "zmpwalk", "walk", "--robot", f"lola:{sock}", "--seed",
             str(seed), "--speed", str(speed), "--steps", str(steps), "--out", str(out),
             "--no-progress"],
            capture_output=True, text=True, timeout=900,
        )  # fmt: skip
        wall = time.perf_counter() - t0
        server.wait(timeout=60)
    finally:
        if server.poll() is None:
            server.terminate()
            server.wait(timeout=10)
    if walk.returncode != 0:
        raise RuntimeError(f"walk failed ({mode}, seed {seed}): {walk.stderr[-2000:]}")
    m = json.loads((out / "metrics.json").read_text())
    s = json.loads(stats.read_text())
    return {
        "mode": mode, "seed": seed, "wall_s": wall, "fell": m["fell"],
        "steps_completed": m["steps_completed"], "steps_planned": m["steps_planned"],
        "zmp_rmse_estimated_m": m["zmp_rmse_estimated_m"], "engine_tick_us": m["engine_tick_us"],
        "missed_frames": m["lola"]["missed_frames"], "frame_gaps": m["lola"]["frame_gaps"],
        "longest_missed_run": m["lola"]["longest_missed_run"], "stop_reason": m["stop_reason"],
        "stale_frames": m["lola"]["stale_frames"],
        "max_frame_gap_ms": m["lola"]["max_frame_gap_ms"], "frames": m["lola"]["frames"],
        "sim_fell": s["sim_fell"], "server_late_frames": s["late_frames"],
        "server_frame_bytes": s["frame_bytes"], "server_max_overrun_ms": s["max_overrun_ms"],
    }  # fmt: skip


def layer_cost(n: int = 2000) -> dict:
    """Median / p99 [us] of decode + SensorFrame + encode on a realistic frame (lola-sim's)."""
    from zmpwalk.config import Config
    from zmpwalk.config.lola import PERIOD
    from zmpwalk.engine.period import retime
    from zmpwalk.engine.stance import standing_posture
    from zmpwalk.lola.frames import FrameBuilder
    from zmpwalk.lola.protocol import decode_sensors, encode_actuators, encode_sensors
    from zmpwalk.nao.posture import crouch_posture
    from zmpwalk.sim.lola_server import LolaSimServer

    with tempfile.TemporaryDirectory() as tmp:
        cfg = retime(Config(), PERIOD)
        q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))  # as zmpwalk lola-sim
        server = LolaSimServer(cfg, str(Path(tmp) / "s"), posture=q0)
        data = encode_sensors(server.sensor_frame())
        server.robot.close()
    builder = FrameBuilder(PERIOD)
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        raw = decode_sensors(data)
        yaw = builder.integrate(raw)
        builder.build(raw, 0.0, yaw)
        encode_actuators(raw.position, raw.stiffness, {"Chest": [0.0, 1.0, 0.0]})
        times.append((time.perf_counter() - t0) * 1e6)
    return {"median": float(np.median(times)), "p99": float(np.percentile(times, 99))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--speed", type=float, default=0.21)
    ap.add_argument("--modes", nargs="+", default=["lockstep", "realtime"],
                    choices=("lockstep", "realtime"))
    ap.add_argument("--out", default="benchmarks/lola_modes.json")
    args = ap.parse_args(argv)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for mode in args.modes:
            for seed in args.seeds:
                results.append(_walk(mode, seed, args.steps, args.speed, Path(tmp)))
                print(f"{mode} seed {seed}: {results[-1]}", file=sys.stderr)
    cost = layer_cost()
    Path(args.out).write_text(json.dumps({"walks": results, "lola_layer_us": cost}, indent=1))
    print(f"{args.steps} steps at {args.speed} m/s, constrained LMPC, seeds {args.seeds}\n")
    print("| mode | sim. robot fell | backend saw a fall | steps | est. ZMP RMSE x / y [mm] | "
          "stopped by the watchdog | missed frames, resent (longest run) | "
          "frame gaps > 13.2 ms | frames without reply (server) | "
          "engine tick median / p99 [us] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for mode in args.modes:
        rows = [r for r in results if r["mode"] == mode]
        est = [r["zmp_rmse_estimated_m"] for r in rows]
        print(f"| {mode} | {sum(r['sim_fell'] for r in rows)}/{len(rows)} "
              f"| {sum(r['fell'] for r in rows)}/{len(rows)} "
              f"| {statistics.mean(r['steps_completed'] for r in rows):.1f} "
              f"| {1e3 * statistics.mean(e['x'] for e in est):.1f} / "
              f"{1e3 * statistics.mean(e['y'] for e in est):.1f} "
              f"| {sum('watchdog' in (r['stop_reason'] or '') for r in rows)}/{len(rows)} "
              f"| {sum(r['missed_frames'] for r in rows)} "
              f"(longest run {max(r['longest_missed_run'] for r in rows)}) "
              f"| {sum(r['frame_gaps'] for r in rows)} "
              f"| {sum(r['server_late_frames'] for r in rows)} "
              f"| {statistics.mean(r['engine_tick_us']['median'] for r in rows):.0f} / "
              f"{max(r['engine_tick_us']['p99'] for r in rows):.0f} |")  # fmt: skip
    print(f"\nLoLA layer per tick (decode + SensorFrame + encode): median {cost['median']:.0f} us, "
          f"p99 {cost['p99']:.0f} us")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
