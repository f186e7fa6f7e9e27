"""tsfuzzy: Takagi-Sugeno fuzzy control designed and certified with LMIs.

The pipeline: plant -> quasi-LPV form -> TS model -> rule gains -> certificate
-> validation on the true plant -> report. See README.md.
"""

import importlib as _importlib
from typing import TYPE_CHECKING

from ._version import __version__
from .controllers import PID, Controller, Feedback, SlidingMode, StateFeedback
from .exceptions import (
    ArgumentTypeError,
    ImmutableError,
    DesignFileError,
    NoExactModelError,
    NotEnclosableError,
    NotStabilizableError,
    ParameterError,
    RegionError,
    ShapeError,
    SimulationError,
    SolverNotInstalledError,
    TsfuzzyError,
    UnknownNameError,
    UnknownRelaxationError,
)

if TYPE_CHECKING:  # for type checkers; at run time the names below load on first use
    from .friction import CoulombViscous, LuGre, Stribeck
    from .plants import DCMotor, FrictionMass, NonlinearPlant, Plant, Servo
    from .simulation import Constant, Reference, Simulation, Step, simulate
    from .ts import (AffinePremises, QuasiLPV, Rule, SchedulingVariable, StateExpression, TSModel, discretize,
                     local_model, sector_model)
    from .gains import Gains, rulewise_lqr
    from .controllers.non_pdc import NonPDC
    from .controllers.pdc import PDC
    from .certificates import CERTIFICATE_SCHEMA, Certificate, Design, certify, synthesize
    from .lmi import RELAXATIONS
    from .certificates.sweep import FeasibilityMap, feasibility_map
    from .models import SetpointRamp, closed_loop_model, friction_disturbance_model, quasi_lpv
    from .parallel import sweep
    from .certificates.robust import RobustMap, robust_certification
    from .reports import write_report
    from .interop import to_iosystem
    from .plants.pendulum import inverted_pendulum
    from .models.pendulum import pendulum_sector_model, pendulum_two_rule_model
del TYPE_CHECKING  # the public namespace holds the library's names only (and its subpackages)

#: where each public name lives: imported on first use (PEP 562), so ``import tsfuzzy`` stays fast and cvxpy,
#: scipy.integrate, matplotlib, python-control load only when a certificate, a simulation or a figure needs them
_LAZY: dict[str, str] = {
    "CoulombViscous": "tsfuzzy.friction",
    "LuGre": "tsfuzzy.friction",
    "Stribeck": "tsfuzzy.friction",
    "DCMotor": "tsfuzzy.plants",
    "FrictionMass": "tsfuzzy.plants",
    "NonlinearPlant": "tsfuzzy.plants",
    "Plant": "tsfuzzy.plants",
    "Servo": "tsfuzzy.plants",
    "Constant": "tsfuzzy.simulation",
    "Reference": "tsfuzzy.simulation",
    "Simulation": "tsfuzzy.simulation",
    "Step": "tsfuzzy.simulation",
    "simulate": "tsfuzzy.simulation",
    "QuasiLPV": "tsfuzzy.ts",
    "Rule": "tsfuzzy.ts",
    "SchedulingVariable": "tsfuzzy.ts",
    "TSModel": "tsfuzzy.ts",
    "AffinePremises": "tsfuzzy.ts",
    "StateExpression": "tsfuzzy.ts",
    "discretize": "tsfuzzy.ts",
    "ParameterBox": "tsfuzzy.ts",
    "uncertain_model": "tsfuzzy.ts",
    "largest_box": "tsfuzzy.certificates.robust_box",
    "RobustBox": "tsfuzzy.certificates.robust_box",
    "max_sampling_period": "tsfuzzy.certificates.families.sampled_data.sampled",
    "SampledPeriod": "tsfuzzy.certificates.families.sampled_data.sampled",
    "local_model": "tsfuzzy.ts",
    "sector_model": "tsfuzzy.ts",
    "Gains": "tsfuzzy.gains",
    "rulewise_lqr": "tsfuzzy.gains",
    "PDC": "tsfuzzy.controllers.pdc",
    "NonPDC": "tsfuzzy.controllers.non_pdc",
    "ObserverPDC": "tsfuzzy.controllers.observer",
    "CERTIFICATE_SCHEMA": "tsfuzzy.certificates",
    "Certificate": "tsfuzzy.certificates",
    "Design": "tsfuzzy.certificates",
    "certify": "tsfuzzy.certificates",
    "synthesize": "tsfuzzy.certificates",
    "RELAXATIONS": "tsfuzzy.lmi",
    "FeasibilityMap": "tsfuzzy.certificates.sweep",
    "feasibility_map": "tsfuzzy.certificates.sweep",
    "SetpointRamp": "tsfuzzy.models",
    "closed_loop_model": "tsfuzzy.models",
    "friction_disturbance_model": "tsfuzzy.models",
    "quasi_lpv": "tsfuzzy.models",
    "sweep": "tsfuzzy.parallel",
    "RobustMap": "tsfuzzy.certificates.robust",
    "robust_certification": "tsfuzzy.certificates.robust",
    "write_report": "tsfuzzy.reports",
    "to_iosystem": "tsfuzzy.interop",
    "pdc_iosystem": "tsfuzzy.interop",
    "observer_iosystem": "tsfuzzy.interop",
    "inverted_pendulum": "tsfuzzy.plants.pendulum",
    "pendulum_sector_model": "tsfuzzy.models.pendulum",
    "pendulum_two_rule_model": "tsfuzzy.models.pendulum",
}


def __getattr__(name: str):
    target = _LAZY.get(name)
    if target is None:
        raise AttributeError(f"module 'tsfuzzy' has no attribute {name!r}")
    value = getattr(_importlib.import_module(target), name)
    globals()[name] = value  # looked up once
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "__version__",
    "CoulombViscous", "Stribeck", "LuGre",
    "DCMotor", "Servo", "FrictionMass", "NonlinearPlant", "Plant",
    "Controller", "Feedback", "StateFeedback", "PID", "SlidingMode",
    "simulate", "Simulation", "Reference", "Constant", "Step",
    "QuasiLPV", "SchedulingVariable", "TSModel", "AffinePremises", "StateExpression", "Rule", "sector_model", "local_model", "discretize", "ParameterBox", "uncertain_model",
    "largest_box", "RobustBox", "max_sampling_period", "SampledPeriod",
    "Gains", "rulewise_lqr", "PDC", "NonPDC", "ObserverPDC", "Certificate", "CERTIFICATE_SCHEMA", "Design", "certify", "synthesize",
    "RELAXATIONS", "FeasibilityMap", "feasibility_map", "friction_disturbance_model", "closed_loop_model",
    "inverted_pendulum", "pendulum_sector_model", "pendulum_two_rule_model",
    "SetpointRamp", "sweep", "robust_certification", "RobustMap", "write_report", "to_iosystem", "pdc_iosystem", "observer_iosystem", "quasi_lpv",
    "TsfuzzyError", "ParameterError", "ShapeError", "RegionError", "NotStabilizableError", "NoExactModelError",
    "NotEnclosableError", "SolverNotInstalledError", "UnknownRelaxationError", "SimulationError", "DesignFileError",
    "ArgumentTypeError", "UnknownNameError", "ImmutableError",
]

