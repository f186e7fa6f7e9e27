"""Fuzzy (non-quadratic) Lyapunov certificates of the PDC loop, analysis and synthesis, re-checked in numpy.

The continuous-time TS model x' = sum_i h_i(x) (A_i x + B_i u) with the PDC
law u = -sum_j h_j K_j x is x' = G(h) x, G(h) = sum_ij h_i h_j G_ij,
G_ij = A_i - B_i K_j. The Lyapunov function is

    V(x) = x^T P(h) x,   P(h) = sum_k h_k(x) P_k,   P_k > 0,

whose derivative V' = x^T (P G + G^T P + sum_k h_k' P_k) x carries the
memberships' rates h_k' = dh_k/dt. Since sum_k h_k = 1, sum_k h_k' = 0, so
for any symmetric R, sum_k h_k' P_k = sum_k h_k' (P_k + R); when P_k + R >= 0
and |h_k'| <= phi_k this is <= sum_k phi_k (P_k + R) =: P_phi (Tanaka, Hori &
Wang 2003, with R of Mozelli et al. 2009). Finsler's lemma adds, for any
M, N (n x n), the zero term 2 (x^T M + x'^T N)(x' - G x); in xi = [x; x']::

    V' <= xi^T Q(h) xi,   Q(h) = [[P_phi - He(M G(h)),  P(h) + M - G(h)^T N^T],
                                  [*,                   N + N^T             ]]

(He(X) = X + X^T), and Q(h) = sum_k sum_i sum_j h_k h_i h_j Q_kij with
Q_kij the same block with P_k and G_ij. Q(h) < 0 gives V' < 0 for x != 0
(xi = [x; G x] != 0). Q(h) is a homogeneous cubic in h; the finite set used
here asks every coefficient to be negative definite: for every multiset
{a <= b <= c} of rules that can fire together, the sum of Q_kij over the
distinct orderings (k, i, j) of (a, b, c) is < 0 (the Polya condition of
degree 0 for the cubic, as in Sala & Arino 2007; since the monomials are >= 0
and sum to (sum_k h_k)^3 = 1, Q(h) < 0 follows). When Q_kij does not depend on
j (an autonomous or common-gain loop) it contains the double-sum conditions of
Tanaka et al. 2003 and Mozelli et al. 2009 (Q_kk < 0, Q_kl + Q_lk < 0). The
per-k form "for every k, Q_kii < 0 and Q_kij + Q_kji < 0" is NOT used: at
phi -> 0 it makes every P_k a common quadratic Lyapunov function, so it can
never certify what the quadratic certificate refuses (on the Tanaka-Hori-Wang
example it is infeasible for every phi). Plus P_k > 0 and P_k + R >= 0
(checked with a margin, P_k + R > 0). Analysis (K_j given) is linear in
(P_k, R, M, N).

Synthesis (common slack M = -W, N = -mu W, W = Y^-T; congruence by
diag(Y, Y); Pt_k = Y^T P_k Y, Rt = Y^T R Y, Z_j = K_j Y; Y square, not
symmetric; mu > 0 fixed, a line search over mu)::

    [[Pt_phi + He(A_i Y - B_i Z_j),  Pt_k - Y + mu (A_i Y - B_i Z_j)^T],
     [*,                             -mu (Y + Y^T)                      ]]

(the same cubic-coefficient conditions), K_j = Z_j Y^-1. (The
off-diagonal block is Pt_k - Y: Y^T M Y = -Y^T Y^-T Y = -Y.) Every LMI is
re-checked in numpy in the user's coordinates in the ANALYSIS form above,
from (A_i, B_i, K_j, P_k, R, M, N, phi), with
:func:`~tsfuzzy.certificates.core.verify.check_negative` and a bound of the
rounding made in forming it; ``verified`` comes only from that re-check.

The certificate is conditional and regional. |h_k'| <= phi_k is an
assumption on the closed loop, so it is only used on a bounded set: the
level set Omega_c = {x : V(x) <= c}. Since min_k x^T P_k x <= V(x), Omega_c
lies in the union of the ellipsoids {x^T P_k x <= c}; c is chosen so that
each of them lies in the model's region (``ts.region``, required), so that
V' < 0 holds on Omega_c wherever the rate bound holds, and Omega_c is then
invariant. The rates are bounded on a dense sample of Omega_c (jittered,
seeded rays from the origin to its boundary, the boundary refined by
bisection): h' = (dh/dx) x', x' the TS closed loop, the largest of a tiny
central difference and secants with a step of the sample spacing (which see
a jump or a steep band between sample points; see
:mod:`~tsfuzzy.certificates.families.fuzzy_lyapunov.region`). h(x) >= 0 and
sum_k h_k = 1 are checked at every sample point (ParameterError otherwise).
When the sampled max exceeds phi_k, c is shrunk (bisection) until it does
not. A sample is not a proof: the status says "conditionally certified",
and the certificate reports the sampled max and the number of points. The region of
attraction reported is the inner ellipsoid {x^T P_hi x <= c}, P_hi >= P_k
for every k (checked in numpy), inside Omega_c since V(x) <= x^T P_hi x.
With one rule, h' = 0 and the certificate is the quadratic one. The
memberships are assumed continuous and piecewise C1 (the scope says so); the
secants flag a jump they straddle, and a rule whose h varies on the sample
with every sampled rate exactly 0 (piecewise constant) is reported. A model
with a disturbance (``ts.E``) is refused: there is no disturbance form here.

References
----------
K. Tanaka, T. Hori, H. O. Wang, A multiple Lyapunov function approach to
stabilization of fuzzy control systems, IEEE Trans. Fuzzy Syst. 11(4),
582-589, 2003. L. A. Mozelli, R. M. Palhares, G. S. C. Avellar, A systematic
approach to improve multiple Lyapunov function stability and stabilization
conditions for fuzzy systems, Information Sciences 179, 2009, and
L. A. Mozelli, R. M. Palhares, F. O. Souza, E. M. A. M. Mendes, Reducing
conservativeness in recent stability conditions of TS fuzzy systems,
Automatica 45(6), 1580-1583, 2009 (the slack R and the Finsler multipliers).
A. Sala, C. Arino, Asymptotically necessary and sufficient conditions for
stability and performance in fuzzy control: applications of Polya's
theorem, Fuzzy Sets and Systems 158(24), 2007.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ....exceptions import ParameterError
from ...core.caveats import caveats
from ...core.certificate import CONDITIONAL, Certificate
from ...core.evidence import Evidence, names_and_units
from .build import max_rate, search
from .lmis import FuzzySolution, check_fuzzy_model, check_membership_rate, fuzzy_blocks, recheck_fuzzy
from .non_pdc import LAWS, NonPDCSolution, search_non_pdc
from .non_pdc import REFERENCE as NON_PDC_REFERENCE
from .polynomial import REFERENCE as POLYNOMIAL_REFERENCE
from .polynomial import PolynomialForm, PolynomialSolution, rate_vertices, search_polynomial
from .options import input_bound_of, law_degree, polynomial_form, rate_term_of
from .premise_rates import premise_rates

__all__ = ["FuzzySolution", "check_membership_rate", "check_fuzzy_model", "recheck_fuzzy", "fuzzy_blocks",
           "fuzzy_certificate", "certify_fuzzy", "synthesize_fuzzy", "REFERENCE", "KIND"]


REFERENCE = ("fuzzy Lyapunov function V = x^T (sum_k h_k P_k) x with |dh_k/dt| <= phi_k: K. Tanaka, T. Hori, "
             "H. O. Wang, IEEE Trans. Fuzzy Syst. 11(4), 2003; the rate term at the vertices of its polytope, or "
             "bounded with a slack R; Finsler multipliers M, N: L. A. Mozelli, "
             "R. M. Palhares et al., Automatica 45(6), 2009; the triple sum sum_kij h_k h_i h_j Q_kij < 0 by its "
             "coefficients (each multiset's sum over orderings < 0; Polya degree 0, Sala & Arino 2007)")
#: the name of the conditions in ``Certificate.relaxation`` (not one of the quadratic relaxations' registry)
RELAXATION = "fuzzy-triple-sum"
#: the same for the polynomial P(h) with the rate term at its vertices (``lyapunov_degree=g``)
POLYNOMIAL_RELAXATION = "fuzzy-polynomial"
#: and for the non-PDC law (``law="non-pdc"``)
NON_PDC_RELAXATION = "fuzzy-non-pdc"


KIND = "fuzzy-lyapunov"


def _problem(ts, K, setup, args) -> dict:
    return dict(A=np.asarray(ts.As, dtype=float), B=np.asarray(ts.Bs, dtype=float), K=K, n=ts.n_states,
                m=ts.n_inputs, r=ts.n_rules, common=setup.common_gain, pairs=tuple(setup.pairs),
                max_active=int(setup.max_active), solver=args.solver, scale=args.scale)


def _region_widths(ts) -> np.ndarray:
    """Per state, min(-lo, hi) of the model's region (1 for a state it does not bound)."""
    return np.array([min(-ts.region[s][0], ts.region[s][1]) if s in ts.region else 1.0 for s in ts.state_names])


