"""The plant interface every simulator and design step relies on."""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from .._validation import check_finite_array, check_names
from ..exceptions import ArgumentTypeError, ShapeError

__all__ = ["Plant", "NonlinearPlant"]


class Plant:
    """Base class: a continuous-time plant x' = f(t, x, u).

    Subclasses set ``state_names`` and ``input_names`` and implement
    :meth:`dynamics`, which must accept batches: ``x`` of shape ``(..., n)``
    and ``u`` of shape ``(..., m)``, returning ``(..., n)``.

    Attributes
    ----------
    state_names : tuple of str
        The names of the states, in the order of x.
    input_names : tuple of str
        The names of the inputs, in the order of u (default ``("u",)``).
    position_state : str
        The state a position setpoint applies to (default ``"x"``).
    n_states, n_inputs : int
        The lengths of x and u.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> class Integrator(tsf.Plant):
    ...     state_names = ("x",)
    ...     def dynamics(self, t, x, u):
    ...         return np.asarray(u, dtype=float)
    >>> Integrator().n_states, Integrator().equilibrium(2.0)
    (1, array([2.]))
    """

    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ("u",)
    position_state: str = "x"

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    def index(self, name: str) -> int:
        """Index of the state called ``name``."""
        try:
            return self.state_names.index(name)
        except ValueError:
            raise ShapeError(
                f"{type(self).__name__} has no state {name!r}; its states are {self.state_names}"
            ) from None

    def dynamics(self, t, x, u):  # pragma: no cover - abstract
        raise NotImplementedError

    def jacobian(self, x, u):
        """(A, B) = (df/dx, df/du) at (x, u), by central differences unless overridden."""
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        n, m = self.n_states, self.n_inputs
        A = np.empty(x.shape[:-1] + (n, n))
        B = np.empty(x.shape[:-1] + (n, m))
        for k in range(n):
            h = 1e-6 * max(1.0, float(np.max(np.abs(x[..., k]))))
            dx = np.zeros(n)
            dx[k] = h
            A[..., :, k] = (self.dynamics(0.0, x + dx, u) - self.dynamics(0.0, x - dx, u)) / (2 * h)
        for k in range(m):
            h = 1e-6 * max(1.0, float(np.max(np.abs(u[..., k]))))
            du = np.zeros(m)
            du[k] = h
            B[..., :, k] = (self.dynamics(0.0, x, u + du) - self.dynamics(0.0, x, u - du)) / (2 * h)
        return A, B

    def friction_force(self, x, u=None):
        """Friction force in N at state x (zero for plants without friction)."""
        return np.zeros(np.shape(x)[:-1])

    def equilibrium(self, setpoint: float = 0.0) -> np.ndarray:
        """The state at rest at position ``setpoint`` (all other states zero)."""
        x = np.zeros(self.n_states)
        if self.position_state in self.state_names:
            x[self.index(self.position_state)] = setpoint
        return x

    def check_state(self, x0, name: str = "x0") -> np.ndarray:
        """Validate an initial state (or a batch of them) against this plant."""
        x0 = check_finite_array(name, x0)
        if x0.shape[-1:] != (self.n_states,) or x0.ndim > 2:
            raise ShapeError(
                f"{name} must have shape ({self.n_states},) or (N, {self.n_states}) for states "
                f"{self.state_names}, found {x0.shape}"
            )
        return x0


