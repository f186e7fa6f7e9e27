"""Certificates of the loop with a saturating actuator, u = sat(-K(h) x), re-checked in numpy.

Generalized sector condition (Gomes da Silva and Tarbouriech 2005; Tarbouriech,
Garcia, Gomes da Silva and Queinnec 2011, Lemma 1.6 and ch. 3). With
y = -K(h) x, K(h) = sum_j h_j K_j, the applied input is u = sat(y) = y - psi(y),
psi the dead zone. For an auxiliary gain G(h) = sum_j h_j G_j and any
x in S = {|((K(h) - G(h)) x)_l| <= u_max_l for every input l}::

    psi(y)^T T (psi(y) + G(h) x) <= 0         for every diagonal T > 0

(componentwise: if |y_l + (G x)_l| <= u_max_l then psi_l and psi_l + (G x)_l
do not have the same strict sign). Each |((K_j - G_j) x)_l| <= u_max_l on the
ellipsoid implies it for every convex combination. The closed loop is
x' = sum_i h_i [(A_i - B_i K(h)) x - B_i psi + E_i w], and with
V = x^T P x, |w_k| <= w_max_k and the S-procedure (multipliers beta_k >= 0,
sum_k beta_k <= alpha; Boyd et al. 1994, sec. 6.1.3), every (x, psi, w) with
x in S obeys V' + a V - sum_k beta_k w_k^2 / w_max_k^2 <= 0 when, for the
relaxation of sum_ij h_i h_j U_ij < 0 (:mod:`tsfuzzy.lmi.relaxations`)::

    U_ij = [[He(P (A_i - B_i K_j)) + a P,  -P B_i - G_j^T T,  P E_i          ],
            [*,                            -2 T,              0              ],
            [*,                            0,                 -diag(beta / w_max^2)]]

(add -2 psi^T T (psi + G x) >= 0 to V'). Synthesis, congruence by
diag(X, S, I) with X = P^-1, M_j = K_j X, Z_j = G_j X, S = T^-1::

    [[He(A_i X - B_i M_j) + a X,  -B_i S - Z_j^T,  E_i], [*, -2 S, 0], [*, 0, -diag(beta / w_max^2)]]

and E(P, c) = {x^T P x <= c} lies in S when, per gain j and input l,
[[X, (M_j - Z_j)_l^T], [*, u_max_l^2 / c]] >= 0 (analysis: M_j = K_j X with K_j
given, still linear). In the model's region: c X_kk <= b_k^2 per boxed state.

* No disturbance, a = 2 alpha: V' <= -2 alpha V on every E(P, c) inside S,
  so the region of attraction is E(P, c) with the largest such c. It is
  maximized by volume (log det X), along a direction d (min gamma with
  [[gamma, d^T], [d, X]] >= 0), or for a shape X0 (max beta, X >= beta X0).
  The linear region {|K_j x| <= u_max} may be a smaller ellipsoid: c_lin is
  reported too.
* Disturbance, a = alpha: V' <= -alpha (V - 1) on E(P, c) inside S, c >= 1,
  so E(P, 1) is invariant and attracts E(P, c); an output ends (and, from
  inside E(P, 1), stays) within sqrt(c_out X c_out^T), under |u| <= u_max as
  applied by the actuator.

Gain size (``gain_bound`` kappa): (X - X0)^2 >= 0 gives X^2 >= X0 X + X X0 - X0^2,
so [[kappa^2 (X0 X + X X0 - X0^2), M_j^T], [M_j, I]] >= 0 implies
M_j^T M_j <= kappa^2 X^2, i.e. ||K_j||_2 <= kappa (X0 from the previous solve:
a convex-concave iteration). ||K_j||_2 <= kappa is re-checked directly.

The problem is solved in scaled coordinates (a congruence); what is proved
is re-checked in the user's, in the analysis form from (A_i, B_i, K_j, G_j, T, P),
with :func:`~tsfuzzy.certificates.core.verify.check_negative` (every U condition,
P > 0, every region LMI at the reported level c, the output bound as
[[bound^2, c_out], [c_out^T, P]] >= 0, sum beta <= alpha, ||K_j||_2 <= kappa).
``verified`` is set only when all pass. The search (:mod:`.search`, LMIs in :mod:`.build`):
trial interior points fix a state scaling to the ellipsoid's extents; on a
grid of alpha the objective's optimum, then the most interior point with the
objective relaxed by delta (the optimum is on the boundary and is
approached by K_j, G_j -> infinity with K_j - G_j bounded, a relay); the
scaled gain variables are capped at GAIN_CAP times the plant's own gain
scale, which restricts the search, never what is proved.

API: ``tsfuzzy.certify(ts, gains, saturation=u_max, gain_bound=kappa, shape=...)``,
``tsfuzzy.synthesize(ts, saturation=u_max, gain_bound=kappa, shape=..., x0=...)``
route here (:func:`uses_this_path`). The certificate's ``saturation`` field
says the bound is a property of the saturated loop; ``input_bound`` stays the
promise of a linear gain. All relaxations of :mod:`tsfuzzy.lmi.relaxations`
apply (their slacks take the size of U_ij); polytopes get a common gain.

References
----------
T. Hu, Z. Lin, B. M. Chen, An analysis and design method for linear systems
subject to actuator saturation and disturbance, Automatica 38(2), 2002.
J. M. Gomes da Silva Jr., S. Tarbouriech, Antiwindup design with guaranteed
regions of stability: an LMI-based approach, IEEE TAC 50(1), 2005.
S. Tarbouriech, G. Garcia, J. M. Gomes da Silva Jr., I. Queinnec, Stability
and Stabilization of Linear Systems with Saturating Actuators, Springer 2011.
Y.-Y. Cao, Z. Lin, Robust stability analysis and fuzzy-scheduling control for
nonlinear systems subject to actuator saturation, IEEE TFS 11(1), 2003.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...._validation import check_finite_array, check_vector
from ....exceptions import ParameterError
from ....lmi.scaling import balance, limit_normalized
from ...core.arguments import check_arguments, check_model
from ...core.caveats import caveats
from ...core.certificate import Certificate
from ...core.common import Design, base_fields, check_gains, output_vector, setup_for
from ...core.evidence import saturated_evidence
from ...core.verify import definiteness_margin, rounding_error
from .lmis import (SaturatedSolution, _largest_level, _linear_level, check_gain_bound,
                   check_saturation, recheck_saturated)
from .search import solve_points

__all__ = ["saturated_certificate", "certify_saturated", "synthesize_saturated", "uses_this_path", "check_saturation",
           "check_gain_bound", "SaturatedSolution", "recheck_saturated",
           "output_bound_condition"]





def saturated_certificate(ts, gains=None, *, saturation=None, gain_bound=None, relaxation="wtg1996", degree=1,
                          decay_rate=None, output=None, shape=None, x0=None, alphas=None, solver="CLARABEL",
                          tolerance=1e-9, scale=True):
    """Certify given gains (``gains``) or synthesize them (``gains=None``) under |u| <= ``saturation``.

    Parameters
    ----------
    ts : TSModel
        With a disturbance (``ts.E``, ``ts.w_max``): the invariant ellipsoid
        and the final bound on ``output``; otherwise the region of attraction.
    gains : array_like or None
        (r, m, n) PDC or (m, n) common gains (u = sat(-K x)); None to synthesize.
    saturation : float or array_like or None
        u_max per input (the actuator clips at it); None: no saturation (the
        plain quadratic LMIs, e.g. with ``gain_bound`` alone).
    gain_bound : float, optional
        ||K_j||_2 <= kappa (synthesis requirement; analysis: checked).
    relaxation, degree, solver, tolerance, scale
        As :func:`tsfuzzy.certify`.
    decay_rate : float, optional
        Stability certificates: V' <= -2 alpha V on the region of attraction.
    output : str or array, optional
        Disturbance certificates: the output bounded (default the first state).
    shape : None, (n,) vector or (n, n) matrix
        How the region of attraction is maximized: volume (None), along a
        direction, or as beta X0 <= P^-1 for a shape X0.
    x0 : array_like, optional
        Disturbance certificates: the region of attraction must contain x0.
    alphas : array_like, optional
        The grid of the ellipsoid's rate alpha (default relative to the rules' time scale).

    Returns
    -------
    (Certificate, gains or None)
    """

    prob, grid, base, args, (name, cvec) = _saturated_problem(ts, gains, saturation=saturation, gain_bound=gain_bound,
                                                              relaxation=relaxation, degree=degree,
                                                              decay_rate=decay_rate, output=output, shape=shape,
                                                              x0=x0, alphas=alphas, solver=solver,
                                                              tolerance=tolerance, scale=scale)
    result = solve_points(prob, grid, args.tolerance, recheck_saturated, _largest_level)
    base["scaling"] = result["scaling"].to_dict()
    if result["solution"] is None:
        sol = result.get("last")
        return Certificate(verified=False, status=result["status"], reasons=(result["why"],),
                           solver_status=result["solver_status"], solver_group=result["group"],
                           solve_seconds=result["seconds"], margin=None,
                           verified_margin=result.get("worst"), P=None if sol is None else sol.P,
                           gains=None if sol is None else sol.K, decay_rate=None,
                           conditions=tuple(result.get("rows", ())), **base), None
    cert = _saturated_result(ts, prob, result, base, args.tolerance, name)
    return cert, (cert.gains if cert.verified else None)


def _saturated_problem(ts, gains, *, saturation, gain_bound, relaxation, degree, decay_rate, output, shape, x0,
                       alphas, solver, tolerance, scale):
    """Validate the arguments and assemble the problem dict, the rate grid and the certificate's fixed fields."""
    u_max = check_saturation(ts, saturation)
    kappa = check_gain_bound(gain_bound)
    args = check_arguments(ts, synthesis=gains is None, relaxation=relaxation, degree=degree,
                           decay_rate=None if ts.E is not None else decay_rate, tolerance=tolerance, solver=solver,
                           scale=scale, alphas=alphas if ts.E is not None else None)
    if ts.E is not None and decay_rate is not None:
        raise ParameterError(f"decay_rate={decay_rate!r} does not apply to an invariant-ellipsoid certificate "
                             "(the rate alpha is searched); leave it None")
    if args.decay_rate == "max":
        raise ParameterError("decay_rate='max' is not available with saturation or gain_bound: give a rate >= 0")
    if ts.E is None and alphas is not None:
        raise ParameterError("alphas applies to models with a disturbance only")
    K = None if gains is None else check_gains(ts, gains)
    setup = setup_for(ts, K, args.relaxation, args.degree)  # rule pairs, active rules, common gain: as certify
    n, m, r = ts.n_states, ts.n_inputs, ts.n_rules
    x0v = None if x0 is None else check_vector("x0", x0, n)
    if x0v is not None and ts.E is None:
        raise ParameterError("x0 applies to disturbance certificates here; for the region of attraction use shape")
    name, cvec = output_vector(ts, output) if ts.E is not None else (None, None)
    sc = balance(ts.As, ts.Bs, enabled=args.scale)
    if u_max is not None and args.scale:
        sc = limit_normalized(sc, ts.As, ts.Bs, u_max)
    rho_scale = float(max(np.abs(np.linalg.eigvals(A)).max() for A in ts.As)) + 1.0
    prob = dict(A=ts.As, B=ts.Bs, E=ts.E_rules, w_max=None if ts.E is None else np.asarray(ts.w_max, float).reshape(-1),
                r=r, n=n, m=m, pairs=setup.pairs, max_active=setup.max_active, degree=setup.degree,
                relaxation=setup.relaxation, common=setup.common_gain, K=K, u_max=u_max, kappa=kappa, box=_region_box(ts), shape=_shape_spec(ts, shape),
                x0=x0v, c=cvec, scaling=sc,
                a=(lambda al: al) if ts.E is not None else (lambda al: 2.0 * al), solver=args.solver)
    if ts.E is not None:
        grid = (np.asarray(args.alphas, float) if args.alphas is not None else rho_scale * np.geomspace(1e-3, 2.0, 12))
    else:
        grid = np.array([0.0 if args.decay_rate is None else float(args.decay_rate)])
    base = base_fields(ts, setup, args.solver, args.tolerance, tuple(dd.summary() for dd in ts.diagnose()),
                       family="saturated")
    base["scaling"] = sc.to_dict()
    return prob, grid, base, args, (name, cvec)


