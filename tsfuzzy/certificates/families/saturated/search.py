"""The search of the saturated certificates: scalings, the rate grid, step 1, centering and the re-check.

Each point is solved twice: the objective's optimum f* (step 1, the problem
of :func:`tsfuzzy.certificates.families.saturated.build.build`), then the most
interior point (max t, every LMI <= -t I or >= t I) with f <= f* relaxed by
each of DELTAS in turn, so that the numpy re-check passes with a margin (the
optimum itself is on the boundary). The states are scaled to the extents of a
trial interior point first; the balance and identity scalings follow when
that fails.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ....lmi.scaling import Scaling, identity, input_scale
from ....lmi.solvers import solve
from ...core.search import first_clear_pass, record
from .build import build, user_point

__all__ = ["solve_points", "DELTAS"]

#: relaxations of the objective's optimum tried by the centering step, in turn
DELTAS = (1e-4, 1e-2, 1e-1, 0.5)


def _extent_scaling(prob, grid, rounds: int = 4):
    """Trial solves of the most interior point (max t, objective free), each rescaling the states to its extents.

    The interior point is well posed where the optimum of the objective is
    not (it is approached by flat ellipsoids and unbounded gains). A state
    whose extent is below the solver's resolution in the current scaling
    (1e-6 of the largest diagonal entry) is given that resolution, and
    resolved in the next round.
    """

    sc = prob["scaling"]
    found = None
    alphas = grid if len(grid) <= 4 else grid[:: max(len(grid) // 5, 1)]
    for _ in range(rounds):
        trial = build(dict(prob, scaling=sc), True)
        trial["params"]["cap"].value = 1e6  # objective free (1e30 trips a Clarabel panic in its chordal decomposition)
        best = None
        for al in alphas:
            trial["params"]["alpha"].value = float(al)
            o = solve(trial["problem"], prob["solver"])
            usable = o.group in ("solution", "inaccurate") and trial["X"].value is not None
            dX = np.diag(np.asarray(trial["X"].value, dtype=float)) if usable else np.zeros(0)
            # an inaccurate trial may hold a diagonal <= 0 or NaN: it gives no scale (measured: NaN factors that
            # made the next solve raise "Problem data contains NaN or Inf")
            usable = usable and dX.size > 0 and bool(np.all(np.isfinite(dX))) and float(dX.max()) > 0
            if usable and (best is None or trial["t"].value > best[0]):
                best = (float(trial["t"].value), np.sqrt(np.maximum(dX, 1e-6 * dX.max())) * sc.state)
        if best is None:
            break
        d = 2.0 ** np.round(np.log2(best[1]))
        if np.array_equal(d, sc.state):
            found = sc
            break
        sc = Scaling(d, input_scale(prob["A"], prob["B"], d), prob["scaling"].method + ", ellipsoid extents")
        found = sc
    return found


def solve_points(prob, grid, tolerance, recheck, largest_level):
    """The search of :func:`_search`, then, if nothing is certified, the same with the output extent not normalized.

    Measured: normalizing c in gamma >= c X c^T (scaled coordinates) gives the
    LuGre flagship its better margin (3.8e-9 against 2.0e-9) and final bound
    (1.65 mm against 1.91 mm), but leaves the Stribeck twin's rate-0
    certificate numerically marginal, which the unnormalized objective
    certifies; each is tried, the normalized first.
    """
    out = _search(prob, grid, tolerance, recheck, largest_level)
    if out["solution"] is None and prob["E"] is not None:
        again = _search(dict(prob, normalized=False), grid, tolerance, recheck, largest_level)
        again["seconds"] += out["seconds"]
        if again["solution"] is not None:
            return again
    return out


def _search(prob, grid, tolerance, recheck, largest_level):
    """Search in the extents scaling of a trial solve, then (if that fails) in the balance scaling."""
    first = dict(prob)
    sc = _extent_scaling(prob, grid)
    out = None
    if sc is not None:
        prob2 = dict(prob, scaling=sc)
        out = _solve_points(prob2, grid, tolerance, recheck, largest_level)
        out["scaling"] = sc
        if out["solution"] is not None:
            # one more pass in the scaling of the certified ellipsoid itself (the interior point of the trial
            # is larger than the optimum's, and the optimum is then resolved less accurately); the better
            # certified objective is kept
            ext = np.sqrt(np.diag(np.linalg.inv(out["solution"].P)))
            d = 2.0 ** np.round(np.log2(ext))
            if not np.array_equal(d, sc.state):
                sc2 = Scaling(d, input_scale(prob["A"], prob["B"], d), sc.method + ", refined")
                out2 = _solve_points(dict(prob, scaling=sc2), grid, tolerance, recheck, largest_level)
                out2["scaling"] = sc2
                if out2["solution"] is not None and _objective(prob, out2) < _objective(prob, out):
                    out2["seconds"] += out["seconds"]
                    return out2
            return out
    out2 = _solve_points(first, grid, tolerance, recheck, largest_level)
    out2["scaling"] = prob["scaling"]
    if out2["solution"] is None and out is not None:
        out2["seconds"] += out["seconds"]
    if out2["solution"] is None and prob["scaling"].method != "identity":
        # last, no scaling at all: a balancing can send an integrator-like state's factor far from the others
        # (measured: the Stribeck servo with a setpoint rate certifies only unscaled)
        n, m = prob["A"].shape[1], prob["B"].shape[2]
        out3 = _solve_points(dict(prob, scaling=identity(n, m)), grid, tolerance, recheck, largest_level)
        out3["scaling"] = identity(n, m)
        out3["seconds"] += out2["seconds"]
        if out3["solution"] is not None:
            return out3
    return out2


def _objective(prob, out):
    """The certified objective of a result, smaller is better (in user coordinates)."""
    sol = out["solution"]
    Pinv = np.linalg.inv(sol.P)
    if prob["E"] is not None:
        return float(prob["c"] @ Pinv @ prob["c"])
    c = out["level"]
    shp = prob["shape"]
    if shp is not None and shp[0] == "direction":
        return -c / float(shp[1] @ sol.P @ shp[1])
    if shp is not None:
        return -c * float(np.linalg.eigvalsh(np.linalg.solve(shp[1], Pinv)).min())
    return -float(np.linalg.slogdet(c * Pinv)[1])


def _optimum(prob, out, b, center, alpha, accept=("solution", "inaccurate")):
    """Step 1's optimum f* at ``alpha`` (None when it fails).

    The optimum only sets the cap of the centering step (an inaccurate one
    too): what is certified is the centered point, re-checked in numpy. When
    step 1 fails (e.g. Clarabel on log det with given gains), the interior
    point's objective is a cap that is feasible, so the centering step still
    certifies that point (less optimized).
    """
    solver = prob["solver"]
    b["params"]["alpha"].value = float(alpha)
    o = solve(b["problem"], solver)
    record(out, o, solver_message=o.message)
    if o.group in accept and b["f"].value is not None:
        return float(b["f"].value)
    if center is not None:
        center["params"]["alpha"].value = float(alpha)
        center["params"]["cap"].value = 1e6
        o = solve(center["problem"], solver)
        out["seconds"] += o.seconds
        if o.has_solution and center["t"].value is not None and center["t"].value > 0:
            return float(center["f"].value)
    return None


def _gain_bounded(prob, out, alpha, kappa):
    """(f*, centering problem) with ||K_j|| <= kappa at ``alpha``, or None.

    A convex-concave iteration on X^2 >= X0 X + X X0 - X0^2 (any X0 gives a
    sufficient condition): interior points (max t, objective free) while
    kappa is lowered from the unconstrained gains' size to the bound, then the
    objective's optimum at the bound and its interior point.
    """
    solver = prob["solver"]
    free = build(prob, True)
    free["params"]["alpha"].value = float(alpha)
    free["params"]["cap"].value = 1e6
    if not solve(free["problem"], solver).has_solution:
        return None
    sol0 = user_point(prob, free, alpha)
    X0 = np.linalg.inv(sol0.P)
    k_now = max(float(max(np.linalg.norm(Kj, 2) for Kj in sol0.K)), kappa)
    reached = False
    for kap in list(np.geomspace(2.0 * k_now, kappa, 8)) + [kappa] * 2:  # X0 strictly inside at first
        g = build(prob, True, (X0, kap))
        g["params"]["alpha"].value = float(alpha)
        g["params"]["cap"].value = 1e6
        o = solve(g["problem"], solver)
        out["seconds"] += o.seconds
        # an inaccurate answer is only a linearization point here (what is certified is re-checked)
        if o.group not in ("solution", "inaccurate") or g["t"].value is None or g["t"].value <= 0:
            break
        X0 = np.linalg.inv(user_point(prob, g, alpha).P)
        reached = kap == kappa
    if not reached:
        return None
    fstar = _optimum(prob, out, build(prob, False, (X0, kappa)), None, alpha)
    return None if fstar is None else (fstar, build(prob, True, (X0, kappa)))


def _centered(prob, out, center, fstar, alpha, obj_kind, tolerance, recheck, largest_level):
    """The most interior point with f <= f* relaxed by each of DELTAS, re-checked; the first clear pass, or the
    first pass at all (a dict for ``out``), or None."""
    if not np.isfinite(fstar):  # no finite optimum to relax (cvxpy 1.5 refuses an infinite parameter)
        return None

    def points() -> Iterator[dict | None]:
        for delta in DELTAS:
            cap = fstar + (np.log1p(delta) if obj_kind == "logdet" else delta * max(abs(fstar), 1e-300))
            center["params"]["alpha"].value = float(alpha)
            center["params"]["cap"].value = float(cap)
            o = solve(center["problem"], prob["solver"])
            record(out, o, solver_message=o.message)
            if not o.has_solution:
                yield None
                continue
            sol = user_point(prob, center, alpha)
            c = largest_level(sol.P, sol.K, sol.G, prob["u_max"], prob["box"])
            # the certified level: just inside the largest (a margin for the re-check of the region LMIs);
            # with no saturation and no region every level is certified, and 1 is reported
            level = float(c * (1 - 1e-6)) if np.isfinite(c) else 1.0
            passed, worst, rows = recheck(prob, sol, level, tolerance)
            if prob["E"] is not None and level < 1.0:
                passed = False
            out.update(last=sol, worst=worst, rows=rows)
            yield dict(solution=sol, level=level, rows=rows, worst=worst, status="certified") if passed else None

    # a clear pass (not barely passing) stops the relaxation of the objective
    return first_clear_pass(points(), lambda found: found["worst"], tolerance)


def _solve_points(prob, grid, tolerance, recheck, largest_level):
    """Step 1 over the alpha grid (refined), then centering and the numpy re-check at the best points."""
    kappa = prob["kappa"] if prob["K"] is None else None
    out = {"solution": None, "status": "not certified", "group": "not run", "solver_status": "not run",
           "seconds": 0.0, "why": "no point was solved"}
    step1 = build(prob, False)
    center = build(prob, True)
    vals = [(_optimum(prob, out, step1, center, al), al) for al in grid]
    if len(grid) > 1:
        ok = [k for k, (v, _) in enumerate(vals) if v is not None]
        if ok:
            kb = min(ok, key=lambda k: vals[k][0])
            lo = grid[max(kb - 1, 0)]
            hi = grid[min(kb + 1, len(grid) - 1)]
            vals += [(_optimum(prob, out, step1, center, al), al) for al in np.geomspace(lo, hi, 7)[1:-1]]
    solved = sorted([(v, al) for v, al in vals if v is not None])
    if not solved:
        if out["group"] == "infeasible":
            out["why"] = (f"the saturation LMIs are infeasible (solver: {out['solver_status']}) at every rate "
                          "tried: no ellipsoid of this form is certified with these limits")
        elif out["group"] == "error":  # the solver failed (or crashed) at the last rate tried
            out["status"] = "solver error"
            out["why"] = (f"the solver failed ({out['solver_status']}: {out.get('solver_message', '')}) at the last "
                          "rate tried, and no rate gave a solution; not proved infeasible")
        else:
            out["why"] = (f"no rate tried gave a solution (last solver status: {out['solver_status']}); "
                          "not proved infeasible")
        return out
    out["why"] = "every solved point failed the numpy re-check (numerically marginal)"
    for fstar, al in solved[:3]:
        point = center
        if kappa is not None:
            bounded = _gain_bounded(prob, out, al, kappa)
            if bounded is None:
                out["why"] = (f"gain_bound={kappa:g} could not be met (the gain-bound LMIs, linearized at the "
                              "previous point, are infeasible here; not proved infeasible)")
                continue
            fstar, point = bounded
        found = _centered(prob, out, point, fstar, al, step1["obj_kind"], tolerance, recheck, largest_level)
        if found is not None:
            out.update(found)
            return out
    return out
