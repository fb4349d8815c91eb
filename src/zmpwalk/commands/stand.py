"""``zmpwalk stand``: the simulated NAO stands under its servos in the crouched walking posture.

No balance control: the servos hold the crouch (CoM at ``model.com_height`` above the soles).
Optional pushes on the torso (``--push T,FX,FY,DURATION``, repeatable; DURATION may be ``inf``
for a constant push as in the paper's Fig. 14). The run is :func:`zmpwalk.engine.stand.run_stand`
(its files: ``sensors.csv``, ``metrics.json``, ``cop.png``, ``stand.mp4`` with ``--video``);
this module only parses the options and prints the result.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys

from zmpwalk.commands._options import add_config_option, add_push_option, base_config, parse_pushes


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "stand",
        help="stand the simulated NAO in its crouched walking posture (optionally pushed)",
        description="Stand the simulated NAO under its joint servos in the crouched walking "
        "posture (CoM at model.com_height) and log its sensors; no balance control.",
    )
    p.add_argument("--duration", type=float, default=10.0, help="simulated time [s] (default 10)")
    p.add_argument("--out", default="runs/stand", metavar="DIR", help="output folder")
    add_push_option(p)
    p.add_argument(
        "--sensors", choices=("ideal", "realistic"), help="sensor profile (default: config's)"
    )
    p.add_argument("--ground", choices=("flat", "uneven"), help="ground (default: config's)")
    add_config_option(p)
    p.add_argument("--video", action="store_true", help="also write DIR/stand.mp4")
    p.add_argument("--viewer", action="store_true", help="show mujoco.viewer if a display exists")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise ValueError(f"--duration must be a positive number of seconds, got {args.duration!r}")
    pushes = parse_pushes(args.push)
    cfg = base_config(args.config)
    if args.sensors:
        sensors = dataclasses.replace(cfg.sensors, profile=args.sensors)
        cfg = dataclasses.replace(cfg, sensors=sensors)
    if args.ground:
        cfg = dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, ground=args.ground))
    from zmpwalk.engine.stand import run_stand

    metrics = run_stand(
        cfg, args.out, args.duration, pushes, video=args.video, viewer=args.viewer,
        progress=not args.no_progress, stream=sys.stderr,
    )  # fmt: skip
    result = f"FELL at {metrics['fall_time_s']:.2f} s" if metrics["fell"] else "stood"
    print(
        f"{result} for "
        f"{metrics['duration_s']:.2f} s (real-time x{metrics['realtime_factor']:.1f}); "
        f"wrote {args.out}/",
        file=sys.stderr,
    )
    return 0