def _fmt(v) -> str:
    return "[" + ", ".join(f"{float(x):.4g}" for x in np.ravel(v)) + "]"


def _not_certified(base: dict, res: dict, K, why: tuple, P=None, rows=()) -> Certificate:
    return Certificate(verified=False, status="not certified", reasons=why, solver_status=res["solver_status"],
                       solver_group=res["group"], solve_seconds=res["seconds"], margin=None,
                       verified_margin=res.get("worst"), P=P, gains=K, decay_rate=None, conditions=tuple(rows),
                       **base)


def _region_claims(ts, sol, per_premise: bool = False) -> dict:
    """The level c, the sampled rates on Omega_c, the inner ellipsoid P_hi, and, when the model records its
    memberships' structure, the rate bound proved (or refuted) on Omega_c (:mod:`.rate_proof`).

    With a structure, a coarse sample only guides the proof; when no level is proved, the full sample
    decides the (conditional) level, kept below every level where the proof found a point breaking the bound.
    """
    from .rate_proof import proved_level
    from .region import inner_matrix, lyapunov_value_at, rate_level, region_level

    c_region = min(region_level(ts, sol.P), getattr(sol, "level_cap", np.inf))  # an input bound holds on V <= 1
    P_hi, hi_margin = inner_matrix(sol.P)
    structured = getattr(ts, "premise_form", None) is not None
    law = getattr(sol, "law", sol.K)  # the non-PDC law, or the PDC gains
    of = ts.premise_form.weights if per_premise else None  # rates of the premise weights, or of the memberships

    def claims(lv: dict, **more) -> dict:
        return dict(lv, c_region=c_region, P_hi=P_hi, hi_margin=hi_margin, proof=None, attempts=[],
                    sampled_level=lv["level"], refuted=None, **more)

    lv = rate_level(ts, sol.P, law, sol.phi, c_region, coarse=structured, of=of)
    if not structured or not lv["ok"]:
        return claims(lv if not structured else rate_level(ts, sol.P, law, sol.phi, c_region, of=of))
    ratio = float(np.max(np.asarray(lv["max_rates"]) / sol.phi))
    proof, attempts = proved_level(ts, sol.P, law, sol.phi, lv["level"], ratio, per_premise)
    # each refuted point with V there: a level c >= V(point) holds it and cannot be certified, proved or not
    refuted = [(lyapunov_value_at(ts, sol.P, a.point), a) for a in attempts if a.status == "refuted"]
    cap = min((v for v, _ in refuted), default=np.inf)
    if proof is not None and proof.level < cap:
        return dict(claims(lv), proof=proof, attempts=attempts, level=proof.level)
    out = dict(claims(rate_level(ts, sol.P, law, sol.phi, c_region, of=of)), attempts=attempts)
    if refuted and out["ok"]:  # the sample missed what the proof found: no level rests on that sample
        out.update(refuted=min(refuted, key=lambda va: va[0]), ok=False)
    return out


