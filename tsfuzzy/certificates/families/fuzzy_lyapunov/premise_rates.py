"""Rate bounds per premise of product memberships: ``membership_rate={"theta": phi, ...}`` (issue 25, item 3).

With memberships h_j = prod_k w_k^(v_jk), w_k^1 = w_k, w_k^0 = 1 - w_k (one
weight per scheduling variable, :class:`~tsfuzzy.ts.premises.AffinePremises`),

    dh_j/dt = sum_k s_jk (dw_k/dt) m_jk,   s_jk = +1 if v_jk = 1 else -1,
    m_jk = prod_{l != k} w_l^(v_jl) = h_j + h_(j^k),

where j^k is the rule whose vertex differs from j's in premise k only
(h_j + h_(j^k) = m_jk (w_k + 1 - w_k)). So the rate term of V' for
P(h) = sum_alpha h^alpha P_alpha is

    sum_j (dh_j/dt) dP/dh_j = sum_k (dw_k/dt) sum_j s_jk (h_j + h_(j^k)) dP/dh_j (h),

a polynomial of degree g in h (one more than dP/dh_j), linear in the premise
rates dw/dt, which lie in the box |dw_k/dt| <= phi_k: V' < 0 for every
admissible rate iff it is at the 2^p corners of the box. A bound per premise
says more than the bounds per rule it implies (|dh_j/dt| <= sum_k phi_k
m_jk): the rule-rate polytope holds rates no premise rates make (Tognetti,
Oliveira & Peres 2011 exploit the same structure). The bound itself,
|dw_k/dt| = |d theta_k/dt| / (hi_k - lo_k) where the clip is inactive, is
what the rate proof encloses first (:mod:`.rate_proof`).
"""

from __future__ import annotations

import itertools

import numpy as np

from ....exceptions import ParameterError
from ....lmi import simplex_polynomial as sp

__all__ = ["premise_rates", "box_vertices", "flip_index", "rate_term", "rate_points"]


def premise_rates(ts, membership_rate: dict) -> tuple[np.ndarray, np.ndarray]:
    """(phi (p,), the rules' vertices (r, p)) of ``membership_rate={name: phi_k}`` on a model with a premise
    structure (``ts.premise_form``), every premise named once.

    Raises
    ------
    ParameterError
        The model records no premise structure, a name is not one of its premises (or one is missing), or a
        bound is not a finite number > 0.
    """
    from ....ts.premises import AffinePremises

    form = getattr(ts, "premise_form", None)
    if not isinstance(form, AffinePremises):
        raise ParameterError(f"membership_rate={membership_rate!r} bounds the rates of premises, but this model records "
                             "no premise structure (ts.premise_form; sector_model and the literature models set it): "
                             "give one bound per rule instead")
    names = list(form.names)
    if sorted(map(str, membership_rate)) != sorted(names):
        raise ParameterError(f"membership_rate must name each premise of the model once: {names}; got "
                             f"{list(membership_rate)}")
    phi = []
    for name in names:
        v = membership_rate[name]
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)) \
                or not np.isfinite(v) or v <= 0:
            raise ParameterError(f"membership_rate[{name!r}] must be a finite number > 0 (|dw/dt| <= phi), got {v!r}")
        phi.append(float(v))
    return np.array(phi), np.array(form.vertices, dtype=int)


def box_vertices(phi) -> np.ndarray:
    """(2^p, p): the corners of the box |v_k| <= phi_k."""
    phi = np.asarray(phi, dtype=float)
    return np.array([np.asarray(s) * phi for s in itertools.product((1.0, -1.0), repeat=phi.shape[0])])


def rate_points(phi, bits=None) -> np.ndarray:
    """The vertices the rate term is checked at: of the rule-rate polytope (``bits`` None,
    :func:`.lmis.rate_vertices`) or the corners of the premise-rate box."""
    from .lmis import rate_vertices

    return rate_vertices(phi) if bits is None else box_vertices(phi)


def flip_index(bits) -> np.ndarray:
    """(r, p): the rule whose vertex differs from rule j's in premise k only."""
    bits = np.asarray(bits, dtype=int)
    where = {tuple(b): j for j, b in enumerate(bits)}
    out = np.zeros(bits.shape, dtype=int)
    for j, b in enumerate(bits):
        for k in range(bits.shape[1]):
            c = b.copy()
            c[k] = 1 - c[k]
            out[j, k] = where[tuple(c)]
    return out


def rate_term(P: dict, v, degree: int, bits=None, magnitude: bool = False) -> dict:
    """The rate term of V' at the rate vertex ``v``, homogeneous of ``degree`` in h (module notes).

    ``bits`` None: rule rates, sum_k v_k dP/dh_k (v a vertex of the rule-rate polytope); else the rules'
    premise vertices (r, p) and v a corner of the premise-rate box. ``magnitude``: every term's magnitude
    (``P`` and ``v`` then given as magnitudes), for the rounding bound of a re-check. ``P`` maps exponents
    to coefficients of any backend (numpy, batched values, cvxpy).
    """
    v = np.asarray(v, dtype=float)
    some = next(iter(P))
    r, g = len(some), int(sum(some))
    parts = []
    if bits is None:
        parts = [sp.scaled(sp.derivative(P, k), float(v[k])) for k in range(r) if v[k] != 0]
        base = g - 1
    else:
        bits = np.asarray(bits, dtype=int)
        flip = flip_index(bits)
        derivs = [sp.derivative(P, j) for j in range(r)]
        for k in range(bits.shape[1]):
            if v[k] == 0:
                continue
            for j in range(r):
                if not derivs[j]:
                    continue
                e = np.zeros(r, dtype=int)
                e[j] += 1
                f = np.zeros(r, dtype=int)
                f[flip[j, k]] += 1
                m = {tuple(int(x) for x in e): 1.0, tuple(int(x) for x in f): 1.0}
                sign = 1.0 if magnitude or bits[j, k] else -1.0
                parts.append(sp.scaled(sp.product(m, derivs[j], lambda a, b: a * b), sign * float(v[k])))
        base = g
    parts = [q for q in parts if q]  # a derivative that vanishes (P without h_k) adds nothing
    if not parts:
        return {}
    if degree < base:
        raise ParameterError(f"the rate term is of degree {base}; the conditions asked for degree {degree}")
    return sp.times_simplex(sp.add(*parts), degree - base)
