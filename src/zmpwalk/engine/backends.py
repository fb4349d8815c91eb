"""Which robot a run drives: the simulator (``sim``) or a NAO v6 through LoLA (``lola[:PATH]``).

A backend says its control period (the run retimes every design to it,
:func:`zmpwalk.engine.period.retime`), the posture whose arms and head the walk keeps, and opens
the robot standing in the walking stance: the simulator starts there; a real robot is blended
there from its measured posture with the stiffness ramped up (:meth:`LolaRobot.stand_up`).
Imports are lazy: the LoLA backend runs without ``mujoco``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from zmpwalk.config import Config
from zmpwalk.nao.interface import Robot

__all__ = ["SimBackend", "LolaBackend", "parse_robot", "configured", "ROBOT_CHOICES"]

ROBOT_CHOICES = "sim, lola or lola:PATH"


class SimBackend:
    """The MuJoCo NAO (``cfg.robot``, ``cfg.sensors``), at ``robot.control_dt``."""

    name = "sim"

    def period(self, cfg: Config) -> float:
        return cfg.robot.control_dt

    def design(self, cfg: Config) -> Config:
        """``cfg`` with the estimator designed for the simulated sensors' FSR delay where the
        sensors are ``ideal`` (no delay): ``estimation.fsr_delay_samples`` 0. Designed for the
        realistic profile's 5 samples, the delay filter and the repetitive correction are 50 ms
        off the ideal FSRs, and the correction's harmonics above ~5 Hz then grow (the 0.21 m/s
        walk fell after 17 steps; docs/walking.md, "The FSR delay the estimator assumes"). The
        realistic profile keeps the configured design (a mismatch there is the user's study)."""
        if cfg.sensors.profile != "ideal" or cfg.estimation.fsr_delay_samples == 0:
            return cfg
        return dataclasses.replace(
            cfg, estimation=dataclasses.replace(cfg.estimation, fsr_delay_samples=0)
        )

    def prepare(self) -> None:
        """Import the backend (``mujoco``), so that opening it imports nothing."""
        import zmpwalk.sim.mujoco.robot  # noqa: F401

    def base_posture(self, cfg: Config) -> np.ndarray:
        from zmpwalk.nao.posture import crouch_posture

        return crouch_posture(cfg.model.com_height)

    def open(self, cfg: Config, posture: np.ndarray, pushes: Sequence = ()) -> Robot:
        from zmpwalk.sim.mujoco.robot import MujocoNao

        return MujocoNao(cfg.robot, cfg.sensors, posture=posture, disturbances=pushes)


class LolaBackend:
    """A NAO v6 through LoLA's socket at ``path`` (``cfg.lola``), at 12 ms."""

    name = "lola"

    def __init__(self, path: str):
        from zmpwalk.lola.robot import DEFAULT_SOCKET

        self.path = path or DEFAULT_SOCKET

    def period(self, cfg: Config) -> float:
        from zmpwalk.lola.robot import PERIOD

        return PERIOD

    def design(self, cfg: Config) -> Config:
        """``cfg`` as configured: a real robot's FSR delay is what the estimator is told."""
        return cfg

    def prepare(self) -> None:
        """Import the backend (``msgpack``), so that opening it imports nothing."""
        import zmpwalk.lola.robot  # noqa: F401

    def base_posture(self, cfg: Config) -> np.ndarray:
        from zmpwalk.nao.posture import crouch_posture

        return crouch_posture(cfg.model.com_height)

    def open(self, cfg: Config, posture: np.ndarray, pushes: Sequence = ()) -> Robot:
        from zmpwalk.lola.robot import LolaRobot

        if pushes:
            raise ValueError("--push needs the simulator (--robot sim): a real robot is pushed "
                             "by hand")  # fmt: skip
        robot = LolaRobot(self.path, cfg.lola, min_foot_load=cfg.sensors.min_foot_load)
        try:
            robot.stand_up(posture)
        except BaseException:
            robot.close()
            raise
        return robot


def parse_robot(spec: str | None) -> SimBackend | LolaBackend:
    """``sim`` (default), ``lola`` (socket ``/tmp/robocup``) or ``lola:PATH``."""
    if spec is None or spec == "sim":
        return SimBackend()
    if spec == "lola" or spec.startswith("lola:"):
        path = spec[len("lola:"):] if spec.startswith("lola:") else ""
        if spec.startswith("lola:") and not path:
            raise ValueError("--robot lola:PATH needs a socket path after 'lola:'")
        return LolaBackend(path)
    raise ValueError(f"--robot {spec!r}: unknown robot (allowed: {ROBOT_CHOICES})")


def configured(cfg: Config, backend) -> Config:
    """``cfg`` as it runs on ``backend``: every design retimed to its control period
    (:func:`zmpwalk.engine.period.retime`), then the backend's own design adjustments
    (``backend.design``: the estimator for the simulator's ideal sensors)."""
    from zmpwalk.engine.period import retime

    return backend.design(retime(cfg, backend.period(cfg)))
