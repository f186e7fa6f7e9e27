"""Parameter-dependent Lyapunov certificates for every *constant* parameter of a box, re-checked in numpy.

A model with ``uncertainty`` (its rules the box's vertices, no memberships)
and one common gain. :func:`certify_pdlf` solves the Pólya conditions (1)
of :mod:`.lmis` for P(alpha) = sum_k alpha_k P_k; :func:`synthesize_pdlf`
solves the dilated conditions (2) for a gain independent of alpha, over a
line search of the scalar xi. Each solve maximizes the strictness margin t
(every LMI <= -t I, P_k or X_k >= t I, trace(P_k) <= n as normalization; the
LMIs are homogeneous), and the point found is rebuilt in numpy from the
user's matrices and re-checked with a rounding bound
(:mod:`tsfuzzy.certificates.core.verify`): only that re-check decides.

Unlike one common P, P(alpha) says nothing of parameters that vary in time
(V' would have a dP/dt term): the scope says "every constant parameter".
"""

from __future__ import annotations

from dataclasses import replace

import cvxpy as cp
import numpy as np

from ....exceptions import ParameterError
from ....lmi.direct import sym
from ....lmi.solvers import solve
from ...core.arguments import check_arguments, check_model
from ...core.caveats import caveats
from ...core.certificate import Certificate
from ...core.common import Design, base_fields, check_gains, necessary_conditions, refusal_certificate, setup_for
from ...core.evidence import Evidence, names_and_units
from ...core.verify import check_negative, rounding_error
from ....ts.uncertainty import VARIATION
from .lmis import REFERENCE, analysis_blocks, dilated_blocks

__all__ = ["certify_pdlf", "synthesize_pdlf", "recheck_analysis", "recheck_dilated", "XIS", "SCOPE"]

#: the dilation scalars xi tried by the synthesis, times 1 / max ||A_k|| (a line search, as in the literature)
XIS = tuple(float(v) for v in np.logspace(-2, 2, 9))
#: what a parameter-dependent certificate covers
SCOPE = ("every constant parameter in the box (V = x^T P(alpha) x with alpha the parameters' unknown constant "
         "weights; not parameters that vary in time)")
#: the most Pólya coefficients a call may pose
MAX_COEFFICIENTS = 5000


def _He(M):
    return M + M.T


def _np_bmat(rows):
    return np.block(rows)


def _check(ts, K, decay_rate, degree, tolerance, solver, synthesis):
    ts = check_model(ts)
    if getattr(ts, "uncertainty", None) is None:
        raise ParameterError("lyapunov='parameter-dependent' needs a model whose rules are the vertices of a "
                             "parameter box (a model built with uncertainty=...); this one has none, so its rules "
                             "are not constant parameters: use the quadratic certificate")
    if ts.has_memberships:
        raise ParameterError("lyapunov='parameter-dependent' is for a polytope of parameter vertices only (one gain, "
                             "no memberships); this model has premise memberships: use the quadratic certificate")
    if ts.E is not None:
        raise ParameterError("lyapunov='parameter-dependent' certifies the decay rate of the undisturbed loop; this "
                             "model has a disturbance input (ts.E): build it without one, or use the quadratic "
                             "certificate (one P) for the invariant ellipsoid")
    args = check_arguments(ts, synthesis=synthesis, relaxation="polya", degree=degree, decay_rate=decay_rate,
                           tolerance=tolerance, solver=solver)
    from math import comb

    count = comb(args.degree + 2 + ts.n_rules - 1, ts.n_rules - 1)
    if count > MAX_COEFFICIENTS:
        raise ParameterError(f"degree={degree} with {ts.n_rules} vertices poses {count} Pólya coefficients; at most "
                             f"{MAX_COEFFICIENTS}: lower the degree")
    return ts, args


