"""Feasibility maps: one relaxation over a grid of a two-parameter family of TS models.

The problem is defined once with the scaling of the first point; each grid
point sets the rule data, solves (Clarabel directly, or a cvxpy problem
compiled once with the rule data as parameters), and is re-checked in numpy
exactly as :func:`tsfuzzy.certify` does. This is how the relaxed-PDC literature compares
its conditions (e.g. Tanaka, Ikeda and Wang 1998, Fig. 3-5).

The rows of the grid are the tasks of :func:`tsfuzzy.sweep`: with an
``executor`` each worker process compiles the problem once (from the first
point, so with the same scaling as serial) and reuses it for every row it is
given; every solve starts afresh (no warm start), so the map is the same
whichever executor computed it.
"""

from __future__ import annotations

import time
import uuid
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike

from .._display import section_html, table_html, verdict_html
from .._validation import check_finite_array
from ..exceptions import ParameterError
from ..lmi.scaling import balance
from ..lmi.solvers import solve
from ..parallel import compiled, forget, sweep
from ..ts.model import TSModel
from .core.arguments import check_arguments, check_model
from .core.common import check_gains, setup_for
from .families.pdc.formulation import build_problem, recheck, user_solution

__all__ = ["FeasibilityMap", "feasibility_map"]


@dataclass(frozen=True, eq=False)
class FeasibilityMap:
    """verified[i, j] for x = xs[i], y = ys[j]; margins are the re-check's worst margins.

    What :func:`tsfuzzy.feasibility_map` returns.

    Attributes
    ----------
    xs, ys : ndarray
        The grid's values along its two axes.
    relaxation : str
        The relaxation used at every point.
    mode : str
        "analysis" (gains given) or "synthesis".
    verified : ndarray of bool, shape (len(xs), len(ys))
        The re-checked verdict at each point.
    margins : ndarray, shape (len(xs), len(ys))
        The re-check's worst margin at each point.
    seconds : float
        The wall time of the whole map.
    """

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
        """Draw the map on a matplotlib axis: certified points as filled squares, the others as red crosses.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw (default: the current axes).
        color : str, optional
            The certified points' colour (default ``"tab:blue"``).
        legend : bool, optional
            Label both kinds of point in a legend inside the axes (default False: a map's legend covers
            points; ``ax.get_legend_handles_labels()`` gives the handles for one legend of a whole figure).

        Returns
        -------
        matplotlib Axes
        """
        import matplotlib.pyplot as plt

        ax = ax or plt.gca()
        X, Y = np.meshgrid(self.xs, self.ys, indexing="ij")
        ax.scatter(X[self.verified], Y[self.verified], s=24, c=kwargs.get("color", "tab:blue"), marker="s",
                   label="certified")
        ax.scatter(X[~self.verified], Y[~self.verified], s=22, c="tab:red", marker="x", linewidths=1.2,
                   label="not certified")
        ax.set_title(f"{self.relaxation} ({self.mode}): {int(self.verified.sum())} of {self.verified.size}")
        if kwargs.get("legend", False):
            ax.legend(loc="best", fontsize="small", framealpha=0.85)
        return ax

    # --- for a notebook ---------------------------------------------------------------------------
    def _display_numbers(self):
        rows = [("relaxation", self.relaxation), ("mode", self.mode)]
        for name, v in (("x", self.xs), ("y", self.ys)):
            rows.append((name, f"{len(v)} points in [{float(np.min(v)):g}, {float(np.max(v)):g}]"))
        rows.append(("time per point", f"{self.seconds_per_point * 1e3:.3g} ms"))
        return rows

    def _verdict(self) -> str:
        return f"certified {int(np.sum(self.verified))} of {self.verified.size}"

    def __repr__(self) -> str:
        return (f"FeasibilityMap({self._verdict()}, {self.relaxation}, {self.mode}, "
                f"{self.verified.shape[0]}x{self.verified.shape[1]} grid, {self.seconds_per_point:.3g} s/point)")

    def _repr_html_(self) -> str:
        return section_html("feasibility-map",
                            verdict_html(bool(np.any(self.verified)), f"FeasibilityMap: {self._verdict()} points"),
                            table_html(self._display_numbers(), ("item", "value")))


def _grid(name, values) -> np.ndarray:
    arr = check_finite_array(name, values).reshape(-1) if np.ndim(values) <= 1 else None
    if arr is None or arr.size == 0:
        raise ParameterError(f"{name} must be a non-empty 1-D list of finite numbers, got {values!r}")
    return arr


def _member(family, x, y, ts0: TSModel | None) -> TSModel:
    """family(x, y), refused when it is not a TSModel of the first member's sizes and structure."""
    ts = family(x, y)
    if not isinstance(ts, TSModel):
        raise ParameterError(f"family({x:g}, {y:g}) returned {type(ts).__name__}, not a TSModel")
    check_model(ts)  # memberships and pairs sampled again for every member
    if ts0 is not None:
        shape = (ts.n_rules, ts.n_states, ts.n_inputs, ts.has_memberships, ts.pairs, ts.max_active, ts.E is None)
        shape0 = (ts0.n_rules, ts0.n_states, ts0.n_inputs, ts0.has_memberships, ts0.pairs, ts0.max_active,
                  ts0.E is None)
        if shape != shape0:
            raise ParameterError(
                f"family({x:g}, {y:g}) returned a model of another size or structure (rules, states, inputs, "
                f"memberships, pairs, max_active, no disturbance: {shape}) than the first member ({shape0}): "
                "every member of a feasibility map must share them")
    return ts


