"""The cvxpy side of :mod:`tsfuzzy.certificates.families.saturated.saturation`: the LMIs in scaled coordinates.

Scaled coordinates (a congruence, so what is proved does not depend on it):
x = D x~, u = Su u~, w = diag(w_max) w~; A~ = D^-1 A D, B~ = D^-1 B Su,
E~ = D^-1 E diag(w_max). The synthesis form of the module notes is posed in
(X~, M~_j, Z~_j, S~, beta), with the region level c = 1/mu (mu a variable
when x0 must lie in the region of attraction, else c = 1 and the largest
level is computed afterwards in numpy). The search over them is
:mod:`tsfuzzy.certificates.families.saturated.search`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ....lmi.direct import sym
from ...._lazy import LazyModule
from ...core.gain_terms import gain_terms
from ....parallel import compiled
from .compiled import applies, fill, gain_scale, parameters, structure, values
from .lmis import SaturatedSolution

if TYPE_CHECKING:
    import cvxpy as cp
else:
    cp = LazyModule("cvxpy")  # imported on first use (import tsfuzzy stays fast)

__all__ = ["build", "user_point"]



@dataclass
class _Vars:
    """The scaled data and the cvxpy variables of one build (internal to this module)."""

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray | None
    d: np.ndarray
    s: np.ndarray
    X: Any
    Ms: list
    Zs: list
    S: Any
    beta: Any
    alpha: Any
    cap: Any
    t: Any
    mu: Any
    slacks: dict
    size: int
    par: dict | None = None  # the parametric form's cvxpy Parameters (:mod:`.compiled`), else None

    @property
    def q(self) -> int:
        return 0 if self.E is None else self.E.shape[2]


def _variables(prob, centered: bool, parametric: bool = False) -> _Vars:
    """Scale the rules (x = D x~, u = Su u~, w = diag(w_max) w~) and declare the variables.

    ``parametric``: the data enter as cvxpy Parameters (:func:`.compiled.parameters`, set per problem by
    :func:`.compiled.fill`), so that one compiled problem serves every model of the same structure.
    """
    d, s = prob["scaling"].state, prob["scaling"].input
    n, m, r = prob["n"], prob["m"], prob["r"]
    A = prob["A"] / d[None, :, None] * d[None, None, :]
    B = prob["B"] / d[None, :, None] * s[None, None, :]
    E = None if prob["E"] is None else prob["E"] / d[None, :, None] * prob["w_max"][None, None, :]
    q = 0 if E is None else E.shape[2]
    sat = prob["u_max"] is not None
    X = cp.Variable((n, n), symmetric=True, name="X")
    par = parameters(prob) if parametric else None
    Ms = [Kt @ X for Kt in par["Kt"]] if par is not None else gain_terms(prob, X, d, s)
    size = n + (m if sat else 0) + q
    return _Vars(A=A, B=B, E=E, d=d, s=s, X=X, Ms=Ms,
                 Zs=[cp.Variable((m, n), name=f"Z{j}") for j in range(len(Ms))] if sat else [],
                 S=cp.Variable(m, name="S") if sat else None, beta=cp.Variable(q, name="beta") if q else None,
                 alpha=cp.Parameter(nonneg=True, name="alpha", value=0.0), cap=cp.Parameter(name="cap", value=0.0),
                 t=cp.Variable(name="t") if centered else None,
                 mu=cp.Variable(name="mu") if (q and prob["x0"] is not None) else 1.0,
                 slacks={sp.name: cp.Variable((size, size), symmetric=(sp.kind == "sym"), name=sp.name)
                         for sp in prob["relaxation"].slacks(r)},
                 size=size, par=par)


def _gain_caps(prob, v: _Vars) -> list:
    """||M~_j||_F, ||Z~_j||_F <= GAIN_CAP times the plant's own gain scale ||A~|| / ||B~||.

    With a saturating input the optimum is approached by K_j, G_j -> infinity
    with K_j - G_j bounded (a relay), points whose re-check drowns in rounding;
    the cap keeps the search off them (a design at the cap is flagged by the
    caveats anyway). In analysis Z_j = G_j X may have to be as large as K_j X.
    """
    if v.par is not None:
        return [cp.norm(Z, "fro") <= v.par["gscale"] for Z in v.Zs]
    gscale = gain_scale(v.A, v.B, prob["K"], v.d, v.s, GAIN_CAP)
    return [cp.norm(V, "fro") <= gscale for V in (v.Ms if prob["K"] is None else []) + v.Zs]


def _rule_lmis(prob, v: _Vars, strict) -> tuple[list, list]:
    """The relaxation's conditions on U_ij (the module notes' block matrix), and its slacks' constraints."""
    m, r, q, sat = prob["m"], prob["r"], v.q, v.S is not None
    a = v.alpha if q else 2 * v.alpha
    X, Ms, Zs, A, B, E = v.X, v.Ms, v.Zs, v.A, v.B, v.E

    def U(i, j):
        jj = 0 if len(Ms) == 1 else j
        # the parametric form: the closed loop A~_i - B~_i K~_j as one Parameter (a product of two is not DPP)
        AX = v.par["Acl"][i][jj] @ X if v.par is not None else A[i] @ X - B[i] @ Ms[jj]
        rows = [[AX + AX.T + a * X]]
        if sat:
            Sd = cp.diag(v.S)
            off = -(v.par["B"][i] if v.par is not None else B[i]) @ Sd - Zs[jj].T
            rows = [[rows[0][0], off], [off.T, -2 * Sd]]
        if q and E is not None:
            for row in rows[1:]:
                row.append(np.zeros((m, q)))
            Ei = v.par["E"][i] if v.par is not None else E[i]
            rows[0].append(Ei)
            rows.append([Ei.T] + ([np.zeros((q, m))] if sat else []) + [-cp.diag(v.beta)])
        return sym(cp.bmat(rows))

    rel = prob["relaxation"]
    conds = rel.conditions(U, v.slacks, r, prob["pairs"], prob["max_active"], prob["degree"],
                           lambda rows: sym(cp.bmat(rows)))
    return ([C << -strict * np.eye(C.shape[0]) for _, C in conds],
            [v.slacks[sp.name] >> 0 for sp in rel.slacks(r) if sp.psd])


