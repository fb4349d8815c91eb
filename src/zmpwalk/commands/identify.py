"""``zmpwalk identify``: identify the commanded-to-real CoM dynamics of a standing robot.

Runs the experiments of ``[identify]`` (:mod:`zmpwalk.identify.experiment`: CoM target steps
and a chirp through the whole-body IK, on the :class:`~zmpwalk.nao.interface.Robot` interface
only), fits the ``[plant]`` model and writes to ``--out DIR`` (default
``runs/identify-YYYYmmdd-HHMMSS``): ``plant.toml`` (loadable with ``--config``),
``identify.json``, ``identify.csv`` and ``identify.png`` (:mod:`zmpwalk.identify.report`).

``--robot sim`` (default) is the simulated NAO of ``[robot]``/``[sensors]``, starting in the
crouch; the true CoM is logged beside the measured one. ``--robot lola[:PATH]`` is a NAO v6
through LoLA (or ``zmpwalk lola-sim``): the backend stands it up (stiffness ramp), the
configuration is retimed to its 12 ms, and the FSR delay is written in samples of the
configuration's own ``model.ts`` (what ``--config`` retimes again for the walk).

Exit status: 0 after a fit, 1 if the robot left the safe envelope (the run is aborted and
nothing is written but the reason), 2 for bad options or configuration.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from zmpwalk.commands._options import add_config_option, base_config
from zmpwalk.config import Config, config_to_mapping


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "identify",
        help="identify the robot's commanded-to-real CoM dynamics (writes a [plant] TOML)",
        description="Stand the robot, step and chirp its CoM target by a few millimetres "
        "through the whole-body IK, fit a second-order mode with a fast share plus delay to the "
        "measured CoM "
        "(encoders + IMU) and write DIR/plant.toml (load it with --config), identify.json, "
        "identify.csv and identify.png. Experiment sizes and safety limits: [identify].",
    )
    p.add_argument("--out", metavar="DIR", help="output folder (default runs/identify-<date-time>)")
    add_config_option(p)
    p.add_argument("--robot", default="sim", metavar="ROBOT",
                   help="robot backend: sim (default), lola or lola:PATH")  # fmt: skip
    p.add_argument("--axes", choices=("x", "y", "xy"), help="axes (default: identify.axes, xy)")
    p.set_defaults(func=run)


def _open_robot(cfg: Config, backend):
    """The robot standing in the backend's start posture, its base posture and its truth."""
    base = backend.base_posture(cfg)
    robot = backend.open(cfg, base)
    truth = (lambda: robot.truth().com) if robot.has_truth else None
    return robot, base, truth


def _describe(cfg: Config, robot_name: str, backend_name: str) -> list[str]:
    r = cfg.robot
    what = (
        f"robot: servo_kp {r.servo_kp:g}, servo_kv {r.servo_kv:g}, command_delay_ticks "
        f"{r.command_delay_ticks}, payload_kg {r.payload_kg:g}; sensors {cfg.sensors.profile}"
        if backend_name == "sim"
        else f"robot: a NAO v6 through LoLA, control period {cfg.model.ts * 1e3:g} ms"
    )
    return [
        f"zmpwalk identify --robot {robot_name}, {datetime.now(UTC):%Y-%m-%d %H:%M} UTC",
        what,
        "scalar keys: forward axis (x); _y keys: lateral axis (docs/design/identification.md)",
    ]


