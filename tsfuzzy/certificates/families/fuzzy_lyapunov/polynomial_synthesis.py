"""PDC gains with a polynomial fuzzy Lyapunov matrix: the dilated (Finsler) LMIs with P(h) of degree g.

The analysis form (Finsler's lemma with multipliers M, N, as in
:mod:`.fuzzy_lyapunov`), for the PDC loop G(h) = sum_ij h_i h_j (A_i - B_i K_j),
P(h) = sum_{|alpha| = g} h^alpha P_alpha and each vertex v of the rate
polytope {|v_k| <= phi_k, sum_k v_k = 0}, S_v(h) = sum_k v_k dP/dh_k (h):

    Q_v(h) = [[S_v(h) - He(M G(h)),  P(h) + M - G(h)^T N^T],
              [*,                    N + N^T             ]]  < 0                       (1)

gives V' = x^T (He(P G) + S_v) x < 0 ([x; G x]^T Q_v [x; G x] is that form).
Each block is made homogeneous of degree D = max(g, 2) by powers of
sum_k h_k (= 1 on the simplex), and (1) is imposed by Pólya's test of degree
d: every coefficient of Q_v(h) (sum_k h_k)^d, over its multinomial weight,
negative definite (:mod:`tsfuzzy.lmi.simplex_polynomial`).

**Synthesis.** With M = -Y^-T, N = mu M (mu > 0 fixed, a line search) and
the congruence diag(Y, Y) (Y square, not symmetric), Pt(h) = Y^T P(h) Y and
Z_j = K_j Y, (1) becomes linear in (Pt_alpha, Y, Z_j):

    [[St_v(h) + He(GY(h)),  Pt(h) - Y + mu GY(h)^T],
     [*,                    -mu (Y + Y^T)          ]]  < 0,   GY(h) = sum_ij h_i h_j (A_i Y - B_i Z_j),   (2)

(St_v the rate term of Pt), coefficient by coefficient, with Pt(h) > 0 by
its hull matrices; K_j = Z_j Y^-1, P_alpha = Y^-T Pt_alpha Y^-1. g = 1 is
the synthesis of :mod:`.fuzzy_lyapunov` with the rate term at its vertices
(its coefficients taken at degree 2 instead of 3). Every synthesized point
is re-checked in numpy in the user's coordinates in the analysis form (1),
from (A_i, B_i, K_j, P_alpha, M, N, phi), with the rounding bound of the
magnitudes of each coefficient's terms (:func:`recheck_finsler`); only that
re-check decides.

References
----------
L. A. Mozelli, R. M. Palhares, G. S. C. Avellar, Information Sciences 179,
2009 (the dilated synthesis with N = mu M). E. S. Tognetti, R. C. L. F.
Oliveira, P. L. D. Peres, IEEE Trans. Fuzzy Syst. 19(5), 2011 (polynomial
P(h) with Pólya relaxations).
"""

from __future__ import annotations

import operator
from typing import Any

import numpy as np

from ....exceptions import ParameterError
from ....lmi import simplex_polynomial as sp
from ....lmi.simplex_polynomial import FuzzyMatrix
from ....lmi.direct import VarSpec, bmat_any, sym, transpose
from ....lmi.scaling import Scaling
from ...core.search import rule_scalings
from ...core.verify import check_negative, definiteness_margin, rounding_error
from .build import MUS, VAR_MAX, new_log, scaled_rules, take_point, why_not
from .premise_rates import rate_points, rate_term
from .polynomial import MAX_CONDITIONS, PolynomialForm, PolynomialSolution, exponents_of, polya_terms

__all__ = ["finsler_conditions", "recheck_finsler", "search_polynomial_synthesis", "synthesis_scalings"]


def _degree(form: PolynomialForm) -> int:
    return max(form.degree, 2)


