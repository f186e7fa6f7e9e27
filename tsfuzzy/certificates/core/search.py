"""The pieces of a certificate search every family shares: its scalings, its log, its pass rule, its bisection.

Every family searches the same way: solve the LMIs in one state/input
scaling, read the answer back into the user's coordinates, re-check it in
numpy, and move on to the next scaling, the next relaxed cap or the next
trial value only while no point has passed. What differs between the
families (the LMIs, the objective, the caps of a centering step) is theirs;
what is the same is here, written once:

* :func:`rule_scalings`: the scalings tried in turn (a scaling is a
  congruence: it changes how well the solver does, never what is proved);
* :func:`record`: a solve's outcome entered in the search's log;
* :func:`first_clear_pass`: of the points a centering step yields, the first
  that passes the re-check with room (margin >= ``CLEAR`` x tolerance), else
  the first that passes at all; no solve is made after a clear pass;
* :func:`widen` and :func:`refine`: the bracket and the bisection of the
  largest certified value of a monotone requirement (a decay rate, a
  membership rate, a contraction per step).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable, Iterable, TypeVar

import numpy as np

from ...lmi.scaling import Scaling, balance, candidate_scalings, identity

__all__ = ["CLEAR", "rule_scalings", "record", "first_clear_pass", "widen", "refine"]

#: a point passes *clearly* when its re-check margin is at least this many tolerances
CLEAR = 10.0

_T = TypeVar("_T")


def rule_scalings(As, Bs, K=None, *, enabled: bool = True, synthesis: str = "candidates") -> list[Scaling]:
    """The scalings a search tries, in order.

    Parameters
    ----------
    As, Bs : ndarray
        The rules (r, n, n) and (r, n, m).
    K : ndarray, optional
        Gains given (analysis): the balancing of the closed loops A_i - B_i K_j comes first (their fast
        modes, not the plant's, set P's conditioning), then that of the rules, then none.
    enabled : bool
        False: the identity only.
    synthesis : {"candidates", "balance"}
        Without gains: the candidates of :func:`tsfuzzy.lmi.scaling.candidate_scalings`, or only the
        balancing of the rules and the identity.
    """
    n, m = np.shape(As)[1], np.shape(Bs)[2]
    if not enabled:
        return [identity(n, m)]
    if K is None and synthesis == "candidates":
        return list(candidate_scalings(As, Bs))
    out: list[Scaling] = []
    if K is not None:
        G = np.array([A - B @ Kj for A, B in zip(As, Bs) for Kj in K])
        out.append(replace(balance(G, Bs), method="closed-loop balance (given gains)"))
    for sc in (balance(As, Bs), identity(n, m)):
        if not any(sc.same_as(o) for o in out):
            out.append(sc)
    return out


def record(log: dict, outcome, **more) -> None:
    """Enter a solve in a search's log: its time added, its group and status the latest (and ``more``)."""
    log["seconds"] = log.get("seconds", 0.0) + outcome.seconds
    log.update(group=outcome.group, solver_status=outcome.solver_status, **more)


def first_clear_pass(points: Iterable[_T | None], worst: Callable[[_T], float], tolerance: float) -> _T | None:
    """The first point whose re-check margin ``worst(p)`` is >= CLEAR x tolerance, else the first point at all.

    ``points`` yields a passed point or None (a solve that gave none, or whose point failed); it is read
    lazily, so nothing is solved after a clear pass.
    """
    keep = None
    for p in points:
        if p is None:
            continue
        if worst(p) >= CLEAR * tolerance:
            return p
        keep = keep if keep is not None else p
    return keep


def widen(passes: Callable[[float], bool], start: float, factor: float, limit: float, *,
          upward: bool) -> float:
    """Multiply (``upward``) or divide ``start`` by ``factor`` while ``passes`` keeps its first answer.

    ``passes(start)`` has been tested (its answer decides the direction); returns the first value that
    flips the answer, or the ``limit`` reached.
    """
    value = start
    while (value < limit) if upward else (value > limit):
        value = min(value * factor, limit) if upward else max(value / factor, limit)
        if passes(value) != upward:
            break
    return value


def refine(passes: Callable[[float], bool], good: float, bad: float, *, steps: int,
           done: Callable[[float, float], bool], geometric: bool = False) -> tuple[float, float]:
    """Bisect between a value that passed (``good``) and one that did not (``bad``): (good, bad) at the end.

    ``passes(mid)`` moves ``good`` (pass) or ``bad`` (fail) to the midpoint (the geometric one with
    ``geometric``), at most ``steps`` times, until ``done(good, bad)``. The requirement must be monotone
    (every value on ``good``'s side of a passing value passes), so ``good`` stays certified.
    """
    for _ in range(steps):
        if done(good, bad):
            break
        mid = float(np.sqrt(good * bad)) if geometric else (good + bad) / 2
        if passes(mid):
            good = mid
        else:
            bad = mid
    return good, bad
