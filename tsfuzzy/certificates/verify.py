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


def definiteness_margin(N) -> float:
    """lambda_min of the diagonally equilibrated symmetric part of N (-inf if a diagonal entry is <= 0)."""
    N = np.asarray(N, dtype=float)
    N = (N + N.T) / 2
    d = np.diag(N)
    if not np.all(np.isfinite(N)) or np.any(d <= 0):
        return -np.inf
    s = 1.0 / np.sqrt(d)
    return float(np.linalg.eigvalsh(N * s[:, None] * s[None, :]).min())


def check_negative(conditions, tolerance: float):
    """For [(label, M)] that must be < 0: (all_pass, worst_margin, [(label, margin)])."""
    rows = [(label, definiteness_margin(-np.asarray(M, dtype=float))) for label, M in conditions]
    worst = min(m for _, m in rows) if rows else np.inf
    return worst >= tolerance, worst, rows


def project_psd(Y) -> np.ndarray:
    """The nearest PSD matrix (negative eigenvalues set to zero): slacks that must be >= 0."""
    Y = (np.asarray(Y, dtype=float) + np.asarray(Y, dtype=float).T) / 2
    w, V = np.linalg.eigh(Y)
    return (V * np.maximum(w, 0.0)) @ V.T