def _set_constraints(prob, v: _Vars, centered: bool) -> list:
    """X bounds; the linear region |(K_j - G_j) x| <= u_max on the level set; the region box; the disturbance."""
    n, m = prob["n"], prob["m"]
    t = v.t if centered else 0.0
    X, mu = v.X, v.mu
    cons = [X >> t * np.eye(n), X << 1e6 * np.eye(n)]
    if not isinstance(mu, float):
        cons += [mu <= 1.0, mu >= 1e-9]
    if v.S is not None:
        u0 = prob["u_max"] / v.s
        for j, (Mj, Zj) in enumerate(zip(v.Ms, v.Zs)):
            for l in range(m):
                if v.par is not None:
                    k = v.par["Kt"][j][l:l + 1, :] @ X - Zj[l:l + 1, :]
                    level = v.par["u0sq"][l]
                else:
                    k = (Mj - Zj)[l:l + 1, :]
                    level = cp.reshape(mu * u0[l] ** 2, (1, 1), order="C")
                cons.append(sym(cp.bmat([[X, k.T], [k, level]])) >> t * np.eye(n + 1))
        cons.append(v.S >= (v.t if centered else 1e-9))
    for h, (k, b) in enumerate(prob["box"]):
        cons.append((v.par["box"][h][0, 0] if v.par is not None else mu * (b / v.d[k]) ** 2) - X[k, k] >= t)
    if v.beta is not None:
        cons += [v.beta >= 0, cp.sum(v.beta) <= v.alpha]
        if prob["x0"] is not None:
            x0 = (prob["x0"] / v.d)[:, None]
            cons.append(X - mu * (x0 @ x0.T) >> 0)
    return cons


