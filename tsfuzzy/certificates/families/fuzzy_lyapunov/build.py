"""The cvxpy side of :mod:`.fuzzy_lyapunov`: the LMIs in scaled states, and the search.

Scaled coordinates (a congruence, so what is proved does not depend on it):
x = D x~, u = Su u~; A~ = D^-1 A D, B~ = D^-1 B Su, K~ = Su^-1 K D. The
analysis variables (P~_k, R~, M~, N~) map back as P_k = D^-1 P~_k D^-1 (the
same for R, M and N); the synthesis variables (Pt_k, Rt, Y, Z_j) of the
scaled problem give P~_k = Y^-T Pt_k Y^-1, R~ = Y^-T Rt Y^-1, M~ = -Y^-T,
N~ = -mu Y^-T, K~_j = Z_j Y^-1, then the same map. Each problem maximizes
the strictness margin t (every LMI <= -t I, P_k >= t I, P_k + R >= t I),
with P_k <= I and entrywise bounds on the other variables (the LMIs are
homogeneous; the bounds are never part of what is proved). The point found
is re-checked in numpy in the user's coordinates
(:func:`.fuzzy_lyapunov.recheck_fuzzy`): only that re-check decides.

With Clarabel the problems are compiled directly (:mod:`tsfuzzy.lmi.direct`,
every constraint a PSD block; the normalization bounds are then spectral,
||M|| <= VAR_MAX): cvxpy's compile of these block LMIs took 20-100 times the
solve (about 50 s against 0.4 s for the 8-rule pendulum sector model). Other
solvers go through cvxpy. Each multiset's sum of Q_kij is formed with its
constant part (the sum of the G_ij, or of the A_i and B_i) summed first.
"""

from __future__ import annotations

from itertools import product
from typing import Any

import numpy as np

from ....lmi.direct import sym
from ....lmi.solvers import solve
from ...core.search import record, refine, rule_scalings, widen
from .lmis import FuzzySolution, rate_terms, rate_vertices, recheck_fuzzy, triples

__all__ = ["search", "max_rate", "why_not", "take_point", "new_log", "scaled_rules", "MUS", "VAR_MAX"]

#: the Finsler multipliers N = mu M of the synthesis, tried in turn (a line search, Mozelli et al. 2009)
MUS = tuple(float(v) for v in np.logspace(-3, 1, 9))
#: the largest entry of M~, N~ (analysis) or Y, Z_j (synthesis) in the scaled problem
VAR_MAX = 1e4



def scaled_rules(prob: dict, sc) -> tuple:
    """(A~, B~, K~) of the module notes in the scaling ``sc`` (K~ None without gains)."""
    d, s = sc.state, sc.input
    A = prob["A"] / d[None, :, None] * d[None, None, :]
    B = prob["B"] / d[None, :, None] * s[None, None, :]
    K = None if prob["K"] is None else prob["K"] / s[None, :, None] * d[None, None, :]
    return A, B, K


def _groups(prob: dict) -> list:
    """Per multiset {a, b, c} that fires together (:func:`.fuzzy_lyapunov.triples`): its label, the number
    of its orderings, how often each rule k is the P index, and the (i, j) of each ordering."""
    out = []
    for label, orders in triples(prob["r"], prob["pairs"], prob["max_active"]):
        count = np.zeros(prob["r"])
        for k, _, _ in orders:
            count[k] += 1
        out.append((label, len(orders), count, [(i, j) for _, i, j in orders]))
    return out


def _slack(prob: dict, n: int):
    """The slack R of the slack form (a cvxpy variable), or 0 for the vertex form."""
    import cvxpy as cp

    return cp.Variable((n, n), symmetric=True, name="R") if prob.get("vertices") is None else np.zeros((n, n))


