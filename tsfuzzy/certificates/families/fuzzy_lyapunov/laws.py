"""The feedback laws a fuzzy Lyapunov certificate is made for: the closed loop's velocity, exact and enclosed.

Two laws:

- PDC, u = -sum_j h_j K_j x, given as the gain stack K (rules or 1, m, n);
- non-PDC, u = -F(h) X(h)^-1 x with F(h) = sum_j h_j F_j and X(h) = sum_k h_k X_k > 0
  (Guerra & Vermeiren 2004; in continuous time Guerra, Bernal, Guelton & Labiod 2012):
  :class:`NonPDCLaw`.

The rate of the memberships along the loop needs its velocity x' at points
(:func:`loop_velocity`, for the sample of the level set and for the rate
proof's point tests) and an interval holding x' for every point of a box
(:func:`flow_enclosure`, for the proof). For the PDC law x' = sum_ij h_i h_j
(A_i - B_i K_j) x lies in the hull of the G_ij x, linear forms, enclosed
exactly. For the non-PDC law x' = sum_i h_i (A_i x + B_i u), and u is bounded
on the level set Omega_c = {x^T X(h)^-1 x <= c}: with z = X(h)^-1 x,

    |u_s| = |F_s(h) z| <= sqrt(F_s(h) X(h)^-1 F_s(h)^T) sqrt(x^T X(h)^-1 x) <= sqrt(c max_j F_sj X_j^-1 F_sj^T),

by Cauchy-Schwarz in the X(h) inner product and the joint convexity of the
matrix-fractional function (F, X) -> F X^-1 F^T (Boyd & Vandenberghe 2004,
sec. 3.1.7), so x' lies in the hull over i of A_i x + B_i u with u in that
box: again linear forms, enclosed exactly (a box bound, coarser than the
law, but sound everywhere in Omega_c).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ...core.verify import EPS

__all__ = ["NonPDCLaw", "loop_velocity", "flow_enclosure", "hull_flow"]



@dataclass(frozen=True, eq=False)
class NonPDCLaw:
    """u = -F(h) X(h)^-1 x (module notes): ``F`` (r, m, n), ``X`` (r, n, n), each X_k symmetric positive definite."""

    F: np.ndarray
    X: np.ndarray

    def inputs(self, H: np.ndarray, X: np.ndarray) -> np.ndarray:
        """u at the rows of X (N, n) with memberships H (N, r)."""
        Xh = np.einsum("Nk,kab->Nab", H, self.X)
        z = np.linalg.solve(Xh, X[..., None])[..., 0]
        return -np.einsum("Nj,jmn,Nn->Nm", H, self.F, z)

    def vertex_gains(self) -> np.ndarray:
        """K_j = F_j X_j^-1: the law at h = e_j (between the rules it is not their PDC interpolation)."""
        return np.array([np.linalg.solve(Xk.T, Fk.T).T for Fk, Xk in zip(self.F, self.X)])

    def input_reach(self, level: float) -> np.ndarray:
        """Per input, sqrt(level max_j F_sj X_j^-1 F_sj^T): the bound of |u_s| on {x^T X(h)^-1 x <= level}
        (module notes), as computed."""
        worst = np.zeros(self.F.shape[1])
        for Fk, Xk in zip(self.F, self.X):
            worst = np.maximum(worst, np.einsum("sn,sn->s", Fk, np.linalg.solve(Xk, Fk.T).T))
        return np.sqrt(max(level, 0.0) * np.maximum(worst, 0.0))

    def input_bound(self, level: float) -> np.ndarray:
        """:meth:`input_reach` padded for the rounding of the solves (for the rate proof's enclosure)."""
        cond = max(float(np.linalg.cond(Xk)) for Xk in self.X)
        return self.input_reach(level) * (1 + 64 * self.X.shape[1] * cond * EPS) + 1e-300


def loop_velocity(ts, law, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(h(X), x') at the rows of X (N, n) along the TS closed loop with ``law``: a PDC gain stack K
    (rules or 1, m, n), u = -sum_j h_j K_j x, or a :class:`NonPDCLaw`."""
    h = ts.memberships(X)
    if isinstance(law, NonPDCLaw):
        return h, ts.dynamics(X, law.inputs(h, X))
    K = np.asarray(law, dtype=float)
    Kx = np.einsum("jmn,Nn->Njm", K, X)  # (N, rules or 1, m)
    u = -(np.einsum("Nj,Njm->Nm", h, Kx) if K.shape[0] > 1 else Kx[:, 0, :])
    return h, ts.dynamics(X, u)


def hull_flow(G: tuple[np.ndarray, np.ndarray], lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per state, an interval holding (G y)_s for every exact G of the stack ``G = (G, |terms of G|)`` and y of
    the box [lo, hi]: the computed G's centre-radius form, padded outwards by the rounding of forming G and of
    the products."""
    Gs, Gmag = G
    c, r = (lo + hi) / 2, (hi - lo) / 2
    mid = Gs @ c
    rad = np.abs(Gs) @ r
    m = Gs.shape[1] + Gs.shape[2]
    pad = 8 * (m + 4) * EPS * (Gmag @ (np.abs(c) + r)) + 1e-300
    return (mid - rad - pad).min(axis=0), (mid + rad + pad).max(axis=0)


def flow_enclosure(ts, law, level: float) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """(lo, hi) -> per state an interval holding x' on the box, for every point of Omega_c (module notes)."""
    A, B = np.asarray(ts.As, dtype=float), np.asarray(ts.Bs, dtype=float)
    if isinstance(law, NonPDCLaw):
        G = (np.concatenate([A, B], axis=2), np.abs(np.concatenate([A, B], axis=2)))
        ub = law.input_bound(level)

        def enclose(lo, hi):
            return hull_flow(G, np.concatenate([lo, -ub]), np.concatenate([hi, ub]))

        return enclose
    K = np.asarray(law, dtype=float)
    pairs = [(i, j) for i in range(A.shape[0]) for j in range(K.shape[0])]
    Gpdc = (np.array([A[i] - B[i] @ K[j] for i, j in pairs]),
            np.array([np.abs(A[i]) + np.abs(B[i]) @ np.abs(K[j]) for i, j in pairs]))
    return lambda lo, hi: hull_flow(Gpdc, lo, hi)
