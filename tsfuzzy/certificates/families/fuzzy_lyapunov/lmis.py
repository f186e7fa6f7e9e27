"""The fuzzy-Lyapunov conditions (the triple sum over rules) and their numpy re-check.

See :mod:`.fuzzy_lyapunov` for the mathematics and references; this module
holds the solution record, the checks of the model and the membership rate,
the blocks Q_kij of each condition and :func:`recheck_fuzzy`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...._validation import check_finite_array
from ....exceptions import ParameterError, ShapeError
from ...core.verify import check_negative, definiteness_margin, rounding_error

__all__ = ["FuzzySolution", "check_membership_rate", "check_fuzzy_model", "recheck_fuzzy", "fuzzy_blocks",
           "rate_terms", "rate_vertices", "triples", "RATE_TERMS"]


@dataclass(frozen=True, eq=False)
class FuzzySolution:
    """A solved point in user coordinates: P_k (r, n, n), R, M, N, the gains K_j, the rates phi, mu, t (and the
    rate vertices of the vertex form, whose R is 0)."""

    P: np.ndarray
    R: np.ndarray
    M: np.ndarray
    N: np.ndarray
    K: np.ndarray
    phi: np.ndarray
    mu: float | None
    t: float | None
    vertices: np.ndarray | None = None  # the rate polytope's vertices (the vertex form), None: the slack form R


def check_membership_rate(ts, membership_rate):
    """``membership_rate`` as an (r,) array of positive bounds phi_k, or the string "max".

    Raises
    ------
    ParameterError
        None, a boolean, a string other than "max", a number <= 0, NaN or
        inf, or an array whose length is not the number of rules.
    """
    r = ts.n_rules
    if isinstance(membership_rate, str):
        if membership_rate.lower() == "max":
            return "max"
        raise ParameterError(f"membership_rate must be a positive number, one per rule ({r}), or \"max\"; "
                             f"got {membership_rate!r}")
    if membership_rate is None:
        raise ParameterError('lyapunov="fuzzy" needs membership_rate: phi with |dh_k/dt| <= phi_k (a positive '
                             f'number, one per rule ({r}), or "max" for the largest uniform phi that certifies)')
    if isinstance(membership_rate, (bool, np.bool_)):
        raise ParameterError(f"membership_rate must be a positive number, not a boolean: got {membership_rate!r}")
    try:  # the one array check: numbers only (no booleans, in lists too), every entry finite
        phi = check_finite_array("membership_rate", membership_rate)
    except ShapeError as exc:
        raise ParameterError(f"membership_rate must be finite and > 0, one number or one per rule ({r}): "
                             f"{exc}") from None
    if phi.ndim == 0:
        phi = np.full(r, float(phi))
    if phi.ndim != 1 or phi.shape[0] != r:
        raise ParameterError(f"membership_rate must be one number or one per rule: this model has {r} rules, "
                             f"got shape {np.shape(membership_rate)} ({membership_rate!r})")
    if np.any(phi <= 0):
        raise ParameterError(f"membership_rate must be finite and > 0 (a bound |dh_k/dt| <= phi_k), "
                             f"got {membership_rate!r}")
    return phi


def check_fuzzy_model(ts):
    """A continuous-time TS model with memberships, a region and no disturbance, whose memberships pass their check.

    Raises
    ------
    ParameterError
        A discrete-time model, a polytope (no memberships), a model over a
        parameter box, a model with a disturbance input (``ts.E``), no
        region, or a region without 0 inside.
    """
    from ...core.arguments import check_model

    if getattr(ts, "is_discrete", False):  # a TSModel with dt set (a control.StateSpace has a dt of its own)
        raise ParameterError(
            f'lyapunov="fuzzy" is for continuous-time TS models; this one is discrete-time (dt='
            f"{ts.dt:g} s): its conditions (with dh/dt) do not apply to x(k+1) = ... ; use the "
            "quadratic discrete-time certificate (the default lyapunov)")
    if not ts.has_memberships:
        raise ParameterError(
            'lyapunov="fuzzy" needs the memberships h(x): this model is a polytope with unknown weights, so '
            "there is no h(x) to differentiate and no bound on dh/dt; use the quadratic certificate (the default)")
    ts = check_model(ts)
    if getattr(ts, "uncertainty", None) is not None or getattr(ts, "premise_of", None) is not None:
        raise ParameterError(
            'lyapunov="fuzzy" has no form for a parameter box: the rules of this model are vertices mixed by '
            "unknown parameter weights, whose rates no membership_rate bounds (a parameter varying in time has "
            "any rate, and the memberships the model evaluates stand in for unknown weights); use "
            'lyapunov="parameter-dependent" (constant parameters) or the quadratic certificate')
    if ts.E is not None:
        raise ParameterError(
            'lyapunov="fuzzy" has no disturbance form: this model has a disturbance input E w (|w| <= w_max), '
            "and V' < 0 with w = 0 says nothing about x tending to 0 when w != 0; use the quadratic invariant "
            "ellipsoid (the default lyapunov), or build the model without E")
    if not ts.region:
        raise ParameterError(
            'lyapunov="fuzzy" needs the model\'s region (ts.region): the bound |dh_k/dt| <= phi_k is an '
            "assumption that the certificate checks on a bounded level set inside that region; build the model "
            "with region={state: (lo, hi)} (TSModel.from_matrices(..., region=...))")
    for name, (lo, hi) in ts.region.items():
        if not lo < 0 < hi:
            raise ParameterError(f"the region's {name} in [{lo:g}, {hi:g}] does not contain the equilibrium 0 "
                                 "strictly inside: no level set around 0 fits in it")
    return ts


#: how the conditions take the rate term (``rate_term``; :func:`rate_terms`): "auto" chooses
RATE_TERMS = ("auto", "vertices", "slack")


# --- the numpy re-check, user coordinates, analysis form ------------------------------------------------
def rate_vertices(phi) -> np.ndarray:
    """(V, r) the vertices of {v : |v_k| <= phi_k, sum_k v_k = 0}.

    A vertex has r - 1 of its entries at +-phi_k; the remaining one, -(their
    sum), must lie in [-phi_f, phi_f]. Every such point is listed once.
    """
    phi = np.asarray(phi, dtype=float)
    r = phi.shape[0]
    out: list[np.ndarray] = []
    for f in range(r):
        others = [k for k in range(r) if k != f]
        for signs in itertools.product((1.0, -1.0), repeat=r - 1):
            v = np.zeros(r)
            v[others] = np.asarray(signs) * phi[others]
            v[f] = -v[others].sum()
            if abs(v[f]) <= phi[f] * (1 + 1e-12) and not any(np.allclose(v, w, rtol=0, atol=1e-12 * phi.max())
                                                              for w in out):
                out.append(v)
    return np.array(out)


def rate_terms(P, R, phi, vertices) -> list:
    """[(label suffix, S)]: what stands for sum_k (dh_k/dt) P_k in the conditions.

    The slack form (``vertices`` None): one S = sum_k phi_k (P_k + R), which
    bounds the term when P_k + R >= 0 (Tanaka, Hori & Wang 2003; Mozelli et
    al. 2009). The vertex form: S_v = sum_k v_k P_k at every vertex v of
    {|v_k| <= phi_k, sum_k v_k = 0}; the term is linear in dh/dt, so this is
    exact, and it is implied by the slack form (S_v <= S), so it never
    certifies less. ``P`` a sequence of matrices or expressions (any backend).
    """
    if vertices is None:
        return [("", sum(float(phi[k]) * (P[k] + R) for k in range(len(P))))]
    out = []
    for v in np.asarray(vertices, dtype=float):
        terms = [float(v[k]) * P[k] for k in range(len(P)) if v[k] != 0] or [0.0 * P[0]]  # one rule: v = 0
        tag = ", ".join(f"{x:.4g}" for x in v)
        out.append((f" at rate vertex ({tag})", sum(terms[1:], terms[0])))
    return out


def fuzzy_blocks(A, B, sol: FuzzySolution, S, mag: bool = False):
    """Q(k, i, j) of the module notes in numpy with the rate term ``S`` (``mag``: magnitudes of its terms)."""
    K = sol.K
    def ab(v: Any) -> Any:
        return np.abs(v) if mag else v

    P, M, N = ab(sol.P), ab(sol.M), ab(sol.N)

    def Q(k, i, j):
        Kj = K[0 if K.shape[0] == 1 else j]
        G = np.abs(A[i]) + np.abs(B[i]) @ np.abs(Kj) if mag else A[i] - B[i] @ Kj
        MG = M @ G
        if mag:
            top = np.block([[S + MG + MG.T, P[k] + M + G.T @ N.T], [(P[k] + M + G.T @ N.T).T, N + N.T]])
        else:
            off = P[k] + M - G.T @ N.T
            top = np.block([[S - MG - MG.T, off], [off.T, N + N.T]])
        return (top + top.T) / 2

    return Q


def triples(r: int, pairs, max_active: int) -> list:
    """[(label, ordered triples (k, i, j))]: one group per multiset {a <= b <= c} that can fire together.

    The coefficient of h_a h_b h_c in sum_kij h_k h_i h_j Q_kij is the sum of
    Q over the distinct orderings of (a, b, c); a multiset holding a pair of
    rules that never fire together (or more distinct rules than fire at
    once) multiplies a membership product that is identically 0 and is dropped.
    """
    from itertools import combinations_with_replacement, permutations

    fire = {tuple(sorted(p)) for p in pairs}
    out = []
    for a, b, c in combinations_with_replacement(range(r), 3):
        distinct = sorted({a, b, c})
        if len(distinct) > max(max_active, 1) or any((x, y) not in fire for x, y in zip(distinct, distinct[1:])) \
                or (len(distinct) == 3 and (distinct[0], distinct[2]) not in fire):
            continue
        orders = sorted(set(permutations((a, b, c))))
        label = " + ".join(f"Q_{k + 1}{i + 1}{j + 1}" for k, i, j in orders)
        out.append((label, orders))
    return out


def _conditions(Q, r: int, pairs, max_active: int, suffix: str = "") -> list:
    out = []
    for label, orders in triples(r, pairs, max_active):
        terms = [Q(k, i, j) for k, i, j in orders]
        total = terms[0]
        for T in terms[1:]:
            total = total + T
        out.append((label + suffix, total))
    return out


def recheck_fuzzy(prob: dict, sol: FuzzySolution, tolerance: float, state_scale=None):
    """Every LMI rebuilt from (A_i, B_i, K_j, P_k, R, M, N, phi) in numpy: (passed, worst, rows).

    ``state_scale``: the positive diagonal congruence tried besides each
    matrix's own (the solve's scaling; diag(d, d) on the 2n blocks).
    """
    A, B, r, n = prob["A"], prob["B"], prob["r"], prob["n"]
    main: list = []
    mags: list = []
    slack = sol.vertices is None
    absv = None if sol.vertices is None else np.abs(sol.vertices)
    for (suffix, S), (_, Sm) in zip(rate_terms(sol.P, sol.R, sol.phi, sol.vertices),
                                    rate_terms(np.abs(sol.P), np.abs(sol.R), sol.phi, absv)):
        main += _conditions(fuzzy_blocks(A, B, sol, S), r, prob["pairs"], prob["max_active"], suffix)
        mags += _conditions(fuzzy_blocks(A, B, sol, Sm, mag=True), r, prob["pairs"], prob["max_active"], suffix)
    errors = [rounding_error(M) for _, M in mags]
    d = np.ones(n) if state_scale is None else np.asarray(state_scale, dtype=float)
    ok, worst, rows = check_negative(main, tolerance, congruence=np.concatenate([d, d]), errors=errors)
    extra = []
    for k in range(r):
        extra.append((f"P_{k + 1} > 0", definiteness_margin(sol.P[k], d, rounding_error(sol.P[k]))))
        if slack:
            S = sol.P[k] + sol.R
            extra.append((f"P_{k + 1} + R > 0", definiteness_margin(
                S, d, rounding_error(np.abs(sol.P[k]) + np.abs(sol.R)))))
    worst = min([worst] + [m for _, m in extra])
    ok = bool(ok and all(m >= tolerance for _, m in extra) and np.all(sol.phi > 0))
    return ok, float(worst), extra + list(rows)


# --- the certificate ------------------------------------------------------------------------------------
