"""Memberships with a known structure: products of affine weights of scheduling variables.

A sector model's memberships (Tanaka & Wang 2001, sec. 2.2), and those of
many literature examples, are

    h_j(x) = prod_k w_k^(v_jk)(theta_k(x)),   w_k^1 = clip((theta_k - lo_k) / (hi_k - lo_k), 0, 1),
                                              w_k^0 = 1 - w_k^1,

one vertex v_j in {0, 1}^p per rule. Written so, their rates are bounded
from the scheduling variables' gradients: where the clip is inactive,

    dh_j/dt = sum_k (+-1 / (hi_k - lo_k)) (prod_{l != k} w_l^(v_jl)) grad theta_k(x) . x',

and the clip only lowers |dw/dt| (it is 1-Lipschitz, with slope 0 outside),
so |dh_j/dt| <= sum_k |grad theta_k(x) . x'| W_jk / (hi_k - lo_k), W_jk the
largest of the other factors. :class:`AffinePremises` records the structure
(the model checks it against its memberships on the membership sample, so
the record is not trusted) and the certificate uses it to prove the rate
bound of a fuzzy Lyapunov function with interval arithmetic
(:mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.rate_proof`).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import Callable

import numpy as np

from ..exceptions import ParameterError
from .derivatives import gradient_enclosure
from .expressions import StateExpression
from .intervals import Interval

__all__ = ["AffinePremises", "PremiseStructure"]


class PremiseStructure:
    """What every record of the memberships' structure shares (:class:`AffinePremises`,
    :class:`~tsfuzzy.ts.grid_premises.GridPremises`): it gives the memberships, checked against the model's."""

    def memberships(self, X: np.ndarray) -> np.ndarray:  # pragma: no cover - each structure defines it
        raise NotImplementedError

    def check_against(self, memberships: Callable, X: np.ndarray, what: str = "the model's memberships") -> None:
        """Raise ParameterError unless this structure gives ``memberships`` at the rows of X (to 1e-9)."""
        got = np.asarray(memberships(X), dtype=float)
        want = self.memberships(X)
        if got.shape != want.shape or not np.allclose(got, want, rtol=0.0, atol=1e-9):
            err = np.inf if got.shape != want.shape else float(np.max(np.abs(got - want)))
            raise ParameterError(f"the premise structure recorded does not give {what}: they differ by {err:.3g} on "
                                 f"the membership sample ({X.shape[0]} points); build the model without it (its "
                                 "fuzzy Lyapunov certificates then stay conditional) or record the structure right")


