"""Polynomial fuzzy Lyapunov matrices with the rate term at its vertices (``lyapunov_degree=g``).

The PDC closed loop x' = G(h) x, G(h) = sum_ij h_i h_j (A_i - B_i K_j) (of
degree 1, A(h) - B(h) K, with one common gain), and the Lyapunov function

    V(x) = x^T P(h) x,   P(h) = sum_{|alpha| = g} h^alpha P_alpha,

a homogeneous matrix polynomial of degree g in the memberships (g = 1 is
P(h) = sum_k h_k P_k). Along a trajectory,

    V' = x^T (He(P(h) G(h)) + sum_k (dh_k/dt) dP/dh_k (h)) x.

The rate term is linear in hdot = dh/dt, which lies in the polytope
{|hdot_k| <= phi_k, sum_k hdot_k = 0} (the memberships sum to 1), so V' < 0
for every admissible hdot if and only if it is at the polytope's vertices v
(:func:`rate_vertices`; for two rules v = +-phi (1, -1)): no slack variable
bounds the term, unlike the conditions of Tanaka, Hori & Wang 2003. For each
vertex v the matrix

    L_v(h) = He(P(h) G(h)) + (sum_k h_k)^(q + 1) sum_k v_k dP/dh_k (h)

(q the degree of G; the factor = 1 on the simplex makes L_v homogeneous of
degree g + q) must be negative definite on the simplex, and P(h) positive
definite. Both are imposed by Pólya's test of degree d
(:mod:`tsfuzzy.lmi.simplex_polynomial`): every coefficient of
L_v(h) (sum_k h_k)^d is < 0, every coefficient of P(h) (sum_k h_k)^d, over
its multinomial weight, is > 0 (the latter are the matrices whose convex
hull holds P(h), used for the region). Monomials of rules that never fire
together are identically 0 and dropped, from P(h) too. The conditions are
linear in the P_alpha (the gains are given: analysis; the synthesis of PDC
gains with a polynomial P(h) is :mod:`.polynomial_synthesis`). Raising g or d
never loses a certificate. Tognetti, Oliveira & Peres 2011 take polynomial
P(h) with Pólya relaxations the same way; they bound the rate term as
Tanaka et al. do, where here it is checked at its vertices.

Every solved point is re-checked in numpy in the user's coordinates: the
Pólya coefficients rebuilt from (A_i, B_i, K_j, P_alpha, phi), each tested
for definiteness with the rounding bound of the magnitudes of its terms
(:func:`recheck_polynomial`); only that re-check decides. The rate bound
itself is the family's assumption on the certified level set, as for g = 1
(:mod:`.fuzzy_lyapunov`).

References
----------
K. Tanaka, T. Hori, H. O. Wang, IEEE Trans. Fuzzy Syst. 11(4), 2003.
E. S. Tognetti, R. C. L. F. Oliveira, P. L. D. Peres, "Selective H2 and
H-infinity stabilization of Takagi-Sugeno fuzzy systems", IEEE Trans.
Fuzzy Syst. 19(5), 890-900, 2011. A. Sala, C. Ariño, Fuzzy Sets and
Systems 158(24), 2007 (Pólya's theorem in fuzzy control).
"""

from __future__ import annotations

import itertools
import operator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...._validation import check_integer
from ....exceptions import ParameterError
from ....lmi import simplex_polynomial as sp
from ....lmi.simplex_polynomial import FuzzyMatrix
from ....lmi.direct import VarSpec, sym, transpose
from ...core.search import rule_scalings
from ...core.verify import check_negative, definiteness_margin, rounding_error
from .build import new_log, scaled_rules, take_point, why_not
from .lmis import rate_vertices
from .premise_rates import rate_points, rate_term

__all__ = ["PolynomialForm", "PolynomialSolution", "rate_vertices", "closed_loop", "conditions",
           "recheck_polynomial", "search_polynomial", "MAX_CONDITIONS", "REFERENCE"]

