"""Lazy public names of a package (PEP 562): ``from zmpwalk.control import X`` imports only
the module that defines ``X``."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping


def lazy_exports(package: str, exports: Mapping[str, str]) -> tuple[list[str], Callable]:
    """``(__all__, __getattr__)`` for ``package`` whose public names live in ``exports``
    (name -> defining module)."""

    def __getattr__(name: str):
        if name in exports:
            return getattr(importlib.import_module(exports[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return sorted(exports), __getattr__
