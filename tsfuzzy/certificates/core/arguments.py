"""The arguments of :func:`certify`, :func:`synthesize` and :func:`feasibility_map`, checked once.

One function validates every option the certificate entries share, so the
same value gets the same answer in every entry (and in the design pipeline,
which calls them). A value that does not apply to the problem at hand (a
Polya degree for another relaxation, a decay rate for an invariant-ellipsoid
certificate, an input bound with no set to hold it on) is refused, not
ignored.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._validation import (check_choice, check_decay_rate, check_degree, check_finite_array, check_real,
                           check_tolerance, check_vector)
from ...exceptions import ParameterError, ShapeError, UnknownRelaxationError
from ...ts.statespace import as_ts_model
from ...lmi.relaxations import RELAXATIONS
from ...lmi.solvers import check_solver
from ...ts.model import TSModel

__all__ = ["Arguments", "check_arguments", "check_model", "fixed_decay_rate", "BACKENDS"]

BACKENDS = ("auto", "direct", "cvxpy")


@dataclass(frozen=True)
class Arguments:
    """Validated options of a certificate entry (see :func:`tsfuzzy.certify` for their meaning)."""

    relaxation: str
    degree: int
    decay_rate: float | str | None
    tolerance: float
    solver: str
    fallback_solver: str | None
    backend: str
    input_bound: float | None
    x0: np.ndarray | None
    phi: float | None
    output_bound: tuple | None
    scale: bool
    alphas: np.ndarray | None
    explain: bool = True


def check_model(ts) -> TSModel:
    """``ts`` must be a continuous-time :class:`~tsfuzzy.TSModel` whose memberships pass their sample check."""
    ts = as_ts_model(ts)  # a control.StateSpace is a one-rule LTI model (tsfuzzy.interop)
    if not isinstance(ts, TSModel):
        raise ParameterError(f"ts must be a TSModel (from sector_model, local_model or TSModel.from_matrices), "
                             f"got {type(ts).__name__}")
    # a discrete-time model in a continuous-time LMI would be a false certificate: every continuous entry
    # (certify, synthesize, the saturated path, feasibility_map, sweeps) comes through here
    ts.require_continuous("this certificate entry (continuous-time LMIs)",
                          "tsf.certify and tsf.synthesize give discrete-time certificates for it "
                          "(tsfuzzy/certificates/families/discrete/discrete.py)")
    ts.recheck_memberships()  # raises ParameterError when the memberships or pairs are wrong now
    return ts


def _relaxation(value) -> str:
    if not isinstance(value, str):
        raise UnknownRelaxationError(f"relaxation must be one of {sorted(RELAXATIONS)}, got {value!r}")
    name = value.lower()
    if name not in RELAXATIONS:
        raise UnknownRelaxationError(f"relaxation {value!r} is not known; choose one of {sorted(RELAXATIONS)}")
    return name


def _solver(name: str, value) -> str:
    if not isinstance(value, str):
        raise ParameterError(f"{name} must be a solver name such as 'CLARABEL' or 'SCS', got {value!r}")
    return check_solver(value)


def check_arguments(ts: TSModel, *, synthesis: bool, relaxation="wtg1996", degree=1, decay_rate=None,
                    tolerance=1e-9, solver="CLARABEL", fallback_solver="SCS", backend="auto",
                    input_bound=None, x0=None, phi=None, output_bound=None, scale=True,
                    alphas=None, explain=True) -> Arguments:
    """Validate the options of a certificate entry for the model ``ts``.

    Raises
    ------
    ParameterError
        A number out of its range (tolerance in (0, 1e-3], decay rate >= 0,
        degree an integer 0..100, bounds > 0), a boolean or string where a
        number goes, an unknown backend, or an option that does not apply.
    UnknownRelaxationError, SolverNotInstalledError, ShapeError
        As their names say.
    """
    rel = _relaxation(relaxation)
    deg = check_degree(degree)
    if rel != "polya" and deg != 1:
        raise ParameterError(f"degree={degree!r} applies to relaxation='polya' only; relaxation {rel!r} "
                             "has no degree (leave it at 1)")
    ellipsoid = ts.E is not None
    rate = check_decay_rate(decay_rate)
    if ellipsoid and rate is not None:
        raise ParameterError(
            f"decay_rate={decay_rate!r} does not apply: this model has a disturbance (E w), so the certificate "
            "is an invariant ellipsoid whose rate alpha the certificate searches itself; leave decay_rate=None")
    tol = check_tolerance(tolerance)
    solver_name = _solver("solver", solver)
    fb = None if fallback_solver is None else _solver("fallback_solver", fallback_solver)
    back = check_choice("backend", backend, BACKENDS)
    if back == "auto":  # Clarabel compiled directly (fast); cvxpy for every other solver
        back = "direct" if solver_name == "CLARABEL" else "cvxpy"
    if back == "direct" and solver_name != "CLARABEL":
        raise ParameterError(f"backend='direct' solves with Clarabel only, got solver={solver!r}")
    if not isinstance(scale, (bool, np.bool_)):
        raise ParameterError(f"scale must be True or False, got {scale!r}")
    ib = None
    if input_bound is not None:
        ib = check_real("input_bound", input_bound, minimum=0.0, strict_minimum=True)
        if ts.n_inputs > 1:
            raise ShapeError(f"input_bound is implemented for one input; this model has {ts.n_inputs}")
    x = None if x0 is None else check_vector("x0", x0, ts.n_states)
    ph = None if phi is None else check_real("phi", phi, minimum=0.0, strict_minimum=True)
    if x is not None and ph is not None:
        raise ParameterError("give x0 or phi, not both: the bounds hold on the ellipsoid through one of them")
    if ph is not None and not synthesis:
        raise ParameterError("phi is a synthesis option")
    if ib is not None and not ellipsoid and x is None and ph is None:
        raise ParameterError(
            f"input_bound={input_bound!r} needs x0 or phi for a stability certificate: |u| <= mu is promised on "
            "the ellipsoid through x0 (or the ball ||x0|| <= phi), and without one there is no set to hold it on")
    ob = None
    if output_bound is not None:
        if not synthesis or ellipsoid:
            raise ParameterError("output_bound is a synthesis specification for stability designs")
        if x is None and ph is None:
            raise ParameterError("output_bound needs x0 or phi: the bound holds on the ellipsoid through them")
        if not isinstance(output_bound, (tuple, list)) or len(output_bound) != 2:
            raise ParameterError(f"output_bound must be (output, bound), got {output_bound!r}")
        ob = (output_bound[0], check_real("output_bound[1]", output_bound[1], minimum=0.0, strict_minimum=True))
    al = None
    if alphas is not None:
        al = check_finite_array("alphas", alphas).reshape(-1)
        if al.size == 0 or np.any(al <= 0):
            raise ParameterError(f"alphas must be a non-empty list of rates > 0, got {alphas!r}")
        if not ellipsoid:
            raise ParameterError("alphas (the grid of the ellipsoid's rate) applies to models with a "
                                 "disturbance only; use decay_rate for stability certificates")
    return Arguments(rel, deg, rate, tol, solver_name, fb, back, ib, x, ph, ob, bool(scale), al, check_explain(explain))


def check_explain(explain) -> bool:
    """``explain`` as a bool: True or False (numpy's too), else ParameterError naming it."""
    if not isinstance(explain, (bool, np.bool_)):
        raise ParameterError(f"explain must be True or False, got {explain!r}")
    return bool(explain)


def fixed_decay_rate(ts, decay_rate, trigger: str, instead: str = "") -> float:
    """alpha >= 0 (0 for None) for a family whose LMIs take a given rate only: "max" is refused, naming
    ``trigger`` (and ``instead``, what to use), every other value goes through :func:`check_arguments`."""
    if isinstance(decay_rate, str) and decay_rate == "max":
        raise ParameterError(f'decay_rate="max" has no form with {trigger}: give a rate >= 0' + instead)
    return float(check_arguments(ts, synthesis=False, decay_rate=decay_rate).decay_rate or 0.0)