REFERENCE = ("V = x^T P(h) x with P(h) a homogeneous polynomial of degree g in the memberships, the rate term "
             "checked at the vertices of {|dh_k/dt| <= phi_k, sum_k dh_k/dt = 0}, Pólya's test of degree d: "
             "polynomial P(h) as in E. S. Tognetti, R. C. L. F. Oliveira, P. L. D. Peres, IEEE Trans. Fuzzy Syst. "
             "19(5), 2011; Pólya: A. Sala, C. Ariño, Fuzzy Sets Syst. 158(24), 2007")
#: the most coefficient LMIs one problem builds (vertices x coefficients); beyond it the call is refused
MAX_CONDITIONS = 6000
#: the largest entry of P~_alpha's hull in the scaled problem (the LMIs are homogeneous: a normalization)
HULL_MAX = 1.0


@dataclass(frozen=True)
class PolynomialForm:
    """The options of the conditions: ``degree`` g of P(h) (>= 1) and ``polya`` d (>= 0)."""

    degree: int
    polya: int

    def __post_init__(self):
        check_integer("lyapunov_degree", self.degree, minimum=1, maximum=30)
        check_integer("Pólya degree", self.polya, minimum=0, maximum=30)

    @property
    def label(self) -> str:
        return f"P(h) of degree {self.degree}, Pólya degree {self.polya}, rate term at its vertices"


@dataclass(frozen=True, eq=False)
class PolynomialSolution:
    """A solved point in user coordinates: P(h), the gains K_j, the rates phi and the margin t (and, from a
    synthesis, its Finsler multipliers M, N = mu M: :mod:`.polynomial_synthesis`)."""

    P: FuzzyMatrix
    K: np.ndarray
    phi: np.ndarray
    t: float | None
    form: PolynomialForm
    M: np.ndarray | None = None  # the Finsler multipliers of a synthesis (M = -Y^-T, N = mu M), else None
    N: np.ndarray | None = None
    mu: float | None = None


def closed_loop(A, B, K, magnitude: bool = False) -> tuple[dict, int]:
    """G(h) as a simplex polynomial, and its degree: A(h) - B(h) K for one gain, else sum_ij h_i h_j G_ij.

    ``magnitude``: the polynomial of |A_i| + |B_i| |K_j| (bounds of the terms, for the rounding bound).
    """
    sign = 1.0 if magnitude else -1.0

    def ab(M: Any) -> np.ndarray:
        M = np.asarray(M, dtype=float)
        return np.abs(M) if magnitude else M

    A, B, K = ab(A), ab(B), ab(K)
    if K.shape[0] == 1:
        return sp.linear([A[i] + sign * B[i] @ K[0] for i in range(A.shape[0])]), 1
    return sp.add(sp.times_simplex(sp.linear(list(A)), 1),
                  sp.scaled(sp.product(sp.linear(list(B)), sp.linear(list(K)), operator.matmul), sign)), 2


def polya_terms(P: dict, form: PolynomialForm, pairs, max_active: int) -> dict:
    """P(h) (sum_k h_k)^d without its vanishing monomials: the coefficients Pólya's test checks (for P(h)
    itself, over their multinomial weights, the matrices of its hull: :func:`tsfuzzy.lmi.simplex_polynomial.hull`)."""
    return sp.drop_vanishing(sp.times_simplex(P, form.polya), pairs, max_active)


