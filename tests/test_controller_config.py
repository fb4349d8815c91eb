"""Every key of the controllers' config sections reaches the controller the engine builds.

The engine builds its controller with ``zmpwalk.engine.controllers.build_controller`` from the
whole ``Config``; each key of ``[preview]`` / ``[lmpc]`` is perturbed in turn and the built
controller must differ in what that key sets (a key dropped on the way, as the penalty keys once
were, fails here). The penalty keys are also checked by behaviour: a QP iteration cap taken
through the engine's path changes the iteration count of an active QP.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from zmpwalk.config import Config
from zmpwalk.control.config import LMPCConfig, PreviewConfig
from zmpwalk.engine.controllers import build_controller
from zmpwalk.gait.plan import ReferenceWindow
from zmpwalk.model.cart_table import CartTable

MODEL = CartTable()


def _perturbed(value):
    """A different valid value of the same type."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value - 10 if value > 20 else value + 1
    if isinstance(value, float):
        return value * 0.9 if value else 0.1
    if isinstance(value, tuple):
        return tuple(_perturbed(v) for v in value)
    raise TypeError(value)


def _fingerprint(adapter) -> dict:
    """What the config sets in a built controller, read from its public design attributes."""
    out = {}
    if adapter.name == "preview":
        c = adapter.controllers[0]
        out.update(horizon=c.horizon, gx=tuple(c.gx), gi=float(c.gi), aux_gain=adapter.aux_gain)
        out["inverse"] = None if adapter.inverse is None else tuple(adapter.inverse[0].poles)
    elif adapter.name == "lmpc":
        c = adapter.controllers[0]
        out.update(horizon=c.horizon, n=c.n, alpha=c.alpha, r=c.r)
    else:
        c = adapter.controller
        out.update(horizon=c.horizon, n=c.n, alpha=c.alpha, r=c.r, foot_size=c.foot_size)
        out["solver"] = c.solver_name
        out["penalty"] = (getattr(c.solver, "tol", None), getattr(c.solver, "max_iter", None))
    return out


def _cases():
    for name, section, cls, base in (
        ("preview", "preview", PreviewConfig, {}),
        ("lmpc", "lmpc", LMPCConfig, {}),
        ("lmpc-constrained", "lmpc", LMPCConfig, {"solver": "penalty"}),
    ):
        for field in dataclasses.fields(cls):
            if name == "lmpc" and field.name in ("solver", "foot_size", "penalty_tol",
                                                  "penalty_max_iter"):
                continue  # keys of the constrained LMPC only
            yield pytest.param(name, section, cls, base, field.name, id=f"{name}-{field.name}")


@pytest.mark.parametrize("name, section, cls, base, key", list(_cases()))
def test_every_key_reaches_the_controller(name, section, cls, base, key):
    base_section = cls(**base)
    value = getattr(base_section, key)
    new = "exact" if key == "solver" else _perturbed(value)
    cfg_a = Config(**{section: base_section})
    cfg_b = Config(**{section: dataclasses.replace(base_section, **{key: new})})
    a = _fingerprint(build_controller(name, MODEL, cfg_a))
    b = _fingerprint(build_controller(name, MODEL, cfg_b))
    assert a != b, f"{section}.{key} = {new!r} did not change the {name} controller"


def _active_window(horizon: int) -> ReferenceWindow:
    z = np.zeros(horizon)
    return ReferenceWindow(
        zmp_x=z, zmp_y=z, theta=z, cos_theta=np.ones(horizon), sin_theta=z, center_x=z,
        center_y=z, phase=np.zeros(horizon, dtype=np.int8), k0=0, sole_length=0.157,
        sole_width=0.088,
    )  # fmt: skip


def _penalty_qp(cap: int) -> dict:
    cfg = Config(lmpc=LMPCConfig(solver="penalty", penalty_max_iter=cap))
    ctrl = build_controller("lmpc-constrained", MODEL, cfg)
    x = np.array([[0.0, 1.2, 0.0], [0.0, -1.0, 0.0]])  # a hard shove: the ZMP bounds are active
    ctrl.step(x, _active_window(ctrl.length), np.zeros(2))
    return ctrl.info()


def test_penalty_keys_change_the_qp_through_the_engine_path():
    capped, free = _penalty_qp(3), _penalty_qp(100000)
    assert capped["qp_active"] > 0 and free["qp_active"] > 0
    assert (capped["qp_status"], capped["qp_iterations"]) != (
        free["qp_status"], free["qp_iterations"]
    )
