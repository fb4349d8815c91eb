"""``zmpwalk walk``: option parsing, precedence, errors before any simulation, exit status."""

import json
import math

import pytest

import zmpwalk.engine.run as run_module
from zmpwalk.cli import build_parser, main
from zmpwalk.commands import walk as walk_cmd
from zmpwalk.config import Config


def parse(*argv):
    return build_parser().parse_args(["walk", *argv])


@pytest.fixture
def no_simulation(monkeypatch):
    """Replace run_walk: records its calls, fails the test if a simulation would start."""
    calls = []

    def fake_run_walk(cfg, out_dir, **kwargs):
        calls.append((cfg, out_dir, kwargs))
        return fake_metrics(cfg, out_dir, fell=fake_run_walk.fell)

    fake_run_walk.fell = False
    monkeypatch.setattr(run_module, "run_walk", fake_run_walk)
    return fake_run_walk, calls


def fake_metrics(cfg, out_dir, fell):
    return {
        "controller": cfg.engine.controller, "sensors": cfg.sensors.profile,
        "terrain": cfg.robot.ground, "steps_planned": cfg.engine.steps,
        "commanded": {"vx": cfg.engine.speed, "vy": cfg.engine.lateral, "wz": cfg.engine.turn},
        "fell": fell, "fall_time_s": 1.5 if fell else None, "steps_completed": 1,
        "distance_m": 0.1, "forward_distance_m": 0.1, "mean_speed_mps": None,
        "duration_s": 1.5, "wall_time_s": 0.5, "realtime_factor": 3.0,
        "zmp_rmse_m": {"x": 0.01, "y": None}, "zmp_max_error_m": 0.02,
        "zmp_outside_support_fraction": None, "max_abs_jerk": {"x": 3.0, "y": 4.0},
        "bias_estimate_m": {"x": 0.001, "y": -0.002},
        "controller_step_us": {"median": 50.0, "p99": 90.0},
        "engine_tick_us": {"median": None, "p99": None},
        "clipped_commands": [], "out_dir": str(out_dir),
        "files": {"metrics": "metrics.json", "log": "log.csv"},
    }  # fmt: skip


def test_defaults_are_the_configuration_defaults():
    args = parse()
    cfg = walk_cmd.build_config(args)
    assert cfg == Config()
    assert (cfg.engine.controller, cfg.engine.steps, cfg.sensors.profile) == (
        "lmpc-constrained",
        30,
        "realistic",
    )
    assert args.push == [] and not args.video and not args.fail_on_fall and args.out is None


def test_every_option_reaches_the_configuration(tmp_path):
    args = parse(
        "--controller", "preview", "--speed", "0.1", "--lateral", "-0.02", "--turn", "0.3",
        "--steps", "7", "--sensors", "ideal", "--push", "1,10,0,0.1", "--push", "2,0,-5,inf",
        "--terrain", "rough", "--out", str(tmp_path / "o"), "--video", "--seed", "9",
        "--fail-on-fall", "--no-progress",
    )  # fmt: skip
    cfg = walk_cmd.build_config(args)
    e = cfg.engine
    assert (e.controller, e.speed, e.lateral, e.turn, e.steps) == ("preview", 0.1, -0.02, 0.3, 7)
    assert cfg.sensors.profile == "ideal" and cfg.sensors.seed == 9
    assert cfg.robot.ground == "uneven" and cfg.robot.ground_seed == 9
    pushes = walk_cmd.parse_pushes(args.push)
    assert [(p.start, p.force, p.duration) for p in pushes] == [
        (1.0, (10.0, 0.0, 0.0), 0.1),
        (2.0, (0.0, -5.0, 0.0), math.inf),
    ]
    assert args.video and args.fail_on_fall and args.no_progress and args.out == str(tmp_path / "o")
    assert walk_cmd.build_config(parse("--terrain", "flat")).robot.ground == "flat"


def test_options_override_the_file_which_overrides_the_defaults(tmp_path):
    toml = tmp_path / "c.toml"
    toml.write_text('[engine]\nspeed = 0.12\nsteps = 5\n[sensors]\nprofile = "ideal"\n')
    cfg = walk_cmd.build_config(parse("--config", str(toml), "--steps", "3"))
    assert cfg.engine.steps == 3  # option
    assert cfg.engine.speed == 0.12 and cfg.sensors.profile == "ideal"  # file
    assert cfg.engine.controller == "lmpc-constrained"  # default


