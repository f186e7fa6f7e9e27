"""Solving an LMI problem through cvxpy; solver statuses mapped once, in groups."""

from __future__ import annotations

import time
import warnings
from functools import lru_cache
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

from ..exceptions import SolverNotInstalledError
from .._lazy import LazyModule

if TYPE_CHECKING:
    import cvxpy as cp
else:
    cp = LazyModule("cvxpy")  # imported on first use (import tsfuzzy stays fast)

__all__ = ["SolveOutcome", "solve", "check_solver", "clarabel_group", "guarded_call", "SOLUTION_PRESENT",
           "INACCURATE", "INFEASIBLE"]

# cvxpy's status strings (cp.OPTIMAL, ...), spelled out so that this table needs no cvxpy import
# (tests/test_lazy_imports.py checks them against cvxpy's constants)
SOLUTION_PRESENT = frozenset({"optimal"})
INACCURATE = frozenset({"optimal_inaccurate", "infeasible_inaccurate", "unbounded_inaccurate"})
INFEASIBLE = frozenset({"infeasible", "unbounded"})

#: Clarabel's own statuses (the direct backend), in the same groups.
_CLARABEL_GROUPS = {"Solved": "solution", "AlmostSolved": "inaccurate", "PrimalInfeasible": "infeasible",
                    "DualInfeasible": "infeasible", "AlmostPrimalInfeasible": "inaccurate",
                    "AlmostDualInfeasible": "inaccurate"}


def clarabel_group(status: str) -> str:
    """The group of a Clarabel status (anything unknown, e.g. MaxIterations, is an error)."""
    return _CLARABEL_GROUPS.get(status, "error")


@dataclass(frozen=True)
class SolveOutcome:
    """What the solver said: ``group`` is "solution", "inaccurate", "infeasible" or "error"."""

    group: str
    solver: str
    solver_status: str
    seconds: float
    message: str = ""
    solver_seconds: float | None = None  # the solver's own time (cvxpy's compile excluded)

    @property
    def has_solution(self) -> bool:
        return self.group == "solution"


@lru_cache(maxsize=1)
def _installed() -> tuple[str, ...]:
    return tuple(cp.installed_solvers())  # cvxpy probes every solver: 3 ms a call, so once


def check_solver(solver: str) -> str:
    """The solver's cvxpy name, or SolverNotInstalledError saying which are installed."""
    name = str(solver).upper()
    installed = _installed()
    if name not in installed:
        raise SolverNotInstalledError(
            f"solver {solver!r} is not installed; installed SDP-capable solvers: "
            f"{[s for s in installed if s in ('CLARABEL', 'SCS', 'MOSEK', 'CVXOPT', 'COPT', 'SDPA')]}. "
            "Install it (e.g. pip install clarabel) or pass solver='CLARABEL'"
        )
    return name


#: what a solver call may raise that is still an interruption of the caller, never a solver failure
_INTERRUPTIONS = (KeyboardInterrupt, SystemExit, GeneratorExit)


def guarded_call(call: Callable[[], Any]) -> tuple[Any, str | None]:
    """Run one solver call; ``(result, None)``, or ``(None, reason)`` when the solver crashed.

    A compiled solver that fails an internal assertion raises a
    ``BaseException`` that is not an ``Exception`` (Clarabel's Rust panics
    arrive as ``pyo3_runtime.PanicException``), so a caller catching
    ``Exception`` would be killed by it. Such a crash becomes a reason,
    reported as a solver error. ``KeyboardInterrupt``, ``SystemExit`` and
    ``GeneratorExit`` pass through, as does every ordinary ``Exception``
    (a bug, not a solver failure).

    Parameters
    ----------
    call : callable
        The solver call, without arguments.

    Returns
    -------
    tuple
        The call's result and None, or None and a sentence naming the crash.
    """
    try:
        return call(), None
    except Exception:
        raise
    except _INTERRUPTIONS:
        raise
    except BaseException as exc:  # noqa: B036 - a solver panic (see above), reported instead of propagated
        return None, f"the solver crashed ({type(exc).__name__}: {str(exc).strip() or 'no message'})"


def solve(problem: cp.Problem, solver: str = "CLARABEL", **options) -> SolveOutcome:
    """Solve ``problem``; never raises for a solver failure (an error or a crash), it reports it in the outcome."""
    name = check_solver(solver)
    t0 = time.perf_counter()

    def call() -> None:
        with warnings.catch_warnings():
            # cvxpy warns "Solution may be inaccurate"; the status is mapped and reported instead
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=name, **options)

    try:
        _, crash = guarded_call(call)
    except cp.error.SolverError as exc:
        return SolveOutcome("error", name, "solver_error", time.perf_counter() - t0, str(exc))
    if crash is not None:
        return SolveOutcome("error", name, "solver_crash", time.perf_counter() - t0, crash)
    dt = time.perf_counter() - t0
    status = problem.status
    if status in SOLUTION_PRESENT:
        group = "solution"
    elif status in INACCURATE:
        group = "inaccurate"
    elif status in INFEASIBLE:
        group = "infeasible"
    else:
        group = "error"
    stats = getattr(problem, "solver_stats", None)
    own = getattr(stats, "solve_time", None) if stats is not None else None
    return SolveOutcome(group, name, str(status), dt, solver_seconds=None if own is None else float(own))
