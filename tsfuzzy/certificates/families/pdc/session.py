"""The session of one scaling of a PDC search: its problems, built once, each solve read back and re-checked.

:class:`Spec` is what every solve of a search needs (the user's problem,
validated), :class:`Point` one solved and re-checked point, :class:`Result`
the outcome over every scaling tried; :class:`_Session` builds the LMIs of
:mod:`.formulation` once per level (cvxpy-compiled once), solves them,
falls back to the second solver on an inaccurate answer, and reads every
answer back into the user's coordinates for the numpy re-check.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ....lmi.scaling import Scaling
from ....lmi.solvers import SolveOutcome, check_solver
from ...core.problem import Setup
from .formulation import build_problem, recheck, user_solution

__all__ = ["Spec", "Point", "Result"]


@dataclass(frozen=True, eq=False)
class Spec:
    """What every solve of a search needs (the user's problem, validated)."""

    setup: Setup
    c: np.ndarray  # the output row of an ellipsoid bound
    input_bound: float | None
    x0: np.ndarray | None
    phi: float | None
    output_bound: tuple | None
    backend: str
    solver: str
    fallback_solver: str | None
    tolerance: float
    synthesis: bool
    alphas: Sequence[float] | np.ndarray | None
    decay_rate: float | str | None
    scale: bool


@dataclass(frozen=True, eq=False)
class Point:
    """One solved and re-checked point."""

    alpha: float
    outcome: SolveOutcome
    P: np.ndarray
    K: np.ndarray
    passed: bool
    worst: float
    rows: tuple
    t: float | None
    gamma: float | None
    level: float = 1.0
    bound: float | None = None  # sqrt(c P^-1 c^T) for ellipsoids
    centered: bool = False
    slacks: dict | None = None  # the relaxation's slacks (user coordinates) the re-check took


@dataclass(frozen=True, eq=False)
class Result:
    """The outcome of the search over every scaling tried."""

    best: Point | None  # the certified point, or the most informative failed one
    last: SolveOutcome | None
    tally: tuple  # ((group, count), ...) over every solve of every scaling
    scaling: Scaling
    tried: tuple  # the scalings' methods, in order
    margins: tuple = ()  # the solver's largest margins t (stability solves, ellipsoid probes)

    @property
    def passed(self) -> bool:
        return self.best is not None and self.best.passed

    @property
    def n_solves(self) -> int:
        return sum(n for _, n in self.tally)


def _rho(setup):
    """The rules' time scale: largest eigenvalue modulus + 1."""
    return max(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in setup.As) + 1.0


class _Session:
    """The problems of one scaling (built once per level, cvxpy-compiled once) and a tally of outcomes."""

    def __init__(self, spec: Spec, scaling: Scaling):
        self.spec, self.scaling = spec, scaling
        self.tally: Counter = Counter()
        self._built: dict = {}
        self.congruence = False  # the re-check's congruence by P^-1: last (see _one_scaling), or for alpha max

    def built(self, level=1.0, centered=False, backend=None):
        key = (float(level), bool(centered), backend or self.spec.backend)
        if key not in self._built:
            s = self.spec
            self._built[key] = build_problem(s.setup, self.scaling, output=s.c, input_bound=s.input_bound,
                                             x0=s.x0, phi=s.phi, backend=key[2], output_bound=s.output_bound,
                                             level=key[0], centered=key[1])
        return self._built[key]

    def solve(self, alpha, *, level=1.0, fallback=False, cap=None, check_alpha=None):
        """(outcome, Point or None) at alpha; ``cap``: the centering step with gamma <= cap.

        ``check_alpha`` (<= alpha): the decay rate the point is re-checked at and claims (default alpha).
        """
        s = self.spec
        built = self.built(level, cap is not None)
        built.alpha.value = float(alpha)
        if cap is not None:
            built.cap.value = float(cap)
        outcome = built.solve(s.solver)
        checked = alpha if check_alpha is None else check_alpha
        if outcome.group == "inaccurate" and fallback and not s.setup.ellipsoid:
            # a stability answer is re-checked before a second solver is asked: when its point passes the
            # re-check (which alone decides) it is the answer, and the second solve is not needed
            p = self._read(built, outcome, checked, level, cap is not None, any_answer=True)
            if p is not None and p.passed:
                self.tally[outcome.group] += 1
                return outcome, p
        if outcome.group == "inaccurate" and fallback and s.fallback_solver and s.fallback_solver.upper() != s.solver:
            if built.problem is None:  # the direct backend: the second solver goes through cvxpy
                built = self.built(level, cap is not None, backend="cvxpy")
                built.alpha.value = float(alpha)
                if cap is not None:
                    built.cap.value = float(cap)
            outcome = built.solve(check_solver(s.fallback_solver))
        self.tally[outcome.group] += 1
        # a stability solve's inaccurate answer is re-checked too (only the re-check decides)
        return outcome, self._read(built, outcome, checked, level, cap is not None,
                                   any_answer=not s.setup.ellipsoid and outcome.group == "inaccurate")

    def _read(self, built, outcome, alpha, level, centered, any_answer=False):
        s = self.spec
        if not (outcome.has_solution or any_answer) or built.V.value is None:
            return None
        P, X, K, slacks = user_solution(s.setup, built)
        if not np.all(np.isfinite(P)) or not np.all(np.isfinite(K)):
            return None
        passed, worst, rows = recheck(s.setup, P, K, slacks, alpha, s.tolerance, from_synthesis=s.synthesis,
                                      congruence=self.congruence)
        t = None if built.t is None else float(built.t.value)
        gamma = None if built.gamma is None else float(built.gamma.value)
        bound = None
        if s.setup.ellipsoid:
            q = float(s.c @ np.linalg.solve(P, s.c))
            bound = float(np.sqrt(q)) if np.isfinite(q) and q >= 0 else np.inf
        return Point(float(alpha), outcome, P, K, bool(passed), float(worst), tuple(rows), t, gamma, float(level),
                     bound, centered, slacks)