@dataclass(frozen=True, eq=False)
class _MapRow:
    """Worker function of a feasibility map: row i (x = xs[i], every y), with the problem compiled once."""

    token: str
    family: Callable[[float, float], TSModel]
    gains: Callable[[TSModel], ArrayLike] | None
    xs: np.ndarray
    ys: np.ndarray
    relaxation: str
    degree: int
    decay_rate: float
    solver: str
    tolerance: float
    backend: str

    def _compile(self):
        ts0 = _member(self.family, self.xs[0], self.ys[0], None)
        setup0 = setup_for(ts0, None if self.gains is None else check_gains(ts0, self.gains(ts0)), self.relaxation,
                        self.degree)
        built = build_problem(setup0, balance(setup0.As, setup0.Bs), parametric=True, backend=self.backend)
        built.alpha.value = float(self.decay_rate)
        return ts0, built

    def __call__(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        ts0, built = compiled(self.token, self._compile)
        gains, x = self.gains, self.xs[i]
        verified = np.zeros(len(self.ys), dtype=bool)
        margins = np.full(len(self.ys), np.nan)
        for j, y in enumerate(self.ys):
            ts = _member(self.family, x, y, ts0)
            setup = setup_for(ts, None if gains is None else check_gains(ts, gains(ts)), self.relaxation, self.degree)
            built.set_rules(setup)
            # every point solved afresh (no warm start): the same answer whichever worker had which rows
            outcome = built.solve(self.solver) if built.direct is not None else solve(
                built.problem, self.solver, warm_start=False)
            if not outcome.has_solution or built.V.value is None or built.t.value is None:
                continue
            P, _, K, slacks = user_solution(setup, built)
            if not (np.all(np.isfinite(P)) and np.all(np.isfinite(K))):
                continue
            ok, worst, _ = recheck(setup, P, K, slacks, float(self.decay_rate), self.tolerance,
                                   from_synthesis=gains is None)
            verified[j] = ok
            margins[j] = worst
        return verified, margins


def feasibility_map(family, xs, ys, relaxation: str = "wtg1996", *, gains=None, degree: int = 1,
                    decay_rate: float = 0.0, solver: str = "CLARABEL", tolerance: float = 1e-9,
                    backend: str = "direct", executor=None, progress: bool | str = False) -> FeasibilityMap:
    """Certify (``gains`` given) or synthesize (``gains=None``) over the grid ``xs`` x ``ys``.

    Parameters
    ----------
    family : callable
        ``family(x, y) -> TSModel``; every member must have the same sizes and memberships structure.
    xs, ys : array_like
        The grid's values along its two axes (each 1-D, finite).
    gains : callable, optional
        ``gains(ts) -> (r, m, n)`` for analysis maps (e.g. pole placement per rule).
    decay_rate : float
        Require V' <= -2 alpha V at every point (0: plain stability).
    relaxation, degree, solver, tolerance : as in :func:`tsfuzzy.certify`.
    backend : {"direct", "cvxpy"}
        "direct" (default) compiles each point for Clarabel without cvxpy;
        "cvxpy" compiles once with parameters and solves with ``solver``.
    executor : None, concurrent.futures.Executor or dask.distributed.Client
        Where the rows run, as in :func:`tsfuzzy.sweep` (None: this process).
        ``family`` and ``gains`` travel to the workers by cloudpickle (lambdas
        are fine); each worker compiles the problem once. The map is the same
        as serial's, value for value.
    progress : bool or str
        A tqdm progress bar over the rows (a string is its label).

    Returns
    -------
    FeasibilityMap
        The verdict and the re-check's margin at every grid point.

    Raises
    ------
    ParameterError
        Arguments out of range (quoted), a member of another size or
        structure, or ``family`` / ``gains`` that cannot be pickled for a
        process executor. An error raised at a grid point has a note naming its row.
    """
    if not callable(family):
        raise ParameterError(f"family must be a callable family(x, y) -> TSModel, got {family!r}")
    if gains is not None and not callable(gains):
        raise ParameterError(f"gains must be None or a callable gains(ts) -> (r, m, n), got {gains!r}")
    xs, ys = _grid("xs", xs), _grid("ys", ys)
    t0 = time.perf_counter()
    ts0 = _member(family, xs[0], ys[0], None)
    args = check_arguments(ts0, synthesis=gains is None, relaxation=relaxation, degree=degree,
                           decay_rate=decay_rate, tolerance=tolerance, solver=solver, backend=backend)
    if isinstance(args.decay_rate, str):  # "max", the only string check_arguments lets through
        raise ParameterError("feasibility_map needs a fixed decay_rate >= 0 (not 'max')")
    decay_rate = 0.0 if args.decay_rate is None else args.decay_rate
    solver, tolerance, relaxation, degree = args.solver, args.tolerance, args.relaxation, args.degree
    if ts0.E is not None:
        raise ParameterError("feasibility_map maps stability certificates; this family's models have a "
                             "disturbance (E w): use certify or synthesize for invariant ellipsoids")
    setup0 = setup_for(ts0, None if gains is None else check_gains(ts0, gains(ts0)), relaxation, degree)
    task = _MapRow(uuid.uuid4().hex, family, gains, xs, ys, relaxation, degree, float(decay_rate), solver,
                   tolerance, backend)
    try:
        label = "feasibility map rows" if progress is True else progress
        rows = sweep(task, range(len(xs)), executor=executor, progress=label, chunksize=1)
    finally:
        forget(task.token)  # the serial run's compiled problem, in this process
    verified = np.array([r[0] for r in rows], dtype=bool).reshape(len(xs), len(ys))
    margins = np.array([r[1] for r in rows], dtype=float).reshape(len(xs), len(ys))
    mode = "analysis" if gains is not None else "synthesis"
    return FeasibilityMap(xs, ys, setup0.relaxation.name, mode, verified, margins, time.perf_counter() - t0)
