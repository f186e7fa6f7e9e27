"""Friction models in SI units: Coulomb + viscous, Stribeck, LuGre."""

from .lugre import LuGre
from .static import CoulombViscous, Stribeck, stribeck_curve

__all__ = ["CoulombViscous", "Stribeck", "LuGre", "stribeck_curve"]