@dataclass(frozen=True, eq=False)
class AffinePremises(PremiseStructure):
    """h_j(x) = prod_k w_k^(v_jk)(theta_k(x)) (module notes).

    Attributes
    ----------
    names : tuple of str
        The scheduling variables' names.
    functions : tuple of callable
        theta_k(x), written with numpy operations on ``x[..., s]`` (so that
        they run on intervals: :mod:`tsfuzzy.ts.derivatives`), or
        :class:`~tsfuzzy.ts.expressions.StateExpression` formulas (then the
        structure goes into a certificate file, and ``tsfuzzy verify`` proves
        the rate bound again from it).
    bounds : tuple of (lo, hi)
        The interval each theta_k is mapped from (lo < hi).
    vertices : tuple of tuple of int
        One (p,) vertex of 0s and 1s per rule, every corner of {0, 1}^p once
        (then sum_j h_j = prod_k (w_k + 1 - w_k) = 1 everywhere).
    """

    names: tuple
    functions: tuple
    bounds: tuple
    vertices: tuple

    def __post_init__(self):
        p = len(self.functions)
        if len(self.names) != p or len(self.bounds) != p:
            raise ParameterError(f"AffinePremises needs one name and one (lo, hi) per function ({p}); got "
                                 f"{len(self.names)} names and {len(self.bounds)} bounds")
        for name, (lo, hi) in zip(self.names, self.bounds):
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ParameterError(f"the bounds of {name!r} must be finite with lo < hi, got ({lo}, {hi})")
        for j, v in enumerate(self.vertices):
            if len(v) != p or any(b not in (0, 1) for b in v):
                raise ParameterError(f"vertex {j} must be {p} entries of 0 or 1, got {v!r}")
        if sorted(tuple(v) for v in self.vertices) != sorted(product((0, 1), repeat=p)):
            raise ParameterError(f"the vertices must be every one of the 2^{p} = {2 ** p} corners of {{0, 1}}^{p} "
                                 f"once (so that the memberships sum to 1 everywhere), got {list(self.vertices)}")
        for f in self.functions:
            if not callable(f):
                raise ParameterError(f"AffinePremises functions must be callables theta(x), got {f!r}")

    @property
    def n_rules(self) -> int:
        return len(self.vertices)

    @property
    def written(self) -> bool:
        """Is every theta_k a :class:`~tsfuzzy.ts.expressions.StateExpression` (so the structure can be written
        to a file and read back: :meth:`to_record`)?"""
        return all(isinstance(f, StateExpression) for f in self.functions)

    def to_record(self) -> dict:
        """The structure as plain data: names, each theta_k's formula (None for a Python callable), bounds,
        vertices (what a certificate file holds; :meth:`from_record` reads it back)."""
        return {"names": list(self.names),
                "expressions": [f.text if isinstance(f, StateExpression) else None for f in self.functions],
                "bounds": [[float(lo), float(hi)] for lo, hi in self.bounds],
                "vertices": [[int(b) for b in v] for v in self.vertices]}

    @classmethod
    def from_record(cls, record: dict, state_names) -> "AffinePremises":
        """The structure of a :meth:`to_record` dict whose every formula is given, over the states ``state_names``.

        Raises
        ------
        ParameterError
            A formula is missing (the structure was of Python callables) or not of the expression grammar.
        """
        texts = list(record["expressions"])
        missing = [str(n) for n, t in zip(record["names"], texts) if t is None]
        if missing:
            raise ParameterError(f"the scheduling variables {missing} were Python callables: no formula to read back")
        return cls(tuple(str(n) for n in record["names"]),
                   tuple(StateExpression(str(t), tuple(state_names)) for t in texts),
                   tuple((float(lo), float(hi)) for lo, hi in record["bounds"]),
                   tuple(tuple(int(b) for b in v) for v in record["vertices"]))

    def weights(self, X: np.ndarray) -> np.ndarray:
        """w_k^1(theta_k(x)) at the rows of X: (N, p)."""
        X = np.asarray(X, dtype=float)
        cols = []
        for f, (lo, hi) in zip(self.functions, self.bounds):
            th = np.broadcast_to(np.asarray(f(X), dtype=float), X.shape[:-1])
            cols.append(np.clip((th - lo) / (hi - lo), 0.0, 1.0))
        return np.stack(cols, -1) if cols else np.ones(X.shape[:-1] + (0,))

    def memberships(self, X: np.ndarray) -> np.ndarray:
        """h(x) at the rows of X: (N, r)."""
        W = self.weights(X)
        H = np.ones(W.shape[:-1] + (self.n_rules,))
        for j, v in enumerate(self.vertices):
            for k, b in enumerate(v):
                H[..., j] *= W[..., k] if b else 1.0 - W[..., k]
        return H

    # --- enclosures on a box, for the rate proof (tsfuzzy/certificates/families/fuzzy_lyapunov/rate_proof.py) ---
    def _weight_box(self, lo, hi) -> tuple[np.ndarray, np.ndarray, list]:
        """Per premise the interval of w_k over the box, and theta_k's gradient enclosure there."""
        p = len(self.functions)
        w_lo, w_hi, grads = np.zeros(p), np.zeros(p), []
        for k, (f, (tlo, thi)) in enumerate(zip(self.functions, self.bounds)):
            value, grad = gradient_enclosure(f, lo, hi)
            w_lo[k] = np.clip((value.lo - tlo) / (thi - tlo), 0.0, 1.0)
            w_hi[k] = np.clip((value.hi - tlo) / (thi - tlo), 0.0, 1.0)
            grads.append(grad)
        return w_lo, w_hi, grads

    def rate_bounds(self, lo, hi, flow: list, per_premise: bool = False) -> np.ndarray:
        """Per rule, an upper bound of |dh_j/dt| over the box [lo, hi] where x' lies in the intervals ``flow``
        (module notes); with ``per_premise``, of |dw_k/dt| per premise. Raises DomainError or
        NotEnclosableError where theta has no enclosure on the box."""
        w_lo, w_hi, grads = self._weight_box(lo, hi)
        p = len(self.functions)
        speed = np.zeros(p)
        for k, (grad, (tlo, thi)) in enumerate(zip(grads, self.bounds)):
            dtheta = Interval(0.0, 0.0)
            for g, x in zip(grad, flow):
                if g.lo != 0.0 or g.hi != 0.0:
                    dtheta = dtheta + g * x
            speed[k] = max(abs(dtheta.lo), abs(dtheta.hi)) / (thi - tlo) * (1 + 1e-12)
        if per_premise:  # |dw_k/dt| <= |theta_k'| / (hi_k - lo_k) (the clip only lowers it)
            return speed
        bound = np.zeros(self.n_rules)
        for j, v in enumerate(self.vertices):
            top = np.where(np.asarray(v) == 1, w_hi, 1.0 - w_lo)  # the largest value of each factor on the box
            for k in range(p):
                others = np.prod(np.delete(top, k)) if p > 1 else 1.0
                bound[j] += speed[k] * min(others, 1.0)
        return bound * (1 + 1e-12)

    def memberships_lower(self, lo, hi) -> np.ndarray:
        """Per rule, a lower bound of h_j over the box (products of the weights' lower ends)."""
        w_lo, w_hi, _ = self._weight_box(lo, hi)
        h_lo = np.array([np.prod(np.where(np.asarray(v) == 1, w_lo, 1.0 - w_hi)) for v in self.vertices])
        return h_lo * (1 - 1e-12)  # below the rounding of the products

    def point_rates(self, x: np.ndarray, xdot: np.ndarray, per_premise: bool = False) -> np.ndarray:
        """|dh_j/dt| (or |dw_k/dt|) at the point x moving at x', by the structure's formula (floats)."""
        p = len(self.functions)
        w = self.weights(x[None])[0]
        dw = np.zeros(p)
        for k, (f, (tlo, thi)) in enumerate(zip(self.functions, self.bounds)):
            value, grad = gradient_enclosure(f, x, x)
            theta = (value.lo + value.hi) / 2
            if tlo < theta < thi:  # the clip is inactive: w_k' = theta_k' / (hi - lo)
                dw[k] = sum((g.lo + g.hi) / 2 * xs for g, xs in zip(grad, xdot)) / (thi - tlo)
        if per_premise:
            return np.abs(dw)
        rates = np.zeros(self.n_rules)
        for j, v in enumerate(self.vertices):
            factors = np.where(np.asarray(v) == 1, w, 1.0 - w)
            signs = np.where(np.asarray(v) == 1, 1.0, -1.0)
            rates[j] = abs(sum(signs[k] * dw[k] * (np.prod(np.delete(factors, k)) if p > 1 else 1.0)
                               for k in range(p)))
        return rates