def _region_box(ts):
    """(state index, half-width) per boxed state: the ellipsoid must stay inside the model's region."""
    box = []
    for name, (lo, hi) in (ts.region or {}).items():
        if not lo < 0 < hi:
            raise ParameterError(f"the region's {name} in [{lo:g}, {hi:g}] does not contain the equilibrium 0")
        box.append((ts.state_names.index(name), float(min(-lo, hi))))
    return box


def _shape_spec(ts, shape):
    """None (maximize the volume), ("direction", d) or ("shape", X0)."""
    if shape is None:
        return None
    n = ts.n_states
    arr = check_finite_array("shape", shape)
    if arr.shape == (n,):
        norm = float(np.linalg.norm(arr))
        if not (norm > 0 and np.all(np.isfinite(arr / norm))):
            raise ParameterError(f"shape={shape!r} is the zero direction (or too small to normalize, norm "
                                 f"{norm:g}): give a nonzero direction ({n},) along which the region of "
                                 "attraction is stretched, e.g. a unit vector")
        spec = ("direction", arr)
    elif arr.shape == (n, n) and np.all(np.linalg.eigvalsh((arr + arr.T) / 2) > 0):
        spec = ("shape", (arr + arr.T) / 2)
    else:
        raise ParameterError(f"shape must be a direction ({n},) or a positive definite ({n}, {n}) matrix, "
                             f"got shape {arr.shape}")
    if ts.E is not None:
        raise ParameterError("shape applies to region-of-attraction certificates (no disturbance); "
                             "with a disturbance give x0 for the region of attraction")
    return spec


