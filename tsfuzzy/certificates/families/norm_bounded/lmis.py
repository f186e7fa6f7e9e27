"""The LMIs of PDC quadratic stability under norm-bounded uncertainty, written once for cvxpy and numpy.

The plant is x' = sum_i h_i ((A_i + H F(t) E) x + B_i u), with H (n x p), E (q x n)
known and F(t) (p x q) unknown with ||F(t)|| <= 1 at every t (Tanaka & Wang 2001,
ch. 5; Boyd et al. 1994, sec. 5.1). Under u = -sum_j h_j K_j x, V = x^T P x
decreases at rate 2 alpha for every such F when

    sum_ij h_i h_j He(P G_ij) + 2 alpha P + eps E^T E + eps^-1 P H H^T P < 0,   G_ij = A_i - B_i K_j,

for some eps > 0 (the S-procedure, lossless for one block F:
2 x^T P H F E x <= eps^-1 |H^T P x|^2 + eps |E x|^2, with equality for the worst
F). With sum_ij h_i h_j = 1 the constant terms enter every pair, and the Schur
complement of -eps I gives the blocks

    U_ij = [[He(P G_ij) + 2 alpha P + eps E^T E,   P H   ],
            [H^T P,                                -eps I]],                       (analysis)

whose double sum sum_ij h_i h_j U_ij < 0 is relaxed as in Wang, Tanaka &
Griffin (1996): U_ii < 0 and U_ij + U_ji < 0 for the pairs that fire
together (the constant blocks sum with weights summing to one, so the
relaxation is the usual one). Synthesis: X = P^-1, M_j = K_j X, delta = 1 / eps,
and the congruence by X gives

    S_ij = [[He(A_i X - B_i M_j) + 2 alpha X + delta H H^T,   X E^T    ],
            [E X,                                             -delta I]],           (synthesis)

each equivalent (Schur, congruence) to the analysis condition at
P = X^-1, eps = 1 / delta. Every answer is re-checked in the analysis form,
in numpy, from (A_i, B_i, K_j, H, E, P, eps) (:func:`analysis_conditions`).

References
----------
K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001,
ch. 5 (robust fuzzy control). S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan,
Linear Matrix Inequalities in System and Control Theory, SIAM 1994, sec. 5.1.
H. O. Wang, K. Tanaka, M. F. Griffin, IEEE TFS 4(1), 1996.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

__all__ = ["analysis_blocks", "synthesis_blocks", "wtg_conditions", "REFERENCE"]

REFERENCE = ("Tanaka & Wang 2001, ch. 5 (norm-bounded uncertainty, S-procedure); Boyd et al. 1994, sec. 5.1; "
             "pairs relaxed as in Wang, Tanaka & Griffin 1996")


def analysis_blocks(A, B, K, H, E, P, eps, alpha: float, bmat: Callable, T: Callable, gain_index: Callable):
    """U(i, j) of the analysis form (module notes); ``gain_index(j)`` the gain rule j's law uses."""
    p = H.shape[1]

    def U(i, j):
        G = A[i] - B[i] @ K[gain_index(j)]
        top = T(G) @ P + P @ G + 2.0 * alpha * P + eps * (E.T @ E)
        return bmat([[top, P @ H], [T(H) @ P, -eps * np.eye(p)]])

    return U


def synthesis_blocks(A, B, M, H, E, X, delta, alpha: float, bmat: Callable, T: Callable, gain_index: Callable):
    """S(i, j) of the synthesis form (module notes)."""
    q = E.shape[0]

    def S(i, j):
        AX = A[i] @ X - B[i] @ M[gain_index(j)]
        top = AX + T(AX) + 2.0 * alpha * X + delta * (H @ H.T)
        return bmat([[top, X @ E.T], [E @ X, -delta * np.eye(q)]])

    return S


def wtg_conditions(U: Callable[[int, int], Any], r: int, pairs) -> list[tuple[str, Any]]:
    """[(label, matrix < 0)]: U_ii and U_ij + U_ji for the pairs that fire together (Wang, Tanaka & Griffin 1996)."""
    out = [(f"U_{i + 1}{i + 1}", U(i, i)) for i in range(r)]
    out += [(f"U_{i + 1}{j + 1} + U_{j + 1}{i + 1}", U(i, j) + U(j, i)) for i, j in pairs]
    return out
