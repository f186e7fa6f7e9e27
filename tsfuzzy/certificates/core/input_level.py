"""An input bound on a certified set: the region of attraction shrunk to where every gain keeps |u| <= mu.

For a certificate whose V never grows along the loop and bounds x^T P x from
above at every instant the law reads the state (quadratic V; the sampled-data
functional at the samples, V(t_k) >= x(t_k)^T P x(t_k)), every run from
{x^T P x <= c} keeps x^T P x <= c where the law reads it, so
|u| = |K_j x| <= sqrt(c) max_j ||K_j P^-1/2||_2 along the run. The largest
such c within the region of attraction that meets |u| <= mu is
c = min(c_region, mu^2 / max_j ||K_j P^-1/2||^2): a claim recomputed from P
by the file's re-check (:func:`tsfuzzy.certificates.core.file_data.input_bound_rows`).
"""

from __future__ import annotations

import numpy as np

from ..._validation import check_real
from ...exceptions import ParameterError

__all__ = ["input_bounded_region", "check_input_bound"]


def check_input_bound(ts, input_bound, trigger: str) -> float | None:
    """mu > 0 on a model exact on its region (the bound holds on the certified set), or None.

    ``trigger`` names the family's option in the refusal ("sampling_period", "measured=").
    """
    if input_bound is None:
        return None
    mu = check_real("input_bound", input_bound, minimum=0.0, strict_minimum=True)
    if not (ts.exact and ts.region):
        raise ParameterError(f"input_bound with {trigger} bounds |u| on the certified set, the region of "
                             "attraction of a model exact on its region (tsf.sector_model); this model has none")
    return mu


def input_bounded_region(roa: dict, P: np.ndarray, gains: np.ndarray, mu: float, names,
                         var: str = "x") -> tuple[dict, dict, str]:
    """(region, input_bound, note): ``roa`` shrunk, if need be, so that every gain keeps |u| <= mu on it.

    ``gains`` (k, m, N) are every gain the law may apply to the N-vector whose quadratic form ``var^T P var``
    the region bounds; ``names`` its components (the extents' keys).
    """
    Pinv = np.linalg.inv(P)
    reach = float(np.sqrt(max(float(np.linalg.eigvalsh(Kk @ Pinv @ Kk.T).max()) for Kk in gains)))
    level = float(roa["level"])
    shrunk = level
    if reach > 0 and mu / reach < np.sqrt(level):  # (compared as square roots: no overflow for a huge mu)
        shrunk = (mu / reach) ** 2
        if np.sqrt(shrunk) * reach > mu:  # rounding: never state a set on which the bound is exceeded
            shrunk = np.nextafter(shrunk, 0.0) * (1 - 1e-12)
    if not (np.isfinite(shrunk) and shrunk > 1e-300 and np.sqrt(shrunk) * reach <= mu):
        raise ParameterError(f"input_bound={mu!r} leaves no certified set that can be stated (the level it allows, "
                             f"{shrunk!r}, is not a normal positive number): give a larger bound")
    note = (f"|u| <= {mu:g} on the certified set {var}^T P {var} <= {shrunk:.4g} (so along every run from it: V "
            "never grows)" + ("" if shrunk >= level else f", the region of attraction shrunk from {level:.4g} to "
                                                          "meet it"))
    ext = {name: float(np.sqrt(shrunk * Pinv[k, k])) for k, name in enumerate(names)}
    return {"level": shrunk, "extents": ext}, {"requested": float(mu), "achieved": float(np.sqrt(shrunk) * reach)}, note
