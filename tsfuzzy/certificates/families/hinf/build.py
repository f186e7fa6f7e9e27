"""The cvxpy side of :mod:`.hinf`: the L2-gain LMIs in scaled coordinates, and the search.

Scaled coordinates (a congruence, so what is proved does not depend on it):
x = D x~, u = Su u~ (w and z are not scaled, so gamma is the same);
A~ = D^-1 A D, B~ = D^-1 B Su, E~ = D^-1 E, C~ = C D, D~ = D Su. Per state
scaling, gamma* is minimized (every LMI <= -1e-7 I), then the most interior
point (max t, every LMI <= -t I, X~ >= t I) with gamma <= (1 + delta) gamma*
is mapped back and re-checked in numpy (:func:`.hinf.recheck_hinf`), delta
from :data:`DELTAS` in turn. A synthesis is then polished: the gains of the
points nearest the pass are certified again with K fixed (:func:`polish`).
"""

from __future__ import annotations

from typing import Any, Iterator

import numpy as np

from ....lmi.scaling import balance, identity
from ....lmi.solvers import solve
from .lmis import HinfSolution, recheck_hinf
from ....lmi.direct import sym
from ...core.gain_terms import gain_terms
from ...core.search import CLEAR, first_clear_pass, record, rule_scalings

__all__ = ["search", "polish", "DELTAS", "POLISH_POINTS", "X_MAX"]

#: relative slacks of gamma over the optimum tried by the centering step, in turn
DELTAS = (1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 3e-1)
#: how many synthesized points (nearest the certified one) are certified again with their gains fixed
POLISH_POINTS = 3
#: the largest entry of the scaled X~ (keeps the problem bounded; never part of what is proved)
X_MAX = 1e6


# --- the cvxpy side, in scaled coordinates ------------------------------------------------------------
def _build(prob: dict, sc, centered: bool) -> dict[str, Any]:
    """The cvxpy problem (min gamma, or the centering step max t with gamma <= cap) in the scaling ``sc``."""
    import cvxpy as cp

    d, s = sc.state, sc.input
    n, r, q, p = prob["n"], prob["r"], prob["q"], prob["p"]
    A = prob["A"] / d[None, :, None] * d[None, None, :]
    B = prob["B"] / d[None, :, None] * s[None, None, :]
    E = prob["E"] / d[None, :, None]
    Cs, Ds = prob["C"] * d[None, :], prob["D"] * s[None, :]
    X = cp.Variable((n, n), symmetric=True, name="X")
    Ms = gain_terms(prob, X, d, s)
    gamma = cp.Variable(name="gamma")
    size = n + q + p
    rel = prob["relaxation"]
    slacks = {sp.name: cp.Variable((size, size), symmetric=(sp.kind == "sym"), name=sp.name) for sp in rel.slacks(r)}

    def U(i, j):
        Mj = Ms[0 if len(Ms) == 1 else j]
        AX = A[i] @ X - B[i] @ Mj
        Z = Cs @ X - Ds @ Mj
        return sym(cp.bmat([[AX + AX.T, E[i], Z.T],
                             [E[i].T, -gamma * np.eye(q), np.zeros((q, p))],
                             [Z, np.zeros((p, q)), -gamma * np.eye(p)]]))

    conds = rel.conditions(U, slacks, r, prob["pairs"], prob["max_active"], prob["degree"],
                           lambda rows: sym(cp.bmat(rows)))
    t: Any = cp.Variable(name="t") if centered else None
    cap = cp.Parameter(name="cap", value=1.0)
    strict: Any = t if centered else 1e-7
    slack_floor: Any = t if centered else 0.0
    cons = [Cd << -strict * np.eye(Cd.shape[0]) for _, Cd in conds]
    # a PSD slack strictly inside too (>= t I) when centering, so that the re-check's projection leaves it alone
    cons += [slacks[sp.name] >> slack_floor * np.eye(size) for sp in rel.slacks(r) if sp.psd]
    cons += [X >> strict * np.eye(n), X << X_MAX * np.eye(n)]
    problem = cp.Problem(cp.Maximize(t), cons + [gamma <= cap]) if centered else cp.Problem(cp.Minimize(gamma), cons)
    return dict(problem=problem, X=X, Ms=Ms, gamma=gamma, slacks=slacks, t=t, cap=cap, sc=sc)


