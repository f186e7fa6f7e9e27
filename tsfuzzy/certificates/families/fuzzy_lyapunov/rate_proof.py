"""The rate bound |dh_k/dt| <= phi_k proved on the certified level set, by interval arithmetic and bisection.

A fuzzy Lyapunov certificate holds where the memberships' rates stay
within phi. When the model records its memberships' structure (products of
affine weights of scheduling variables theta(x): :class:`~tsfuzzy.ts.premises.AffinePremises`,
set by :func:`~tsfuzzy.sector_model` and the literature models, checked
against the memberships), the bound is proved instead of sampled:

1. Omega_c = {V <= c} lies in the union of the ellipsoids {x^T P_b x <= c} of
   P(h)'s hull matrices P_b, hence in the box B0 = [-e, e] of their extents.
2. On a box B, the TS closed loop x' = sum_ij h_i h_j G_ij x (G_ij = A_i -
   B_i K_j; one gain: G_i = A_i - B_i K) is a convex combination of the
   G_ij x, so each x'_s lies in the hull of the intervals of (G_ij x)_s over
   B (a linear form: exact, padded for rounding).
3. grad theta_k over B is enclosed by forward differentiation on intervals
   (:mod:`tsfuzzy.ts.derivatives`), so theta_k' = grad theta_k . x' lies in
   an interval; with the weights' intervals W over B,
   |dh_j/dt| <= sum_k |theta_k'| max_B prod_{l != k} w_l / (hi_k - lo_k)
   (:mod:`tsfuzzy.ts.premises`).
4. A box outside every ellipsoid (an interval lower bound of x^T P_b x
   above c for every b) is dropped; a box whose bound is within phi is
   proved; any other box is halved along its widest side (relative to B0).
   At each split, the box's centre is tested: if it lies in Omega_c (V
   evaluated there) and its own rate (the same formulas on the point)
   exceeds phi, the bound is **refuted** there.

The result is "proved" (every box of B0 dropped or proved; the proved
bound is the largest box bound), "refuted" (a point of Omega_c where the
rate exceeds phi), or "undecided" (the box budget spent, or theta not
differentiable on intervals): then the certificate stays conditional.

References
----------
R. E. Moore, R. B. Kearfott, M. J. Cloud, Introduction to Interval Analysis,
SIAM 2009, ch. 5-6 (natural extension, subdivision). L. B. Rall, Automatic
Differentiation, LNCS 120, 1981.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from ....exceptions import NotEnclosableError
from ....lmi.simplex_polynomial import FuzzyMatrix
from ....ts.intervals import DomainError, Interval
from .laws import NonPDCLaw, flow_enclosure, loop_velocity
from .region import level_extent, lyapunov_value_at

__all__ = ["RateProof", "prove_rate", "proved_level", "MAX_BOXES"]

#: the most boxes one proof examines
MAX_BOXES = 20000
_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class RateProof:
    """The outcome of :func:`prove_rate`.

    Attributes
    ----------
    status : {"proved", "refuted", "undecided"}
    bound : ndarray or None
        Proved: per rule, an upper bound of |dh_k/dt| on Omega_c (<= phi_k).
    boxes : int
        Boxes examined.
    point : ndarray or None
        Refuted: a point of Omega_c where |dh_k/dt| > phi_k.
    rule : int or None
        Refuted: that k (0-based).
    rate : float or None
        Refuted: |dh_k/dt| there.
    message : str
        One sentence saying what was shown.
    """

    status: str
    bound: np.ndarray | None = None
    boxes: int = 0
    point: np.ndarray | None = None
    rule: int | None = None
    rate: float | None = None
    message: str = ""
    level: float = field(default=0.0)


def _quadratic_lower(P: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A lower bound of x^T P_b x over the box, per matrix of the stack (interval arithmetic, padded)."""
    n = lo.shape[0]
    sq_lo = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(lo ** 2, hi ** 2))
    sq_hi = np.maximum(lo ** 2, hi ** 2)
    prods = np.stack([np.outer(lo, lo), np.outer(lo, hi), np.outer(hi, lo), np.outer(hi, hi)])
    pmin, pmax = prods.min(axis=0), prods.max(axis=0)
    np.fill_diagonal(pmin, 0.0)
    np.fill_diagonal(pmax, 0.0)
    terms = np.where(P >= 0, P * pmin, P * pmax)  # (b, n, n) off-diagonal lower ends
    diag = np.where(np.diagonal(P, axis1=1, axis2=2) >= 0, np.diagonal(P, axis1=1, axis2=2) * sq_lo,
                    np.diagonal(P, axis1=1, axis2=2) * sq_hi)
    total = terms.sum(axis=(1, 2)) + diag.sum(axis=1)
    scale = np.abs(P).sum(axis=(1, 2)) * float(np.max(sq_hi))
    return total - 4 * (n * n + 2) * _EPS * scale


