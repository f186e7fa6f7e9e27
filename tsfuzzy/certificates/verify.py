"""The independent re-check of a solver's answer, in numpy, in the user's coordinates.

A matrix N is accepted as positive definite when, after a congruence by a
positive diagonal matrix S (which preserves definiteness), its smallest
eigenvalue exceeds the tolerance plus a bound on everything floating point
may have changed: ``error`` is an entrywise bound on |N_exact - N_computed|
(the rounding in forming N from the user's matrices), and
||S error S||_F bounds its effect on every eigenvalue (Weyl). S is N's own
diagonal^-1/2 (accurate for graded matrices) or a given scaling (for nearly
singular ones); either passing proves definiteness. LAPACK's own eigenvalue
error, about n eps ||S N S||, is far below the tolerances used. "verified"
in a :class:`~tsfuzzy.Certificate` means: every LMI passed this test.
"""

from __future__ import annotations

import numpy as np

__all__ = ["definiteness_margin", "check_negative", "project_psd"]


def definiteness_margin(N, congruence=None, error=None) -> float:
    """How surely N (its symmetric part) is positive definite; > 0 proves it.

    The larger of: lambda_min(S N S) - ||S error S||_F with S = diag(N)^-1/2
    (-inf if a diagonal entry is <= 0), and, when ``congruence`` t (a positive
    vector) is given, (lambda_min(T N T) - ||T error T||_F) / ||T N T|| with
    T = diag(t).
    """
    N = np.asarray(N, dtype=float)
    N = (N + N.T) / 2
    if not np.all(np.isfinite(N)):
        return -np.inf
    err = np.zeros_like(N) if error is None else np.asarray(error, dtype=float)
    d = np.diag(N)
    own = -np.inf
    if np.all(d > 0):
        s = 1.0 / np.sqrt(d)
        scale = s[:, None] * s[None, :]
        own = float(np.linalg.eigvalsh(N * scale).min() - np.linalg.norm(err * scale))
    if congruence is None:
        return own
    t = np.asarray(congruence, dtype=float)
    scale = t[:, None] * t[None, :]
    w = np.linalg.eigvalsh(N * scale)
    return max(own, float((w.min() - np.linalg.norm(err * scale)) / max(np.abs(w).max(), 1e-300)))


def check_negative(conditions, tolerance: float, congruence=None, errors=None):
    """For [(label, M)] that must be < 0: (all_pass, worst_margin, [(label, margin)]).

    ``errors``: one entrywise rounding bound per condition (see :func:`definiteness_margin`).
    """
    def cong(M):
        if congruence is None:
            return None
        size = np.shape(M)[0]
        reps = int(np.ceil(size / len(congruence)))
        return np.tile(congruence, reps)[:size] if size != len(congruence) else congruence

    errors = errors if errors is not None else [None] * len(conditions)
    rows = [(label, definiteness_margin(-np.asarray(M, dtype=float), cong(M), err))
            for (label, M), err in zip(conditions, errors)]
    worst = min(m for _, m in rows) if rows else np.inf
    return worst >= tolerance, worst, rows


def project_psd(Y) -> np.ndarray:
    """A PSD matrix next to Y, for slacks that must be >= 0.

    Negative eigenvalues are set to zero, then 4 n eps ||Y|| I is added, so
    that the stored matrix is PSD in exact arithmetic despite the rounding of
    the reconstruction (the conditions are then checked with this matrix).
    """
    Y = (np.asarray(Y, dtype=float) + np.asarray(Y, dtype=float).T) / 2
    w, V = np.linalg.eigh(Y)
    Yp = (V * np.maximum(w, 0.0)) @ V.T
    Yp = (Yp + Yp.T) / 2
    n = Y.shape[0]
    return Yp + 4 * n * np.finfo(float).eps * max(float(np.abs(w).max()), 1e-300) * np.eye(n)
