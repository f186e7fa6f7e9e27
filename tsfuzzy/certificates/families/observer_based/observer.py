"""Observer-based PDC: certify and synthesize the joint loop of a TS observer and a PDC law on its estimate.

The joint loop and its premises (measured, estimated, or partly measured) are in
:mod:`.joint`, the LMIs in :mod:`.lmis`. Each analysis solve maximizes the
strictness margin t (every condition <= -t I, P >= t I, trace(P) <= 2n) in
a diagonal scaling of z = (x, e) tried in turn
(:func:`~tsfuzzy.certificates.core.search.rule_scalings` on the joint
vertices); the point found is mapped back and re-checked in numpy with a
rounding bound (:mod:`tsfuzzy.certificates.core.verify`), which alone decides.
"""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from ....exceptions import ParameterError
from ....lmi.direct import sym
from ....lmi.scaling import identity
from ....lmi.solvers import solve
from ...core.arguments import check_arguments, check_model, fixed_decay_rate
from ...core.caveats import caveats
from ...core.certificate import Certificate
from ...core.common import (Design, base_fields, check_gains, model_info, refusal_certificate,
                            region_of_attraction, setup_for)
from ...core.evidence import Evidence, names_and_units
from ...core.input_level import check_input_bound, input_bounded_region
from ...core.search import rule_scalings
from ...core.verify import check_negative, definiteness_margin, rounding_error
from .joint import JointLoop, error_names, joint_loop
from .lmis import REFERENCE, analysis_conditions, feedback_conditions, observer_products
from .measured import check_measured, check_observer_gains, resolve_premises

__all__ = ["certify_observer", "synthesize_observer", "recheck", "scope_clause", "OBSERVER_MARK"]

#: what every observer-based scope says once, and no other family's scope says
OBSERVER_MARK = "under the observer-based law"


def scope_clause(premises: str, outputs: str) -> str:
    """What an observer-based certificate covers (the file's re-check finds it at the end of the scope)."""
    how = {"measured": "the memberships computed from the measured states (premises measured)",
           "estimated": "the memberships of the estimate, any point of the simplex (premises estimated: h(x) and "
                        "h(x_hat) treated as independent, never as equal)",
           "partly measured": "the product of the measured factors of the memberships, computed from y, and the "
                              "estimated factors at the estimate, any point of their simplex (premises partly "
                              "measured: the estimated factors of h(x) and h(x_hat) treated as independent)"}[premises]
    return (f"{OBSERVER_MARK} u = -sum_k g_k K_k x_hat with the TS observer x_hat' = sum_j g_j (A_j x_hat + B_j u "
            f"+ L_j (y - C x_hat)), y = {outputs}, g {how}, for every start of the plant and the estimate whose "
            "joint state z = (x, e = x - x_hat) lies in the certified set: V = z^T P z")


def recheck(loop: JointLoop, P, tolerance: float, alpha: float = 0.0):
    """(passed, worst, rows): P > 0 and every joint condition of :mod:`.lmis`, in numpy."""
    terms = loop.terms()
    conds = analysis_conditions(loop, terms, P, alpha)
    mag = SimpleNamespace(closed=lambda a, k: np.abs(loop.A[a]) + np.abs(loop.B[a]) @ np.abs(loop.gains[k]))
    mags = analysis_conditions(mag, terms, np.abs(P), alpha, product=lambda a, k: np.abs(P) @ mag.closed(a, k))
    ok, worst, rows = check_negative(conds, tolerance, errors=[rounding_error(M) for _, M in mags])
    margin = definiteness_margin(P, None, rounding_error(P))
    return ok and margin >= tolerance, min(worst, margin), [("P > 0", margin)] + rows


def _solve_analysis(loop: JointLoop, terms, alpha: float, solver, d):
    """Maximize the margin in the scaling z = diag(d) z~; P in the user's coordinates, or None."""
    N = loop.A.shape[1]
    scaled = JointLoop(loop.premises, loop.index, loop.A / d[None, :, None] * d[None, None, :],
                       loop.B / d[None, :, None], loop.K * d[None, None, :], loop.gains * d[None, None, :])
    P = cp.Variable((N, N), symmetric=True)
    t = cp.Variable()
    cons = [sym(M) << -t * np.eye(N) for _, M in analysis_conditions(scaled, terms, P, alpha)]
    cons += [P >> t * np.eye(N), cp.trace(P) <= N, t <= 1]
    outcome = solve(cp.Problem(cp.Maximize(t), cons), solver)
    if not outcome.has_solution or P.value is None or t.value is None or float(t.value) <= 0:
        return outcome, None
    Di = np.diag(1.0 / d)
    Pu = Di @ np.asarray(P.value, dtype=float) @ Di
    return outcome, (Pu + Pu.T) / 2