def _pdc(A, B, K, mul=operator.matmul) -> dict:
    """sum_ij h_i h_j (A_i - B_i K_j) (or, ``K`` a list of expressions, A_i Y - B_i Z_j via ``mul``)."""
    r = len(A)
    out: dict = {}
    for i in range(r):
        for j in range(r):
            a = tuple(int(k == i) + int(k == j) for k in range(r))
            term = A[i] - mul(B[i], K[j if len(K) > 1 else 0])
            out[a] = term if a not in out else out[a] + term
    return out


def _constant(C, r: int, D: int) -> dict:
    """C (sum_k h_k)^D."""
    return sp.times_simplex({(0,) * r: C}, D)


def _blocks(rate: dict, b11: dict, b12: dict, b22: dict, form: PolynomialForm, pairs, max_active: int,
            label: str) -> list:
    """[(label, coefficient over its weight)] of the block polynomial [[rate + b11, b12], [b12^T, b22]] times
    (sum h)^d, the vanishing monomials dropped."""
    keys = set(rate) | set(b11) | set(b12) | set(b22)
    coeff = {}
    for a in keys:
        top = [m for m in (rate.get(a), b11.get(a)) if m is not None]
        t11 = top[0] if len(top) == 1 else top[0] + top[1]
        coeff[a] = (t11, b12[a], b22[a])
    out = []
    poly = {a: bmat_any([[t11, x12], [transpose(x12), x22]]) for a, (t11, x12, x22) in coeff.items()}
    poly = polya_terms(poly, form, pairs, max_active)
    for a in sorted(poly, reverse=True):
        out.append((f"{label}, coefficient {a}", poly[a] / sp.multinomial(a)))
    return out


def finsler_conditions(A, B, K, P: dict, M, N, vertices, form: PolynomialForm, pairs, max_active: int,
                       magnitude: bool = False, bits=None) -> tuple[list, list]:
    """The coefficients of (1) that must be < 0 (numpy), and P(h)'s hull matrices that must be > 0.

    ``magnitude``: the same sums with every term's magnitude (the rounding bound of the re-check).
    """
    r = len(A)
    D = _degree(form)

    def ab(X: Any) -> Any:
        return np.abs(X) if magnitude else X

    A_, B_, K_ = [ab(np.asarray(X, dtype=float)) for X in A], [ab(np.asarray(X, dtype=float)) for X in B], \
        [ab(np.asarray(X, dtype=float)) for X in K]
    G = _pdc(A_, [-b for b in B_], K_) if magnitude else _pdc(A_, B_, K_)  # |A_i| + |B_i| |K_j| for magnitudes
    P_ = {a: ab(X) for a, X in P.items()}
    M_, N_ = ab(np.asarray(M, dtype=float)), ab(np.asarray(N, dtype=float))
    G = sp.times_simplex(G, D - 2)
    MG = {a: M_ @ X for a, X in G.items()}
    b11 = {a: (X + X.T) if magnitude else -(X + X.T) for a, X in MG.items()}
    GN = {a: X.T @ N_.T for a, X in G.items()}
    Ph = sp.times_simplex(P_, D - form.degree)
    Mc = _constant(M_, r, D)
    b12 = sp.add(Ph, Mc, GN if magnitude else sp.scaled(GN, -1.0))
    b22 = _constant(N_ + N_.T, r, D)
    neg = []
    for v in np.asarray(vertices, dtype=float):
        rate = rate_term(P_, np.abs(v) if magnitude else v, D, bits, magnitude)
        tag = ", ".join(f"{x:.4g}" for x in v)
        neg += _blocks(rate, b11, b12, b22, form, pairs, max_active, f"Q at rate vertex ({tag})")
    Pd = polya_terms(P_, form, pairs, max_active)
    pos = [(f"P(h) hull matrix {a}", Pd[a] / sp.multinomial(a)) for a in sorted(Pd, reverse=True)]
    return neg, pos