def _proof_text(rg: dict) -> str:
    """What the rate proof showed, in a sentence (for the scope and the reasons)."""
    proof = rg["proof"]
    if proof is not None:
        return (f"|dh_k/dt| <= {_fmt(proof.bound)} on Omega_c, proved by interval arithmetic on {proof.boxes} "
                "boxes covering it (the memberships are products of affine weights of their scheduling variables, "
                "checked against them; gradients by interval forward differentiation)")
    tried = "; ".join(f"at c = {a.level:.4g}: {a.status} ({a.message})" for a in rg["attempts"])
    return f"the rate bound could not be proved ({tried})"


def _rate_failure(ts, sol, lv: dict) -> str:
    from .region import sample_warnings

    k, x = lv["worst_rule"], lv["worst_point"]
    point = ", ".join(f"{s} = {v:.4g}" for s, v in zip(ts.state_names, x))
    return (f"the LMIs hold for phi = {_fmt(sol.phi)}, but the rate assumption fails on every level set tried: "
            f"|dh_{k + 1}/dt| = {lv['worst_rate']:.4g} > phi_{k + 1} = {sol.phi[k]:.4g} at ({point}) on "
            f"Omega_c with c = {lv['level']:.3g} (tried down to {1e-12:g} times the region's level); "
            "a larger membership_rate, or slower memberships, is needed"
            + "".join("; " + w for w in sample_warnings(lv)))


def _vertex_text(sol, bits) -> str:
    """Where the rate term is checked, in words: the rule-rate polytope's vertices or the premise box's corners."""
    if bits is not None:
        return (f"the {2 ** np.asarray(bits).shape[1]} corners of the premise-rate box {{|dw_k/dt| <= phi_k}} "
                "(premise_rates.py)")
    return f"the {len(rate_vertices(sol.phi))} vertices of {{|dh_k/dt| <= phi_k, sum_k dh_k/dt = 0}}"