def _necessary(loop: JointLoop, terms, alpha: float) -> list[str]:
    """A single-member condition He(P G) + 2 alpha P < 0 needs every eigenvalue of G left of -alpha."""
    out = []
    for label, members in terms:
        if len(members) != 1:
            continue
        lam = np.linalg.eigvals(loop.closed(*members[0]))
        worst = lam[np.argmax(lam.real)]
        if not worst.real < -alpha:
            what = "is not Hurwitz" if alpha == 0 else f"decays slower than the rate {alpha:g}"
            out.append(f"the joint loop's vertex {label} {what} (eigenvalue {worst:.4g}): no common quadratic "
                       "certificate of the joint loop exists for these gains")
    return out


def _prepare(ts, measured, premises):
    ts = check_model(ts)
    if ts.E is not None:
        raise ParameterError("measured= certifies the undisturbed joint loop; this model has a disturbance input "
                             "(ts.E): build it without one")
    if getattr(ts, "uncertainty", None) is not None:
        raise ParameterError("measured= on a model with an uncertainty box is not implemented (the observer would "
                             "need the unknown parameters): use the nominal model")
    if not ts.has_memberships and ts.n_rules > 1:
        raise ParameterError("an observer-based law needs the memberships (the observer runs the TS model); this "
                             "model is a polytope without them")
    C, outputs = check_measured(ts, measured)
    prem, note = resolve_premises(ts, C, premises)
    return ts, C, outputs, prem, note


def _per_rule(ts, K):
    return K if K.shape[0] == ts.n_rules else np.repeat(K, ts.n_rules, axis=0)


def _run(ts, C, outputs, prem, note, K, L, *, decay_rate, solver, tolerance, input_bound=None,
         extra: str = "") -> Certificate:
    alpha = fixed_decay_rate(ts, decay_rate, "measured=")
    input_bound = check_input_bound(ts, input_bound, "measured=")
    args = check_arguments(ts, synthesis=False, tolerance=tolerance, solver=solver)
    setup = setup_for(ts, K, "wtg1996", 1)
    Kr, Lr = _per_rule(ts, K), L
    loop = joint_loop(ts.As, ts.Bs, C, Kr, Lr, prem)
    terms = loop.terms()
    names = tuple(ts.state_names) + error_names(ts.state_names)
    base = base_fields(ts, setup, args.solver, args.tolerance, tuple(d.summary() for d in ts.diagnose()),
                       family="observer-based")
    R = loop.A.shape[0]
    model = dict(model_info(ts), rules=R, states=list(names), pairs=[], max_active=R,
                 labels=[f"plant {i + 1}, observer {j + 1}" for i, j in loop.index])
    base = dict(base, relaxation="wtg1996", state_names=names, model=model,
                relaxation_reference="Wang, Tanaka & Griffin 1996 on the joint vertices",
                scope=base["scope"] + ("; " + note if note else "") + "; " + scope_clause(prem.kind, outputs))
    reasons = _necessary(loop, terms, alpha)
    if reasons:
        return refusal_certificate(base, reasons, loop.K, "not run: a necessary condition fails")
    found, worst, rows, outcomes = None, None, [], []
    for sc in rule_scalings(loop.A, loop.B, loop.gains):
        outcome, P = _solve_analysis(loop, terms, alpha, args.solver, sc.state)
        outcomes.append(outcome)
        if P is None:
            continue
        ok, worst, rows = recheck(loop, P, args.tolerance, alpha)
        if ok:
            found = P
            break
    outcome = outcomes[-1]
    common = dict(solver_status=outcome.solver_status, solver_group=outcome.group,
                  solve_seconds=float(sum(o.seconds for o in outcomes)), margin=None, gains=loop.K)
    if found is None:
        why = (f"the solver's point failed the numpy re-check (margin {worst:.3g} < tolerance {args.tolerance:g})"
               if worst is not None else
               f"no common quadratic V(x, e) of the joint loop was found ({outcome.solver_status}); not proved "
               "infeasible for the plant (the conditions are sufficient only"
               + (", and estimated premises treat h(x) and h(x_hat) as unrelated" if prem.kind != "measured" else "")
               + ")")
        return Certificate(verified=False, status="not certified", reasons=(why,) + ((extra,) if extra else ()),
                           verified_margin=worst, P=None, conditions=tuple(rows), decay_rate=None, **common, **base)
    roa, notes = region_of_attraction(SimpleNamespace(exact=ts.exact, region=ts.region, state_names=names), found)
    rate = "decreases" if alpha == 0 else f"decays at rate 2 x {alpha:g} (V(t) <= e^(-2 alpha t) V(0))"
    notes = [f"V = z^T P z of z = (x, e = x - x_hat) {rate} along the joint loop of the plant, the TS observer "
             f"and the PDC law on the estimate ({REFERENCE}); the estimation error decays with it"] + list(notes)
    bound = None
    if roa and input_bound is not None:
        roa, bound, said = input_bounded_region(roa, found, loop.gains, input_bound, names, var="z")
        notes.append(said)
    if roa:
        notes.append(f"every start with (x0, x0 - x_hat0) in z^T P z <= {roa['level']:.4g} stays in the model's "
                     "region: the initial estimate's error counts in that set")
    if extra:
        notes.append(extra)
    record = {"C": C.tolist(), "outputs": outputs, "premises": prem.kind, "rule_premises": prem.to_dict(), "gains": Kr.tolist(), "observer_gains": Lr.tolist(),
              "plant_A": np.asarray(ts.As).tolist(), "plant_B": np.asarray(ts.Bs).tolist(),
              "meaning": "z = (x, x - x_hat); u = -sum_k g_k K_k x_hat; x_hat' = sum_j g_j (A_j x_hat + B_j u + "
                         "L_j (C x - C x_hat)); the evidence's rules are the joint vertices (plant rule i, observer "
                         "rule j) and its gains [K_j, -K_j]",
              "reference": REFERENCE}
    units = names_and_units(ts)
    units["state_units"] = tuple(units["state_units"]) * 2
    evidence = Evidence(lmis="observer-based", A=loop.A, B=loop.B, E=None, w_max=None, pairs=(), max_active=R,
                        **units)
    cert = Certificate(verified=True, status="certified", reasons=tuple(notes), verified_margin=worst, P=found,
                       decay_rate=alpha if decay_rate is not None else None, region_of_attraction=roa,
                       input_bound=bound, bounds={"observer": record}, conditions=tuple(rows), evidence=evidence, **common, **base)
    return replace(cert, reasons=cert.reasons + tuple(caveats(ts, cert)))


