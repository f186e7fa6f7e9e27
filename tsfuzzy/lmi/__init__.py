"""LMI machinery: relaxations, scaling, solver status mapping."""

from .relaxations import RELAXATIONS, get_relaxation
from .scaling import Scaling, balance
from .solvers import SolveOutcome, solve

__all__ = ["RELAXATIONS", "get_relaxation", "Scaling", "balance", "SolveOutcome", "solve"]
