"""The LMIs of a sampled-data PDC law on the continuous TS model (the input-delay approach), written once.

The controller samples the state at instants t_k with t_{k+1} - t_k <= T
(any sequence: aperiodic sampling, jitter) and holds its output:

    u(t) = -sum_p eta_p(x(t_k)) K_p x(t_k),   t in [t_k, t_{k+1}),

its premises sampled too. With tau(t) = t - t_k in [0, T) the loop is a
system with a fast-varying input delay (Fridman, Seuret & Richard 2004),

    x'(t) = sum_{i,p} lam_ip(t) (A_i x(t) + Ad_ip x(t - tau(t))),   Ad_ip = -B_i K_p,

whose weights lam_ip = h_i(x(t)) eta_p(x(t_k)) are >= 0 and sum to one but
are *not* symmetric in (i, p) (the plant's memberships now, the law's at the
last sample), so every pair (i, p) is a vertex: no relaxation that pairs
h_i h_j applies.

**The functional.** V = x^T P x + T int_{-T}^0 int_{t+s}^t x'(r)^T R x'(r) dr ds
(P > 0, R > 0), continuous along solutions (it does not depend on tau, which
jumps at the samples). Its derivative is
2 x^T P x' + T^2 x'^T R x' - T int_{t-T}^t x'^T R x'. The integral splits at
t - tau; Jensen's inequality bounds each part, T/tau |x - x_tau|_R^2 and
T/(T - tau) |x_tau - x_T|_R^2, and the reciprocally convex bound of Park, Ko
& Jeong (2011) bounds their sum below by [e1; e2]^T [[R, S], [S^T, R]] [e1; e2]
(e1 = x - x_tau, e2 = x_tau - x_T) whenever

    [[R, S], [S^T, R]] >= 0.                                                     (1)

The descriptor method (Fridman 2001) adds
0 = 2 (x^T P2^T + x'^T P3^T) (A x + Ad x_tau - x') with free P2, P3. In
xi = [x; x_tau; x_T; x'] this gives V' <= xi^T Phi_ip xi with

    Phi_ip = [[He(P2^T A_i), P2^T Ad,  0, P - P2^T + A_i^T P3],
              [Ad^T P2,      0,        0, Ad^T P3            ],
              [0,            0,        0, 0                  ],
              [*,            P3^T Ad,  0, T^2 R - He(P3)     ]] - G^T [[R, S], [S^T, R]] G,

    G = [[I, -I, 0, 0], [0, I, -I, 0]],

affine in (A_i, Ad_ip) for fixed (P, P2, P3, R, S), so

    Phi_ip < 0 for every rule i and every gain p,                                (2)

with (1) and P > 0, gives V' < 0 for every sampling sequence with gaps <= T:
the equilibrium is asymptotically stable (on a region: from every point of
a level set {x^T P x <= c} inside it, since V(0) = x0^T P x0 for a state held
before t = 0 and x^T P x <= V). (2), like (3) below, at a frozen rule implies the LTI loop
(A_i, B_i K_i) is stable under constant sampling at T, which the entry
checks first (the exact discretization's spectral radius): a vertex that
fails it has no certificate of this form.

**The sawtooth** (Fridman 2010's refined input-delay approach): tau(t)
grows at rate 1 between samples, which the functional above does not use.
V3 = (T - tau) int_{t_k}^t e^{2 alpha (s - t)} x'^T U x' ds (U > 0) is >= 0
(tau < t_{k+1} - t_k <= T), is 0 just after each sample, so V only jumps
down there, and V3' + 2 alpha V3 = (T - tau) x'^T U x' - int e^{..} x'^T U x'.
With any N (4n x n) the last integral is bounded, for w = e^{-2 alpha T}, by
-w int_{t_k}^t x'^T U x' <= tau xi^T N (wU)^-1 N^T xi + 2 xi^T N (x - x_tau)
(the square (wU)^{1/2} x' + (wU)^{-1/2} N^T xi integrated), so V' + 2 alpha V
<= xi^T Psi(tau) xi with Psi affine in tau; it is negative on [0, T] when it
is at both ends:

    Psi_0 = Phi_ip + T E4^T U E4 + He(N G1) < 0,
    [[Phi_ip + He(N G1), N], [N^T, -(w / T) U]] < 0   (Psi_T, by a Schur complement),     (3)

G1 = [I, -I, 0, 0], E4 = [0, 0, 0, I]. N = 0 and a small U give back (2), so
(3) never certifies less (Fridman 2010). These two conditions per pair,
with (1) and P > 0, are what the family certifies and re-checks.

**A decay rate** alpha >= 0 (Fridman 2014, sec. 7.3): with the weight
e^{2 alpha (r - t)} inside the double integral, V' + 2 alpha V is bounded as
above with 2 alpha P added to the (1, 1) block and the Jensen/Park term
multiplied by e^{-2 alpha T} (the weight's least value on [t - T, t]); then
x^T P x <= V(t) <= e^{-2 alpha t} V(0) = e^{-2 alpha t} x0^T P x0. The frozen
rule's loop sampled every T then has spectral radius <= e^{-alpha T}.

**Synthesis** (Fridman 2004's tuning scalar): P3 = eps P2 with eps > 0 fixed,
X = P2^-1, and the congruence by diag(X, X, X, X) with Pb = X^T P X,
Rb = X^T R X, Sb = X^T S X, Y_p = K_p X gives, for Phi, the LMI in
(Pb, Rb, Sb, X, Y_p) below; (3) follows with Ub = X^T U X and
Nb = diag(X^T, X^T, X^T, X^T) N X (and X for the Schur block)

    [[He(A_i X) + 2 alpha Pb, -B_i Y_p, 0, Pb - X + eps X^T A_i^T],
     [*,          0,       0, -eps Y_p^T B_i^T      ],
     [0,          0,       0, 0                     ],
     [*,          *,       0, T^2 Rb - eps He(X)    ]] - e^{-2 alpha T} G^T [[Rb, Sb], [Sb^T, Rb]] G < 0,

whose last diagonal block (with T Ub added at tau = 0) makes He(X) > 0 (so X is nonsingular);
K_p = Y_p X^-1. The gains found are then certified by the analysis LMIs,
solved again and re-checked in numpy: what is certified is always (3).

Both forms are written once over a block builder (``bmat``) and serve cvxpy
and numpy (the re-check) alike; ``neg = +1`` with the matrices' magnitudes
gives the entrywise bound on the rounding of the numpy form.

References
----------
E. Fridman, "A refined input delay approach to sampled-data control",
Automatica 46(2), 2010.
E. Fridman, A. Seuret, J.-P. Richard, "Robust sampled-data stabilization of
linear systems: an input delay approach", Automatica 40(8), 2004.
E. Fridman, "New Lyapunov-Krasovskii functionals for stability of linear
retarded and neutral type systems", Systems & Control Letters 43, 2001.
P. Park, J. W. Ko, C. Jeong, "Reciprocally convex approach to stability of
systems with time-varying delays", Automatica 47(1), 2011.
E. Fridman, Introduction to Time-Delay Systems, Birkhäuser 2014, ch. 7.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

__all__ = ["REFERENCE", "gamma", "park_block", "jensen_weight", "sawtooth_blocks", "analysis_blocks",
           "synthesis_blocks"]

REFERENCE = ("input-delay approach (Fridman, Seuret & Richard 2004; the sawtooth term of Fridman 2010) with the "
             "descriptor method and Jensen's inequality, the reciprocally convex bound of Park, Ko & Jeong 2011; "
             "every pair (rule, gain) a vertex (sampled premises)")


def jensen_weight(alpha: float, T: float) -> float:
    """e^{-2 alpha T} rounded down (1 for alpha = 0): a larger weight than the exact one would prove nothing."""
    return 1.0 if alpha == 0 else float(np.exp(-2.0 * alpha * T)) * (1.0 - 1e-14)


def gamma(n: int) -> np.ndarray:
    """G = [[I, -I, 0, 0], [0, I, -I, 0]] of (2): (2n, 4n)."""
    I, Z = np.eye(n), np.zeros((n, n))
    return np.block([[I, -I, Z, Z], [Z, I, -I, Z]])


def park_block(R: Any, S: Any, bmat: Callable, transpose: Callable) -> Any:
    """[[R, S], [S^T, R]] of (1)."""
    return bmat([[R, S], [transpose(S), R]])


def _phi(A, Ad, P, P2, P3, R, S, T, alpha, bmat, transpose, neg, Z):
    """Phi of (2) for one vertex (A, Ad); ``neg`` is -1 (the form) or +1 (its magnitude, from |matrices|)."""
    n = A.shape[0]
    G = np.abs(gamma(n)) if neg > 0 else gamma(n)
    top = P + neg * transpose(P2) + transpose(A) @ P3
    core = bmat([[transpose(P2) @ A + transpose(A) @ P2 + 2.0 * alpha * P, transpose(P2) @ Ad, Z, top],
                 [transpose(Ad) @ P2, Z, Z, transpose(Ad) @ P3],
                 [Z, Z, Z, Z],
                 [transpose(top), transpose(P3) @ Ad, Z, T * T * R + neg * (P3 + transpose(P3))]])
    return core + neg * jensen_weight(alpha, T) * (G.T @ park_block(R, S, bmat, transpose) @ G)


def sawtooth_blocks(label: str, phi: Any, U: Any, N: Any, T: float, alpha: float, bmat: Callable,
                    transpose: Callable, neg: float = -1.0) -> list[tuple[str, Any]]:
    """[(label at tau = 0, Psi_0), (label at tau = T, the Schur form of Psi_T)] of (3) for one Phi; with ``neg=+1``
    and magnitudes, their entrywise magnitude bound."""
    n = U.shape[0]
    Z = np.zeros((n, n))
    G1 = np.block([[np.eye(n), -np.eye(n), Z, Z]])
    G1 = np.abs(G1) if neg > 0 else G1
    NG = N @ G1
    he = NG + transpose(NG)
    U4 = bmat([[Z, Z, Z, Z], [Z, Z, Z, Z], [Z, Z, Z, Z], [Z, Z, Z, U]])
    w = jensen_weight(alpha, T)
    return [(f"{label} at tau = 0", phi + T * U4 + he),
            (f"{label} at tau = T", bmat([[phi + he, N], [transpose(N), neg * (w / T) * U]]))]


def analysis_blocks(As: Sequence[np.ndarray], Ads: Sequence[Sequence[np.ndarray]], P, P2, P3, R, S, U, N, T: float,
                    bmat: Callable, transpose: Callable, neg: float = -1.0, alpha: float = 0.0) -> list[tuple[str, Any]]:
    """[(label, matrix)] of (3), two per pair, at decay rate ``alpha``: ``Ads[i][p]`` = -B_i K_p (its magnitude
    |B_i| |K_p| with ``neg=+1``)."""
    n = As[0].shape[0]
    Z = np.zeros((n, n))
    out: list[tuple[str, Any]] = []
    for i in range(len(As)):
        for p, Ad in enumerate(Ads[i]):
            phi = _phi(As[i], Ad, P, P2, P3, R, S, T, alpha, bmat, transpose, neg, Z)
            out += sawtooth_blocks(f"sampled Phi(rule {i + 1}, gain {p + 1})", phi, U, N, T, alpha, bmat,
                                   transpose, neg)
    return out


def synthesis_blocks(As: Sequence[np.ndarray], Bs: Sequence[np.ndarray], Ys: Sequence[Any], Pb, Rb, Sb, Ub, Nb, X,
                     eps: float, T: float, bmat: Callable, transpose: Callable,
                     alpha: float = 0.0) -> list[tuple[str, Any]]:
    """[(label, matrix)] of the synthesis form of (3) (congruence by X = P2^-1 per block, P3 = eps P2,
    Ub = X^T U X, Nb = diag(X^T, X^T, X^T, X^T) N X)."""
    n = As[0].shape[0]
    Z = np.zeros((n, n))
    G = gamma(n)
    weight = jensen_weight(alpha, T)
    out = []
    for i, (A, B) in enumerate(zip(As, Bs)):
        for p, Y in enumerate(Ys):
            BY = B @ Y
            top = Pb - X + eps * transpose(X) @ A.T
            core = bmat([[A @ X + transpose(X) @ A.T + 2.0 * alpha * Pb, -BY, Z, top],
                         [-transpose(BY), Z, Z, -eps * transpose(BY)],
                         [Z, Z, Z, Z],
                         [transpose(top), -eps * BY, Z, T * T * Rb - eps * (X + transpose(X))]])
            phi = core - weight * (G.T @ park_block(Rb, Sb, bmat, transpose) @ G)
            out += sawtooth_blocks(f"sampled Phi_bar(rule {i + 1}, gain {p + 1})", phi, Ub, Nb, T, alpha, bmat,
                                   transpose)
    return out
