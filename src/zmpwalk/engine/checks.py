"""Design checks of a configuration before anything is simulated, with the key to blame.

Every value of a :class:`~zmpwalk.config.Config` is range-checked on its own; some combinations
still admit no design (a Riccati equation without a finite solution, an unstable closed loop or
observer, a CoM height the legs cannot stand at). :func:`check_design` builds what the walk
engine builds from the configuration alone (the controller, the estimator chain, the standing
posture) and turns a failure into a :class:`~zmpwalk.config.ConfigError` that names the key
responsible: each changed key of the failing part is put back to its default in turn, and the
one whose default makes the design succeed is named (all the changed keys if none does alone).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from zmpwalk.config import Config, ConfigError

__all__ = ["check_design"]


def _controller(cfg: Config) -> None:
    from zmpwalk.engine.controllers import build_controller
    from zmpwalk.model.cart_table import CartTable

    build_controller(cfg.engine.controller, CartTable.from_config(cfg.model), cfg)


def _estimator(cfg: Config) -> None:
    from zmpwalk.estimation.observer import EstimatorChain
    from zmpwalk.model.cart_table import CartTable

    EstimatorChain(CartTable.from_config(cfg.model), cfg.estimation)


def _stance(cfg: Config) -> None:
    from zmpwalk.engine.walk import standing_posture
    from zmpwalk.nao.posture import crouch_posture

    standing_posture(cfg, crouch_posture(cfg.model.com_height))


def _controller_sections(cfg: Config) -> tuple[str, ...]:
    own = "preview" if cfg.engine.controller == "preview" else "lmpc"
    return (own, "model", "engine")


# part -> (build, sections whose keys it reads)
_PARTS: dict[str, tuple[Callable[[Config], None], Callable[[Config], tuple[str, ...]]]] = {
    "controller": (_controller, _controller_sections),
    "estimator": (_estimator, lambda cfg: ("estimation", "model")),
    "standing posture": (_stance, lambda cfg: ("model", "gait", "engine")),
}


def _changed_keys(cfg: Config, sections: tuple[str, ...]) -> list[tuple[str, str]]:
    default = Config()
    keys = []
    for name in sections:
        ours, theirs = getattr(cfg, name), getattr(default, name)
        for f in dataclasses.fields(ours):
            if getattr(ours, f.name) != getattr(theirs, f.name):
                keys.append((name, f.name))
    return keys


def _with_default(cfg: Config, section: str, key: str) -> Config:
    value = getattr(getattr(Config(), section), key)
    part = dataclasses.replace(getattr(cfg, section), **{key: value})
    return dataclasses.replace(cfg, **{section: part})


def _fails(build, cfg: Config) -> bool:
    try:
        build(cfg)
    except (ValueError, ArithmeticError):
        return True
    return False


def check_design(cfg: Config) -> None:
    """Raise :class:`~zmpwalk.config.ConfigError` naming the key if ``cfg`` admits no walk
    design (see the module docstring); return quietly otherwise."""
    for part, (build, sections) in _PARTS.items():
        try:
            build(cfg)
        except (ValueError, ArithmeticError) as exc:
            reason = str(exc) or type(exc).__name__
            changed = _changed_keys(cfg, sections(cfg))
            culprits = [
                (s, k) for s, k in changed if not _fails(build, _with_default(cfg, s, k))
            ]
            blamed = culprits[:1] or changed
            if not blamed:
                raise ConfigError(f"the {part} cannot be built: {reason}") from None
            names = ", ".join(
                f"{s}.{k} = {getattr(getattr(cfg, s), k)!r}" for s, k in blamed
            )
            default = ""
            if culprits:
                s, k = culprits[0]
                default = f"; the default {getattr(getattr(Config(), s), k)!r} works"
            raise ConfigError(f"{names}: the {part} cannot be built ({reason}){default}") from None
