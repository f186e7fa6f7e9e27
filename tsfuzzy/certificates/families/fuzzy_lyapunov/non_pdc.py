"""The non-PDC law u = -F(h) X(h)^-1 x with V = x^T X(h)^-1 x: convex synthesis, the rate term at its vertices.

With X(h) = sum_k h_k X_k > 0, F(h) = sum_j h_j F_j and z = X(h)^-1 x, the
closed loop x' = (A(h) - B(h) F(h) X(h)^-1) x gives, since
d/dt X^-1 = -X^-1 (sum_k hdot_k X_k) X^-1,

    V' = z^T (He(A(h) X(h) - B(h) F(h)) - sum_k hdot_k X_k) z.

The bracket is linear in the decision variables (X_k, F_j) (no line search,
no multiplier: the synthesis is an LMI problem) and in hdot, which lies in
the polytope {|hdot_k| <= phi_k, sum_k hdot_k = 0}: V' < 0 for every
admissible hdot iff, at each vertex v of the polytope (:func:`.lmis.rate_vertices`),

    Y_v(h) = He(A(h) X(h) - B(h) F(h)) - (sum_k h_k)^2 sum_k v_k X_k  < 0      (1)

on the simplex (the factor, = 1 there, makes Y_v homogeneous of degree 2).
(1) is imposed by Pólya's test of degree d: every coefficient of
Y_v(h) (sum_k h_k)^d, over its multinomial weight, negative definite
(:mod:`tsfuzzy.lmi.simplex_polynomial`; d = 0 is Y_ii < 0 and
Y_ij + Y_ji < 0), and X_k > 0. Monomials of rules that never fire together
are dropped. This is the continuous-time non-PDC design with the membership
rates bounded on a region (Guerra, Bernal, Guelton & Labiod 2012); the law
is the continuous-time counterpart of Guerra & Vermeiren 2004.

**Input bound** (``input_bound=mu``): on Omega_c with c <= 1, every input
|u_s| <= sqrt(c F_s(h) X(h)^-1 F_s(h)^T) <= mu (Cauchy-Schwarz in the X(h)
inner product) when

    [[mu^2, F_sj], [F_sj^T, X_j]] >= 0   for every input s and rule j,          (2)

linear in (F_j, X_j), and then for every h by the joint convexity of
F X^-1 F^T (Boyd & Vandenberghe 2004, sec. 3.1.7); the level is capped at 1,
so the actuator never saturates in the certified set (the input-constraint
LMI of Tanaka & Wang 2001, ch. 3, for this law).

The solve is in scaled coordinates x = D x~, u = S u~ (X~ = D^-1 X D^-1,
F~ = S^-1 F D^-1), the region's half-widths first. Every solved point is
re-checked in numpy in the user's coordinates: the coefficients of (1)
rebuilt from (A_i, B_i, F_j, X_k, phi), each tested for definiteness with
the rounding bound of the magnitudes of its terms (:func:`recheck_non_pdc`);
only that re-check decides. The region and the rate bound are those of the
family (:mod:`.fuzzy_lyapunov`), with Omega_c = {x^T X(h)^-1 x <= c} inside
{x^T X_hi^-1 x <= c} (X_hi >= every X_k) and holding {x^T X_lo^-1 x <= c}
(X_lo <= every X_k): :class:`InverseFuzzyMatrix`.

References
----------
T.-M. Guerra, L. Vermeiren, "LMI-based relaxed nonquadratic stabilization
conditions for nonlinear systems in the Takagi-Sugeno's form", Automatica
40(5), 823-829, 2004. T.-M. Guerra, M. Bernal, K. Guelton, S. Labiod,
"Non-quadratic local stabilization for continuous-time Takagi-Sugeno
models", Fuzzy Sets and Systems 201, 40-54, 2012.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass

import numpy as np

from ....exceptions import ParameterError
from ....lmi import simplex_polynomial as sp
from ....lmi.direct import VarSpec, bmat_any, sym, transpose
from ...core.verify import EPS, check_negative, definiteness_margin, rounding_error
from .build import VAR_MAX, new_log, scaled_rules, take_point, why_not
from .laws import NonPDCLaw
from .polynomial import MAX_CONDITIONS
from .premise_rates import rate_points, rate_term

__all__ = ["NonPDCSolution", "InverseFuzzyMatrix", "upper_margin", "input_blocks", "non_pdc_conditions", "recheck_non_pdc", "search_non_pdc",
           "REFERENCE", "LAWS"]

#: the laws a fuzzy Lyapunov synthesis designs
LAWS = ("pdc", "non-pdc")

REFERENCE = ("non-PDC law u = -F(h) X(h)^-1 x with V = x^T X(h)^-1 x, the rate term at the vertices of "
             "{|dh_k/dt| <= phi_k, sum_k dh_k/dt = 0}: T.-M. Guerra, M. Bernal, K. Guelton, S. Labiod, Fuzzy Sets "
             "and Systems 201, 2012 (continuous time; T.-M. Guerra, L. Vermeiren, Automatica 40(5), 2004, the law); "
             "Pólya's test on the double sum (A. Sala, C. Ariño, Fuzzy Sets and Systems 158(24), 2007)")


@dataclass(frozen=True, eq=False)
class InverseFuzzyMatrix:
    """P(h) = X(h)^-1, X(h) = sum_k h_k X_k, for the region functions (:mod:`.region`, :mod:`.rate_proof`).

    ``hull`` is the one matrix X_hi^-1 (deflated for the rounding of the inverse), which P(h) is above for
    every h (X(h) <= X_hi), so its ellipsoid {x^T X_hi^-1 x <= c} covers Omega_c = {x^T P(h) x <= c}.
    """

    X: np.ndarray
    X_hi: np.ndarray

    @property
    def hull(self) -> np.ndarray:
        n = self.X_hi.shape[0]
        inv = np.linalg.inv(self.X_hi)
        return (sym(inv) * (1 - 64 * n * float(np.linalg.cond(self.X_hi)) * EPS))[None]

    def reach(self) -> np.ndarray:
        """Per state, max_k (X_k)_ss: on Omega_c, |x_s| <= sqrt(c max_k (X_k)_ss), since by Cauchy-Schwarz
        |x_s| <= sqrt((X(h))_ss) sqrt(x^T X(h)^-1 x) at the x's own h (tighter than the cover X_hi)."""
        return np.max(np.diagonal(self.X, axis1=1, axis2=2), axis=0)

    def at(self, H: np.ndarray) -> np.ndarray:
        """X(h)^-1 (N, n, n) at the rows of H (N, r)."""
        return np.linalg.inv(np.einsum("Nk,kab->Nab", np.asarray(H, dtype=float), self.X))

    def inner(self) -> tuple[np.ndarray, float]:
        """P_hi >= X(h)^-1 for every h, and the margin that proves it (:func:`upper_margin`).

        P_hi = X_lo^-1 with X_lo = lambda S, S the mean of the X_k and lambda slightly below the smallest
        eigenvalue of S^-1/2 X_k S^-1/2 over k, so X_lo <= every X_k, X_lo <= X(h), X(h)^-1 <= P_hi.
        """
        S = self.X.mean(axis=0)
        w, V = np.linalg.eigh(S)
        T = V / np.sqrt(w)[None, :]
        lam = min(float(np.linalg.eigvalsh(T.T @ Xk @ T).min()) for Xk in self.X)
        P_hi = sym(np.linalg.inv((1 - 1e-6) * lam * S))
        return P_hi, upper_margin(P_hi, self.X)


