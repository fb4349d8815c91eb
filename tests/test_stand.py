"""``zmpwalk stand``: outputs, fall detection and argument errors."""

import csv
import json

import pytest

from zmpwalk.cli import main


def test_stand_writes_metrics_log_and_plot(tmp_path):
    out = tmp_path / "stand"
    assert main(["stand", "--duration", "1", "--out", str(out), "--sensors", "ideal"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["fell"] is False and metrics["fall_time_s"] is None
    assert metrics["duration_s"] == pytest.approx(1.0)
    assert metrics["realtime_factor"] > 0  # a number (its size is the machine's: zmpwalk bench)
    assert metrics["sensors"] == "ideal"
    assert metrics["com_height_mean_m"] == pytest.approx(0.26, abs=0.005)
    assert metrics["crouch_posture_rad"]["LKneePitch"] == pytest.approx(
        -2 * metrics["crouch_posture_rad"]["LHipPitch"]
    )
    # ideal sensors: the FSR CoP is the true one
    assert max(abs(v) for v in metrics["cop_fsr_minus_true"]["mean"]) < 1e-4
    with (out / "sensors.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 100
    assert float(rows[-1]["t"]) == pytest.approx(0.99)
    assert float(rows[-1]["load_l"]) + float(rows[-1]["load_r"]) == pytest.approx(52.0, rel=0.02)
    assert (out / "cop.png").stat().st_size > 10_000


def test_stand_reports_a_fall_after_a_strong_push(tmp_path):
    out = tmp_path / "pushed"
    code = main(["stand", "--duration", "4", "--out", str(out), "--push", "0.3,80,0,0.1"])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["fell"] is True
    assert 0.3 < metrics["fall_time_s"] < 2.0
    assert metrics["duration_s"] == pytest.approx(metrics["fall_time_s"] + 0.5, abs=0.02)
    assert metrics["pushes"] == [{"start_s": 0.3, "duration_s": 0.1, "force_n": [80.0, 0.0, 0.0]}]


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--push", "1,2"], "T,FX,FY,DURATION"),
        (["--push", "1,2,3,-1"], "duration"),
        (["--duration", "-1"], "--duration"),
    ],
)
def test_stand_rejects_bad_arguments(tmp_path, capsys, argv, words):
    assert main(["stand", "--out", str(tmp_path / "x"), *argv]) == 2
    assert words in capsys.readouterr().err


def test_stand_on_a_lola_robot_writes_the_same_files_without_truth(tmp_path):
    """The one stand run on the LoLA backend, against the fake LoLA robot (tests/fake_lola.py):
    blended to the crouch, held for the duration, sat down; the same three files, the truth
    columns empty, what the backend counted in metrics.json."""
    import math
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from fake_lola import FakeLola

    sock = str(tmp_path / "lola.sock")
    out = tmp_path / "stand"
    fake = FakeLola(sock)
    try:
        code = main(["stand", "--robot", f"lola:{sock}", "--duration", "0.6", "--out", str(out),
                     "--no-progress"])  # fmt: skip
    finally:
        fake.close()
    assert code == 0 and fake.error is None
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["robot"] == "lola" and metrics["has_truth"] is False
    assert metrics["outcome"] == "completed" and metrics["fell"] is False
    assert metrics["sensors"] == "real robot" and metrics["stop_reason"] is None
    assert metrics["ticks"] == round(0.6 / 0.012)  # LoLA's 12 ms
    assert metrics["config"]["model"]["ts"] == 0.012
    assert metrics["lola"]["frames"] >= metrics["ticks"]
    assert metrics["cop_true_world"] == {"mean": None, "std": None}
    assert metrics["cop_fsr_level"]["mean"] is not None
    assert set(metrics["files"]) == {"metrics", "log", "cop"}
    with (out / "sensors.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == metrics["ticks"]
    assert all(math.isnan(float(r["zmp_true_x"])) and math.isnan(float(r["com_z"])) for r in rows)
    assert float(rows[-1]["load_l"]) + float(rows[-1]["load_r"]) == pytest.approx(52.0, rel=0.02)
    assert (out / "cop.png").stat().st_size > 10_000


@pytest.mark.parametrize("option", [["--push", "0.3,10,0,0.1"], ["--video"], ["--viewer"]])
def test_stand_on_lola_refuses_what_needs_the_simulator(tmp_path, capsys, option):
    sock = str(tmp_path / "nobody.sock")
    assert main(["stand", "--robot", f"lola:{sock}", "--out", str(tmp_path / "x"), *option]) == 2
    assert "need the simulator (--robot sim)" in capsys.readouterr().err
