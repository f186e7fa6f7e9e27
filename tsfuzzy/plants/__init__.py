"""Plants: the seed's servo, the friction mass, and any user model."""

from .base import NonlinearPlant, Plant
from .motor import DCMotor
from .servo import FrictionMass, Servo

__all__ = ["Plant", "NonlinearPlant", "DCMotor", "Servo", "FrictionMass"]
