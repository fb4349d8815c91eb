"""Video of a simulated run: offscreen frames (``MujocoNao.render_frame``) to an MP4 via imageio."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["VideoWriter", "TorsoCamera"]


class TorsoCamera:
    """Offscreen frames of a MuJoCo model from a free camera following a body (the torso)."""

    def __init__(self, model, data, body: int):
        self.model, self.data, self.body = model, data, int(body)
        self._renderer = None
        self._camera = None

    def render(self, width: int = 640, height: int = 480) -> np.ndarray:
        """An RGB image (height, width, 3); a new size re-creates the renderer."""
        import mujoco

        if not (0 < width <= 1280 and 0 < height <= 720):
            raise ValueError(f"frame size must be within 1280x720, got {width}x{height}")
        r = self._renderer
        if r is None or r.width != width or r.height != height:
            self.close()
            try:
                self._renderer = r = mujoco.Renderer(self.model, height=height, width=width)
            except Exception as exc:  # noqa: BLE001 - no OpenGL context: say how to get one
                raise RuntimeError(
                    f"MuJoCo cannot render offscreen (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}: "
                    f"{exc}); headless rendering needs MUJOCO_GL=egl set before mujoco is imported"
                ) from exc
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.distance, cam.azimuth, cam.elevation = 1.1, 135.0, -15.0
            self._camera = cam
        torso = self.data.xpos[self.body]
        self._camera.lookat[:] = (torso[0], torso[1], 0.2)
        r.update_scene(self.data, camera=self._camera)
        return r.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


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
