"""The shared simulator."""

from .reference import Constant, Reference, Step
from .result import Simulation
from .simulate import simulate

__all__ = ["simulate", "Simulation", "Reference", "Constant", "Step"]