def upper_margin(P_hi: np.ndarray, X: np.ndarray) -> float:
    """The smallest margin of [[P_hi, I], [I, X_k]] > 0 over k, which (Schur) is X_k > P_hi^-1, so that
    X(h) > P_hi^-1 and X(h)^-1 < P_hi for every h of the simplex (> 0 proves it; no inverse is formed)."""
    n = P_hi.shape[0]
    I_n = np.eye(n)
    return float(min(definiteness_margin(np.block([[P_hi, I_n], [I_n, Xk]]), None,
                                         rounding_error(np.block([[np.abs(P_hi), I_n], [I_n, np.abs(Xk)]])))
                     for Xk in X))


@dataclass(frozen=True, eq=False)
class NonPDCSolution:
    """A solved point in user coordinates: X_k (r, n, n), F_j (r or 1, m, n), the rates phi, the margin t, the
    Pólya degree, and the vertex gains K_j = F_j X_j^-1 (the law at h = e_j)."""

    X: np.ndarray
    F: np.ndarray
    phi: np.ndarray
    t: float | None
    polya: int
    X_hi: np.ndarray  # >= every X_k (checked in :func:`recheck_non_pdc`): its ellipsoid covers Omega_c
    input_bound: float | None = None  # mu of (2), imposed on {V <= 1}; None: no input bound

    @property
    def level_cap(self) -> float:
        """The largest level the input bound holds on (1), or inf without one."""
        return np.inf if self.input_bound is None else 1.0

    def input_reach(self, level: float) -> float:
        """max_s sqrt(level max_j F_sj X_j^-1 F_sj^T): the largest |u_s| the law reaches bound on {V <= level}."""
        return float(np.max(self.law.input_reach(level)))

    @property
    def P(self) -> InverseFuzzyMatrix:
        """P(h) = X(h)^-1 for the region functions."""
        return InverseFuzzyMatrix(self.X, self.X_hi)

    @property
    def law(self) -> NonPDCLaw:
        F = self.F if self.F.shape[0] == self.X.shape[0] else np.repeat(self.F, self.X.shape[0], axis=0)
        return NonPDCLaw(F, self.X)

    @property
    def K(self) -> np.ndarray:
        return self.law.vertex_gains()


