"""``zmpwalk walk``: the main job, a straight (or commanded) walk of the simulated NAO.

Defaults (the configuration's): 30 steps at 0.21 m/s with the constrained Laguerre LMPC and
realistic sensors (delayed, biased, noisy FSRs). Options override a ``--config FILE.toml``, which
overrides the defaults. The run itself is :func:`zmpwalk.engine.run.run_walk`; this module only
parses the options and prints the summary. Writes to ``--out DIR`` (default
``runs/walk-YYYYmmdd-HHMMSS``): ``metrics.json``, ``log.csv``, ``zmp_x.png``, ``zmp_y.png``,
``bias.png`` and, with ``--video``, ``walk.mp4``.

Exit status (:data:`zmpwalk.commands._options.EXIT_HELP`): 0 after a run (also after a fall,
unless ``--fail-on-fall``: then 1), 2 for bad options or configuration (nothing is simulated
then), 3 when the simulation became unstable, 4 for the environment (output not writable,
``--out`` holding another run without ``--overwrite``, no renderer for ``--video``: the walk
still runs and writes everything else), 130/143 when interrupted by SIGINT/SIGTERM.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from zmpwalk.commands._options import (
    EXIT_HELP,
    add_config_option,
    add_output_options,
    add_push_option,
    add_robot_option,
    base_config,
    parse_pushes,
)
from zmpwalk.config import Config, ConfigError, config_from_mapping, config_to_mapping

TERRAIN = {"flat": "flat", "rough": "uneven"}  # --terrain -> robot.ground

# option name -> config keys it sets (for error messages naming the option)
_OPTION_KEYS = {
    "--controller": (("engine", "controller"),),
    "--speed": (("engine", "speed"),),
    "--lateral": (("engine", "lateral"),),
    "--turn": (("engine", "turn"),),
    "--steps": (("engine", "steps"),),
    "--sensors": (("sensors", "profile"),),
    "--terrain": (("robot", "ground"),),
    "--seed": (("sensors", "seed"), ("robot", "ground_seed")),
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "walk",
        help="walk the simulated NAO (default: 30 steps, constrained LMPC, realistic sensors)",
        description="Walk the simulated NAO with the paper's control and estimation scheme and "
        "write metrics.json, log.csv and the Figs. 11-13 style plots to --out DIR. Options "
        "override --config FILE.toml, which overrides the defaults (zmpwalk config).",
        epilog=EXIT_HELP,
    )
    p.add_argument(
        "--controller",
        choices=("preview", "lmpc", "lmpc-constrained"),
        help="CoM controller (default: config's, lmpc-constrained)",
    )
    p.add_argument("--speed", type=float, metavar="VX", help="forward speed command [m/s]")
    p.add_argument("--lateral", type=float, metavar="VY", help="lateral speed command [m/s]")
    p.add_argument("--turn", type=float, metavar="WZ", help="turn rate command [rad/s]")
    p.add_argument("--steps", type=int, metavar="N", help="number of steps (default 30)")
    p.add_argument(
        "--sensors",
        choices=("ideal", "realistic"),
        help="sensor profile (default: config's, realistic; ideal: no noise, bias or FSR delay, "
        "and the estimator is designed for no delay)",
    )
    add_push_option(p)
    p.add_argument(
        "--terrain",
        choices=tuple(TERRAIN),
        help="flat ground or rough (random steps, robot.ground = uneven)",
    )
    add_config_option(p)
    add_output_options(p, "walk", "metrics.json, log.csv, plots, walk.mp4")
    p.add_argument("--video", action="store_true", help="also write DIR/walk.mp4")
    p.add_argument("--no-plots", action="store_true", help="no plots (faster; e.g. campaigns)")
    p.add_argument("--seed", type=int, help="seed of the sensor noise and of the rough ground")
    p.add_argument(
        "--fail-on-fall", action="store_true", help="exit with status 1 if the robot falls"
    )
    add_robot_option(p)
    p.add_argument(
        "--commands",
        metavar="FILE",
        help="command schedule, CSV with the header t,vx,vy,wz (times [s] from the start, "
        "sorted); a last row 0,0,0 stops the walk standing",
    )
    p.add_argument(
        "--target",
        metavar="X,Y,THETA",
        help="walk to this torso pose of the start frame [m, m, rad] and stop there",
    )
    p.add_argument(
        "--viewer",
        action="store_true",
        help="live MuJoCo viewer (when a display exists); arrow keys and ',' '.' change the "
        "command, Space zeroes it, Backspace or S stops",
    )
    p.add_argument(
        "--view", nargs="?", const=8080, type=int, default=None, metavar="PORT",
        help="serve the live browser view while it runs on http://127.0.0.1:PORT (default 8080; "
        "0: any free port; docs/viewer.md): frames to the browser are dropped, never ticks",
    )
    p.set_defaults(func=run)


def build_config(args: argparse.Namespace) -> Config:
    """Defaults <- ``--config`` file <- options; ``ValueError`` naming the bad key or option."""
    base = base_config(args.config)
    data = config_to_mapping(base)
    values = {
        "--controller": args.controller,
        "--speed": args.speed,
        "--lateral": args.lateral,
        "--turn": args.turn,
        "--steps": args.steps,
        "--sensors": args.sensors,
        "--terrain": None if args.terrain is None else TERRAIN[args.terrain],
        "--seed": args.seed,
    }
    for option, value in values.items():
        if value is None:
            continue
        for section, key in _OPTION_KEYS[option]:
            data[section][key] = value
    try:
        return config_from_mapping(data)
    except ConfigError as exc:
        text = str(exc)
        for option, keys in _OPTION_KEYS.items():
            if values[option] is not None and any(text.startswith(f"{s}.{k}") for s, k in keys):
                raise ConfigError(f"{option} {values[option]}: {text}") from None
        raise


def _num(value, fmt: str, scale: float = 1.0, unit: str = "") -> str:
    return "n/a" if value is None else f"{value * scale:{fmt}}{unit}"


def _continuous(m: dict) -> list[str]:
    """The summary line of the time-integrated ZMP error, when the backend resolves it."""
    cont = m.get("zmp_rmse_continuous_m") or {}
    if cont.get("x") is None:
        return []
    within = m["zmp_within_period_rms_m"]
    return [
        f"                integrated over time x {_num(cont['x'], '.1f', 1e3)} mm, y "
        f"{_num(cont['y'], '.1f', 1e3)} mm (ripple within a control period: x "
        f"{_num(within['x'], '.1f', 1e3)}, y {_num(within['y'], '.1f', 1e3)} mm RMS)"
    ]


def _injected(pair: dict | None) -> str:
    if not pair or pair.get("x") is None or pair.get("y") is None:
        return ""
    return f" (sensor model injected {pair['x'] * 1e3:+.2f}, {pair['y'] * 1e3:+.2f} mm)"


def format_summary(m: dict) -> str:
    """The one-screen summary of a walk's metrics."""
    cmd = m["commanded"]
    head = (
        f"walk: {m['controller']}, {m['sensors']} sensors, {m['terrain']} ground, "
        f"{m['steps_planned']} steps, command vx {cmd['vx']:.3g} m/s vy {cmd['vy']:.3g} m/s "
        f"wz {cmd['wz']:.3g} rad/s"
    )
    if m.get("outcome") == "interrupted":
        result = (
            f"INTERRUPTED ({m.get('interrupted_by')}) after {m['steps_completed']}/"
            f"{m['steps_planned']} steps"
        )
    elif m["fell"]:
        result = (
            f"FELL at t = {m['fall_time_s']:.2f} s after {m['steps_completed']}/"
            f"{m['steps_planned']} steps"
        )
    else:
        result = f"walked {m['steps_completed']}/{m['steps_planned']} steps, did not fall"
    rmse, err = m["zmp_rmse_m"], m["zmp_max_error_m"]
    jerk, bias = m["max_abs_jerk"], m["bias_estimate_m"]
    ctrl, tick = m["controller_step_us"], m["engine_tick_us"]
    out = m["out_dir"]
    lines = [
        head,
        f"  result        {result}",
        f"  distance      {_num(m['distance_m'], '.3f', unit=' m')} "
        f"(forward {_num(m['forward_distance_m'], '.3f', unit=' m')}) "
        f"in {m['duration_s']:.2f} s simulated",
        f"  mean speed    {_num(m['mean_speed_mps'], '.3f', unit=' m/s')} while stepping",
        f"  ZMP tracking  RMSE x {_num(rmse['x'], '.1f', 1e3)} mm, y {_num(rmse['y'], '.1f', 1e3)}"
        f" mm; max error {_num(err, '.1f', 1e3, ' mm')}; outside support "
        f"{_num(m['zmp_outside_support_fraction'], '.1f', 100, ' %')} of contact ticks",
        *_continuous(m),
        f"  max |jerk|    x {_num(jerk['x'], '.3g')}, y {_num(jerk['y'], '.3g')} m/s^3",
        f"  bias estimate x {_num(bias['x'], '+.2f', 1e3)} mm, y {_num(bias['y'], '+.2f', 1e3)} mm"
        + _injected(m.get("bias_injected_m")),
        f"  controller    median {_num(ctrl['median'], '.0f')} us, p99 {_num(ctrl['p99'], '.0f')}"
        f" us per step (whole engine tick: median {_num(tick['median'], '.0f')} us)",
        f"  real time     x{_num(m['realtime_factor'], '.1f')} "
        f"({m['duration_s']:.2f} s simulated in {m['wall_time_s']:.2f} s)",
    ]
    if m.get("robot") == "lola":
        lola = m["lola"]
        lines.append(f"  LoLA          {lola['frames']} frames, {lola['missed_frames']} missed "
                     f"(resent), {lola['stale_frames']} stale, {lola['frame_gaps']} gaps > "
                     "13.2 ms; "
                     f"stopped by: {m['stop_reason']}")
        est = m["zmp_rmse_estimated_m"]
        lines.append(f"  estimated ZMP RMSE x {_num(est['x'], '.1f', 1e3)} mm, y "
                     f"{_num(est['y'], '.1f', 1e3)} mm from the reference (no ground truth)")
    if m.get("final_pose_true") is not None:
        tp, cp, op = m["final_pose_true"], m["final_pose_commanded"], m["final_pose_odometry"]
        lines.append(
            f"  final pose    true ({tp[0]:.3f}, {tp[1]:.3f}, {tp[2]:.3f}), commanded ({cp[0]:.3f},"
            f" {cp[1]:.3f}, {cp[2]:.3f}), odometry ({op[0]:.3f}, {op[1]:.3f}, {op[2]:.3f}) "
            f"[m, m, rad]; error {m['pose_error_m'] * 1e3:.1f} mm, yaw {m['yaw_error_rad']:+.3f}"
            f" rad; odometry error {m['odometry_error_m'] * 1e3:.1f} mm"
        )
    if m.get("clipped_commands"):
        lines.append(f"  clipped       {'; '.join(m['clipped_commands'])}")
    lines.append(f"  files         {out}/: {' '.join(m['files'].values())}")
    return "\n".join(lines)


