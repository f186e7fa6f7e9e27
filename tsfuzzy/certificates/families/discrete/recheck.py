"""The numpy side of :mod:`tsfuzzy.certificates.families.discrete.discrete`: the discrete-time LMIs rebuilt and tested.

Used by the solve's re-check and by ``tsfuzzy verify``
(:func:`tsfuzzy.certificates.families.discrete.file_rows.discrete_file_rows`): every
matrix comes from (A_i, B_i, K_j, P, Q, sigma) in the user's coordinates, with
an entrywise bound of the rounding made in forming it, and is tested with
:func:`~tsfuzzy.certificates.core.verify.check_negative`.
"""

from __future__ import annotations

import numpy as np

from ...core.verify import check_negative
from ...core.verify import EPS

__all__ = ["discrete_conditions", "recheck_discrete"]



def discrete_conditions(As, Bs, K, P, Q, sigma: float, pairs, s: int, common: bool):
    """The matrices that must be positive definite, [(label, N, rounding bound)], in numpy.

    Parameters
    ----------
    As, Bs : ndarray
        (r, n, n), (r, n, m) discrete-time rules.
    K : ndarray
        (r, m, n) or (1, m, n) gains (u = -K x).
    P, Q : ndarray
        The Lyapunov matrix and the relaxation's slack (zeros for "wtg1996").
    sigma : float
        Contraction bound per step (1 for plain stability).
    pairs : sequence of (i, j)
        Pairs i < j that fire together (empty for a common gain).
    s : int
        The largest number of rules firing at once.
    common : bool
        One gain for every rule: only the vertex conditions (convexity covers the rest).
    """
    r, n = As.shape[0], As.shape[1]
    c = (4 * n + 2 * Bs.shape[2] + 8) * EPS  # generous bound of the relative rounding of each product
    gain = (lambda j: K[0]) if K.shape[0] == 1 else (lambda j: K[j])
    absP = np.abs(P)

    def block(G, absG, top, top_err, label):
        GP = G.T @ P
        N = np.block([[top, GP], [GP.T, P]])
        e_gp = c * (absG.T @ absP)
        err = np.block([[top_err, e_gp], [e_gp.T, np.zeros((n, n))]])
        return label, N, err

    out = []
    base = sigma ** 2 * P
    for i in range(r):
        Ki = gain(i)
        G = As[i] - Bs[i] @ Ki
        absG = np.abs(As[i]) + np.abs(Bs[i]) @ np.abs(Ki)
        top = base - (s - 1) * Q if not common else base
        top_err = c * (sigma ** 2 * absP + (s - 1) * np.abs(Q))
        out.append(block(G, absG, top, top_err, f"rule {i + 1}: [[sigma^2 P - (s-1) Q, G_ii^T P], [P G_ii, P]] > 0"))
    for i, j in pairs:
        H = (As[i] - Bs[i] @ gain(j) + As[j] - Bs[j] @ gain(i)) / 2
        absH = (np.abs(As[i]) + np.abs(Bs[i]) @ np.abs(gain(j)) + np.abs(As[j]) + np.abs(Bs[j]) @ np.abs(gain(i)))
        out.append(block(H, absH, base + Q, c * (sigma ** 2 * absP + np.abs(Q)),
                         f"pair ({i + 1}, {j + 1}): [[sigma^2 P + Q, H_ij^T P], [P H_ij, P]] > 0"))
    return out


def _input_conditions(K, P, level: float, mu: float):
    """|K_j x| <= mu on {x^T P x <= level}: mu^2 P / level - K_j^T K_j > 0, one per gain."""
    out = []
    n = P.shape[0]
    for j, Kj in enumerate(K):
        N = mu ** 2 * P / level - Kj.T @ Kj
        err = (2 * n + 8) * EPS * (mu ** 2 * np.abs(P) / level + np.abs(Kj).T @ np.abs(Kj))
        out.append((f"input bound, gain {j + 1}: mu^2 P / (x0^T P x0) - K_j^T K_j > 0", N, err))
    return out


def recheck_discrete(As, Bs, K, P, Q, sigma: float, pairs, s: int, common: bool, tolerance: float, *,
                     mu: float | None = None, level: float | None = None, state_scale=None):
    """Every discrete-time LMI in numpy, user coordinates: (passed, worst margin, [(label, margin)]).

    The matrices of :func:`discrete_conditions` (and, with ``mu`` and
    ``level``, the input bound's), each tested for definiteness with its
    rounding bound; ``state_scale`` (the solve's positive diagonal D) is the
    congruence tried besides each matrix's own diagonal. Used by the solve and
    by the re-check of a certificate file.
    """
    conds = discrete_conditions(As, Bs, K, P, Q, sigma, pairs, s, common)
    if mu is not None and level is not None:
        conds += _input_conditions(K, P, level, mu)
    cong = None if state_scale is None else np.asarray(state_scale, dtype=float)
    return check_negative([(lab, -N) for lab, N, _ in conds], tolerance, congruence=cong,
                          errors=[e for _, _, e in conds])