def _rate_variables(prob: dict, P: list, R, phi, n: int, cons: list) -> list:
    """One symmetric variable per rate term of :func:`.lmis.rate_terms`, tied to it by an equality (each
    LMI then refers to the variable, not to its sum: cvxpy compiles faster)."""
    import cvxpy as cp

    out = []
    for _, S in rate_terms(P, R, phi, prob.get("vertices")):
        V = cp.Variable((n, n), symmetric=True)
        cons.append(V == S)
        out.append(V)
    return out


def _value(slot, n: int) -> np.ndarray:
    """A solved matrix, or 0 for the vertex form's absent slack."""
    return np.zeros((n, n)) if slot is None or isinstance(slot, np.ndarray) else np.asarray(slot.value, dtype=float)


def _psum(P, count):
    return sum(float(c) * P[k] for k, c in enumerate(count) if c)


def _analysis(prob: dict, sc, phi: np.ndarray) -> dict:
    """max t: every summed Q~ condition <= -t I, P~_k >= t I, P~_k + R~ >= t I.

    The sum of Q_kij over a multiset's orderings is formed with its constant
    part summed first (sum of G_ij) and phi a constant: cvxpy's compile time
    grows with the number of atoms (a parametrized or term-by-term build took
    100x the solve on an 8-rule model).
    """
    import cvxpy as cp

    n, r = prob["n"], prob["r"]
    A, B, K = scaled_rules(prob, sc)
    P = [cp.Variable((n, n), symmetric=True, name=f"P{k}") for k in range(r)]
    R = _slack(prob, n)
    cons: list = []
    M = cp.Variable((n, n), name="M")
    N = cp.Variable((n, n), name="N")
    G = [[A[i] - B[i] @ K[0 if K.shape[0] == 1 else j] for j in range(r)] for i in range(r)]
    t = cp.Variable(name="t")
    for S in _rate_variables(prob, P, R, phi, n, cons):
        for _, c, count, ij in _groups(prob):
            Gs = sum((G[i][j] for i, j in ij[1:]), G[ij[0][0]][ij[0][1]])  # no int 0 start: a matrix sum
            MG = M @ Gs
            off = _psum(P, count) + c * M - Gs.T @ N.T
            Q = cp.bmat([[c * S - MG - MG.T, off], [off.T, c * (N + N.T)]])
            cons.append(sym(Q) << -t * np.eye(2 * n))
    cons += [Pk >> t * np.eye(n) for Pk in P]
    cons += [sym(Pk + R) >> t * np.eye(n) for Pk in P] if prob.get("vertices") is None else []
    cons += [Pk << np.eye(n) for Pk in P] + [cp.abs(M) <= VAR_MAX, cp.abs(N) <= VAR_MAX, t <= 1]
    return dict(problem=cp.Problem(cp.Maximize(t), cons), P=P, R=R, M=M, N=N, t=t, phi=np.asarray(phi, float),
                sc=sc, mu=None)


def _synthesis(prob: dict, sc, phi: np.ndarray, mu: float) -> dict:
    """max t over (Pt_k, Rt, Y, Z_j) for fixed phi and mu: the summed blocks of the module notes <= -t I."""
    import cvxpy as cp

    n, m, r = prob["n"], prob["m"], prob["r"]
    A, B, _ = scaled_rules(prob, sc)
    P = [cp.Variable((n, n), symmetric=True, name=f"Pt{k}") for k in range(r)]
    R = _slack(prob, n)
    cons: list = []
    Y = cp.Variable((n, n), name="Y")
    Z = [cp.Variable((m, n), name=f"Z{j}") for j in range(1 if prob["common"] else r)]
    t = cp.Variable(name="t")
    for S in _rate_variables(prob, P, R, phi, n, cons):
        for _, c, count, ij in _groups(prob):
            Bz = np.zeros((len(Z), n, m))
            for i, j in ij:
                Bz[0 if len(Z) == 1 else j] += B[i]
            GY = sum(A[i] for i, _ in ij) @ Y - sum(Bz[j] @ Z[j] for j in range(len(Z)) if np.any(Bz[j]))
            off = _psum(P, count) - c * Y + mu * GY.T
            Q = cp.bmat([[c * S + GY + GY.T, off], [off.T, -c * mu * (Y + Y.T)]])
            cons.append(sym(Q) << -t * np.eye(2 * n))
    cons += [Pk >> t * np.eye(n) for Pk in P]
    cons += [sym(Pk + R) >> t * np.eye(n) for Pk in P] if prob.get("vertices") is None else []
    cons += [Pk << np.eye(n) for Pk in P] + [cp.abs(Y) <= VAR_MAX, t <= 1]
    cons += [cp.abs(Zj) <= VAR_MAX for Zj in Z]
    return dict(problem=cp.Problem(cp.Maximize(t), cons), P=P, R=R, Y=Y, Z=Z, t=t, phi=np.asarray(phi, float),
                mu=float(mu), sc=sc)


