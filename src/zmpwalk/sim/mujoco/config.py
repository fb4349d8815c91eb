"""The simulated NAO's sections ``[robot]`` and ``[sensors]``: defined in the backend-free
:mod:`zmpwalk.config.sim` (the root configuration loads without ``mujoco``), named here too."""

from zmpwalk.config.sim import RobotConfig, SensorConfig

__all__ = ["RobotConfig", "SensorConfig"]
