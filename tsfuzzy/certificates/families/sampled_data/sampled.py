"""A sampled-data PDC law certified on the continuous TS model: certify, synthesize, the largest period.

The LMIs are in :mod:`.lmis` (the input-delay approach). Each solve
maximizes the strictness margin t (every condition <= -t I, P and the Park
block >= t I, trace(P) + trace(R) <= n as normalization: the LMIs are
homogeneous) in a diagonal state scaling (a congruence, tried in turn as
every family does: :func:`~tsfuzzy.certificates.core.search.rule_scalings`),
and the point found is mapped back to the user's coordinates and re-checked
there in numpy with a rounding bound (:mod:`tsfuzzy.certificates.core.verify`),
which alone decides.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

from ...._validation import check_real
from ....exceptions import ParameterError
from ....lmi.direct import sym
from ....lmi.scaling import identity
from ....lmi.solvers import solve
from ...core.arguments import check_arguments, check_model, fixed_decay_rate
from ...core.caveats import caveats
from ...core.certificate import Certificate
from ...core.common import (Design, base_fields, check_gains, necessary_conditions, refusal_certificate,
                            region_of_attraction, setup_for)
from ...core.evidence import Evidence, names_and_units
from ...core.input_level import check_input_bound, input_bounded_region
from ...core.search import refine, rule_scalings, widen
from ...core.verify import check_negative, definiteness_margin, rounding_error
from .lmis import REFERENCE, analysis_blocks, park_block, synthesis_blocks

__all__ = ["certify_sampled", "synthesize_sampled", "max_sampling_period", "SampledPeriod", "recheck",
           "check_period", "held_spectral_radius", "scope_clause", "SAMPLED_MARK", "EPSILONS"]

#: the descriptor scalars eps (P3 = eps P2) the synthesis tries, times T
EPSILONS = (1.0, 0.3, 3.0, 0.1, 10.0)


def check_period(sampling_period) -> float:
    """T > 0, finite: the longest time between two samples."""
    return check_real("sampling_period", sampling_period, minimum=0.0, strict_minimum=True)


def _exact(T: float) -> str:
    """T as %g when that is exact, else in full (a scope never states a longer period than was proved)."""
    return f"{T:g}" if float(f"{T:g}") == T else repr(T)


#: what every sampled-data scope says once, and no other family's scope says
SAMPLED_MARK = "under the sampled-data law"


def scope_clause(T: float) -> str:
    """What a sampled-data certificate covers, with its period (the file's re-check finds it in the scope)."""
    return (f"{SAMPLED_MARK} u(t) = -sum_j h_j(x(t_k)) K_j x(t_k) held between samples, t_0 = 0, for "
            f"every sampling sequence with t_(k+1) - t_k <= {_exact(T)} s (aperiodic, jitter included; premises "
            "sampled too); V is the Lyapunov-Krasovskii functional x^T P x + T int int x'^T R x' + (T - tau) int "
            "x'^T U x', common to every rule")


def _delays(Bs, K, gain_index, rules: int) -> list[list[np.ndarray]]:
    """Ads[i][p] = -B_i K_p for every rule i and every gain p the law may hold (sampled premises)."""
    gains = sorted({gain_index(j) for j in range(rules)})
    return [[-B @ K[p] for p in gains] for B in Bs]


def held_spectral_radius(A, B, K, T: float) -> float:
    """Spectral radius of x(k+1) = (e^{AT} - int_0^T e^{As} ds B K) x(k): the loop sampled every T exactly."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * T)
    return float(max(abs(np.linalg.eigvals(E[:n, :n] - E[:n, n:] @ K))))


def recheck(As, Bs, K, gain_index, P, P2, P3, R, S, U, N, T: float, tolerance: float, alpha: float = 0.0):
    """(passed, worst, rows): every condition (3) of :mod:`.lmis`, P > 0 and the Park block (1), from the
    user's matrices as stored."""
    r = len(As)
    Ads = _delays(Bs, K, gain_index, r)
    mags = _delays(np.abs(Bs), -np.abs(K), gain_index, r)
    conds = analysis_blocks(As, Ads, P, P2, P3, R, S, U, N, T, np.block, np.transpose, alpha=alpha)
    mag = analysis_blocks(np.abs(As), mags, np.abs(P), np.abs(P2), np.abs(P3), np.abs(R), np.abs(S), np.abs(U),
                          np.abs(N), T, np.block, np.transpose, neg=1.0, alpha=alpha)
    ok, worst, rows = check_negative(conds, tolerance, errors=[rounding_error(M) for _, M in mag])
    park = park_block(R, S, np.block, np.transpose)
    margins = [("P > 0", definiteness_margin(P, None, rounding_error(P))),
               ("[[R, S], [S^T, R]] > 0", definiteness_margin(park, None, rounding_error(park)))]
    worst = min([worst] + [m for _, m in margins])
    return ok and worst >= tolerance, worst, margins + rows


def _solve_analysis(As, Ads, T, alpha, solver, d):
    """Maximize the margin of (1), (2) in the state scaling x = diag(d) x~; the point in user coordinates."""
    n = As[0].shape[0]
    Di = np.diag(1.0 / d)
    At = [A / d[:, None] * d[None, :] for A in As]
    Adt = [[Ad / d[:, None] * d[None, :] for Ad in row] for row in Ads]
    P, R, U = (cp.Variable((n, n), symmetric=True) for _ in range(3))
    P2, P3, S = cp.Variable((n, n)), cp.Variable((n, n)), cp.Variable((n, n))
    N = cp.Variable((4 * n, n))
    t = cp.Variable()
    cons = [sym(M) << -t * np.eye(M.shape[0]) for _, M in analysis_blocks(At, Adt, P, P2, P3, R, S, U, N, T,
                                                                           cp.bmat, cp.transpose, alpha=alpha)]
    cons += [P >> t * np.eye(n), sym(park_block(R, S, cp.bmat, cp.transpose)) >> t * np.eye(2 * n),
             cp.trace(P) + cp.trace(R) + cp.trace(U) <= n, t <= 1]
    outcome = solve(cp.Problem(cp.Maximize(t), cons), solver)
    if not outcome.has_solution or t.value is None or float(t.value) <= 0:
        return outcome, None
    Pu, P2u, P3u, Ru, Su, Uu = (Di @ np.asarray(v.value, dtype=float) @ Di for v in (P, P2, P3, R, S, U))
    Nu = np.kron(np.eye(4), Di) @ np.asarray(N.value, dtype=float) @ Di  # N maps like the blocks it multiplies
    return outcome, ((Pu + Pu.T) / 2, P2u, P3u, (Ru + Ru.T) / 2, Su, (Uu + Uu.T) / 2, Nu)


def _solve_synthesis(As, Bs, n_gains, T, alpha, eps, solver, sc):
    """Gains from the synthesis form at the descriptor scalar eps (in the scaling ``sc``), or None."""
    n, m = As[0].shape[0], Bs[0].shape[1]
    At, Bt = sc.rules(np.asarray(As), np.asarray(Bs))
    Pb, Rb, Ub = (cp.Variable((n, n), symmetric=True) for _ in range(3))
    X, Sb = cp.Variable((n, n)), cp.Variable((n, n))
    Nb = cp.Variable((4 * n, n))
    Ys = [cp.Variable((m, n)) for _ in range(n_gains)]
    t = cp.Variable()
    cons = [sym(M) << -t * np.eye(M.shape[0]) for _, M in synthesis_blocks(At, Bt, Ys, Pb, Rb, Sb, Ub, Nb, X, eps,
                                                                            T, cp.bmat, cp.transpose, alpha)]
    cons += [Pb >> t * np.eye(n), sym(park_block(Rb, Sb, cp.bmat, cp.transpose)) >> t * np.eye(2 * n),
             cp.trace(Pb) + cp.trace(Rb) + cp.trace(Ub) <= n, t <= 1]
    outcome = solve(cp.Problem(cp.Maximize(t), cons), solver)
    if not outcome.has_solution or t.value is None or float(t.value) <= 0 or X.value is None:
        return outcome, None
    Xv = np.asarray(X.value, dtype=float)
    Kt = [np.linalg.solve(Xv.T, np.asarray(Y.value, dtype=float).T).T for Y in Ys]
    return outcome, np.array([sc.Su @ k / sc.state[None, :] for k in Kt])


def _frozen_failures(setup, K, T: float, alpha: float) -> list[str]:
    """Vertices whose own loop (rule i, the gain it uses), sampled every T, contracts by less than e^{-alpha T}
    per sample (for alpha = 0: is unstable): no certificate of this form exists."""
    out = []
    limit = float(np.exp(-alpha * T))
    for i in range(setup.r):
        rho = held_spectral_radius(setup.As[i], setup.Bs[i], K[setup.gain_index(i)], T)
        if not rho < limit * (1 + 1e-12):
            what = "is unstable" if alpha == 0 else f"decays slower than the rate {alpha:g}"
            out.append(f"rule {i + 1} with its own gain, sampled every T = {T:g} s, {what} (spectral radius "
                       f"{rho:.4g} of its exact discretization, against {limit:.4g}): no sampled-data certificate "
                       "exists at this period; try a shorter one (tsf.max_sampling_period)")
    return out


def _check_model(ts, sampling_period) -> tuple:
    """(model, T): a continuous-time model (a discrete one is refused by check_model) without a disturbance
    input, and T > 0."""
    ts = check_model(ts)
    T = check_period(sampling_period)
    if ts.E is not None:
        raise ParameterError("sampling_period certifies the undisturbed sampled loop; this model has a disturbance "
                             "input (ts.E): build it without one")
    return ts, T


def _rate(ts, decay_rate) -> float:
    """alpha >= 0 (0 for None); "max" has no form here."""
    return fixed_decay_rate(ts, decay_rate, "sampling_period",
                            " (or find the longest period for a rate with tsf.max_sampling_period)")


def _run(ts, K, sampling_period, *, decay_rate, solver, tolerance, input_bound=None, note: str = "") -> Certificate:
    ts, T = _check_model(ts, sampling_period)
    mu = check_input_bound(ts, input_bound, "sampling_period")
    K = check_gains(ts, K)  # one gain per rule (a premise's gain repeated at its parameter vertices)
    alpha = _rate(ts, decay_rate)
    args = check_arguments(ts, synthesis=False, tolerance=tolerance, solver=solver)
    setup = setup_for(ts, K, "wtg1996", 1)
    reasons, diagnosis = necessary_conditions(ts, K, False)
    base = base_fields(ts, setup, args.solver, args.tolerance, diagnosis, family="sampled-data")
    base = dict(base, kind="lyapunov-krasovskii", relaxation="none",
                relaxation_reference="every pair (rule, gain) a vertex: sampled premises",
                scope=base["scope"] + "; " + scope_clause(T))
    reasons += _frozen_failures(setup, K, T, alpha)
    if reasons:
        return refusal_certificate(base, reasons, setup.rule_gains(K), "not run: a necessary condition fails")
    Ads = _delays(setup.Bs, K, setup.gain_index, setup.r)
    found, worst, rows, outcomes = None, None, [], []
    for sc in rule_scalings(setup.As, setup.Bs, K):
        outcome, point = _solve_analysis(setup.As, Ads, T, alpha, args.solver, sc.state)
        outcomes.append(outcome)
        if point is None:
            continue
        Pp, P2p, P3p, Rp, Sp, Up, Np = point
        ok, worst, rows = recheck(setup.As, setup.Bs, K, setup.gain_index, Pp, P2p, P3p, Rp, Sp, Up, Np, T,
                                  args.tolerance, alpha)
        if ok:
            found = point
            break
    gains = setup.rule_gains(K)
    outcome = outcomes[-1]
    common = dict(solver_status=outcome.solver_status, solver_group=outcome.group,
                  solve_seconds=float(sum(o.seconds for o in outcomes)),
                  margin=None, gains=gains)
    if found is None:
        why = (f"the solver's point failed the numpy re-check (margin {worst:.3g} < tolerance {args.tolerance:g})"
               if worst is not None else
               f"no point of the sampled-data LMIs at T = {T:g} s was found ({outcome.solver_status}); not proved "
               "infeasible (the input-delay conditions are sufficient only: a shorter period may certify)")
        return Certificate(verified=False, status="not certified", reasons=(why,) + ((note,) if note else ()),
                           verified_margin=worst, P=None, conditions=tuple(rows), decay_rate=None, **common,
                           **base)
    P, P2, P3, R, S, U, N = found
    roa, notes = region_of_attraction(ts, P)
    bound = None
    if roa and mu is not None:  # |u(t)| = |K_p x(t_k)| and x(t_k)^T P x(t_k) <= V(t_k) <= V(0) = x0^T P x0
        roa, bound, said = input_bounded_region(roa, P, gains, mu, ts.state_names)
        notes = list(notes) + [said + " (u(t) is a convex combination of -K_p x(t_k), and x(t_k)^T P x(t_k) <= V(t_k) <= V(0))"]
    rate = "decreases" if alpha == 0 else f"decays at rate 2 x {alpha:g} (x^T P x <= e^(-2 alpha t) x0^T P x0)"
    notes = [f"V = x^T P x + T int int x'^T R x' + (T - tau) int x'^T U x' {rate} along the sampled loop for every sampling sequence with "
             f"gaps <= {T:g} s ({REFERENCE})"] + list(notes)
    if note:
        notes.append(note)
    record = {"sampling_period": T, "P2": P2.tolist(), "P3": P3.tolist(), "R": R.tolist(), "S": S.tolist(),
              "U": U.tolist(), "N": N.tolist(),
              "meaning": "u(t) = -sum_j h_j(x(t_k)) K_j x(t_k) for t in [t_k, t_(k+1)), t_0 = 0, t_(k+1) - t_k <= "
                         "sampling_period; V = x^T P x + T int_(-T)^0 int_(t+s)^t e^(2 alpha (r - t)) x'(r)^T R "
                         "x'(r) dr ds + (T - (t - t_k)) int_(t_k)^t e^(2 alpha (s - t)) x'(s)^T U x'(s) ds, alpha "
                         "the decay rate (0 when none); N the free weighting of the last integral's bound",
              "reference": REFERENCE}
    evidence = Evidence(lmis="sampled-data", A=np.asarray(setup.As, dtype=float),
                        B=np.asarray(setup.Bs, dtype=float), E=None, w_max=None,
                        pairs=tuple(tuple(p) for p in setup.pairs), max_active=int(setup.max_active),
                        **names_and_units(ts))
    cert = Certificate(verified=True, status="certified", reasons=tuple(notes), verified_margin=worst, P=P,
                       decay_rate=alpha if decay_rate is not None else None,
                       region_of_attraction=roa, input_bound=bound, bounds={"sampled_data": record}, conditions=tuple(rows),
                       evidence=evidence, **common, **base)
    return replace(cert, reasons=cert.reasons + tuple(caveats(ts, cert)))


def certify_sampled(ts, gains: ArrayLike, *, sampling_period: float, decay_rate: float | None = None,
                    input_bound: float | None = None, solver: str = "CLARABEL", tolerance: float = 1e-9) -> Certificate:
    """Certify PDC gains run as a sampled-data law (zero-order hold, sampled premises) on the continuous model.

    Parameters
    ----------
    ts : TSModel
        Continuous time, no disturbance input.
    gains : array_like
        (r, m, n) PDC gains or (m, n) one gain.
    sampling_period : float
        T > 0: the longest time between two samples (every shorter or uneven gap is covered too).
    decay_rate : float, optional
        alpha >= 0: also x^T P x <= e^(-2 alpha t) x0^T P x0 along the sampled loop.
    input_bound : float, optional
        mu: also |u| <= mu along every run from the certified set (a model exact on its region): the region
        of attraction shrunk to where every held gain keeps |u| <= mu (not imposed on a synthesis).
    solver, tolerance
        As :func:`tsfuzzy.certify`.

    Returns
    -------
    Certificate
        ``family`` "sampled-data"; ``bounds["sampled_data"]`` holds T and the functional's matrices
        (P2, P3, R, S; P is ``cert.P``), which ``tsfuzzy verify`` re-checks.

    Notes
    -----
    The conditions are sufficient: a period that fails may still be stable.
    Each rule's own loop sampled every T exactly is checked first; a rule
    that is unstable there has no certificate.

    References
    ----------
    E. Fridman, A. Seuret, J.-P. Richard, Automatica 40(8), 2004; P. Park,
    J. W. Ko, C. Jeong, Automatica 47(1), 2011.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0]]], [[[1.0]]])  # x' = u(t_k), u = -x(t_k): stable iff T < 2
    >>> tsf.certify(ts, [[1.0]], sampling_period=0.5).verified
    True
    >>> tsf.certify(ts, [[1.0]], sampling_period=2.5).verified
    False
    """
    K = check_gains(check_model(ts), gains)
    return _run(ts, K, sampling_period, decay_rate=decay_rate, solver=solver, tolerance=tolerance,
                input_bound=input_bound)


def synthesize_sampled(ts, *, sampling_period: float, decay_rate: float | None = None,
                       input_bound: float | None = None, solver: str = "CLARABEL", tolerance: float = 1e-9) -> Design:
    """Find PDC gains certified for the sampled-data loop with gaps up to ``sampling_period``.

    The synthesis form of :mod:`.lmis` at each descriptor scalar eps of
    :data:`EPSILONS` (times T) and each scaling, in turn; the first gains
    found are then certified by the analysis form (solved again and
    re-checked), which alone decides.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[1.0]]], [[[1.0]]])  # x' = x + u(t_k)
    >>> tsf.synthesize(ts, sampling_period=0.2).verified
    True
    """
    ts, T = _check_model(ts, sampling_period)
    check_input_bound(ts, input_bound, "sampling_period")  # before any solve
    alpha = _rate(ts, decay_rate)
    setup = setup_for(ts, None, "wtg1996", 1)
    _, diagnosis = necessary_conditions(ts, None, True)
    args = check_arguments(ts, synthesis=True, tolerance=tolerance, solver=solver)
    last = None
    scalings = rule_scalings(setup.As, setup.Bs, None, synthesis="balance")
    for sc in scalings + [identity(setup.n, setup.Bs.shape[2])] * (not scalings):
        for e in EPSILONS:
            _, K = _solve_synthesis(setup.As, setup.Bs, setup.n_gains, T, alpha, e * T, args.solver, sc)
            if K is None:
                continue
            cert = _run(ts, K, T, decay_rate=decay_rate, solver=args.solver, tolerance=args.tolerance,
                        input_bound=input_bound, note=f"gains synthesized with P3 = {e:g} T P2 ({sc.method} scaling)")
            if cert.verified:
                return Design(gains=cert.gains, certificate=cert, ts=ts)
            last = cert
    if last is None:
        base = base_fields(ts, setup, args.solver, args.tolerance, diagnosis, family="sampled-data")
        last = refusal_certificate(base, [f"the sampled-data synthesis LMIs at T = {T:g} s gave no point at any "
                                          f"descriptor scalar eps in {[e * T for e in EPSILONS]} (not proved "
                                          "infeasible: eps is a tuning scalar); try a shorter period"], None,
                                   "no synthesis point")
    return Design(gains=None, certificate=last, ts=ts)


@dataclass(frozen=True, eq=False)
class SampledPeriod:
    """What :func:`max_sampling_period` found.

    Attributes
    ----------
    period : float or None
        The largest period certified (None: not even the smallest tried).
    certificate : Certificate
        The certificate at ``period`` (or the last failed one).
    limit : float
        The smallest period found to fail, or the end of the search.
    steps : tuple of (float, bool)
        Each period tried and its verdict.
    """

    period: float | None
    certificate: Certificate
    limit: float
    steps: tuple = field(default=())

    @property
    def success(self) -> bool:
        return self.period is not None

    @property
    def message(self) -> str:
        if self.period is None:
            return f"no sampling period certified (smallest tried {self.limit:.3g} s)"
        return (f"certified for every sampling sequence with gaps <= {self.period:.4g} s; {self.limit:.4g} s "
                "failed (the conditions are sufficient: a longer period may still be stable)")


def max_sampling_period(ts, gains: ArrayLike, *, decay_rate: float | None = None, start: float | None = None,
                        rtol: float = 0.01, max_steps: int = 30, solver: str = "CLARABEL",
                        tolerance: float = 1e-9) -> SampledPeriod:
    """The largest T for which :func:`certify_sampled` certifies the gains, by bracketing and bisection.

    Every step is a certificate re-checked in numpy, so the period returned
    is proved (the bisection assumes monotonicity to be efficient, not to be
    true). A period at which some rule's own loop, sampled exactly, is
    unstable fails at once, without a solve.

    Parameters
    ----------
    ts, gains, decay_rate
        As :func:`certify_sampled` (the longest period at that rate).
    start : float, optional
        First period tried (default: 0.1 / the largest |eigenvalue| of the rules' closed loops).
    rtol : float
        Stop when the bracket's width is below ``rtol`` times its lower end.
    max_steps : int
        The most bisection steps.
    solver, tolerance
        As :func:`tsfuzzy.certify`.

    Returns
    -------
    SampledPeriod
        ``period`` (rounded to 4 digits, each one certified), its ``certificate``, the smallest period that
        failed (``limit``) and every step.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0]]], [[[1.0]]])  # the exact limit is T = 2
    >>> found = tsf.max_sampling_period(ts, [[1.0]])
    >>> 0.9 < found.period < 2.0
    True
    """
    ts = check_model(ts)
    K = check_gains(ts, gains)
    rtol = check_real("rtol", rtol, minimum=1e-6, maximum=1.0)
    setup = setup_for(ts, K, "wtg1996", 1)
    loops = [setup.As[i] - setup.Bs[i] @ K[setup.gain_index(i)] for i in range(setup.r)]
    speed = max(float(max(abs(np.linalg.eigvals(G)))) for G in loops) or 1.0
    first = check_real("start", start, minimum=0.0, strict_minimum=True) if start is not None else 0.1 / speed
    first = float(f"{first:.4g}")
    seen: dict[float, Certificate] = {}

    def passes(T: float) -> bool:
        T = float(f"{T:.4g}")  # periods of 4 digits (a round number in the scope)
        if T not in seen:
            seen[T] = _run(ts, K, T, decay_rate=decay_rate, solver=solver, tolerance=tolerance)
        return bool(seen[T].verified)

    ok = passes(first)
    widen(passes, first, 2.0, first * 2.0 ** 12 if ok else first / 2.0 ** 12, upward=ok)
    steps = lambda: tuple((T, bool(c.verified)) for T, c in seen.items())  # noqa: E731
    passing = [T for T, c in seen.items() if c.verified]
    if not passing:
        return SampledPeriod(None, seen[min(seen)], min(seen), steps())
    good = max(passing)
    failing = [T for T, c in seen.items() if not c.verified and T > good]
    if failing:
        refine(passes, good, min(failing), steps=max_steps, done=lambda g, b: b - g <= rtol * g)
    good = max(T for T, c in seen.items() if c.verified)
    above = [T for T, c in seen.items() if not c.verified and T > good]
    return SampledPeriod(good, seen[good], min(above) if above else good, steps())
