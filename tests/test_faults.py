"""Fault injection: every way a run can go wrong ends in a marked, consistent result and a
documented exit status, never a traceback (sections 1-8 below).

Short walks (1-4 steps, ideal sensors, no plots where the item allows) keep this file fast.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from zmpwalk.cli import main
from zmpwalk.engine.runlog import read_log
from zmpwalk.engine.walk import WalkEngine
from zmpwalk.sim.health import PhysicsHealth, SimulationUnstable

SHORT = ["--steps", "1", "--sensors", "ideal", "--no-progress"]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "MPLBACKEND": "Agg"}


def zmpwalk(*argv, **kwargs):
    """The installed CLI in a subprocess (signals, renderers, closed or full streams)."""
    return subprocess.run(
        [sys.executable, "-m", "zmpwalk.cli", *argv],
        capture_output=True, text=True, env={**ENV, **kwargs.pop("env", {})}, timeout=240,
        **kwargs,
    )  # fmt: skip


def metrics_of(folder: Path) -> dict:
    return json.loads((folder / "metrics.json").read_text())


def no_traceback(text: str) -> bool:
    return "Traceback" not in text


# ---------------------------------------------------------------- 1. physics blow-up
def test_absurd_pushes_are_refused_naming_the_option(tmp_path, capsys):
    assert main(["walk", "--push", "1,1e308,0,0.1", "--out", str(tmp_path / "w")]) == 2
    err = capsys.readouterr().err
    assert "--push" in err and "1000 N" in err
    assert not (tmp_path / "w").exists()


@pytest.mark.parametrize(
    "state, words",
    [
        ({"qvel": [0.0, np.nan]}, "non-finite"),
        ({"qvel": [0.0, 5e3]}, "exploding"),
        ({"torso": [0.8, 0.0, 0.3]}, "teleported"),
        ({"warnings": {"mjWARN_BADQACC": 1}}, "mjWARN_BADQACC"),
    ],
)
def test_the_health_check_sees_each_kind_of_blow_up(state, words):
    health = PhysicsHealth()
    health.reset([0.0, 0.0, 0.3], {"mjWARN_BADQACC": 0})
    health.check(0.01, [0.0, 0.0], [0.0, 0.1], [0.01, 0.0, 0.3], {"mjWARN_BADQACC": 0})  # fine
    with pytest.raises(SimulationUnstable, match=words):
        health.check(
            0.02, [0.0, 0.0], state.get("qvel", [0.0, 0.1]), state.get("torso", [0.01, 0, 0.3]),
            state.get("warnings", {"mjWARN_BADQACC": 0}),
        )  # fmt: skip


def test_a_physics_blow_up_is_sim_unstable_never_a_walk(tmp_path, capsys, monkeypatch):
    from zmpwalk.nao import disturbances

    monkeypatch.setattr(disturbances, "MAX_PUSH_FORCE_N", float("inf"))  # an unbounded push
    out = tmp_path / "w"
    argv = ["walk", "--steps", "4", "--push", "1,1e308,0,0.1", "--fail-on-fall", "--no-plots",
            "--no-progress", "--sensors", "ideal", "--out", str(out)]  # fmt: skip
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert "unstable" in err and no_traceback(err)
    m = metrics_of(out)
    assert m["outcome"] == "sim_unstable" and "unstable" in m["error"]
    assert m["steps_completed"] == 0  # the push came at 1.0 s, before the first landing (1.2 s)
    assert m["duration_s"] <= 1.02


def test_mujoco_warnings_leave_no_log_file_in_the_working_directory(tmp_path, monkeypatch):
    from zmpwalk.sim.mujoco.robot import MujocoNao

    monkeypatch.chdir(tmp_path)
    robot = MujocoNao()
    robot.data.xfrc_applied[robot.model.body("torso").id, 0] = 1e308
    with pytest.raises(SimulationUnstable):
        for _ in range(5):
            robot.step()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


# ---------------------------------------------------------------- 2. interrupts
def test_ctrl_c_marks_the_run_interrupted_with_the_true_step_count(tmp_path, monkeypatch):
    stop_at = 140  # t = 1.40 s: the first step landed at 1.20 s, the second lands at 1.56 s
    original = WalkEngine.tick

    def tick(self):
        if self.k == stop_at:
            raise KeyboardInterrupt
        return original(self)

    monkeypatch.setattr(WalkEngine, "tick", tick)
    out = tmp_path / "w"
    assert main(["walk", "--steps", "3", "--sensors", "ideal", "--no-progress", "--no-plots",
                 "--out", str(out)]) == 130  # fmt: skip
    m = metrics_of(out)
    assert m["outcome"] == "interrupted" and m["interrupted_by"] == "SIGINT"
    assert m["steps_completed"] == 1 and m["steps_planned"] == 3 and m["ticks"] == stop_at
    assert "error" not in m and not m["fell"]
    assert len(read_log(out / "log.csv")["t"]) == stop_at


@pytest.mark.slow
def test_sigterm_is_handled_like_ctrl_c(tmp_path):
    out = tmp_path / "w"
    proc = subprocess.Popen(
        [sys.executable, "-m", "zmpwalk.cli", "walk", "--no-progress", "--no-plots",
         "--sensors", "ideal", "--out", str(out)],
        env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    log = out / "log.csv"
    for _ in range(600):  # until the walk is logging
        if log.exists() and log.stat().st_size > 20_000:
            break
        proc.poll()
        assert proc.returncode is None
        import time

        time.sleep(0.05)
    proc.terminate()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and no_traceback(err)
    m = metrics_of(out)
    assert m["outcome"] == "interrupted" and m["interrupted_by"] == "SIGTERM"
    t_end = read_log(log)["t_truth"][-1]
    assert m["steps_completed"] == landed(t_end)


def landed(t_end: float, steps: int = 30) -> int:
    """Steps of the default plan whose single support ended at or before ``t_end``."""
    from zmpwalk.config import Config
    from zmpwalk.gait.plan import FootstepPlanner

    cfg = Config()
    e = cfg.engine
    plan = FootstepPlanner(cfg.gait, steps, (e.speed, e.lateral, e.turn), ts=cfg.model.ts).plan
    return sum(1 for s in plan.steps if s.ss_end * cfg.model.ts <= t_end + 1e-9)


# ---------------------------------------------------------------- 3. a reused folder
def test_a_folder_with_another_run_is_refused_and_overwrite_replaces_it(tmp_path, capsys):
    out = tmp_path / "w"
    out.mkdir()
    (out / "metrics.json").write_text('{"old": true}')
    (out / "walk.mp4").write_bytes(b"old video")
    (out / "notes.txt").write_text("mine")
    assert main(["walk", *SHORT, "--out", str(out)]) == 4
    err = capsys.readouterr().err
    assert "--overwrite" in err and no_traceback(err)
    assert (out / "walk.mp4").read_bytes() == b"old video"  # nothing lost
    assert main(["walk", *SHORT, "--no-plots", "--out", str(out), "--overwrite"]) == 0
    assert not (out / "walk.mp4").exists()  # the old run's video is gone with it
    assert (out / "notes.txt").read_text() == "mine"  # what is not a run's stays
    m = metrics_of(out)
    assert m["outcome"] == "completed" and set(m["files"].values()) == {"metrics.json", "log.csv"}


# ---------------------------------------------------------------- 4. user and machine errors
@pytest.mark.parametrize(
    "argv, code, words",
    [
        (["walk", "--out", "{file}/sub"], 4, "--out"),
        (["walk", "--out", "/proc/zmpwalk-test"], 4, "--out"),
        (["walk", "--config", "{tmp}"], 2, "is a folder"),
        (["walk", "--config", "{deep}"], 2, "nested too deeply"),
        (["stand", "--duration", "0.004", "--out", "{tmp}/s"], 2, "--duration"),
        (["figures", "--only", "fig3", "--out", "{file}"], 4, "not a folder"),
    ],
)
def test_user_and_environment_mistakes_are_one_line_errors(tmp_path, capsys, argv, code, words):
    (tmp_path / "file").write_text("")
    (tmp_path / "deep.toml").write_text("a = " + "[" * 3000 + "]" * 3000 + "\n")
    names = {"file": tmp_path / "file", "tmp": tmp_path, "deep": tmp_path / "deep.toml"}
    argv = [a.format(**names) for a in argv]
    assert main([*argv, *(["--no-progress"] if argv[0] in ("walk", "stand") else [])]) == code
    err = capsys.readouterr().err
    assert words in err and no_traceback(err) and len(err.strip().splitlines()) == 1


def test_a_full_stdout_is_an_environment_error_without_traceback():
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "zmpwalk.cli", "config"], stdout=full,
                              stderr=subprocess.PIPE, text=True, env=ENV, timeout=60)  # fmt: skip
    assert proc.returncode == 4 and no_traceback(proc.stderr)
    assert "No space left" in proc.stderr


def _can_mount() -> bool:
    try:
        probe = subprocess.run(["unshare", "-m", "sh", "-c", "mount -t tmpfs tmpfs /mnt"],
                               capture_output=True, timeout=20)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return False
    return probe.returncode == 0


@pytest.mark.skipif(not _can_mount(), reason="needs a private mount namespace (root)")
def test_a_full_disk_leaves_no_truncated_metrics_and_no_cut_log_row(tmp_path):
    disk = tmp_path / "disk"
    out = disk / "w"
    argv = ["walk", "--steps", "2", "--sensors", "ideal", "--no-progress", "--no-plots"]
    script = (  # the old run's files first, then the new run fills the disk
        f'mount -t tmpfs -o size=96k tmpfs "{disk}" && mkdir "{out}" && '
        f'echo \'{{"old": true}}\' > "{out}/metrics.json" && "$@"; code=$?; '
        f'cat "{out}/metrics.json" 2>/dev/null > "{tmp_path}/metrics.json"; '
        f'cp "{out}/log.csv" "{tmp_path}/log.csv"; exit $code'
    )
    disk.mkdir()
    cmd = ["unshare", "-m", "sh", "-c", script, "sh", sys.executable, "-m", "zmpwalk.cli",
           *argv, "--out", str(out), "--overwrite"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=240)
    assert proc.returncode == 4, proc.stderr
    assert "No space left" in proc.stderr and no_traceback(proc.stderr)
    text = (tmp_path / "metrics.json").read_text()
    assert text == "" or json.loads(text)["outcome"] == "error"  # none, or complete: never cut
    with (tmp_path / "log.csv").open() as fh:
        lines = fh.read().split("\n")
    assert lines[-1] == ""  # ends with a complete row
    assert {len(line.split(",")) for line in lines[:-1]} == {len(lines[0].split(","))}


@pytest.mark.skipif(not _can_mount(), reason="needs a private mount namespace (root)")
def test_a_read_only_disk_is_an_environment_error(tmp_path):
    disk = tmp_path / "ro"
    disk.mkdir()
    script = f'mount -t tmpfs -o ro tmpfs "{disk}" && exec "$@"'
    cmd = ["unshare", "-m", "sh", "-c", script, "sh", sys.executable, "-m", "zmpwalk.cli",
           "walk", *SHORT, "--out", str(disk / "w")]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=240)
    assert proc.returncode == 4 and "Read-only" in proc.stderr and no_traceback(proc.stderr)
    assert len(proc.stderr.strip().splitlines()) == 1


# ---------------------------------------------------------------- 5. optional outputs degrade
@pytest.mark.slow
def test_a_missing_renderer_costs_the_video_not_the_walk(tmp_path):
    out = tmp_path / "w"
    proc = zmpwalk("walk", *SHORT, "--no-plots", "--video", "--out", str(out),
                   env={"MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"})  # fmt: skip
    if proc.returncode == 0:
        pytest.skip("this machine has an OSMesa library: the renderer works")
    assert proc.returncode == 4 and no_traceback(proc.stderr)
    assert proc.stderr.count("no video") >= 1 and "walked 1/1" in proc.stdout
    m = metrics_of(out)
    assert m["outcome"] == "completed" and m["video_error"]
    assert "video" not in m["files"] and not (out / "walk.mp4").exists()


def test_a_closed_progress_stream_does_not_stop_the_walk(tmp_path):
    out = tmp_path / "w"
    cmd = (f'"{sys.executable}" -m zmpwalk.cli walk --steps 1 --sensors ideal --no-plots '
           f'--out "{out}" 2>&1 | head -c 1')  # fmt: skip
    subprocess.run(cmd, shell=True, env=ENV, timeout=240, capture_output=True)
    m = metrics_of(out)
    assert m["outcome"] == "completed" and m["steps_completed"] == 1


# ---------------------------------------------------------------- 6. stand
def test_stand_bounds_its_duration_and_has_the_walks_terrain_option(tmp_path, capsys):
    assert main(["stand", "--duration", "1e9", "--out", str(tmp_path / "a")]) == 2
    assert "--duration" in capsys.readouterr().err
    out = tmp_path / "b"
    assert main(["stand", "--duration", "0.05", "--terrain", "rough", "--no-progress",
                 "--out", str(out)]) == 0  # fmt: skip
    assert metrics_of(out)["ground"] == "uneven"
    assert main(["stand", "--duration", "0.05", "--ground", "uneven", "--no-progress",
                 "--out", str(tmp_path / "c")]) == 0  # fmt: skip
    assert "deprecated" in capsys.readouterr().err


def test_ctrl_c_on_stand_leaves_marked_metrics(tmp_path, monkeypatch):
    from zmpwalk.sim.mujoco.robot import MujocoNao

    original = MujocoNao.step

    def step(self):
        if self.time >= 0.3:
            raise KeyboardInterrupt
        original(self)

    monkeypatch.setattr(MujocoNao, "step", step)
    out = tmp_path / "s"
    assert main(["stand", "--duration", "5", "--no-progress", "--out", str(out)]) == 130
    m = metrics_of(out)
    assert m["outcome"] == "interrupted" and m["ticks"] == 31 and not m["fell"]


# ---------------------------------------------------------------- 7. messages name the key
@pytest.mark.parametrize(
    "content, words",
    [
        ("[engine]\nsteps = 2\n".encode("utf-16"), "UTF-8"),
        (bytes(range(256)), "UTF-8"),
        (b"[preview]\nr = 1e300\n[engine]\ncontroller = 'preview'\n", "preview.r"),
        (b"[estimation]\nobserver_r_com = 1e30\n", "estimation.observer_r_com"),
        (b"[estimation]\nobserver_r_zmp = 1e300\n", "estimation.observer_r_zmp"),
        (b"[lmpc]\nr = 1e300\n", "lmpc.r = 1e+300"),
        (b"[model]\ncom_height = 0.2767\n", "model.com_height"),
    ],
)
def test_config_messages_name_the_file_and_the_key(tmp_path, capsys, content, words):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    assert main(["walk", "--config", str(path), "--out", str(tmp_path / "w")]) == 2
    err = capsys.readouterr().err
    assert words in err and no_traceback(err)
    assert "increase r" not in err  # lmpc.r = 1e300 is too large: the advice is to decrease it
    assert str(path) in err or "." in words  # the file for unreadable files, else the key
    if "com_height" in words:
        assert "<= 0.273" in err  # the range it advertises excludes it (and is true: below)
    assert not (tmp_path / "w").exists()  # nothing simulated


def test_the_advertised_com_height_range_is_true():
    from zmpwalk.config import config_from_mapping
    from zmpwalk.engine.checks import check_design
    from zmpwalk.model.config import ModelConfig

    meta = {f.name: f.metadata for f in __import__("dataclasses").fields(ModelConfig)}
    for h in (meta["com_height"]["ge"], meta["com_height"]["le"]):
        check_design(config_from_mapping({"model": {"com_height": h}}))  # stands at both ends


# ---------------------------------------------------------------- 8. limits and figures
def test_figures_only_must_name_a_figure(tmp_path, capsys):
    for only in ("", ",,"):
        assert main(["figures", "--only", only, "--out", str(tmp_path)]) == 2
        assert "names no figure" in capsys.readouterr().err
    assert not (tmp_path / "figures.json").exists()


def test_fig13_y_axis_shows_the_whole_bias_estimate(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from zmpwalk.engine.plots import plot_bias

    figures = []
    original = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: (figures.append(self),
                                                                  original(self, *a, **k)))
    n = 800
    t = np.arange(n) * 0.01
    estimate = np.linspace(0.0, 0.0062, n)  # runs to 6.2 mm
    log = {"t": t, "t_truth": t + 0.01, "phase": np.zeros(n), "bias_est_x": estimate,
           "bias_est_y": -estimate, "bias_true_x": np.full(n, 0.004),
           "bias_true_y": np.full(n, -0.004)}  # fmt: skip
    plot_bias(tmp_path / "bias.png", log)
    for ax, sign in zip(figures[0].axes[:2], (1, -1), strict=True):
        lo, hi = ax.get_ylim()
        assert lo <= min(0.0, sign * 6.2) and hi >= max(0.0, sign * 6.2)


def test_the_turn_command_is_clipped_to_a_rate_the_walk_survives():
    from zmpwalk.config import Config
    from zmpwalk.gait.footsteps import clip_command

    cfg = Config().gait
    assert clip_command(0.21, 0.0, 3.0, cfg).applied[2] == cfg.max_turn_rate
    assert cfg.max_turn_rate < cfg.max_step_theta / (2 * cfg.step_period_s)  # tighter than steps


@pytest.mark.slow
def test_the_default_walk_survives_20_steps_at_the_turn_clip_limit(tmp_path):
    out = tmp_path / "w"
    assert main(["walk", "--steps", "20", "--turn", "3", "--no-progress", "--no-plots",
                 "--fail-on-fall", "--out", str(out)]) == 0  # fmt: skip
    m = metrics_of(out)
    assert m["outcome"] == "completed" and m["steps_completed"] == 20