def _interval_rate(form, flow, lo, hi, per_premise: bool = False) -> np.ndarray:
    """Per rule, an upper bound of |dh_j/dt| over the box (module notes, steps 2-3); ``flow(lo, hi)`` encloses x'
    there (:func:`.laws.flow_enclosure`); the structure's own formula (``form.rate_bounds``)."""
    flo, fhi = flow(lo, hi)
    return form.rate_bounds(lo, hi, [Interval(float(a), float(b)) for a, b in zip(flo, fhi)], per_premise)


def _value_lower(form, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """A lower bound of V = sum_j h_j(x) x^T P_j x over the box, from q_j <= x^T P_j x there and the memberships'
    lower ends h_lo (``form.memberships_lower``): V >= sum_j h_lo_j q_j + (1 - sum_j h_lo_j) min_j q_j
    (the rest of the simplex's mass on the smallest q). -inf where h has no enclosure on the box."""
    try:
        h_lo = form.memberships_lower(lo, hi)
    except (DomainError, NotEnclosableError, TypeError):
        return -np.inf
    rest = max(0.0, 1.0 - float(h_lo.sum()))
    return float(h_lo @ q + rest * q.min()) - 1e-12 * float(np.abs(q).max())


def _point_rate(ts, form, K, x: np.ndarray, per_premise: bool = False) -> np.ndarray:
    """|dh_j/dt| at the point x along the TS closed loop, by the structure's formula (floats)."""
    return form.point_rates(x, loop_velocity(ts, K, x[None])[1][0], per_premise)


def prove_rate(ts, P, K, phi, level: float, *, max_boxes: int = MAX_BOXES, per_premise: bool = False) -> RateProof:
    """Prove or refute |dh_k/dt| <= phi_k on Omega_c = {x^T P(h(x)) x <= level} (module notes); with
    ``per_premise``, |dw_k/dt| <= phi_k for each premise weight (:mod:`.premise_rates`).

    ``ts.premise_form`` must be set; ``P`` a stack (r, n, n), a FuzzyMatrix or an InverseFuzzyMatrix; ``K``
    the law: PDC gains (rules or 1, m, n) or a :class:`~.laws.NonPDCLaw`.
    """
    form = ts.premise_form
    fm = P if isinstance(P, FuzzyMatrix) or hasattr(P, "X_hi") else FuzzyMatrix.linear(P)
    phi = np.asarray(phi, dtype=float)
    K = K if isinstance(K, NonPDCLaw) else np.asarray(K, dtype=float)
    G = flow_enclosure(ts, K, level)
    # the box of Omega_c's cover, padded for the rounding of the inverses it comes from
    cond = max(float(np.linalg.cond(Pb)) for Pb in fm.hull)
    e = level_extent(fm, level) * (1 + 1e-9 + 16 * fm.hull.shape[1] * cond * _EPS)
    hull, c = fm.hull, float(level)
    linear = isinstance(fm, FuzzyMatrix) and fm.degree == 1 and np.array_equal(
        fm.exponents, np.eye(fm.exponents.shape[0], dtype=int)) and hull.shape[0] == form.n_rules
    heap: list = [(0.0, 0, -e, e)]
    count, proved_bound, serial = 0, np.zeros(phi.shape[0]), 1
    try:
        while heap:
            if count >= max_boxes:
                return RateProof("undecided", boxes=count, level=c, message=(
                    f"the rate bound was neither proved nor refuted within {max_boxes} boxes of Omega_c"))
            _, _, lo, hi = heapq.heappop(heap)
            count += 1
            q = _quadratic_lower(hull, lo, hi)
            if np.all(q > c):
                continue  # outside every ellipsoid of the hull, so outside Omega_c
            if linear and _value_lower(form, q, lo, hi) > c:
                continue  # V > c on the box: the memberships there weigh the P_j it is above c for
            try:
                bound = _interval_rate(form, G, lo, hi, per_premise)
            except DomainError:  # e.g. a denominator's interval holds 0 on this box: a smaller box may not
                bound = np.full(phi.shape[0], np.inf)
            if np.all(bound <= phi):
                proved_bound = np.maximum(proved_bound, bound)
                continue
            mid = (lo + hi) / 2
            if lyapunov_value_at(ts, fm, mid) <= c * (1 - 1e-9):
                try:
                    rates = _point_rate(ts, form, K, mid, per_premise)
                except DomainError:  # theta's formula is singular at this point: no test here
                    rates = np.zeros_like(phi)
                bad = rates > phi * (1 + 1e-9)
                if np.any(bad):
                    k = int(np.argmax(rates / phi))
                    return RateProof("refuted", boxes=count, point=mid, rule=k, rate=float(rates[k]), level=c,
                                     message=f"|d{'w' if per_premise else 'h'}_{k + 1}/dt| = {rates[k]:.4g} > "
                                             f"phi_{k + 1} = {phi[k]:.4g} at a point of Omega_c")
            s = int(np.argmax((hi - lo) / e))
            left_hi, right_lo = hi.copy(), lo.copy()
            left_hi[s] = right_lo[s] = mid[s]
            excess = float(np.max(bound / phi)) if np.all(np.isfinite(bound)) else 1e300
            for a, b in ((lo, left_hi), (right_lo, hi)):
                heapq.heappush(heap, (-excess, serial, a, b))
                serial += 1
    except (NotEnclosableError, TypeError) as exc:
        return RateProof("undecided", boxes=count, level=c,
                         message=f"a scheduling variable has no interval derivative here ({exc})")
    return RateProof("proved", bound=proved_bound, boxes=count, level=c,
                     message=f"|d{'w' if per_premise else 'h'}_k/dt| <= {np.array2string(proved_bound, precision=4)} "
                             "on Omega_c, proved on "
                             f"{count} boxes by interval arithmetic")


#: the levels tried, as fractions of the sampled level, until one is proved (after a tight sample, the first
#: is where the rates, about proportional to |x|, drop to 0.8 of the sample's: (0.8 / ratio)^2)
LEVEL_FRACTIONS = (1.0, 0.8, 0.6, 0.4, 0.2, 0.05)
#: boxes per level tried, and in all
BOXES_PER_LEVEL = 1500
BOXES_IN_ALL = 5000
#: the boxes each level still to try keeps from the budget (a small level is often proved in a few boxes
#: where a level near the sampled one is not proved in many)
BOXES_KEPT = 250
#: a sampled rate this close to phi (as a fraction) skips the sampled level itself: the enclosure, which
#: overestimates, cannot prove a bound the sample nearly reaches
TIGHT_SAMPLE = 0.97


def proved_level(ts, P, K, phi, sampled_level: float, sampled_ratio: float = 0.0,
                 per_premise: bool = False) -> tuple[RateProof | None, list]:
    """The first level of :data:`LEVEL_FRACTIONS` x ``sampled_level`` whose rate bound is proved, and every
    attempt (in order): (the proof or None, attempts). ``sampled_ratio``: the sample's max of
    |dh_k/dt| / phi_k at the sampled level (:data:`TIGHT_SAMPLE`)."""
    attempts: list[RateProof] = []
    left = BOXES_IN_ALL
    fractions: tuple[float, ...] = LEVEL_FRACTIONS
    if sampled_ratio > TIGHT_SAMPLE:
        first = (0.8 / sampled_ratio) ** 2
        fractions = (first,) + tuple(f for f in LEVEL_FRACTIONS if f < first)
    for i, frac in enumerate(fractions):
        budget = min(BOXES_PER_LEVEL, left - BOXES_KEPT * (len(fractions) - 1 - i))  # each later level keeps some
        if budget <= 0:
            break
        res = prove_rate(ts, P, K, phi, sampled_level * frac, max_boxes=max(budget, BOXES_KEPT),
                         per_premise=per_premise)
        left -= res.boxes
        attempts.append(res)
        if res.status == "proved":
            return res, attempts
        if res.status == "undecided" and "no interval derivative" in res.message:
            break  # the same at every level
    return None, attempts