def conditions(G: dict, q: int, P: dict, vertices, form: PolynomialForm, pairs, max_active: int, bits=None,
               magnitude: bool = False):
    """([(label, L)] that must be < 0, [(label, hull matrix)] that must be > 0).

    ``P`` maps exponents to the P_alpha (cvxpy variables, batched arrays or
    numpy); ``G`` is the closed loop of degree ``q`` (:func:`closed_loop`).
    Every coefficient of the module notes' L_v(h) (sum_k h_k)^d, for every
    vertex v, and every hull matrix of P(h) (sum_k h_k)^d; each coefficient
    divided by its multinomial weight |beta|! / beta! (a positive factor: the
    same condition, without the weights' growth with the degree).
    """
    r = len(next(iter(P)))
    PG = sp.product(P, G, operator.matmul)
    he = {a: X + transpose(X) for a, X in PG.items()}
    neg = []
    for v in np.asarray(vertices, dtype=float):
        rate = rate_term(P, v, form.degree + q, bits, magnitude)
        L = polya_terms(sp.add(he, rate), form, pairs, max_active)
        tag = "(" + ", ".join(f"{x:.4g}" for x in v) + ")"
        neg += [(f"V' at rate vertex {tag}, coefficient {a}", L[a] / sp.multinomial(a))
                for a in sorted(L, reverse=True)]
    Pd = polya_terms(P, form, pairs, max_active)
    pos = [(f"P(h) hull matrix {a}", Pd[a] / sp.multinomial(a)) for a in sorted(Pd, reverse=True)]
    return neg, pos


def exponents_of(r: int, form: PolynomialForm, pairs, max_active: int) -> list[tuple[int, ...]]:
    """The monomials of P(h): degree g, those that vanish on the memberships left out."""
    keep = sp.drop_vanishing({a: 0 for a in sp.monomials(r, form.degree)}, pairs, max_active)
    return sorted(keep, reverse=True)


def condition_count(r: int, form: PolynomialForm, q: int, nvert: int) -> int:
    """The number of coefficient LMIs of the conditions (every vertex's V' coefficients and the hull)."""
    return nvert * sp.term_count(form.degree + q + form.polya, r) + sp.term_count(form.degree + form.polya, r)


def check_size(prob: dict, form: PolynomialForm, nvert: int) -> None:
    """Refuse a problem of more than :data:`MAX_CONDITIONS` coefficient LMIs (ParameterError)."""
    q = 1 if prob["K"].shape[0] == 1 else 2
    count = condition_count(prob["r"], form, q, nvert)
    if count > MAX_CONDITIONS:
        raise ParameterError(
            f"lyapunov_degree={form.degree} with Pólya degree {form.polya} on {prob['r']} rules and {nvert} rate "
            f"vertices gives {count} coefficient LMIs; at most {MAX_CONDITIONS} are built: choose a smaller degree "
            "(or the default conditions, lyapunov_degree=None, whose rate term is one slack)")


def _solve(prob: dict, sc, vertices, form: PolynomialForm) -> tuple[dict | None, Any]:
    """max t: every L coefficient <= -t I, every hull matrix of P in [t I, I]; (P~_alpha or None, outcome)."""
    n = prob["n"]
    A, B, K = scaled_rules(prob, sc)
    G, q = closed_loop(A, B, K)
    exps = exponents_of(prob["r"], form, prob["pairs"], prob["max_active"])
    names = {a: "P" + "_".join(map(str, a)) for a in exps}
    I_n = np.eye(n)

    def lmis(P, t):
        neg, pos = conditions(G, q, P, vertices, form, prob["pairs"], prob["max_active"], prob.get("premise_bits"))
        return [-sym(M) - t * I_n for _, M in neg] + [sym(H) - t * I_n for _, H in pos] + \
            [HULL_MAX * I_n - sym(H) for _, H in pos]

    if prob["solver"] == "CLARABEL":
        from ....lmi.direct import solve_direct

        specs = [VarSpec(names[a], (n, n), True) for a in exps] + [VarSpec("t", ())]
        psd = lambda v: lmis({a: v[names[a]] for a in exps}, v["t"]) + [1.0 - v["t"]]  # noqa: E731
        values, outcome = solve_direct(specs, psd, lambda v: -v["t"].reshape(-1))
        if outcome.group not in ("solution", "inaccurate"):
            return None, outcome
        t_value = float(np.asarray(values["t"], dtype=float).reshape(-1)[0])
        return {a: np.asarray(values[names[a]], dtype=float) for a in exps} | {"t": t_value}, outcome
    import cvxpy as cp

    from ....lmi.solvers import solve

    Pv = {a: cp.Variable((n, n), symmetric=True, name=names[a]) for a in exps}
    t = cp.Variable(name="t")
    problem = cp.Problem(cp.Maximize(t), [M >> 0 for M in lmis(Pv, t)] + [t <= 1])
    outcome = solve(problem, prob["solver"])
    if outcome.group not in ("solution", "inaccurate") or t.value is None:
        return None, outcome
    return {a: np.asarray(Pv[a].value, dtype=float) for a in exps} | {"t": float(t.value)}, outcome