def steering(args: argparse.Namespace):
    """The command source and target of ``--commands`` / ``--target`` (``ValueError`` if bad)."""
    from zmpwalk.engine.commands import ScheduleSource
    from zmpwalk.gait.target import parse_target

    given = [o for o, v in (("--commands", args.commands), ("--target", args.target)) if v]
    if len(given) > 1:
        raise ValueError("--commands and --target cannot be combined (choose one)")
    source = ScheduleSource(args.commands) if args.commands else None
    target = parse_target(args.target) if args.target else None
    if (source is not None or target is not None) and args.viewer:
        print("zmpwalk walk: --viewer shows the walk; its keys are ignored with --commands or "
              "--target", file=sys.stderr)
    return source, target


def open_live_view(port: int | None, cfg, pushes, what: str):
    """The live browser view of ``--view PORT`` (None without it): one line on stderr with
    its address; a port in use is an ``OSError`` (exit 4)."""
    if port is None:
        return None
    if not 0 <= port <= 65535:
        raise ValueError(f"--view {port}: the port must be 0-65535 (0: any free port)")
    from zmpwalk.view.live import LivePublisher

    view = LivePublisher(port=port, cfg=cfg, pushes=pushes, title=f"live {what}")
    print(f"zmpwalk {what}: live view at {view.url}", file=sys.stderr)
    return view


