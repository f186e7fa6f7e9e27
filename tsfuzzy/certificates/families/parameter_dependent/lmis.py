"""The LMIs of parameter-dependent Lyapunov functions over a polytope of constant parameters.

The model's rules are the vertices of a box of parameters (``ts.uncertainty``),
mixed by unknown *constant* weights alpha in the simplex: the closed loop
is x' = G(alpha) x, G(alpha) = sum_k alpha_k (A_k - B_k K), with one gain K
(no law may use alpha).

**Analysis** (gains given; Ramos & Peres 2002, with Pólya's relaxation of
Oliveira & Peres 2007). V = x^T P(alpha) x with P(alpha) = sum_k alpha_k P_k.
For a decay rate lam >= 0, the derivative condition
He(P(alpha) G(alpha)) + 2 lam P(alpha) < 0 is a homogeneous matrix
polynomial of degree 2 in alpha,

    sum_k sum_l alpha_k alpha_l M_kl,   M_kl = He(P_l G_k) + 2 lam P_l,

and multiplied by (sum_k alpha_k)^d (= 1 on the simplex) it is negative
definite on the simplex when every coefficient is (Pólya):

    C_gamma = sum_{k,l: gamma >= e_k + e_l} d! / (gamma - e_k - e_l)! M_kl < 0,   |gamma| = d + 2,   (1)

with P_k > 0 (so P(alpha) > 0). Then V decreases at rate 2 lam for every
constant alpha, hence for every constant parameter in the box. d = 0 is
Ramos & Peres's condition (M_kk < 0, M_kl + M_lk < 0); raising d never
loses a certificate and gains some.

**Synthesis** (gain independent of alpha; the dilated LMIs of de Oliveira,
Bernussou & Geromel 1999 in the continuous-time form of Apkarian, Tuan &
Bernussou 2001). For a fixed scalar xi > 0, variables X_k = X_k^T, W
(n x n, free) and Z (m x n):

    L_k = [[xi He(F_k),                X_k - xi W^T + F_k],
           [X_k - xi W + F_k^T,        -(W + W^T)      ]] < 0,   X_k > 0,               (2)

with F_k = (A_k + lam I) W - B_k Z and K = Z W^-1. (2) is affine in
alpha when X(alpha) = sum_k alpha_k X_k, so its vertices suffice. It
implies He(G(alpha) X(alpha)) + 2 lam X(alpha) < 0 (Finsler: the vector
[x; G(alpha)^T x] annihilates the multiplier's part), so
V = x^T X(alpha)^-1 x decreases at rate 2 lam. W is common; only X depends
on alpha. The synthesized gain is certified by (2) itself, rebuilt in numpy
with Z = K W from the K stored (so the gain certified is the one returned).

Both forms are written once over a block builder (``bmat``) and serve cvxpy
and numpy (the re-check) alike.

References
----------
J. C. Geromel, M. C. de Oliveira, J. Bernussou, "Robust filtering of
discrete-time linear systems with parameter dependent Lyapunov functions",
SIAM J. Control Optim. 41(3), 2002; M. C. de Oliveira, J. Bernussou,
J. C. Geromel, "A new discrete-time robust stability condition", Systems &
Control Letters 37, 1999. P. Apkarian, H. D. Tuan, J. Bernussou,
"Continuous-time analysis, eigenstructure assignment, and H2 synthesis
with enhanced linear matrix inequalities (LMI) characterizations", IEEE
TAC 46(12), 2001. H. L. S. Ramos, P. L. D. Peres, "An LMI condition for
the robust stability of uncertain continuous-time linear systems", IEEE
TAC 47(4), 2002. R. C. L. F. Oliveira, P. L. D. Peres, "Parameter-dependent
LMIs in robust analysis: characterization of homogeneous polynomially
parameter-dependent solutions via LMI relaxations", IEEE TAC 52(7), 2007.
"""

from __future__ import annotations

import itertools
import math
from typing import Any, Callable, Sequence

import numpy as np

__all__ = ["polya_indices", "analysis_blocks", "dilated_blocks", "REFERENCE"]

REFERENCE = ("Ramos & Peres 2002 (P(alpha) = sum_k alpha_k P_k), Pólya relaxation as in Oliveira & Peres 2007; "
             "synthesis: dilated LMIs of de Oliveira, Bernussou & Geromel 1999 / Apkarian, Tuan & Bernussou 2001")


def polya_indices(r: int, d: int) -> list[tuple[int, ...]]:
    """Every multi-index gamma of r entries >= 0 summing to d + 2, in lexicographic order."""
    return [g for g in itertools.product(range(d + 3), repeat=r) if sum(g) == d + 2]


def _weight(gamma: tuple[int, ...], k: int, l: int, d: int) -> int:
    """d! / (gamma - e_k - e_l)!, or 0 when gamma - e_k - e_l has a negative entry."""
    rest = list(gamma)
    rest[k] -= 1
    rest[l] -= 1
    if min(rest) < 0:
        return 0
    return math.factorial(d) // math.prod(math.factorial(v) for v in rest)


def analysis_blocks(G: Sequence[Any], P: Sequence[Any], lam: float, d: int,
                    He: Callable[[Any], Any]) -> list[tuple[str, Any]]:
    """[(label, C_gamma)] of (1): the Pólya coefficients of degree d of He(P(alpha) G(alpha)) + 2 lam P(alpha).

    ``G`` the closed-loop vertices (numpy), ``P`` the P_k (cvxpy variables or numpy), ``He(M) = M + M^T``.
    """
    r = len(G)
    M = [[He(P[l] @ G[k]) + 2.0 * lam * P[l] for l in range(r)] for k in range(r)]
    out = []
    for gamma in polya_indices(r, d):
        terms = [(_weight(gamma, k, l, d), M[k][l]) for k in range(r) for l in range(r)]
        total = sum(w * m for w, m in terms if w)
        out.append((f"Polya coefficient {gamma}", total))
    return out


def dilated_blocks(A: Sequence[Any], B: Sequence[Any], X: Sequence[Any], W: Any, Z: Any, xi: float, lam: float,
                   bmat: Callable, transpose: Callable) -> list[tuple[str, Any]]:
    """[(label, L_k)] of (2), one per vertex; ``bmat`` and ``transpose`` of the backend (cvxpy or numpy)."""
    n = A[0].shape[0]
    out = []
    for k in range(len(A)):
        F = (A[k] + lam * np.eye(n)) @ W - B[k] @ Z
        off = X[k] - xi * transpose(W) + F
        out.append((f"dilated L_{k + 1}", bmat([[xi * (F + transpose(F)), off],
                                                 [transpose(off), -(W + transpose(W))]])))
    return out
