"""The ``zmpwalk`` command line: ``zmpwalk <command> [options]``.

Each subcommand lives in ``zmpwalk.commands.<name>`` and provides ``register(subparsers)``,
which adds its parser and sets ``func`` to a ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from zmpwalk import __version__

COMMANDS = ("walk", "stand", "sweep", "figures", "bench", "config")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="zmpwalk",
        description="Predictive ZMP control for dynamic walking of a simulated NAO "
        "(preview control and Laguerre LMPC, after Piperakis et al.).",
    )
    parser.add_argument("--version", action="version", version=f"zmpwalk {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"zmpwalk.commands.{name}")
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # configuration and input errors: one clear line, no traceback
        print(f"zmpwalk {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"zmpwalk {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`, which has exited: stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python flushes stdout again at exit
        return 141  # 128 + SIGPIPE, as a shell reports it


def entry_point() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