def _record(sol, bits=None) -> tuple[dict, str, str, str]:
    """The form's own fields of ``bounds["fuzzy_lyapunov"]``, the V written out, a note on the form, and the
    name of the matrices whose ellipsoids cover Omega_c."""
    if isinstance(sol, NonPDCSolution):
        return ({"law": "non-pdc", "X_k": sol.X.tolist(), "F_j": sol.F.tolist(), "X_hi": sol.P.X_hi.tolist(),
                 "polya_degree": sol.polya, "rate_term": "vertices"},
                "x^T (sum_k h_k(x) X_k)^-1 x",
                f"conditions: the non-PDC law u = -F(h) X(h)^-1 x with F(h) = sum_j h_j F_j, X(h) = sum_k h_k X_k "
                f"(Guerra & Vermeiren 2004; in continuous time Guerra, Bernal, Guelton & Labiod 2012): He(A(h) X(h) "
                f"- B(h) F(h)) - sum_k (dh_k/dt) X_k < 0 at {_vertex_text(sol, bits)}, Pólya degree {sol.polya}; "
                "the gains stored are the "
                "law's values at the rules, K_j = F_j X_j^-1 (between the rules the law is not their PDC "
                "interpolation: run Design.law, tsf.NonPDC)",
                "X_hi >= every X_k (numpy-checked), so Omega_c lies in x^T X_hi^-1 x <= c")
    if isinstance(sol, PolynomialSolution):
        fm = sol.P
        own = {"P_k": fm.coefficients.tolist(), "exponents": fm.exponents.tolist(), "hull": fm.hull.tolist(),
               "lyapunov_degree": sol.form.degree, "polya_degree": sol.form.polya, "rate_term": "vertices"}
        if sol.M is not None:
            own.update(M=np.asarray(sol.M).tolist(), N=np.asarray(sol.N).tolist(), mu=sol.mu)
        return (own,
                "x^T P(h(x)) x (P(h) = sum_alpha h^alpha P_alpha, degree "
                f"{sol.form.degree} in h)",
                f"conditions: {sol.form.label} ({_vertex_text(sol, bits)}; the rate term is linear in the rates, so "
                "its vertices are exact)"
                + ("" if sol.M is None else f"; synthesis: the dilated LMIs with Finsler multipliers M = -Y^-T, "
                   f"N = mu M, mu = {sol.mu:.3g} (line search), re-checked in the analysis form")
                + ("; Pólya degree 0: relaxation='polya' with degree=d (d = g is a good start) usually certifies "
                   "a larger phi" if sol.form.polya == 0 and sol.form.degree > 1 else ""),
                "P_k the hull matrices of P(h), so that P(h) lies in their convex hull")
    if sol.vertices is None:
        note = ("conditions: Tanaka, Hori & Wang 2003 with the slack R and Finsler multipliers M, N (Mozelli et "
                "al. 2009); the rate term bounded by sum_k phi_k (P_k + R)")
    else:
        note = (f"conditions: Tanaka, Hori & Wang 2003 with the Finsler multipliers M, N (Mozelli et al. 2009), the "
                f"rate term checked exactly at the {len(sol.vertices)} vertices of {{|dh_k/dt| <= phi_k, sum_k "
                "dh_k/dt = 0} (no slack: the term is linear in dh/dt)")
    if sol.mu is not None:
        note += f"; synthesis: M = -Y^-T, N = mu M with mu = {sol.mu:.3g} (line search)"
    return ({"P_k": sol.P.tolist(), "R": sol.R.tolist(), "M": np.asarray(sol.M).tolist(),
             "N": np.asarray(sol.N).tolist(), "mu": sol.mu,
             "rate_term": "slack" if sol.vertices is None else "vertices"},
            "x^T (sum_k h_k(x) P_k) x", note, "")


def _upper_label(sol) -> str:
    """The label of the check that P = P_hi lies above P(h) (the inner ellipsoid reported)."""
    return "[[P_hi, I], [I, X_k]] > 0" if isinstance(sol, NonPDCSolution) else "P_hi - P_k > 0"


def _evidence(ts, prob: dict) -> Evidence:
    """The rules and which fire together, for the re-check from the file (:mod:`.file_rows`)."""
    return Evidence(lmis="fuzzy-lyapunov", A=np.asarray(prob["A"], dtype=float), B=np.asarray(prob["B"], dtype=float),
                    E=None, w_max=None, pairs=tuple(tuple(int(i) for i in p) for p in prob["pairs"]),
                    max_active=int(prob["max_active"]), **names_and_units(ts))


