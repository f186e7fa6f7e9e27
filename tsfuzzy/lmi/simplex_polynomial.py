"""Homogeneous matrix polynomials on the simplex, and Pólya's coefficient test.

A homogeneous polynomial of degree g in the weights h = (h_1, ..., h_r) of
the simplex {h >= 0, sum_k h_k = 1} is held as a dict from exponents
alpha (tuples of r integers >= 0 summing to g) to its matrix coefficients:

    F(h) = sum_{|alpha| = g} h^alpha F_alpha,   h^alpha = prod_k h_k^alpha_k.

The coefficients may be numpy arrays (the re-check), batches of them (the
direct Clarabel backend evaluates an LMI on a basis of its variables at
once) or cvxpy expressions; the operations below only add, multiply by
integers and call the product they are given, so one function that writes
an LMI serves every backend.

**Pólya's test.** On the simplex, sum_k h_k = 1, so F(h) = F(h) (sum_k
h_k)^d for every d. If every coefficient of F(h) (sum_k h_k)^d is negative
definite, F(h) < 0 on the simplex: its monomials are >= 0 and not all 0.
For a form that is negative definite on the whole simplex, some d makes
every coefficient so (Pólya 1928; for matrices, Scherer 2005), so raising d
never loses a certificate and eventually finds one. A monomial whose support
holds two rules that never fire together (or more rules than fire at once)
is identically 0 on the model's memberships and its coefficient is dropped
(:func:`drop_vanishing`).

**The hull.** The coefficients of F(h) (sum_k h_k)^d divided by their
multinomial weights, F_beta / (|beta|! / beta!), are matrices whose convex
hull holds F(h) for every h of the simplex: sum_beta (|beta|! / beta!) h^beta
= (sum_k h_k)^|beta| = 1 and every weight is >= 0 (:func:`hull`).

References
----------
G. Pólya, "Über positive Darstellung von Polynomen", Vierteljahrsschrift
Naturforsch. Ges. Zürich 73, 1928. A. Sala, C. Ariño, "Asymptotically
necessary and sufficient conditions for stability and performance in fuzzy
control: applications of Polya's theorem", Fuzzy Sets and Systems 158(24),
2007. R. C. L. F. Oliveira, P. L. D. Peres, "Parameter-dependent LMIs in
robust analysis: characterization of homogeneous polynomially
parameter-dependent solutions via LMI relaxations", IEEE TAC 52(7), 2007.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable, Iterable, Mapping

import numpy as np

__all__ = ["FuzzyMatrix", "monomials", "multinomial", "linear", "times_simplex", "product", "derivative", "add",
           "scaled",
           "drop_vanishing", "hull", "term_count"]

Poly = dict  # exponent tuple -> coefficient


@lru_cache(maxsize=256)
def monomials(r: int, degree: int) -> tuple[tuple[int, ...], ...]:
    """Every exponent of r entries >= 0 summing to ``degree``, in lexicographic order (the first rule's
    power descending)."""
    if r < 1 or degree < 0:
        raise ValueError(f"monomials need r >= 1 and degree >= 0, got r={r}, degree={degree}")
    return tuple(sorted((a for a in itertools.product(range(degree + 1), repeat=r) if sum(a) == degree),
                        reverse=True))


def multinomial(alpha: Iterable[int]) -> int:
    """|alpha|! / prod_k alpha_k!: the coefficient of h^alpha in (sum_k h_k)^|alpha|."""
    alpha = tuple(alpha)
    return math.factorial(sum(alpha)) // math.prod(math.factorial(a) for a in alpha)


def linear(coefficients: Iterable[Any]) -> Poly:
    """sum_k h_k F_k: the degree-1 polynomial with one coefficient per rule."""
    coefficients = list(coefficients)
    r = len(coefficients)
    return {tuple(int(i == k) for i in range(r)): F for k, F in enumerate(coefficients)}


def _shift(a: tuple, b: tuple) -> tuple:
    return tuple(x + y for x, y in zip(a, b))


def _accumulate(out: dict, key: tuple, value: Any) -> None:
    out[key] = value if key not in out else out[key] + value


def times_simplex(p: Mapping, k: int) -> Poly:
    """p(h) (sum_k h_k)^k: the same function on the simplex, degree raised by k."""
    if k == 0:
        return dict(p)
    r = len(next(iter(p)))
    out: dict = {}
    for beta in monomials(r, k):
        w = multinomial(beta)
        for alpha, F in p.items():
            _accumulate(out, _shift(alpha, beta), w * F)
    return out


def product(p: Mapping, q: Mapping, mul: Callable[[Any, Any], Any]) -> Poly:
    """p(h) q(h) with the coefficients multiplied by ``mul`` (``operator.matmul`` for matrices)."""
    out: dict = {}
    for a, F in p.items():
        for b, G in q.items():
            _accumulate(out, _shift(a, b), mul(F, G))
    return out


def derivative(p: Mapping, k: int) -> Poly:
    """d p / d h_k (degree one less; empty when p does not depend on h_k)."""
    out: dict = {}
    for a, F in p.items():
        if a[k]:
            b = list(a)
            b[k] -= 1
            _accumulate(out, tuple(b), a[k] * F)
    return out


def add(*ps: Mapping) -> Poly:
    """The sum of polynomials of one degree."""
    out: dict = {}
    for p in ps:
        for a, F in p.items():
            _accumulate(out, a, F)
    return out


def scaled(p: Mapping, c: float) -> Poly:
    """c p(h)."""
    return {a: c * F for a, F in p.items()}


def drop_vanishing(p: Mapping, pairs, max_active: int) -> Poly:
    """p without the monomials that are identically 0 on the model's memberships.

    ``pairs``: the pairs (i, j) of rules that can fire together (with i = j);
    ``max_active``: the most rules that fire at once. A monomial whose
    support holds a pair outside ``pairs``, or more than ``max_active``
    rules, multiplies memberships whose product is 0 everywhere.
    """
    fire = {tuple(sorted(pq)) for pq in pairs}
    out = {}
    for a, F in p.items():
        support = [k for k, e in enumerate(a) if e]
        if len(support) > max(int(max_active), 1):
            continue
        if any((i, j) not in fire for i, j in itertools.combinations(support, 2)):
            continue
        out[a] = F
    return out


def hull(p: Mapping) -> np.ndarray:
    """(N, ...) the coefficients divided by their multinomial weights: F(h) lies in their convex hull."""
    return np.array([np.asarray(F, dtype=float) / multinomial(a) for a, F in p.items()])


def term_count(p_degree: int, r: int) -> int:
    """The number of monomials of degree ``p_degree`` in r weights (the coefficients Pólya's test checks)."""
    return math.comb(p_degree + r - 1, r - 1)


@dataclass(frozen=True, eq=False)
class FuzzyMatrix:
    """P(h) = sum_alpha h^alpha P_alpha, a homogeneous polynomial in the memberships, and its hull.

    Attributes
    ----------
    coefficients : ndarray
        (N, n, n) the P_alpha.
    exponents : ndarray
        (N, r) integers: the alpha (the identity for P(h) = sum_k h_k P_k).
    hull : ndarray
        (M, n, n) matrices whose convex hull holds P(h) for every h of the
        simplex (:func:`tsfuzzy.lmi.simplex_polynomial.hull`; the P_k themselves
        for the linear P(h)).
    """

    coefficients: np.ndarray
    exponents: np.ndarray
    hull: np.ndarray

    @classmethod
    def linear(cls, P) -> "FuzzyMatrix":
        P = np.asarray(P, dtype=float)
        return cls(P, np.eye(P.shape[0], dtype=int), P)

    @property
    def degree(self) -> int:
        return int(self.exponents[0].sum())

    def at(self, H: np.ndarray) -> np.ndarray:
        """P(h) (N, n, n) at the rows of H (N, r)."""
        H = np.asarray(H, dtype=float)
        if self.degree == 1 and np.array_equal(self.exponents, np.eye(self.exponents.shape[0], dtype=int)):
            return np.einsum("nk,kab->nab", H, self.coefficients)
        mono = np.prod(H[:, None, :] ** self.exponents[None, :, :].astype(float), axis=-1)
        return np.einsum("nk,kab->nab", mono, self.coefficients)