def _format(doc: dict) -> str:
    lines = []
    for axis, a in doc["axes"].items():
        t, s = a["time_domain_fit"], a["step_response_reading"]
        lines.append(
            f"  {axis}: mode {t['mode_hz']:.3f} Hz, damping {t['damping']:.3f}, gain "
            f"{t['dc_gain']:.3f}, delay {t['delay_s'] * 1e3:.1f} ms, fast share "
            f"{t.get('fast_share', 0.0):.3f} x {t.get('fast_lag_s', 0.0) * 1e3:.1f} ms, lag "
            f"{t['lag_s'] * 1e3:.1f} ms (time fit {t['fit_percent']:.1f} %)"
        )
        lines.append(
            f"     step reading: mode {s['mode_hz']:.3f} Hz, damping {s['damping']:.3f}, gain "
            f"{s['dc_gain']:.3f}, delay {s['delay_s'] * 1e3:.1f} ms, lag {s['lag_s'] * 1e3:.1f} ms,"
            f" peak at {s['peak_time_s']:.3f} s"
        )
        e = a["time_domain_fit_plain"]
        lines.append(
            f"     the mode alone (not in [plant]): mode {e['mode_hz']:.3f} Hz, damping "
            f"{e['damping']:.3f}, delay {e['delay_s'] * 1e3:.1f} ms, lag {e['lag_s'] * 1e3:.1f} "
            f"ms (fit {e['fit_percent']:.1f} %)"
        )
        e = a["time_domain_fit_with_lead"]
        lines.append(
            f"     with a lead zero (not in [plant]): mode {e['mode_hz']:.3f} Hz, damping "
            f"{e['damping']:.3f}, delay {e['delay_s'] * 1e3:.1f} ms, lead "
            f"{e.get('lead_s', 0.0) * 1e3:.1f} ms, lag {e['lag_s'] * 1e3:.1f} ms "
            f"(fit {e['fit_percent']:.1f} %)"
        )
        d = a.get("fsr_delay")
        if d:
            lines.append(
                f"     FSR delay: {d['ticks']} ticks ({d['seconds'] * 1e3:.0f} ms; residual "
                f"{d['residual_rms_m'] * 1e3:.2f} mm, next lag {d['contrast']:.2f}x)"
            )
        f = a.get("frequency_domain_fit")
        if f:
            lines.append(
                f"     frequency fit: mode {f['mode_hz']:.3f} Hz, damping {f['damping']:.3f}, "
                f"gain {f['dc_gain']:.3f}, delay {f['delay_s'] * 1e3:.1f} ms"
            )
    if doc.get("estimation"):
        lines.append(
            f"  estimation.fsr_delay_samples = {doc['estimation']['fsr_delay_samples']} "
            f"(from the {doc['estimation_axis']} axis; in plant.toml)"
        )
    cmp_ = doc["axes_comparison"]
    if cmp_.get("compared"):
        differ = ", ".join(cmp_["differing_keys"]) or "none"
        lines.append(f"  x and y differ materially: {cmp_['differ_materially']} ({differ})")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    cfg = base_config(args.config)
    if args.axes:
        cfg = dataclasses.replace(cfg, identify=dataclasses.replace(cfg.identify, axes=args.axes))
    from zmpwalk.backends import parse_robot
    from zmpwalk.engine.period import configured
    from zmpwalk.engine.run import new_run_dir
    from zmpwalk.identify.experiment import IdentificationAborted, run_experiments
    from zmpwalk.identify.fit import analyze
    from zmpwalk.identify.report import write_outputs

    backend = parse_robot(args.robot)  # ValueError (exit 2) names the allowed robots
    design_ts = cfg.model.ts  # the FSR delay goes out in samples of the configuration's period
    cfg = configured(cfg, backend)
    out = Path(args.out) if args.out else new_run_dir("identify")
    robot, base, truth = _open_robot(cfg, backend)
    print(f"zmpwalk identify: {args.robot} robot, axes {cfg.identify.axes}", file=sys.stderr)
    t0 = time.perf_counter()
    try:
        recordings = run_experiments(robot, cfg, base, truth=truth, stream=sys.stderr)
    except IdentificationAborted as exc:
        print(f"zmpwalk identify: {exc}", file=sys.stderr)
        return 1
    finally:
        robot.close()
    wall = time.perf_counter() - t0
    h_over_g = cfg.model.com_height / cfg.model.gravity
    results = [analyze(r, cfg.identify.max_delay_s, h_over_g) for r in recordings]
    context = {
        "robot": args.robot,
        "simulated_s": float(robot.time),
        "wall_time_s": wall,
        "config": config_to_mapping(cfg),
    }
    header = _describe(cfg, args.robot, backend.name)
    doc = write_outputs(out, results, context, header, design_ts=design_ts)
    print(f"identified ({robot.time:.0f} s of experiments in {wall:.0f} s):\n{_format(doc)}")
    print(f"  files: {out}/: {' '.join(doc['files'].values())}")
    return 0