def recheck_analysis(A, B, K, Ps, lam: float, degree: int, tolerance: float):
    """(passed, worst margin, rows) of (1) and P_k > 0, rebuilt in numpy from the user's matrices."""
    G = [A[k] - B[k] @ K for k in range(len(A))]
    conds = analysis_blocks(G, Ps, lam, degree, _He)
    mags = analysis_blocks([np.abs(A[k]) + np.abs(B[k]) @ np.abs(K) for k in range(len(A))],
                           [np.abs(P) for P in Ps], abs(lam), degree, _He)
    n = A.shape[1]
    errors = [rounding_error(m, 2 * n) for _, m in mags]
    conds += [(f"P_{k + 1} > 0", -P) for k, P in enumerate(Ps)]
    errors += [rounding_error(P) for P in Ps]
    return check_negative(conds, tolerance, errors=errors)


def recheck_dilated(A, B, K, Xs, W, xi: float, lam: float, tolerance: float):
    """(passed, worst margin, rows) of (2) with Z = K W and X_k > 0, rebuilt in numpy from the user's matrices."""
    Z = K @ W
    conds = dilated_blocks(A, B, Xs, W, Z, xi, lam, _np_bmat, np.transpose)
    n = A.shape[1]
    eye = np.eye(n)
    errors = []
    for k in range(len(A)):
        F = (np.abs(A[k]) + abs(lam) * eye) @ np.abs(W) + np.abs(B[k]) @ (np.abs(K) @ np.abs(W))
        off = np.abs(Xs[k]) + xi * np.abs(W).T + F
        errors.append(rounding_error(np.block([[2 * xi * F, off], [off.T, 2 * np.abs(W)]]), 2 * n + 2))
    conds += [(f"X_{k + 1} > 0", -X) for k, X in enumerate(Xs)]
    errors += [rounding_error(X) for X in Xs]
    return check_negative(conds, tolerance, errors=errors)


def _solve_analysis(A, B, K, lam, degree, solver):
    r, n = A.shape[0], A.shape[1]
    P = [cp.Variable((n, n), symmetric=True) for _ in range(r)]
    t = cp.Variable()
    G = [A[k] - B[k] @ K for k in range(r)]
    cons = [sym(C) << -t * np.eye(n) for _, C in analysis_blocks(G, P, lam, degree, lambda M: M + M.T)]
    cons += [p >> t * np.eye(n) for p in P] + [cp.trace(p) <= n for p in P] + [t <= 1]
    prob = cp.Problem(cp.Maximize(t), cons)
    outcome = solve(prob, solver)
    if not outcome.has_solution or t.value is None or float(t.value) <= 0:
        return outcome, None  # t <= 0: the conditions have no strictly feasible point
    return outcome, [np.asarray(sym(p.value), dtype=float) for p in P]


def _solve_dilated(A, B, lam, xi, solver):
    r, n, m = A.shape[0], A.shape[1], B.shape[2]
    X = [cp.Variable((n, n), symmetric=True) for _ in range(r)]
    W = cp.Variable((n, n))
    Z = cp.Variable((m, n))
    t = cp.Variable()
    cons = [sym(L) << -t * np.eye(2 * n) for _, L in dilated_blocks(A, B, X, W, Z, xi, lam, cp.bmat, cp.transpose)]
    cons += [x >> t * np.eye(n) for x in X] + [cp.trace(x) <= n for x in X] + [t <= 1]
    prob = cp.Problem(cp.Maximize(t), cons)
    outcome = solve(prob, solver)
    if not outcome.has_solution or W.value is None or t.value is None or float(t.value) <= 0:
        return outcome, None
    Wv = np.asarray(W.value, dtype=float)
    if np.linalg.cond(Wv) > 1e12:
        return outcome, None
    K = np.asarray(Z.value, dtype=float) @ np.linalg.inv(Wv)
    return outcome, ([np.asarray(sym(x.value), dtype=float) for x in X], Wv, K)


def _evidence(ts) -> Evidence:
    return Evidence(lmis="parameter-dependent", A=np.asarray(ts.As, dtype=float), B=np.asarray(ts.Bs, dtype=float),
                    E=None, w_max=None, pairs=(), max_active=ts.n_rules, **names_and_units(ts))