def _linear(values) -> dict:
    """sum_k h_k V_k (one value per rule), or V (sum_k h_k) for a single value."""
    return sp.linear(list(values))


def non_pdc_conditions(A, B, X, F, vertices, polya: int, pairs, max_active: int, magnitude: bool = False,
                       bits=None):
    """([(label, Y)] that must be < 0: every Pólya coefficient of (1) at every vertex; [(label, X_k)] > 0).

    ``X`` one matrix per rule, ``F`` one per rule or one in all (cvxpy, the direct backend's batched values,
    or numpy); ``magnitude``: the same coefficients of the terms' magnitudes (for the rounding bound).
    """
    r = len(A)
    ab = (lambda M: np.abs(np.asarray(M, dtype=float))) if magnitude else (lambda M: M)
    A, B, X = [ab(a) for a in A], [ab(b) for b in B], [ab(x) for x in X]
    F = [ab(f) for f in F] * (r if len(F) == 1 else 1)
    AX = sp.product(_linear(A), _linear(X), operator.matmul)
    BF = sp.product(_linear(B), _linear(F), operator.matmul)
    core = sp.add(AX, BF if magnitude else sp.scaled(BF, -1.0))
    he = {a: M + transpose(M) for a, M in core.items()}
    Xp = _linear(X)
    neg = []
    for v in np.asarray(vertices, dtype=float):
        rate = rate_term(Xp, np.abs(v) if magnitude else -v, 2, bits, magnitude)
        L = sp.drop_vanishing(sp.times_simplex(sp.add(he, rate), polya), pairs, max_active)
        tag = "(" + ", ".join(f"{x:.4g}" for x in v) + ")"
        neg += [(f"non-PDC V' at rate vertex {tag}, coefficient {a}", L[a] / sp.multinomial(a))
                for a in sorted(L, reverse=True)]
    pos = [(f"X_{k + 1} > 0", X[k]) for k in range(r)]
    return neg, pos


