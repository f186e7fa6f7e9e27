"""The cvxpy side of :mod:`.cost`: the guaranteed-cost LMIs, the search and the re-check.

Scaled coordinates (a congruence, so what is proved does not depend on it):
x = D x~, u = S u~, and the weights divided by one number sigma, so that
J = sigma J~. Synthesis solves for (X~, M~_j), analysis for P~ with the
gains fixed; each solve is made twice (the optimum f*, then the most interior
point with f <= (1 + delta) f*). Every certificate comes from an analysis
point, re-checked in numpy in the user's coordinates (:func:`recheck_cost`).

The scalings tried (:func:`scalings`): those of
:func:`~tsfuzzy.lmi.scaling.candidate_scalings`, the iterated balance, and the
units the weights define (Q~, R~ with unit diagonals); the certified point
with the smallest bound over all is kept. Measured on one rule, 3 states, in
units 10^(k (i - 1)) with the same cost (k = -4..4): the bound was up to 3.05
times the LQR cost with the first three, and is within 4e-4 of it with all.
A synthesized bound more than :data:`~tsfuzzy.certificates.families.cost.cost.LOOSE` times the
synthesis LMIs' own optimum is stated in the reasons as possibly loose.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterator

import cvxpy as cp
import numpy as np

from ....lmi.direct import sym
from ....lmi.scaling import Scaling, candidate_scalings
from ....lmi.solvers import solve
from ...core.search import CLEAR, first_clear_pass, record
from ...core.verify import EPS, check_negative, definiteness_margin, project_psd, rounding_error

__all__ = ["Problem", "search", "bound", "recheck_cost", "scalings", "iterated_balance", "weight_scaling", "DELTAS",
           "FREE_CAP", "BRACKET"]

#: the relaxations of the objective's optimum tried by the centering solve, in turn
DELTAS = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 0.5)
#: the cap of the last centering solve, objective free (in the scaled, normalized problem)
FREE_CAP = 1e6
#: when step 1 fails, f* is bracketed by centering solves to within this factor
BRACKET = 1.05



@dataclass(frozen=True, eq=False)
class Problem:
    """The validated problem in the user's coordinates."""

    As: np.ndarray
    Bs: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    setup: Any
    objective: str
    x0: np.ndarray | None
    solver: str

    @property
    def n(self) -> int:
        return self.As.shape[1]

    @property
    def m(self) -> int:
        return self.Bs.shape[2]

    @property
    def r(self) -> int:
        return self.As.shape[0]


def iterated_balance(As, Bs, passes: int = 8) -> Scaling:
    """:func:`~tsfuzzy.lmi.scaling.balance` applied again to the rules it balanced, until it changes nothing.

    One pass leaves wide units only partly balanced (the faint coupling that
    protects an integrator caps what one pass can undo: measured, rules in
    units 1e4 apart per state came out 3e4, not 1e8, apart); the composition
    of a few passes recovers them. Powers of two throughout (exact).
    """
    from ....lmi.scaling import balance, input_scale

    d, s = np.ones(As.shape[1]), np.ones(Bs.shape[2])
    for _ in range(passes):
        step = balance(*Scaling(d, s).rules(As, Bs))
        if np.all(step.state == 1.0):
            break
        d = d * step.state
    return Scaling(d, input_scale(As, Bs, d), "iterated balance")


def weight_scaling(Q: np.ndarray, R: np.ndarray) -> Scaling | None:
    """The units the cost's weights define: x_k = d_k x~_k with d_k = 1 / sqrt(Q_kk), u_l = s_l u~_l with
    s_l = 1 / sqrt(R_ll) (powers of two, exact), so that Q~ and R~ have unit diagonals; None when some Q_kk is 0.

    In these units the cost weighs every state alike, so the bounded X~ of the
    synthesis (X~ <= 1e6 I) does not truncate P in a direction the cost barely
    weighs (measured: a 3-state model in units 1e4 apart per state, with the
    same cost in those units, got a bound 3.6 times that of its own units).
    """
    q, r = np.diag(Q), np.diag(R)
    if not (np.all(q > 0) and np.all(r > 0)):
        return None
    return Scaling(2.0 ** np.round(-0.5 * np.log2(q)), 2.0 ** np.round(-0.5 * np.log2(r)), "cost-weight units")