def _gain_bound_lmis(prob, v: _Vars, X0, kappa) -> list:
    """||K_j||_2 <= kappa, linearized at X0 (user coordinates); non-strict, re-checked directly.

    [[X0 X + X X0 - X0^2, M_j^T / kappa], [M_j / kappa, I]] >= 0 (X^2 >=
    X0 X + X X0 - X0^2 for every X0, so this is sufficient), after a
    congruence by diag(W D^-1, I) with W equilibrating the first block at
    X = X0 (any positive diagonal will do).
    """
    d, n, m = v.d, prob["n"], prob["m"]
    C = X0 / d[:, None] * d[None, :]                       # D^-1 X0 D
    Q = sym((X0 @ X0) / d[:, None] / d[None, :])          # D^-1 X0^2 D^-1
    L0 = np.diag(Q)
    w = 1.0 / np.sqrt(np.where(L0 > 0, L0, 1.0)) if GAIN_EQUILIBRATE else np.ones(n)
    Su = np.diag(v.s)
    cons = []
    for Mj in v.Ms:
        L = (w[:, None] * C) @ v.X @ np.diag(w) + np.diag(w) @ v.X @ (w[:, None] * C).T - w[:, None] * Q * w[None, :]
        SM = (Su @ Mj) @ np.diag(w) / float(kappa)
        cons.append(sym(cp.bmat([[L, SM.T], [SM, np.eye(m)]])) >> 0)
    return cons


def _objective_expr(prob, v: _Vars):
    """(f to minimize, its kind, its constraints): output extent, direction, shape, or volume.

    Each is normalized in the scaled coordinates (O(1) when the scaling fits the set).
    """
    def extent_in(c):  # gamma >= c^T X c, c normalized
        c = c / np.linalg.norm(c) if prob.get("normalized", True) else c
        gamma = cp.Variable(name="gamma")
        return gamma, "gamma", [sym(cp.bmat([[cp.reshape(gamma, (1, 1), order="C"), c @ v.X],
                                              [(c @ v.X).T, v.X]])) >> 0]

    shp = prob["shape"]
    if v.par is not None:  # (normalized already: :func:`.compiled.values`)
        gamma = cp.Variable(name="gamma")
        cX = v.par["c"] @ v.X
        return gamma, "gamma", [sym(cp.bmat([[cp.reshape(gamma, (1, 1), order="C"), cX], [cX.T, v.X]])) >> 0]
    if v.q:
        return extent_in((prob["c"] * v.d)[None, :])
    if shp is not None and shp[0] == "direction":
        # gamma >= dv^T X^-1 dv; written as [[gamma, dv^T], [dv, X]] >= 0
        dv = (shp[1] / v.d)[:, None]
        dv = dv / np.linalg.norm(dv)
        gamma = cp.Variable(name="gamma")
        return gamma, "gamma", [sym(cp.bmat([[cp.reshape(gamma, (1, 1), order="C"), dv.T], [dv, v.X]])) >> 0]
    if shp is not None:
        bt = cp.Variable(name="beta_shape")
        X0 = shp[1] / v.d[:, None] / v.d[None, :]
        return -bt, "beta", [v.X - bt * (X0 / np.linalg.norm(X0, 2)) >> 0]
    return -cp.log_det(v.X), "logdet", []


def build(prob, centered: bool, with_gain=None, eps: float = 1e-7):
    """The cvxpy problem (step 1, or the centering step) and its variables and parameters.

    Step 1 minimizes the objective f with every rule LMI <= -eps I; the
    centering step maximizes t with every LMI <= -t I (or >= t I) and f <= cap.
    ``with_gain``: (X0, kappa), the gain-bound LMI linearized at X0 (user coordinates).
    """
    if applies(prob, with_gain):  # inside compiled_builds (a sweep's grid point): compiled once per process
        entry = compiled(structure(prob, centered, eps), lambda: _posed(prob, centered, eps, None, True))
        fill(entry["data"], values(prob, GAIN_CAP))
        return entry["build"]
    return _posed(prob, centered, eps, with_gain, False)["build"]


