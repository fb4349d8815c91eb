"""``zmpwalk stand``: a NAO stands under its servos in the crouched walking posture.

No balance control: the servos hold the crouch (CoM at ``model.com_height`` above the soles).
Optional pushes on the torso (``--push T,FX,FY,DURATION``, repeatable; DURATION may be ``inf``
for a constant push as in the paper's Fig. 14). The run is :func:`zmpwalk.engine.stand.run_stand`
(its files: ``sensors.csv``, ``metrics.json``, ``cop.png``, ``stand.mp4`` with ``--video``);
this module only parses the options, picks the backend (``--robot``, :mod:`zmpwalk.backends`)
and prints the result.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys

from zmpwalk.commands._options import (
    EXIT_HELP,
    add_config_option,
    add_output_options,
    add_push_option,
    add_robot_option,
    base_config,
    parse_pushes,
)
from zmpwalk.commands.walk import TERRAIN, open_live_view
from zmpwalk.engine.stand import MAX_DURATION_S


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "stand",
        help="stand the simulated NAO in its crouched walking posture (optionally pushed)",
        description="Stand the simulated NAO under its joint servos in the crouched walking "
        "posture (CoM at model.com_height) and log its sensors; no balance control.",
        epilog=EXIT_HELP,
    )
    p.add_argument(
        "--duration", type=float, default=10.0,
        help=f"simulated time [s], from one control period (0.01) to {MAX_DURATION_S:g} "
        "(default 10)",
    )  # fmt: skip
    add_output_options(p, "stand", "metrics.json, sensors.csv, cop.png, stand.mp4")
    add_push_option(p)
    p.add_argument(
        "--sensors", choices=("ideal", "realistic"), help="sensor profile (default: config's)"
    )
    p.add_argument(
        "--terrain", choices=tuple(TERRAIN),
        help="flat ground or rough (random steps, robot.ground = uneven); default: config's",
    )  # fmt: skip
    p.add_argument(
        "--ground", choices=("flat", "uneven"), help="deprecated: use --terrain (uneven = rough)"
    )
    add_config_option(p)
    p.add_argument("--video", action="store_true", help="also write DIR/stand.mp4")
    p.add_argument("--viewer", action="store_true", help="show mujoco.viewer if a display exists")
    p.add_argument(
        "--view", nargs="?", const=8080, type=int, default=None, metavar="PORT",
        help="serve the live browser view while it stands on http://127.0.0.1:PORT (default "
        "8080; 0: any free port; docs/viewer.md)",
    )
    add_robot_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.duration) and 0 < args.duration <= MAX_DURATION_S):
        raise ValueError(
            f"--duration must be a number of seconds in (0, {MAX_DURATION_S:g}], "
            f"got {args.duration!r}"
        )
    pushes = parse_pushes(args.push)
    cfg = base_config(args.config)
    if args.sensors:
        sensors = dataclasses.replace(cfg.sensors, profile=args.sensors)
        cfg = dataclasses.replace(cfg, sensors=sensors)
    ground = None if args.terrain is None else TERRAIN[args.terrain]
    if args.ground:
        print("zmpwalk stand: warning: --ground is deprecated, use --terrain "
              f"{'rough' if args.ground == 'uneven' else 'flat'}", file=sys.stderr)  # fmt: skip
        if ground is not None and ground != args.ground:
            raise ValueError(f"--ground {args.ground} contradicts --terrain {args.terrain}")
        ground = args.ground
    if ground:
        cfg = dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, ground=ground))
    from zmpwalk.backends import parse_robot

    backend = parse_robot(args.robot)  # ValueError (exit 2) names the allowed robots
    period = backend.period(cfg)
    if args.duration < period:
        raise ValueError(
            f"--duration must be at least one control period ({backend.name}: {period:g} s), "
            f"got {args.duration!r}"
        )
    if (pushes or args.video or args.viewer) and not backend.can_push:
        raise ValueError("--push, --video and --viewer need the simulator (--robot sim)")
    from zmpwalk.engine.run import new_run_dir
    from zmpwalk.engine.stand import run_stand

    if args.out is not None and not args.out.strip():
        raise ValueError("--out must name a folder, got ''")
    out = args.out if args.out is not None else str(new_run_dir("stand"))
    view = open_live_view(args.view, cfg, pushes, "stand")
    try:
        metrics = run_stand(
            cfg, out, args.duration, pushes, backend=backend, video=args.video,
            viewer=args.viewer, progress=not args.no_progress, stream=sys.stderr,
            overwrite=args.overwrite, view=view,
        )  # fmt: skip
    finally:
        if view is not None:
            view.close()
    result = f"FELL at {metrics['fall_time_s']:.2f} s" if metrics["fell"] else "stood"
    realtime = metrics["realtime_factor"]
    print(
        f"{result} for "
        f"{metrics['duration_s']:.2f} s on {args.robot} (real-time x"
        f"{'n/a' if realtime is None else format(realtime, '.1f')}); wrote {out}/",
        file=sys.stderr,
    )
    if metrics.get("video_error"):
        print(f"zmpwalk stand: error: no video: {metrics['video_error']}", file=sys.stderr)
        return 4
    return 0
