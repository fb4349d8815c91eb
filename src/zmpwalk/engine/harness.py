"""What the walk and stand harnesses share: JSON of results and pushes, the progress bar.

- :func:`to_json` / :func:`push_record`: a run's results as JSON (numpy numbers as Python ones,
  NaN/inf as ``null``), a push in the one format both harnesses write;
- :class:`ProgressBar`: a tqdm bar on a stream that never stops the run: if the stream fails
  (a closed pipe, a full disk), one warning goes to ``sys.stderr`` (if it can) and the bar is
  switched off.
"""

from __future__ import annotations

import math
import sys
from typing import TextIO

import numpy as np

__all__ = ["to_json", "push_record", "ProgressBar"]


def push_record(p) -> dict:
    """A :class:`~zmpwalk.sim.mujoco.disturbances.Push` as JSON (walk and stand metrics)."""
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