def _certified(ts, base: dict, res: dict, sol, rg: dict, rate_max, prob: dict) -> Certificate:
    from .region import sample_warnings

    c, P_hi = rg["level"], rg["P_hi"]
    bits = prob.get("premise_bits")
    own, V, form_note, hull_note = _record(sol, bits)
    Pinv = np.linalg.inv(P_hi)
    roa = {"level": float(c), "extents": {s: float(np.sqrt(c * Pinv[k, k])) for k, s in enumerate(ts.state_names)}}
    rates = _fmt(rg["max_rates"])
    proved = rg["proof"] is not None
    if proved:
        assumption = (f"the rate bound |dh_k/dt| <= phi_k = {_fmt(sol.phi)} holds on Omega_c = {{x : {V} <= "
                      f"{c:.4g}}}: {_proof_text(rg)}; sampled max |dh_k/dt| = {rates} over {rg['points']} points "
                      f"of the level set c = {rg['sampled_level']:.4g} that guided the proof")
        head = (f"certified: |dh_k/dt| <= phi_k holds on Omega_c (proved, not sampled), so V(x) = {V} decreases "
                "along every trajectory of the TS closed loop")
    else:
        assumption = (f"assumes |dh_k/dt| <= phi_k = {_fmt(sol.phi)} on Omega_c = {{x : {V} <= "
                      f"{c:.4g}}} and memberships continuous and piecewise C1 there; sampled max |dh_k/dt| = {rates} "
                      f"over {rg['points']} points of Omega_c (on jittered rays from 0 and its boundary; the largest "
                      "of finite differences and secants of the sample spacing, times the TS closed loop): a sample, "
                      "not a proof")
        head = (f"conditionally certified: assuming |dh_k/dt| <= phi_k on Omega_c (sampled at {rg['points']} "
                f"points, not proved), V(x) = {V} decreases along every trajectory of the TS closed loop")
    notes = [f"{head} in Omega_c (c = {c:.4g}), and Omega_c lies in the model's region (each ellipsoid x^T P_k x "
             f"<= c does{'; ' + hull_note if hull_note else ''}); so every trajectory that starts in the ellipsoid "
             f"x^T P x <= {c:.4g} (P = P_hi >= every P_k, "
             "the region of attraction reported) stays in Omega_c and tends to 0",
             (f"this is a non-quadratic (fuzzy) Lyapunov certificate whose rate bound is proved ({assumption})"
              if proved else
              f"this is a non-quadratic (fuzzy) Lyapunov certificate: it holds under the assumption on the "
              f"membership rates, which tsfuzzy checked on a sample only ({assumption})"), form_note]
    if rg["attempts"] and not proved:
        notes.append(_proof_text(rg) + "; the certificate stays conditional")
    if c < rg["sampled_level"]:
        notes.append(f"the level was lowered from {rg['sampled_level']:.4g} (where the sampled rates keep within "
                     f"phi) to {c:.4g}, where the rate bound is "
                     + ("proved" if proved else "not refuted (at the larger level it was: the sample missed it)"))
    notes += sample_warnings(rg)
    if rg["shrunk"]:
        notes.append(f"the level was shrunk from {rg['c_region']:.4g} (the largest that fits the region) to "
                     f"{rg['sampled_level']:.4g}, where the sampled rates keep within phi (at the larger level |dh_"
                     f"{rg['first']['worst_rule'] + 1}/dt| reached {rg['first']['worst_rate']:.4g})")
    if rate_max is not None:
        notes.append(f'membership_rate="max": the largest uniform phi certified is {rate_max[0]:.4g}'
                     + (" (the top of the range searched, 1e4)" if rate_max[1] is None else
                        f" (phi = {rate_max[1]:.4g} did not certify; bisection on log phi to 1%)")
                     + "; feasibility is monotone in phi, so every smaller phi certifies these LMIs too")
    if ts.origin is not None and ts.origin.note:
        notes.append(ts.origin.note)
    if bits is not None:  # the bound is per premise weight (premise_rates.py), not per rule
        names = ", ".join(ts.premise_form.names)
        words = f"|dw_k/dt| <= phi_k for the weight of each premise ({names})"
        notes = [t.replace("|dh_k/dt| <= phi_k", words).replace("|dh_k/dt|", "|dw_k/dt|") for t in notes]
        assumption = assumption.replace("|dh_k/dt| <= phi_k", words).replace("|dh_k/dt|", "|dw_k/dt|")
        notes.append(f"the rate term sum_j (dh_j/dt) dP/dh_j = sum_k (dw_k/dt) sum_j s_jk (h_j + h_j^k) dP/dh_j is "
                     f"checked at the {2 ** bits.shape[1]} corners of the premise-rate box (premise_rates.py): a "
                     "bound per premise, tighter than the bounds per rule it implies")
    base = dict(base, scope=base["scope"] + "; " + assumption, scaling=res["found"]["scaling"].to_dict())
    fl = dict(own, membership_rate=sol.phi.tolist(), level=float(c), region_level=float(rg["c_region"]),
              sampled_max_rate=np.asarray(rg["max_rates"]).tolist(), sample_points=int(rg["points"]),
              phi_max=None if rate_max is None else rate_max[0],
              meaning=f"V = {V} decreases on {{V <= level}} " + (
                  "where |dh_k/dt| <= membership_rate_k holds (proved: rate_proof)" if proved else
                  "assuming |dh_k/dt| <= membership_rate_k there (sampled, not proved)")
              + "; {x^T P x <= level} is inside it",
              reference=base["relaxation_reference"])
    form = getattr(ts, "premise_form", None)
    if form is not None:  # the memberships' structure (formulas where they are written: tsfuzzy verify reads them)
        fl["premises"] = form.to_record()
    if bits is not None:
        fl["rate_of"] = "premises"
    if proved:
        fl["rate_proof"] = {"status": "proved", "bound": np.asarray(rg["proof"].bound).tolist(),
                            "boxes": int(rg["proof"].boxes), "method": "interval arithmetic and bisection over "
                            "boxes covering Omega_c (rate_proof.py)"}
    bound = None
    mu = getattr(sol, "input_bound", None)
    if mu is not None:  # every input |u_s| <= mu on Omega_c (c <= 1): the actuator never saturates there
        bound = {"requested": float(mu), "achieved": sol.input_reach(c)}
        notes.append(f"every input stays within |u| <= {mu:g} on Omega_c (the largest the law reaches there is "
                     f"{bound['achieved']:.4g}; [[mu^2, F_sj], [F_sj^T, X_j]] >= 0, numpy-checked, on V <= 1, "
                     f"and c = {c:.4g} <= 1): an actuator clipping at {mu:g} never clips in the certified set")
    cert = Certificate(verified=True, status="certified" if proved else CONDITIONAL, reasons=tuple(notes),
                       solver_status=res["solver_status"],
                       solver_group=res["group"], solve_seconds=res["seconds"], margin=sol.t,
                       verified_margin=res["found"]["worst"], P=P_hi, gains=sol.K, decay_rate=None,
                       region_of_attraction=roa, bounds={"fuzzy_lyapunov": fl}, evidence=_evidence(ts, prob),
                       input_bound=bound,
                       conditions=tuple(res["found"]["rows"]) + ((_upper_label(sol), rg["hi_margin"]),), **base)
    return replace(cert, reasons=cert.reasons + tuple(caveats(ts, cert)))