def _user(prob: dict, b: dict) -> HinfSolution:
    """The solved point in user coordinates (X = D X~ D, M_j = Su M~_j D; slacks Y = L^T Y~ L)."""
    from scipy.linalg import block_diag

    d, s = b["sc"].state, b["sc"].input
    X = sym(np.asarray(b["X"].value, dtype=float)) * d[:, None] * d[None, :]
    P = sym(np.linalg.inv(X))
    if prob["K"] is None:
        Ms = [np.asarray(M.value, dtype=float) * s[:, None] * d[None, :] for M in b["Ms"]]
        K = np.array([np.linalg.solve(X.T, Mj.T).T for Mj in Ms])
    else:
        K = prob["K"]
    # U_analysis(user) = L^T U~ L with L = diag(D P, I_q, I_p): the same congruence maps every slack
    L = block_diag(np.diag(d) @ P, np.eye(prob["q"] + prob["p"]))
    slacks = {k: L.T @ np.asarray(v.value, dtype=float) @ L for k, v in b["slacks"].items()}
    t = None if b["t"] is None or b["t"].value is None else float(b["t"].value)
    return HinfSolution(float(b["gamma"].value), P, K, slacks, t)


# --- the search ---------------------------------------------------------------------------------------
def _centered(prob: dict, center: dict, gstar: float, tolerance: float, out: dict,
              deltas: tuple = DELTAS) -> dict | None:
    """The most interior point with gamma <= (1 + delta) gamma*, per delta; the first clear pass, else any pass."""
    def points() -> Iterator[dict | None]:
        for delta in deltas:
            center["cap"].value = float(gstar + delta * max(abs(gstar), 1e-9))
            o = solve(center["problem"], prob["solver"])
            record(out, o)
            if not o.has_solution or center["X"].value is None:
                yield None
                continue
            try:
                sol = _user(prob, center)
            except np.linalg.LinAlgError:
                yield None
                continue
            passed, worst, rows = recheck_hinf(prob, sol, tolerance, center["sc"].state)
            out.update(last=sol, worst=worst, rows=rows)
            out.setdefault("points", []).append((sol, worst))
            yield dict(solution=sol, worst=worst, rows=rows, gstar=gstar, scaling=center["sc"]) if passed else None

    return first_clear_pass(points(), lambda found: found["worst"], tolerance)


def _scalings(prob: dict) -> list:
    """The state scalings tried in turn: with gains given, the balancing of the closed loops A_i - B_i K_j
    first; then that of the rules; then none (:func:`.core.search.rule_scalings`)."""
    return rule_scalings(prob["A"], prob["B"], prob["K"], enabled=prob["scale"], synthesis="balance")


def search(prob: dict, tolerance: float, scalings: list | None = None, deltas: tuple = DELTAS) -> dict:
    """gamma* then the centering step in each of ``scalings`` (default :func:`_scalings`) in turn: the first
    certified point."""
    scalings = _scalings(prob) if scalings is None else scalings
    out: dict[str, Any] = {"found": None, "group": "not run", "solver_status": "not run", "seconds": 0.0,
                           "why": "no point was solved"}
    infeasible = 0
    for sc in scalings:
        step1 = _build(prob, sc, False)
        o = solve(step1["problem"], prob["solver"])
        record(out, o)
        if o.group == "infeasible":
            infeasible += 1
            continue
        if o.group not in ("solution", "inaccurate") or step1["gamma"].value is None:
            continue
        found = _centered(prob, _build(prob, sc, True), float(step1["gamma"].value), tolerance, out, deltas)
        if found is not None:
            out["found"] = found
            return out
        out["why"] = "every solved point failed the numpy re-check (numerically marginal)"
    if infeasible == len(scalings):
        out["why"] = (f"the solver proved the L2-gain LMIs infeasible (solver: {out['solver_status']}) in every "
                      f"scaling tried, with 1e-7 I <= X~ <= {X_MAX:g} I and margin 1e-7: no quadratic V of this "
                      "relaxation gives a finite gamma" + (" for these gains" if prob["K"] is not None else "")
                      + " within those bounds")
    elif out["why"] == "no point was solved":
        out["why"] = f"no solve gave a solution (last solver status: {out['solver_status']}); not proved infeasible"
    return out