def certify_observer(ts, gains: ArrayLike, *, measured, observer_gains: ArrayLike, premises: str | None = None,
                     decay_rate: float | None = None, input_bound: float | None = None, solver: str = "CLARABEL",
                     tolerance: float = 1e-9) -> Certificate:
    """Certify PDC gains run on the estimate of a TS observer with gains L: the joint loop in (x, e).

    Parameters
    ----------
    ts : TSModel
        Continuous time, no disturbance input, with memberships (or one rule).
    gains : array_like
        (r, m, n) PDC gains or (m, n) one gain, applied to the estimate.
    measured : sequence of str or int, or array_like
        The measured outputs y = C x: state names or indices (C selects them), or a (p, n) matrix C.
    observer_gains : array_like
        (r, n, p) observer gains L_j, or (n, p) one gain.
    premises : {None, "measured", "estimated"}
        How the law gets its memberships. None: "measured" when the model's memberships are known to depend
        on measured states only (its scheduling variables' ``depends_on``; a local model's premise states);
        for a sector model whose scheduling variables split into measured and unmeasured ones, the measured
        factors from y and the others estimated ("partly measured"); else "estimated" (always sound, more
        conservative). "measured" for a model that does not record its
        premise states is your statement, said in the scope.
    decay_rate : float, optional
        alpha >= 0: V(z) <= e^(-2 alpha t) V(z(0)), for the plant state and the estimation error together.
    input_bound : float, optional
        mu: also |u| <= mu on the certified set (a model exact on its region): the region of attraction is
        the largest level set of V inside the region on which every gain keeps |u| <= mu, so every run from
        it keeps |u| <= mu (``cert.input_bound``).
    solver, tolerance
        As :func:`tsfuzzy.certify`.

    Returns
    -------
    Certificate
        ``family`` "observer-based", of the joint state z = (x, e) (``state_names`` the plant's and
        ``e_<state>``); ``gains`` the joint gains [K_j, -K_j]; ``bounds["observer"]`` holds C, K, L, the
        premises and the plant's rules, which ``tsfuzzy verify`` rebuilds the joint loop from.

    References
    ----------
    K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley, 2001, ch. 4.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])  # a double integrator
    >>> cert = tsf.certify(ts, [[1.0, 2.0]], measured=["x1"], observer_gains=[[4.0], [4.0]])
    >>> cert.verified, cert.state_names
    (True, ('x1', 'x2', 'e_x1', 'e_x2'))
    """
    ts, C, outputs, prem, note = _prepare(ts, measured, premises)
    K = check_gains(ts, gains)
    L = check_observer_gains(ts, observer_gains, C.shape[0])
    return _run(ts, C, outputs, prem, note, K, L, decay_rate=decay_rate, solver=solver, tolerance=tolerance,
                input_bound=input_bound)


