"""The search behind :func:`~tsfuzzy.certify` and :func:`~tsfuzzy.synthesize`.

One *search* solves the LMIs of :mod:`tsfuzzy.certificates.families.pdc.formulation` in
one state/input scaling: a single solve (fixed decay rate), a bisection on
the decay rate (the GEVP of Boyd et al. 1994, sec. 5.1), or, for an invariant
ellipsoid, a grid on alpha (and on the level L with x0 and an input bound)
refined around the best point. Every solved point is re-checked in numpy in
the user's coordinates (:func:`~tsfuzzy.certificates.families.pdc.formulation.recheck`);
only a point that passes can be returned as certified.

No false "not certified" from numerics:

* **Scalings.** A scaling is a congruence, so it changes how well the solver
  does, never what is proved. When a search ends without a certificate and
  the solver did not prove infeasibility, the next scaling of
  :func:`~tsfuzzy.lmi.scaling.candidate_scalings` is tried (balance,
  closed-loop balance, identity); the certificate records the one that
  proved it.
* **Centering.** The smallest ellipsoid bound is typically approached by
  flat ellipsoids and unbounded gains, a point that fails the re-check by a
  hair. Such a point is re-solved with gamma <= (1 + delta) gamma_min,
  maximizing the margin t of every LMI (and t I <= V), delta escalating
  through :data:`DELTAS` until the re-check passes: the bound grows by at
  most sqrt(1 + delta).
* **Inaccurate answers.** A stability solve that the solver reports as
  inaccurate is re-checked first; a point that passes is used as it is (the
  re-check alone decides), and only one that does not pass goes to the
  second solver (``fallback_solver``, through cvxpy).
* **Stability centering.** Maximizing the margin t ends on the boundary
  (X's smallest eigenvalue = t, gains ~ 1 / t), which can fail the
  re-check by a factor of 1e3 on a problem with a clear margin. Such a
  point (and a stability solve's inaccurate answer, re-checked too) is
  re-solved as the analytic center at margin t / 10 (synthesis,
  :func:`.centering.analytic_center`), then with faster decay rates, re-checked at
  the requested one (:func:`.centering.decay_centering`). Measured by
  ``benchmarks/false_negatives.py``: 8 of 145 robustly feasible random
  syntheses not certified before, 1 after.
* **Graded conditions.** A point that needs huge gains (a polytope barely
  stabilized by one common gain) has analysis matrices G^T P + P G with
  eigenvalues from -1e-3 to -1e7, a margin of 1e-10 relative to their
  diagonal. When every centering step failed, the points in hand are
  re-checked once more with the congruence by P^-1, the synthesis
  coordinates the solver worked in (:func:`.centering.with_congruence`,
  :mod:`.congruence`: exact). Last, because a centering step's point, when
  it passes, has smaller gains (1.1e3 against 8.6e3 for the maximizing
  point, tests/test_false_negatives.py). Measured: 2 of 200 robustly
  feasible (seed 0) not certified before, 0 after.
* **Verdict.** A failed search says "infeasible" (the solver proved it, or
  the largest margin is <= 0) or "numerically marginal" (a point with a
  positive margin exists but failed the re-check under every scaling).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Iterator, TypeGuard

import numpy as np

from ....exceptions import ParameterError
from ....lmi.scaling import Scaling, iter_candidate_scalings
from ....lmi.solvers import SolveOutcome
from ...core.search import refine
from .centering import analytic_center, decay_centering, with_congruence
from .session import Point, Result, Spec, _rho, _Session

__all__ = ["Spec", "Point", "Result", "search", "failure_reason", "DELTAS"]

#: relative slacks of the centering step on gamma = bound^2, tried in turn
DELTAS = (1e-6, 1e-4, 1e-2, 1e-1, 1.0)
#: a stability search whose margin is below this proves nothing can be found by another scaling
NO_MARGIN = -1e-6
#: at most this many solves go to the second solver in an ellipsoid search
MAX_FALLBACK = 4


# --- the searches of one scaling -------------------------------------------------------------------

def _better(p: Point | None, q: Point | None) -> bool:
    """Is verified point p better (smaller bound) than q?"""
    if p is None or not p.passed:
        return False
    if q is None:
        return True
    if p.bound is None or q.bound is None:
        raise ParameterError("only points with an output bound (ellipsoids) are compared by their bound")
    return p.bound < q.bound


@dataclass(frozen=True)
class _Unverified:
    """A solve whose smallest gamma did not verify (a point that failed the re-check, or an inaccurate answer)."""

    alpha: float
    level: float
    gamma: float


def _unverified(session: _Session, outcome: SolveOutcome, p: Point | None, alpha, level) -> _Unverified | None:
    """The solver's gamma at a point that did not verify, when it has one (an inaccurate answer's too)."""
    if p is not None and p.passed:
        return None
    gamma = p.gamma if p is not None else None
    if gamma is None and outcome.group == "inaccurate":
        value = session.built(level).gamma.value
        gamma = None if value is None else float(np.asarray(value).ravel()[0])
    if gamma is None or not np.isfinite(gamma) or gamma <= 0:
        return None
    return _Unverified(float(alpha), float(level), float(gamma))


def _center(session: _Session, u: _Unverified, best: Point | None) -> Point | None:
    """The centering step at u's alpha and level: gamma <= (1 + delta) gamma_min for each delta in turn.

    Stops at the first delta whose point passes the re-check, or when the cap
    would not improve on ``best``.
    """
    for delta in DELTAS:
        cap = u.gamma * (1.0 + delta)
        if best is not None and np.sqrt(cap) >= best.bound:
            return None
        _, q = session.solve(u.alpha, level=u.level, cap=cap)
        if q is not None and q.passed:
            return q
    return None


def _worth_centering(u: _Unverified | None, best: Point | None) -> TypeGuard[_Unverified]:
    return u is not None and (best is None or np.sqrt(u.gamma) < best.bound)


def _probe_cap(spec: Spec, scaling: Scaling) -> float:
    """A cap on gamma = bound^2 that no sensible ellipsoid reaches (scaled coordinates: unit extents)."""
    cs = np.asarray(spec.c, dtype=float) * scaling.state
    return 1e8 * max(float(cs @ cs), 1.0)


def _ellipsoid(session: _Session, fallback: bool = True):
    """Alpha grid (x level grid), probes, centering of the best unverified points, refinement.

    At each alpha, the smallest bound (minimize gamma); where that solve gives
    no point, the *probe*: the centering step with a cap no ellipsoid
    reaches, i.e. the largest margin t of every LMI, a problem that is always
    feasible (t may be negative) and that the solver answers well. Its point
    is a candidate; t <= 0 says that no invariant ellipsoid exists at that
    alpha. Returns (best, last outcome, margins of the probes).
    """
    spec = session.spec
    rho = _rho(spec.setup)
    # with x0 and an input bound, the bound must hold on an invariant level set {V <= L} that holds x0:
    # L is searched on a grid together with alpha (both enter bilinearly)
    levels = [1.0] if (spec.x0 is None or spec.input_bound is None) else list(np.geomspace(1.0, 1e6, 13))
    n_alpha = 28 if len(levels) == 1 else 12
    grid = spec.alphas if spec.alphas is not None else np.geomspace(1e-4 * rho, 2.0 * rho, n_alpha)
    cap = _probe_cap(spec, session.scaling)
    best, last, failed, unsolved, margins, near = None, None, [], [], [], []
    for L in levels:
        for a in grid:
            last, p = session.solve(a, level=L)
            u = _unverified(session, last, p, a, L)
            if u is not None:
                near.append(u)
            if p is None:
                last, p = session.solve(a, level=L, cap=cap)
                if p is not None:
                    margins.append(p.t)
                elif last.group != "infeasible":
                    unsolved.append((a, L))
            if p is not None and p.passed:
                best = p if _better(p, best) else best
            elif p is not None and not (p.centered and p.t <= 0):
                failed.append(p)
    # the solver's smallest bounds that failed the re-check by a hair: center them
    for u in sorted(near, key=lambda v: v.gamma)[:3]:
        if _worth_centering(u, best):
            q = _center(session, u, best)
            best = q if _better(q, best) else best
    if best is None and fallback:  # nothing verified: the points no solve answered, again with the second solver
        for a, L in unsolved[:MAX_FALLBACK]:
            last, p = session.solve(a, level=L, cap=cap, fallback=True)
            if p is not None and p.passed:
                best = p if _better(p, best) else best
            elif p is not None:
                margins.append(p.t)
                failed.append(p)
    if best is not None and spec.alphas is None:  # refine around the best grid point
        for a in np.geomspace(best.alpha / 1.4, best.alpha * 1.4, 7):
            o, p = session.solve(a, level=best.level)
            u = _unverified(session, o, p, a, best.level)
            if p is not None and p.passed:
                best = p if _better(p, best) else best
            elif _worth_centering(u, best):
                q = _center(session, u, best)
                if q is not None and _better(q, best):
                    best = q
    if best is None and failed:
        best = max(failed, key=lambda q: q.worst)
    return best, last, tuple(margins)


def _max_decay(session: _Session):
    """The largest decay rate alpha with a verified certificate: doubling by 4, then bisection."""
    last, p = session.solve(0.0, fallback=True)
    best = p
    if p is None or not p.passed:
        return best, last
    found = [p]

    def passes(alpha: float) -> bool:
        _, q = session.solve(alpha, fallback=True)
        if q is not None and q.passed:
            found.append(q)
            return True
        return False

    lo, hi = 0.0, 1.0
    while passes(hi):
        lo, hi = hi, 4.0 * hi
        if hi > 1e8:
            break
    refine(passes, lo, hi, steps=30, done=lambda good, bad: bad - good <= 1e-3 * max(bad, 1e-9))
    return found[-1], last


def _one_scaling(spec: Spec, scaling: Scaling, fallback: bool = True):
    """(best, last outcome, tally, margins): margins are the largest margins t found (stability, probes).

    ``fallback=False``: no second solver for an ellipsoid search that verified nothing.
    """
    session = _Session(spec, scaling)
    if spec.setup.ellipsoid:
        best, last, margins = _ellipsoid(session, fallback)
    else:
        if spec.decay_rate == "max":
            session.congruence = True  # every alpha's point is re-checked in full: the largest rate is asked
            best, last = _max_decay(session)
        else:
            alpha = 0.0 if spec.decay_rate is None else float(spec.decay_rate)
            last, best = session.solve(alpha, fallback=True)
            if best is not None and not best.passed and best.t is not None and best.t > 0:
                center = analytic_center(session, best, alpha) if spec.synthesis else None
                if center is not None and center.passed:
                    best = center
                else:
                    best = decay_centering(session, alpha) or with_congruence(session, (center, best)) or best
        margins = () if best is None or best.t is None else (best.t,)
    return best, last, session.tally, margins


def _extent_scaling(spec: Spec, scaling: Scaling) -> Scaling:
    """Ellipsoids: a trial solve, then a per-state rescaling so that the trial ellipsoid is of unit size.

    The ellipsoid's size is set by the disturbance, not by A. Any solved
    point will do (it only sets the scaling); powers of two.
    """
    session = _Session(spec, scaling)
    trial = ([spec.alphas[len(spec.alphas) // 2]] if spec.alphas is not None else [])
    for a in trial + list(np.geomspace(0.05, 2.0, 5) * _rho(spec.setup)):
        outcome, _ = session.solve(a)
        if spec.setup.analysis and outcome.group not in ("solution", "inaccurate"):
            continue  # the direct backend returns the iterate of an infeasible or failed solve: no extents
        V = session.built().V.value
        if V is not None:
            dv = np.abs(np.diag(V))
            if np.all(np.isfinite(dv)) and np.all(dv > 0):
                kappa = np.sqrt(dv) if not spec.setup.analysis else 1.0 / np.sqrt(dv)
                kappa = 2.0 ** np.round(np.log2(np.clip(kappa, 2.0**-40, 2.0**40)))
                return Scaling(scaling.state * kappa, scaling.input, scaling.method + ", ellipsoid extents")
            break
    return scaling


def _extents_of(P: np.ndarray, scaling: Scaling) -> Scaling | None:
    """The scaling (powers of two) in which the ellipsoid x^T P x <= 1 has unit extents, or None."""
    try:
        e = np.sqrt(np.diag(np.linalg.inv(P)))
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(e)) or not np.all(e > 0):
        return None
    state = 2.0 ** np.round(np.log2(np.clip(e, 2.0**-60, 2.0**60)))
    tag = ", best-point extents"
    method = scaling.method if scaling.method.endswith(tag) else scaling.method + tag
    return Scaling(state, scaling.input, method)


#: analysis ellipsoids: at most this many re-searches in the extents of the best point found
MAX_RESCALE = 3


def _rescaled_searches(spec: Spec, scaling: Scaling, first):
    """Analysis ellipsoids: search again in the coordinates where the best verified ellipsoid has unit extents.

    The scaled problem bounds V = D P D by 1e6 I and keeps V >= 1e-9 I, both
    absolute: in the scaling of the trial ellipsoid (a poor decay rate, often
    much larger than the optimum) the optimum's V can exceed 1e6 I, and the
    search then ends on a looser ellipsoid than the LMIs admit (measured: 4.4x
    on the LuGre servo). In the best point's own extents the optimum is well
    inside the box; repeat while the bound improves. Every point is re-checked
    as before: this only changes which congruence the solver sees.
    Returns (best, last, tally, margins, scaling) of the best search.
    """
    best, last, tally, margins = first
    tally, margins = Counter(tally), list(margins)
    for _ in range(MAX_RESCALE):
        new = _extents_of(best.P, scaling)
        if new is None or new.same_as(scaling):
            break
        b2, l2, t2, m2 = _one_scaling(spec, new, fallback=False)  # a certified point is in hand already
        tally.update(t2)
        margins += list(m2)
        if not _better(b2, best):
            break
        improved = b2.bound < best.bound * (1.0 - 1e-4)
        best, last, scaling = b2, l2, new
        if not improved:
            break
    return best, last, tally, tuple(margins), scaling


def _no_margin(margins) -> bool:
    """The solver's largest margins are all <= 0: no strictly feasible point (at any alpha tried)."""
    return bool(margins) and max(margins) <= 0


