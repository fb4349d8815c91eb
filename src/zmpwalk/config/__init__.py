"""The whole configuration of zmpwalk, loadable from a TOML file.

Each concept owns its section (``zmpwalk.<package>.config``); :class:`Config` composes them.
The sections of the layers that take the whole configuration live in this package, so that the
root imports nothing above it and no backend: :mod:`zmpwalk.config.engine` (``[engine]``, the
walk engine), :mod:`zmpwalk.config.sim` (``[robot]`` and ``[sensors]``, the simulated NAO's) and
:mod:`zmpwalk.config.lola` (``[lola]``, the real NAO's). They are plain sections (nothing of
``mujoco`` or of a socket): each backend reads its own, and its own control period
(:mod:`zmpwalk.backends`).
A TOML file holds the same tables (``[model]``, ``[preview]``, ``[lmpc]``, ...); keys it omits
keep the paper's defaults, unknown keys and out-of-range values raise :class:`ConfigError`
naming the key and what is allowed.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from zmpwalk.balance.config import BalanceConfig, RepetitiveConfig, StiffnessConfig
from zmpwalk.config.engine import EngineConfig
from zmpwalk.config.lola import LolaConfig
from zmpwalk.config.sim import RobotConfig, SensorConfig
from zmpwalk.control.config import LMPCConfig, PreviewConfig
from zmpwalk.estimation.config import EstimationConfig
from zmpwalk.gait.config import GaitConfig
from zmpwalk.identify.config import IdentifyConfig
from zmpwalk.model.config import ModelConfig, PlantConfig
from zmpwalk.settings import ConfigError, from_mapping, section, to_mapping

__all__ = ["Config", "ConfigError", "load_config", "config_from_mapping", "config_to_mapping"]

MAX_CONFIG_BYTES = 1 << 20  # a configuration is a few kB


@section
class Config:
    """All tunables, with the paper's defaults."""

    model: ModelConfig = dataclasses.field(default_factory=ModelConfig)
    plant: PlantConfig = dataclasses.field(default_factory=PlantConfig)
    preview: PreviewConfig = dataclasses.field(default_factory=PreviewConfig)
    lmpc: LMPCConfig = dataclasses.field(default_factory=LMPCConfig)
    estimation: EstimationConfig = dataclasses.field(default_factory=EstimationConfig)
    gait: GaitConfig = dataclasses.field(default_factory=GaitConfig)
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    sensors: SensorConfig = dataclasses.field(default_factory=SensorConfig)
    engine: EngineConfig = dataclasses.field(default_factory=EngineConfig)
    balance: BalanceConfig = dataclasses.field(default_factory=BalanceConfig)
    repetitive: RepetitiveConfig = dataclasses.field(default_factory=RepetitiveConfig)
    stiffness: StiffnessConfig = dataclasses.field(default_factory=StiffnessConfig)
    lola: LolaConfig = dataclasses.field(default_factory=LolaConfig)
    identify: IdentifyConfig = dataclasses.field(default_factory=IdentifyConfig)

    def __post_init__(self) -> None:
        """Checks across sections: each physical quantity has one owner, and what depends on
        it must agree with it."""
        if abs(self.model.ts - self.robot.control_dt) > 1e-12:
            raise ConfigError(
                f"model.ts = {self.model.ts!r} s must equal robot.control_dt = "
                f"{self.robot.control_dt!r} s: every controller and estimator is designed for "
                "the period the robot runs at (set both)"
            )


def config_from_mapping(data: Mapping[str, Any]) -> Config:
    """Build a :class:`Config` from nested tables; missing keys keep their defaults."""
    return from_mapping(Config, data)


def load_config(path: str | Path) -> Config:
    """Read a TOML file into a :class:`Config` (raises :class:`ConfigError` on bad content)."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_CONFIG_BYTES + 1)  # bounded: /dev/zero must not hang the CLI
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {path}") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a folder, not a TOML file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_CONFIG_BYTES} bytes, not a configuration")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: not a UTF-8 text file (byte {exc.start}: {exc.reason}); TOML files are "
            "UTF-8 (a binary or UTF-16 file cannot be read)"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    except RecursionError:
        raise ConfigError(f"{path}: not a configuration (nested too deeply)") from None
    return config_from_mapping(data)


def config_to_mapping(cfg: Config) -> dict[str, Any]:
    """Plain nested dictionary of a configuration (for metrics.json and `zmpwalk config`)."""
    return to_mapping(cfg)
