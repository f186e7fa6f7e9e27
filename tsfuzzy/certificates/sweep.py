"""Feasibility maps: one relaxation over a grid of a two-parameter family of TS models.

The problem is defined once with the scaling of the first point; each grid
point sets the rule data, solves (Clarabel directly, or a cvxpy problem
compiled once with the rule data as parameters), and is re-checked in numpy
exactly as :func:`tsfuzzy.certify` does. This is how the relaxed-PDC literature compares
its conditions (e.g. Tanaka, Ikeda and Wang 1998, Fig. 3-5).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..lmi.scaling import balance
from ..lmi.solvers import check_solver
from .design import _check_gains, _setup
from .formulation import build_problem, recheck, user_solution

__all__ = ["FeasibilityMap", "feasibility_map"]


@dataclass(frozen=True, eq=False)
class FeasibilityMap:
    """verified[i, j] for x = xs[i], y = ys[j]; margins are the re-check's worst margins."""

    xs: np.ndarray
    ys: np.ndarray
    relaxation: str
    mode: str
    verified: np.ndarray
    margins: np.ndarray
    seconds: float

    @property
    def seconds_per_point(self) -> float:
        return self.seconds / self.verified.size

    def plot(self, ax=None, **kwargs):
        """Draw the map (certified points filled) on a matplotlib axis."""
        import matplotlib.pyplot as plt

        ax = ax or plt.gca()
        X, Y = np.meshgrid(self.xs, self.ys, indexing="ij")
        ax.scatter(X[~self.verified], Y[~self.verified], s=6, c="0.8", marker=".")
        ax.scatter(X[self.verified], Y[self.verified], s=10, c=kwargs.get("color", "tab:blue"), marker="s")
        ax.set_title(f"{self.relaxation} ({self.mode}): {int(self.verified.sum())} of {self.verified.size}")
        return ax


def feasibility_map(family, xs, ys, relaxation: str = "wtg1996", *, gains=None, degree: int = 1,
                    decay_rate: float = 0.0, solver: str = "CLARABEL", tolerance: float = 1e-9,
                    backend: str = "direct") -> FeasibilityMap:
    """Certify (``gains`` given) or synthesize (``gains=None``) over the grid ``xs`` x ``ys``.

    Parameters
    ----------
    family : callable
        ``family(x, y) -> TSModel``; every member must have the same sizes and memberships structure.
    gains : callable, optional
        ``gains(ts) -> (r, m, n)`` for analysis maps (e.g. pole placement per rule).
    decay_rate : float
        Require V' <= -2 alpha V at every point (0: plain stability).
    relaxation, degree, solver, tolerance : as in :func:`tsfuzzy.certify`.
    backend : {"direct", "cvxpy"}
        "direct" (default) compiles each point for Clarabel without cvxpy;
        "cvxpy" compiles once with parameters and solves with ``solver``.
    """
    solver = check_solver(solver)
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    t0 = time.perf_counter()
    ts0 = family(xs[0], ys[0])
    setup0 = _setup(ts0, None if gains is None else _check_gains(ts0, gains(ts0)), relaxation, degree)
    scaling = balance(setup0.As, setup0.Bs)
    if backend == "direct" and solver != "CLARABEL":
        raise ValueError(f"backend='direct' solves with Clarabel only, got solver={solver!r}")
    built = build_problem(setup0, scaling, parametric=True, backend=backend)
    built.alpha.value = float(decay_rate)
    verified = np.zeros((len(xs), len(ys)), dtype=bool)
    margins = np.full((len(xs), len(ys)), np.nan)
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            ts = family(x, y)
            setup = _setup(ts, None if gains is None else _check_gains(ts, gains(ts)), relaxation, degree)
            built.set_rules(setup)
            outcome = built.solve(solver)
            if not outcome.has_solution or built.V.value is None or built.t.value is None:
                continue
            P, _, K, slacks = user_solution(setup, built)
            if not (np.all(np.isfinite(P)) and np.all(np.isfinite(K))):
                continue
            ok, worst, _ = recheck(setup, P, K, slacks, float(decay_rate), tolerance, from_synthesis=gains is None)
            verified[i, j] = ok
            margins[i, j] = worst
    mode = "analysis" if gains is not None else "synthesis"
    return FeasibilityMap(xs, ys, setup0.relaxation.name, mode, verified, margins, time.perf_counter() - t0)
