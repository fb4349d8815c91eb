"""The core runs without MuJoCo: controllers, estimators, gait, the NAO core and the walk engine
import with ``mujoco`` blocked, and a walk engine ticks on a scripted fake robot.

The fake robot is an ideal position-controlled NAO on flat ground: its joints are where they were
commanded, the torso is level, each foot's FSRs report the cart-table ZMP of its own CoM motion.
The engine must walk its plan on it (the commanded CoM follows the reference ZMP).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from zmpwalk.config import Config
from zmpwalk.engine.walk import WalkEngine, standing_posture
from zmpwalk.nao import description as nao
from zmpwalk.nao import kinematics
from zmpwalk.nao.interface import Robot, SensorFrame
from zmpwalk.nao.posture import crouch_posture


class ScriptedNao(Robot):
    """An ideal robot: joints follow the commands exactly, the torso stays level."""

    def __init__(self, q0: np.ndarray, dt: float = 0.01, com_height: float = 0.26):
        self._q = np.array(q0, dtype=float)
        self._t = 0.0
        self._dt = dt
        self._h = com_height
        self._body = kinematics.BodyModel()
        self._com_hist = [self._body.com(self._q)] * 3
        self.commands = 0

    control_dt = property(lambda self: self._dt)
    time = property(lambda self: self._t)
    fallen = property(lambda self: False)
    fall_time = property(lambda self: None)
    targets = property(lambda self: self._q.copy())

    def read(self) -> SensorFrame:
        feet = {s: kinematics.leg_fk(s, self._q[nao.LEG_INDEX[s]]) for s in nao.SIDES}
        c0, c1, c2 = self._com_hist[-1], self._com_hist[-2], self._com_hist[-3]
        acc = (c0 - 2 * c1 + c2) / self._dt**2
        ground = min(feet[s][2, 3] for s in nao.SIDES)
        zmp = np.array([*(c0[:2] - self._h / 9.81 * acc[:2]), ground])
        low = {s: feet[s][2, 3] < ground + 1e-3 for s in nao.SIDES}
        load = {s: 50.0 * low[s] / max(1, sum(low.values())) for s in nao.SIDES}
        zero2, zero4 = np.zeros(2), np.zeros(4)
        return SensorFrame(
            t=self._t, q=self._q.copy(), fsr_left=zero4, fsr_right=zero4,
            load_left=load["left"], load_right=load["right"], cop_left=zero2, cop_right=zero2,
            zmp=zmp, foot_pos_left=feet["left"][:3, 3], foot_pos_right=feet["right"][:3, 3],
            foot_rot_left=feet["left"][:3, :3], foot_rot_right=feet["right"][:3, :3],
            imu_acc=np.array([0.0, 0.0, 9.81]), imu_gyro=np.zeros(3), imu_rot=np.eye(3),
        )  # fmt: skip

    def command(self, targets) -> None:
        self._q = np.array(targets, dtype=float)
        self.commands += 1

    def step(self) -> None:
        self._t += self._dt
        self._com_hist.append(self._body.com(self._q))


def test_walk_engine_ticks_on_a_scripted_robot():
    cfg = Config()
    q0 = standing_posture(cfg, crouch_posture(cfg.model.com_height))
    robot = ScriptedNao(q0)
    engine = WalkEngine(cfg, robot, q0)
    rows = [engine.tick() for _ in range(300)]  # 3 s: stand, shift, the first steps
    assert robot.commands == 300
    ref = np.array([[r.zmp_ref_x, r.zmp_ref_y] for r in rows])  # TickRecord fields
    cmd = np.array([[r.com_cmd_x, r.com_cmd_y] for r in rows])
    assert np.all(np.isfinite(cmd))
    assert ref[-1, 0] > 0.05  # the plan walks forward...
    assert cmd[-1, 0] > 0.5 * ref[-1, 0]  # ...and the commanded CoM goes with it
    # the CoM swings towards each support foot: sideways, it stays within the feet
    assert np.max(np.abs(cmd[:, 1])) < 0.06


def test_core_imports_and_ticks_without_mujoco():
    code = textwrap.dedent(
        """
        import sys
        sys.modules["mujoco"] = None  # import mujoco now raises ImportError
        import zmpwalk.control, zmpwalk.estimation, zmpwalk.gait, zmpwalk.model
        import zmpwalk.engine.walk, zmpwalk.engine.controllers, zmpwalk.config
        import zmpwalk.nao.kinematics, zmpwalk.nao.whole_body, zmpwalk.nao.odometry
        import zmpwalk.nao.stabilizer, zmpwalk.nao.actuation, zmpwalk.nao.posture
        import zmpwalk.nao.interface, zmpwalk.geometry, zmpwalk.sim.scenarios
        from zmpwalk.control import ConstrainedLaguerreMPC, PreviewController, LaguerreMPC
        sys.path.insert(0, TESTS)
        from test_backend_free import test_walk_engine_ticks_on_a_scripted_robot
        test_walk_engine_ticks_on_a_scripted_robot()
        assert "mujoco" not in {m.split(".")[0] for m in sys.modules if sys.modules[m]}
        try:
            import zmpwalk.sim.mujoco.robot
        except ImportError as exc:
            assert "zmpwalk[sim]" in str(exc), exc
        else:
            raise AssertionError("the MuJoCo backend imported without mujoco")
        print("ok")
        """
    )
    code = f"TESTS = {str(Path(__file__).parent)!r}\n" + code
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("ok")


def test_config_engine_and_cli_load_no_backend():
    """With ``mujoco`` refused by a meta-path finder, the root configuration, every engine module,
    the registry of backends and the CLI (its parser: every command) import, and no module of the
    simulator (``zmpwalk.sim``) or of the LoLA backend is loaded; the registry still names and
    builds both backends (lazily)."""
    code = textwrap.dedent(
        """
        import importlib, pkgutil, sys

        class RefuseMujoco:
            def find_spec(self, name, path=None, target=None):
                if name == "mujoco" or name.startswith("mujoco."):
                    raise ImportError("mujoco is blocked")
                return None

        sys.meta_path.insert(0, RefuseMujoco())
        import zmpwalk.config, zmpwalk.engine, zmpwalk.cli, zmpwalk.backends
        import zmpwalk.engine as engine
        for info in pkgutil.iter_modules(engine.__path__):
            importlib.import_module(f"zmpwalk.engine.{info.name}")
        zmpwalk.cli.build_parser()
        from zmpwalk.backends import parse_robot
        from zmpwalk.config import Config
        from zmpwalk.engine.period import configured
        assert parse_robot("sim").name == "sim" and parse_robot("lola:/x").path == "/x"
        assert configured(Config(), parse_robot("lola")).model.ts == 0.012
        loaded = sorted(m for m in sys.modules if m.startswith(("zmpwalk.sim", "zmpwalk.lola",
                                                               "mujoco")))
        assert not loaded, loaded
        print("ok")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("ok")


def test_a_walk_does_not_import_scipy_signal():
    """scipy.signal takes ~1.7 s to import; only identification needs it (lfilter), so the walk
    engine and the simulator backend must not pull it in at start-up."""
    code = textwrap.dedent(
        """
        import sys
        import zmpwalk.engine.walk, zmpwalk.engine.run, zmpwalk.sim.mujoco.robot
        import zmpwalk.balance.repetitive, zmpwalk.identify.model
        assert "scipy.signal" not in sys.modules, "scipy.signal imported by the walk"
        from zmpwalk.identify.model import SecondOrderDelay  # ... but still works when used
        p = SecondOrderDelay(mode_hz=1.7, damping=0.3, dc_gain=1.0, delay_s=0.02)
        y = p.simulate([1.0] * 200, 0.01)
        assert abs(y[-1] - 1.0) < 0.05, y[-1]
        print("ok")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("ok")
