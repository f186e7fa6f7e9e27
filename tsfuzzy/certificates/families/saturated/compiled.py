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

The LMIs are ``build``'s own (analysis form, K_j given): :func:`build`
poses them once with the Parameters of :func:`parameters` (its
``parametric`` form, the closed-loop matrix A~_i - B~_i K~_j as one
parameter: a product of two parameters times a variable is not DPP), and
:func:`fill` sets them to a model's :func:`values`. This module holds no
LMI of its own. The numbers the solver sees are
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

from ...._lazy import LazyModule

if TYPE_CHECKING:
    import cvxpy as cp
else:
    cp = LazyModule("cvxpy")  # imported on first use (import tsfuzzy stays fast)

__all__ = ["compiled_builds", "applies", "structure", "parameters", "values", "fill", "gain_scale"]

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



def structure(prob, centered: bool, eps: float) -> str:
    """The structure of the problem: everything but the numbers the parameters hold."""
    return repr(("saturated-analysis", centered, eps, prob["n"], prob["m"], prob["r"], prob["E"].shape[2],
                 prob["K"].shape[0], prob["u_max"] is not None, prob["relaxation"].name, prob["degree"],
                 tuple(map(tuple, prob["pairs"])), prob["max_active"], tuple(k for k, _ in prob["box"])))


def gain_scale(A, B, K, d, s, gain_cap: float) -> float:
    """The cap on the scaled gains: ``gain_cap`` ||A~|| / ||B~||, and 1e3 ``gain_cap`` ||K~|| with gains given."""
    gscale = gain_cap * max(1.0, float(np.abs(A).max())) / max(float(np.abs(B).max()), 1e-300)
    if K is not None:
        Kt = K / s[None, :, None] * d[None, None, :]
        gscale = max(gscale, 1e3 * gain_cap * float(np.abs(Kt).max()))
    return gscale


def parameters(prob) -> dict:
    """The Parameters of the parametric form: closed loops, input and disturbance matrices, gains, caps, levels."""
    n, m, r, q = prob["n"], prob["m"], prob["r"], prob["E"].shape[2]
    nk = prob["K"].shape[0]
    par: dict[str, Any] = {"Acl": [[cp.Parameter((n, n)) for _ in range(nk)] for _ in range(r)],
                           "B": [cp.Parameter((n, m)) for _ in range(r)], "E": [cp.Parameter((n, q)) for _ in range(r)],
                           "Kt": [cp.Parameter((m, n)) for _ in range(nk)], "gscale": cp.Parameter(nonneg=True),
                           "c": cp.Parameter((1, n)), "box": [cp.Parameter((1, 1)) for _ in prob["box"]]}
    if prob["u_max"] is not None:
        par["u0sq"] = [cp.Parameter((1, 1)) for _ in range(m)]
    return par


def values(prob, gain_cap: float) -> dict:
    """The parameters' values: the scaled closed-loop and input matrices, E~, K~, the caps and levels."""
    d, s = prob["scaling"].state, prob["scaling"].input
    A = prob["A"] / d[None, :, None] * d[None, None, :]
    B = prob["B"] / d[None, :, None] * s[None, None, :]
    E = prob["E"] / d[None, :, None] * prob["w_max"][None, None, :]
    Kt = prob["K"] / s[None, :, None] * d[None, None, :]
    c = (prob["c"] * d)[None, :]
    c = c / np.linalg.norm(c) if prob.get("normalized", True) else c
    out: dict[str, Any] = {"Acl": [[A[i] - B[i] @ Kt[j] for j in range(Kt.shape[0])] for i in range(A.shape[0])],
                           "B": list(B), "E": list(E), "Kt": list(Kt), "gscale": gain_scale(A, B, prob["K"], d, s,
                                                                                             gain_cap),
                           "c": c, "box": [np.array([[(b / d[k]) ** 2]]) for k, b in prob["box"]]}
    if prob["u_max"] is not None:
        out["u0sq"] = [np.array([[u ** 2]]) for u in prob["u_max"] / s]
    return out


def fill(par: dict, vals: dict) -> None:
    """Set every Parameter of ``par`` to its value in ``vals`` (the same nesting)."""
    for name, value in vals.items():
        target = par[name]
        if isinstance(target, list):
            for tgt, val in zip(_flat(target), _flat(value)):
                tgt.value = val
        else:
            target.value = value


def _flat(x) -> list:
    return [z for y in x for z in (_flat(y) if isinstance(y, list) else [y])]
