"""certify (check given gains) and synthesize (find gains), both re-verified in numpy.

See :mod:`tsfuzzy.certificates.families.pdc.formulation` for the LMIs and
:mod:`tsfuzzy.lmi.relaxations` for the relaxations.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from .._blas import one_blas_thread
from ..exceptions import ParameterError
from ..ts.model import TSModel
from .core.arguments import check_arguments, check_model
from ..ts.statespace import as_ts_model
from .core.caveats import caveats
from .core.evidence import pdc_evidence
from .core.certificate import Certificate
from .core.common import (Design, base_fields, check_gains, necessary_conditions, output_vector, start_level,
                     refusal, refusal_certificate, region_of_attraction, setup_for)
from .families.pdc.diagnosis import explain as explain_failure
from .families.saturated.diagnosis import explain_saturated
from .routes import route
from .families.pdc.search import Spec, failure_reason, search

__all__ = ["certify", "synthesize", "Design", "refusal"]


def _run(ts, K, *, relaxation, degree, decay_rate, output, input_bound, x0, phi, solver, tolerance, scale,
         alphas, fallback_solver="SCS", backend="auto", output_bound=None, explain=True):
    """Validate, check the necessary conditions, search, and build the certificate: (cert, gains or None)."""
    synthesis = K is None
    args = check_arguments(ts, synthesis=synthesis, relaxation=relaxation, degree=degree, decay_rate=decay_rate,
                           tolerance=tolerance, solver=solver, fallback_solver=fallback_solver, backend=backend,
                           input_bound=input_bound, x0=x0, phi=phi, output_bound=output_bound, scale=scale,
                           alphas=alphas, explain=explain)
    setup = setup_for(ts, K, args.relaxation, args.degree)
    reasons, diagnosis = necessary_conditions(ts, K, synthesis)
    base = base_fields(ts, setup, args.solver, args.tolerance, diagnosis)
    if reasons:
        return refusal_certificate(base, reasons, K, "not run: a necessary condition fails"), None
    name, c = output_vector(ts, output)
    ob = None
    if args.output_bound is not None:
        ob_name, ob_c = output_vector(ts, args.output_bound[0])
        ob = (ob_name, ob_c, float(args.output_bound[1]))
    spec = Spec(setup, c, args.input_bound, args.x0, args.phi, None if ob is None else ob[1:], args.backend,
                args.solver, args.fallback_solver, args.tolerance, synthesis, args.alphas, args.decay_rate,
                args.scale)
    result = search(spec)
    if not result.passed:
        return _not_certified(spec, result, base, ts if args.explain else None), None
    cert = _certified(ts, spec, result, base, name, ob)
    return cert, cert.gains


def _not_certified(spec: Spec, result, base: dict, ts=None) -> Certificate:
    """The failed certificate; with ``ts``, its reasons and diagnosis say which requirement binds (diagnosis.py)."""
    status, why = failure_reason(spec, result)
    out, fail = result.last, result.best
    told: tuple = ()
    if ts is not None:
        told = explain_failure(ts, spec, result)
        base = dict(base, diagnosis=tuple(base.get("diagnosis", ())) + tuple(e.record() for e in told))
    return Certificate(verified=False, status=status, reasons=(why,) + tuple(e.sentence for e in told),
                       solver_status=out.solver_status,
                       solver_group=out.group, solve_seconds=out.seconds,
                       margin=None if fail is None else fail.t,
                       verified_margin=None if fail is None else fail.worst,
                       P=None if fail is None else fail.P, gains=None if fail is None else fail.K,
                       decay_rate=None, conditions=() if fail is None else tuple(fail.rows),
                       scaling=result.scaling.to_dict(), **base)


def explained(cert: Certificate, explain, solve, options: dict, ts) -> Certificate:
    """A failed saturated-loop certificate with its explanation added (:func:`.diagnosis_saturated.explain_saturated`)."""
    if not explain or cert.verified:
        return cert
    told = explain_saturated(ts, solve, options)
    return replace(cert, reasons=cert.reasons + tuple(e.sentence for e in told),
                   diagnosis=tuple(cert.diagnosis) + tuple(e.record() for e in told))


def _start_level(spec: Spec, P: np.ndarray) -> float | None:
    """x0^T P x0, or the largest V on the ball ||x0|| <= phi; None when neither is given."""
    return start_level(spec.x0, spec.phi, P)


def _input_bound_report(spec: Spec, P: np.ndarray, K: np.ndarray) -> dict:
    """The largest |u| = |K_j x| on the level set the bound was imposed on."""
    if spec.input_bound is None:
        raise ParameterError("an input-bound report needs the input bound that was imposed")
    start = _start_level(spec, P)
    if spec.setup.ellipsoid:  # on the invariant set {V <= max(1, V(x0))}
        level = max(1.0, start) if spec.x0 is not None and start is not None else 1.0
    elif start is None:
        raise ParameterError("an input bound needs x0= or phi=: the level set it holds on")
    else:
        level = start
    Pinv = np.linalg.inv(P)
    achieved = float(np.sqrt(level) * max(np.sqrt(np.linalg.eigvalsh(Kj @ Pinv @ Kj.T).max()) for Kj in K))
    return {"requested": float(spec.input_bound), "achieved": achieved}


def _certified(ts, spec: Spec, result, base: dict, name: str, ob) -> Certificate:
    """The certificate of a re-checked point, with its bounds, notes and caveats."""
    best = result.best
    P, K = best.P, best.K
    notes, roa, bounds = [], None, None
    if spec.setup.ellipsoid:
        Pinv = np.linalg.inv(P)
        bounds = {"alpha": best.alpha, "outputs": {name: best.bound},
                  "extents": {s: float(np.sqrt(Pinv[k, k])) for k, s in enumerate(ts.state_names)}}
        notes.append("every trajectory enters the ellipsoid x^T P x <= 1 and stays there, for any disturbance "
                     "within its bound; outputs end within the bounds listed")
    else:
        roa, roa_notes = region_of_attraction(ts, P)
        notes += roa_notes
        start = _start_level(spec, P)
        if roa and start is not None and start > roa["level"]:
            notes.append(f"the initial states (x^T P x up to {start:.4g}) reach outside the region-of-attraction "
                         f"estimate (level {roa['level']:.4g}): the input and output bounds from them hold for "
                         "the TS model, and for the plant only while it stays in the region")
    verified = best.passed
    ib = None if spec.input_bound is None else _input_bound_report(spec, P, K)
    if ib is not None and ib["achieved"] > ib["requested"] * (1 + 1e-6):
        verified = False
        notes.append(f"the input bound is exceeded: {ib['achieved']:.4g} > {ib['requested']:g}")
    obr = None
    if ob is not None:
        ob_name, ob_c, lam = ob
        achieved = float(np.sqrt(_start_level(spec, P) * (ob_c @ np.linalg.solve(P, ob_c))))
        obr = {"output": ob_name, "requested": lam, "achieved": achieved}
        if achieved > lam * (1 + 1e-6):
            verified = False
            notes.append(f"the output bound is exceeded: {achieved:.4g} > {lam:g}")
    if ts.origin is not None and ts.origin.note:
        notes.append(ts.origin.note)
    cert = Certificate(verified=verified, status="certified" if verified else "not certified",
                       reasons=tuple(notes), solver_status=best.outcome.solver_status,
                       solver_group=best.outcome.group, solve_seconds=best.outcome.seconds, margin=best.t,
                       verified_margin=best.worst, P=P, gains=K,
                       decay_rate=None if spec.setup.ellipsoid else best.alpha, region_of_attraction=roa,
                       bounds=bounds, input_bound=ib, output_bound=obr, scaling=result.scaling.to_dict(),
                       conditions=tuple(best.rows), evidence=pdc_evidence(ts, spec, best), **base)
    return replace(cert, reasons=cert.reasons + tuple(caveats(ts, cert)))


@one_blas_thread
def certify(ts: TSModel, gains: ArrayLike, relaxation: str = "wtg1996", *, degree: int = 1,
            decay_rate: float | str | None = None, output: str | ArrayLike | None = None,
            input_bound: float | None = None, solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True,
            alphas: ArrayLike | None = None, backend: str = "auto", saturation: ArrayLike | None = None,
            gain_bound: float | None = None, shape: ArrayLike | None = None, explain: bool = True,
            hinf: tuple | None = None, cost: tuple | None = None, objective: str | None = None,
            x0: ArrayLike | None = None, lyapunov: str = "quadratic",
            membership_rate: float | ArrayLike | str | None = None) -> Certificate:
    """Is there a quadratic Lyapunov function for the PDC closed loop with these gains?

    Solves the LMIs of :mod:`tsfuzzy.certificates.families.pdc.formulation` with the
    relaxation chosen, maximizing the strictness margin, then re-checks every
    LMI in numpy in the user's coordinates; ``verified`` comes only from that
    re-check. A TS model with a disturbance (``ts.E``) gets an
    invariant-ellipsoid certificate with the smallest bound on ``output``.

    Parameters
    ----------
    ts : TSModel
    gains : array_like
        (r, m, n) PDC gains, or (m, n) one common gain (u = -K x).
    relaxation : {"wtg1996", "tanaka1998", "tuan2001", "liu-zhang2003", "polya"}
    degree : int
        Polya degree d (``relaxation="polya"``).
    decay_rate : None, float or "max"
        Require V' <= -2 alpha V, or find the largest alpha (bisection on the GEVP).
    output : str or array, optional
        Ellipsoid certificates: the output c x whose final value is bounded (default: the first state).
    input_bound : float, optional
        mu: also certify |u| = |K_j x| <= mu on the certificate's ellipsoid
        (see :func:`synthesize`).
    alphas : array_like, optional
        Invariant-ellipsoid certificates: the rates alpha (> 0) tried for
        V' <= -alpha (V - 1), instead of the default grid.
    saturation : float or array_like, optional
        u_max (one per input): certify the loop with the actuator clipping at
        it, u = sat(-K x) (generalized sector condition), instead of the linear loop.
    gain_bound : float, optional
        kappa: ||K_j||_2 <= kappa, checked for the gains given.
    shape : array_like, optional
        With ``saturation``: how the region of attraction is maximized (None
        its volume, an (n,) direction, or an (n, n) shape X0).
    solver : str
        A cvxpy SDP solver (default Clarabel). An answer it reports as
        inaccurate is re-checked first and used when its point passes the
        numpy re-check (which alone decides); only a point that fails is
        solved again with SCS, and the certificate names the solver whose
        answer it used.
    tolerance : float
        Pass mark of the re-check (smallest eigenvalue of each equilibrated LMI).
    scale : bool
        Balance states and inputs before solving (reported in ``cert.scaling``).
    backend : {"auto", "direct", "cvxpy"}
        "direct" compiles the LMIs for Clarabel without cvxpy
        (:mod:`tsfuzzy.lmi.direct`; 2.5-4x faster end to end on the designs);
        "cvxpy" builds them with cvxpy, for any SDP solver it supports;
        "auto" (default) is "direct" for Clarabel and "cvxpy" otherwise.
        Both give the same verdicts (benchmarks/completeness.py); the numpy
        re-check is the same either way.
    cost, objective, x0 : optional
        ``cost=(Q, R)``: a certified bound on J = int (x^T Q x + u^T R u) dt,
        minimized for ``x0``, or by ``objective`` "trace" / "worst" (see
        :func:`tsfuzzy.certificates.families.cost.cost.certify_cost`).
    explain : bool
        When no certificate comes out, re-solve without each optional
        requirement asked for (here the decay rate) and say in
        ``cert.reasons`` which one binds and the largest value that is
        feasible (:mod:`tsfuzzy.certificates.families.pdc.diagnosis`; at most a few
        solves). The verdict never changes. False skips it.
    lyapunov, membership_rate : optional
        ``lyapunov="fuzzy"`` with ``membership_rate=phi`` (a number, one per
        rule, or "max"): a fuzzy Lyapunov certificate V = x^T (sum_k h_k P_k) x
        assuming |dh_k/dt| <= phi_k on its level set (sampled, not proved;
        :mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov`). Default "quadratic".
    hinf : (C, D), optional
        The L2 gain (H-infinity) certificate instead: the smallest certified
        gamma with ||z||_2 <= gamma ||w||_2 from x(0) = 0, z = C x + D u (C a
        (p, n) array or a state name, D (p, m) or None), w entering through
        the model's E, in ``cert.bounds["l2_gain"]``
        (:mod:`tsfuzzy.certificates.families.hinf.hinf`); not combinable with the other
        requirements.

    Returns
    -------
    Certificate

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
    ...                                memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
    >>> tsf.certify(ts, np.zeros((2, 1, 2))).verified
    True
    """
    ts = as_ts_model(ts)  # a control.StateSpace: a one-rule LTI model (tsfuzzy.interop)
    taken, result = route("certify", certify, dict(locals()))  # discrete, cost, L2 gain, saturation (routes.py)
    if taken:
        return result
    K = check_gains(check_model(ts), gains)
    cert, _ = _run(ts, K, relaxation=relaxation, degree=degree, decay_rate=decay_rate, output=output,
                   input_bound=input_bound, x0=None, phi=None, solver=solver, tolerance=tolerance, scale=scale,
                   alphas=alphas, backend=backend, explain=explain)
    return cert


@one_blas_thread
def synthesize(ts: TSModel, relaxation: str = "wtg1996", *, degree: int = 1, decay_rate: float | str | None = None,
               input_bound: float | None = None, x0: ArrayLike | None = None, phi: float | None = None,
               output: str | ArrayLike | None = None, output_bound: tuple[str | ArrayLike, float] | None = None,
               solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True, alphas: ArrayLike | None = None,
               backend: str = "auto", saturation: ArrayLike | None = None, gain_bound: float | None = None,
               shape: ArrayLike | None = None, explain: bool = True, hinf: tuple | None = None,
               cost: tuple | None = None, objective: str | None = None, lyapunov: str = "quadratic",
               membership_rate: float | ArrayLike | str | None = None) -> Design:
    """Find PDC gains and their certificate together (X = P^-1, M_j = K_j X).

    A TS model without memberships (a polytope) gets one common gain. With a
    disturbance (``ts.E``) the gain minimizes the certified bound on
    ``output`` over the invariant ellipsoid. The requirements asked for are
    imposed in the synthesis LMIs, and the certificate is re-checked in numpy
    before ``verified``, as :func:`certify`'s is.

    Parameters
    ----------
    ts : TSModel
        The model (a ``control.StateSpace`` is taken as a one-rule model). A
        discrete-time model (:func:`tsfuzzy.discretize`) gets the discrete-time LMIs.
    relaxation : {"wtg1996", "tanaka1998", "tuan2001", "liu-zhang2003", "polya"}
        How the double sum over rule pairs becomes finitely many LMIs
        (:data:`tsfuzzy.RELAXATIONS`).
    degree : int
        Polya degree d (``relaxation="polya"`` only).
    decay_rate : None, float or "max"
        Require V' <= -2 alpha V, or find the largest alpha. Disturbance
        models search their own rate and take none.
    input_bound : float, optional
        mu: require |u| <= mu on the ellipsoid {x^T P x <= x0^T P x0} through
        ``x0`` (or the ball ||x0|| <= ``phi``) for stability designs; for
        disturbance designs on the invariant ellipsoid {V <= 1}, or, with
        ``x0``, on the invariant set {V <= L} that holds x0 (L searched with
        alpha), so that |u| <= mu along the whole run from x0.
    x0 : array_like, optional
        (n,) an initial state: the ellipsoid of the input and output bounds
        passes through it; with ``cost``, the state whose cost bound is minimized.
    phi : float, optional
        The radius of the ball of initial states used instead of ``x0``.
    output : str or array_like, optional
        Disturbance designs: the output c x whose certified final bound is
        minimized (default: the first state).
    output_bound : (output, lam), optional
        Require |c x(t)| <= lam for all t >= 0 from x0 (or ||x0|| <= phi), by
        [[X, X c^T], [c X, lam^2]] >= 0 on the same ellipsoid.
    solver, tolerance, scale, backend, alphas
        As in :func:`certify`: the SDP solver, the pass mark of the numpy
        re-check, the state scaling, the LMI compiler, and (``alphas``) the
        rates of the bisection grid an invariant-ellipsoid design tries.
    saturation : float or array_like, optional
        u_max (one per input): the actuator clips at it, and the gains are
        synthesized for the saturated loop (generalized sector condition),
        with a region of attraction or an invariant set inside the region
        where the sector condition holds.
    gain_bound : float, optional
        kappa: require ||K_j||_2 <= kappa for every rule (saturated synthesis).
    shape : array_like, optional
        Saturated designs: the directions along which the region of
        attraction is enlarged (default: its volume).
    explain : bool
        When the synthesis fails, ``cert.reasons`` also say which optional
        requirement (input bound, output bound, decay rate) binds, found by
        re-solving without each, and the tightest value of it that is
        feasible (a short bisection; :mod:`tsfuzzy.certificates.families.pdc.diagnosis`),
        or that none is the cause. The verdict never changes. Default True.
    hinf : (C, D), optional
        Gains minimizing the certified L2 gain from the disturbance w (entering
        through ``ts.E``) to z = C x + D u
        (:func:`tsfuzzy.certificates.families.hinf.hinf.synthesize_hinf`).
    cost : (Q, R), optional
        Guaranteed-cost gains: a certified bound J <= x0^T P x0 on
        J = int (x^T Q x + u^T R u) dt, minimized by ``objective``.
    objective : {"x0", "trace", "worst"}, optional
        What a guaranteed-cost synthesis minimizes: the bound from ``x0``,
        the trace of P, or the worst case over the region.
    lyapunov : {"quadratic", "fuzzy"}
        "fuzzy": gains with a fuzzy Lyapunov certificate V = x^T (sum_k h_k P_k) x
        (:func:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov.synthesize_fuzzy`).
    membership_rate : float, array_like or "max", optional
        phi: the assumed bound |dh_k/dt| <= phi_k of a fuzzy Lyapunov
        certificate (a number, one per rule, or "max").

    Returns
    -------
    Design
        The gains (None when not certified), the certificate and the model.

    See Also
    --------
    certify : the same LMIs for gains given.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
    ...                                memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
    >>> design = tsf.synthesize(ts, decay_rate=0.5)
    >>> design.verified, design.gains.shape
    (True, (2, 1, 2))
    """
    ts = as_ts_model(ts)  # a control.StateSpace: a one-rule LTI model (tsfuzzy.interop)
    taken, result = route("synthesize", synthesize, dict(locals()))  # discrete, cost, L2 gain, saturation
    if taken:
        return result
    cert, K = _run(check_model(ts), None, relaxation=relaxation, degree=degree, decay_rate=decay_rate, output=output,
                   input_bound=input_bound, x0=x0, phi=phi, solver=solver, tolerance=tolerance, scale=scale,
                   alphas=alphas, backend=backend, output_bound=output_bound, explain=explain)
    return Design(gains=K if cert.verified else None, certificate=cert, ts=ts)
