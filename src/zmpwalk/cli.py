"""The ``zmpwalk`` command line: ``zmpwalk <command> [options]``.

Each subcommand lives in ``zmpwalk.commands.<name>`` and provides ``register(subparsers)``,
which adds its parser and sets ``func`` to a ``run(args) -> int``.

Exit status (:data:`EXIT_CODES`, also in ``--help`` and the README): what a user or the machine
did wrong is one line ``zmpwalk <command>: error: ...`` on stderr, never a traceback; a
traceback means a bug in zmpwalk (status 5).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import traceback
from collections.abc import Sequence

from zmpwalk import __version__
from zmpwalk.engine.harness import Interrupted, interrupts_handled
from zmpwalk.nao.interface import SimulationUnstable

COMMANDS = ("walk", "stand", "identify", "lola-sim", "sweep", "tune", "figures", "view", "bench",
            "config")

EXIT_CODES = {
    0: "done (also after a fall, unless --fail-on-fall)",
    1: "the robot fell (walk --fail-on-fall); some run of the campaign failed (sweep)",
    2: "bad input or usage (options, configuration); nothing was simulated",
    3: "the simulation became unstable (physics blow-up); the run is marked sim_unstable",
    4: "environment: output cannot be written (folder, disk full, closed stdout), "
    "renderer missing for --video, or --out holds another run (see --overwrite)",
    5: "internal error (a bug in zmpwalk: the traceback is printed, please report it)",
    6: "the robot's connection failed or was lost (--robot lola: LoLA's socket); the log and "
    "metrics so far are written",
    130: "interrupted by SIGINT (Ctrl-C); 143: by SIGTERM (the result so far is written)",
    141: "the output pipe was closed (e.g. | head); the run itself finished",
}
EXIT_TEXT = "exit status: " + "; ".join(f"{code} {text}" for code, text in EXIT_CODES.items())


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that keeps what it declares: ``declared`` (its actions, in order)
    and ``subcommands`` (the sub-parsers' action), for the generated command-line reference
    (:mod:`zmpwalk.cli_reference`). The commands' parsers are of this class too."""

    def __init__(self, *args, **kwargs):
        self.declared: list[argparse.Action] = []
        self.subcommands = None
        super().__init__(*args, **kwargs)

    def _add_action(self, action):
        self.declared.append(action)
        return super()._add_action(action)

    def add_subparsers(self, **kwargs):
        self.subcommands = super().add_subparsers(**kwargs)
        return self.subcommands


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="zmpwalk",
        description="Predictive ZMP control for dynamic walking of a simulated NAO "
        "(preview control and Laguerre LMPC, after Piperakis et al.).",
        epilog=EXIT_TEXT,
    )
    parser.add_argument("--version", action="version", version=f"zmpwalk {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"zmpwalk.commands.{name.replace('-', '_')}")
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    with interrupts_handled():
        try:
            return _main(argv)
        except KeyboardInterrupt as exc:  # also before a command ran, or while reporting
            code = exc.exit_code if isinstance(exc, Interrupted) else 130
            _say(f"zmpwalk: interrupted ({signal.Signals(code - 128).name})")
            return code


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    for arg in argv:  # argparse turns "--opt=--" into a list instead of refusing it
        if arg.startswith("--") and arg.endswith("=--"):
            _say(f"zmpwalk: error: argument {arg[:-3]}: expected a value, got '--'")
            return 2
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # usage errors (2), --help and --version (0)
        return exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    name = f"zmpwalk {args.command}"
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a full or closed stdout is an error of this command, not of exit
        return code
    except BrokenPipeError:  # output piped into e.g. `head`, which has exited: stop quietly
        _silence_stdout()
        return 141  # 128 + SIGPIPE, as a shell reports it
    except KeyboardInterrupt as exc:
        code = exc.exit_code if isinstance(exc, Interrupted) else 130
        _say(f"{name}: interrupted ({signal.Signals(code - 128).name})")
        return code
    except (ValueError, RecursionError) as exc:  # configuration and input: one clear line
        _say(f"{name}: error: {exc}")
        return 2
    except SimulationUnstable as exc:
        _say(f"{name}: error: {exc} (the run is marked sim_unstable, not a walk)")
        return 3
    except ConnectionError as exc:  # the robot's connection (LoLA's socket) failed or was lost
        _say(f"{name}: error: {exc}")
        return 6
    except OSError as exc:  # the machine: output not writable, disk full, no renderer
        _silence_stdout()
        _say(f"{name}: error: {_os_error(exc)}")
        return 4
    except ImportError as exc:  # an optional dependency is missing (mujoco: zmpwalk[sim])
        _say(f"{name}: error: {exc} (install it, e.g. pip install 'zmpwalk[sim]')")
        return 4
    except Exception:  # a bug of zmpwalk: the traceback is what a bug report needs
        traceback.print_exc()
        _say(f"{name}: internal error (a bug in zmpwalk; please report the traceback above)")
        return 5


def _os_error(exc: OSError) -> str:
    if exc.filename is not None and exc.strerror:
        return f"{exc.filename}: {exc.strerror}"
    if exc.strerror and not str(exc).startswith("--"):  # no file named: the output streams
        return f"cannot write the output ({exc.strerror})"
    return str(exc)


def _say(text: str) -> None:
    try:
        print(text, file=sys.stderr)
    except (OSError, ValueError):
        pass


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that Python's final flush at exit cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def entry_point() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
