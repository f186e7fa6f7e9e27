"""The LMIs of PDC analysis and synthesis, built once for cvxpy and once for the numpy re-check.

Closed loop of a TS model with PDC gains: x' = sum_i sum_j h_i h_j G_ij x,
G_ij = A_i - B_i K_j (for a polytope with a common gain K, G_i = A_i - B_i K).

Quadratic stability with decay rate alpha (Tanaka and Wang 2001, ch. 3):
V = x^T P x, P > 0, V' <= -2 alpha V. Blocks, in the analysis variable P::

    U_ij = G_ij^T P + P G_ij + 2 alpha P

and in the synthesis variables X = P^-1, M_j = K_j X (congruence by X)::

    U_ij = A_i X + X A_i^T - B_i M_j - M_j^T B_i^T + 2 alpha X

Invariant, attractive ellipsoid for x' = ... + E w, |w_k| <= w_max_k
(Boyd, El Ghaoui, Feron, Balakrishnan, LMIs in System and Control Theory,
SIAM 1994, sec. 6.1.3 and 5.2): V' <= -alpha (V - 1) whenever
sum_k w_k^2 / w_max_k^2 <= 1... is implied, by the S-procedure, by::

    [[G_ij^T P + P G_ij + alpha P,  P E],
     [E^T P,                       -alpha W^-2]]  <= 0,   W = diag(w_max)

(synthesis: [[A_i X + X A_i^T - B_i M_j - M_j^T B_i^T + alpha X, E], [E^T, -alpha W^-2]]).
For a componentwise bound |w_k| <= w_max_k, sum_k w_k^2 / w_max_k^2 <= q,
so W is taken as sqrt(q) diag(w_max). Then {x^T P x <= 1} is invariant and
attracts every trajectory, and an output c x ends within sqrt(c P^-1 c^T).
The relaxation (:mod:`tsfuzzy.lmi.relaxations`) turns the double sum into
finitely many LMIs in either case.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from ..lmi.relaxations import Relaxation
from ..lmi.scaling import Scaling, balance
from .verify import check_negative, definiteness_margin, project_psd

__all__ = ["Setup", "blocks", "build_problem", "user_solution", "recheck"]


@dataclass(frozen=True, eq=False)
class Setup:
    """Everything an LMI problem needs, in the user's coordinates."""

    As: np.ndarray
    Bs: np.ndarray
    K: np.ndarray | None  # (rK, m, n) for analysis, None for synthesis
    common_gain: bool
    pairs: tuple
    max_active: int
    relaxation: Relaxation
    degree: int
    E: np.ndarray | None = None  # (r, n, q): one disturbance matrix per rule
    W: np.ndarray | None = None  # effective ellipsoid weight diag (q,)

    @property
    def r(self):
        return len(self.As)

    @property
    def n(self):
        return self.As.shape[1]

    @property
    def analysis(self):
        return self.K is not None

    @property
    def ellipsoid(self):
        return self.E is not None


def _sym(M):
    return (M + M.T) / 2


def blocks(setup: Setup, As, Bs, K, E, V, Ms, alpha, bmat, G=None):
    """U(i, j) for either cvxpy (V, Ms variables) or numpy (values); V = P (analysis) or X (synthesis).

    ``G[i][j]`` may give the closed-loop matrices directly (cvxpy parameters in a sweep).
    """
    n = setup.n

    def jj(j):
        return 0 if setup.common_gain else j

    def core(i, j, rate):
        if setup.analysis:
            Gij = G[i][jj(j)] if G is not None else As[i] - Bs[i] @ K[jj(j)]
            return Gij.T @ V + V @ Gij + rate * V
        AX = As[i] @ V - Bs[i] @ Ms[jj(j)]
        return AX + AX.T + rate * V

    if not setup.ellipsoid:
        return lambda i, j: _sym(core(i, j, 2 * alpha))
    Winv2 = np.diag(1.0 / setup.W**2)

    def U(i, j):
        top = core(i, j, alpha)
        cross = (V @ E[i]) if setup.analysis else E[i]
        return _sym(bmat([[top, cross], [cross.T, -alpha * Winv2]]))

    return U