def output_bound_condition(P, cvec, bound: float, name: str, scaling_state) -> tuple:
    """(label, margin) of [[bound^2, c], [c^T, P]] >= 0 <=> c P^-1 c^T <= bound^2 (the certify and file re-check)."""
    Mb = np.block([[np.array([[bound**2]]), cvec[None, :]], [cvec[:, None], P]])
    return (f"output bound |{name}| <= {bound:.6g}",
            definiteness_margin(Mb, np.concatenate([[1.0 / bound], scaling_state]), rounding_error(Mb)))


def _output_bound_row(P, Pinv, cvec, name, scaling_state):
    """The output bound, 1e-6 above sqrt(c P^-1 c^T), proved by :func:`output_bound_condition`; (bound, row)."""
    bound = float(np.sqrt(cvec @ Pinv @ cvec) * (1 + 1e-6))
    return bound, output_bound_condition(P, cvec, bound, name, scaling_state)


def _saturation_report(P, K, u_max, sol, level, notes):
    c_lin = _linear_level(P, K, u_max)
    if c_lin < level:
        notes.append(f"the input saturates inside the certified region: the linear region is x^T P x <= "
                     f"{c_lin:.4g}, the region of attraction x^T P x <= {level:.4g}")
    return {"u_max": u_max.tolist(), "level": float(level), "linear_level": float(c_lin),
            "auxiliary_gains": sol.G.tolist(), "T": np.diag(sol.T).tolist(),
            "meaning": "a property of the saturated loop u = clip(-K x, -u_max, u_max) as applied by the "
                       "actuator (generalized sector condition), not a promise of the linear gain",
            "reference": "Gomes da Silva and Tarbouriech, IEEE TAC 50(1), 2005; Tarbouriech et al., "
                         "Springer 2011, ch. 3"}


