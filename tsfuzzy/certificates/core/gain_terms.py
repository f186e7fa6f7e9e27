"""The gain terms M~_j of the scaled synthesis and analysis LMIs, shared by the saturated and L2-gain families."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._lazy import LazyModule

if TYPE_CHECKING:
    import cvxpy as cp
else:
    cp = LazyModule("cvxpy")  # imported on first use (import tsfuzzy stays fast)

__all__ = ["gain_terms"]


def gain_terms(prob, X, d, s) -> list:
    """M~_j of the scaled LMIs: variables (synthesis; one per rule, or one common gain), or K~_j X~ (analysis).

    K~_j = Su^-1 K_j D for x = D x~, u = Su u~ (so that K~_j X~ is the congruence of K_j X).
    """
    n, m, r = prob["n"], prob["m"], prob["r"]
    if prob["K"] is None:
        return [cp.Variable((m, n), name=f"M{j}") for j in range(1 if prob["common"] else r)]
    Kt = prob["K"] / s[None, :, None] * d[None, None, :]
    return [Kt[j] @ X for j in range(Kt.shape[0])]
