"""The walking envelope: which step timing a walk needs for the commands it will get.

The default timing (``single_support_s`` 0.30 s + ``double_support_s`` 0.06 s) reaches, within
NAO's step limits, 0.22 m/s forward, 0.10 m/s backward, 0.083 m/s sideways and 0.45 rad/s
turning (``max_turn_rate``: what the default walk survives). Faster commands need quicker
steps: the *fast gait* (``fast_single_support_s`` 0.18 s + ``fast_double_support_s`` 0.04 s,
feet up to ``fast_max_feet_separation`` 0.18 m apart and ``fast_max_step_theta`` 0.45 rad)
reaches the envelope caps (``max_speed_x`` 0.30, ``max_speed_x_backward`` 0.10, ``max_speed_y``
0.15 m/s, ``max_turn`` 1.0 rad/s), which are what the simulated NAO was measured to walk
(docs/design/walking.md). The timing is chosen once per walk, before it starts, from the commands
known then (a schedule, a target, the command line): a walk whose commands fit the default timing
walks on it; a walk that may get any command (a keyboard, ``live=True``) takes the fast gait.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence

from zmpwalk.gait.config import GaitConfig
from zmpwalk.gait.footsteps import CommandClip, clip_command, command_limits

__all__ = ["fast_gait", "budget", "fits", "gait_for_commands", "envelope_clip"]


def fast_gait(cfg: GaitConfig) -> GaitConfig:
    """``cfg`` with the fast gait's timing and step limits."""
    return dataclasses.replace(
        cfg,
        single_support_s=cfg.fast_single_support_s,
        double_support_s=cfg.fast_double_support_s,
        max_feet_separation=max(cfg.fast_max_feet_separation, cfg.feet_separation),
        max_step_theta=cfg.fast_max_step_theta,
        max_turn_rate=cfg.max_turn,  # measured on the fast gait: 1.0 rad/s walks 3/3 seeds
        anchored=cfg.fast_anchored,
    )


def budget(cfg: GaitConfig, command: Sequence[float]) -> float:
    """How much of ``cfg``'s envelope ``command = (vx, vy, wz)`` takes:
    ``|vx| / vx_lim + |vy| / vy_max + |wz| / wz_max`` (``vx_lim`` the forward or backward
    limit of :func:`~zmpwalk.gait.footsteps.command_limits`); 1 on the envelope's edge."""
    lim = command_limits(cfg)
    vx, vy, wz = (float(c) for c in command)
    return (abs(vx) / (lim["vx_max"] if vx >= 0 else -lim["vx_min"]) + abs(vy) / lim["vy_max"]
            + abs(wz) / lim["wz_max"])  # fmt: skip


def fits(cfg: GaitConfig, command: Sequence[float], tol: float = 1e-9) -> bool:
    """Whether ``command = (vx, vy, wz)`` is within the envelope of ``cfg``'s timing (its
    :func:`budget` at most 1)."""
    return budget(cfg, command) <= 1.0 + tol


def gait_for_commands(
    cfg: GaitConfig, commands: Iterable[Sequence[float]], live: bool = False
) -> GaitConfig:
    """The gait to walk ``commands`` with: ``cfg`` if they all fit its envelope (and the walk
    is not ``live``), else :func:`fast_gait` (beyond which commands are clipped)."""
    if live or not all(fits(cfg, c) for c in commands):
        return fast_gait(cfg)
    return cfg


def envelope_clip(vx: float, vy: float, wz: float, cfg: GaitConfig) -> CommandClip:
    """A command clipped to the envelope of ``cfg``'s gait: scaled, its direction kept, into
    the budget ``|vx| / vx_lim + |vy| / vy_max + |wz| / wz_max <= 1`` (:func:`budget`), as
    RoboCup walks share one step size between the axes; the single-axis walks of the envelope
    are on its edge. The clip is monotone: along one direction a larger request never gives a
    smaller command. Reported as clipped axes the ones that changed, and ``"budget"`` when
    more than one axis shares the cut."""
    requested = clip_command(vx, vy, wz, cfg).requested  # finite, or a ValueError naming it
    share = budget(cfg, requested)
    if share <= 1.0 + 1e-9:
        return CommandClip(requested, requested, ())
    applied = tuple(v / share for v in requested)
    axes = tuple(n for n, r, a in zip(("vx", "vy", "wz"), requested, applied, strict=True)
                 if abs(r - a) > 1e-9)  # fmt: skip
    if len(axes) > 1:
        axes = (*axes, "budget")
    return CommandClip(requested, applied, axes)
