"""certify (check given gains) and synthesize (find gains), both re-verified in numpy.

The two entries of the certificate families: each call goes to the first
family of :data:`~tsfuzzy.certificates.families.FAMILIES` that applies
(fuzzy Lyapunov, discrete time, guaranteed cost, L2 gain, saturated loop,
and PDC for every other call). See :mod:`tsfuzzy.certificates.families.pdc.formulation`
for the PDC LMIs and :mod:`tsfuzzy.lmi.relaxations` for the relaxations.
"""

from __future__ import annotations

from typing import Any

from numpy.typing import ArrayLike

from .._blas import one_blas_thread
from ..ts.model import TSModel
from ..ts.statespace import as_ts_model
from .core.certificate import Certificate
from .core.common import Design, refusal
from .core.family import Request
from .families import family_of

__all__ = ["certify", "synthesize", "Design", "refusal"]


def _dispatch(entry, values: dict) -> Any:
    """The call handed to the first family of :data:`~tsfuzzy.certificates.families.FAMILIES` that applies.

    The family refuses, by name, every option set that it has no form for
    (:meth:`~tsfuzzy.certificates.core.family.Family.refuse_others`), then
    certifies or synthesizes.
    """
    request = Request.of(entry, values)
    return family_of(request).run(request)


@one_blas_thread
def certify(ts: TSModel, gains: ArrayLike, relaxation: str = "wtg1996", *, degree: int = 1,
            decay_rate: float | str | None = None, output: str | ArrayLike | None = None,
            input_bound: float | None = None, solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True,
            alphas: ArrayLike | None = None, backend: str = "auto", saturation: ArrayLike | None = None,
            gain_bound: float | None = None, shape: ArrayLike | None = None, explain: bool = True,
            hinf: tuple | None = None, cost: tuple | None = None, objective: str | None = None,
            x0: ArrayLike | None = None, lyapunov: str = "quadratic",
            membership_rate: float | ArrayLike | str | dict | None = None, lyapunov_degree: int | None = None,
            rate_term: str = "auto",
            norm_bounded: tuple | None = None, sampling_period: float | None = None,
            measured: ArrayLike | None = None, observer_gains: ArrayLike | None = None,
            premises: str | None = None, law: str = "pdc") -> Certificate:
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
    lyapunov, membership_rate, lyapunov_degree, rate_term, law : optional
        ``lyapunov="fuzzy"`` with ``membership_rate=phi`` (a number, one per
        rule, "max", or a dict {premise: phi_k} bounding each premise weight's
        rate on a model with product memberships,
        :mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.premise_rates`): a fuzzy Lyapunov certificate V = x^T (sum_k h_k P_k) x
        assuming |dh_k/dt| <= phi_k on its level set (proved by interval arithmetic when the model records its
        memberships' structure, ``ts.premise_form``; sampled otherwise, and then "conditionally certified":
        :mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov`). Default "quadratic".
        ``lyapunov_degree=g`` with it: P(h) a homogeneous polynomial of
        degree g in the memberships, the rate term checked exactly at the
        vertices of {|dh_k/dt| <= phi_k, sum_k dh_k/dt = 0}, and
        ``relaxation="polya"``, ``degree=d`` its Pólya degree
        (:mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.polynomial`;
        :func:`synthesize` has a form too). ``rate_term`` ("auto", "vertices", "slack"): the
        published conditions' rate term at the vertices of its polytope
        (exact) or bounded through a slack R; "auto" takes the vertices up to
        16 of them. ``law``: "pdc" only (the gains given are PDC gains; a non-PDC law is designed by
        :func:`synthesize`).
        ``lyapunov="parameter-dependent"`` on a model with ``uncertainty``:
        V = x^T (sum_k alpha_k P_k) x for every *constant* parameter of the
        box, ``degree`` its Pólya degree in alpha, ``decay_rate`` as above
        (:mod:`tsfuzzy.certificates.families.parameter_dependent.pdlf`).
    norm_bounded : (H, E), optional
        The plant x' = sum_i h_i ((A_i + H F(t) E) x + B_i u) with F(t)
        unknown, ||F(t)|| <= 1: the certificate holds for every such F
        (S-procedure; :mod:`tsfuzzy.certificates.families.norm_bounded.lmis`).
    sampling_period : float, optional
        T: the gains run as a digital law on the continuous model, the
        state and the premises sampled at instants at most T apart (any
        sequence) and the input held between them; the certificate holds
        for every such sampling (the input-delay approach;
        :mod:`tsfuzzy.certificates.families.sampled_data.lmis`). The largest
        T: :func:`tsfuzzy.max_sampling_period`.
    measured : sequence of str, or array_like, optional
        The outputs y = C x a TS observer measures (state names, or C):
        the gains act on its estimate, u = -sum_k g_k K_k x_hat, and the
        certificate is of the joint loop in (x, e = x - x_hat)
        (:mod:`tsfuzzy.certificates.families.observer_based.lmis`); needs
        ``observer_gains``.
    observer_gains : array_like, optional
        (r, n, p) or (n, p): the observer gains L_j (with ``measured``).
    premises : {None, "measured", "estimated"}, optional
        With ``measured``: whether the law's memberships are computed from
        measured states (None: when the model shows it) or from the estimate
        (h(x) and h(x_hat) then treated as unrelated).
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
    return _dispatch(certify, dict(locals()))


@one_blas_thread
def synthesize(ts: TSModel, relaxation: str = "wtg1996", *, degree: int = 1, decay_rate: float | str | None = None,
               input_bound: float | None = None, x0: ArrayLike | None = None, phi: float | None = None,
               output: str | ArrayLike | None = None, output_bound: tuple[str | ArrayLike, float] | None = None,
               solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True, alphas: ArrayLike | None = None,
               backend: str = "auto", saturation: ArrayLike | None = None, gain_bound: float | None = None,
               shape: ArrayLike | None = None, explain: bool = True, hinf: tuple | None = None,
               cost: tuple | None = None, objective: str | None = None, lyapunov: str = "quadratic",
               membership_rate: float | ArrayLike | str | dict | None = None, lyapunov_degree: int | None = None,
               rate_term: str = "auto",
               norm_bounded: tuple | None = None, sampling_period: float | None = None,
               measured: ArrayLike | None = None, premises: str | None = None,
               observer_gains: ArrayLike | None = None, law: str = "pdc") -> Design:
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
    lyapunov : {"quadratic", "fuzzy", "parameter-dependent"}
        "fuzzy": gains with a fuzzy Lyapunov certificate V = x^T (sum_k h_k P_k) x
        (:func:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov.synthesize_fuzzy`).
        "parameter-dependent" (a model with ``uncertainty``): one gain for every constant parameter of the
        box, by dilated LMIs (:func:`tsfuzzy.certificates.families.parameter_dependent.pdlf.synthesize_pdlf`).
    norm_bounded : (H, E), optional
        Gains for every uncertainty A_i + H F(t) E, ||F(t)|| <= 1
        (:func:`tsfuzzy.certificates.families.norm_bounded.norm_bounded.synthesize_norm_bounded`).
    sampling_period : float, optional
        Gains for the sampled-data loop with gaps up to T on the continuous
        model (:func:`tsfuzzy.certificates.families.sampled_data.sampled.synthesize_sampled`).
    measured : sequence of str, or array_like, optional
        An observer-based design: PDC gains and TS observer gains for the
        outputs y = C x, certified on the joint loop (``Design.observer_gains``;
        :func:`tsfuzzy.certificates.families.observer_based.observer.synthesize_observer`).
    premises : {None, "measured", "estimated"}, optional
        With ``measured``: as :func:`certify`.
    observer_gains : None
        Refused: ``synthesize`` designs them.
    membership_rate : float, array_like, dict or "max", optional
        phi: the assumed bound |dh_k/dt| <= phi_k of a fuzzy Lyapunov
        certificate (a number, one per rule, or "max"), or {premise: phi_k}
        for each premise weight of product memberships (as :func:`certify`).
    rate_term : {"auto", "vertices", "slack"}
        As :func:`certify` (with ``lyapunov="fuzzy"``).
    lyapunov_degree : int, optional
        With ``lyapunov="fuzzy"``: PDC gains with a polynomial P(h) of
        degree g, by the dilated (Finsler) LMIs, ``relaxation="polya"`` and
        ``degree=d`` their Pólya degree
        (:mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.polynomial_synthesis`;
        Clarabel only).
    law : {"pdc", "non-pdc"}
        With ``lyapunov="fuzzy"``, "non-pdc": the law u = -F(h) X(h)^-1 x with V = x^T X(h)^-1 x,
        whose synthesis LMIs are convex (no multiplier search;
        :mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.non_pdc`, Clarabel only); ``relaxation="polya"``,
        ``degree=d`` raise the Pólya degree of its double sum. The design's ``law`` is then the
        controller (:class:`tsfuzzy.NonPDC`) and ``gains`` None; the certificate's gains are the law at
        the rules, F_j X_j^-1.

    Returns
    -------
    Design
        The gains (None when not certified, or for a non-PDC law: ``law``), the certificate and the model.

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
    return _dispatch(synthesize, dict(locals()))