def solution_of(prob: dict, values: dict, sc, phi, form: PolynomialForm) -> PolynomialSolution:
    """The solved point mapped back to the user's coordinates (P_alpha = D^-1 P~_alpha D^-1)."""
    Di = 1.0 / sc.state
    P = {a: sym(np.asarray(X) * Di[:, None] * Di[None, :]) for a, X in values.items() if a != "t"}
    exps = sorted(P, reverse=True)
    fm = FuzzyMatrix(np.array([P[a] for a in exps]), np.array(exps, dtype=int),
                     sp.hull(polya_terms(P, form, prob["pairs"], prob["max_active"])))
    return PolynomialSolution(fm, np.asarray(prob["K"], dtype=float), np.asarray(phi, dtype=float),
                              values.get("t"), form)


def recheck_polynomial(prob: dict, sol: PolynomialSolution, tolerance: float, state_scale=None):
    """Every coefficient LMI rebuilt in numpy from (A_i, B_i, K_j, P_alpha, phi): (passed, worst, rows)."""
    form, fm = sol.form, sol.P
    P = {tuple(int(e) for e in a): X for a, X in zip(fm.exponents, fm.coefficients)}
    Pabs = {a: np.abs(X) for a, X in P.items()}
    bits = prob.get("premise_bits")
    vertices = rate_points(sol.phi, bits)
    G, q = closed_loop(prob["A"], prob["B"], sol.K)
    Gm, _ = closed_loop(prob["A"], prob["B"], sol.K, magnitude=True)
    neg, pos = conditions(G, q, P, vertices, form, prob["pairs"], prob["max_active"], bits)
    negm, posm = conditions(Gm, q, Pabs, np.abs(vertices), form, prob["pairs"], prob["max_active"], bits, True)
    n, r = prob["n"], prob["r"]
    size = n + len(P) * len(G) * sp.term_count(form.polya + q + 1, r)  # a bound on the terms of one coefficient
    d = np.ones(n) if state_scale is None else np.asarray(state_scale, dtype=float)
    ok, worst, rows = check_negative(neg, tolerance, congruence=d,
                                     errors=[rounding_error(M, size) for _, M in negm])
    extra = [(label, definiteness_margin(H, d, rounding_error(Hm, size)))
             for (label, H), (_, Hm) in zip(pos, posm)]
    worst = min([worst] + [m for _, m in extra])
    ok = bool(ok and all(m >= tolerance for _, m in extra) and np.all(sol.phi > 0))
    return ok, float(worst), extra + list(rows)


def search_polynomial(prob: dict, phi: np.ndarray, tolerance: float, form: PolynomialForm) -> dict:
    """The first re-checked point for the rates ``phi``, per scaling (given gains: analysis only)."""
    out = new_log()
    vertices = rate_points(phi, prob.get("premise_bits"))
    check_size(prob, form, len(vertices))
    for sc in rule_scalings(prob["A"], prob["B"], prob["K"], enabled=prob["scale"]):
        values, outcome = _solve(prob, sc, vertices, form)
        if take_point(out, outcome, None if values is None else values["t"],
                      lambda: solution_of(prob, values or {}, sc, phi, form),
                      lambda sol: recheck_polynomial(prob, sol, tolerance, sc.state), sc):
            return out
    out["why"] = why_not(out, tolerance, (
        f"the solver proved the polynomial fuzzy Lyapunov LMIs ({form.label}) infeasible (solver: "
        f"{out['solver_status']}) in every scaling: no V = x^T P(h) x of this degree satisfies them for these rate "
        "bounds (a larger lyapunov_degree or Pólya degree may)"), f"({form.label})")
    return out
