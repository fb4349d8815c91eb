"""A run folder as the replay needs it: times, body pose, markers, curves, pushes, metrics.

:func:`load_run` reads ``metrics.json`` and ``log.csv`` of a folder written by ``zmpwalk walk``
(any backend) into a :class:`RunData`. The body's pose at a tick is the torso pose in the world
and the measured joint angles (``q_<joint>`` columns):

- torso x, y, yaw: the ground truth (``torso_x``, ``torso_y``, ``torso_yaw``) where the
  backend has it (the simulator), else the engine's legged odometry (``odom_*``);
- torso height: the truth (``torso_z``) where it exists, else the height that puts the lower
  sole on the ground (from the joint angles and the IMU tilt);
- roll and pitch: the IMU's (``imu_roll``, ``imu_pitch``).

The markers are the reference, true and estimated ZMP, the CoM (the truth where it exists, else
the estimate) and the capture point ``xi = c + c_dot / omega`` (``omega = sqrt(g / z_c)``,
``model.com_height`` and ``model.gravity`` of the run's configuration; ``c_dot`` by central
differences of the CoM).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from zmpwalk.engine.record import JOINT_COLUMNS
from zmpwalk.engine.runlog import read_log

__all__ = ["RunData", "RunFolderError", "load_run", "is_run_dir", "REQUIRED_COLUMNS"]

# what a replay cannot do without (older runs lack the posture columns)
REQUIRED_COLUMNS = ("t", "phase", "zmp_ref_x", "zmp_ref_y", "zmp_est_x", "zmp_est_y",
                    "com_est_x", "com_est_y", "odom_x", "odom_y", "odom_yaw", "load_left",
                    "load_right", "imu_roll", "imu_pitch", *JOINT_COLUMNS)  # fmt: skip

MARKERS = ("zmp_ref", "zmp_true", "zmp_est", "com", "capture_point")


class RunFolderError(ValueError):
    """The folder holds no run the viewer can replay (one line naming what is missing)."""


@dataclass
class RunData:
    """One run, column arrays over its ticks (``n`` rows)."""

    path: Path
    t: np.ndarray  # (n,) [s]
    q: np.ndarray  # (n, 26) joint angles [rad], JOINT_NAMES order
    torso_pos: np.ndarray  # (n, 3) world [m]
    torso_rpy: np.ndarray  # (n, 3) roll, pitch, yaw [rad]
    markers: dict[str, np.ndarray]  # name -> (n, 3) world [m] (NaN where not known)
    contact: np.ndarray  # (n, 2) bool: left, right sole on the ground (measured load)
    columns: dict[str, np.ndarray]  # every numeric log column
    metrics: dict
    pushes: list[dict] = field(default_factory=list)  # start_s, duration_s, force_n
    has_truth: bool = True

    @property
    def n(self) -> int:
        return len(self.t)

    @property
    def ts(self) -> float:
        return float(np.median(np.diff(self.t))) if self.n > 1 else 0.01

    def index_at(self, t: float) -> int:
        """The last tick at or before ``t`` (clamped to the run)."""
        return int(np.clip(np.searchsorted(self.t, t + 1e-9, side="right") - 1, 0, self.n - 1))

    def pushes_at(self, t: float) -> list[dict]:
        """The pushes acting at ``t``."""
        out = []
        for p in self.pushes:
            start, dur = float(p["start_s"]), p["duration_s"]
            dur = math.inf if dur in (None, "inf") else float(dur)
            if start <= t < start + dur:
                out.append(p)
        return out


def is_run_dir(path: Path) -> bool:
    return (path / "metrics.json").is_file() and (path / "log.csv").is_file()


def load_run(path: str | Path) -> RunData:
    """Read the run in ``path`` (``metrics.json`` and ``log.csv``).

    Raises:
        RunFolderError: no such folder, no run in it, an empty log, or a log of an older
            zmpwalk without the posture columns (the message names them and says to re-run).
    """
    path = Path(path)
    if not path.is_dir():
        raise RunFolderError(f"RUN_DIR {str(path)!r} is not a folder")
    if not is_run_dir(path):
        raise RunFolderError(f"RUN_DIR {str(path)!r} holds no run (metrics.json and log.csv of "
                             "zmpwalk walk) and no campaign (results.parquet of zmpwalk sweep)")
    try:
        metrics = json.loads((path / "metrics.json").read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RunFolderError(f"RUN_DIR {str(path)!r}: metrics.json is not JSON ({exc})") from None
    cols = read_log(path / "log.csv")
    missing = [c for c in REQUIRED_COLUMNS if c not in cols]
    if missing:
        shown = ", ".join(missing[:4]) + (f" and {len(missing) - 4} more" if len(missing) > 4
                                          else "")  # fmt: skip
        raise RunFolderError(f"RUN_DIR {str(path)!r} was written by an older zmpwalk: its log.csv "
                             f"lacks {shown}; walk it again to replay it")  # fmt: skip
    numeric = {k: np.asarray(v, dtype=float) for k, v in cols.items() if v.dtype.kind == "f"}
    if len(numeric["t"]) == 0:
        raise RunFolderError(f"RUN_DIR {str(path)!r}: log.csv has no row")
    return _assemble(path, numeric, metrics)


def _col(cols: dict, name: str, n: int) -> np.ndarray:
    return cols.get(name, np.full(n, np.nan))


def _prefer(primary: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(primary), primary, fallback)


def _assemble(path: Path, cols: dict, metrics: dict) -> RunData:
    from zmpwalk.view.body import sole_height

    n = len(cols["t"])
    q = np.column_stack([cols[c] for c in JOINT_COLUMNS])
    x = _prefer(_col(cols, "torso_x", n), cols["odom_x"])
    y = _prefer(_col(cols, "torso_y", n), cols["odom_y"])
    yaw = _prefer(_col(cols, "torso_yaw", n), cols["odom_yaw"])
    rpy = np.column_stack([cols["imu_roll"], cols["imu_pitch"], yaw])
    z = _col(cols, "torso_z", n).copy()
    unknown = ~np.isfinite(z)
    if unknown.any():  # no truth: the lower sole on the ground
        z[unknown] = [-sole_height(q[i], rpy[i]) for i in np.flatnonzero(unknown)]
    torso = np.column_stack([x, y, z])
    zero = np.zeros(n)
    model = (metrics.get("config") or {}).get("model") or {}
    zc, g = float(model.get("com_height", 0.26)), float(model.get("gravity", 9.81))
    com = np.column_stack([_prefer(_col(cols, "com_true_x", n), cols["com_est_x"]),
                           _prefer(_col(cols, "com_true_y", n), cols["com_est_y"])])  # fmt: skip
    com_z = _prefer(_col(cols, "com_true_z", n), np.full(n, zc))
    if n > 1:
        vel = np.gradient(com, cols["t"], axis=0)
    else:
        vel = np.zeros_like(com)
    cp = com + vel / math.sqrt(g / zc)
    markers = {
        "zmp_ref": np.column_stack([cols["zmp_ref_x"], cols["zmp_ref_y"], zero]),
        "zmp_true": np.column_stack([_col(cols, "zmp_true_x", n), _col(cols, "zmp_true_y", n),
                                     zero]),  # fmt: skip
        "zmp_est": np.column_stack([cols["zmp_est_x"], cols["zmp_est_y"], zero]),
        "com": np.column_stack([com, com_z]),
        "capture_point": np.column_stack([cp, zero]),
    }
    min_load = float(((metrics.get("config") or {}).get("sensors") or {}).get("min_foot_load",
                                                                                1.0))  # fmt: skip
    contact = np.column_stack([cols["load_left"] > min_load, cols["load_right"] > min_load])
    return RunData(
        path=path, t=cols["t"], q=q, torso_pos=torso, torso_rpy=rpy, markers=markers,
        contact=contact, columns=cols, metrics=metrics, pushes=list(metrics.get("pushes") or []),
        has_truth=bool(metrics.get("has_truth", np.isfinite(_col(cols, "torso_z", n)).any())),
    )  # fmt: skip
