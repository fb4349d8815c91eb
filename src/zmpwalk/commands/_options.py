"""Command-line options shared by ``zmpwalk walk`` and ``zmpwalk stand``."""

from __future__ import annotations

import argparse

from zmpwalk.config import Config, ConfigError, load_config

__all__ = [
    "add_push_option", "add_config_option", "add_output_options",
    "add_robot_option", "base_config", "parse_pushes",
    "EXIT_HELP",
]  # fmt: skip

EXIT_HELP = (
    "exit status: 0 done (also after a fall without --fail-on-fall); 1 fell (--fail-on-fall); "
    "2 bad input or usage; 3 simulation unstable (marked sim_unstable); 4 environment "
    "(output not writable, disk full, --out holds another run, renderer missing for --video); "
    "5 internal error; 6 robot connection lost (--robot lola); 130 interrupted by SIGINT, 143 "
    "by SIGTERM (the result so far is written, marked interrupted)."
)


def add_push_option(p: argparse.ArgumentParser) -> None:
    """``--push T,FX,FY,DURATION`` (repeatable) into ``args.push`` (a list of texts)."""
    p.add_argument(
        "--push",
        action="append",
        default=[],
        metavar="T,FX,FY,DURATION",
        help="push the torso with (FX, FY) N from T s for DURATION s (inf: constant); "
        "|FX|, |FY| <= 1000 N; repeatable",
    )


def add_output_options(p: argparse.ArgumentParser, command: str, files: str) -> None:
    """``--out DIR`` (default: a new ``runs/<command>-<date-time>``), ``--overwrite`` and
    ``--no-progress``."""
    where = f"default runs/{command}-<date-time>"
    p.add_argument(
        "--out", metavar="DIR",
        help=f"output folder ({where}); it must not hold another run's files ({files}): such a "
        "folder is refused unless --overwrite",
    )  # fmt: skip
    p.add_argument(
        "--overwrite", action="store_true",
        help="replace the run in --out: its files are removed first (other files stay)",
    )  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_config_option(p: argparse.ArgumentParser) -> None:
    """``--config FILE.toml`` into ``args.config``."""
    p.add_argument("--config", metavar="FILE.toml", help="configuration file")


def add_robot_option(p: argparse.ArgumentParser) -> None:
    """``--robot sim|lola[:PATH]`` into ``args.robot`` (:func:`zmpwalk.backends.parse_robot`)."""
    p.add_argument(
        "--robot",
        default="sim",
        metavar="sim|lola[:PATH]",
        help="the simulated NAO (default) or a NAO v6 through LoLA's socket PATH "
        "(default /tmp/robocup; zmpwalk lola-sim serves the simulator there); "
        "docs/guide/real-nao.md",
    )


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
    """``--push`` texts -> :class:`~zmpwalk.nao.disturbances.Push` objects.

    Raises ``ValueError`` naming the bad text."""
    from zmpwalk.nao.disturbances import parse_push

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
