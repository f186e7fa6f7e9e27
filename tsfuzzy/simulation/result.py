"""The result of :func:`tsfuzzy.simulate`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Simulation"]


@dataclass(frozen=True, eq=False)
class Simulation:
    """Trajectories of a closed loop.

    Arrays have the time axis first for a single run, and the batch axis
    first, then time, for a batch: ``x`` is (T, n) or (N, T, n), ``u`` is
    (T, m) or (N, T, m), ``friction`` and ``reference`` (T,) or (N, T).

    Attributes
    ----------
    t : ndarray, shape (T,)
    x : ndarray
        Plant states, named by ``state_names``.
    u : ndarray
        Plant inputs.
    friction : ndarray
        Friction force in N.
    reference : ndarray
        The position setpoint.
    controller_states : ndarray
        The controller's own states (PID integrator, filters), same layout as x.
    method : str
        Integration method used.
    status : int
        0: reached t_final.
    message : str
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    friction: np.ndarray
    reference: np.ndarray
    controller_states: np.ndarray
    state_names: tuple[str, ...]
    method: str
    status: int = 0
    message: str = "reached t_final"

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def batch(self) -> bool:
        return self.x.ndim == 3

    def state(self, name: str) -> np.ndarray:
        """The trajectory of the state ``name``: (T,) or (N, T)."""
        try:
            k = self.state_names.index(name)
        except ValueError:
            raise KeyError(f"no state {name!r}; states are {self.state_names}") from None
        return self.x[..., k]

    @property
    def error(self) -> np.ndarray:
        """Position error reference - position (the first state is the position)."""
        return self.reference - self.x[..., 0]
