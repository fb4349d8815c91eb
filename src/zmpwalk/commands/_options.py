"""Command-line options shared by ``zmpwalk walk`` and ``zmpwalk stand``."""

from __future__ import annotations

import argparse

from zmpwalk.config import Config, ConfigError, load_config

__all__ = ["add_push_option", "add_config_option", "base_config", "parse_pushes"]


def add_push_option(p: argparse.ArgumentParser) -> None:
    """``--push T,FX,FY,DURATION`` (repeatable) into ``args.push`` (a list of texts)."""
    p.add_argument(
        "--push",
        action="append",
        default=[],
        metavar="T,FX,FY,DURATION",
        help="push the torso with (FX, FY) N from T s for DURATION s (inf: constant); repeatable",
    )


def add_config_option(p: argparse.ArgumentParser) -> None:
    """``--config FILE.toml`` into ``args.config``."""
    p.add_argument("--config", metavar="FILE.toml", help="configuration file")


def base_config(path: str | None) -> Config:
    """The defaults, or ``path``'s configuration; a ``ConfigError`` names the file and key."""
    if not path:
        return Config()
    try:
        return load_config(path)
    except ConfigError as exc:
        text = str(exc)
        raise ConfigError(text if path in text else f"{path}: {text}") from None


def parse_pushes(texts) -> list:
    """``--push`` texts -> :class:`~zmpwalk.sim.mujoco.disturbances.Push` objects.

    Raises ``ValueError`` naming the bad text."""
    from zmpwalk.sim.mujoco.disturbances import parse_push

    pushes = []
    for text in texts:
        try:
            pushes.append(parse_push(text))
        except ValueError as exc:
            message = str(exc)
            if "--push" not in message:
                message = f"--push {text!r}: {message}"
            raise ValueError(message) from None
    return pushes