def scalings(prob: Problem, enabled: bool) -> list:
    """The candidates of :func:`~tsfuzzy.lmi.scaling.candidate_scalings`, then the iterated balance and the
    cost's own units (:func:`weight_scaling`) when they are other ones (the search keeps the best certified
    point over all, so a candidate can only help)."""
    out = list(candidate_scalings(prob.As, prob.Bs, enabled=enabled))
    if enabled:
        for extra in (iterated_balance(prob.As, prob.Bs), weight_scaling(prob.Q, prob.R)):
            if extra is not None and not any(extra.same_as(o) for o in out):
                out.insert(1, extra)
    return out


def _scaled(prob: Problem, sc: Scaling):
    """A~, B~, Q~ = D Q D / sigma, R~ = S R S / sigma, sigma (x = D x~, u = S u~, J = sigma J~)."""
    d, s = sc.state, sc.input
    A, B = sc.rules(prob.As, prob.Bs)
    Qt, Rt = prob.Q * d[:, None] * d[None, :], prob.R * s[:, None] * s[None, :]
    sigma = max(float(np.linalg.norm(Qt, 2)), float(np.linalg.norm(Rt, 2)))
    return A, B, sym(Qt / sigma), sym(Rt / sigma), sigma


def _direction(prob: Problem) -> np.ndarray:
    """x0 / ||x0||: the bound x0^T P x0 is homogeneous of degree 2 in x0, so the P that minimizes it depends on
    x0's direction only; solving with the unit direction keeps the solver's numbers O(1) whatever ||x0||."""
    x0 = np.asarray(prob.x0, dtype=float)
    x0 = x0 / np.abs(x0).max()  # (no overflow in the norm)
    return x0 / np.linalg.norm(x0)


def _objective_lmis(prob: Problem, d, F_of_X=None, P=None):
    """(f, constraints): the objective in the scaled variable (X~ for synthesis, P~ for analysis)."""
    n = prob.n
    Dinv = np.diag(1.0 / d)
    if P is not None:  # analysis: linear in P~ (user P = sigma D^-1 P~ D^-1)
        if prob.objective == "x0":
            x0 = _direction(prob) / d
            return x0 @ P @ x0, []
        if prob.objective == "trace":
            return cp.sum(cp.multiply(np.diag(Dinv) ** 2, cp.diag(P))), []
        lam = cp.Variable(name="lam")
        return lam, [sym(Dinv @ P @ Dinv) << lam * np.eye(n)]
    X = F_of_X
    if prob.objective == "x0":
        W = (_direction(prob) / d)[:, None]
        g = cp.Variable((1, 1), name="gamma")
        return g[0, 0], [sym(cp.bmat([[g, W.T], [W, X]])) >> 0]
    if prob.objective == "trace":
        Z = cp.Variable((n, n), symmetric=True, name="Z")
        return cp.trace(Z), [sym(cp.bmat([[Z, Dinv], [Dinv, X]])) >> 0]
    lam = cp.Variable(name="lam")
    return lam, [sym(cp.bmat([[lam * np.eye(n), Dinv], [Dinv, X]])) >> 0]


