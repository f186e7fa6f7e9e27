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
in a :class:`~tsfuzzy.Certificate` means: every LMI passed this test (a PDC
condition may pass it after a full congruence by T = P^-1 instead of a
diagonal one: :mod:`tsfuzzy.certificates.core.congruence`, with its own proof and
rounding bound).
"""

from __future__ import annotations

import numpy as np

__all__ = ["EPS", "definiteness_margin", "definiteness_margins", "check_negative", "project_psd", "rounding_error"]

#: the unit roundoff of float64 doubled (machine epsilon), the unit of every rounding bound of the re-check
EPS = float(np.finfo(float).eps)


def rounding_error(magnitude, size: int | None = None) -> np.ndarray:
    """The entrywise rounding bound 32 (size + 10) eps |M| the re-check allows a matrix formed from the file.

    ``magnitude`` is |M| (or a sum of the magnitudes of its terms, which bounds what forming M rounded);
    ``size`` defaults to M's order. The factor covers, with room to spare, every sum and product of up to
    ``size`` terms in any order (and the symmetrization); a stored matrix such as P gets it too, so that
    no definiteness row rests on the tolerance alone (the tolerance may be as small as the schema allows).
    """
    M = np.abs(np.asarray(magnitude, dtype=float))
    n = M.shape[-1] if size is None else int(size)
    return 32 * (n + 10) * EPS * M


def definiteness_margin(N, congruence=None, error=None) -> float:
    """How surely N (its symmetric part) is positive definite; > 0 proves it.

    The larger of: lambda_min(S N S) - ||S error S||_F with S = diag(N)^-1/2
    (-inf if a diagonal entry is <= 0), and, when ``congruence`` t (a positive
    vector) is given, (lambda_min(T N T) - ||T error T||_F) / ||T N T|| with
    T = diag(t).
    """
    N = np.asarray(N, dtype=float)
    err = None if error is None else np.asarray(error, dtype=float)[None]
    return float(definiteness_margins(N[None], congruence, err)[0])


def definiteness_margins(Ns, congruence=None, errors=None) -> np.ndarray:
    """:func:`definiteness_margin` of each matrix of a stack (k, s, s), with one LAPACK call per test.

    ``congruence`` (s,) is shared by the stack; ``errors`` is None or a stack
    like ``Ns`` (one entrywise rounding bound per matrix). Each entry of the
    result is exactly what :func:`definiteness_margin` gives for that matrix.
    """
    Ns = np.asarray(Ns, dtype=float)
    Ns = (Ns + np.swapaxes(Ns, -1, -2)) / 2
    k = Ns.shape[0]
    out = np.full(k, -np.inf)
    if k == 0:
        return out
    finite = np.all(np.isfinite(Ns), axis=(-2, -1))
    err = np.zeros_like(Ns) if errors is None else np.broadcast_to(np.asarray(errors, dtype=float), Ns.shape)
    eye = np.eye(Ns.shape[-1])
    N = np.where(finite[:, None, None], Ns, eye)  # a non-finite matrix gets -inf; the stand-in keeps LAPACK quiet
    d = np.diagonal(N, axis1=-2, axis2=-1)
    positive = finite & np.all(d > 0, axis=-1)
    s = 1.0 / np.sqrt(np.where(positive[:, None], d, 1.0))
    scale = s[:, :, None] * s[:, None, :]
    own = np.linalg.eigvalsh(N * scale).min(axis=-1) - np.linalg.norm(err * scale, axis=(-2, -1))
    own = np.where(positive, own, -np.inf)
    if congruence is not None:
        t = np.asarray(congruence, dtype=float)
        tscale = t[:, None] * t[None, :]
        w = np.linalg.eigvalsh(N * tscale)
        other = (w.min(axis=-1) - np.linalg.norm(err * tscale, axis=(-2, -1))) / np.maximum(
            np.abs(w).max(axis=-1), 1e-300)
        own = np.maximum(own, other)
    return np.where(finite, own, out)


def _square(error, size: int) -> np.ndarray:
    e = np.asarray(error, dtype=float)
    return e if e.shape == (size, size) else np.broadcast_to(e, (size, size))


def check_negative(conditions, tolerance: float, congruence=None, errors=None):
    """For [(label, M)] that must be < 0: (all_pass, worst_margin, [(label, margin)]).

    ``errors``: one entrywise rounding bound per condition (see
    :func:`definiteness_margin`). The conditions of one size are tested
    together (:func:`definiteness_margins`); each margin is the one
    :func:`definiteness_margin` gives.
    """
    def cong(size):
        if congruence is None:
            return None
        reps = int(np.ceil(size / len(congruence)))
        return np.tile(congruence, reps)[:size] if size != len(congruence) else congruence

    errors = errors if errors is not None else [None] * len(conditions)
    mats = [-np.asarray(M, dtype=float) for _, M in conditions]
    margins = np.empty(len(mats))
    by_size: dict[int, list[int]] = {}
    for k, M in enumerate(mats):
        by_size.setdefault(M.shape[0], []).append(k)
    for size, idx in by_size.items():
        errs = None
        if any(errors[k] is not None for k in idx):
            errs = np.stack([np.zeros((size, size)) if errors[k] is None else _square(errors[k], size) for k in idx])
        margins[idx] = definiteness_margins(np.stack([mats[k] for k in idx]), cong(size), errs)
    rows = [(label, float(m)) for (label, _), m in zip(conditions, margins)]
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