def fuzzy_certificate(ts, gains=None, *, membership_rate, solver: str = "CLARABEL", tolerance: float = 1e-9,
                      scale: bool = True, lyapunov_degree: int | None = None, relaxation: str = "wtg1996",
                      degree: int = 1, rate_term: str = "auto", law: str = "pdc", input_bound: float | None = None):
    """Certify given gains (``gains``) or synthesize them (``gains=None``): (Certificate, gains or the
    :class:`.non_pdc.NonPDCSolution` of a non-PDC law, or None)."""
    from ...core.arguments import check_arguments
    from ...core.common import base_fields, check_gains, necessary_conditions, refusal_certificate, setup_for

    synthesis = gains is None
    ts = check_fuzzy_model(ts)
    per_premise = isinstance(membership_rate, dict)
    phi, bits = premise_rates(ts, membership_rate) if per_premise else (check_membership_rate(ts, membership_rate),
                                                                         None)
    polya = law_degree(law, synthesis, lyapunov_degree, rate_term, relaxation, degree)
    mu = input_bound_of(input_bound, polya)
    form = None if polya is not None else polynomial_form(lyapunov_degree, relaxation, degree)
    if per_premise and form is None and polya is None:  # the published form's rate term is per rule
        if str(rate_term).lower() == "slack":
            raise ParameterError('rate_term="slack" bounds rates per rule; a bound per premise is checked at the '
                                 'corners of its box: leave rate_term at "auto"')
        form = PolynomialForm(1, 0)  # the same V = x^T (sum_k h_k P_k) x, in the polynomial conditions
    term = "vertices" if polya is not None else rate_term_of(ts, rate_term, phi, form)
    args = check_arguments(ts, synthesis=synthesis, solver=solver, tolerance=tolerance, scale=scale)
    K = None if synthesis else check_gains(ts, gains)
    setup = setup_for(ts, K, "wtg1996", 1)
    reasons, diagnosis = necessary_conditions(ts, K, synthesis)
    base = dict(base_fields(ts, setup, args.solver, args.tolerance, diagnosis, family="fuzzy-lyapunov"), kind=KIND,
                relaxation=(NON_PDC_RELAXATION if polya is not None else RELAXATION if form is None else
                            POLYNOMIAL_RELAXATION),
                relaxation_reference=(NON_PDC_REFERENCE if polya is not None else REFERENCE if form is None else
                                      POLYNOMIAL_REFERENCE),
                degree=polya if polya is not None else 1 if form is None else form.polya)
    if reasons:
        reasons = list(reasons) + ["this is necessary for the fuzzy Lyapunov conditions too: their coefficient "
                                   "Q_kkk < 0 makes rule k's own closed loop A_k - B_k K_k Hurwitz"]
        return refusal_certificate(base, reasons, K, "not run: a necessary condition fails"), None
    prob = dict(_problem(ts, K, setup, args), rate_term=term, region_widths=_region_widths(ts), premise_bits=bits)
    if polya is not None:
        def search_at(p, rates, tol):
            return search_non_pdc(p, rates, tol, polya, mu)
    elif form is None:
        search_at = search
    elif synthesis:
        from .polynomial_synthesis import search_polynomial_synthesis

        def search_at(p, rates, tol):
            return search_polynomial_synthesis(p, rates, tol, form)
    else:
        def search_at(p, rates, tol):
            return search_polynomial(p, rates, tol, form)
    rate_max = None
    if isinstance(phi, str):
        res = max_rate(prob, args.tolerance, search_at=search_at)
        rate_max = None if res["phi_max"] is None else (res["phi_max"], res["phi_fail"])
    else:
        res = search_at(prob, phi, args.tolerance)
    found = res["found"]
    if found is None:
        why = res["why"]
        if isinstance(phi, str):
            why = f'membership_rate="max": no phi in [1e-4, 1e4] certifies; at phi = {res["phi_fail"]:g}: {why}'
        last = res.get("last")
        P_last = None if last is None else (last.P.hull[0] if form is not None or polya is not None else last.P[0])
        return _not_certified(base, res, K, (why,), rows=res.get("rows", ()), P=P_last), None
    sol = found["solution"]
    rg = _region_claims(ts, sol, per_premise)
    if not rg["ok"] or not rg["hi_margin"] > 0:
        why = _rate_failure(ts, sol, rg) if not rg["ok"] else "the inner ellipsoid P_hi >= P_k failed its check"
        if rg["refuted"] is not None:
            v_point, a = rg["refuted"]
            point = ", ".join(f"{s} = {v:.4g}" for s, v in zip(ts.state_names, a.point))
            why = (f"the LMIs hold for phi = {_fmt(sol.phi)}, and the sampled rates stayed within it, but the rate "
                   f"bound is refuted: at ({point}), where V = {v_point:.4g} (inside Omega_c for every level c >= "
                   f"that), |dh_{a.rule + 1}/dt| = {a.rate:.4g} > phi_{a.rule + 1} = {sol.phi[a.rule]:.4g} (found by "
                   "the interval proof's bisection), and no smaller level was proved: the sample missed it, so no "
                   "certificate rests on the sample; a larger membership_rate, or smoother memberships, is needed")
        return _not_certified(base, dict(res, worst=found["worst"]), sol.K, (why,), rows=found["rows"],
                              P=rg["P_hi"]), None
    cert = _certified(ts, base, res, sol, rg, rate_max, prob)
    return cert, (sol if polya is not None else sol.K)