def _direct(prob: dict, sc, phi: np.ndarray, mu: float | None) -> dict:
    """The same problem for Clarabel without cvxpy (:mod:`tsfuzzy.lmi.direct`): every constraint a PSD
    block, evaluated in batch; the normalization bounds are spectral (||M|| <= VAR_MAX), not entrywise."""
    from ....lmi.direct import Slot, VarSpec, bmat_any, transpose

    n, m, r = prob["n"], prob["m"], prob["r"]
    A, B, K = scaled_rules(prob, sc)
    synthesis = mu is not None
    nz = (1 if prob["common"] else r) if synthesis else 0
    slack = prob.get("vertices") is None
    names = ["P%d" % k for k in range(r)] + (["R"] if slack else [])
    specs = [VarSpec(v, (n, n), True) for v in names]
    free = ["Y"] if synthesis else ["M", "N"]
    specs += [VarSpec(v, (n, n)) for v in free] + [VarSpec("Z%d" % j, (m, n)) for j in range(nz)]
    specs.append(VarSpec("t", ()))
    groups = _groups(prob)
    I_n, I2 = np.eye(n), np.eye(2 * n)

    def psd(v):
        P, t = [v["P%d" % k] for k in range(r)], v["t"]
        R = v["R"] if slack else 0.0 * P[0]
        out = []
        for (_, Pphi), (_, c, count, ij) in product(rate_terms(P, R, phi, prob.get("vertices")), groups):
            Ps = sum(float(w) * P[k] for k, w in enumerate(count) if w)
            if synthesis:
                Y, Z = v["Y"], [v["Z%d" % j] for j in range(nz)]
                GY = sum(A[i] for i, _ in ij) @ Y
                for i, j in ij:
                    GY = GY - B[i] @ Z[0 if nz == 1 else j]
                off = Ps - c * Y + mu * transpose(GY)
                Q = bmat_any([[c * Pphi + GY + transpose(GY), off], [transpose(off), -c * mu * (Y + transpose(Y))]])
            else:
                M, N = v["M"], v["N"]
                Gs = sum(A[i] - B[i] @ K[0 if K.shape[0] == 1 else j] for i, j in ij)
                MG = M @ Gs
                off = Ps + c * M - transpose(Gs) @ transpose(N)
                Q = bmat_any([[c * Pphi - MG - transpose(MG), off], [transpose(off), c * (N + transpose(N))]])
            out.append(-(Q + transpose(Q)) / 2 - t * I2)
        out += [Pk - t * I_n for Pk in P] + ([Pk + R - t * I_n for Pk in P] if slack else []) + [I_n - Pk for Pk in P]
        for name in free + ["Z%d" % j for j in range(nz)]:
            X = v[name]
            rows, cols = X.shape[-2], X.shape[-1]
            out.append(bmat_any([[VAR_MAX * np.eye(rows), X], [transpose(X), VAR_MAX * np.eye(cols)]]))
        out.append(1.0 - t)
        return out

    slots = {sp.name: Slot() for sp in specs}
    return dict(direct=(specs, psd, lambda v: -v["t"].reshape(-1)), slots=slots,
                P=[slots["P%d" % k] for k in range(r)], R=slots.get("R"), t=slots["t"],
                Y=slots.get("Y"), Z=[slots["Z%d" % j] for j in range(nz)], M=slots.get("M"), N=slots.get("N"),
                phi=np.asarray(phi, float), mu=mu, sc=sc)


