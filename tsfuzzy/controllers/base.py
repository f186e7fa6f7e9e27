"""The controller interface used by :func:`tsfuzzy.simulate`.

A controller is bound to a plant (``bind``), then the simulator integrates its
states ``xc`` together with the plant's. Every method is vectorized: ``x`` of
shape ``(..., n)``, ``xc`` of shape ``(..., nc)``, ``ref`` a tuple
``(r, r', r'', r''')`` of arrays broadcastable to ``x.shape[:-1]``.
"""

from __future__ import annotations

import copy
from typing import Any, Callable

import numpy as np

from .._validation import check_matrix
from ..exceptions import ArgumentTypeError

__all__ = ["Controller", "Feedback", "StateFeedback"]


class Controller:
    """Base class. Stateless controllers only implement :meth:`output`.

    A controller with states of its own (a PID's integral) sets ``n_states``
    and implements :meth:`derivative` too; :func:`tsfuzzy.simulate` integrates
    them with the plant's.

    Attributes
    ----------
    n_states : int
        The number of the controller's own states (0 for a static law).
    state_names : tuple of str
        Their names.
    dt : float or None
        The sampling period (s) a digital law was designed for; None for a
        continuous-time law.
    """

    n_states: int = 0
    state_names: tuple[str, ...] = ()
    plant: Any  # set on the bound copy by :meth:`bind`
    #: the sampling period (s) a digital law was designed for; None: a continuous-time law
    dt: float | None = None

    def bind(self, plant) -> "Controller":
        """A bound copy of this controller, ready for ``plant`` (resolves indices, checks compatibility).

        The controller itself is left as it was, so one controller object can be
        simulated on several plants (or in several processes) at once.
        """
        bound = copy.copy(self)
        bound.plant = plant
        return bound

    def initial_state(self, x0, ref0) -> np.ndarray:
        return np.zeros(np.shape(x0)[:-1] + (self.n_states,))

    def output(self, t, x, xc, ref):  # pragma: no cover - abstract
        raise NotImplementedError

    def derivative(self, t, x, xc, ref):
        return np.zeros(np.shape(x)[:-1] + (self.n_states,))

    def scalar_law(self):
        """A float-only ``f(t, x, xc, ref) -> (u_list, xc_rates_list)``, or None (use the vector path)."""
        return None


class Feedback(Controller):
    """Any static law u = law(t, x, r) given as a vectorized callable returning (..., m).

    Parameters
    ----------
    law : callable
        ``law(t, x, r)`` with x of shape (..., n) and the setpoint r, returning
        the input of shape (..., m) (or (...,) for one input).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> law = tsf.Feedback(lambda t, x, r: 10.0 * (r - x[..., 0]) - 2.0 * x[..., 1])
    >>> law.n_states                    # a static law: simulate(plant, law, ...) runs it
    0
    >>> tsf.Feedback(3.0)
    Traceback (most recent call last):
    ...
    tsfuzzy.exceptions.ArgumentTypeError: law must be callable, got float
    """

    def __init__(self, law: Callable):
        if not callable(law):
            raise ArgumentTypeError(f"law must be callable, got {type(law).__name__}")
        self.law = law

    def output(self, t, x, xc, ref):
        u = np.asarray(self.law(t, x, ref[0]), dtype=float)
        return u if u.shape[-1:] == (self.plant.n_inputs,) and u.ndim == np.ndim(x) else u[..., None]


class StateFeedback(Controller):
    """Linear state feedback about the setpoint's equilibrium: u = -K (x - x_ref(r)).

    Parameters
    ----------
    K : array_like, shape (m, n)
        Gain in python-control's sign convention.
    """

    def __init__(self, K):
        self.K = np.atleast_2d(np.asarray(K, dtype=float))

    def bind(self, plant):
        bound = super().bind(plant)
        bound.K = check_matrix("K", self.K, (plant.n_inputs, plant.n_states))
        return bound

    def error(self, x, r):
        """x - x_ref(r), where x_ref is the equilibrium at position r."""
        e = np.array(x, dtype=float, copy=True)
        k = self.plant.index(self.plant.position_state)
        e[..., k] = e[..., k] - r
        return e

    def output(self, t, x, xc, ref):
        return -np.einsum("mn,...n->...m", self.K, self.error(x, ref[0]))

    def scalar_law(self):
        if type(self) is not StateFeedback:
            return None
        K = self.K.tolist()
        k = self.plant.index(self.plant.position_state)

        def f(t, x, xc, ref):
            e = list(x)
            e[k] -= ref[0]
            return [-sum(a * b for a, b in zip(row, e)) for row in K], []

        return f