def _best_then_least(problems, solver):
    """The problem of ``problems`` (one per scaling tried) with the largest margin t*, then in it the least
    gain bound subject to half that margin; its output, or None when no margin is positive.

    Each problem is ``(cons_at, bound, extra, read)``: the constraints at margin t, the gain-bound variable,
    the constraints that bound the gains by it, and a function that reads the solution.
    Maximizing the margin alone drives the gains up without need; the least bound alone sits on the
    boundary of the LMIs (and a poor scaling gives a margin of 1e-10): hence the two solves.
    """
    best, best_t = None, 0.0
    for problem in problems:
        cons_at = problem[0]
        t = cp.Variable()
        outcome = solve(cp.Problem(cp.Maximize(t), cons_at(t) + [t <= 1]), solver)
        if outcome.has_solution and t.value is not None and float(t.value) > best_t:
            best, best_t = problem, float(t.value)
    if best is None:
        return None
    cons_at, bound, extra, read = best
    outcome = solve(cp.Problem(cp.Minimize(bound), cons_at(best_t / 2) + extra), solver)
    if not outcome.has_solution:
        t = cp.Variable()
        solve(cp.Problem(cp.Maximize(t), cons_at(t) + [t <= 1]), solver)  # back to the margin point
    return read()


def _feedback_gains(ts, alpha, solver):
    """Step 1: PDC state-feedback gains with the decay rate, or None.

    X = P^-1 with trace(X) <= n, the margin first, then the least kappa with
    [[kappa I, M_k], [M_k^T, X]] >= 0 (||M_k X^-1/2|| <= sqrt(kappa), in the scaled coordinates).
    """
    n, m = ts.n_states, ts.n_inputs
    pairs = tuple(tuple(p) for p in ts.pairs) if ts.has_memberships else ()

    def problem(sc):
        At, Bt = sc.rules(np.asarray(ts.As), np.asarray(ts.Bs))
        X = cp.Variable((n, n), symmetric=True)
        M = [cp.Variable((m, n)) for _ in range(ts.n_rules)]
        kappa = cp.Variable()
        conds = [sym(N) for _, N in feedback_conditions(At, Bt, X, M, pairs, alpha)]

        def cons_at(t):
            return [N << -t * np.eye(n) for N in conds] + [X >> t * np.eye(n), cp.trace(X) <= n]

        def read():
            if X.value is None or any(Mk.value is None for Mk in M):
                return None
            Xv = np.asarray(X.value, dtype=float)
            Kt = [np.linalg.solve(Xv.T, np.asarray(Mk.value, dtype=float).T).T for Mk in M]
            return np.array([sc.Su @ k / sc.state[None, :] for k in Kt])
        return cons_at, kappa, [sym(cp.bmat([[kappa * np.eye(m), Mk], [Mk.T, X]])) >> 0 for Mk in M], read
    return _best_then_least([problem(sc) for sc in _scalings(ts)], solver)