def certify_fuzzy(ts, gains, *, membership_rate, solver: str = "CLARABEL", tolerance: float = 1e-9,
                  scale: bool = True, lyapunov_degree: int | None = None, relaxation: str = "wtg1996",
                  degree: int = 1, rate_term: str = "auto", law: str = "pdc",
                  input_bound: float | None = None) -> Certificate:
    """A fuzzy Lyapunov certificate V = x^T (sum_k h_k P_k) x of the PDC loop with these gains.

    Parameters
    ----------
    ts : TSModel
        Continuous time, with memberships and a region (``ts.region``) that
        holds 0 strictly inside.
    gains : array_like
        (r, m, n) PDC gains or (m, n) one common gain (u = -K x).
    membership_rate : float, array_like, dict or "max"
        phi: |dh_k/dt| <= phi_k assumed on the certified level set; one
        number for every rule, one per rule, or "max" (the largest uniform
        phi that certifies, by bisection on log phi in [1e-4, 1e4]); or
        {premise: phi_k}, a bound on each premise weight's rate |dw_k/dt| of
        product memberships (:mod:`.premise_rates`; the polynomial conditions,
        degree 1 unless ``lyapunov_degree`` says otherwise).
    solver, tolerance, scale
        As :func:`tsfuzzy.certify`.
    lyapunov_degree : int, optional
        g >= 1: P(h) a homogeneous polynomial of degree g in the memberships,
        with the rate term checked at the vertices of its polytope
        (:mod:`.polynomial`). None (default): the published conditions of
        Tanaka, Hori & Wang with Mozelli et al.'s slack and multipliers.
    relaxation, degree
        With ``lyapunov_degree``: ``relaxation="polya"`` and ``degree=d``
        apply Pólya's test of degree d (default d = 0).
    rate_term : {"auto", "vertices", "slack"}
        How the published conditions take sum_k (dh_k/dt) P_k: at the
        vertices of its polytope (exact; never certifies less), or bounded by
        sum_k phi_k (P_k + R) with a slack R (fewer LMIs). "auto": the vertices
        up to :data:`.options.AUTO_VERTICES` of them (2 for two rules, 6 for three or
        four, 70 for eight), the slack beyond.
    law : {"pdc", "non-pdc"}
        "pdc" here (gains given are PDC gains); "non-pdc" for
        :func:`synthesize_fuzzy` only (:mod:`.non_pdc`).
    input_bound : float, optional
        mu: with ``law="non-pdc"`` (synthesis), every input |u_s| <= mu on the
        certified set, imposed by LMI (2) of :mod:`.non_pdc` (the level is
        then at most 1); refused otherwise.

    Returns
    -------
    Certificate
        ``kind="fuzzy-lyapunov"``; ``bounds["fuzzy_lyapunov"]`` holds P_k, R,
        M, N, phi, the level c and the sampled rates; ``P`` is P_hi and
        ``region_of_attraction`` the ellipsoid {x^T P_hi x <= c}.

    Notes
    -----
    The LMIs of the module notes; the rate bound is an assumption checked on
    a sample of Omega_c only (the scope says so). See
    :mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov`.

    References
    ----------
    Tanaka, Hori and Wang, IEEE TFS 11(4), 2003; Mozelli et al., Automatica 45(6), 2009.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> h = lambda x: np.stack([(1 + np.sin(x[..., 0])) / 2, (1 - np.sin(x[..., 0])) / 2], -1)
    >>> ts = tsf.TSModel.from_matrices([[[-5, -4], [-1, -2]], [[-2, -4], [20, -2]]], np.zeros((2, 1)),
    ...                                memberships=h, region={"x1": (-1, 1), "x2": (-1, 1)})
    >>> tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5).verified
    True
    """
    cert, _ = fuzzy_certificate(ts, gains, membership_rate=membership_rate, solver=solver, tolerance=tolerance,
                                scale=scale, lyapunov_degree=lyapunov_degree, relaxation=relaxation,
                                degree=degree, rate_term=rate_term, law=law,
                                input_bound=input_bound)
    return cert


