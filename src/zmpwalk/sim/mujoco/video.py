"""Video of a simulated run: offscreen frames (``MujocoNao.render_frame``) to an MP4 via imageio."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["VideoWriter"]


class VideoWriter:
    """Write RGB frames to a video file (MP4 through imageio-ffmpeg).

    Use as a context manager; :meth:`capture` renders a robot every ``every`` control ticks
    (default: 4 ticks of 10 ms = 25 frames per second of simulated time).
    """

    def __init__(self, path: str | Path, fps: float = 25.0, every: int = 4,
                 size: tuple[int, int] = (640, 480)):
        if fps <= 0:
            raise ValueError(f"fps must be > 0, got {fps!r}")
        if every < 1:
            raise ValueError(f"every must be >= 1 control tick, got {every!r}")
        import imageio.v2 as imageio

        self.path = Path(path)
        self.every = int(every)
        self.size = size
        self.frames = 0
        self._ticks = 0
        self._writer = imageio.get_writer(str(self.path), fps=fps, macro_block_size=1)

    def add(self, frame: np.ndarray) -> None:
        """Append one (height, width, 3) uint8 frame."""
        self._writer.append_data(np.asarray(frame))
        self.frames += 1

    def capture(self, robot) -> None:
        """Call once per control tick: renders ``robot`` every ``every`` ticks."""
        if self._ticks % self.every == 0:
            self.add(robot.render_frame(*self.size))
        self._ticks += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