def _observer_gains(ts, C, K, prem, alpha, solver):
    """Step 2: observer gains L_j for the gains K fixed (P = diag(P1, P2), W_j = P2 L_j), or None.

    trace(P1) + trace(P2) <= 2n, the margin first, then the least nu with [[nu I, W_j^T], [W_j, P2]] >= 0
    (||P2^-1/2 W_j|| <= sqrt(nu), scaled coordinates).
    """
    n, p, r = ts.n_states, C.shape[0], ts.n_rules
    As, Bs = np.asarray(ts.As, dtype=float), np.asarray(ts.Bs, dtype=float)

    def problem(sc):
        s = sc.state  # x = diag(s) x~: A~ = S^-1 A S, B~ = S^-1 B, C~ = C S, K~ = K S, L = S L~
        At, Bt, Ct = As / s[None, :, None] * s[None, None, :], Bs / s[None, :, None], C * s[None, :]
        loop = joint_loop(At, Bt, Ct, K * s[None, None, :], np.zeros((r, n, p)), prem)
        P1, P2 = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True)
        W = [cp.Variable((n, p)) for _ in range(r)]
        nu = cp.Variable()
        P = cp.bmat([[P1, np.zeros((n, n))], [np.zeros((n, n)), P2]])
        product = observer_products(loop, At, Bt, Ct, P1, P2, W, cp.bmat)
        conds = [sym(M) for _, M in analysis_conditions(loop, loop.terms(), P, alpha, product)]

        def cons_at(t):
            return ([M << -t * np.eye(2 * n) for M in conds]
                    + [P1 >> t * np.eye(n), P2 >> t * np.eye(n), cp.trace(P1) + cp.trace(P2) <= 2 * n])

        def read():
            if P2.value is None or any(Wj.value is None for Wj in W):
                return None
            P2v = np.asarray(P2.value, dtype=float)
            return np.array([np.linalg.solve(P2v, np.asarray(Wj.value, dtype=float)) * s[:, None] for Wj in W])
        return cons_at, nu, [sym(cp.bmat([[nu * np.eye(p), Wj.T], [Wj, P2]])) >> 0 for Wj in W], read
    return _best_then_least([problem(sc) for sc in _scalings(ts)], solver)


def _scalings(ts):
    """The state scalings the synthesis tries: the balancing of the rules, and none."""
    n, m = ts.n_states, ts.n_inputs
    out = rule_scalings(ts.As, ts.Bs, None, synthesis="balance")
    return out if any(np.allclose(sc.state, 1.0) for sc in out) else out + [identity(n, m)]


def synthesize_observer(ts, *, measured, premises: str | None = None, decay_rate: float | None = None,
                        input_bound: float | None = None, solver: str = "CLARABEL", tolerance: float = 1e-9) -> Design:
    """PDC gains and TS observer gains for the joint loop, by the two-step procedure, then certified.

    Step 1 finds state-feedback PDC gains with the decay rate, step 2 the
    observer gains L_j with those gains fixed (:mod:`.lmis`); the pair is then
    certified by :func:`certify_observer` (solved again with a full P and
    re-checked in numpy), which alone decides. ``input_bound`` is not imposed
    on the synthesis: the certified set is shrunk to where it holds (as
    :func:`certify_observer` does).

    Returns
    -------
    Design
        ``gains`` the PDC gains K_j (r, m, n), ``observer_gains`` the L_j (r, n, p), and the joint certificate.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    >>> design = tsf.synthesize(ts, measured=["x1"], decay_rate=0.5)
    >>> design.verified, design.observer_gains.shape
    (True, (1, 2, 1))
    """
    ts, C, outputs, prem, note = _prepare(ts, measured, premises)
    alpha = fixed_decay_rate(ts, decay_rate, "measured=")
    check_input_bound(ts, input_bound, "measured=")  # before any solve
    args = check_arguments(ts, synthesis=True, tolerance=tolerance, solver=solver)
    K = _feedback_gains(ts, alpha, args.solver)
    L = None if K is None else _observer_gains(ts, C, K, prem, alpha, args.solver)
    if K is None or L is None:
        setup = setup_for(ts, None, "wtg1996", 1)
        base = base_fields(ts, setup, args.solver, args.tolerance, tuple(d.summary() for d in ts.diagnose()),
                           family="observer-based")
        step = "the state-feedback step" if K is None else "the observer step (with the step-1 gains fixed)"
        cert = refusal_certificate(base, [f"{step} of the two-step synthesis gave no point at decay rate {alpha:g} "
                                          "(not proved infeasible: the two steps are a sufficient procedure); try a "
                                          "smaller rate or more measured outputs"], None, "no synthesis point")
        return Design(gains=None, certificate=cert, ts=ts, observer_gains=None)
    cert = _run(ts, C, outputs, prem, note, K, L, decay_rate=decay_rate, solver=args.solver,
                tolerance=args.tolerance, input_bound=input_bound, extra="gains by the two-step procedure (state feedback, then the observer "
                                                "with those gains fixed), then certified on the joint loop")
    if not cert.verified:
        return Design(gains=None, certificate=cert, ts=ts, observer_gains=None)
    return Design(gains=K, certificate=cert, ts=ts, observer_gains=L)