def _build(prob: Problem, sc: Scaling, K: np.ndarray | None, centered: bool, eps: float = 0.0) -> dict:
    """The cvxpy problem of one solve: step 1 (min f, LMIs <= -eps I) or centering (max t, f <= cap).

    Step 1 only finds the optimum f* (the infimum: eps = 0 by default, so
    that no fixed strictness distorts a badly scaled problem); what is
    certified is a centered point, whose margin t the re-check confirms.
    """
    A, B, Qt, Rt, sigma = _scaled(prob, sc)
    d, s = sc.state, sc.input
    n, m, r = prob.n, prob.m, prob.r
    setup, rel = prob.setup, prob.setup.relaxation
    t = cp.Variable(name="t") if centered else None
    strict: Any = t if centered else eps
    cap = cp.Parameter(name="cap", value=1.0)
    if K is None:
        X = cp.Variable((n, n), symmetric=True, name="X")
        Ms = [cp.Variable((m, n), name=f"M{j}") for j in range(1 if setup.common_gain else r)]
        w, V = np.linalg.eigh(Qt)
        keep = w > 1e-12 * max(float(w.max()), 1e-300)
        L = V[:, keep] * np.sqrt(w[keep])
        p = L.shape[1]
        wr, Vr = np.linalg.eigh(Rt)
        Rh = sym((Vr * np.sqrt(wr)) @ Vr.T)
        size = n + p + m

        def U(i, j):
            Mj = Ms[0 if len(Ms) == 1 else j]
            AX = A[i] @ X - B[i] @ Mj
            rows = [[AX + AX.T, X @ L, (Rh @ Mj).T] if p else [AX + AX.T, (Rh @ Mj).T]]
            if p:
                rows.append([L.T @ X, -np.eye(p), np.zeros((p, m))])
                rows.append([Rh @ Mj, np.zeros((m, p)), -np.eye(m)])
            else:
                rows.append([Rh @ Mj, -np.eye(m)])
            return sym(cp.bmat(rows))

        var = X
        f, obj_cons = _objective_lmis(prob, d, F_of_X=X)
        set_cons = [X >> strict * np.eye(n), X << 1e6 * np.eye(n)]
    else:
        P = cp.Variable((n, n), symmetric=True, name="P")
        Kt = K / s[None, :, None] * d[None, None, :]
        Ms = []
        size = n + m

        def U(i, j):
            Kj = Kt[0 if Kt.shape[0] == 1 else j]
            PG = P @ (A[i] - B[i] @ Kj)
            return sym(cp.bmat([[PG + PG.T + Qt, Kj.T @ Rt], [Rt @ Kj, -Rt]]))

        var = P
        f, obj_cons = _objective_lmis(prob, d, P=P)
        set_cons = [P >> strict * np.eye(n), P << 1e6 * np.eye(n)]
    slacks = {sp.name: cp.Variable((size, size), symmetric=(sp.kind == "sym"), name=sp.name)
              for sp in rel.slacks(r)}
    conds = rel.conditions(U, slacks, r, setup.pairs, setup.max_active, setup.degree,
                           lambda rows: sym(cp.bmat(rows)))
    cons = [C << -strict * np.eye(C.shape[0]) for _, C in conds]
    cons += [slacks[sp.name] >> 0 for sp in rel.slacks(r) if sp.psd]
    cons += set_cons + obj_cons
    problem = cp.Problem(cp.Maximize(t) if centered else cp.Minimize(f), cons + ([f <= cap] if centered else []))
    return dict(problem=problem, var=var, Ms=Ms, slacks=slacks, t=t, f=f, cap=cap, sigma=sigma)


def _user_point(prob: Problem, sc: Scaling, b: dict, K: np.ndarray | None):
    """(P, K, slacks) in the user's coordinates from a solved build."""
    d, s, sigma = sc.state, sc.input, b["sigma"]
    V = sym(np.asarray(b["var"].value, dtype=float))
    if K is None:  # synthesis: X~ -> P~ = X~^-1; M~_j -> K~_j = M~_j X~^-1 -> K_j = S K~_j D^-1
        Pt = sym(np.linalg.inv(V))
        Kt = np.array([np.linalg.solve(V, np.asarray(M.value, dtype=float).T).T for M in b["Ms"]])
        return sigma * Pt / d[:, None] / d[None, :], Kt * s[None, :, None] / d[None, None, :], {}
    L = np.concatenate([1.0 / d, 1.0 / s])  # U_user = sigma L U~ L, L = diag(D^-1, S^-1)
    slacks = {k: sigma * np.asarray(v.value, dtype=float) * L[:, None] * L[None, :] for k, v in b["slacks"].items()}
    return sigma * V / d[:, None] / d[None, :], K, slacks