def test_run_passes_the_options_to_run_walk(tmp_path, no_simulation, capsys):
    fake, calls = no_simulation
    out = tmp_path / "o"
    assert main(["walk", "--steps", "4", "--out", str(out), "--push", "1,2,3,0.5", "--video"]) == 0
    ((cfg, out_dir, kwargs),) = calls
    assert cfg.engine.steps == 4 and str(out_dir) == str(out)
    assert kwargs["video"] is True and len(kwargs["pushes"]) == 1
    text = capsys.readouterr().out
    assert "walked 1/4 steps" in text and str(out) in text and "n/a" in text


def test_default_out_dir_is_a_new_folder_under_runs(tmp_path, monkeypatch, no_simulation):
    _, calls = no_simulation
    monkeypatch.chdir(tmp_path)
    assert main(["walk"]) == 0
    out_dir = calls[0][1]
    assert out_dir.parent.name == "runs" and out_dir.name.startswith("walk-")


def test_a_fall_exits_1_only_with_fail_on_fall(tmp_path, no_simulation, capsys):
    fake, _ = no_simulation
    fake.fell = True
    assert main(["walk", "--out", str(tmp_path / "a")]) == 0
    assert "FELL at t = 1.50 s" in capsys.readouterr().out
    assert main(["walk", "--out", str(tmp_path / "b"), "--fail-on-fall"]) == 1
    assert "fell" in capsys.readouterr().err
    fake.fell = False
    assert main(["walk", "--out", str(tmp_path / "c"), "--fail-on-fall"]) == 0


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--push", "1,2"], "--push"),
        (["--push", "1,2,3,-1"], "--push '1,2,3,-1': push duration"),
        (["--push", "a,b,c,d"], "--push"),
        (["--steps", "-3"], "--steps -3: engine.steps"),
        (["--steps", "0"], "engine.steps"),
        (["--speed", "5"], "--speed 5.0: engine.speed"),
        (["--seed", "-1"], "--seed -1"),
    ],
)
def test_bad_options_fail_with_status_2_before_any_simulation(
    tmp_path, capsys, no_simulation, argv, words
):
    _, calls = no_simulation
    assert main(["walk", "--out", str(tmp_path / "x"), *argv]) == 2
    assert words in capsys.readouterr().err
    assert calls == [] and not (tmp_path / "x").exists()


def test_a_bad_toml_key_fails_naming_the_key_and_the_file(tmp_path, capsys, no_simulation):
    _, calls = no_simulation
    toml = tmp_path / "bad.toml"
    toml.write_text("[engine]\nsped = 0.1\n")
    assert main(["walk", "--config", str(toml)]) == 2
    err = capsys.readouterr().err
    assert "engine.sped" in err and str(toml) in err
    toml.write_text("[engine]\nsteps = -2\n")
    assert main(["walk", "--config", str(toml)]) == 2
    assert "engine.steps" in capsys.readouterr().err
    assert main(["walk", "--config", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml" in capsys.readouterr().err
    assert calls == []


def test_a_bad_controller_is_refused_by_the_parser(capsys, no_simulation):
    _, calls = no_simulation
    assert main(["walk", "--controller", "pid"]) == 2  # main returns argparse's status
    err = capsys.readouterr().err
    assert "--controller" in err and "pid" in err
    assert calls == []


@pytest.mark.slow
def test_a_real_short_walk_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["walk", "--steps", "2", "--sensors", "ideal", "--controller", "preview",
            "--speed", "0.5", "--out", str(out), "--no-progress"]  # fmt: skip
    code = main(argv)
    captured = capsys.readouterr()
    metrics = json.loads((out / "metrics.json").read_text())
    assert code == 0  # even after a fall: no --fail-on-fall
    # 0.5 m/s exceeds the step limits: clipped with a warning
    assert metrics["clipped_commands"] and "warning: walk command clipped" in captured.err
    assert metrics["commanded_applied"]["vx"] < 0.5
    assert ("FELL" in captured.out) == metrics["fell"]
    for name in ("log.csv", "zmp_x.png", "zmp_y.png", "bias.png"):
        assert (out / name).is_file()


def test_output_into_a_closed_pipe_ends_quietly():
    """``zmpwalk config | head -1``: the reader has gone; no traceback, status 128 + SIGPIPE."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-c", "from zmpwalk.cli import main; import sys; "
         "sys.exit(main(['config']))"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    proc.stdout.close()  # nobody reads: the first write fails with EPIPE
    stderr = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141
    assert "Traceback" not in stderr