def polish(prob: dict, res: dict, tolerance: float) -> dict:
    """Synthesis: the gains of each centered point (smallest delta first) certified again with K fixed.

    With K given the LMIs are in P alone and far better conditioned than in
    (X, M_j): the analysis of a synthesized K certifies a gamma at most the
    synthesis' own, usually nearer the optimum (the synthesis may have had to
    relax gamma by a larger delta to pass its re-check). The first analysis
    that improves on the synthesis' gamma with at least its margin (or 10x
    the tolerance) replaces its result; the gains are synthesized ones either way.
    """
    found = res["found"]
    best = np.inf if found is None else found["solution"].gamma
    floor = CLEAR * tolerance if found is None else found["worst"]  # never a thinner margin than the synthesis'
    # the points nearest the pass (a point whose own re-check is hopeless, worst <= 0, has gains too large to
    # certify either way): at most POLISH_POINTS of them, smallest gamma first
    near = [sol for sol, worst in res.get("points", []) if worst > 0 and sol.gamma <= best
            and np.all(np.isfinite(sol.K))]
    for sol in sorted(near, key=lambda v: v.gamma)[-POLISH_POINTS:]:
        prob2 = dict(prob, K=sol.K, common=sol.K.shape[0] == 1)
        again = search(prob2, tolerance)
        res["seconds"] += again["seconds"]
        f2 = again["found"]
        if f2 is not None and f2["solution"].gamma < best and f2["worst"] >= min(CLEAR * tolerance, floor):
            f2["gstar_synthesis"] = found["gstar"] if found is not None else None
            return dict(res, found=f2, group=again["group"], solver_status=again["solver_status"])
    return res


def stability_margin(prob: dict) -> tuple[float | None, str]:
    """The explanation of a failed L2-gain certificate: the largest margin t of quadratic stability alone.

    The same relaxation's LMIs without the disturbance and the performance
    output, in the balanced scaling: He(A~_i X~ - B~_i M~_j) (or with the
    gains given) in the relaxation, <= -t I, X~ >= t I, trace(X~) = 1. As gamma grows,
    the bounded-real LMIs tend to exactly these (a Schur complement: the
    terms in E_i and C - D K_j are divided by gamma), so some finite gamma is
    certifiable if and only if t > 0 here: t <= 0 says stability itself
    binds, t > 0 that the L2-gain LMIs failed for numerical reasons (a gamma
    beyond what X~ <= X_MAX resolves, or a re-check margin). Returns
    (t or None, the solver's status); t is not re-checked (it explains, it
    does not certify).
    """
    import cvxpy as cp

    sc = balance(prob["A"], prob["B"]) if prob["scale"] else identity(prob["n"], prob["m"])
    d, s = sc.state, sc.input
    n, r = prob["n"], prob["r"]
    A = prob["A"] / d[None, :, None] * d[None, None, :]
    B = prob["B"] / d[None, :, None] * s[None, None, :]
    X = cp.Variable((n, n), symmetric=True, name="X")
    Ms = gain_terms(prob, X, d, s)
    rel = prob["relaxation"]
    slacks = {sp.name: cp.Variable((n, n), symmetric=(sp.kind == "sym"), name=sp.name) for sp in rel.slacks(r)}

    def U(i, j):
        AX = A[i] @ X - B[i] @ Ms[0 if len(Ms) == 1 else j]
        return sym(AX + AX.T)

    conds = rel.conditions(U, slacks, r, prob["pairs"], prob["max_active"], prob["degree"],
                           lambda rows: sym(cp.bmat(rows)))
    t = cp.Variable(name="t")
    cons = [C << -t * np.eye(C.shape[0]) for _, C in conds]
    cons += [slacks[sp.name] >> 0 for sp in rel.slacks(r) if sp.psd]
    cons += [X >> t * np.eye(n), cp.trace(X) == 1, t <= 1]  # trace(X) = 1: infeasible means t < 0, not t = 0
    o = solve(cp.Problem(cp.Maximize(t), cons), prob["solver"])
    return (float(t.value) if o.has_solution and t.value is not None else None), o.solver_status