def run(args: argparse.Namespace) -> int:
    cfg = build_config(args)
    pushes = parse_pushes(args.push)
    from zmpwalk.backends import parse_robot
    from zmpwalk.engine.period import configured
    source, target = steering(args)
    from zmpwalk.engine.checks import check_design
    from zmpwalk.engine.run import new_run_dir, run_walk

    backend = parse_robot(args.robot)
    if args.video and backend.name != "sim":
        raise ValueError("--video needs the simulator (--robot sim)")
    check_design(configured(cfg, backend))  # no design possible: exit 2 naming the key

    out = Path(args.out) if args.out is not None else new_run_dir("walk")
    if not str(args.out if args.out is not None else out).strip():
        raise ValueError("--out must name a folder, got ''")
    view = open_live_view(args.view, cfg, pushes, "walk")
    try:
        metrics = run_walk(
            cfg, out, pushes=pushes, video=args.video, progress=not args.no_progress,
            stream=sys.stderr, overwrite=args.overwrite, plots=not args.no_plots,
            commands=source, target=target, viewer=args.viewer, backend=backend, view=view,
        )  # fmt: skip
    finally:
        if view is not None:
            view.close()
    print(format_summary(metrics))
    if metrics["fell"] and args.fail_on_fall:
        print("zmpwalk walk: the robot fell (--fail-on-fall)", file=sys.stderr)
        return 1
    if metrics.get("video_error"):
        print(f"zmpwalk walk: error: no video: {metrics['video_error']}", file=sys.stderr)
        return 4
    return 0
