"""Standard examples of the TS-fuzzy literature, as plants with their exact TS models.

- :func:`thw2003_model`: the two-rule system of Tanaka, Hori & Wang (2003), for
  which no common quadratic Lyapunov function exists while a fuzzy
  (membership-dependent) one does;
- :func:`thw2003_plant`: the same pair driving an actuated third state, the
  plant the design file ``designs/thw2003_fuzzy_lyapunov.toml`` controls, as a
  ``(Plant, TSModel)`` pair for ``[plant] factory``.

The plants *are* their TS models (x' = sum_k h_k(x) (A_k x + B_k u) with
h_1 = (1 + sin x1) / 2, h_2 = (1 - sin x1) / 2), so the models are exact and a
certificate of the model is one for the plant on the model's region.

References
----------
K. Tanaka, T. Hori and H. O. Wang, "A multiple Lyapunov function approach to
stabilization of fuzzy control systems", IEEE Trans. Fuzzy Systems 11(4),
582-589, 2003 (the pair A1, A2 below).
"""

from __future__ import annotations

import numpy as np

from .._validation import check_real
from ..plants.base import NonlinearPlant
from ..ts.model import Rule, TSModel
from ..ts.origin import ModelOrigin
from ..ts.expressions import StateExpression
from ..ts.premises import AffinePremises

__all__ = ["THW2003_A1", "THW2003_A2", "thw2003_model", "thw2003_plant"]

#: The two rules of Tanaka, Hori & Wang (2003): each Hurwitz, with no common quadratic P.
THW2003_A1 = ((-5.0, -4.0), (-1.0, -2.0))
THW2003_A2 = ((-2.0, -4.0), (20.0, -2.0))


def _memberships(x: np.ndarray) -> np.ndarray:
    """h_1 = (1 + sin x1) / 2, h_2 = (1 - sin x1) / 2: continuous and smooth, |dh_k/dx1| <= 1/2."""
    s = np.sin(np.asarray(x, dtype=float)[..., 0])
    return np.stack([(1.0 + s) / 2.0, (1.0 - s) / 2.0], -1)


def _premises(state_names) -> AffinePremises:
    """The memberships' structure: h_1 = w^1(sin x1), h_2 = w^0(sin x1) with sin x1 mapped from [-1, 1] (written
    as a formula, so that a certificate file holds it)."""
    return AffinePremises(("sin(x1)",), (StateExpression("sin(x1)", tuple(state_names)),), ((-1.0, 1.0),),
                          ((1,), (0,)))


def _origin(name: str) -> ModelOrigin:
    return ModelOrigin(name, "plant", "the plant x' = sum_k h_k(x1) (A_k x + B_k u) (Tanaka, Hori & Wang 2003), "
                                      "which its TS model represents exactly, on the model's region")


def _rules(actuated: bool, coupling: float, instability: float) -> tuple[list, np.ndarray]:
    if not actuated:
        return [np.array(A, dtype=float) for A in (THW2003_A1, THW2003_A2)], np.zeros((2, 1))
    As = []
    for T in (THW2003_A1, THW2003_A2):
        A = np.zeros((3, 3))
        A[:2, :2] = T
        A[2, 0], A[2, 2] = coupling, instability
        As.append(A)
    return As, np.array([[0.0], [0.0], [1.0]])


def thw2003_model(*, actuated: bool = False, half_width: float = 1.0, coupling: float = 1.0,
                  instability: float = 1.0) -> TSModel:
    """The two-rule TS model of Tanaka, Hori & Wang (2003), on the box |x_i| <= ``half_width``.

    Parameters
    ----------
    actuated : bool, keyword-only
        False (default): the autonomous pair x' = sum_k h_k A_k x (B = 0).
        True: a third state x3' = ``coupling`` x1 + ``instability`` x3 + u
        driven by the pair and actuated; quadratic PDC synthesis is then
        impossible (the upper-left block X11 of any X = P^-1 would be a common
        quadratic P of the pair), while fuzzy-Lyapunov synthesis certifies.
    half_width : float, keyword-only
        The region |x_i| <= half_width on which the model is given (> 0).
    coupling, instability : float, keyword-only
        The third state's row (actuated only).

    Returns
    -------
    TSModel
        Exact (``origin.covers_plant``), with memberships and a region.

    Notes
    -----
    No common quadratic P exists for A1, A2: a common P would also serve
    A2^-1, so A1 + mu A2^-1 would be Hurwitz for every mu > 0, but A1 A2 has
    the negative real eigenvalues -52.4 and -9.6, which makes
    A1 + mu A2^-1 singular at mu = 52.4 and 9.6.

    Examples
    --------
    >>> import numpy as np
    >>> ts = thw2003_model()
    >>> ts.n_rules, ts.n_states
    (2, 2)
    >>> bool(np.all(np.linalg.eigvals(ts.rules[0].A @ ts.rules[1].A).real < 0))
    True
    """
    w = check_real("half_width", half_width, minimum=0.0, strict_minimum=True)
    As, B = _rules(bool(actuated), check_real("coupling", coupling), check_real("instability", instability))
    names = [f"x{k + 1}" for k in range(len(As[0]))]
    return TSModel([Rule(A, B) for A in As], state_names=names, input_names=("u",), memberships=_memberships,
                   kind="matrices", exact=True, region={s: (-w, w) for s in names},
                   origin=_origin("thw2003_model"), premise_form=_premises(names))


def thw2003_plant(*, half_width: float = 1.0, coupling: float = 1.0,
                  instability: float = 1.0) -> tuple[NonlinearPlant, TSModel]:
    """The actuated plant of :func:`thw2003_model` and its exact TS model: ``(plant, ts)``.

    For a design file's ``[plant] factory = "tsfuzzy.models.literature:thw2003_plant"``
    with ``model.type = "factory"``; the keyword arguments are the file's
    ``[plant] parameters``.

    Parameters
    ----------
    half_width, coupling, instability : float, keyword-only
        As in :func:`thw2003_model` (with ``actuated=True``).

    Returns
    -------
    plant : NonlinearPlant
        x' = sum_k h_k(x1) (A_k x + B u), states x1, x2, x3, input u.
    ts : TSModel
        Its exact TS model on |x_i| <= half_width.

    Examples
    --------
    >>> import numpy as np
    >>> plant, ts = thw2003_plant()
    >>> x = np.array([0.3, -0.2, 0.1])
    >>> bool(np.allclose(plant.dynamics(0.0, x, np.array([0.5])), ts.dynamics(x, np.array([0.5]))))
    True
    """
    ts = thw2003_model(actuated=True, half_width=half_width, coupling=coupling, instability=instability)
    A = np.stack([np.array(T, dtype=float) for T in _rules(True, coupling, instability)[0]])
    B = np.array([[0.0], [0.0], [1.0]])

    def dynamics(t, x, u):
        x = np.asarray(x, dtype=float)
        h = _memberships(x)
        Ax = np.einsum("...k,kij,...j->...i", h, A, x)
        return Ax + np.einsum("ij,...j->...i", B, np.asarray(u, dtype=float))

    plant = NonlinearPlant(dynamics, ts.state_names, ts.input_names)
    return plant, ts
