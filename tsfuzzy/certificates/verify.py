"""The independent re-check of a solver's answer, in numpy, in the user's coordinates.

A matrix N is accepted as positive definite when its diagonal is positive and
the smallest eigenvalue of D^-1/2 N D^-1/2 (D = diag N) is at least the
tolerance. The congruence by a positive diagonal matrix preserves
definiteness, the equilibrated matrix has a unit diagonal (so LAPACK's
absolute eigenvalue error, about n eps, is far below any tolerance used),
and D comes from N itself, not from the solver's scaling. "verified" in a
:class:`~tsfuzzy.Certificate` means: every LMI passed this test.
"""

from __future__ import annotations

import numpy as np

__all__ = ["definiteness_margin", "check_negative", "project_psd"]


def definiteness_margin(N, congruence=None) -> float:
    """How surely N (its symmetric part) is positive definite; > 0 proves it.

    The larger of: lambda_min of N equilibrated by its own diagonal (-inf if a
    diagonal entry is <= 0), and, when ``congruence`` t (a positive vector) is
    given, lambda_min(T N T) / ||T N T|| with T = diag(t). Both are congruences
    by positive diagonal matrices, which preserve definiteness; the first is
    accurate for graded matrices, the second near singular ones.
    """
    N = np.asarray(N, dtype=float)
    N = (N + N.T) / 2
    if not np.all(np.isfinite(N)):
        return -np.inf
    d = np.diag(N)
    own = -np.inf
    if np.all(d > 0):
        s = 1.0 / np.sqrt(d)
        own = float(np.linalg.eigvalsh(N * s[:, None] * s[None, :]).min())
    if congruence is None:
        return own
    t = np.asarray(congruence, dtype=float)
    S = N * t[:, None] * t[None, :]
    w = np.linalg.eigvalsh(S)
    return max(own, float(w.min() / max(np.abs(w).max(), 1e-300)))


def check_negative(conditions, tolerance: float, congruence=None):
    """For [(label, M)] that must be < 0: (all_pass, worst_margin, [(label, margin)])."""
    def cong(M):
        if congruence is None:
            return None
        size = np.shape(M)[0]
        reps = int(np.ceil(size / len(congruence)))
        return np.tile(congruence, reps)[:size] if size != len(congruence) else congruence

    rows = [(label, definiteness_margin(-np.asarray(M, dtype=float), cong(M))) for label, M in conditions]
    worst = min(m for _, m in rows) if rows else np.inf
    return worst >= tolerance, worst, rows


def project_psd(Y) -> np.ndarray:
    """The nearest PSD matrix (negative eigenvalues set to zero): slacks that must be >= 0."""
    Y = (np.asarray(Y, dtype=float) + np.asarray(Y, dtype=float).T) / 2
    w, V = np.linalg.eigh(Y)
    return (V * np.maximum(w, 0.0)) @ V.T
