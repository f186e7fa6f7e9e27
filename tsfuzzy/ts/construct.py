"""Building TS models from a quasi-LPV form: sector (exact with guaranteed bounds) and local (approximate)."""

from __future__ import annotations

from itertools import product
from typing import Sequence

import numpy as np

from ..exceptions import ArgumentTypeError, ParameterError, RegionError
from .lpv import QuasiLPV, check_region
from .model import Rule, TSModel
from .origin import ModelOrigin
from .grid_premises import GridPremises
from .premises import AffinePremises

__all__ = ["sector_model", "local_model"]


def sector_model(lpv: QuasiLPV, region: dict[str, tuple[float, float]], *, tightness: float = 0.01) -> TSModel:
    """The sector TS model of ``lpv`` on a box ``region``: exact there when theta's bounds are guaranteed.

    Each scheduling variable theta_k takes values in [lo_k, hi_k] over the
    region, so theta_k = w_k0 lo_k + w_k1 hi_k with w_k0 = (hi_k - theta_k)/(hi_k - lo_k),
    w_k1 = 1 - w_k0. The 2^p rules are the vertices, the memberships the
    products of the w's. Inside the region the blend equals A(theta(x)) and
    B(theta(x)) exactly, provided theta never leaves [lo_k, hi_k] there;
    outside it the weights are clipped and the model is only an approximation.

    The bounds come from :meth:`SchedulingVariable.enclose`: an interval
    enclosure (guaranteed, within ``tightness`` of the sampled range), the
    user's analytic bounds (guaranteed by the user's argument), or a sampled
    range with a Lipschitz pad (an estimate). The model is marked ``exact``
    only when every theta's bounds are guaranteed; ``ts.info["theta_bounds"]``
    records, per variable, the bounds, the method, the subdivisions and the
    overestimate against the sampled range, and ``ts.info["exactness"]`` why
    the model is, or is not, exact on the region.

    Parameters
    ----------
    lpv : QuasiLPV
    region : dict
        ``{state: (lo, hi)}``.
    tightness : float
        Target overestimate of the interval enclosures (0.01 = 1 %).

    Returns
    -------
    TSModel

    References
    ----------
    K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001, sec. 2.2.
    R. E. Moore, R. B. Kearfott, M. J. Cloud, Introduction to Interval Analysis, SIAM 2009.
    """
    if not isinstance(lpv, QuasiLPV):
        raise ArgumentTypeError(f"sector_model needs a QuasiLPV, got {type(lpv).__name__}")
    region = check_region(region, lpv.state_names)
    bounds, hows, results = [], {}, []
    for s in lpv.scheduling:
        b = s.enclose(region, lpv.state_names, tightness=tightness)
        lo, hi = b.lo, b.hi
        if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
            raise RegionError(f"bounds of {s.name!r} over the region are not finite: ({lo}, {hi})")
        bounds.append((lo, hi))
        results.append((s.name, b))
        hows[s.name] = b.as_info()
    estimated = [n for n, b in results if not b.guaranteed]
    exact = not estimated
    if exact:
        methods = ", ".join(f"{n}: {b.method}" for n, b in results) or "no scheduling variables"
        exactness = f"exact on the region: the range of every scheduling variable is guaranteed ({methods})"
    else:
        exactness = (f"not exact: the bounds of {', '.join(estimated)} over the region are sampled estimates, "
                     "so theta may leave them inside the region; a certificate holds for the TS model only")
    p = len(bounds)
    vertices = list(product((0, 1), repeat=p))
    rules = []
    for vert in vertices:
        theta = np.array([bounds[k][b] for k, b in enumerate(vert)])
        A, B = lpv.matrices(theta)
        label = ", ".join(f"{s.name}={'max' if b else 'min'}" for s, b in zip(lpv.scheduling, vert)) or "linear"
        rules.append(Rule(A, B, label))

    def memberships(x):
        th = lpv.theta(x)
        h = np.ones(th.shape[:-1] + (len(vertices),))
        for k, (lo, hi) in enumerate(bounds):
            w1 = np.clip((th[..., k] - lo) / (hi - lo), 0.0, 1.0) if hi > lo else np.full(th.shape[:-1], 0.5)
            for j, vert in enumerate(vertices):
                h[..., j] *= w1 if vert[k] else (1.0 - w1)
        return h

    if exact:
        origin = ModelOrigin("sector_model", "plant", "the plant, on the region where the sector model is exact")
    else:
        origin = ModelOrigin("sector_model", "model", "the TS model only: the bounds of theta over the region are "
                             "sampled estimates, not guaranteed, so the sector model is not proven exact there: not "
                             "a certificate for the plant")
    form = None
    if all(hi > lo for lo, hi in bounds):  # the structure of the memberships, for a proved rate bound
        form = AffinePremises(tuple(s.name for s in lpv.scheduling), tuple(s.func for s in lpv.scheduling),
                              tuple(bounds), tuple(vertices))
    return TSModel(rules, state_names=lpv.state_names, input_names=lpv.input_names, memberships=memberships,
                   kind="sector", exact=exact, region=region, E=lpv.E, w_max=lpv.w_max,
                   info={"theta_bounds": hows, "exactness": exactness, "lpv_notes": lpv.notes}, plant_lpv=lpv,
                   origin=origin, premise_form=form)