@dataclass(eq=False)
class Built:
    problem: cp.Problem
    V: cp.Variable
    Ms: list
    slacks: dict
    t: cp.Variable | None
    gamma: cp.Variable | None
    alpha: cp.Parameter
    scaled: tuple  # (As~, Bs~, K~, E~)
    scaling: Scaling
    params: dict | None = None

    def set_rules(self, setup: "Setup") -> None:
        """Give a parametric problem the (scaled) rule data of ``setup``; the scaling stays fixed."""
        d, s = self.scaling.state, self.scaling.input
        As, Bs = self.scaling.rules(setup.As, setup.Bs)
        if "G" in self.params:
            K = setup.K / s[None, :, None] * d[None, None, :]
            for i, row in enumerate(self.params["G"]):
                for j, P in enumerate(row):
                    P.value = As[i] - Bs[i] @ K[j]
        else:
            for i in range(len(As)):
                self.params["A"][i].value = As[i]
                self.params["B"][i].value = Bs[i]


def build_problem(setup: Setup, scaling: Scaling, *, output=None, input_bound=None, x0=None,
                  phi=None, eps=1e-6, parametric: bool = False) -> Built:
    """The cvxpy problem in scaled coordinates, with alpha as a parameter.

    Quadratic stability: maximize t with V <= rho I, V >= t I, every relaxation
    matrix <= -t I (rho = 1, or larger to fit x0). Ellipsoid: minimize gamma
    >= c V^-1 c^T (analysis) or c X c^T (synthesis), every relaxation matrix
    <= -eps I.
    """
    n, m, r = setup.n, setup.Bs.shape[2], setup.r
    d, s = scaling.state, scaling.input
    As, Bs = scaling.rules(setup.As, setup.Bs)
    K = None if setup.K is None else setup.K / s[None, :, None] * d[None, None, :]
    # the disturbance is scaled too: w = W w~ with |w~| <= 1, so E~ = Ds^-1 E W and the weight is I
    E = None if setup.E is None else setup.E / d[None, :, None] * setup.W[None, None, :]
    V = cp.Variable((n, n), symmetric=True, name="P" if setup.analysis else "X")
    n_gains = 1 if setup.common_gain else r
    Ms = [] if setup.analysis else [cp.Variable((m, n), name=f"M{j + 1}") for j in range(n_gains)]
    alpha = cp.Parameter(nonneg=True, name="alpha", value=0.0)
    scaled_setup = setup if setup.W is None else Setup(setup.As, setup.Bs, setup.K, setup.common_gain, setup.pairs,
                                                        setup.max_active, setup.relaxation, setup.degree, setup.E,
                                                        np.ones_like(setup.W))
    G = None
    params = None
    if parametric:
        if setup.analysis:
            nK = 1 if setup.common_gain else r
            G = [[cp.Parameter((n, n), name=f"G{i}{j}") for j in range(nK)] for i in range(r)]
            params = {"G": G}
        else:
            As = [cp.Parameter((n, n), name=f"A{i}") for i in range(r)]
            Bs = [cp.Parameter((n, m), name=f"B{i}") for i in range(r)]
            params = {"A": As, "B": Bs}
    U = blocks(scaled_setup, As, Bs, K, E, V, Ms, alpha, cp.bmat, G=G)
    size = n + (E.shape[2] if E is not None else 0)
    slacks = {}
    cons = []
    for spec in setup.relaxation.slacks(r):
        var = cp.Variable((size, size), symmetric=(spec.kind == "sym"), name=spec.name)
        slacks[spec.name] = var
        if spec.psd:
            cons.append(var >> 0)
    conds = setup.relaxation.conditions(U, slacks, r, setup.pairs, setup.max_active, setup.degree,
                                        lambda rows: _sym(cp.bmat(rows)))
    t = gamma = None
    if not setup.ellipsoid:
        t = cp.Variable(name="t")
        rho = 1.0
        if x0 is not None:
            x0s = np.asarray(x0, dtype=float) / d
            rho = max(1.0, 4.0 * float(x0s @ x0s))
        elif phi is not None:
            rho = max(1.0, 4.0 * (float(phi) / float(np.min(d))) ** 2)
        cons += [V << rho * np.eye(n), V >> t * np.eye(n)]
        cons += [_sym(C) << -t * np.eye(C.shape[0]) for _, C in conds]
        objective = cp.Maximize(t)
    else:
        gamma = cp.Variable(name="gamma")
        c = np.atleast_2d(np.asarray(output, dtype=float)) * d[None, :]
        # keep the ellipsoid from going flat (its optimum tends to), so that P = X^-1 stays well defined:
        # in the scaled coordinates (unit extents after the trial solve) every semi-axis is >= 1e-4
        cons += [V >> 1e-8 * np.eye(n)] if not setup.analysis else [V >> 1e-9 * np.eye(n), V << 1e6 * np.eye(n)]
        cons += [_sym(C) << -eps * np.eye(C.shape[0]) for _, C in conds]
        if setup.analysis:
            cons.append(_sym(cp.bmat([[gamma * np.eye(1), c], [c.T, V]])) >> 0)
        else:
            cons.append(_sym(cp.bmat([[gamma * np.eye(1), c @ V], [(c @ V).T, V]])) >> 0)
        objective = cp.Minimize(gamma)
    if input_bound is not None and not setup.analysis:
        mu = float(input_bound) / s  # u = s u~ ; scalar input scaling when an input bound is set
        for Mj in Ms:
            cons.append(_sym(cp.bmat([[V, Mj.T], [Mj, np.diag(mu**2)]])) >> 0)
        if x0 is not None:
            x0s = (np.asarray(x0, dtype=float) / d).reshape(-1, 1)
            cons.append(_sym(cp.bmat([[np.eye(1), x0s.T], [x0s, V]])) >> 0)
        elif phi is not None:
            # ||x0|| <= phi implies ||x0~|| <= phi / min(d); X~ >= that^2 I puts the ball in the ellipsoid
            cons.append(V >> (float(phi) / float(np.min(d))) ** 2 * np.eye(n))
    built = Built(cp.Problem(objective, cons), V, Ms, slacks, t, gamma, alpha, (As, Bs, K, E), scaling)
    built.params = params
    if parametric:
        built.set_rules(setup)
    return built


