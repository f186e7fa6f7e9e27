"""TS models of a plant whose parameters lie in a box: premise memberships for the law, parameter vertices for none.

:func:`uncertain_model` builds the model of a plant at every corner of a
:class:`~tsfuzzy.ParameterBox` with the caller's ``build(parameters)`` (a
sector or local model of the plant with those parameters, say) and joins
them: rule (k, i) is premise rule i at corner k, with membership
h_i(x) alpha_k, where h is the premises' membership (the law's, the same
at every corner) and alpha_k the unknown weights of the corners. The PDC law
u = -sum_i h_i(x) K_i x uses the premises only: every rule of premise i
shares K_i (``ts.premise_of``), and the double sum of the closed loop,
sum_{(k,i),(l,j)} h_i alpha_k h_j alpha_l (A_ki - B_ki K_j), is the PDC
one with those weights, so every relaxation applies to it (the pairs that
fire together are those of the premises, at any two corners).

The corners cover the box exactly when the rules' matrices are multi-affine
in the parameters (:mod:`tsfuzzy.ts.uncertainty`). A builder of the
library that proves it says so (:func:`tsfuzzy.friction_disturbance_model`
with ``uncertainty=``); for a ``build`` of yours it is checked at sampled
parameters inside the box (each rule's (A, B, E) a convex combination of
the corners', bounded least squares), refused where it fails, and the
certificate's scope says it was sampled, not proved.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from ..exceptions import ArgumentTypeError, ParameterError
from .model import Rule, TSModel
from .uncertainty import ParameterBox

__all__ = ["uncertain_model", "COVER_TOLERANCE"]

#: relative residual of the convex-combination fit below which a sampled point counts as covered
COVER_TOLERANCE = 1e-9


def _data(ts: TSModel, i: int) -> np.ndarray:
    E = np.zeros((ts.n_states, 0)) if ts.E_rules is None else ts.E_rules[i]
    return np.concatenate([ts.rules[i].A.ravel(), ts.rules[i].B.ravel(), E.ravel()])


def _covered(corners: list, point: TSModel, i: int) -> float:
    """The relative residual of rule i of ``point`` as a convex combination of the corners' rule i."""
    from scipy.optimize import lsq_linear

    cols = np.stack([np.concatenate([_data(c, i), [1.0]]) for c in corners], 1)
    target = np.concatenate([_data(point, i), [1.0]])
    scale = max(float(np.abs(cols).max()), 1.0)
    # bounded least squares (BVLS): the corners' columns are often rank-deficient, where scipy's nnls may stop
    # at its iteration limit (measured with scipy 1.12)
    fit = lsq_linear(cols / scale, target / scale, bounds=(0.0, np.inf), method="bvls", tol=1e-14)
    return float(np.linalg.norm((cols @ fit.x - target) / scale))


def _same_structure(models: list, box: ParameterBox, corners: list) -> None:
    base = models[0]
    for c, ts in zip(corners, models):
        at = ", ".join(f"{k} = {v:g}" for k, v in c.items())
        if not isinstance(ts, TSModel):
            raise ArgumentTypeError(f"build({at}) must return a TSModel, got {type(ts).__name__}")
        if (ts.n_rules, ts.n_states, ts.n_inputs) != (base.n_rules, base.n_states, base.n_inputs) \
                or ts.state_names != base.state_names or ts.has_memberships != base.has_memberships \
                or (ts.E is None) != (base.E is None) or ts.region != base.region or ts.dt is not None:
            raise ParameterError(f"build({at}) gives a model of another structure than at the first corner (rules, "
                                 "states, inputs, memberships, disturbance and region must be the same at every "
                                 "corner; continuous time)")
        if ts.uncertainty is not None:
            raise ParameterError(f"build({at}) gives a model that already has an uncertainty box")


def _check_memberships(models: list, corners: list, seed: int) -> None:
    """The premises' memberships must not depend on the parameters: the law evaluates them."""
    base = models[0]
    if not base.has_memberships:
        return
    rng = np.random.default_rng(seed)
    region = base.region or {n: (-1.0, 1.0) for n in base.state_names}
    lo = np.array([region.get(n, (-1.0, 1.0))[0] for n in base.state_names])
    hi = np.array([region.get(n, (-1.0, 1.0))[1] for n in base.state_names])
    x = lo + rng.uniform(size=(256, base.n_states)) * (hi - lo)
    h0 = base.memberships(x)
    for c, ts in zip(corners[1:], models[1:]):
        if not np.allclose(ts.memberships(x), h0, rtol=1e-12, atol=1e-12):
            at = ", ".join(f"{k} = {v:g}" for k, v in c.items())
            raise ParameterError(f"the memberships at ({at}) differ from the first corner's: a membership that "
                                 "depends on the parameters cannot be evaluated by the law; build the model with "
                                 "premises that do not depend on them")