def _saturated_result(ts, prob, result, base, tolerance, name) -> Certificate:
    """The certificate of a re-checked saturated point: region, output bound, saturation and gain reports."""
    sol, level, rows, worst = result["solution"], result["level"], list(result["rows"]), result["worst"]
    P, Kf = sol.P, sol.K
    Pinv = np.linalg.inv(P)
    notes = []
    roa = {"level": float(level), "extents": {s: float(np.sqrt(level * Pinv[k, k])) for k, s in enumerate(ts.state_names)}}
    bounds = None
    verified = True
    if ts.E is not None:
        bound, row = _output_bound_row(P, Pinv, prob["c"], name, result["scaling"].state)
        rows.append(row)
        worst = min(worst, row[1])
        if row[1] < tolerance:
            verified = False
            notes.append(f"the output bound {bound:.4g} failed its re-check (margin {row[1]:.3g})")
        bounds = {"alpha": sol.alpha, "outputs": {name: bound},
                  "extents": {s: float(np.sqrt(Pinv[k, k])) for k, s in enumerate(ts.state_names)}}
        notes.append("every trajectory from the region of attraction x^T P x <= c enters the ellipsoid "
                     "x^T P x <= 1 and stays there, for any disturbance within its bound; from inside it, "
                     "outputs stay within the bounds listed at all times")
    sat = None if prob["u_max"] is None else _saturation_report(P, Kf, prob["u_max"], sol, level, notes)
    gb = None
    kappa = prob["kappa"]
    if kappa is not None:
        achieved = float(max(np.linalg.norm(Kj, 2) for Kj in Kf))
        gb = {"requested": kappa, "achieved": achieved}
        rows.append(("||K_j||_2 <= gain_bound", (kappa - achieved) / kappa))
        if not achieved * (1 + 1e-10) <= kappa:
            verified = False
            notes.append(f"the gain bound is exceeded: ||K|| = {achieved:.4g} > {kappa:g}")
    x0v = prob["x0"]
    if x0v is not None and float(x0v @ P @ x0v) > level * (1 - 1e-9):
        verified = False
        notes.append(f"x0 is outside the region of attraction (x0^T P x0 = {float(x0v @ P @ x0v):.4g} > {level:.4g})")
    cert = Certificate(verified=verified, status="certified" if verified else "not certified", reasons=(),
                       solver_status=result["solver_status"], solver_group=result["group"],
                       solve_seconds=result["seconds"], margin=sol.t, verified_margin=worst, P=P, gains=Kf,
                       decay_rate=None if ts.E is not None else sol.alpha, region_of_attraction=roa, bounds=bounds,
                       conditions=tuple(rows), saturation=sat, gain_bound=gb,
                       evidence=saturated_evidence(ts, prob, sol), **base)
    return replace(cert, reasons=tuple(notes + caveats(ts, cert)))