def user_solution(setup: Setup, built: Built):
    """P (user coordinates), gains K_j (user), slacks (user) from the scaled solution."""
    d, s = built.scaling.state, built.scaling.input
    Vs = np.asarray(built.V.value, dtype=float)
    Vs = (Vs + Vs.T) / 2
    q = 0 if setup.E is None else setup.E.shape[2]
    if setup.analysis:
        P = Vs / d[:, None] / d[None, :]
        T = np.concatenate([1.0 / d, np.ones(q)])
        K = setup.K
        X = None
    else:
        X = Vs * d[:, None] * d[None, :]
        Ms = [np.asarray(M.value, dtype=float) * s[:, None] * d[None, :] for M in built.Ms]
        K = np.array([np.linalg.solve(X.T, Mj.T).T for Mj in Ms])
        P = np.linalg.inv(X)
        P = (P + P.T) / 2
        T = np.concatenate([d, np.ones(q)])
    slacks = {k: np.asarray(v.value, dtype=float) * T[:, None] * T[None, :] for k, v in built.slacks.items()}
    return P, X, K, slacks


def recheck(setup: Setup, P, K, slacks, alpha: float, tolerance: float, *, from_synthesis: bool = False):
    """Re-check every LMI in numpy, in user coordinates, from (A_i, B_i, K_j, P) directly.

    Synthesis answers are re-checked in the analysis form: with P = X^-1 the
    synthesis matrices are congruent (by diag(P, I)) to the analysis ones, so
    the slacks are mapped by that congruence and the blocks are rebuilt from
    G_ij = A_i - B_i K_j and P alone. PSD slacks are projected onto the PSD
    cone first, so the conditions checked are exactly those the relaxation's
    proof needs. Returns (passed, worst_margin, rows).
    """
    q = 0 if setup.E is None else setup.E.shape[2]
    if from_synthesis:
        T = np.block([[P, np.zeros((setup.n, q))], [np.zeros((q, setup.n)), np.eye(q)]]) if q else P
        slacks = {k: T @ v @ T for k, v in slacks.items()}
    slacks = dict(slacks)
    for spec in setup.relaxation.slacks(setup.r):
        if spec.psd:
            slacks[spec.name] = project_psd(slacks[spec.name])
    check = Setup(setup.As, setup.Bs, np.asarray(K, dtype=float), setup.common_gain, setup.pairs,
                  setup.max_active, setup.relaxation, setup.degree, setup.E, setup.W)
    U = blocks(check, check.As, check.Bs, check.K, check.E, P, None, alpha, np.block)
    conds = check.relaxation.conditions(U, slacks, check.r, check.pairs, check.max_active, check.degree,
                                        lambda rows: np.block(rows))
    # a second, independent diagonal congruence: numpy's balancing of the user's rules
    # (x = D x~, and w = W w~ for the disturbance); either equilibration may prove definiteness
    d = balance(setup.As, setup.Bs).state
    t = np.concatenate([d, setup.W]) if setup.E is not None else d
    ok, worst, rows = check_negative(conds, tolerance, congruence=t)
    pm = definiteness_margin(P, d)
    rows = [("P > 0", pm)] + rows
    return ok and pm >= tolerance, min(worst, pm), rows
