"""What the walk and stand harnesses share: results as JSON, the run folder, signals, progress.

- :func:`to_json` / :func:`push_record`: a run's results as JSON (numpy numbers as Python ones,
  NaN/inf as ``null``), a push in the one format both harnesses write;
- :func:`write_json_atomic` / :func:`atomic_path`: results written to a temporary name in the
  same folder and renamed, so a reader (or a full disk) never sees a half-written file;
- :func:`claim_run_dir`: a run folder is never silently mixed: a folder that holds another
  run's files is refused, unless ``overwrite`` (which removes those files first);
- :class:`Interrupted` and :func:`interrupts_handled`: SIGINT and SIGTERM both end a run the
  same way (an exception, so the harness writes a complete result marked ``interrupted``);
  :func:`signals_deferred` holds them back while a result is being written;
- :class:`ProgressBar`: a tqdm bar on a stream that never stops the run: if the stream fails
  (a closed pipe, a full disk), one warning goes to ``sys.stderr`` (if it can) and the bar is
  switched off.

Outcomes of a run (``metrics.json`` ``"outcome"``): :data:`OUTCOMES`.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import sys
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TextIO

import numpy as np

from zmpwalk.nao.interface import SimulationUnstable

__all__ = [
    "OUTCOMES", "to_json", "push_record", "write_json_atomic", "atomic_path", "claim_run_dir",
    "make_out_dir",
    "RunDirError", "Interrupted", "interrupts_handled", "signals_deferred", "ProgressBar",
    "OptionalVideo", "warn", "outcome_of",
]  # fmt: skip

OUTCOMES = ("completed", "fell", "interrupted", "sim_unstable", "error")

# every file a walk or a stand may leave in its folder (what --overwrite removes)
RUN_FILES = (
    "metrics.json", "log.csv", "zmp_x.png", "zmp_y.png", "bias.png", "walk.mp4",
    "sensors.csv", "cop.png", "stand.mp4", "MUJOCO_LOG.TXT",
)  # fmt: skip


class RunDirError(OSError):
    """The output folder cannot be used (holds another run, is a file, cannot be created)."""


class Interrupted(KeyboardInterrupt):
    """The run was asked to stop by a signal (SIGINT: Ctrl-C, or SIGTERM: ``kill``, ``timeout``).

    A :class:`KeyboardInterrupt`, so code that handles Ctrl-C handles both; ``signum`` tells
    which, ``exit_code`` is the shell's ``128 + signum`` (130, 143).
    """

    def __init__(self, signum: int = signal.SIGINT):
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


_UMASK = os.umask(0o022)
os.umask(_UMASK)  # the process's umask (read by setting it; restored at once)

_deferred: list[int] | None = None  # signals received while a result is being written


def _raise_interrupted(signum, frame) -> None:
    if _deferred is not None:
        _deferred.append(signum)
        return
    raise Interrupted(signum)


@contextlib.contextmanager
def interrupts_handled() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupted` inside the block (main thread only; a
    no-op elsewhere); the previous handlers are restored after it."""
    try:
        old = {s: signal.signal(s, _raise_interrupted) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


class signals_deferred:  # noqa: N801 - used like a function: ``with signals_deferred():``
    """Hold SIGINT/SIGTERM back inside the block (a result is being written, a tick's record is
    being logged); the first signal received is raised as :class:`Interrupted` after the block.
    Nests; a class, not a generator, because the walk loop enters it every tick."""

    __slots__ = ("_outer",)

    def __enter__(self) -> list[int]:
        global _deferred
        self._outer = _deferred
        if _deferred is None:
            _deferred = []
        return _deferred

    def __exit__(self, *exc) -> None:
        global _deferred
        pending = _deferred
        _deferred = self._outer
        if self._outer is None and pending and exc[0] is None:
            raise Interrupted(pending[0])
        if self._outer is None and pending and isinstance(exc[1], Exception):
            raise Interrupted(pending[0]) from exc[1]


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed to ``path`` when the block ends
    without an exception, removed otherwise (``path`` is then left as it was)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes it private; a result is an ordinary file
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_json_atomic(path: Path, value) -> None:
    """``value`` (through :func:`to_json`) as indented JSON to ``path``, atomically and with
    signals held back: ``path`` is either the complete new file or untouched."""
    text = json.dumps(to_json(value), indent=2, allow_nan=False) + "\n"
    with signals_deferred(), atomic_path(path) as tmp:
        with open(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())


def make_out_dir(out: str | Path) -> Path:
    """The output folder ``out``, created if missing (:class:`RunDirError` naming ``--out`` if it
    is a file or cannot be created)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out {str(out)!r} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunDirError(
            f"--out {str(out)!r}: cannot create the folder ({_reason(exc)})"
        ) from None
    return out


def claim_run_dir(out: Path, overwrite: bool, files: Iterable[str] = RUN_FILES) -> Path:
    """Make ``out`` the folder of a new run: created if missing; refused (:class:`RunDirError`)
    if it holds another run's files (``files``) unless ``overwrite``, which removes them first
    (and nothing else: files that are not a run's stay; the temporary files of a write that a
    killed run left are removed too)."""
    out = make_out_dir(out)
    files = tuple(files)
    # temporary files of an atomic write cut by SIGKILL (atomic_path): debris, never a result
    debris = [p.name for p in out.glob(".*.tmp") if any(p.name.startswith(f".{n}.") for n in files)]
    old = sorted(name for name in files if (out / name).exists())
    if old and not overwrite:
        raise RunDirError(
            f"--out {str(out)!r} holds another run ({', '.join(old)}); choose another folder "
            "or add --overwrite to replace that run"
        )
    for name in [*old, *debris]:
        try:
            (out / name).unlink()
        except OSError as exc:
            raise RunDirError(
                f"--out {str(out)!r}: cannot remove {name} ({_reason(exc)})"
            ) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise RunDirError(f"--out {str(out)!r}: the folder is not writable")
    return out


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def push_record(p) -> dict:
    """A :class:`~zmpwalk.nao.disturbances.Push` as JSON (walk and stand metrics)."""
    return {
        "start_s": p.start,
        "duration_s": p.duration if math.isfinite(p.duration) else "inf",
        "force_n": list(p.force),
    }


def to_json(value):
    """``value`` with numpy scalars/arrays as Python numbers/lists and NaN/inf as None."""
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def outcome_of(error: BaseException | None, fell: bool) -> str:
    """The outcome (:data:`OUTCOMES`) of a run that ended by ``error`` (None: by itself)."""
    if isinstance(error, KeyboardInterrupt):
        return "interrupted"
    if isinstance(error, SimulationUnstable):
        return "sim_unstable"
    if error is not None:
        return "error"
    return "fell" if fell else "completed"


def warn(stream: TextIO, text: str) -> None:
    """``warning: text`` on ``stream``; a stream that cannot be written is ignored (a warning
    must never stop a run)."""
    try:
        print(f"warning: {text}", file=stream)
    except (OSError, ValueError):
        pass


class OptionalVideo:
    """An MP4 of the run that may fail without failing the run (no renderer, no encoder).

    ``OptionalVideo(path, stream, enabled)``; ``capture(robot)`` every tick, ``close()`` at the
    end. The writer is the robot's (:meth:`~zmpwalk.nao.interface.Robot.video_writer`), opened
    at the first capture. On the first failure: one warning on ``stream``, the partial file
    removed, ``error`` set to the reason; later calls do nothing.
    """

    def __init__(self, path: Path, stream: TextIO, enabled: bool = True):
        self.path = Path(path)
        self.stream = stream
        self.enabled = enabled
        self.error: str | None = None
        self._writer = None

    def _open(self, robot) -> None:
        self._writer = robot.video_writer(self.path)

    def _guard(self, action, *args) -> None:
        try:
            action(*args)
        except Exception as exc:  # noqa: BLE001 - the video is optional: say why, go on
            writer, self._writer = self._writer, None
            self.error = f"{type(exc).__name__}: {exc}"
            if writer is not None:
                with contextlib.suppress(Exception):
                    writer.close()
            with contextlib.suppress(OSError):
                self.path.unlink()
            warn(self.stream, f"no video ({self.error}); the run goes on without it")

    @property
    def active(self) -> bool:
        return self._writer is not None

    def capture(self, robot) -> None:
        if self._writer is None and self.enabled and self.error is None:
            self._guard(self._open, robot)
        if self._writer is not None:
            self._guard(self._writer.capture, robot)

    def close(self) -> None:
        writer, self._writer = self._writer, None
        if writer is not None:
            self._writer = writer
            self._guard(writer.close)
            self._writer = None


class ProgressBar:
    """``ProgressBar(total, label, stream, enabled)``; ``update(done, note)``, ``close(note)``.

    A tqdm bar (redrawn at most every 0.1 s on a terminal, every 10 s into a file or pipe).
    Writing to ``stream`` may fail (``OSError``, ``ValueError`` of a closed file): the bar then
    turns itself off after one warning, and the run goes on.
    """

    def __init__(self, total: int, label: str, stream: TextIO, enabled: bool = True):
        self.stream = stream
        self.done = 0
        self._bar = None
        if not enabled:
            return
        tty = bool(getattr(stream, "isatty", lambda: False)())
        self._guard(lambda: self._open(total, label, tty))

    def _open(self, total: int, label: str, tty: bool) -> None:
        from tqdm import tqdm

        self._bar = tqdm(
            total=max(int(total), 1), desc=label, file=self.stream, unit="tick",
            mininterval=0.1 if tty else 10.0, dynamic_ncols=tty, leave=True,
        )  # fmt: skip

    def _guard(self, action) -> None:
        try:
            action()
        except (OSError, ValueError) as exc:
            bar, self._bar = self._bar, None
            if bar is not None:
                bar.disable = True  # tqdm must not write again (e.g. from its own close at exit)
            try:
                print(f"warning: progress bar switched off ({exc}); the run goes on",
                      file=sys.stderr)  # fmt: skip
            except (OSError, ValueError):
                pass

    def update(self, done: int, note: str = "") -> None:
        bar = self._bar
        if bar is None:
            return

        def advance() -> None:
            if note:
                bar.set_postfix_str(note, refresh=False)
            bar.update(done - self.done)

        self._guard(advance)
        self.done = done

    def close(self, note: str = "") -> None:
        bar = self._bar
        if bar is None:
            return

        def finish() -> None:
            if note:
                bar.set_postfix_str(note, refresh=False)
            bar.close()

        self._guard(finish)
        self._bar = None
