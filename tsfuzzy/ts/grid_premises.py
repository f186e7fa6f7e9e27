"""Memberships of a local model on a grid: products of 1-D triangular memberships of states.

:func:`~tsfuzzy.local_model` with ``membership="triangular"`` puts a rule
at each point of the product grid of ``points`` and gives it

    h_j(x) = prod_d mu_(c_jd)(z_d),   z_d = x_(k_d) clipped to [g_d,0, g_d,last],

mu_c the triangle on the grid g_d that is 1 at g_d,c and 0 at its
neighbours (a shoulder at each end): the mu_c of one axis sum to 1, so the
h_j do. On each cell [g_c, g_(c+1)] a triangle is affine with slope
+-1 / (g_(c+1) - g_c), and 0 outside its two cells (and beyond the grid's
ends, where z is clipped), so over a box

    |dh_j/dt| <= sum_d s_jd(box) |z_d'| max_box prod_(e != d) mu_(c_je)(z_e),

s_jd the largest slope of mu_(c_jd) on the cells the box's range of z_d
meets (0 if none): the bound the rate proof of a fuzzy Lyapunov certificate
needs (:mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.rate_proof`), as
:class:`~tsfuzzy.ts.premises.AffinePremises` gives it for sector models.
Everything is numbers, so a certificate file holds it whole
(:meth:`GridPremises.to_record`).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
import numpy as np

from ..exceptions import ParameterError
from .premises import PremiseStructure

__all__ = ["GridPremises"]


def _triangles(z: np.ndarray, g: np.ndarray) -> np.ndarray:
    """mu_c(z) (..., len(g)) of the triangles on the sorted grid g (z clipped to its ends)."""
    z = np.clip(np.asarray(z, dtype=float), g[0], g[-1])
    if len(g) == 1:
        return np.ones(z.shape + (1,))
    out = np.zeros(z.shape + (len(g),))
    cell = np.clip(np.searchsorted(g, z, side="right") - 1, 0, len(g) - 2)
    t = (z - g[cell]) / (g[cell + 1] - g[cell])
    np.put_along_axis(out, cell[..., None], (1.0 - t)[..., None], axis=-1)
    np.put_along_axis(out, (cell + 1)[..., None], t[..., None], axis=-1)
    return out


@dataclass(frozen=True, eq=False)
class GridPremises(PremiseStructure):
    """h_j(x) = prod_d mu_(c_jd)(x_(k_d)) on a product grid (module notes).

    Attributes
    ----------
    states : tuple of int
        The state index k_d of each grid axis.
    names : tuple of str
        Their names.
    grids : tuple of ndarray
        Each axis's strictly increasing points.
    combos : tuple of tuple of int
        Per rule, its point's index on each axis (every point of the grid once).
    """

    states: tuple
    names: tuple
    grids: tuple
    combos: tuple

    def __post_init__(self):
        grids = tuple(np.asarray(g, dtype=float) for g in self.grids)
        if not (len(self.states) == len(self.names) == len(grids)) or not grids:
            raise ParameterError("GridPremises needs one state, name and grid per axis")
        for name, g in zip(self.names, grids):
            if g.ndim != 1 or len(g) == 0 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0):
                raise ParameterError(f"the grid of {name!r} must be finite and strictly increasing, got {g.tolist()}")
        combos = tuple(tuple(int(c) for c in combo) for combo in self.combos)
        if sorted(combos) != sorted(product(*[range(len(g)) for g in grids])):
            raise ParameterError("the rules must be every point of the product grid once")
        object.__setattr__(self, "grids", grids)
        object.__setattr__(self, "combos", combos)
        object.__setattr__(self, "states", tuple(int(k) for k in self.states))
        object.__setattr__(self, "names", tuple(str(n) for n in self.names))

    @property
    def n_rules(self) -> int:
        return len(self.combos)

    @property
    def written(self) -> bool:
        """A grid is numbers: always written whole into a file."""
        return True

    def to_record(self) -> dict:
        return {"kind": "grid", "names": list(self.names), "states": list(self.states),
                "grids": [g.tolist() for g in self.grids], "combos": [list(c) for c in self.combos]}

    @classmethod
    def from_record(cls, record: dict, state_names) -> "GridPremises":
        names = [str(n) for n in record["names"]]
        if [list(state_names)[int(k)] for k in record["states"]] != names:
            raise ParameterError(f"the grid's axes {names} are not the states {record['states']} of {list(state_names)}")
        return cls(tuple(record["states"]), tuple(names), tuple(record["grids"]), tuple(record["combos"]))

    def axis_memberships(self, X: np.ndarray) -> list[np.ndarray]:
        X = np.asarray(X, dtype=float)
        return [_triangles(X[..., k], g) for k, g in zip(self.states, self.grids)]

    def memberships(self, X: np.ndarray) -> np.ndarray:
        """h(x) at the rows of X: (..., r)."""
        per = self.axis_memberships(X)
        X = np.asarray(X, dtype=float)
        H = np.ones(X.shape[:-1] + (self.n_rules,))
        for j, combo in enumerate(self.combos):
            for d, c in enumerate(combo):
                H[..., j] *= per[d][..., c]
        return H

    # --- enclosures on a box, for the rate proof -----------------------------------------------------------
    def _axis_box(self, d: int, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per point c of axis d: the interval of mu_c over z in [lo, hi], and its largest slope there."""
        g = self.grids[d]
        a, b = np.clip(lo, g[0], g[-1]), np.clip(hi, g[0], g[-1])
        m = len(g)
        mu_lo, mu_hi, slope = np.zeros(m), np.zeros(m), np.zeros(m)
        ends = _triangles(np.array([a, b]), g)
        for c in range(m):
            mu_lo[c] = ends[:, c].min()  # a triangle is unimodal: its least on an interval is at an end,
            mu_hi[c] = 1.0 if a <= g[c] <= b else ends[:, c].max()  # its largest at its peak or an end
            for cell in (c - 1, c):  # the cells [g_cell, g_cell+1] where mu_c has a slope
                if 0 <= cell < m - 1 and a < g[cell + 1] and b > g[cell]:
                    slope[c] = max(slope[c], 1.0 / (g[cell + 1] - g[cell]))
        if b <= g[0] or a >= g[-1]:  # beyond an end z is clipped: mu constant
            slope[:] = 0.0
        return mu_lo, mu_hi, slope * (1 + 1e-12)

    def rate_bounds(self, lo, hi, flow: list, per_premise: bool = False) -> np.ndarray:
        """Per rule, an upper bound of |dh_j/dt| over the box where x' lies in the intervals ``flow``."""
        if per_premise:
            raise ParameterError("rate bounds per premise are for products of affine weights (AffinePremises)")
        axes = [self._axis_box(d, float(lo[k]), float(hi[k])) for d, k in enumerate(self.states)]
        speed = [max(abs(flow[k].lo), abs(flow[k].hi)) for k in self.states]
        bound = np.zeros(self.n_rules)
        for j, combo in enumerate(self.combos):
            top = [axes[d][1][c] for d, c in enumerate(combo)]
            for d, c in enumerate(combo):
                others = float(np.prod([t for e, t in enumerate(top) if e != d])) if len(top) > 1 else 1.0
                bound[j] += axes[d][2][c] * speed[d] * min(others, 1.0)
        return bound * (1 + 1e-12)

    def memberships_lower(self, lo, hi) -> np.ndarray:
        """Per rule, a lower bound of h_j over the box."""
        axes = [self._axis_box(d, float(lo[k]), float(hi[k])) for d, k in enumerate(self.states)]
        out = np.array([np.prod([axes[d][0][c] for d, c in enumerate(combo)]) for combo in self.combos])
        return out * (1 - 1e-12)

    def point_rates(self, x: np.ndarray, xdot: np.ndarray, per_premise: bool = False) -> np.ndarray:
        """|dh_j/dt| at x moving at x' (0 on an axis where z is at a grid point, a kink, or beyond an end)."""
        if per_premise:
            raise ParameterError("rate bounds per premise are for products of affine weights (AffinePremises)")
        per = [m[0] for m in self.axis_memberships(np.asarray(x, dtype=float)[None])]
        dmu = []
        for d, (k, g) in enumerate(zip(self.states, self.grids)):
            z, out = float(x[k]), np.zeros(len(g))
            if len(g) > 1 and g[0] < z < g[-1] and not np.any(z == g):
                cell = int(np.searchsorted(g, z, side="right") - 1)
                s = 1.0 / (g[cell + 1] - g[cell])
                out[cell], out[cell + 1] = -s * xdot[k], s * xdot[k]
            dmu.append(out)
        rates = np.zeros(self.n_rules)
        for j, combo in enumerate(self.combos):
            total = 0.0
            for d, c in enumerate(combo):
                others = float(np.prod([per[e][ce] for e, ce in enumerate(combo) if e != d]))
                total += dmu[d][c] * others
            rates[j] = abs(total)
        return rates
