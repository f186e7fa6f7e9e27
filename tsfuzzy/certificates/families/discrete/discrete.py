"""Discrete-time TS models: quadratic stability and PDC synthesis, re-verified in numpy.

For x(k+1) = sum_i sum_j h_i h_j G_ij x(k), G_ij = A_i - B_i K_j (the PDC
u = -sum_j h_j K_j x on a model with ``dt`` set), V(x) = x^T P x
decreases by at least the factor sigma^2 per step when (Schur complements of
G^T P G - sigma^2 P < 0)

    rule i:          [[sigma^2 P - (s - 1) Q, G_ii^T P], [P G_ii, P]] > 0,
    pair i < j:      [[sigma^2 P + Q,         H_ij^T P], [P H_ij, P]] > 0,  H_ij = (G_ij + G_ji) / 2,

for the pairs that fire together, with Q = 0 ("wtg1996": Tanaka & Wang 2001,
ch. 2 and 3, the discrete-time PDC theorems) or Q >= 0 and s the largest
number of rules firing at once ("tanaka1998": Tanaka, Ikeda & Wang 1998,
IEEE TFS 6(2), the relaxed discrete-time conditions). The proof: x(k+1) is
a convex combination of G_ii x and H_ij x with weights h_i^2 and 2 h_i h_j,
and x -> x^T P x is convex. Synthesis uses X = P^-1, M_j = K_j X and the
congruence diag(X, X): [[sigma^2 X - (s - 1) Y, (A_i X - B_i M_i)^T], [., X]]
and the pair terms, Y = X Q X. The decay rate alpha (1/s) of the continuous
entries means sigma = exp(-alpha T) here: V(x(kT)) <= exp(-2 alpha k T) V(x0)
at the samples; ``decay_rate="max"`` bisects on sigma. An input bound mu
(synthesis with x0 or phi) is |K_j x| <= mu on {x^T P x <= x0^T P x0}, which
the iterates never leave.

The LMIs are solved in scaled states x = D x~, u = S u~ (the candidates
of :func:`~tsfuzzy.lmi.scaling.candidate_scalings`, tried in turn until one
certifies): P~ = D P D, A~ = D^-1 A D, B~ = D^-1 B S, so each scaled LMI is
the congruence diag(D, D) of the user's, and a scaling changes only how well
the solver resolves it (measured before: 8 of 20 random 2-rule systems
certifiable, 3 to 8 of them certified depending on the state units
diag(10^(k (i - c))), k = -3..3; with the scaling, 8 in every units). The
solver's point is re-checked in numpy in the user's coordinates, from
(A_i, B_i, K_j, P, Q) alone, with :func:`~tsfuzzy.certificates.core.verify.check_negative`
and an entrywise rounding bound; only that sets ``verified``. The
certificate file holds the rules, the slack Q, sampling time and sigma, so
``tsfuzzy verify`` rebuilds every LMI (:mod:`.file_rows`). Not
implemented for discrete time, and refused by name when asked for: a
disturbance (E), output bounds, saturation, cost, L2 gain.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ....lmi.direct import sym
from ....exceptions import ParameterError
from ....lmi.scaling import Scaling, candidate_scalings
from ....lmi.solvers import cp, solve
from ....ts.controllability import pbh_uncontrollable
from ....ts.model import TSModel
from ...core.arguments import check_arguments
from ...core.certificate import Certificate
from ...core.common import Design, check_gains, membership_scope, model_info, scope_of, start_level
from .recheck import discrete_conditions, recheck_discrete
from ...core.search import refine
from ...core.verify import project_psd

__all__ = ["certify_discrete", "synthesize_discrete", "DISCRETE_RELAXATIONS", "discrete_conditions"]

#: The relaxations implemented for discrete-time models, with their references.
DISCRETE_RELAXATIONS = {
    "wtg1996": "Tanaka & Wang (2001), Fuzzy Control Systems Design and Analysis, ch. 2-3 (discrete-time PDC)",
    "tanaka1998": "Tanaka, Ikeda & Wang (1998), IEEE TFS 6(2):250-265 (relaxed discrete-time conditions)",
}


@dataclass(frozen=True)
class _Problem:
    """The data of one discrete-time certificate problem."""

    ts: TSModel
    K: np.ndarray | None  # (r or 1, m, n); None for synthesis
    relaxation: str
    tolerance: float
    solver: str
    mu: float | None
    x0: np.ndarray | None
    phi: float | None

    @property
    def common(self) -> bool:
        return not self.ts.has_memberships or (self.K is not None and self.K.shape[0] == 1)

    @property
    def pairs(self) -> tuple:
        return () if self.common else tuple(self.ts.pairs)

    @property
    def s(self) -> int:
        return self.ts.max_active if self.ts.has_memberships else self.ts.n_rules

    def gain(self, K: np.ndarray, j: int) -> np.ndarray:
        return K[0] if K.shape[0] == 1 else K[j]


def _level(prob: _Problem, P: np.ndarray) -> float | None:
    return start_level(prob.x0, prob.phi, P)


def _recheck(prob: _Problem, K, P, Q, sigma, sc: Scaling | None = None):
    """The numpy re-check: (passed, worst margin, rows)."""
    ts = prob.ts
    return recheck_discrete(ts.As, ts.Bs, K, P, Q, sigma, prob.pairs, prob.s, prob.common, prob.tolerance,
                            mu=prob.mu, level=_level(prob, P), state_scale=None if sc is None else sc.state)



def _solve(prob: _Problem, sigma: float, sc: Scaling):
    """Solve at contraction ``sigma`` in the scaled states x = D x~, u = S u~; (outcome, t, K, P, Q), user units.

    The scaled LMIs are the congruence diag(D, D) of the user's (P~ = D P D,
    A~ = D^-1 A D, B~ = D^-1 B S, K~ = S^-1 K D), so the scaling changes only
    how well the solver resolves them, never what is proved; None where the
    solver gave no point.
    """
    ts = prob.ts
    r, n, m = ts.n_rules, ts.n_states, ts.n_inputs
    d, s = sc.state, sc.input
    As, Bs = sc.rules(np.asarray(ts.As, dtype=float), np.asarray(ts.Bs, dtype=float))
    synthesis = prob.K is None
    Ks = None if synthesis else prob.K / s[None, :, None] * d[None, None, :]
    relaxed = prob.relaxation == "tanaka1998" and not prob.common
    t = cp.Variable()
    Z = cp.Variable((n, n), symmetric=True)  # P~ (analysis) or X~ = P~^-1 (synthesis)
    S = cp.Variable((n, n), symmetric=True) if relaxed else None  # Q~ or Y~ = X~ Q~ X~
    slack: Any = S if S is not None else np.zeros((n, n))
    Ms = [cp.Variable((m, n)) for _ in range(1 if prob.common else r)] if synthesis else None
    cons = [] if S is None else [S >> 0]
    I2 = np.eye(2 * n)

    def closed(i, j):  # G_ij P-side block: P G (analysis) or G X = A X - B M (synthesis)
        if Ms is not None:
            return As[i] @ Z - Bs[i] @ Ms[0 if prob.common else j]
        return Z @ (As[i] - Bs[i] @ prob.gain(Ks, j))

    def lmi(top, low):
        cons.append(sym(cp.bmat([[top, low.T], [low, Z]])) >> t * I2)

    for i in range(r):
        lmi(sigma ** 2 * Z - (prob.s - 1) * slack if relaxed else sigma ** 2 * Z, closed(i, i))
    for i, j in prob.pairs:
        lmi(sigma ** 2 * Z + slack, (closed(i, j) + closed(j, i)) / 2)
    rho = 1.0
    if Ms is not None and prob.mu is not None:
        if prob.x0 is not None:
            x0 = prob.x0 / d
            rho = 100.0 * max(1.0, float(x0 @ x0))
            cons.append(sym(cp.bmat([[np.ones((1, 1)), x0[None, :]], [x0[:, None], Z]])) >> 0)
        elif prob.phi is not None:
            rho = 100.0 * max(1.0, float(prob.phi) ** 2 * float(np.max(1.0 / d ** 2)))
            cons.append(Z >> float(prob.phi) ** 2 * np.diag(1.0 / d ** 2))
        for M in Ms:  # [[X, M^T], [M, mu^2 I]] >= 0 is diag(D, S) [[X~, M~^T], [M~, mu^2 S^-2]] diag(D, S)
            cons.append(sym(cp.bmat([[Z, M.T], [M, prob.mu ** 2 * np.diag(1.0 / s ** 2)]])) >> t * np.eye(n + m))
    cons.append(Z << rho * np.eye(n))
    problem = cp.Problem(cp.Maximize(t), cons)
    outcome = solve(problem, prob.solver)
    if not outcome.has_solution or Z.value is None or t.value is None:
        return outcome, None, None, None, None
    try:
        point = _point(prob, sc, Z.value, None if S is None else S.value, Ms)
    except np.linalg.LinAlgError:
        return outcome, None, None, None, None
    return (outcome, float(t.value)) + point


def _point(prob: _Problem, sc: Scaling, Zv, Sv, Ms):
    """(K, P, Q) in the user's coordinates from the solver's scaled values (P = D^-1 P~ D^-1, K = S K~ D^-1)."""
    n = Zv.shape[0]
    d, s = sc.state, sc.input
    Zv = sym(np.asarray(Zv, dtype=float))
    if prob.K is None:
        Pt = sym(np.linalg.inv(Zv))
        Kt = np.array([np.asarray(M.value, dtype=float) @ Pt for M in Ms])
        Qt = np.zeros((n, n)) if Sv is None else Pt @ sym(np.asarray(Sv, dtype=float)) @ Pt
        K = Kt * s[None, :, None] / d[None, None, :]
    else:
        Pt, K = Zv, prob.K
        Qt = np.zeros((n, n)) if Sv is None else np.asarray(Sv, dtype=float)
    unscale = 1.0 / (d[:, None] * d[None, :])
    Q = np.zeros((n, n)) if Sv is None else project_psd(sym(Qt) * unscale)
    return K, sym(Pt * unscale), Q


@dataclass(frozen=True)
class _Attempt:
    sigma: float
    outcome: Any
    t: float | None
    K: np.ndarray | None
    P: np.ndarray | None
    Q: np.ndarray | None
    passed: bool
    worst: float | None
    rows: tuple
    scaling: Scaling | None = None
    seconds: float = 0.0


def _attempt(prob: _Problem, sigma: float, scalings: list) -> _Attempt:
    """The first scaling of ``scalings`` whose point passes the re-check at ``sigma`` (moved to the front, so
    that the next attempt tries it first); else the attempt with the largest re-check margin (or the last)."""
    best: _Attempt | None = None
    seconds = 0.0
    for k, sc in enumerate(list(scalings)):
        outcome, t, K, P, Q = _solve(prob, sigma, sc)
        seconds += outcome.seconds
        if P is None or t is None or K is None or Q is None:
            att = _Attempt(sigma, outcome, None, None, None, None, False, None, (), sc, seconds)
        else:
            passed, worst, rows = _recheck(prob, K, P, Q, sigma, sc)
            att = _Attempt(sigma, outcome, t, K, P, Q, bool(passed and t > 0), float(worst), tuple(rows), sc,
                           seconds)
        if att.passed:
            scalings.insert(0, scalings.pop(k))
            return att
        if best is None or best.worst is None or (att.worst is not None and att.worst > best.worst):
            best = att
    if best is None:  # (candidate_scalings always gives at least the identity)
        raise ValueError("no scaling to solve the discrete-time LMIs in")
    return replace(best, seconds=seconds)


def _search(prob: _Problem, sigma, lower: float, scalings: list) -> _Attempt:
    """One solve at a fixed sigma, or for "max" a bisection on sigma in [lower, 1] (the best that re-checks)."""
    if sigma != "max":
        return _attempt(prob, float(sigma), scalings)
    best = [_attempt(prob, 1.0, scalings)]
    if not best[0].passed:
        return best[0]
    seconds = [best[0].seconds]

    def passes(sigma: float) -> bool:
        trial = _attempt(prob, sigma, scalings)
        seconds[0] += trial.seconds
        if trial.passed:
            best[0] = trial
        return trial.passed

    refine(passes, 1.0, lower, steps=22, done=lambda good, bad: good - bad < 1e-6 * max(good, 1e-3))
    return replace(best[0], seconds=seconds[0])


def _check(ts: TSModel, synthesis: bool, relaxation, options: dict) -> tuple[Any, float | str | None]:
    """Validate the options of a discrete-time entry: (Arguments, sigma, "max" or None)."""
    if ts.E is not None:
        raise ParameterError("invariant-ellipsoid certificates (a model with a disturbance E w) are not implemented "
                             "for discrete-time models; build the model without E for a stability certificate")
    args = check_arguments(ts, synthesis=synthesis, relaxation=relaxation, degree=options.get("degree", 1),
                           decay_rate=options.get("decay_rate"), tolerance=options.get("tolerance", 1e-9),
                           solver=options.get("solver", "CLARABEL"), backend=options.get("backend", "auto"),
                           input_bound=options.get("input_bound"), x0=options.get("x0"), phi=options.get("phi"),
                           scale=options.get("scale", True), explain=options.get("explain", True))
    if args.relaxation not in DISCRETE_RELAXATIONS:
        raise ParameterError(f"relaxation {relaxation!r} is not implemented for discrete-time models; choose one of "
                             f"{sorted(DISCRETE_RELAXATIONS)}")
    if args.input_bound is None and (args.x0 is not None or args.phi is not None):
        raise ParameterError("x0 and phi apply to a discrete-time synthesis with input_bound (the ellipsoid the "
                             "bound holds on); without input_bound they would be ignored")
    if args.input_bound is not None and not synthesis:
        raise ParameterError("input_bound is a synthesis option for discrete-time models (with x0 or phi)")
    T = float(ts.dt)  # type: ignore[arg-type]
    rate = args.decay_rate
    sigma: float | str | None = None if rate is None else ("max" if rate == "max" else float(np.exp(-float(rate) * T)))
    return args, sigma


def _necessary(prob: _Problem, sigma) -> list[str]:
    """Conditions without which no certificate exists: each rule's own loop (or each rule's stabilizability)."""
    ts, reasons = prob.ts, []
    bound = 1.0 if sigma in (None, "max") else float(sigma)
    for i, rule in enumerate(ts.rules):
        if prob.K is None:
            for mode in pbh_uncontrollable(rule.A, rule.B, ts.state_names):
                if abs(mode.eigenvalue) >= bound:
                    reasons.append(f"rule {i + 1} ({rule.label}) has an uncontrollable mode with |lambda| = "
                                   f"{abs(mode.eigenvalue):.4g} >= {bound:.4g} ({mode}): no gain moves it, so no "
                                   "discrete-time quadratic certificate exists for any gains")
            continue
        rho = float(np.abs(np.linalg.eigvals(rule.A - rule.B @ prob.gain(prob.K, i))).max())
        if rho >= bound:
            reasons.append(f"rule {i + 1} ({rule.label}) with its own gain has closed-loop spectral radius "
                           f"{rho:.6g} >= {bound:.6g}: G_ii^T P G_ii < sigma^2 P is impossible")
    return reasons


def _base(prob: _Problem, args) -> dict:
    ts = prob.ts
    return dict(kind="quadratic-stability", family="discrete", relaxation=args.relaxation,
                relaxation_reference=DISCRETE_RELAXATIONS[args.relaxation], degree=1, solver=args.solver,
                tolerance=args.tolerance, region=ts.region, state_names=ts.state_names, model=model_info(ts),
                scope=(f"discrete-time (sampling time T = {ts.dt:g} s), x(k+1) = sum h_i h_j "
                       f"(A_i - B_i K_j) x(k): " + scope_of(ts) + membership_scope(ts)),
                diagnosis=tuple(f"rule {i + 1} ({r.label}): |eigenvalues of A_i| "
                                f"{np.round(np.sort(np.abs(np.linalg.eigvals(r.A)))[::-1], 6).tolist()}"
                                for i, r in enumerate(ts.rules)))


def _evidence(prob: _Problem, att: _Attempt):
    """What ``tsfuzzy verify`` needs to rebuild every LMI: the rules, which fire together, the slack Q, x0/phi.

    ``pairs`` and ``max_active`` are the model's (as its record states them);
    with one common gain the re-check uses the vertex conditions only, as the
    solve did. The slack Q is stored only for the relaxed form.
    """
    from ...core.evidence import Evidence, names_and_units

    ts = prob.ts
    pairs = tuple(tuple(p) for p in ts.pairs) if ts.has_memberships else tuple(
        (i, j) for i in range(ts.n_rules) for j in range(i + 1, ts.n_rules))
    relaxed = prob.relaxation == "tanaka1998" and not prob.common
    return Evidence(lmis="discrete", A=np.asarray(ts.As, dtype=float), B=np.asarray(ts.Bs, dtype=float), E=None,
                    w_max=None, pairs=pairs, max_active=int(prob.s),
                    slacks={"Q": np.asarray(att.Q, dtype=float)} if relaxed and att.Q is not None else {},
                    x0=prob.x0 if prob.mu is not None else None, phi=prob.phi if prob.mu is not None else None,
                    **names_and_units(ts))


def _certificate(prob: _Problem, args, sigma, att: _Attempt | None, reasons: list[str]) -> Certificate:
    """The certificate of an attempt (None: not run because a necessary condition fails)."""
    ts, T = prob.ts, float(prob.ts.dt)  # type: ignore[arg-type]
    base = _base(prob, args)
    if att is None:
        return Certificate(verified=False, status="not certified", reasons=tuple(reasons),
                           solver_status="not run: a necessary condition fails", solver_group="not run",
                           solve_seconds=0.0, margin=None, verified_margin=None, P=None, gains=prob.K,
                           decay_rate=None, **base)
    out = att.outcome
    alpha = None if sigma is None else (float(-np.log(att.sigma) / T) if att.sigma > 0 else None)
    if att.passed:
        notes = [f"discrete-time certificate (sampling time {T:g} s): V(x) = x^T P x decreases along every "
                 f"trajectory of the TS model, V(x(k+1)) <= sigma^2 V(x(k)) with sigma = {att.sigma:.6g}"
                 + ("" if alpha is None else f" (at the samples V decays like exp(-2 alpha t), alpha = "
                    f"-ln(sigma)/T = {alpha:.6g} 1/s)")]
        level = _level(prob, att.P) if att.P is not None else None
        ib = None
        if prob.mu is not None and level is not None and att.P is not None and att.K is not None:
            Pinv = np.linalg.inv(att.P)
            achieved = float(np.sqrt(level) * max(np.sqrt(np.linalg.eigvalsh(Kj @ Pinv @ Kj.T).max()) for Kj in att.K))
            ib = {"requested": float(prob.mu), "achieved": achieved}
            notes.append(f"|u(k)| <= {prob.mu:g} at every sample from x0 (checked: mu^2 P / level - K_j^T K_j > 0)")
        if ts.origin is not None and ts.origin.note:
            notes.append(ts.origin.note)
        if att.worst is not None and att.worst < 10 * args.tolerance:
            notes.append(f"caveat: the re-check passes by a hair (verified margin {att.worst:.3g} against the "
                         f"tolerance {args.tolerance:g})")
        record = {"sampling_time": T, "sigma": float(att.sigma),
                  "meaning": "V(x(k+1)) <= sigma^2 V(x(k)) for the discrete-time TS model; decay_rate = -ln(sigma) / "
                             "sampling_time when one was asked for"}
        return Certificate(verified=True, status="certified", reasons=tuple(notes), solver_status=out.solver_status,
                           solver_group=out.group, solve_seconds=att.seconds, margin=att.t,
                           verified_margin=att.worst, P=att.P, gains=att.K, decay_rate=alpha, input_bound=ib,
                           bounds={"discrete": record}, conditions=att.rows, evidence=_evidence(prob, att),
                           scaling=None if att.scaling is None else att.scaling.to_dict(), **base)
    if out.group in ("inaccurate", "error") and att.P is None:
        status = "solver inaccurate" if out.group == "inaccurate" else "solver error"
        why = f"the solver gave no usable point ({out.solver_status}{': ' + out.message if out.message else ''})"
    elif att.t is not None and att.t <= 0:
        status, why = "not certified", (f"the largest margin of the discrete-time LMIs is {att.t:.3g} <= 0 at "
                                        f"sigma = {att.sigma:.6g}: no strictly feasible point")
    elif att.P is None:
        status, why = "not certified", f"the solver found no point ({out.solver_status})"
    else:
        status, why = "not certified", (f"numerically marginal: the solver's point failed the numpy re-check "
                                        f"(worst margin {att.worst:.3g} < tolerance {args.tolerance:g})")
    return Certificate(verified=False, status=status, reasons=(why,) + tuple(reasons),
                       solver_status=out.solver_status, solver_group=out.group, solve_seconds=att.seconds,
                       margin=att.t, verified_margin=att.worst, P=att.P, gains=att.K, decay_rate=None,
                       conditions=att.rows, **base)


def _run(ts: TSModel, K, relaxation, options: dict) -> Certificate:
    ts.recheck_memberships()  # raises ParameterError when the memberships or pairs are wrong now
    args, sigma = _check(ts, K is None, relaxation, options)
    prob = _Problem(ts, K, args.relaxation, args.tolerance, args.solver, args.input_bound, args.x0, args.phi)
    reasons = _necessary(prob, sigma)
    if reasons:
        return _certificate(prob, args, sigma, None, reasons)
    lower = 0.0
    if K is not None:
        lower = max(float(np.abs(np.linalg.eigvals(r.A - r.B @ prob.gain(K, i))).max())
                    for i, r in enumerate(ts.rules))
    scalings = list(candidate_scalings(np.asarray(ts.As, dtype=float), np.asarray(ts.Bs, dtype=float),
                                       enabled=args.scale))
    att = _search(prob, 1.0 if sigma is None else sigma, lower, scalings)
    return _certificate(prob, args, sigma, att, [])


def certify_discrete(ts: TSModel, gains, relaxation: str = "wtg1996", **options: Any) -> Certificate:
    """:func:`tsfuzzy.certify` for a discrete-time model (``ts.dt`` set).

    Parameters
    ----------
    ts : TSModel
        Discrete-time rules x(k+1) = A_i x(k) + B_i u(k).
    gains : array_like
        (r, m, n) PDC gains or (m, n) one common gain, u = -K x.
    relaxation : {"wtg1996", "tanaka1998"}
    **options
        ``decay_rate`` (alpha >= 0 in 1/s, sigma = exp(-alpha T); or "max"), ``tolerance``, ``solver``;
        the options of :func:`tsfuzzy.certify` that have no discrete-time form here are refused when set.
        ``scale`` (default True) solves in the scaled states of
        :func:`~tsfuzzy.lmi.scaling.candidate_scalings` in turn (a
        congruence: what is proved does not change; ``cert.scaling`` records
        the one certified), ``scale=False`` unscaled. ``backend`` and
        ``explain`` are validated, but the LMIs are always built with cvxpy
        and a failure is not diagnosed further (no optional requirement is
        re-solved without).

    Returns
    -------
    Certificate
        Its scope and reasons say "discrete-time" and the sampling time.
    """
    K = check_gains(ts, gains)
    return _run(ts, K, relaxation, options)


def synthesize_discrete(ts: TSModel, relaxation: str = "wtg1996", **options: Any) -> Design:
    """:func:`tsfuzzy.synthesize` for a discrete-time model: PDC gains K_j = M_j X^-1 and their certificate.

    Parameters
    ----------
    ts : TSModel
        Discrete-time rules (``dt`` set).
    relaxation : {"wtg1996", "tanaka1998"}
    **options
        ``decay_rate``, ``input_bound`` (with ``x0`` or ``phi``), ``tolerance``, ``solver``, as in
        :func:`certify_discrete`.

    Returns
    -------
    Design
        Gains None when not certified.
    """
    cert = _run(ts, None, relaxation, options)
    return Design(gains=cert.gains if cert.verified else None, certificate=cert, ts=ts)