def recheck_cost(prob: Problem, sc: Scaling, P, K, slacks, tolerance: float):
    """Every LMI in numpy, user coordinates, analysis form, with a rounding bound: (passed, worst, rows)."""
    rel, setup = prob.setup.relaxation, prob.setup
    sl = {k: v.copy() for k, v in slacks.items()}
    for spec in rel.slacks(prob.r):
        if spec.psd:
            sl[spec.name] = project_psd(sl[spec.name])

    def blocks(mag):
        Pm = np.abs(P) if mag else P

        def U(i, j):
            Kj = K[0 if K.shape[0] == 1 else j]
            if mag:
                PG = Pm @ (np.abs(prob.As[i]) + np.abs(prob.Bs[i]) @ np.abs(Kj))
                M = np.block([[PG + PG.T + np.abs(prob.Q), np.abs(Kj).T @ np.abs(prob.R)],
                              [np.abs(prob.R) @ np.abs(Kj), np.abs(prob.R)]])
            else:
                PG = P @ (prob.As[i] - prob.Bs[i] @ Kj)
                M = np.block([[PG + PG.T + prob.Q, Kj.T @ prob.R], [prob.R @ Kj, -prob.R]])
            return (M + M.T) / 2
        return U

    def conds(mag, sign=1.0):
        S = {k: (sign * np.abs(v) if mag else v) for k, v in sl.items()}
        return rel.conditions(blocks(mag), S, prob.r, setup.pairs, setup.max_active, setup.degree, np.block)

    main = conds(False)
    mags = [np.maximum(np.abs(a), np.abs(b)) for (_, a), (_, b) in zip(conds(True, 1.0), conds(True, -1.0))]
    errors = [rounding_error(M) for M in mags]
    ok, worst, rows = check_negative(main, tolerance, congruence=np.concatenate([sc.state, sc.input]),
                                     errors=errors)
    pm = definiteness_margin(P, sc.state, rounding_error(P))
    return ok and pm >= tolerance, min(worst, pm), [("P > 0", pm)] + list(rows)


def _interior(center, cap, prob, out) -> bool:
    """Solve the centering problem at ``cap``: True when it has a strictly feasible point (t > 0)."""
    center["cap"].value = cap
    o = solve(center["problem"], prob.solver)
    record(out, o)
    return bool(o.has_solution and center["t"].value is not None and center["t"].value > 0)


def _bracket(center, prob, out) -> float | None:
    """f* when step 1 gave none: the smallest cap (to a factor BRACKET) at which the centering problem is still
    strictly feasible, found from the free point's f down by factors of 10, then bisected in log; None when
    not even the free cap is."""
    if not _interior(center, FREE_CAP, prob, out) or center["f"].value is None:
        return None
    hi = max(float(center["f"].value), 1e-300)
    lo: float | None = None
    for _ in range(30):  # down by decades until no strictly feasible point is left
        if not _interior(center, hi / 10, prob, out):
            lo = hi / 10
            break
        hi = min(hi / 10, max(float(center["f"].value), 1e-300))
    if lo is None:
        return hi
    low: float = lo  # (a float from here on)
    while hi / low > BRACKET:
        mid = np.sqrt(hi * low)
        if _interior(center, mid, prob, out):
            hi = mid
        else:
            low = mid
    out["bracket"] = (low, hi)
    return low


def _centered_points(prob, sc, K, out):
    """Yield each centered point (P, K, slacks) at f <= (1 + delta) f*, delta in DELTAS, then the free one.

    f* is step 1's optimum (an inaccurate one too: it only sets the caps).
    When step 1 gives none (a solver error or no value), f* is bracketed by
    centering solves (:func:`_bracket`: the smallest cap with a strictly
    feasible point, to a factor :data:`BRACKET`), so that the bound is not
    the free point's, which may be orders of magnitude above the optimum. The
    last point is the most interior one with the objective free (cap
    FREE_CAP): a bound that is looser but certifiable when f* is too
    optimistic for any centered point to pass the re-check.
    """
    step1 = _build(prob, sc, K, False)
    o = solve(step1["problem"], prob.solver)
    record(out, o)
    out.setdefault("step1", []).append((sc.method, o.group, o.solver_status))
    fstar = None
    if o.group in ("solution", "inaccurate") and step1["f"].value is not None:
        fstar = float(step1["f"].value)
    center = _build(prob, sc, K, True)
    out.pop("bracket", None)
    out.pop("step1_failed", None)
    if fstar is None:
        fstar = _bracket(center, prob, out)
        out["step1_failed"] = o.solver_status
    caps = [] if fstar is None else [fstar + delta * max(abs(fstar), 1e-300) for delta in DELTAS]
    caps.append(FREE_CAP if fstar is None else max(FREE_CAP, 1e3 * abs(fstar)))
    for cap in caps:
        if not _interior(center, cap, prob, out):
            continue
        out["t"] = float(center["t"].value)
        yield _user_point(prob, sc, center, K)