def recheck_finsler(prob: dict, sol: PolynomialSolution, tolerance: float, state_scale=None):
    """Every coefficient of (1) rebuilt in numpy from the solution in user coordinates: (passed, worst, rows)."""
    fm, form = sol.P, sol.form
    P = {tuple(int(e) for e in a): X for a, X in zip(fm.exponents, fm.coefficients)}
    bits = prob.get("premise_bits")
    vertices = rate_points(sol.phi, bits)
    A, B, K = list(prob["A"]), list(prob["B"]), list(sol.K)
    neg, pos = finsler_conditions(A, B, K, P, sol.M, sol.N, vertices, form, prob["pairs"], prob["max_active"],
                                  bits=bits)
    negm, posm = finsler_conditions(A, B, K, P, sol.M, sol.N, vertices, form, prob["pairs"], prob["max_active"],
                                    magnitude=True, bits=bits)
    n, r = prob["n"], prob["r"]
    size = 2 * n + 4 * len(P) * (r * r + 2) * sp.term_count(form.polya + _degree(form), r)
    d = np.ones(n) if state_scale is None else np.asarray(state_scale, dtype=float)
    ok, worst, rows = check_negative(neg, tolerance, congruence=np.concatenate([d, d]),
                                     errors=[rounding_error(M, size) for _, M in negm])
    extra = [(label, definiteness_margin(H, d, rounding_error(Hm, size))) for (label, H), (_, Hm) in zip(pos, posm)]
    worst = min([worst] + [m for _, m in extra])
    ok = bool(ok and all(m >= tolerance for _, m in extra) and np.all(sol.phi > 0))
    return ok, float(worst), extra + list(rows)


def _synthesis_lmis(A, B, v: dict, exps, names, vertices, form: PolynomialForm, mu: float, pairs, max_active: int,
                    nz: int, n: int, bits=None):
    """The PSD blocks of (2) and the normalization, on the direct backend's batched values ``v``."""
    r = len(A)
    D = _degree(form)
    Y, t = v["Y"], v["t"]
    Z = [v[f"Z{j}"] for j in range(nz)]
    Pt = {a: v[names[a]] for a in exps}
    GY = sp.times_simplex(_pdc([Ai @ Y for Ai in A], B, Z, mul=lambda b, z: b @ z), D - 2)
    b11 = {a: X + transpose(X) for a, X in GY.items()}
    b12 = sp.add(sp.times_simplex(Pt, D - form.degree), _constant(-Y, r, D),
                 {a: mu * transpose(X) for a, X in GY.items()})
    b22 = _constant(-mu * (Y + transpose(Y)), r, D)
    I2, I_n = np.eye(2 * n), np.eye(n)
    out = []
    for vert in np.asarray(vertices, dtype=float):
        rate = rate_term(Pt, vert, D, bits)
        out += [-sym(M) - t * I2 for _, M in _blocks(rate, b11, b12, b22, form, pairs, max_active, "")]
    hull = polya_terms(Pt, form, pairs, max_active)
    for a, H in hull.items():
        out += [sym(H) / sp.multinomial(a) - t * I_n, I_n - sym(H) / sp.multinomial(a)]
    for X in [Y] + Z:
        out.append(bmat_any([[VAR_MAX * np.eye(X.shape[-2]), X], [transpose(X), VAR_MAX * np.eye(X.shape[-1])]]))
    out.append(1.0 - t)
    return out


def synthesis_scalings(prob: dict) -> list:
    """The region's half-widths as the state scaling first (the level set must fit the region, so a state in
    other units than the others would otherwise get almost no room), then :func:`.core.search.rule_scalings`."""
    out = []
    widths = prob.get("region_widths")
    if prob["scale"] and widths is not None:
        out.append(Scaling(np.asarray(widths, dtype=float), np.ones(prob["m"]), "region half-widths"))
    for sc in rule_scalings(prob["A"], prob["B"], None, enabled=prob["scale"]):
        if not any(sc.same_as(o) for o in out):
            out.append(sc)
    return out