def _certificate(ts, base, K, found: dict, outcome, seconds, lam, rows, worst) -> Certificate:
    form, mats = found["form"], found["matrices"]
    P = np.mean(mats, axis=0) if form == "polya" else np.linalg.inv(np.mean(mats, axis=0))
    record = {"form": form, "matrices": [m.tolist() for m in mats], "W": None if found.get("W") is None
              else found["W"].tolist(), "xi": found.get("xi"), "degree": found["degree"], "decay_rate": lam,
              "meaning": ("V = x^T (sum_k alpha_k P_k) x, P_k = matrices[k]" if form == "polya" else
                          "V = x^T (sum_k alpha_k X_k)^-1 x, X_k = matrices[k], with the dilation W and xi"),
              "reference": REFERENCE}
    notes = [f"V decreases at rate 2 x {lam:g} for {SCOPE}; the conditions "
             + ("are the Pólya coefficients of degree "
                f"{found['degree']} in alpha" if form == "polya" else
                f"are the dilated vertex LMIs (xi = {found['xi']:.3g})") + f", re-checked in numpy ({REFERENCE})"]
    if ts.origin is not None and ts.origin.note:
        notes.append(ts.origin.note)
    cert = Certificate(verified=True, status="certified", reasons=tuple(notes), solver_status=outcome.solver_status,
                       solver_group=outcome.group, solve_seconds=seconds, margin=None, verified_margin=worst, P=P,
                       gains=K, decay_rate=lam, bounds={"parameter_dependent": record}, conditions=tuple(rows),
                       evidence=_evidence(ts), **base)
    return replace(cert, reasons=cert.reasons + tuple(caveats(ts, cert)))


def _failed(base, K, why, outcome, seconds, worst=None) -> Certificate:
    return Certificate(verified=False, status="not certified", reasons=(why,),
                       solver_status="not run" if outcome is None else outcome.solver_status,
                       solver_group="not run" if outcome is None else outcome.group, solve_seconds=seconds,
                       margin=None, verified_margin=worst, P=None,
                       gains=K, decay_rate=None, **base)


def _base(ts, K, args):
    setup = setup_for(ts, K, "polya", args.degree)
    reasons, diagnosis = necessary_conditions(ts, K, K is None)
    base = base_fields(ts, setup, args.solver, args.tolerance, diagnosis, family="parameter-dependent")
    base = dict(base, kind="parameter-dependent", scope=base["scope"].replace(VARIATION, SCOPE))
    return base, reasons


def certify_pdlf(ts, gains, *, decay_rate: float | None = None, degree: int = 1, solver: str = "CLARABEL",
                 tolerance: float = 1e-9) -> Certificate:
    """Certify one gain for every constant parameter of the model's box with V = x^T P(alpha) x.

    Parameters
    ----------
    ts : TSModel
        Rules the vertices of a box (``ts.uncertainty``), no memberships, no disturbance.
    gains : array_like
        One (m, n) gain, u = -K x.
    decay_rate : float, optional
        lam >= 0: V' <= -2 lam V for every constant parameter.
    degree : int
        The Pólya degree d of (1) in :mod:`.lmis` (0: Ramos & Peres 2002).
    solver, tolerance
        As :func:`tsfuzzy.certify`.

    Returns
    -------
    Certificate
        ``family`` "parameter-dependent", ``kind`` "parameter-dependent"; ``bounds["parameter_dependent"]``
        holds the P_k.

    References
    ----------
    H. L. S. Ramos, P. L. D. Peres, IEEE TAC 47(4), 2002; R. C. L. F. Oliveira, P. L. D. Peres, IEEE TAC
    52(7), 2007.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> box = tsf.ParameterBox.of({"k": (0.0, 1.0)}, {"k": 0.5})
    >>> A1, A2 = [[-1.431, -1.827], [-0.033, -0.252]], [[-0.433, -2.297], [2.601, -2.965]]
    >>> ts = tsf.TSModel.from_matrices([A1, A2], [[[0.0], [1.0]]], uncertainty=box)
    >>> tsf.certify(ts, np.zeros((1, 2))).verified  # no common P
    False
    >>> tsf.certify(ts, np.zeros((1, 2)), lyapunov="parameter-dependent").verified
    True
    """
    K = check_gains(check_model(ts), gains)
    ts, args = _check(ts, K, decay_rate, degree, tolerance, solver, False)
    base, reasons = _base(ts, K, args)
    if reasons:
        return refusal_certificate(base, reasons, K, "not run: a necessary condition fails")
    lam = float(args.decay_rate or 0.0)
    A, B = np.asarray(ts.As, dtype=float), np.asarray(ts.Bs, dtype=float)
    outcome, Ps = _solve_analysis(A, B, K[0], lam, args.degree, args.solver)
    if Ps is None:
        return _failed(base, K, f"no parameter-dependent certificate of degree {args.degree}: the conditions have "
                       f"no strictly feasible point the solver found ({outcome.solver_status}); not proved "
                       "infeasible (a higher degree may certify)", outcome, outcome.seconds)
    ok, worst, rows = recheck_analysis(A, B, K[0], Ps, lam, args.degree, args.tolerance)
    if not ok:
        return _failed(base, K, f"the solver's point failed the numpy re-check (margin {worst:.3g} < tolerance "
                       f"{args.tolerance:g}): not certified", outcome, outcome.seconds, worst)
    return _certificate(ts, base, K, {"form": "polya", "matrices": Ps, "degree": args.degree}, outcome,
                        outcome.seconds, lam, rows, worst)


