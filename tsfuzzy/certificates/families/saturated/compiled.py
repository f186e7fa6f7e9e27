"""The saturated analysis LMIs compiled once per process: the data as cvxpy parameters.

:func:`tsfuzzy.certificates.families.saturated.build.build` poses the LMIs with the
model's (scaled) matrices as constants, so every build is a new cvxpy problem
and its first solve compiles it (measured on the LuGre servo's friction-bounds
model: a first solve costs about ten times a re-solve, 0.2 s against 0.02 s,
and one certificate builds up to 20 problems: scalings, the normalized and
unnormalized output extent, step 1 and the centering step). A sweep certifies the same fixed
gain on many plants whose models differ only in their numbers; this module
poses the same LMIs with those numbers as :class:`cvxpy.Parameter` values
(DPP), so that a process compiles each structure once and every later
build only sets the parameters.

The LMIs are those of ``build`` (analysis form, K_j given), written
with the closed-loop matrix A~_i - B~_i K~_j as one parameter (a product of
two parameters times a variable is not DPP). The numbers the solver sees are
the same up to rounding in the last bits; what is certified is re-checked in
numpy as always, so a certified point is proved either way. It is used only
inside :func:`compiled_builds` (as :func:`tsfuzzy.robust_certification` does
around each grid point), only for the analysis of a model with a disturbance
and without ``x0`` (the robust map's case); every other problem is built by
``build`` as before. Measured side by side (``python benchmarks/sweep_speed.py
--compile-once 4``, 16 points of the robust map's box): 0.65 times the time
per point, the same verdicts, certified bounds equal to 2e-9 relative.
"""

from __future__ import annotations

import contextlib
import contextvars
from typing import TYPE_CHECKING, Any

import numpy as np

from ....lmi.direct import sym
from ...._lazy import LazyModule
from ....parallel import compiled

if TYPE_CHECKING:
    import cvxpy as cp
else:
    cp = LazyModule("cvxpy")  # imported on first use (import tsfuzzy stays fast)

__all__ = ["compiled_builds", "applies", "build_compiled"]

_ON: contextvars.ContextVar[bool] = contextvars.ContextVar("tsfuzzy_saturation_compiled", default=False)


@contextlib.contextmanager
def compiled_builds():
    """Within the block, saturated analysis problems that :func:`applies` to are compiled once per process."""
    token = _ON.set(True)
    try:
        yield
    finally:
        _ON.reset(token)


def applies(prob, with_gain) -> bool:
    """Whether this problem is built here: inside :func:`compiled_builds`, analysis (K given), a disturbance,
    no ``x0``, no gain bound."""
    return (_ON.get() and prob["K"] is not None and with_gain is None and prob["E"] is not None
            and prob["x0"] is None and prob["kappa"] is None)



def _key(prob, centered: bool, eps: float) -> str:
    """The structure of the problem: everything but the numbers the parameters hold."""
    return repr(("saturated-analysis", centered, eps, prob["n"], prob["m"], prob["r"], prob["E"].shape[2],
                 prob["K"].shape[0], prob["u_max"] is not None, prob["relaxation"].name, prob["degree"],
                 tuple(map(tuple, prob["pairs"])), prob["max_active"], tuple(k for k, _ in prob["box"])))


def _data(prob, gain_cap: float) -> dict:
    """The parameters' values: the scaled closed-loop and input matrices, E~, K~, the caps and levels."""
    d, s = prob["scaling"].state, prob["scaling"].input
    A = prob["A"] / d[None, :, None] * d[None, None, :]
    B = prob["B"] / d[None, :, None] * s[None, None, :]
    E = prob["E"] / d[None, :, None] * prob["w_max"][None, None, :]
    Kt = prob["K"] / s[None, :, None] * d[None, None, :]
    gscale = gain_cap * max(1.0, float(np.abs(A).max())) / max(float(np.abs(B).max()), 1e-300)
    gscale = max(gscale, 1e3 * gain_cap * float(np.abs(Kt).max()))
    c = (prob["c"] * d)[None, :]
    c = c / np.linalg.norm(c) if prob.get("normalized", True) else c
    out: dict[str, Any] = {"Acl": [[A[i] - B[i] @ Kt[j] for j in range(Kt.shape[0])] for i in range(A.shape[0])],
                           "B": list(B), "E": list(E), "Kt": list(Kt), "gscale": gscale, "c": c,
                           "box": [np.array([[(b / d[k]) ** 2]]) for k, b in prob["box"]]}
    if prob["u_max"] is not None:
        out["u0sq"] = [np.array([[u ** 2]]) for u in prob["u_max"] / s]
    return out


