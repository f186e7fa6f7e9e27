"""PDC relaxations: how sum_i sum_j h_i h_j U_ij < 0 is made a finite set of LMIs.

Each relaxation takes the blocks U_ij (analysis: U_ij = G_ij^T P + P G_ij
with G_ij = A_i - B_i K_j; synthesis: U_ij = A_i X + X A_i^T - B_i M_j -
M_j^T B_i^T; plus 2 alpha P or 2 alpha X for a decay rate) and returns
matrices that must all be negative definite, and the slack variables it
needs. The same code builds the cvxpy constraints and, with numpy arrays, the
independent re-check (:mod:`tsfuzzy.certificates.core.verify`). Every listed
matrix is required to be < 0 with the margin (the papers' non-strict pair
conditions are made strict, a slight strengthening that keeps the
re-check rigorous).

Registry: ``wtg1996``, ``tanaka1998``, ``tuan2001``, ``liu-zhang2003``,
``polya``.

Nesting, model kind by model kind (tests/test_certificates.py checks each
claim): when every pair of rules can fire together (sector models, user
memberships, polytopes), what wtg1996 certifies every other relaxation
certifies too (tanaka1998 with Y = 0; liu-zhang2003 with X_ii = U_ii / 2
and X_ij = 0 off the diagonal; polya at d = 0 is wtg1996 with the pair
conditions halved, with slacks Z_p = term_p + eps I; tuan2001
follows from U_ii < 0 and the pair conditions). When some pairs never fire
(triangular local models: only neighbouring rules overlap), wtg1996 and
tanaka1998 drop those pairs' conditions, while tuan2001, liu-zhang2003 and
polya still impose every pair: they can refuse what wtg1996 certifies there.
tanaka1998 contains wtg1996 on every model kind.

The Polya conditions are normalized (each coefficient of the polynomial is
divided by a positive number so that its weights are O(1) and exact in
floating point; see :func:`_polya_conditions` for why that proves the same
thing), which keeps them solvable at degrees up to 60 and beyond:
``benchmarks/polya_degree.py`` reproduces the minimal degree of each b on the
three-rule example of Sala and Arino (2007) in about a second per synthesis.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from math import comb, factorial
from typing import Callable

import numpy as np

from ..exceptions import ParameterError, UnknownRelaxationError
from .direct import transpose

__all__ = ["Relaxation", "RELAXATIONS", "get_relaxation", "SlackSpec", "polya_multi_indices", "polya_weights"]


@dataclass(frozen=True)
class SlackSpec:
    """A slack variable: ``shape`` in blocks of the U_ij size; ``psd`` if it must be >= 0."""

    name: str
    kind: str  # "sym" (symmetric, size of U) or "full"
    psd: bool = False


@dataclass(frozen=True)
class Relaxation:
    name: str
    reference: str
    lmis: str
    slacks: Callable
    conditions: Callable

    def __str__(self):
        return f"{self.name}: {self.reference}"


def _add(terms):
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out


# --- wtg1996 ------------------------------------------------------------------------------------
def _wtg_conditions(U, S, r, pairs, s, degree, bmat):
    conds = [(f"U_{i + 1}{i + 1}", U(i, i)) for i in range(r)]
    conds += [(f"U_{i + 1}{j + 1} + U_{j + 1}{i + 1}", U(i, j) + U(j, i)) for i, j in pairs]
    return conds


WTG1996 = Relaxation(
    "wtg1996",
    "H. O. Wang, K. Tanaka, M. F. Griffin, An approach to fuzzy control of nonlinear systems: "
    "stability and design issues, IEEE Trans. Fuzzy Syst. 4(1), 1996",
    "U_ii < 0 for every rule i; U_ij + U_ji < 0 for every pair i < j that fires together",
    lambda r: (),
    _wtg_conditions,
)


# --- tanaka1998 ---------------------------------------------------------------------------------
def _tanaka_conditions(U, S, r, pairs, s, degree, bmat):
    Y = S["Y"]
    conds = [(f"U_{i + 1}{i + 1} + (s-1) Y", U(i, i) + (max(s, 1) - 1) * Y) for i in range(r)]
    conds += [(f"U_{i + 1}{j + 1} + U_{j + 1}{i + 1} - 2Y", U(i, j) + U(j, i) - 2 * Y) for i, j in pairs]
    return conds


TANAKA1998 = Relaxation(
    "tanaka1998",
    "K. Tanaka, T. Ikeda, H. O. Wang, Fuzzy regulators and fuzzy observers: relaxed stability "
    "conditions and LMI-based designs, IEEE Trans. Fuzzy Syst. 6(2), 1998 (Theorem 2)",
    "Y >= 0; U_ii + (s - 1) Y < 0; U_ij + U_ji - 2 Y < 0 for pairs that fire together; "
    "s = the largest number of rules firing at once",
    lambda r: (SlackSpec("Y", "sym", psd=True),),
    _tanaka_conditions,
)


# --- tuan2001 -----------------------------------------------------------------------------------
def _tuan_conditions(U, S, r, pairs, s, degree, bmat):
    conds = [(f"U_{i + 1}{i + 1}", U(i, i)) for i in range(r)]
    if r > 1:
        c = 2.0 / (r - 1)
        conds += [(f"2/(r-1) U_{i + 1}{i + 1} + U_{i + 1}{j + 1} + U_{j + 1}{i + 1}", c * U(i, i) + U(i, j) + U(j, i))
                  for i in range(r) for j in range(r) if i != j]
    return conds


TUAN2001 = Relaxation(
    "tuan2001",
    "H. D. Tuan, P. Apkarian, T. Narikiyo, Y. Yamamoto, Parameterized linear matrix inequality "
    "techniques in fuzzy control system design, IEEE Trans. Fuzzy Syst. 9(2), 2001 (Theorem 2.2)",
    "U_ii < 0; 2/(r - 1) U_ii + U_ij + U_ji < 0 for every i != j",
    lambda r: (),
    _tuan_conditions,
)


# --- liu-zhang2003 ------------------------------------------------------------------------------
def _liu_zhang_slacks(r):
    out = [SlackSpec(f"X{i}{i}", "sym") for i in range(r)]
    out += [SlackSpec(f"X{i}{j}", "full") for i in range(r) for j in range(i + 1, r)]
    return tuple(out)


def _liu_zhang_conditions(U, S, r, pairs, s, degree, bmat):
    X = lambda i, j: S[f"X{i}{j}"] if i <= j else transpose(S[f"X{j}{i}"])
    conds = [(f"U_{i + 1}{i + 1} - X_{i + 1}{i + 1}", U(i, i) - X(i, i)) for i in range(r)]
    conds += [(f"U_{i + 1}{j + 1} + U_{j + 1}{i + 1} - X_{i + 1}{j + 1} - X_{i + 1}{j + 1}^T",
               U(i, j) + U(j, i) - X(i, j) - transpose(X(i, j))) for i in range(r) for j in range(i + 1, r)]
    conds.append(("[X_ij] (block matrix)", bmat([[X(i, j) for j in range(r)] for i in range(r)])))
    return conds


LIU_ZHANG2003 = Relaxation(
    "liu-zhang2003",
    "X. Liu, Q. Zhang, New approaches to H-infinity controller designs based on fuzzy observers for "
    "T-S fuzzy systems via LMI, Automatica 39(9), 2003 (Theorem 2 condition)",
    "U_ii < X_ii; U_ij + U_ji < X_ij + X_ij^T (i < j); the block matrix [X_ij] (X_ji = X_ij^T) < 0",
    _liu_zhang_slacks,
    _liu_zhang_conditions,
)


# --- polya --------------------------------------------------------------------------------------
#: the largest number of Polya coefficient conditions built (r = 3 at d = 100 gives 5356; r = 6 at d = 30, 435897)
MAX_POLYA_CONDITIONS = 200_000
#: the most rules for which the re-check's rounding bound covers the weighted sum (see _polya_conditions)
MAX_POLYA_RULES = 17


def polya_multi_indices(r: int, total: int) -> np.ndarray:
    """Every alpha in N^r with sum(alpha) = total, one per row, in lexicographic order.

    Built by extending the prefixes one coordinate at a time with numpy
    (``np.repeat`` of each prefix by the number of values its next entry can
    take), without a Python loop over the C(total + r - 1, r - 1) rows.

    Examples
    --------
    >>> polya_multi_indices(2, 2).tolist()
    [[0, 2], [1, 1], [2, 0]]
    """
    rows = np.zeros((1, 0), dtype=np.int64)
    left = np.array([total], dtype=np.int64)
    for _ in range(r - 1):
        counts = left + 1
        base = np.repeat(np.arange(len(left)), counts)
        first = np.cumsum(counts) - counts
        value = np.arange(int(counts.sum())) - np.repeat(first, counts)
        rows = np.concatenate([rows[base], value[:, None]], axis=1)
        left = left[base] - value
    return np.concatenate([rows, left[:, None]], axis=1)


@lru_cache(maxsize=32)
def polya_weights(r: int, degree: int) -> tuple[np.ndarray, np.ndarray, int]:
    """The Polya conditions at ``degree`` d as exact integer weights on the terms U_ii, U_ij + U_ji.

    Returns ``(alphas, W, scale)``: ``alphas`` (N, r), the exponents of the
    homogeneous polynomial of degree T = d + 2; ``W`` (N, r (r + 1) / 2), in
    the term order U_11, ..., U_rr, then U_ij + U_ji for i < j: W[a, ii] =
    alpha_i (alpha_i - 1) and W[a, ij] = alpha_i alpha_j (integers, at most
    T^2); ``scale`` = 2^k, the smallest power of two >= T (T - 1). Condition
    a of the relaxation is sum_p (W[a, p] / scale) term_p < 0 (written with
    one slack per term, see :func:`_polya_conditions`).

    Raises
    ------
    ParameterError
        When there would be more than :data:`MAX_POLYA_CONDITIONS` conditions,
        or when r > :data:`MAX_POLYA_RULES`.

    Examples
    --------
    >>> alphas, W, scale = polya_weights(2, 0)  # d = 0: U_22, (U_12 + U_21) / 2, U_11
    >>> alphas.tolist(), W.tolist(), scale
    ([[0, 2], [1, 1], [2, 0]], [[0, 2, 0], [0, 0, 1], [2, 0, 0]], 2)
    """
    if r > MAX_POLYA_RULES:
        raise ParameterError(f"the polya relaxation takes at most {MAX_POLYA_RULES} rules, got {r}: the numpy "
                             "re-check's rounding bound is proved for that many; choose another relaxation")
    total = int(degree) + 2
    count = comb(total + r - 1, r - 1)
    if count > MAX_POLYA_CONDITIONS:
        raise ParameterError(
            f"polya degree {degree} with {r} rules gives {count} coefficient conditions (LMIs); at most "
            f"{MAX_POLYA_CONDITIONS} are built: choose a smaller degree")
    alphas = polya_multi_indices(r, total)
    iu, ju = np.triu_indices(r, 1)
    W = np.concatenate([alphas * (alphas - 1), alphas[:, iu] * alphas[:, ju]], axis=1)
    scale = 1 << max(0, (total * (total - 1) - 1).bit_length())
    alphas.setflags(write=False)  # cached: shared by every call with the same (r, degree)
    W.setflags(write=False)
    return alphas, W, scale


@lru_cache(maxsize=32)
def _polya_labels(r: int, degree: int) -> tuple[str, ...]:
    return tuple(f"Polya coefficient {tuple(alpha)}" for alpha in polya_weights(r, degree)[0].tolist())


def _polya_term_names(r):
    names = [f"U_{i + 1}{i + 1}" for i in range(r)]
    return names + [f"U_{i + 1}{j + 1} + U_{j + 1}{i + 1}" for i, j in zip(*np.triu_indices(r, 1))]


def _polya_terms(U, r):
    """U_ii (i = 1..r), then U_ij + U_ji (i < j): the terms the weights of :func:`polya_weights` multiply."""
    terms = [U(i, i) for i in range(r)]
    terms += [U(i, j) + U(j, i) for i, j in zip(*np.triu_indices(r, 1))]
    return terms


def _polya_conditions(U, S, r, pairs, s, degree, bmat):
    """The Polya conditions of Sala and Arino (2007), normalized so that every coefficient is O(1).

    With sum_k h_k = 1, sum_ij h_i h_j U_ij = (sum_k h_k)^d sum_ij h_i h_j U_ij,
    a homogeneous polynomial of degree T = d + 2 in h whose coefficient at
    h^alpha (|alpha| = T) is

        c_alpha = sum_ij d! / (alpha - e_i - e_j)! U_ij
                = d! / alpha! * sum_ij alpha_i (alpha_j - [i = j]) U_ij

    (the sum runs over the (i, j) with alpha - e_i - e_j >= 0; the other
    weights alpha_i (alpha_j - [i = j]) are 0). If every c_alpha < 0, the
    polynomial is < 0 on the simplex, since each monomial h^alpha is >= 0 and
    they sum to 1 with positive weights, and Polya's theorem makes the
    conditions necessary as d grows. The raw c_alpha reach d! (8e81 at d = 60),
    which no solver can work with. The condition used here is

        N_alpha = sum_ij alpha_i (alpha_j - [i = j]) / 2^k U_ij < 0,
        2^k >= T (T - 1) the smallest such power of two,

    that is c_alpha times the positive number alpha! / (d! 2^k). Dividing a
    matrix by a positive number changes neither its inertia nor whether it is
    negative definite (x^T (c M) x = c x^T M x has the sign of x^T M x), so
    N_alpha < 0 for every alpha proves exactly what c_alpha < 0 for every
    alpha proves. The weights of N_alpha sum to T (T - 1) / 2^k in (1/2, 1]
    (a convex combination of the U_ij up to that factor: the Bernstein
    coefficients of the polynomial), so a margin N_alpha <= -t I means the
    same for every degree and the solver sees O(1) data.

    The LMIs are written with one symmetric slack per term, Z_ii for U_ii and
    Z_ij for U_ij + U_ji (i < j; U_ij and U_ji have the same weight):

        U_ii - Z_ii < 0,   U_ij + U_ji - Z_ij < 0,   sum_p (W_p / 2^k) Z_p < 0

    for every alpha. They imply N_alpha < 0, since N_alpha = sum_p (W_p / 2^k)
    (term_p - Z_p) + sum_p (W_p / 2^k) Z_p with weights W_p >= 0 that are not
    all zero; conversely Z_p = term_p + eps I satisfies them whenever every
    N_alpha <= -t I with eps < t, so nothing is lost. The slacks keep each of
    the C(T + r - 1, r - 1) coefficient LMIs a sum of at most r (r + 1) / 2
    variables (the U_ij expressions appear once each), which is what keeps
    cvxpy's compile and Clarabel's answer fast and accurate at d = 60.

    The numpy re-check forms the same matrices: the weights are integers
    (at most T^2 < 2^53) divided by a power of two, hence exact in floating
    point, and the only roundings are the r (r + 1) / 2 products and sums of
    the Z_p, and the one subtraction in term_p - Z_p, which the re-check's
    entrywise bound 32 (size + 10) eps sum_p |weight| |Z_p| covers with room
    to spare (it holds for any summation order, numpy's ``tensordot``
    included, for up to :data:`MAX_POLYA_RULES` rules).

    References
    ----------
    A. Sala, C. Arino, Asymptotically necessary and sufficient conditions for
    stability and performance in fuzzy control: applications of Polya's
    theorem, Fuzzy Sets Syst. 158(24), 2007. G. Polya, Uber positive
    Darstellung von Polynomen, 1928 (Hardy, Littlewood, Polya, Inequalities,
    sec. 2.24).
    """
    alphas, W, scale = polya_weights(r, int(degree))
    terms = _polya_terms(U, r)
    Z = [S[f"Z{p + 1}"] for p in range(len(terms))]
    coef = W / float(scale)  # exact: integers below 2^53 divided by a power of two
    labels = _polya_labels(r, int(degree))
    conds = [(f"{name} - Z_{p + 1}", terms[p] - Z[p]) for p, name in enumerate(_polya_term_names(r))]
    if all(isinstance(z, np.ndarray) for z in Z):
        # numpy (the re-check, or the direct backend's batch of basis evaluations): one contraction
        mats = np.tensordot(coef, np.stack([np.asarray(z, dtype=float) for z in Z]), axes=1)
        return conds + list(zip(labels, list(mats)))
    for label, row in zip(labels, coef):
        nz = np.flatnonzero(row)
        conds.append((label, _add([float(row[p]) * Z[p] for p in nz])))
    return conds


def _polya_slacks(r):
    return tuple(SlackSpec(f"Z{p + 1}", "sym") for p in range(r * (r + 1) // 2))


def _polya_conditions_unnormalized(U, S, r, pairs, s, degree, bmat):
    """The conditions before normalization: the raw coefficients d! / beta! (kept for benchmarks only)."""
    d = int(degree)
    conds = []
    for alpha in polya_multi_indices(r, d + 2):
        terms = []
        for i in range(r):
            for j in range(r):
                beta = [int(a) for a in alpha]
                beta[i] -= 1
                beta[j] -= 1
                if min(beta) < 0:
                    continue
                c = factorial(d)
                for b in beta:
                    c //= factorial(b)
                terms.append(float(c) * U(i, j))
        conds.append((f"Polya coefficient {tuple(int(a) for a in alpha)}", _add(terms)))
    return conds


POLYA = Relaxation(
    "polya",
    "A. Sala, C. Arino, Asymptotically necessary and sufficient conditions for stability and performance "
    "in fuzzy control: applications of Polya's theorem, Fuzzy Sets Syst. 158(24), 2007",
    "every coefficient of (sum_k h_k)^d sum_ij h_i h_j U_ij, a homogeneous polynomial of degree T = d + 2 "
    "in h, divided by the positive number d! 2^k / alpha! (2^k >= T (T - 1)), is < 0: "
    "sum_ij alpha_i (alpha_j - [i = j]) / 2^k U_ij < 0 for every |alpha| = T, written with slacks "
    "U_ii < Z_ii, U_ij + U_ji < Z_ij (i < j) and the same sums of the Z (d = degree; d = 0 is wtg1996 "
    "with all pairs, the pair conditions halved)",
    _polya_slacks,
    _polya_conditions,
)

#: the same conditions with the raw multinomial coefficients (up to d!): not registered, for comparison only
POLYA_UNNORMALIZED = replace(POLYA, name="polya-unnormalized", slacks=lambda r: (),
                             conditions=_polya_conditions_unnormalized)

#: The PDC relaxations by name (``"wtg1996"``, ``"tanaka1998"``, ``"tuan2001"``, ``"liu-zhang2003"``, ``"polya"``):
#: each a :class:`Relaxation`, the ``relaxation=`` of :func:`tsfuzzy.certify` and :func:`tsfuzzy.synthesize`.
RELAXATIONS = {rel.name: rel for rel in (WTG1996, TANAKA1998, TUAN2001, LIU_ZHANG2003, POLYA)}


def get_relaxation(name: str) -> Relaxation:
    """The registered relaxation ``name``; UnknownRelaxationError lists the known ones."""
    try:
        return RELAXATIONS[str(name).lower()]
    except KeyError:
        raise UnknownRelaxationError(
            f"relaxation {name!r} is not known; choose one of {sorted(RELAXATIONS)}"
        ) from None