def uses_this_path(ts, saturation=None, gain_bound=None, shape=None) -> bool:
    """Whether :func:`tsfuzzy.certify` / :func:`tsfuzzy.synthesize` must hand the problem to this module.

    With a saturation, a gain bound or a region-of-attraction shape; and for a model that is the plant only
    on a band its invariant ellipsoid must stay in (``friction_disturbance_model``
    with ``velocity_bound``), which only this module's LMIs enforce.
    """
    return saturation is not None or gain_bound is not None or shape is not None or (
        getattr(ts, "E", None) is not None and bool(getattr(ts, "region", None))
        and "velocity_bound" in getattr(ts, "info", {}))


def certify_saturated(ts, gains, relaxation="wtg1996", *, saturation=None, gain_bound=None, degree=1,
                      decay_rate=None, output=None, shape=None, x0=None, alphas=None, solver="CLARABEL",
                      tolerance=1e-9, scale=True) -> Certificate:
    """:func:`tsfuzzy.certify` with ``saturation=u_max`` (and/or ``gain_bound``): see :func:`saturated_certificate`."""
    cert, _ = saturated_certificate(check_model(ts), gains, saturation=saturation, gain_bound=gain_bound,
                                    relaxation=relaxation, degree=degree, decay_rate=decay_rate, output=output,
                                    shape=shape, x0=x0, alphas=alphas, solver=solver, tolerance=tolerance,
                                    scale=scale)
    return cert


def synthesize_saturated(ts, relaxation="wtg1996", *, saturation=None, gain_bound=None, degree=1, decay_rate=None,
                         output=None, shape=None, x0=None, alphas=None, solver="CLARABEL", tolerance=1e-9,
                         scale=True):
    """:func:`tsfuzzy.synthesize` with ``saturation=u_max`` (and/or ``gain_bound``); returns a ``Design``."""
    cert, K = saturated_certificate(check_model(ts), None, saturation=saturation, gain_bound=gain_bound,
                                    relaxation=relaxation, degree=degree, decay_rate=decay_rate, output=output,
                                    shape=shape, x0=x0, alphas=alphas, solver=solver, tolerance=tolerance,
                                    scale=scale)
    return Design(gains=K if cert.verified else None, certificate=cert, ts=ts)
