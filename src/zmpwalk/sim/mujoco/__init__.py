"""The simulated NAO: a MuJoCo backend of :class:`zmpwalk.nao.interface.Robot`.

- :mod:`zmpwalk.sim.mujoco.robot`: :class:`MujocoNao`, the backend (physics, servos, truths).
- :mod:`zmpwalk.sim.mujoco.mjcf`: the MJCF model generated from the NAO description.
- :mod:`zmpwalk.sim.mujoco.sensors`: the sensor model (FSR delay, noise, per-foot bias).
- pushes on the torso are :mod:`zmpwalk.nao.disturbances` (backend-free).
- :mod:`zmpwalk.sim.mujoco.video`: MP4 recording.
- the ``[robot]`` and ``[sensors]`` sections are :mod:`zmpwalk.config.sim` (backend-free).

This is the only package that imports ``mujoco`` (install it with ``pip install zmpwalk[sim]``)
and the only place that touches ``MUJOCO_GL``: importing it selects MuJoCo's headless EGL
renderer when no display is available and ``MUJOCO_GL`` is unset (MuJoCo reads the variable once,
at ``import mujoco``, and every module here imports ``mujoco`` after this package).
"""

import os as _os

_HAS_DISPLAY = _os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")
if not (_os.environ.get("MUJOCO_GL") or _HAS_DISPLAY):
    _os.environ["MUJOCO_GL"] = "egl"


def require_mujoco():
    """The ``mujoco`` module, or an ``ImportError`` that says how to install it."""
    try:
        import mujoco
    except ImportError as exc:
        raise ImportError(
            "the simulated NAO needs MuJoCo, which is not installed: pip install 'zmpwalk[sim]'"
        ) from exc
    return mujoco
