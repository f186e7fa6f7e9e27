"""Why a synthesis (or a certification) failed: which optional requirement binds, and what relaxing it gives.

When :func:`~tsfuzzy.synthesize` or :func:`~tsfuzzy.certify` ends without a
certificate, :func:`explain` re-solves the LMIs without each optional
requirement the user asked for (an input bound |u| <= mu, an output bound
|c x| <= lam, a decay rate alpha) and, for a requirement whose removal makes
them feasible, bisects on its value for the tightest one that is still
feasible. The answer is a tuple of :class:`Explanation` records, each with
one plain sentence; the entries put the sentences into ``cert.reasons`` and
``cert.diagnosis``.

The explanation only explains. A re-solve never turns "not certified" into
a certificate: the failed certificate is returned unchanged apart from its
reasons. A suggested value is one whose re-solve passed the same numpy
re-check a certificate needs, so calling the entry again with it certifies
(up to the other scalings the full search may try first).

Cost: at most :data:`MAX_SOLVES` solver calls (typically one per re-solve
for a stability problem; an invariant ellipsoid tries a few rates alpha and
scalings until one passes, then keeps it). The bisection is skipped when the
first re-solve shows that the requirement is not the one that binds. A
saturated-loop design
(:func:`tsfuzzy.certificates.families.saturated.diagnosis.explain_saturated`)
re-runs its whole search without its gain bound or decay rate, at most
``MAX_SATURATED_CALLS`` times.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...._display import input_unit
from ....lmi.scaling import Scaling, candidate_scalings
from ...core.diagnosis import _HEADROOM, Explanation, _margin_text, _round_out, _safe, explanations
from .search import NO_MARGIN, _probe_cap
from .session import Result, Spec, _rho, _Session

__all__ = ["Explanation", "explain", "explanations", "MAX_SOLVES", "REQUIREMENTS"]

#: the solver calls an explanation may spend, over all its re-solves
MAX_SOLVES = 6
#: the optional requirements of :func:`synthesize` and :func:`certify` that are re-solved without, in order
REQUIREMENTS = ("input_bound", "output_bound", "decay_rate")
#: ellipsoids: the factor by which a bound is relaxed in turn until it is feasible
_LADDER = 4.0
#: the level grid of an ellipsoid search with x0 and an input bound (as in :mod:`.search`)
_LEVELS = np.geomspace(1.0, 1e6, 13)

_TITLES = {"input_bound": "the input bound", "output_bound": "the output bound", "decay_rate": "the decay rate"}


@dataclass(frozen=True, eq=False)
class _Try:
    passed: bool
    margin: float | None
    point: object  # search.Point or None


class _Solver:
    """Re-solves of variants of one Spec, counting solver calls against a budget.

    Scalings: the one the failed search ended on, then the other candidates of
    :func:`~tsfuzzy.lmi.scaling.candidate_scalings`. A stability problem moves on only when the solver gives
    no point or a margin ~ 0 (the sign of a clear margin does not depend on the scaling). An ellipsoid's
    probe caps gamma in scaled coordinates, so there every (alpha, scaling) pair is tried until one passes;
    later re-solves use that pair only.
    """

    def __init__(self, spec: Spec, result: Result, budget: int):
        self.budget, self.used = int(budget), 0
        cands = [result.scaling] + list(candidate_scalings(spec.setup.As, spec.setup.Bs, enabled=spec.scale))
        if spec.input_bound is not None:  # |u| <= mu is stated on the unscaled input (as the search does)
            cands = [Scaling(c.state, np.ones_like(c.input), c.method) for c in cands]
        self.scalings = [c for k, c in enumerate(cands) if not any(c.same_as(o) for o in cands[:k])]
        best = result.best
        rho = _rho(spec.setup)
        self.alphas = [0.2 * rho, 0.03 * rho]  # where bounded-input ellipsoids were found (measured, LuGre servo)
        if best is not None and best.alpha > 0 and spec.setup.ellipsoid:
            self.alphas.append(best.alpha)
        self.pairs: list = []

    def left(self) -> int:
        return self.budget - self.used

    def run(self, spec: Spec, level: float = 1.0) -> _Try:
        """Solve ``spec``: at its decay rate (stability), or the probe at a few rates on ``level`` (ellipsoid)."""
        best = _Try(False, None, None)
        if not spec.setup.ellipsoid:
            rate = float(spec.decay_rate) if isinstance(spec.decay_rate, (int, float)) else 0.0
            for scaling in self.scalings:
                _, p = _Session(spec, scaling).solve(rate, fallback=True)
                self.used += 1
                if p is not None and (p.passed or p.t is None or p.t < NO_MARGIN):
                    return _Try(p.passed, p.t, p)
                best = best if p is None else _Try(False, p.t, p)  # no point, or a margin ~ 0: another scaling
                if self.left() <= 0:
                    break
            return best
        # the probe's cap on gamma is stated in the scaled coordinates, so its margin's sign can depend on the
        # scaling: every (alpha, scaling) pair in turn until one passes; after that only that pair, so that a
        # bisection step costs one solve
        pairs = self.pairs[:1] if self.pairs else [(a, k) for a in self.alphas for k in range(len(self.scalings))]
        for a, k in list(pairs):
            if self.left() <= 0 and best.point is not None:
                break
            scaling = self.scalings[k]
            _, p = _Session(spec, scaling).solve(a, level=level, cap=_probe_cap(spec, scaling))
            self.used += 1
            if p is None:
                continue
            if p.passed:
                self.pairs = [(a, k)]
                return _Try(True, p.t, p)
            if best.margin is None or (p.t is not None and p.t > best.margin):
                best = _Try(False, p.t, p)
        return best


def _without(spec: Spec, names) -> Spec:
    """``spec`` without the requirements ``names`` (a decay rate "max" is the feasibility question at 0)."""
    changes: dict = {}
    if "input_bound" in names:
        changes["input_bound"] = None
    if "output_bound" in names:
        changes["output_bound"] = None
    if "decay_rate" in names or spec.decay_rate == "max":
        changes["decay_rate"] = None
    return replace(spec, **changes)


def _with_value(spec: Spec, name: str, value: float) -> Spec:
    if name == "input_bound":
        return replace(spec, input_bound=float(value))
    if name == "output_bound":
        return replace(spec, output_bound=(spec.output_bound[0], float(value)))  # type: ignore[index]
    return replace(spec, decay_rate=float(value))


def _asked(spec: Spec) -> dict:
    """The optional requirements of ``spec`` that enter its LMIs: {name: requested value}."""
    out: dict = {}
    if spec.input_bound is not None and spec.synthesis:
        out["input_bound"] = float(spec.input_bound)
    if spec.output_bound is not None and spec.synthesis:
        out["output_bound"] = float(spec.output_bound[1])
    if isinstance(spec.decay_rate, (int, float)) and float(spec.decay_rate) > 0:
        out["decay_rate"] = float(spec.decay_rate)
    return out


def _start_level(spec: Spec, P: np.ndarray) -> float:
    """The level of {x^T P x <= L} the bounds are stated on, for the point (P, K)."""
    if spec.x0 is not None:
        start = float(spec.x0 @ P @ spec.x0)
    elif spec.phi is not None:
        start = float(spec.phi) ** 2 * float(np.linalg.eigvalsh(P).max())
    else:
        start = 1.0
    return max(1.0, start) if spec.setup.ellipsoid else start


def _level_of(spec: Spec, P: np.ndarray) -> float:
    """The level a bound is imposed on in a re-solve: 1 (stability: the LMIs scale), or an ellipsoid's grid level.

    An ellipsoid design with x0 states its bounds on an invariant set {V <= L} that holds x0, L on the
    search's grid: the smallest grid level at or above max(1, x0^T P x0).
    """
    if not spec.setup.ellipsoid or spec.x0 is None:
        return 1.0
    start = _start_level(spec, P)
    return float(next((L for L in _LEVELS if L >= start * (1 - 1e-12)), _LEVELS[-1]))


def _achieved(spec: Spec, name: str, point) -> float | None:
    """What a re-checked point achieves for a bound it was not asked for (None: not a bound)."""
    P, K = np.asarray(point.P, dtype=float), np.asarray(point.K, dtype=float)
    try:
        Pinv = np.linalg.inv(P)
    except np.linalg.LinAlgError:
        return None
    L = max(_start_level(spec, P), _level_of(spec, P)) if spec.setup.ellipsoid else _start_level(spec, P)
    if name == "input_bound":
        value = np.sqrt(L) * max(np.sqrt(max(np.linalg.eigvalsh(Kj @ Pinv @ Kj.T).max(), 0.0)) for Kj in K)
    elif name == "output_bound":
        ob = spec.output_bound
        if ob is None:
            return None
        c = np.asarray(ob[0], dtype=np.float64)
        value = np.sqrt(L * max(float(c @ Pinv @ c), 0.0))
    else:
        return None
    return float(value) if np.isfinite(value) and value > 0 else None


def _bisect(solver: _Solver, spec: Spec, name: str, requested: float, start) -> tuple[float | None, float]:
    """(tightest value verified feasible or None, loosest value found infeasible), the others kept."""
    bad = requested
    if name == "decay_rate":
        good: float | None = 0.0  # feasible: the re-solve without the decay rate passed
        while solver.left() > 0:
            mid = 0.5 * (good + bad)  # type: ignore[operator]
            if solver.run(_with_value(spec, name, mid)).passed:
                good = mid
            else:
                bad = mid
        return (_round_out(good, up=False) if good else None), bad
    reach = _achieved(spec, name, start)
    if reach is None or solver.left() <= 0:
        return None, bad
    good = None
    level = _level_of(spec, np.asarray(start.P, dtype=float))
    top = max(reach * _HEADROOM, requested * _HEADROOM)
    # stability: the point without the bound achieves `reach`, so reach * 1.05 is feasible (one solve to verify);
    # ellipsoids: that point's gains are typically huge (the probe's most interior point) and a bound near
    # them is ill-conditioned, so climb from the requested value by factors of 4 up to it
    trial = min(requested * _LADDER, top) if spec.setup.ellipsoid else top
    while solver.left() > 0:
        if solver.run(_with_value(spec, name, trial), level).passed:
            good = trial
            break
        bad = trial
        if trial >= top:
            break
        trial = min(trial * _LADDER, top)
    while good is not None and solver.left() > 0 and good > bad * 1.02:
        mid = float(np.sqrt(good * bad))
        if solver.run(_with_value(spec, name, mid), level).passed:
            good = mid
        else:
            bad = mid
    return (None if good is None else _round_out(good, up=True)), bad


def _describe(name: str, value: float, unit: str = "") -> str:
    if name == "input_bound":
        return f"the input bound |u| <= {value:.4g}{unit}"
    if name == "output_bound":
        return f"the output bound |c x| <= {value:.4g}"
    return f"the decay rate alpha = {value:.4g} 1/s"


def _binding_sentence(name: str, requested: float, trial: _Try, good, bad, unit: str, rates: str) -> str:
    head = (f"without {_describe(name, requested, unit)} the LMIs are feasible ({_margin_text(trial.margin)}, "
            f"re-checked): it is the requirement that binds")
    where = f" at the rate alpha = {rates} 1/s where {good:.3g}{unit} is" if rates and good is not None else ""
    if name == "decay_rate":
        if good is None:
            return head + f"; decay rates down to {bad:.3g} 1/s are not feasible either"
        return head + f"; the largest decay rate found feasible is about {good:.3g} 1/s ({bad:.3g} 1/s is not)"
    if good is None:
        return head + "; no relaxed value was verified within the explanation's solve budget"
    word = "input bound" if name == "input_bound" else "output bound"
    return head + f"; the smallest {word} found feasible is about {good:.3g}{unit} ({bad:.3g}{unit} is not{where})"


def _hint(ts, spec: Spec, solver_margin: float | None = None) -> str:
    """What could make the LMIs feasible when the optional requirements are not the cause.

    With a positive ``solver_margin`` the solver did find a strictly feasible point (it failed the numpy
    re-check by a hair): the problem is ill-conditioned, not infeasible, and the hint says so.
    """
    rel = spec.setup.relaxation.name
    if solver_margin is not None and solver_margin > 0:
        return (f"the solver found a strictly feasible point (margin t = {solver_margin:.3g} in the scaled "
                "problem) that failed the numpy re-check by a hair: the LMIs are probably feasible but "
                "ill-conditioned here (huge gains or a flat P); try scale=True, rescaling the states to similar "
                "magnitudes, a decay rate or an input bound (they keep the gains finite)")
    alt = (f"relaxation='polya' with degree={spec.setup.degree + 1}" if rel == "polya"
           else "relaxation='polya' with degree=2")
    region = bool(getattr(ts, "region", None))
    if not spec.synthesis:
        return (f"these gains admit no common quadratic P under relaxation {rel}; try {alt}, other gains "
                "(synthesize them)" + (" or a smaller region" if region else ""))
    if spec.setup.ellipsoid:
        return (f"no invariant ellipsoid with a common quadratic P exists for this disturbance under relaxation "
                f"{rel}; try {alt}, a smaller disturbance bound w_max" + (" or a smaller region" if region else ""))
    return (f"the rules are not simultaneously stabilizable by PDC with a common quadratic P under relaxation "
            f"{rel}; try {alt}, a local model" + (" or a smaller region" if region else ""))


def _solver_margin(result: Result) -> float | None:
    """The solver's margin t at the failed search's best point, when it had one."""
    best = getattr(result, "best", None)
    t = getattr(best, "t", None)
    return None if t is None else float(t)


@_safe
def explain(ts, spec: Spec, result: Result, *, budget: int = MAX_SOLVES) -> tuple[Explanation, ...]:
    """Explain a failed certificate search: which optional requirement binds, and what relaxing it gives.

    Parameters
    ----------
    ts : TSModel
        The model of the failed call.
    spec : Spec
        The validated arguments of the failed call (:class:`~tsfuzzy.certificates.families.pdc.search.Spec`).
    result : Result
        Its search's result (not passed); its scaling is used for the re-solves.
    budget : int
        Solver calls the explanation may spend (default :data:`MAX_SOLVES`).

    Returns
    -------
    tuple of Explanation
        One record per optional requirement asked for (input bound, output
        bound, decay rate), or a single ``"optional requirements"`` record
        when none was asked or removing all of them does not help.

    Notes
    -----
    One re-solve without each requirement (the others kept). For the first
    whose removal passes, a bisection on its value: a decay rate between 0
    and the one asked; a bound from what the point without it achieves,
    times 1.05 (stability: feasible by construction) or climbing by factors
    of 4 from the one asked (ellipsoids), then geometric halving. The value
    suggested is rounded outward to 3 digits, which keeps it feasible: the
    feasible set only grows as a bound is raised or a rate lowered. When no
    removal alone passes, one re-solve without all of them says whether they
    bind together or are not the cause. Every value called feasible passed
    the numpy re-check; the failed certificate itself is not changed.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[1.0]]], [[[1.0]]], memberships=lambda x: np.ones(x.shape[:-1] + (1,)))
    >>> d = tsf.synthesize(ts, input_bound=0.5, x0=[1.0])  # needs |u| > |a x0| / b = 1
    >>> d.verified, d.certificate.reasons[1].startswith("without the input bound")
    (False, True)
    """
    req = _asked(spec)
    unit = input_unit(getattr(ts, "state_names", ()))
    input_unit_text = f" {unit}" if unit else ""
    solver = _Solver(spec, result, budget)
    rates = ", ".join(f"{a:.3g}" for a in solver.alphas) if spec.setup.ellipsoid else ""
    if not req:
        return (Explanation("optional requirements", None, False, None, None, None,
                            "no optional requirement (input bound, output bound, decay rate) was asked, so none "
                            "is the cause: " + _hint(ts, spec, _solver_margin(result))),)
    names = list(req)
    tries = {n: solver.run(_without(spec, [n])) for n in names}
    binding = [n for n in names if tries[n].passed]
    out = []
    for n in names:
        if n in binding:
            good, bad = _bisect(solver, spec, n, req[n], tries[n].point) if n == binding[0] else (None, req[n])
            at = f"{solver.pairs[0][0]:.3g}" if solver.pairs else ""
            text = (_binding_sentence(n, req[n], tries[n], good, bad, input_unit_text, at) if n == binding[0] else
                    f"without {_describe(n, req[n], input_unit_text)} the LMIs are feasible too "
                    f"({_margin_text(tries[n].margin)}, re-checked): it binds as well (not bisected)")
            out.append(Explanation(n, req[n], True, tries[n].margin, good, bad if good is not None else None, text))
        elif len(names) > 1:
            out.append(Explanation(n, req[n], False, tries[n].margin, None, None,
                                   f"without {_describe(n, req[n], input_unit_text)} alone the LMIs stay infeasible "
                                   f"({_margin_text(tries[n].margin)}): it is not what binds by itself"))
    if not binding:
        every = tries[names[0]] if len(names) == 1 else solver.run(_without(spec, names))
        listed = ", ".join(_TITLES[n] for n in names)
        if every.passed:
            out.append(Explanation("optional requirements", None, True, every.margin, None, None,
                                   f"{listed} bind together: without all of them the LMIs are feasible "
                                   f"({_margin_text(every.margin)}), without any one alone they are not; "
                                   "relax more than one"))
        elif spec.setup.ellipsoid:
            out.append(Explanation("optional requirements", None, False, every.margin, None, None,
                                   f"without the optional requirements ({listed}) no invariant ellipsoid was found "
                                   f"either at the rates alpha = {rates} 1/s tried ({_margin_text(every.margin)}): "
                                   "they are probably not the cause (the same call without them searches every "
                                   "rate); " + _hint(ts, spec, _solver_margin(result))))
        else:
            out.append(Explanation("optional requirements", None, False, every.margin, None, None,
                                   f"infeasible even without the optional requirements ({listed}; "
                                   f"{_margin_text(every.margin)}): they are not the cause; "
                                   + _hint(ts, spec, _solver_margin(result))))
    return tuple(replace(e, solves=solver.used) for e in out)