def _solve(prob: dict, built: dict):
    """Solve a built problem (cvxpy, or the direct backend); the variables' ``value`` are set either way."""
    if "direct" not in built:
        return solve(built["problem"], prob["solver"])
    from ....lmi.direct import solve_direct

    specs, psd, objective = built["direct"]
    values, outcome = solve_direct(specs, psd, objective)
    for name, slot in built["slots"].items():
        slot.value = values[name] if outcome.group in ("solution", "inaccurate") else None
    return outcome


def _user(prob: dict, b: dict) -> FuzzySolution:
    """The solved point in user coordinates (see the module notes); LinAlgError when Y is singular."""
    d, s = b["sc"].state, b["sc"].input
    n = prob["n"]
    Di = 1.0 / d
    back = lambda S: np.asarray(S, dtype=float) * Di[:, None] * Di[None, :]  # noqa: E731
    phi = np.asarray(b["phi"], dtype=float)
    if b.get("Y") is not None:
        Y = np.asarray(b["Y"].value, dtype=float)
        Yi = np.linalg.inv(Y)
        mu = float(b["mu"])
        Pk = [sym(Yi.T @ np.asarray(P.value, dtype=float) @ Yi) for P in b["P"]]
        R = sym(Yi.T @ _value(b["R"], n) @ Yi)
        M, N = -Yi.T, -mu * Yi.T
        Kt = np.array([np.asarray(Z.value, dtype=float) @ Yi for Z in b["Z"]])
        K = Kt * s[None, :, None] * Di[None, None, :]
    else:
        mu = None
        Pk = [sym(np.asarray(P.value, dtype=float)) for P in b["P"]]
        R, M, N = sym(_value(b["R"], n)), b["M"].value, b["N"].value
        K = prob["K"]
    return FuzzySolution(P=np.array([sym(back(P)) for P in Pk]), R=sym(back(R)), M=back(M), N=back(N),
                         K=np.asarray(K, dtype=float), phi=phi, mu=mu, t=float(b["t"].value),
                         vertices=prob.get("vertices"))


def _scalings(prob: dict) -> list:
    """Given gains: the balancing of the closed loops first, then of the rules, then none; synthesis: the
    candidate scalings of :func:`tsfuzzy.lmi.scaling.candidate_scalings` (:func:`.core.search.rule_scalings`)."""
    return rule_scalings(prob["A"], prob["B"], prob["K"], enabled=prob["scale"], synthesis="candidates")


def new_log() -> dict[str, Any]:
    """A search's log before its first solve (:func:`take_point` fills it)."""
    return {"found": None, "group": "not run", "solver_status": "not run", "seconds": 0.0, "infeasible": 0,
            "solves": 0}


def search(prob: dict, phi: np.ndarray, tolerance: float) -> dict:
    """The first re-checked point for the rates ``phi``: per scaling (and, synthesizing, per mu in :data:`MUS`)."""
    out = new_log()
    synthesis = prob["K"] is None
    prob = dict(prob, vertices=rate_vertices(phi) if prob.get("rate_term") == "vertices" else None)
    for sc in _scalings(prob):
        for mu in (MUS if synthesis else (None,)):
            if prob["solver"] == "CLARABEL":  # compiled directly: cvxpy's compile is 20-100x the solve here
                built = _direct(prob, sc, phi, mu)
            else:
                built = _synthesis(prob, sc, phi, mu) if mu is not None else _analysis(prob, sc, phi)
            outcome = _solve(prob, built)
            t = None if built["t"].value is None else float(built["t"].value)
            if take_point(out, outcome, t, lambda: _user(prob, built),
                          lambda sol: recheck_fuzzy(prob, sol, tolerance, built["sc"].state), built["sc"]):
                return out
    out["why"] = why_not(out, tolerance, (
        f"the solver proved the fuzzy Lyapunov LMIs infeasible (solver: {out['solver_status']}) in every scaling"
        + (" and for every multiplier mu tried" if synthesis else "")
        + f", with P_k <= I and |entries| <= {VAR_MAX:g}: no V = x^T (sum_k h_k P_k) x of these conditions "
        "exists for these rate bounds within those bounds"), "(with the normalization of the solve)")
    return out


