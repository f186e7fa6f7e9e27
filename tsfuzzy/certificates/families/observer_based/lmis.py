"""The LMIs of an observer-based PDC law on its joint loop (:mod:`.joint`), with a decay rate.

**Analysis** (a common quadratic V(z) = z^T P z of z = (x, e), Tanaka &
Wang 2001, Theorem 4.2 form, with the relaxation of Wang, Tanaka & Griffin
1996 on the joint vertices): with G_(a,k) = Abar_a - Bbar_a Kbar_k and each
double sum of :meth:`.joint.JointLoop.terms`,

    P > 0,   sum_((a, k) in term) [G_(a,k)^T P + P G_(a,k) + 2 alpha P] < 0   for every term,

so V' <= -2 alpha V along the joint loop for every membership value the
terms cover: V(z(t)) <= e^(-2 alpha t) V(z(0)), x and the estimation
error both decay. Separation does not hold for TS models in general, so
the certificate is of the joint loop, never of the two halves apart.

**Observer synthesis** with the gains K fixed (the second step of the
two-step procedure, Tanaka & Wang 2001 section 4.3): P = diag(P1, P2) and
W_j = P2 L_j make every P G_(a,k) linear in (P1, P2, W)::

    P G = [[P1 (A_i - B_i K_k),                       P1 B_i K_k                               ],
           [P2 (A_i - A_j) - P2 (B_i - B_j) K_k,      P2 A_j - W_j C + P2 (B_i - B_j) K_k      ]]

(the lower-left block vanishes for measured premises, i = j), and
L_j = P2^-1 W_j. The gains found are then certified by the analysis LMIs,
solved again with a full P and re-checked in numpy.

**State-feedback synthesis** (the first step, when no gains are given):
X > 0, M_k = K_k X, He(A_i X - B_i M_i) + 2 alpha X < 0 and
He(A_i X - B_i M_k + A_k X - B_k M_i) + 4 alpha X < 0 on the pairs
(Tanaka & Wang 2001, Theorem 2.2 with a decay rate).

References
----------
K. Tanaka, H. O. Wang, *Fuzzy Control Systems Design and Analysis*, Wiley,
2001, ch. 4. K. Tanaka, T. Ikeda, H. O. Wang, IEEE Trans. Fuzzy Syst. 6(2),
1998. H. O. Wang, K. Tanaka, M. F. Griffin, IEEE Trans. Fuzzy Syst. 4(1), 1996.
"""

from __future__ import annotations

import numpy as np

__all__ = ["REFERENCE", "analysis_conditions", "observer_products", "feedback_conditions"]

REFERENCE = ("Tanaka & Wang 2001 ch. 4 (observer-based PDC, joint loop in (x, e)); Tanaka, Ikeda & Wang 1998; "
             "relaxation of Wang, Tanaka & Griffin 1996")


def analysis_conditions(loop, terms, P, alpha: float, product=None) -> list:
    """[(label, M)] with M = sum over the term of He(P G_(a,k)) + 2 alpha P; each must be < 0.

    ``product(a, k)`` gives P G_(a,k) (default ``P @ loop.closed(a, k)``, numpy or cvxpy alike).
    """
    product = product or (lambda a, k: P @ loop.closed(a, k))
    out = []
    for label, members in terms:
        M = None
        for a, k in members:
            PG = product(a, k)
            block = PG + PG.T + 2.0 * alpha * P
            M = block if M is None else M + block
        out.append((label, M))
    return out


def observer_products(loop, As, Bs, C, P1, P2, W, bmat):
    """``product(a, k)`` of the observer synthesis: P G_(a,k) with P = diag(P1, P2), W_j = P2 L_j."""
    K = loop.gains[:, :, : As.shape[1]]

    def product(a, k):
        i, j = loop.index[a]
        dB = Bs[i] - Bs[j]
        return bmat([[P1 @ (As[i] - Bs[i] @ K[k]), P1 @ (Bs[i] @ K[k])],
                     [P2 @ (As[i] - As[j]) - P2 @ (dB @ K[k]), P2 @ As[j] - W[j] @ C + P2 @ (dB @ K[k])]])
    return product


def feedback_conditions(As, Bs, X, M, pairs, alpha: float) -> list:
    """[(label, N)] of the state-feedback synthesis (X = P^-1, M_k = K_k X); each must be < 0."""
    def he(i, k):
        Y = As[i] @ X - Bs[i] @ M[k]
        return Y + Y.T + 2.0 * alpha * X
    out = [(f"rule {i + 1}", he(i, i)) for i in range(len(As))]
    out += [(f"pair ({i + 1}, {k + 1})", he(i, k) + he(k, i)) for i, k in pairs]
    return out
