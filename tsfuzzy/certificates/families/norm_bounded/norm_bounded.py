"""PDC quadratic stability for every norm-bounded uncertainty F(t), ||F(t)|| <= 1: certify and synthesize.

The LMIs are in :mod:`.lmis`. Each solve maximizes the strictness margin t
(every condition <= -t I, P or X >= t I, trace <= n as normalization: the
LMIs are homogeneous in (P, eps) and in (X, M, delta)); the point found is
re-checked in numpy in the analysis form with a rounding bound
(:mod:`tsfuzzy.certificates.core.verify`), which alone decides.
"""

from __future__ import annotations

from dataclasses import replace

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from ...._validation import check_finite_array
from ....exceptions import ParameterError, ShapeError
from ....lmi.direct import sym
from ....lmi.solvers import solve
from ...core.arguments import check_arguments, check_model
from ...core.caveats import caveats
from ...core.certificate import Certificate
from ...core.common import (Design, base_fields, check_gains, necessary_conditions, refusal_certificate,
                            region_of_attraction, setup_for)
from ...core.evidence import Evidence, names_and_units
from ...core.verify import check_negative, definiteness_margin, rounding_error
from .lmis import REFERENCE, analysis_blocks, synthesis_blocks, wtg_conditions

__all__ = ["certify_norm_bounded", "synthesize_norm_bounded", "check_uncertainty", "recheck"]


def check_uncertainty(ts, norm_bounded) -> tuple[np.ndarray, np.ndarray]:
    """(H, E) of ``norm_bounded=(H, E)``: H (n, p), E (q, n), finite, not both zero."""
    try:
        H, E = norm_bounded
    except (TypeError, ValueError):
        raise ParameterError(f"norm_bounded must be a pair (H, E) of matrices (A_i + H F E, ||F|| <= 1), got "
                             f"{norm_bounded!r}") from None
    n = ts.n_states
    H = check_finite_array("norm_bounded H", H)
    E = check_finite_array("norm_bounded E", E)
    H = H.reshape(n, 1) if H.ndim == 1 and H.size == n else H
    E = E.reshape(1, n) if E.ndim == 1 and E.size == n else E
    if H.ndim != 2 or H.shape[0] != n or H.shape[1] == 0:
        raise ShapeError(f"norm_bounded H must have shape ({n}, p), found {H.shape}")
    if E.ndim != 2 or E.shape[1] != n or E.shape[0] == 0:
        raise ShapeError(f"norm_bounded E must have shape (q, {n}), found {E.shape}")
    if not np.any(H) or not np.any(E):
        raise ParameterError("norm_bounded: H or E is zero, so there is no uncertainty: certify without it")
    return H, E


def recheck(setup, K, H, E, P, eps, alpha: float, tolerance: float):
    """(passed, worst, rows): every WTG condition of the analysis form and P > 0, from the user's matrices."""
    U = analysis_blocks(setup.As, setup.Bs, K, H, E, P, eps, alpha, np.block, np.transpose, setup.gain_index)
    Ua = analysis_blocks(np.abs(setup.As), -np.abs(setup.Bs), np.abs(K), np.abs(H), np.abs(E), np.abs(P),
                         abs(eps), abs(alpha), np.block, np.transpose, setup.gain_index)
    conds = wtg_conditions(U, setup.r, setup.pairs)
    errors = [rounding_error(np.abs(M)) for _, M in wtg_conditions(Ua, setup.r, setup.pairs)]
    ok, worst, rows = check_negative(conds, tolerance, errors=errors)
    pm = definiteness_margin(P, None, rounding_error(P))
    return ok and pm >= tolerance, min(worst, pm), [("P > 0", pm)] + rows