def synthesize_pdlf(ts, *, decay_rate: float | None = None, solver: str = "CLARABEL",
                    tolerance: float = 1e-9) -> Design:
    """Find one gain for every constant parameter of the box, with V = x^T X(alpha)^-1 x (dilated LMIs).

    A line search over xi in :data:`XIS` / max ||A_k||; the first xi whose point passes the numpy
    re-check of (2) (with Z = K W from the gain returned) gives the certificate.

    References
    ----------
    M. C. de Oliveira, J. Bernussou, J. C. Geromel, Systems & Control Letters 37, 1999; P. Apkarian,
    H. D. Tuan, J. Bernussou, IEEE TAC 46(12), 2001.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> box = tsf.ParameterBox.of({"a": (-1.0, 2.0)}, {"a": 0.0})
    >>> ts = tsf.TSModel.from_matrices([[[-1.0]], [[2.0]]], [[[1.0]]], uncertainty=box)
    >>> d = tsf.synthesize(ts, lyapunov="parameter-dependent", decay_rate=0.5)
    >>> d.verified, float(d.gains[0, 0, 0]) > 2.5  # a - k <= -0.5 at a = 2
    (True, True)
    """
    ts = check_model(ts)
    ts, args = _check(ts, None, decay_rate, 0, tolerance, solver, True)
    base, reasons = _base(ts, None, args)
    if reasons:
        return Design(None, refusal_certificate(base, reasons, None, "not run: a necessary condition fails"), ts)
    lam = float(args.decay_rate or 0.0)
    A, B = np.asarray(ts.As, dtype=float), np.asarray(ts.Bs, dtype=float)
    unit = 1.0 / max(1.0, max(float(np.linalg.norm(a, 2)) for a in A))
    seconds, status, worst = 0.0, "not run", None
    outcome = None
    for xi in XIS:
        outcome, found = _solve_dilated(A, B, lam, xi * unit, args.solver)
        seconds += outcome.seconds
        status = outcome.solver_status
        if found is None:
            continue
        Xs, W, K = found
        ok, worst, rows = recheck_dilated(A, B, K, Xs, W, xi * unit, lam, args.tolerance)
        if ok:
            cert = _certificate(ts, base, K[None], {"form": "dilated", "matrices": Xs, "W": W, "xi": xi * unit,
                                                    "degree": 0}, outcome, seconds, lam, rows, worst)
            return Design(cert.gains, cert, ts)
    why = (f"no gain found by the dilated LMIs for any of the {len(XIS)} values of xi tried (last status "
           f"{status}" + ("" if worst is None else f", last re-check margin {worst:.3g}") + "): not proved infeasible")
    return Design(None, _failed(base, None, why, outcome, seconds, worst), ts)