def uncertain_model(build: Callable[[dict], TSModel], box: ParameterBox, *, samples: int = 64,
                    seed: int = 0) -> TSModel:
    """The TS model over a box of parameters, from ``build(parameters)`` at its corners.

    Parameters
    ----------
    build : callable
        ``build({name: value}) -> TSModel``: the plant's model with those
        parameters (the same premises at every parameter).
    box : ParameterBox
        The parameters' box.
    samples : int
        Random parameters inside the box at which every rule must be a
        convex combination of the corners' (the vertices' cover, sampled).
    seed : int
        Of those samples.

    Returns
    -------
    TSModel
        Rules (corner k, premise i), ``uncertainty=box``, ``premise_of``;
        without memberships, a polytope of every corner's rules (one common
        gain).

    Raises
    ------
    ParameterError
        Models of different structure at the corners, memberships that
        depend on the parameters, or a sampled parameter whose rules are not
        in the corners' convex hull (a parameter entering non-affinely:
        give the one it enters affinely through, e.g. 1/m for m).

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> h = lambda x: np.stack([(1 + np.tanh(x[..., 0])) / 2, (1 - np.tanh(x[..., 0])) / 2], -1)
    >>> def build(p):
    ...     return tsf.TSModel.from_matrices([[[p["a"], 1.0], [0.0, -1.0]], [[p["a"] - 1, 1.0], [0.0, -1.0]]],
    ...                                      [[[0.0], [1.0]]], memberships=h)
    >>> ts = tsf.uncertain_model(build, tsf.ParameterBox.of({"a": (0.0, 1.0)}, {"a": 0.5}))
    >>> ts.n_rules, ts.premise_of
    (4, (0, 1, 0, 1))
    >>> tsf.synthesize(ts).gains.shape  # one gain per premise, repeated at each corner
    (4, 1, 2)
    """
    if not isinstance(box, ParameterBox):
        raise ArgumentTypeError(f"box must be a ParameterBox, got {type(box).__name__}")
    if not callable(build):
        raise ArgumentTypeError(f"build must be a callable parameters -> TSModel, got {build!r}")
    corners = box.corners()
    models = [build(dict(c)) for c in corners]
    _same_structure(models, box, corners)
    _check_memberships(models, corners, seed)
    base = models[0]
    w_max = None if base.E is None else np.max([ts.w_max for ts in models], axis=0)
    for point in box.sample(int(samples), seed):
        ts = build(dict(point))
        at = ", ".join(f"{k} = {v:.6g}" for k, v in point.items())
        for i in range(base.n_rules):
            if _covered(models, ts, i) > COVER_TOLERANCE:
                raise ParameterError(f"at ({at}) rule {i + 1} ({ts.rules[i].label}) is not a convex combination of "
                                     "the box's corners: a parameter enters the matrices non-affinely; give the "
                                     "quantity it enters affinely through (e.g. 1/m for a mass m) as the parameter")
        if w_max is not None and np.any(ts.w_max > w_max * (1 + 1e-12)):
            raise ParameterError(f"at ({at}) the disturbance bound {ts.w_max.tolist()} exceeds the corners' "
                                 f"largest {w_max.tolist()}: it is not monotone in the box")
    p, r = len(models), base.n_rules
    rules = [Rule(ts.rules[i].A, ts.rules[i].B, f"{ts.rules[i].label}, corner {k + 1}")
             for k, ts in enumerate(models) for i in range(r)]
    E = None if base.E is None else np.array([np.asarray(ts.E_rules)[i] for ts in models for i in range(r)])
    info = dict(base.info, uncertainty=box.describe(), premise_of=[k % r for k in range(p * r)],
                cover=f"the corners' cover of the box checked at {int(samples)} sampled parameters (bounded "
                      "least squares), not proved")
    common: dict[str, Any] = dict(state_names=base.state_names, input_names=base.input_names, kind=base.kind,
                                  exact=base.exact, region=base.region, E=E, w_max=w_max, info=info,
                                  origin=base.origin, uncertainty=box)
    if not base.has_memberships:
        return TSModel(rules, **common)
    h = base.memberships

    def memberships(x):  # a stand-in for h_i(x) alpha_k (alpha unknown): the LMIs use only which rules fire together
        return np.tile(h(x), p) / p

    premises = set(base.pairs)
    pairs = [(a, b) for a in range(p * r) for b in range(a + 1, p * r)
             if a % r == b % r or (min(a % r, b % r), max(a % r, b % r)) in premises]
    return TSModel(rules, memberships=memberships, pairs=pairs, max_active=min(base.max_active * p, p * r),
                   structure_source="derived", premise_of=[k % r for k in range(p * r)], **common)
