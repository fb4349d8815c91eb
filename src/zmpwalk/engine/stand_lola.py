"""``zmpwalk stand --robot lola[:PATH]``: stand a NAO v6 (or ``lola-sim``) in the walking stance.

The robot is blended from its measured posture to the walking stance with the stiffness ramped
up (:meth:`~zmpwalk.lola.robot.LolaRobot.stand_up`), holds it for ``--duration`` seconds of
LoLA frames, then sits down and goes limp. Same files as the simulated stand (``sensors.csv``,
``metrics.json``, ``cop.png``); the truth columns (true ZMP, CoM, torso height) are empty: a real
robot has no ground truth, and the FSR ZMP is given in the level frame only.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from zmpwalk.config import Config, config_to_mapping
from zmpwalk.engine.stand import CSV_COLUMNS, _plot, _stats

__all__ = ["run_lola_stand"]


def _row(frame, tilt: float) -> list[float]:
    nan = math.nan
    return [
        frame.t, *frame.fsr_left, *frame.fsr_right, frame.load_left, frame.load_right,
        *frame.cop_left, *frame.cop_right, *frame.zmp, nan, nan, nan, nan, nan, nan, nan, nan,
        tilt,
    ]  # fmt: skip


def run_lola_stand(cfg: Config, robot_spec: str, out_dir: str | Path, duration: float) -> dict:
    """The stand on a LoLA robot (``robot_spec``: ``lola[:PATH]``) for ``duration`` seconds of
    its frames; writes ``out_dir`` like the simulated stand and returns the metrics."""
    from zmpwalk.engine.backends import configured, parse_robot
    from zmpwalk.engine.walk import standing_posture

    backend = parse_robot(robot_spec)
    cfg = configured(cfg, backend)
    posture = standing_posture(cfg, backend.base_posture(cfg))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    robot = backend.open(cfg, posture)
    n_ticks = int(round(duration / robot.control_dt))
    rows: list[list[float]] = []
    error: BaseException | None = None
    t_start = time.perf_counter()
    try:
        with (out / "sensors.csv").open("w", buffering=1) as csv:
            csv.write(",".join(CSV_COLUMNS) + "\n")
            for _ in range(n_ticks):
                row = _row(robot.read(), robot.torso_tilt())
                rows.append(row)
                csv.write(",".join(f"{v:.6g}" for v in row) + "\n")
                robot.command(posture)
                robot.step()
                if robot.fallen or robot.stop_reason:
                    break
    except BaseException as exc:  # noqa: B036 - recorded in metrics.json, then re-raised
        error = exc
    wall = time.perf_counter() - t_start
    try:
        robot.close()
    except Exception:  # noqa: BLE001 - the connection may be gone already
        pass
    data = np.array(rows).reshape(-1, len(CSV_COLUMNS))
    col = {name: i for i, name in enumerate(CSV_COLUMNS)}
    level = data[:, [col["zmp_level_x"], col["zmp_level_y"]]]
    metrics = {
        "robot": backend.name,
        "fell": bool(robot.fallen),
        "fall_time_s": robot.fall_time,
        "duration_s": len(rows) * robot.control_dt,
        "requested_duration_s": float(duration),
        "realtime_factor": len(rows) * robot.control_dt / wall if wall > 0 else None,
        "wall_time_s": wall,
        "sensors": "real robot",
        "stop_reason": robot.stop_reason,
        "cop_fsr_level": _stats(level),
        "lola": robot.report(),
        "config": config_to_mapping(cfg),
    }
    if error is not None:
        metrics["error"] = f"{type(error).__name__}: {error}"
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, allow_nan=False) + "\n")
    if len(rows):
        _plot(out / "cop.png", data[:, 0], level, np.full_like(level, np.nan), robot.fall_time, ())
    print(f"{'FELL' if robot.fallen else 'stood'} for {metrics['duration_s']:.2f} s on "
          f"{robot_spec}; wrote {out}/", file=sys.stderr)  # fmt: skip
    if error is not None:
        raise error
    return metrics