def _solve(setup, H, E, alpha, solver, K=None):
    n, m = setup.n, setup.Bs.shape[2]
    V = cp.Variable((n, n), symmetric=True)
    s = cp.Variable(nonneg=True)  # eps (analysis) or delta (synthesis)
    t = cp.Variable()
    if K is not None:
        blocks = analysis_blocks(setup.As, setup.Bs, K, H, E, V, s, alpha, cp.bmat, cp.transpose, setup.gain_index)
        Ms = []
    else:
        Ms = [cp.Variable((m, n)) for _ in range(setup.n_gains)]
        blocks = synthesis_blocks(setup.As, setup.Bs, Ms, H, E, V, s, alpha, cp.bmat, cp.transpose,
                                  setup.gain_index)
    cons = [sym(M) << -t * np.eye(M.shape[0]) for _, M in wtg_conditions(blocks, setup.r, setup.pairs)]
    cons += [V >> t * np.eye(n), cp.trace(V) <= n, t <= 1]
    outcome = solve(cp.Problem(cp.Maximize(t), cons), solver)
    if not outcome.has_solution or t.value is None or float(t.value) <= 0 or not s.value:
        return outcome, None
    Vv = np.asarray(sym(V.value), dtype=float)
    if K is not None:
        return outcome, (Vv, np.asarray(K, dtype=float), float(s.value))
    K_found = np.array([np.linalg.solve(Vv.T, np.asarray(M.value, dtype=float).T).T for M in Ms])
    P = np.linalg.inv(Vv)
    return outcome, ((P + P.T) / 2, K_found, 1.0 / float(s.value))


def _run(ts, K, norm_bounded, *, decay_rate, solver, tolerance) -> Certificate:
    ts = check_model(ts)
    synthesis = K is None
    if ts.E is not None:
        raise ParameterError("norm_bounded certifies the undisturbed loop; this model has a disturbance input "
                             "(ts.E): build it without one")
    H, E = check_uncertainty(ts, norm_bounded)
    args = check_arguments(ts, synthesis=synthesis, decay_rate=decay_rate, tolerance=tolerance, solver=solver)
    if args.decay_rate == "max":
        raise ParameterError('decay_rate="max" has no form with norm_bounded: give a rate >= 0')
    alpha = float(args.decay_rate or 0.0)
    setup = setup_for(ts, K, "wtg1996", 1)
    reasons, diagnosis = necessary_conditions(ts, K, synthesis)
    base = base_fields(ts, setup, args.solver, args.tolerance, diagnosis, family="norm-bounded")
    base = dict(base, scope=base["scope"] + f"; for every uncertainty A_i + H F(t) E with ||F(t)|| <= 1 "
                                             f"(H {H.shape[0]}x{H.shape[1]}, E {E.shape[0]}x{E.shape[1]}; "
                                             "F may vary in time)")
    if reasons:
        return refusal_certificate(base, reasons, K, "not run: a necessary condition fails")
    outcome, found = _solve(setup, H, E, alpha, args.solver, K)
    if found is None:
        return Certificate(verified=False, status="not certified", reasons=(
            f"no certificate for the norm-bounded uncertainty: the LMIs have no strictly feasible point the solver "
            f"found ({outcome.solver_status}); not proved infeasible",), solver_status=outcome.solver_status,
            solver_group=outcome.group, solve_seconds=outcome.seconds, margin=None, verified_margin=None, P=None,
            gains=None if K is None else K, decay_rate=None, **base)
    P, Kf, eps = found
    check_setup = replace(setup, K=Kf)
    ok, worst, rows = recheck(check_setup, Kf, H, E, P, eps, alpha, args.tolerance)
    gains = setup.rule_gains(Kf)
    if not ok:
        return Certificate(verified=False, status="not certified", reasons=(
            f"the solver's point failed the numpy re-check (margin {worst:.3g} < tolerance {args.tolerance:g})",),
            solver_status=outcome.solver_status, solver_group=outcome.group, solve_seconds=outcome.seconds,
            margin=None, verified_margin=worst, P=P, gains=gains, decay_rate=None, conditions=tuple(rows), **base)
    roa, notes = region_of_attraction(ts, P)
    what = "the synthesized PDC gains" if synthesis else "the given PDC gains"
    notes = [f"V = x^T P x decreases at rate 2 x {alpha:g} for {what} and every F(t) with ||F(t)|| <= 1 "
             f"(S-procedure multiplier eps = {eps:.4g}; {REFERENCE})"] + list(notes)
    record = {"H": H.tolist(), "E": E.tolist(), "epsilon": eps,
              "meaning": "x' = sum_i h_i ((A_i + H F(t) E) x + B_i u), ||F(t)|| <= 1", "reference": REFERENCE}
    evidence = Evidence(lmis="norm-bounded", A=np.asarray(setup.As, dtype=float), B=np.asarray(setup.Bs, dtype=float),
                        E=None, w_max=None, pairs=tuple(tuple(p) for p in setup.pairs),
                        max_active=int(setup.max_active), **names_and_units(ts))
    cert = Certificate(verified=True, status="certified", reasons=tuple(notes), solver_status=outcome.solver_status,
                       solver_group=outcome.group, solve_seconds=outcome.seconds, margin=None, verified_margin=worst,
                       P=P, gains=gains, decay_rate=alpha if decay_rate is not None else None,
                       region_of_attraction=roa, bounds={"norm_bounded": record}, conditions=tuple(rows),
                       evidence=evidence, **base)
    return replace(cert, reasons=cert.reasons + tuple(caveats(ts, cert)))


