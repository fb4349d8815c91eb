"""``zmpwalk lola-sim``: the simulated NAO served as a LoLA robot (:mod:`zmpwalk.sim.lola_server`).

Run it, then drive it like a real NAO v6::

    zmpwalk lola-sim --socket /tmp/lola.sock &
    zmpwalk walk --robot lola:/tmp/lola.sock --steps 10

The simulated robot is the default configuration retimed to LoLA's 12 ms
(:func:`zmpwalk.engine.period.retime`), or ``--config FILE.toml``'s.
"""

from __future__ import annotations

import argparse
import dataclasses
import signal
import sys

from zmpwalk.commands._options import add_config_option, base_config


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "lola-sim",
        help="serve the simulated NAO as a LoLA robot on a Unix socket (12 ms frames)",
        description="The MuJoCo NAO behind LoLA's socket protocol: 896-byte msgpack sensor "
        "frames every 12 ms (real time, or --lockstep: one frame per reply), actuator frames "
        "back; the last command is kept when a reply is late or missing.",
    )
    p.add_argument("--socket", default="/tmp/robocup", metavar="PATH",
                   help="Unix socket to listen on (default /tmp/robocup, LoLA's)")  # fmt: skip
    p.add_argument("--lockstep", action="store_true",
                   help="advance one frame per received reply (tests, fast runs)")  # fmt: skip
    add_config_option(p)
    p.add_argument("--seed", type=int, help="seed of the simulated sensor noise")
    p.add_argument("--battery", type=float, default=1.0, help="reported charge 0-1 (default 1)")
    p.add_argument("--press-chest-at", type=float, metavar="T",
                   help="press the chest button at simulated time T [s] (rehearse the stop)")
    p.add_argument("--clients", type=int, metavar="N", help="exit after N clients have left")
    p.add_argument("--duration", type=float, metavar="S", help="exit after S simulated seconds")
    p.add_argument("--stats", metavar="FILE.json", help="write the server's counters at exit")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from zmpwalk.config.lola import PERIOD
    from zmpwalk.engine.period import retime

    cfg = retime(base_config(args.config), PERIOD)
    if args.seed is not None:
        cfg = dataclasses.replace(cfg, sensors=dataclasses.replace(cfg.sensors, seed=args.seed))
    if args.clients is not None and args.clients < 1:
        raise ValueError(f"--clients must be >= 1, got {args.clients}")
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"--duration must be > 0 s, got {args.duration}")
    from zmpwalk.sim.lola_server import LolaSimServer

    if args.press_chest_at is not None and not args.press_chest_at >= 0:
        raise ValueError(f"--press-chest-at must be >= 0 s, got {args.press_chest_at}")
    from zmpwalk.engine.stance import standing_posture
    from zmpwalk.nao.posture import crouch_posture

    posture = standing_posture(cfg, crouch_posture(cfg.model.com_height))  # the walk's start
    server = LolaSimServer(cfg, args.socket, lockstep=args.lockstep, battery=args.battery,
                           chest_press_at=args.press_chest_at, posture=posture)  # fmt: skip
    signal.signal(signal.SIGTERM, lambda *_: server.stop())
    mode = "lockstep" if args.lockstep else "real time, 12 ms"
    print(f"lola-sim: simulated NAO v6 on {args.socket} ({mode}); Ctrl-C to stop",
          file=sys.stderr, flush=True)  # fmt: skip
    s = server.serve(clients=args.clients, duration=args.duration, stats_path=args.stats)
    print(f"lola-sim: {s['frames_sent']} frames sent ({s['frame_bytes']} bytes), "
          f"{s['replies']} replies, {s['late_frames']} frames without a reply in time, "
          f"{s['clients']} clients; simulated robot {'FELL' if s['sim_fell'] else 'did not fall'}",
          file=sys.stderr)  # fmt: skip
    return 0