def synthesize_fuzzy(ts, *, membership_rate, solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True,
                     lyapunov_degree: int | None = None, relaxation: str = "wtg1996", degree: int = 1,
                     rate_term: str = "auto", law: str = "pdc", input_bound: float | None = None):
    """PDC gains with a fuzzy Lyapunov certificate (variables Pt_k, Rt, Y, Z_j; K_j = Z_j Y^-1).

    Parameters are those of :func:`certify_fuzzy` (without ``gains``);
    ``membership_rate="max"`` bisects on phi with a synthesis at each step
    (about ten times the cost of one). The multiplier mu of N = mu M is
    searched on :data:`~tsfuzzy.certificates.families.fuzzy_lyapunov.build.MUS`.
    The gains are re-checked in the analysis form (module notes).

    Returns
    -------
    Design
        Gains None when not certified; with ``law="non-pdc"`` gains None and ``law`` the
        :class:`~tsfuzzy.NonPDC` controller (:mod:`.non_pdc`).
    """
    from ....controllers.non_pdc import NonPDC
    from ...core.common import Design

    cert, K = fuzzy_certificate(ts, None, membership_rate=membership_rate, solver=solver, tolerance=tolerance,
                                scale=scale, lyapunov_degree=lyapunov_degree, relaxation=relaxation,
                                degree=degree, rate_term=rate_term, law=law,
                                input_bound=input_bound)
    if isinstance(K, NonPDCSolution):
        return Design(gains=None, certificate=cert, ts=ts,
                      law=NonPDC(ts, K.F, K.X) if cert.verified else None)
    return Design(gains=K if cert.verified else None, certificate=cert, ts=ts)