def _retry(best: Point | None, tally: Counter, margins) -> bool:
    """Is another scaling worth a try? Not when the solver proved infeasibility or found no margin > 0.

    A margin is the solver's largest t with V <= rho I (stability) or the
    probe's (ellipsoids): its sign does not depend on the scaling, only its
    accuracy does, so a clearly negative one ends the search.
    """
    if best is not None and best.passed:
        return False
    if tally and set(tally) == {"infeasible"}:
        return False
    if best is None and margins and max(margins) < NO_MARGIN:
        return False
    if best is not None and best.t is not None and not best.centered and best.t < NO_MARGIN:
        return False
    return True


def _candidates(spec: Spec) -> Iterator[Scaling]:
    """The scalings of :func:`~tsfuzzy.lmi.scaling.candidate_scalings` in turn, each computed when reached.

    With an input bound the input is left unscaled (duplicates dropped); an
    ellipsoid's first scaling is refined by a trial solve (:func:`_extent_scaling`).
    """
    seen: list[Scaling] = []
    for sc in iter_candidate_scalings(spec.setup.As, spec.setup.Bs, enabled=spec.scale):
        if spec.input_bound is not None:  # |u| <= mu is stated on the unscaled input
            sc = Scaling(sc.state, np.ones_like(sc.input), sc.method)
            if any(sc.same_as(o) for o in seen):
                continue
        seen.append(sc)
        if len(seen) == 1 and spec.setup.ellipsoid and spec.scale:
            sc = _extent_scaling(spec, sc)
        yield sc


