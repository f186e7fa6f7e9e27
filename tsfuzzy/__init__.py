"""tsfuzzy: Takagi-Sugeno fuzzy control designed and certified with LMIs.

The pipeline: plant -> quasi-LPV form -> TS model -> rule gains -> certificate
-> validation on the true plant -> report. See README.md.
"""

from ._version import __version__
from .controllers import PID, Controller, Feedback, SlidingMode, StateFeedback
from .exceptions import (
    DesignFileError,
    NoExactModelError,
    NotStabilizableError,
    ParameterError,
    RegionError,
    ShapeError,
    SimulationError,
    SolverNotInstalledError,
    TsfuzzyError,
    UnknownRelaxationError,
)
from .friction import CoulombViscous, LuGre, Stribeck
from .plants import DCMotor, FrictionMass, NonlinearPlant, Plant, Servo
from .simulation import Constant, Reference, Simulation, Step, simulate

__all__ = [
    "__version__",
    "CoulombViscous", "Stribeck", "LuGre",
    "DCMotor", "Servo", "FrictionMass", "NonlinearPlant", "Plant",
    "Controller", "Feedback", "StateFeedback", "PID", "SlidingMode",
    "simulate", "Simulation", "Reference", "Constant", "Step",
    "TsfuzzyError", "ParameterError", "ShapeError", "RegionError", "NotStabilizableError",
    "NoExactModelError", "SolverNotInstalledError", "UnknownRelaxationError", "SimulationError",
    "DesignFileError",
]
