"""The re-check of the PDC conditions in the synthesis coordinates: a congruence by T = P^-1 (as computed).

The analysis condition of a synthesized point, N_ij = G_ij^T P + P G_ij
(+ 2 alpha P), is negative definite exactly when T^T N_ij T is, for any
nonsingular T. With T = P^-1 this is the synthesis matrix
He(A_i X - B_i K_j X) the solver worked with, whose margin is the solver's
own. N_ij itself can be graded beyond what a diagonal congruence repairs:
system 119 of ``benchmarks/false_negatives.py`` (a polytope barely
stabilizable by one common gain, ||K|| = 4.4e3, cond P = 1.6e3) has
analysis matrices with eigenvalues from -1e-3 to -2e7, a margin relative to
their diagonal of 2.5e-10 (below the tolerance 1e-9), and 1.4e-4 after the
congruence by T. The diagonal congruences of
:func:`~tsfuzzy.certificates.core.verify.definiteness_margin` cannot see this
when P's eigenvectors are not the axes.

Why it proves what the certificate states (P and K as stored, nothing else):

* T is any floating-point matrix, used as it is (its accuracy as an inverse
  does not matter). If T^T N T < 0 then T is nonsingular (T v = 0 with
  v != 0 would give v^T T^T N T v = 0), hence N < 0 by Sylvester's law of
  inertia. Nothing about T needs checking.
* Rounding: the re-check forms N_c with |N - N_c| <= E entrywise (the bound
  of :func:`~tsfuzzy.certificates.families.pdc.formulation.recheck`). Here
  Y_c = fl(fl(T^T N_c) T) is formed; with g = gamma_k (k the size, the
  inner dimension of each product, Higham, "Accuracy and Stability of
  Numerical Algorithms", 2002, sec. 3.5),
  |T^T N T - Y_c| <= |T|^T E |T| + g (|fl(T^T N_c)| |T| + |T|^T |N_c| |T|)
  =: F, which is doubled here for the rounding of F itself (nonnegative
  sums) and because g is taken as 2 k eps > k u / (1 - k u).
* F enters :func:`~tsfuzzy.certificates.core.verify.definiteness_margins`
  (Weyl's inequality after the equilibration by the diagonal of Y_c), with
  the same tolerance as every other condition.

A condition of size k n (a relaxation's block matrix) is taken with
T kron I; with a disturbance (size k (n + q)), with blockdiag(T, I_q) per
block, the block layout of :func:`~tsfuzzy.certificates.families.pdc.formulation.blocks`.
"""

from __future__ import annotations

import numpy as np

from .verify import definiteness_margins

__all__ = ["synthesis_congruence_margins"]


def _block_congruence(T: np.ndarray, q: int, size: int) -> np.ndarray | None:
    """kron(I, blockdiag(T, I_q)) of the given size, or None when the size is not a multiple of the block."""
    n = T.shape[0]
    unit = n + q
    if size % unit:
        return None
    one = np.eye(unit)
    one[:n, :n] = T
    return np.kron(np.eye(size // unit), one)


def synthesis_congruence_margins(conditions, errors, P, q: int = 0) -> np.ndarray:
    """Margins of every condition (each must be < 0) after the congruence by T = fl(P^-1) per block.

    Parameters
    ----------
    conditions : list of (label, ndarray)
        The computed conditions N_c, each of size k (n + q), that must be negative definite.
    errors : list of ndarray
        One entrywise bound E >= |N - N_c| per condition.
    P : ndarray, shape (n, n)
        The Lyapunov matrix (T is its inverse, as numpy computes it).
    q : int
        The disturbance dimension (0: none).

    Returns
    -------
    ndarray
        One margin per condition, as :func:`~tsfuzzy.certificates.core.verify.definiteness_margin`
        (> tolerance proves N < 0); -inf where the congruence does not apply (a size that is not a
        multiple of n + q, a P numpy cannot invert, a non-finite entry).

    Notes
    -----
    See the module docstring for why a margin here proves N_c's exact
    counterpart negative definite.

    Examples
    --------
    >>> import numpy as np
    >>> P = np.diag([1.0, 1e4])
    >>> N = -P @ np.array([[2.0, 1.0], [1.0, 2.0]]) @ P  # negative definite, graded
    >>> bool(synthesis_congruence_margins([("N", N)], [np.zeros((2, 2))], P)[0] > 0.4)
    True
    """
    out = np.full(len(conditions), -np.inf)
    try:
        T = np.linalg.inv(np.asarray(P, dtype=float))
    except np.linalg.LinAlgError:
        return out
    if not np.all(np.isfinite(T)):
        return out
    eps = np.finfo(float).eps
    for k, ((_, N), E) in enumerate(zip(conditions, errors)):
        N = np.asarray(N, dtype=float)
        Tb = _block_congruence(T, q, N.shape[0])
        if Tb is None or not np.all(np.isfinite(N)):
            continue
        aT, aN = np.abs(Tb), np.abs(N)
        W = Tb.T @ N
        Y = W @ Tb
        g = 2.0 * N.shape[0] * eps
        E = np.broadcast_to(np.asarray(E, dtype=float), N.shape)
        F = 2.0 * (aT.T @ E @ aT + g * (np.abs(W) @ aT + aT.T @ aN @ aT))
        out[k] = definiteness_margins(-Y[None], None, F[None])[0]
    return out