def _problem(prob, centered: bool, eps: float) -> dict:
    """The parametrized problem and its parameters (the LMIs of ``build``, analysis form)."""
    n, m, r, q = prob["n"], prob["m"], prob["r"], prob["E"].shape[2]
    nk, sat = prob["K"].shape[0], prob["u_max"] is not None
    par: dict[str, Any] = {"Acl": [[cp.Parameter((n, n)) for _ in range(nk)] for _ in range(r)],
           "B": [cp.Parameter((n, m)) for _ in range(r)], "E": [cp.Parameter((n, q)) for _ in range(r)],
           "Kt": [cp.Parameter((m, n)) for _ in range(nk)], "gscale": cp.Parameter(nonneg=True),
           "c": cp.Parameter((1, n)), "box": [cp.Parameter((1, 1)) for _ in prob["box"]]}
    if sat:
        par["u0sq"] = [cp.Parameter((1, 1)) for _ in range(m)]
    X = cp.Variable((n, n), symmetric=True, name="X")
    Zs = [cp.Variable((m, n), name=f"Z{j}") for j in range(nk)] if sat else []
    S: Any = cp.Variable(m, name="S") if sat else None
    beta = cp.Variable(q, name="beta")
    alpha = cp.Parameter(nonneg=True, name="alpha", value=0.0)
    cap = cp.Parameter(name="cap", value=0.0)
    t: Any = cp.Variable(name="t") if centered else None
    size = n + (m if sat else 0) + q
    rel = prob["relaxation"]
    slacks = {sp.name: cp.Variable((size, size), symmetric=(sp.kind == "sym"), name=sp.name) for sp in rel.slacks(r)}

    def U(i, j):
        jj = 0 if nk == 1 else j
        AX = par["Acl"][i][jj] @ X
        rows = [[AX + AX.T + alpha * X]]
        if sat:
            Sd = cp.diag(S)
            off = -par["B"][i] @ Sd - Zs[jj].T
            rows = [[rows[0][0], off], [off.T, -2 * Sd]]
        for row in rows[1:]:
            row.append(np.zeros((m, q)))
        rows[0].append(par["E"][i])
        rows.append([par["E"][i].T] + ([np.zeros((q, m))] if sat else []) + [-cp.diag(beta)])
        return sym(cp.bmat(rows))

    strict: Any = t if centered else eps
    conds = rel.conditions(U, slacks, r, prob["pairs"], prob["max_active"], prob["degree"],
                           lambda rows: sym(cp.bmat(rows)))
    cons = [C << -strict * np.eye(C.shape[0]) for _, C in conds]
    cons += [cp.norm(Z, "fro") <= par["gscale"] for Z in Zs]
    cons += [slacks[sp.name] >> 0 for sp in rel.slacks(r) if sp.psd]
    tt: Any = t if centered else 0.0
    cons += [X >> tt * np.eye(n), X << 1e6 * np.eye(n)]
    if sat:
        for j, Zj in enumerate(Zs):
            for l in range(m):
                k = par["Kt"][j][l:l + 1, :] @ X - Zj[l:l + 1, :]
                cons.append(sym(cp.bmat([[X, k.T], [k, par["u0sq"][l]]])) >> tt * np.eye(n + 1))
        cons.append(S >= (t if centered else 1e-9))
    for (k, _), p in zip(prob["box"], par["box"]):
        cons.append(p[0, 0] - X[k, k] >= tt)
    cons += [beta >= 0, cp.sum(beta) <= alpha]
    gamma = cp.Variable(name="gamma")
    cX = par["c"] @ X
    cons.append(sym(cp.bmat([[cp.reshape(gamma, (1, 1), order="C"), cX], [cX.T, X]])) >> 0)
    problem = cp.Problem(cp.Maximize(t), cons + [gamma <= cap]) if centered else cp.Problem(cp.Minimize(gamma), cons)
    Ms = [par["Kt"][j] @ X for j in range(nk)]
    b = dict(problem=problem, X=X, Ms=Ms, Zs=Zs, S=S, beta=beta, slacks=slacks, t=t, f=gamma,
             params={"alpha": alpha, "cap": cap}, obj_kind="gamma", size=size, mu=1.0)
    return {"build": b, "data": par}


def build_compiled(prob, centered: bool, eps: float, gain_cap: float) -> dict:
    """``build(prob, centered)`` for a problem that :func:`applies`: this process's compiled problem of that
    structure, its parameters set to ``prob``'s numbers (the same dict each time: use one before building
    the next of the same structure, as the search does)."""
    entry = compiled(_key(prob, centered, eps), lambda: _problem(prob, centered, eps))
    par = entry["data"]
    for name, value in _data(prob, gain_cap).items():
        target = par[name]
        if isinstance(target, list):
            for tgt, val in zip(_flat(target), _flat(value)):
                tgt.value = val
        else:
            target.value = value
    return entry["build"]


def _flat(x) -> list:
    return [z for y in x for z in (_flat(y) if isinstance(y, list) else [y])]
