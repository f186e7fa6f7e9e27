"""Quasi-LPV forms and TS models (sector: exact on a region; local: approximate)."""

from .construct import local_model, sector_model
from .discretize import discretize
from .enclosure import Enclosure, enclose
from .lpv import QuasiLPV, SchedulingVariable, ThetaBounds, check_region
from .memberships import MembershipCheck
from .model import Rule, RuleDiagnosis, TSModel, UncontrollableMode
from .origin import ModelOrigin
from .expressions import StateExpression
from .premises import AffinePremises
from .uncertainty import ParameterBox
from .robust import uncertain_model

__all__ = ["QuasiLPV", "SchedulingVariable", "TSModel", "Rule", "RuleDiagnosis", "UncontrollableMode",
           "sector_model", "local_model", "check_region", "Enclosure", "enclose", "ThetaBounds",
           "MembershipCheck", "ModelOrigin", "discretize", "ParameterBox", "uncertain_model", "AffinePremises",
           "StateExpression"]