def search(spec: Spec) -> Result:
    """Search every candidate scaling in turn until one is certified (or retrying cannot help)."""
    setup = spec.setup
    total: Counter[str] = Counter()
    tried, all_margins = [], []
    first = None
    for scaling in _candidates(spec):
        best, last, tally, margins = _one_scaling(spec, scaling)
        if setup.ellipsoid and setup.analysis and spec.scale and best is not None and best.passed:
            best, last, tally, margins, scaling = _rescaled_searches(spec, scaling, (best, last, tally, margins))
        total.update(tally)
        tried.append(scaling.method)
        all_margins += list(margins)
        if best is not None and best.passed:
            return Result(best, last, tuple(sorted(total.items())), scaling, tuple(tried), tuple(all_margins))
        # keep the most informative failure: a point over none, a larger re-check margin
        if first is None or (best is not None and (first[0] is None or best.worst > first[0].worst)):
            first = (best, last, scaling)
        if not _retry(best, tally, margins):
            break
    if first is None:
        raise ParameterError("the certificate search had no candidate scaling to try")
    best, last, scaling = first
    return Result(best, last, tuple(sorted(total.items())), scaling, tuple(tried), tuple(all_margins))


def failure_reason(spec: Spec, result: Result) -> tuple[str, str]:
    """(status, reason) of a search that certified nothing: infeasible, numerically marginal, or the solver."""
    out, best = result.last, result.best
    name = spec.setup.relaxation.name
    tally = dict(result.tally)
    tried = " then ".join(result.tried)
    status = "not certified"
    where = " at every alpha the solver answered" if spec.setup.ellipsoid else ""
    if _no_margin(result.margins) and (best is None or best.t is None or best.t <= 0):
        t = max(result.margins)
        if t < NO_MARGIN:
            why = (f"infeasible (no margin > 0): the largest margin the solver found is t = {t:.3g} <= 0 "
                   f"for relaxation {name}{where}")
        else:
            why = (f"infeasible to the solver's accuracy (no margin > 0): the largest margin the solver found is "
                   f"t = {t:.3g}, zero within {-NO_MARGIN:g}, for relaxation {name}{where}: no strictly feasible "
                   "point that a re-check could accept")
    elif best is not None:
        size = "" if best.bound is None else f", bound {best.bound:.4g}"
        margin = "" if best.t is None else f", margin t = {best.t:.3g}"
        why = (f"numerically marginal: the solver found a point{margin}{size} but it fails the independent "
               f"re-check (worst margin {best.worst:.3g} < tolerance {spec.tolerance:g}) in every scaling tried "
               f"({tried})" + (" and every centering step" if spec.setup.ellipsoid else ""))
    elif out is not None and out.group == "inaccurate" and not tally.get("infeasible"):
        status, why = "solver inaccurate", f"the solver's answer is inaccurate ({out.solver_status})"
    elif out is not None and out.group == "error" and not tally.get("infeasible"):
        status, why = "solver error", f"the solver failed ({out.solver_status}: {out.message})"
    elif tally.get("infeasible"):
        why = (f"infeasible: the solver proved the LMIs infeasible for relaxation {name} "
               f"({tally['infeasible']} of {result.n_solves} solves)")
    else:
        why = f"no certificate for relaxation {name} ({out.solver_status if out is not None else 'not solved'})"
    if result.n_solves > 1:  # a search (alpha grid, bisection, scalings): say what every solve gave
        if tally.get("solution") or tally.get("infeasible"):
            status = "not certified"
        said = {"solution": "returned a point", "infeasible": "proved infeasible", "inaccurate": "inaccurate",
                "error": "failed"}
        why += f"; over {result.n_solves} solves: " + ", ".join(f"{v} {said.get(k, k)}"
                                                               for k, v in sorted(tally.items()))
    return status, why