def _triangular(c, grid):
    """1-D triangular memberships on sorted centres ``grid`` (shoulders at the ends)."""
    c = np.asarray(c, dtype=float)
    r = len(grid)
    mu = np.zeros(c.shape + (r,))
    if r == 1:
        mu[...] = 1.0
        return mu
    cc = np.clip(c, grid[0], grid[-1])
    for j in range(r):
        left = grid[j - 1] if j > 0 else None
        right = grid[j + 1] if j < r - 1 else None
        m = np.zeros(c.shape)
        if left is not None:
            m = np.where((cc >= left) & (cc <= grid[j]), (cc - left) / (grid[j] - left), m)
        if right is not None:
            m = np.where((cc >= grid[j]) & (cc <= right), (right - cc) / (right - grid[j]), m)
        mu[..., j] = np.where(cc == grid[j], 1.0, m)
    return mu


def _gaussian(c, grid):
    grid = np.asarray(grid, dtype=float)
    width = np.min(np.diff(grid)) / 2 if len(grid) > 1 else 1.0
    return np.exp(-0.5 * ((np.asarray(c, dtype=float)[..., None] - grid) / width) ** 2)


def local_model(lpv: QuasiLPV, points: dict[str, Sequence[float]], membership: str = "triangular", *,
                samples: int = 401) -> TSModel:
    """The seed's local TS model: rules frozen at operating points (seed eq. 13-15).

    Rule j is A(theta(x_j)), B(theta(x_j)) at the grid point x_j of
    ``points`` ({state: [values]}; the product grid). Memberships are
    triangular (adjacent rules overlap, at most 2^d fire at once) or Gaussian
    (all rules overlap), normalized (eq. 14). Such a model is not exact: the
    largest relative error ||A(theta(x)) - sum_j h_j A_j|| / ||A(theta(x))||
    over the grid's box is in ``ts.info["approximation_error"]`` and a
    certificate for it holds for the TS model, not for the plant.

    Parameters
    ----------
    lpv : QuasiLPV
        The plant's quasi-LPV form (e.g. :func:`tsfuzzy.quasi_lpv`).
    points : dict
        ``{state: [values]}``: the operating points along each state (at
        least one value each); the rules sit at their product grid.
    membership : {"triangular", "gaussian"}
        The membership functions between the points.
    samples : int
        Points per axis of the grid on which the approximation error is measured.

    Returns
    -------
    TSModel
        One rule per grid point; ``ts.exact`` is False.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = tsf.local_model(tsf.quasi_lpv(tsf.Servo.seed("lugre")), {"v": [-0.5, 0.0, 0.5]})
    >>> ts.n_rules, ts.exact
    (3, False)
    """
    if membership not in ("triangular", "gaussian"):
        raise ParameterError(f"membership must be 'triangular' or 'gaussian', got {membership!r}")
    if not isinstance(points, dict) or not points:
        raise RegionError(f"points must be a dict {{state: [values]}}, got {points!r}")
    names = list(points)
    grids = []
    for s in names:
        if s not in lpv.state_names:
            raise RegionError(f"points names state {s!r}; the states are {lpv.state_names}")
        g = np.asarray(points[s], dtype=float)
        if g.ndim != 1 or len(g) == 0 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0):
            raise RegionError(f"points[{s!r}] must be finite and strictly increasing, got {points[s]!r}")
        grids.append(g)
    idx = [lpv.state_names.index(s) for s in names]
    rules = []
    combos = list(product(*[range(len(g)) for g in grids]))
    for combo in combos:
        x = np.zeros(lpv.n_states)
        for k, j in zip(idx, combo):
            x[k] = grids[idx.index(k)][j]
        A, B = lpv.matrices(lpv.theta(x))
        rules.append(Rule(A, B, ", ".join(f"{s}={grids[d][j]:g}" for d, (s, j) in enumerate(zip(names, combo)))))
    mfun = _triangular if membership == "triangular" else _gaussian

    def memberships(x):
        x = np.asarray(x, dtype=float)
        h = np.ones(x.shape[:-1] + (len(combos),))
        per = [mfun(x[..., k], g) for k, g in zip(idx, grids)]
        for j, combo in enumerate(combos):
            for d, c in enumerate(combo):
                h[..., j] *= per[d][..., c]
        return h / np.sum(h, axis=-1, keepdims=True)

    form = None
    if membership == "triangular":  # the triangles' structure, for a proved rate bound (ts/grid_premises.py)
        form = GridPremises(tuple(idx), tuple(names), tuple(grids), tuple(combos))
        # rules fire together only inside one cell of the grid
        pair_set: set[tuple[int, int]] = set()
        for i, a in enumerate(combos):
            for j, b in enumerate(combos):
                if i < j and all(abs(p - q) <= 1 for p, q in zip(a, b)):
                    pair_set.add((i, j))
        pairs, active = sorted(pair_set), min(len(combos), 2 ** len(names))
    else:
        pairs, active = None, len(combos)
    region = {n: (float(g[0]), float(g[-1])) for n, g in zip(names, grids)}
    # approximation error over the grid's box
    axes = [np.linspace(g[0], g[-1], samples) for g in grids]
    mesh = np.meshgrid(*axes, indexing="ij")
    X = np.zeros(mesh[0].shape + (lpv.n_states,))
    for k, mgrid in zip(idx, mesh):
        X[..., k] = mgrid
    A_true, _ = lpv.matrices(lpv.theta(X))
    A_ts = np.einsum("...j,jab->...ab", memberships(X), np.array([r.A for r in rules]))
    err = float(np.max(np.linalg.norm(A_true - A_ts, axis=(-2, -1))
                       / np.maximum(np.linalg.norm(A_true, axis=(-2, -1)), 1e-300)))
    origin = ModelOrigin("local_model", "model", "the TS model only (a local model approximates the plant; max "
                         f"relative error {err:.3g}): not a certificate for the plant",
                         note="local TS model: this certificate holds for the TS model, not for the plant")
    return TSModel(rules, state_names=lpv.state_names, input_names=lpv.input_names, memberships=memberships,
                   kind="local", exact=False, region=region, pairs=pairs, max_active=active, E=lpv.E, w_max=lpv.w_max,
                   structure_source="derived",
                   info={"membership": membership, "points": {k: list(map(float, v)) for k, v in points.items()},
                         "approximation_error": err,
                         "approximation_error_how": f"max over a {samples}-point grid per premise of "
                                                    "||A(theta(x)) - sum h_j A_j||_F / ||A(theta(x))||_F"},
                   plant_lpv=lpv, origin=origin, premise_form=form)
