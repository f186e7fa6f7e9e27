"""The non-PDC law of a TS model: u = -F(h) X(h)^-1 (x - x_ref), F(h) = sum_j h_j F_j, X(h) = sum_k h_k X_k."""

from __future__ import annotations

import numpy as np

from ..exceptions import ShapeError
from .base import Controller, StateFeedback

__all__ = ["NonPDC"]


class NonPDC(StateFeedback):
    """u = -F(h(x)) X(h(x))^-1 (x - x_ref(r)) (Guerra & Vermeiren 2004), as ``tsf.synthesize(...,
    lyapunov="fuzzy", law="non-pdc")`` designs it (``Design.law``).

    Between the rules the gain F(h) X(h)^-1 is not the PDC interpolation of the vertex gains
    F_j X_j^-1: it is a rational function of the memberships, evaluated at the plant state x.

    Parameters
    ----------
    ts : TSModel
    F : array_like
        (r, m, n), or (m, n) / (1, m, n) for one F in all.
    X : array_like
        (r, n, n), each symmetric positive definite.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
    ...     memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
    >>> law = tsf.NonPDC(ts, [[[1.0, 0.0]], [[2.0, 0.0]]], [np.eye(2), 2 * np.eye(2)])
    >>> law.gain_at(np.array([0.5, 0.5]))   # (0.5 F_1 + 0.5 F_2) (0.5 X_1 + 0.5 X_2)^-1
    array([[1., 0.]])
    """

    def __init__(self, ts, F, X):
        F = np.asarray(F, dtype=float)
        X = np.asarray(X, dtype=float)
        r, n, m = ts.n_rules, ts.n_states, ts.n_inputs
        F = F[None] if F.ndim == 2 else F
        if F.shape[1:] != (m, n) or F.shape[0] not in (1, r):
            raise ShapeError(f"F must have shape ({r}, {m}, {n}) or ({m}, {n}), found {F.shape}")
        if X.shape != (r, n, n):
            raise ShapeError(f"X must have shape ({r}, {n}, {n}), found {X.shape}")
        if not (np.all(np.isfinite(F)) and np.all(np.isfinite(X))):
            raise ShapeError("F or X contain NaN or inf")
        if not np.allclose(X, np.swapaxes(X, 1, 2), rtol=1e-12, atol=0.0) or \
                not all(np.linalg.eigvalsh(Xk)[0] > 0 for Xk in X):
            raise ShapeError("each X_k must be symmetric positive definite (X(h) is inverted)")
        if r > 1 and not ts.has_memberships:
            raise ShapeError("the non-PDC law evaluates the memberships: the TS model has none (a polytope)")
        self.ts = ts
        self.F = np.repeat(F, r, axis=0) if F.shape[0] == 1 else F
        self.X = X

    def bind(self, plant):
        if tuple(plant.state_names) != tuple(self.ts.state_names):
            raise ShapeError(f"the TS model's states {self.ts.state_names} are not the plant's {plant.state_names}")
        return Controller.bind(self, plant)

    def gain_at(self, x) -> np.ndarray:
        """F(h) X(h)^-1 at the state x (n,) or states (..., n)."""
        h = self.ts.memberships(np.asarray(x, dtype=float))
        Fh = np.einsum("...j,jmn->...mn", h, self.F)
        Xh = np.einsum("...k,kab->...ab", h, self.X)
        return np.swapaxes(np.linalg.solve(np.swapaxes(Xh, -1, -2), np.swapaxes(Fh, -1, -2)), -1, -2)

    def output(self, t, x, xc, ref):
        e = self.error(x, ref[0])
        h = self.ts.memberships(np.asarray(x, dtype=float))
        Xh = np.einsum("...k,kab->...ab", h, self.X)
        z = np.linalg.solve(Xh, e[..., None])[..., 0]
        return -np.einsum("...j,jmn,...n->...m", h, self.F, z)