class NonlinearPlant(Plant):
    """A user's nonlinear model x' = dynamics(t, x, u).

    Parameters
    ----------
    dynamics : callable
        ``dynamics(t, x, u) -> dx``. With ``vectorized=True`` (default) it must
        accept ``x`` of shape ``(..., n)`` and ``u`` of shape ``(..., m)``; with
        ``vectorized=False`` tsfuzzy loops over batches itself (slower).
    state_names, input_names : sequence of str
        Names of the states and inputs, in order.
    position_state : str, optional
        The state a setpoint refers to (default: the first state).
    jacobian : callable, optional
        ``jacobian(x, u) -> (A, B)``; finite differences otherwise.
    vectorized : bool
        Whether ``dynamics`` accepts batches of states (default True); see
        ``dynamics`` above.

    Examples
    --------
    >>> p = NonlinearPlant(lambda t, x, u: np.stack([x[..., 1], -x[..., 0] + u[..., 0]], -1),
    ...                    ["q", "w"], ["tau"])
    >>> p.dynamics(0.0, np.array([1.0, 0.0]), np.array([0.5]))
    array([ 0. , -0.5])
    """

    def __init__(
        self,
        dynamics: Callable,
        state_names: Sequence[str],
        input_names: Sequence[str] = ("u",),
        *,
        position_state: str | None = None,
        jacobian: Callable | None = None,
        vectorized: bool = True,
    ):
        if not callable(dynamics):
            raise ArgumentTypeError(f"dynamics must be callable, got {type(dynamics).__name__}")
        self.state_names = check_names("state_names", state_names)
        self.input_names = check_names("input_names", input_names)
        if not self.state_names or not self.input_names:
            raise ShapeError(f"a plant needs at least one state and one input, got state_names={state_names!r}, "
                             f"input_names={input_names!r}")
        self.position_state = position_state or self.state_names[0]
        self.index(self.position_state)
        self._f = dynamics
        self._jac = jacobian
        self._vectorized = vectorized
        self._batch_checked = not vectorized

    def dynamics(self, t, x, u):
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if self._vectorized and x.ndim > 1 and not self._batch_checked:
            return self._first_batch(t, x, u)
        if self._vectorized or x.ndim == 1:
            return np.asarray(self._f(t, x, u), dtype=float)
        u = np.broadcast_to(u, x.shape[:-1] + u.shape[-1:])
        out = np.empty_like(x)
        for idx in np.ndindex(x.shape[:-1]):
            out[idx] = self._f(t, x[idx], u[idx])
        return out

    def _first_batch(self, t, x, u):
        """The first call on a batch of states: the function must give, state by state, what it gives for one.

        A function written for one state of shape (n,) (scipy style: ``x[0]``, ``x[1]``) fails on x of shape
        (N, n), or returns rows mixed up; compared here with up to three single states, once.
        """
        u_b = np.broadcast_to(u, x.shape[:-1] + u.shape[-1:])
        flat_x, flat_u = x.reshape(-1, x.shape[-1]), u_b.reshape(-1, u_b.shape[-1])
        pick = np.unique(np.linspace(0, flat_x.shape[0] - 1, min(3, flat_x.shape[0])).astype(int))
        why = ""
        try:
            out = np.asarray(self._f(t, x, u), dtype=float)
        except (IndexError, ValueError, TypeError) as exc:
            out, why = None, f"it raised {type(exc).__name__}: {exc}"
        if out is not None and out.shape != x.shape:
            why = f"it returned shape {out.shape} for states of shape {x.shape}"
        elif out is not None:
            one = np.array([np.asarray(self._f(t, flat_x[k], flat_u[k]), dtype=float) for k in pick])
            got = out.reshape(-1, x.shape[-1])[pick]
            if not np.allclose(got, one, rtol=1e-10, atol=1e-12 * max(1.0, float(np.abs(one).max(initial=0)))):
                why = "its rows differ from the same states given one at a time"
        if why:
            raise ShapeError(
                f"the plant's dynamics function does not work on a batch of states x of shape (..., n) ({why}): "
                "it looks written for one state of shape (n,), scipy style; pass vectorized=False to "
                "NonlinearPlant (tsfuzzy then calls it once per state), or index the states as x[..., k]")
        self._batch_checked = True
        return out

    def jacobian(self, x, u):
        if self._jac is not None:
            return self._jac(x, u)
        return super().jacobian(x, u)
