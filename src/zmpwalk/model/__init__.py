"""Models of the walking robot's horizontal dynamics (paper section II)."""

from zmpwalk.model.cart_table import CartTable
from zmpwalk.model.config import ModelConfig, PlantConfig

__all__ = ["CartTable", "ModelConfig", "PlantConfig"]
