"""``zmpwalk lola-sim`` end to end, and the LoLA path without ``mujoco``."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import msgpack
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from fake_lola import NOTES_KEYS  # noqa: E402

TESTS = Path(__file__).parent


def _connect(path: str, timeout: float = 60.0) -> socket.socket:
    deadline = time.monotonic() + timeout
    while True:
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            s.connect(path)
            return s
        except (FileNotFoundError, ConnectionRefusedError):
            s.close()
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def _read_exactly(s: socket.socket, n: int) -> bytes:
    buf = b""
    while len(buf) < n:
        chunk = s.recv(n - len(buf))
        assert chunk, "lola-sim closed the connection"
        buf += chunk
    return buf


@pytest.mark.slow
def test_lola_sim_lockstep_walk_10_steps_and_frames_match_the_notes(tmp_path):
    sock, stats = str(tmp_path / "lola.sock"), tmp_path / "stats.json"
    server = subprocess.Popen(
        [sys.executable, "-m", "zmpwalk", "lola-sim", "--socket", sock, "--lockstep",
         "--clients", "2", "--stats", str(stats)],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        # 1. a plain msgpack client: every frame 896 bytes, the notes' keys and lengths
        acc_z, hold = [], None
        with _connect(sock) as s:
            s.settimeout(30.0)
            for _ in range(30):
                msg = msgpack.unpackb(_read_exactly(s, 896), raw=False)  # ExtraData if > 896
                assert {k: len(v) for k, v in msg.items()} == NOTES_KEYS
                assert all(isinstance(v, int) for v in msg["Status"])
                assert 2.0 < sum(msg["FSR"]) < 8.0  # kilograms (5.3 kg robot)
                acc_z.append(msg["Accelerometer"][2])
                hold = hold or msg["Position"]  # hold the first posture
                s.sendall(msgpack.packb({"Position": hold, "Stiffness": [1.0] * 25},
                                        use_single_float=True))  # fmt: skip
        assert sorted(acc_z)[15] == pytest.approx(-9.81, abs=1.0)  # LoLA's raw sign (negated)
        # 2. the walk through the LoLA backend
        out = tmp_path / "walk"
        walk = subprocess.run(
            [sys.executable, "-m", "zmpwalk", "walk", "--robot", f"lola:{sock}", "--steps", "10",
             "--out", str(out), "--no-progress"],
            capture_output=True, text=True, timeout=600,
        )  # fmt: skip
        assert walk.returncode == 0, walk.stderr
        server.wait(timeout=60)
    finally:
        if server.poll() is None:
            server.terminate()
            server.wait(timeout=10)
    m = json.loads((out / "metrics.json").read_text())
    s = json.loads(stats.read_text())
    assert not m["fell"] and m["steps_completed"] == 10 and m.get("error") is None
    assert m["config"]["model"]["ts"] == 0.012 and m["config"]["lmpc"]["horizon"] == 83
    assert not s["sim_fell"], "the simulated robot (ground truth, server side) fell"
    blends = 2 * round(2.0 / 0.012)  # stand-up and sit-down
    assert m["lola"]["frames"] >= m["log_rows"] + blends and "missed_frames" in m
    assert s["frame_bytes"] == [896] and s["frames_sent"] >= m["lola"]["frames"] + 30
    est = m["zmp_rmse_estimated_m"]
    assert est["x"] < 0.05 and est["y"] < 0.05
    assert (out / "log.csv").exists() and (out / "zmp_y.png").exists()


@pytest.mark.slow
def test_identify_runs_through_lola_and_reads_the_fsr_delay(tmp_path):
    """``zmpwalk identify --robot lola:SOCK`` against lola-sim (lateral steps only): the plant
    fit and the FSR delay come through the LoLA frames alone. lola-sim's FSRs are the default
    5 samples of 10 ms retimed to 12 ms (4 ticks, 48 ms); plant.toml gives it in samples of the
    configuration's 10 ms (5), which a walk on the 12 ms robot retimes back to 4."""
    from zmpwalk.config import load_config
    from zmpwalk.engine.period import retime
    from zmpwalk.model.config import PlantConfig

    sock, spec = str(tmp_path / "lola.sock"), tmp_path / "id.toml"
    spec.write_text('[identify]\naxes = "y"\nchirp_amplitude = 0.0\nstep_hold_s = 1.5\n'
                    "settle_s = 1.0\nramp_s = 0.5\n")  # fmt: skip
    server = subprocess.Popen(
        [sys.executable, "-m", "zmpwalk", "lola-sim", "--socket", sock, "--lockstep"],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        _connect(sock).close()  # the server is up (a lockstep server serves the next client)
        out = tmp_path / "identify"
        run = subprocess.run(
            [sys.executable, "-m", "zmpwalk", "identify", "--robot", f"lola:{sock}",
             "--config", str(spec), "--out", str(out)],
            capture_output=True, text=True, timeout=600,
        )  # fmt: skip
        assert run.returncode == 0, run.stderr
    finally:
        server.terminate()
        server.wait(timeout=10)
    doc = json.loads((out / "identify.json").read_text())
    assert doc["robot"] == f"lola:{sock}" and doc["config"]["model"]["ts"] == 0.012
    assert doc["axes"]["y"]["fsr_delay"]["ticks"] == 4
    cfg = load_config(out / "plant.toml")
    assert cfg.estimation.fsr_delay_samples == 5
    assert retime(cfg, 0.012).estimation.fsr_delay_samples == 4
    assert cfg.plant.mode_hz_y == pytest.approx(PlantConfig().mode_hz_y, rel=0.10)


def test_controllers_and_lola_backend_run_without_mujoco(tmp_path):
    code = textwrap.dedent(
        f"""
        import dataclasses, json, sys
        import numpy as np
        sys.modules["mujoco"] = None  # import mujoco -> ImportError
        sys.path.insert(0, {str(TESTS)!r})
        from fake_lola import FakeLola
        from zmpwalk.config import Config
        from zmpwalk.backends import LolaBackend
        from zmpwalk.engine.controllers import build_controller
        from zmpwalk.engine.period import retime
        from zmpwalk.engine.run import run_walk
        from zmpwalk.gait.plan import FootstepPlanner
        from zmpwalk.config.lola import LolaConfig
        from zmpwalk.model.cart_table import CartTable
        cfg = retime(Config(), 0.012)
        model = CartTable.from_config(cfg.model)
        plan = FootstepPlanner(cfg.gait, 4, (0.1, 0.0, 0.0), ts=0.012).plan
        out = {{}}
        for name in ("preview", "lmpc", "lmpc-constrained"):  # each controller on a plan
            c = build_controller(name, model, cfg)
            x = np.zeros((2, 3))
            for k in range(0, plan.n_samples - c.length, 10):
                u = c.step(x, plan.window(k, c.length), np.zeros(2))
                assert np.all(np.isfinite(u))
                x = x @ model.A.T + np.outer(u, model.b)
            out[name] = float(np.abs(x[:, 0]).max())
        fake = FakeLola({str(tmp_path)!r} + "/s")  # and the whole walk on the LoLA backend
        cfg = dataclasses.replace(Config(), lola=LolaConfig(start_blend_s=0.5, sit_blend_s=0.5))
        cfg = dataclasses.replace(cfg, engine=dataclasses.replace(cfg.engine, steps=2))
        m = run_walk(cfg, {str(tmp_path)!r} + "/run", progress=False,
                     backend=LolaBackend(fake.path))
        fake.close()
        out["walk_rows"] = m["log_rows"]
        out["walk_ts"] = m["config"]["model"]["ts"]
        assert sys.modules["mujoco"] is None
        print(json.dumps(out))
        """
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for name in ("preview", "lmpc", "lmpc-constrained"):
        assert 0.0 < out[name] < 1.0  # the CoM moved along the plan, finitely
    assert out["walk_rows"] > 100 and out["walk_ts"] == 0.012