def recheck_non_pdc(prob: dict, sol: NonPDCSolution, tolerance: float, state_scale=None):
    """Every LMI of (1) rebuilt in numpy from (A_i, B_i, F_j, X_k, phi): (passed, worst, rows)."""
    A, B, r, n = list(prob["A"]), list(prob["B"]), prob["r"], prob["n"]
    bits = prob.get("premise_bits")
    vertices = rate_points(sol.phi, bits)
    args = (vertices, sol.polya, prob["pairs"], prob["max_active"])
    neg, pos = non_pdc_conditions(A, B, list(sol.X), list(sol.F), *args, bits=bits)
    negm, posm = non_pdc_conditions(A, B, list(sol.X), list(sol.F), *args, magnitude=True, bits=bits)
    size = n + prob["m"] + 4 * r * r * sp.term_count(sol.polya + 2, r)  # a bound on the terms of one coefficient
    d = np.ones(n) if state_scale is None else np.asarray(state_scale, dtype=float)
    ok, worst, rows = check_negative(neg, tolerance, congruence=d, errors=[rounding_error(M, size) for _, M in negm])
    extra = [(label, definiteness_margin(Xk, d, rounding_error(Xm))) for (label, Xk), (_, Xm) in zip(pos, posm)]
    extra += [(f"X_hi - X_{k + 1} > 0", definiteness_margin(sol.X_hi - Xk, d, rounding_error(np.abs(sol.X_hi) +
                                                                                          np.abs(Xk))))
              for k, Xk in enumerate(sol.X)]
    if sol.input_bound is not None:
        extra += [(label, definiteness_margin(M, None, rounding_error(np.abs(M))))
                  for label, M in input_blocks(sol.law.F, sol.X, sol.input_bound)]
    worst = min([worst] + [m for _, m in extra])
    ok = bool(ok and all(m >= tolerance for _, m in extra) and np.all(sol.phi > 0))
    return ok, float(worst), extra + list(rows)


def input_blocks(F, X, bound) -> list:
    """[(label, [[mu_s^2, F_sj], [F_sj^T, X_j]])] of (2), every input s and rule j (``bound`` mu, or one mu_s
    per input in scaled coordinates; F one per rule or one in all)."""
    mus = np.broadcast_to(np.asarray(bound, dtype=float), (F[0].shape[-2],))
    out = []
    for j, Xj in enumerate(X):
        Fj = F[j if len(F) > 1 else 0]
        for s, mu in enumerate(mus):
            row = Fj[..., s:s + 1, :]
            out.append((f"|u_{s + 1}| <= mu on V <= 1 at rule {j + 1}: [[mu^2, F_sj], [F_sj^T, X_j]] > 0",
                        bmat_any([[mu ** 2 * np.eye(1), row], [transpose(row), Xj]])))
    return out


def _lmis(A, B, v: dict, r: int, nz: int, n: int, vertices, polya: int, pairs, max_active: int,
          bound=None, bits=None) -> list:
    """The PSD blocks on the direct backend's batched values: -(1) - t I, X_k in [t I, I], |F~_j| bounded, and
    (2) for the scaled bounds ``bound`` (one per input) when given."""
    t = v["t"]
    X = [v[f"X{k}"] for k in range(r)]
    F = [v[f"F{j}"] for j in range(nz)]
    neg, pos = non_pdc_conditions(A, B, X, F, vertices, polya, pairs, max_active, bits=bits)
    I_n = np.eye(n)
    out = [-sym(M) - t * I_n for _, M in neg]
    out += [sym(Xk) - t * I_n for _, Xk in pos] + [I_n - sym(Xk) for _, Xk in pos]
    for Fj in F:
        out.append(bmat_any([[VAR_MAX * np.eye(Fj.shape[-2]), Fj], [transpose(Fj), VAR_MAX * np.eye(Fj.shape[-1])]]))
    if bound is not None:
        out += [sym(M) for _, M in input_blocks(F, X, bound)]
    out.append(1.0 - t)
    return out