def _posed(prob, centered: bool, eps: float, with_gain, parametric: bool) -> dict:
    """{"build": the problem and its variables, "data": the Parameters of the parametric form (or None)}."""
    v = _variables(prob, centered, parametric)
    rule_cons, slack_cons = _rule_lmis(prob, v, v.t if centered else eps)
    cons = rule_cons + _gain_caps(prob, v) + slack_cons + _set_constraints(prob, v, centered)
    if with_gain is not None:
        cons += _gain_bound_lmis(prob, v, *with_gain)
    f, obj_kind, obj_cons = _objective_expr(prob, v)
    cons += obj_cons
    if centered:
        problem = cp.Problem(cp.Maximize(v.t), cons + [f <= v.cap])
    else:
        problem = cp.Problem(cp.Minimize(f), cons)
    b = dict(problem=problem, X=v.X, Ms=v.Ms, Zs=v.Zs, S=v.S, beta=v.beta, slacks=v.slacks, t=v.t, f=f,
             params={"alpha": v.alpha, "cap": v.cap}, obj_kind=obj_kind, size=v.size, mu=v.mu)
    return {"build": b, "data": v.par}


def user_point(prob, b, alpha):
    """The solved point in user coordinates (a :class:`SaturatedSolution`)."""

    sc = prob["scaling"]
    d, s = sc.state, sc.input
    Xs = np.asarray(b["X"].value, dtype=float)
    X = sym(Xs) * d[:, None] * d[None, :]
    P = np.linalg.inv(X)
    P = (P + P.T) / 2
    if prob["K"] is None:
        Ms = [np.asarray(M.value, dtype=float) * s[:, None] * d[None, :] for M in b["Ms"]]
        K = np.array([np.linalg.solve(X.T, Mj.T).T for Mj in Ms])
    else:
        K = prob["K"]
    G = T = None
    if prob["u_max"] is not None:
        Zs = [np.asarray(Z.value, dtype=float) * s[:, None] * d[None, :] for Z in b["Zs"]]
        G = np.array([np.linalg.solve(X.T, Zj.T).T for Zj in Zs])
        Suser = np.asarray(b["S"].value, dtype=float) * s**2
        T = np.diag(1.0 / Suser)
    beta = None if b["beta"] is None else np.maximum(np.asarray(b["beta"].value, dtype=float).reshape(-1), 0.0)
    if beta is not None and beta.sum() > alpha * (1 - 1e-9):
        # the solver's sum(beta) <= alpha holds only to its tolerance: shrink beta onto it exactly (a smaller
        # beta only makes the main LMI harder, and that LMI is re-checked with this beta)
        beta = beta * (alpha * (1 - 1e-9) / beta.sum())
    # slacks: Y_an = L^T Y~ L, L = diag(D P, Su T, W^-1) (see the module notes)
    parts = [np.diag(d) @ P]
    if T is not None:
        parts.append(np.diag(s) @ T)
    if beta is not None:
        parts.append(np.diag(1.0 / prob["w_max"]))
    from scipy.linalg import block_diag
    L = block_diag(*parts)
    slacks = {k: L.T @ np.asarray(v.value, dtype=float) @ L for k, v in b["slacks"].items()}
    t = None if b["t"] is None or b["t"].value is None else float(b["t"].value)
    return SaturatedSolution(float(alpha), P, K, G, T, beta, slacks, t)


#: the cap on the scaled gains M~_j, Z~_j, in units of the plant's own gain scale (see :func:`build`)
GAIN_CAP = 10
#: equilibrate the gain-bound LMI at X0 (a diagonal congruence; see :func:`build`)
GAIN_EQUILIBRATE = True