def certify_norm_bounded(ts, gains: ArrayLike, *, norm_bounded: tuple, decay_rate: float | None = None,
                         solver: str = "CLARABEL", tolerance: float = 1e-9) -> Certificate:
    """Certify PDC gains for x' = sum_i h_i ((A_i + H F(t) E) x + B_i u) and every ||F(t)|| <= 1.

    Parameters
    ----------
    ts : TSModel
        Continuous time, no disturbance input.
    gains : array_like
        (r, m, n) PDC gains or (m, n) one gain.
    norm_bounded : (H, E)
        H (n, p) and E (q, n) of the uncertainty H F(t) E, the same for every rule.
    decay_rate, solver, tolerance
        As :func:`tsfuzzy.certify`.

    Returns
    -------
    Certificate
        ``family`` "norm-bounded"; ``bounds["norm_bounded"]`` holds H, E and the multiplier eps.

    References
    ----------
    K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001, ch. 5.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[1.0]]], [[[2.0]]])  # x' = (1 + 0.5 F) x + 2 u: stable iff k > 0.75
    >>> tsf.certify(ts, [[0.8]], norm_bounded=([[0.5]], [[1.0]])).verified
    True
    >>> tsf.certify(ts, [[0.7]], norm_bounded=([[0.5]], [[1.0]])).verified
    False
    """
    K = check_gains(check_model(ts), gains)
    return _run(ts, K, norm_bounded, decay_rate=decay_rate, solver=solver, tolerance=tolerance)


def synthesize_norm_bounded(ts, *, norm_bounded: tuple, decay_rate: float | None = None, solver: str = "CLARABEL",
                            tolerance: float = 1e-9) -> Design:
    """Find PDC gains certified for every ||F(t)|| <= 1 (the synthesis form of :mod:`.lmis`).

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[1.0]]], [[[2.0]]])
    >>> d = tsf.synthesize(ts, norm_bounded=([[0.5]], [[1.0]]), decay_rate=0.25)
    >>> d.verified, float(d.gains[0, 0, 0]) > (1.0 + 0.5 + 0.25) / 2.0
    (True, True)
    """
    ts = check_model(ts)
    cert = _run(ts, None, norm_bounded, decay_rate=decay_rate, solver=solver, tolerance=tolerance)
    return Design(gains=cert.gains if cert.verified else None, certificate=cert, ts=ts)