def _solution(values: dict, sc, r: int, nz: int, phi, polya: int, bound=None) -> NonPDCSolution:
    """The solved point in the user's coordinates: X = D X~ D, F = S F~ D."""
    d, s = sc.state, sc.input
    X = np.array([sym(np.asarray(values[f"X{k}"], dtype=float)) * d[:, None] * d[None, :] for k in range(r)])
    F = np.array([np.asarray(values[f"F{j}"], dtype=float) * s[:, None] * d[None, :] for j in range(nz)])
    t = float(np.asarray(values["t"], dtype=float).reshape(-1)[0])
    return NonPDCSolution(X, F, np.asarray(phi, dtype=float), t, polya, upper_matrix(X), bound)


def upper_matrix(X: np.ndarray) -> np.ndarray:
    """X_hi = lambda S >= every X_k (S their mean, lambda slightly above the largest eigenvalue of
    S^-1/2 X_k S^-1/2): :func:`.region.inner_matrix` of the stack."""
    from .region import inner_matrix

    return inner_matrix(np.asarray(X, dtype=float))[0]


def search_non_pdc(prob: dict, phi: np.ndarray, tolerance: float, polya: int, input_bound: float | None = None) -> dict:
    """The first re-checked non-PDC synthesis for the rates ``phi``, per scaling (:func:`.polynomial_synthesis`'s);
    ``input_bound`` mu imposes (2)."""
    from ....lmi.direct import solve_direct
    from .polynomial_synthesis import synthesis_scalings

    out = new_log()
    if prob["solver"] != "CLARABEL":
        raise ParameterError(f"law='non-pdc' is compiled for Clarabel only; got solver={prob['solver']!r}")
    vertices = rate_points(phi, prob.get("premise_bits"))
    r, n, m = prob["r"], prob["n"], prob["m"]
    count = len(vertices) * sp.term_count(2 + polya, r)
    if count > MAX_CONDITIONS:
        raise ParameterError(f"law='non-pdc' with Pólya degree {polya} on {r} rules and {len(vertices)} rate "
                             f"vertices gives {count} coefficient LMIs; at most {MAX_CONDITIONS} are built")
    nz = 1 if prob["common"] else r
    specs = [VarSpec(f"X{k}", (n, n), True) for k in range(r)] + [VarSpec(f"F{j}", (m, n)) for j in range(nz)]
    specs.append(VarSpec("t", ()))
    for sc in synthesis_scalings(prob):
        A_s, B_s, _ = scaled_rules(dict(prob, K=None), sc)
        A, B = list(A_s), list(B_s)

        scaled = None if input_bound is None else input_bound / sc.input  # |u~_s| <= mu / s_s

        def psd(v):
            return _lmis(A, B, v, r, nz, n, vertices, polya, prob["pairs"], prob["max_active"], scaled,
                         prob.get("premise_bits"))

        values, outcome = solve_direct(specs, psd, lambda v: -v["t"].reshape(-1))
        ok = outcome.group in ("solution", "inaccurate")
        t = float(np.asarray(values["t"], dtype=float).reshape(-1)[0]) if ok else None
        if take_point(out, outcome, t, lambda: _solution(values, sc, r, nz, phi, polya, input_bound),
                      lambda sol: recheck_non_pdc(prob, sol, tolerance, sc.state), sc):
            return out
    out["why"] = why_not(out, tolerance, (
        f"the solver proved the non-PDC LMIs (Pólya degree {polya}) infeasible (solver: {out['solver_status']}) in "
        "every scaling: no X(h), F(h) of these conditions exist for these rate bounds (a larger Pólya degree may "
        "certify more)"), f"(non-PDC, Pólya degree {polya})")
    return out