def _analysis(prob, sc, K, tolerance, out):
    """The first re-checked analysis point for gains K with margin >= 10 tol, else the first pass, else None."""
    def points() -> Iterator[dict | None]:
        for P, Kc, slacks in _centered_points(prob, sc, K, out):
            passed, worst, rows = recheck_cost(prob, sc, P, Kc, slacks, tolerance)
            out.update(last=(P, Kc), worst=worst, rows=rows)
            yield dict(P=P, K=Kc, slacks=slacks, worst=worst, rows=rows, scaling=sc, t=out.get("t"),
                       step1_failed=out.get("step1_failed"), bracket=out.get("bracket")) if passed else None

    return first_clear_pass(points(), lambda found: found["worst"], tolerance)


def search(prob: Problem, K: np.ndarray | None, tolerance: float, scale: bool) -> dict:
    """Over every candidate scaling: (synthesis: gains from a centered point, then) analysis and re-check.

    A scaling changes how well the solver resolves the optimum, never what is
    proved (the re-check is in the user's coordinates), so the certified
    point with the smallest bound is kept (a clear pass, margin >= 10 tol,
    before a bare one).
    """
    out: dict = {"seconds": 0.0, "group": "not run", "solver_status": "not run", "found": None}
    best = None
    for sc in scalings(prob, scale):
        out.setdefault("scaling", sc)
        found = None
        if K is not None:
            found = _analysis(prob, sc, K, tolerance, out)
        else:
            for Ps, Ks, _ in _centered_points(prob, sc, None, out):
                if not np.all(np.isfinite(Ks)):
                    continue
                with np.errstate(all="ignore"):
                    b_s = bound(prob, Ps)  # the synthesis LMIs' own value (not re-checked: an estimate of f*)
                if np.isfinite(b_s) and b_s > 0:
                    out["synthesis_bound"] = min(out.get("synthesis_bound", np.inf), b_s)
                got = _analysis(prob, sc, Ks, tolerance, out)
                if got is None:
                    continue
                clear = got["worst"] >= CLEAR * tolerance
                if found is None or (not clear, bound(prob, got["P"])) < (found["worst"] < CLEAR * tolerance,
                                                                          bound(prob, found["P"])):
                    found = got
                # done when the analysis of these gains is clear and close to the synthesis point's own bound
                if clear and bound(prob, got["P"]) <= (1 + 1e-2) * bound(prob, Ps):
                    break
        if found is None:
            continue
        key = (found["worst"] < CLEAR * tolerance, bound(prob, found["P"]))
        if best is None or key < best[0]:
            best = (key, found)
    if best is not None:
        out["found"] = best[1]
        out["scaling"] = best[1]["scaling"]
    return out


def bound(prob: Problem, P: np.ndarray) -> float:
    """The certified value of the objective from the re-checked P, rounded up by a bound of its rounding."""
    n, e = prob.n, float(EPS)
    if prob.x0 is not None:  # objective "x0"
        x0 = prob.x0
        return float(x0 @ P @ x0) + 4 * (n + 2) * e * float(np.abs(x0) @ np.abs(P) @ np.abs(x0))
    if prob.objective == "trace":
        return float(np.trace(P)) + 2 * n * e * float(np.abs(np.diag(P)).sum())
    return float(np.linalg.eigvalsh(P).max()) * (1 + 16 * n * e) + 16 * n * e * float(np.abs(P).max())