def take_point(out: dict, outcome, t: float | None, solution, recheck, scaling) -> bool:
    """Enter one solve in a search's log ``out``; when it gave a point with margin t > 0, map it back
    (``solution()``; a singular matrix skips it) and re-check it (``recheck(sol)`` -> passed, worst, rows).
    True when it passed (``out["found"]`` is then set)."""
    record(out, outcome)
    out["solves"] += 1
    if t is None or outcome.group not in ("solution", "inaccurate"):
        out["infeasible"] += outcome.group == "infeasible"
        return False
    out["best_t"] = max(out.get("best_t", -np.inf), t)
    if t <= 0:
        return False
    try:
        sol = solution()
    except np.linalg.LinAlgError:
        return False
    passed, worst, rows = recheck(sol)
    out.update(last=sol, worst=worst, rows=rows)
    if passed:
        out["found"] = dict(solution=sol, worst=worst, rows=rows, scaling=scaling)
    return bool(passed)


def why_not(out: dict, tolerance: float, infeasible: str, form: str) -> str:
    """The sentence a search that found no certified point ends with, from its log ``out``: ``infeasible``
    when every solve was proved infeasible, else the margin, the re-check or the solver status."""
    best = out.get("best_t")
    if out["infeasible"] == out["solves"]:
        return infeasible
    if best is not None and best <= 0:
        return (f"the largest strictness margin the solver found is t = {best:.3g} <= 0 {form}: the conditions "
                "are not strictly feasible for these rate bounds")
    if out.get("last") is not None:
        return (f"every solved point failed the numpy re-check (worst margin {out['worst']:.3g} < tolerance "
                f"{tolerance:g}): numerically marginal, not certified")
    return f"no solve gave a solution (last solver status: {out['solver_status']}); not proved infeasible"


def max_rate(prob: dict, tolerance: float, *, lo: float = 1e-4, hi: float = 1e4, steps: int = 12,
             search_at=None) -> dict:
    """The largest uniform phi that certifies, by bisection on log phi (feasibility is monotone: a smaller
    phi gives a smaller P_phi, since P_k + R >= 0). The result of the largest certified phi, with
    ``phi_max`` (certified) and ``phi_fail`` (the smallest phi tried that failed, or None)."""
    r = prob["r"]
    seconds = [0.0]

    def run(p: float) -> dict:
        res = search_at(prob, np.full(r, p), tolerance)
        seconds[0] += res["seconds"]
        return res

    tried: list[tuple[float, dict]] = []  # (phi, result), in the order tried

    def passes(p: float) -> bool:
        tried.append((p, run(p)))
        return tried[-1][1]["found"] is not None

    up = passes(1.0)
    widen(passes, 1.0, 4.0, hi if up else lo, upward=up)
    good = [(q, res) for q, res in tried if res["found"] is not None]
    bad = [q for q, res in tried if res["found"] is None]
    if not good:
        return dict(tried[-1][1], phi_max=None, phi_fail=min(bad), seconds=seconds[0])
    g, res_good = max(good, key=lambda item: item[0])
    b = min((q for q in bad if q > g), default=None)
    if b is not None:
        g, b = refine(passes, g, b, steps=steps, done=lambda good, bad: bad / good < 1.01, geometric=True)
        res_good = next(res for q, res in reversed(tried) if q == g and res["found"] is not None)
    return dict(res_good, phi_max=g, phi_fail=b, seconds=seconds[0])
