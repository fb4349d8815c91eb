"""The balance layer: closes the loop between the planned CoM and the joint targets.

:mod:`zmpwalk.balance.design` holds the design maths (pure functions, equations B1-B5 of
docs/design/balance.md),
:class:`~zmpwalk.balance.layer.BalanceLayer` the small stateful part the walk engine calls once
per tick, :class:`~zmpwalk.balance.config.BalanceConfig` its ``[balance]`` section.
"""

from zmpwalk.balance.config import BalanceConfig
from zmpwalk.balance.layer import BalanceLayer

__all__ = ["BalanceConfig", "BalanceLayer"]
