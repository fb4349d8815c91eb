"""The robots a run can drive, chosen by name: one registry of backends.

:data:`BACKENDS` maps a name to the factory of its backend: ``sim`` (the MuJoCo NAO,
:mod:`zmpwalk.sim.mujoco`) and ``lola`` (a NAO v6 through LoLA's socket, :mod:`zmpwalk.lola`,
or the simulator served the same way by ``zmpwalk lola-sim``). :func:`parse_robot` reads the
``--robot`` option (``sim``, ``lola`` or ``lola:PATH``). Every command that runs a robot (walk,
stand, identify) gets its backend here and hands it to the run; the engine sees only the
backend's methods, never a backend module.

A backend says:

- ``period(cfg)``: its control period (the simulator's ``robot.control_dt``; LoLA's fixed
  12 ms); the run retimes every design to it (:func:`zmpwalk.engine.period.configured`);
- ``design(cfg)``: its own design adjustments of a retimed configuration;
- ``base_posture(cfg)``: the posture whose arms and head the walk keeps;
- ``prepare()``: import its modules (so that opening imports nothing);
- ``open(cfg, posture, pushes=(), viewer=False)``: the robot standing in ``posture`` (the
  simulator starts there; a real robot is blended there from its measured posture with the
  stiffness ramped up, :meth:`~zmpwalk.lola.robot.LolaRobot.stand_up`);
- ``can_push``, ``can_film``: whether pushes and a video exist on it;
- ``paced``: the robot's clock paces the loop (a real robot): the run's log is written by a
  thread of its own, never by the control loop;
  ``has_display()``: whether its live viewer can be shown.

Imports are lazy: the LoLA backend runs without ``mujoco``, and importing this package loads
no backend. It imports nothing of the engine either (the engine's run takes a backend, the
simulator by default).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence

import numpy as np

from zmpwalk.config import Config
from zmpwalk.config.lola import DEFAULT_SOCKET, PERIOD
from zmpwalk.nao.interface import Robot

__all__ = ["BACKENDS", "ROBOT_CHOICES", "SimBackend", "LolaBackend", "parse_robot"]

ROBOT_CHOICES = "sim, lola or lola:PATH"


def _crouch(cfg: Config) -> np.ndarray:
    from zmpwalk.nao.posture import crouch_posture

    return crouch_posture(cfg.model.com_height)


class SimBackend:
    """The MuJoCo NAO (``cfg.robot``, ``cfg.sensors``), at ``robot.control_dt``."""

    name = "sim"
    can_push = True
    can_film = True
    paced = False  # the loop runs as fast as it can: its log is written between ticks

    def period(self, cfg: Config) -> float:
        return cfg.robot.control_dt

    def design(self, cfg: Config) -> Config:
        """``cfg`` with the estimator designed for the simulated sensors' FSR delay where the
        sensors are ``ideal`` (no delay): ``estimation.fsr_delay_samples`` 0. Designed for the
        realistic profile's 5 samples, the delay filter and the repetitive correction are 50 ms
        off the ideal FSRs, and the correction's harmonics above ~5 Hz then grow (the 0.21 m/s
        walk fell after 17 steps). The realistic profile keeps the configured design (a
        mismatch there is the user's study)."""
        if cfg.sensors.profile != "ideal" or cfg.estimation.fsr_delay_samples == 0:
            return cfg
        return dataclasses.replace(
            cfg, estimation=dataclasses.replace(cfg.estimation, fsr_delay_samples=0)
        )

    def prepare(self) -> None:
        """Import the backend (``mujoco``), so that opening it imports nothing."""
        import zmpwalk.sim.mujoco.robot  # noqa: F401

    def base_posture(self, cfg: Config) -> np.ndarray:
        return _crouch(cfg)

    def has_display(self) -> bool:
        """Whether a display exists for the interactive viewer (X11 or Wayland)."""
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))

    def open(
        self, cfg: Config, posture: np.ndarray, pushes: Sequence = (), viewer: bool = False
    ) -> Robot:
        from zmpwalk.sim.mujoco.robot import MujocoNao

        return MujocoNao(cfg.robot, cfg.sensors, posture=posture, disturbances=pushes,
                         viewer=viewer)  # fmt: skip


class LolaBackend:
    """A NAO v6 through LoLA's socket at ``path`` (``cfg.lola``), at LoLA's 12 ms."""

    name = "lola"
    can_push = False
    can_film = False
    paced = True  # the robot's 12 ms frames pace the loop: no file I/O in it (a log thread)

    def __init__(self, path: str = ""):
        self.path = path or DEFAULT_SOCKET

    def period(self, cfg: Config) -> float:
        return PERIOD

    def design(self, cfg: Config) -> Config:
        """``cfg`` as configured: a real robot's FSR delay is what the estimator is told."""
        return cfg

    def prepare(self) -> None:
        """Import the backend (``msgpack``), so that opening it imports nothing."""
        import zmpwalk.lola.robot  # noqa: F401

    def base_posture(self, cfg: Config) -> np.ndarray:
        return _crouch(cfg)

    def has_display(self) -> bool:
        """No viewer: a real robot is watched in the room."""
        return False

    def open(
        self, cfg: Config, posture: np.ndarray, pushes: Sequence = (), viewer: bool = False
    ) -> Robot:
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


BACKENDS: dict[str, Callable[[str], SimBackend | LolaBackend]] = {
    "sim": lambda where: SimBackend(),
    "lola": LolaBackend,
}
"""Backend name -> factory of the backend (its argument: the text after ``NAME:``)."""


def parse_robot(spec: str | None) -> SimBackend | LolaBackend:
    """``sim`` (default), ``lola`` (socket ``/tmp/robocup``) or ``lola:PATH``."""
    spec = "sim" if spec is None else spec
    name, colon, where = spec.partition(":")
    if name not in BACKENDS or (name == "sim" and colon):
        raise ValueError(f"--robot {spec!r}: unknown robot (allowed: {ROBOT_CHOICES})")
    if colon and not where:
        raise ValueError(f"--robot {name}:PATH needs a socket path after '{name}:'")
    return BACKENDS[name](where)