def _check_size(prob: dict, form: PolynomialForm, nvert: int) -> None:
    count = nvert * sp.term_count(_degree(form) + form.polya, prob["r"]) + \
        sp.term_count(form.degree + form.polya, prob["r"])
    if count > MAX_CONDITIONS:
        raise ParameterError(
            f"lyapunov_degree={form.degree} with Pólya degree {form.polya} on {prob['r']} rules and {nvert} rate "
            f"vertices gives {count} coefficient LMIs; at most {MAX_CONDITIONS} are built: choose a smaller degree")


def _solution(prob: dict, values: dict, exps, names, sc, phi, form: PolynomialForm, mu: float, nz: int):
    """(2)'s point mapped to the analysis variables in the user's coordinates (LinAlgError: Y singular)."""
    d, s = sc.state, sc.input
    Di = 1.0 / d
    back = lambda S: np.asarray(S, dtype=float) * Di[:, None] * Di[None, :]  # noqa: E731
    Yi = np.linalg.inv(np.asarray(values["Y"], dtype=float))
    P = {a: sym(back(Yi.T @ np.asarray(values[names[a]], dtype=float) @ Yi)) for a in exps}
    Kt = np.array([np.asarray(values[f"Z{j}"], dtype=float) @ Yi for j in range(nz)])
    K = Kt * s[None, :, None] * Di[None, None, :]
    M = back(-Yi.T)
    hull = sp.hull(polya_terms(P, form, prob["pairs"], prob["max_active"]))
    fm = FuzzyMatrix(np.array([P[a] for a in exps]), np.array(exps, dtype=int), hull)
    t = float(np.asarray(values["t"], dtype=float).reshape(-1)[0])
    return PolynomialSolution(fm, K, np.asarray(phi, dtype=float), t, form, M=M, N=mu * M, mu=mu)


def search_polynomial_synthesis(prob: dict, phi: np.ndarray, tolerance: float, form: PolynomialForm) -> dict:
    """The first re-checked synthesis for the rates ``phi``: per scaling, per mu of :data:`.build.MUS`."""
    from ....lmi.direct import solve_direct

    out = new_log()
    if prob["solver"] != "CLARABEL":
        raise ParameterError(f"synthesis with lyapunov_degree is compiled for Clarabel only; got solver="
                             f"{prob['solver']!r}")
    vertices = rate_points(phi, prob.get("premise_bits"))
    _check_size(prob, form, len(vertices))
    n, m = prob["n"], prob["m"]
    nz = 1 if prob["common"] else prob["r"]
    exps = exponents_of(prob["r"], form, prob["pairs"], prob["max_active"])
    names = {a: "Pt" + "_".join(map(str, a)) for a in exps}
    specs = [VarSpec(names[a], (n, n), True) for a in exps] + [VarSpec("Y", (n, n))]
    specs += [VarSpec(f"Z{j}", (m, n)) for j in range(nz)] + [VarSpec("t", ())]
    for sc in synthesis_scalings(prob):
        A_s, B_s, _ = scaled_rules(dict(prob, K=None), sc)
        A, B = list(A_s), list(B_s)
        for mu in MUS:
            psd = lambda v: _synthesis_lmis(A, B, v, exps, names, vertices, form, mu, prob["pairs"],  # noqa: E731
                                            prob["max_active"], nz, n, prob.get("premise_bits"))
            values, outcome = solve_direct(specs, psd, lambda v: -v["t"].reshape(-1))
            ok = outcome.group in ("solution", "inaccurate")
            t = float(np.asarray(values["t"], dtype=float).reshape(-1)[0]) if ok else None
            if take_point(out, outcome, t, lambda: _solution(prob, values, exps, names, sc, phi, form, mu, nz),
                          lambda sol: recheck_finsler(prob, sol, tolerance, sc.state), sc):
                return out
    out["why"] = why_not(out, tolerance, (
        f"the solver proved the polynomial fuzzy Lyapunov synthesis LMIs ({form.label}) infeasible (solver: "
        f"{out['solver_status']}) in every scaling and for every multiplier mu tried"), f"({form.label})")
    return out
