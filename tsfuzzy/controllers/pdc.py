"""Parallel distributed compensation: u = -sum_j h_j(x) K_j (x - x_ref)."""

from __future__ import annotations

import numpy as np

from ..exceptions import ShapeError
from .base import Controller, StateFeedback

__all__ = ["PDC"]


class PDC(StateFeedback):
    """The PDC law of a TS model: u = -sum_j h_j(x) K_j (x - x_ref(r)).

    With one gain (shape (m, n) or (1, m, n)) it is a common linear gain and
    needs no memberships (the polytopic case). x_ref is the plant's
    equilibrium at the setpoint r; the memberships are evaluated at the plant
    state x.

    Parameters
    ----------
    ts : TSModel
    gains : array_like or Gains
        Shape (r, m, n) or (m, n).
    """

    def __init__(self, ts, gains):
        K = np.asarray(gains, dtype=float)
        if K.ndim == 2:
            K = K[None]
        if K.shape[1:] != (ts.n_inputs, ts.n_states) or K.shape[0] not in (1, ts.n_rules):
            raise ShapeError(f"gains must have shape ({ts.n_rules}, {ts.n_inputs}, {ts.n_states}) or "
                             f"({ts.n_inputs}, {ts.n_states}), found {K.shape}")
        if not np.all(np.isfinite(K)):
            raise ShapeError("gains contain NaN or inf")
        if K.shape[0] > 1 and not ts.has_memberships:
            raise ShapeError("a TS model without memberships (polytope) takes one common gain, not one per rule")
        self.ts = ts
        self.gains = K

    @property
    def dt(self) -> float | None:  # type: ignore[override]
        """The period of a PDC designed on a discrete-time model (:func:`tsfuzzy.discretize`), else None."""
        return getattr(self.ts, "dt", None)

    def bind(self, plant):
        if tuple(plant.state_names) != tuple(self.ts.state_names):
            raise ShapeError(f"the TS model's states {self.ts.state_names} are not the plant's {plant.state_names}")
        return Controller.bind(self, plant)

    def output(self, t, x, xc, ref):
        e = self.error(x, ref[0])
        if self.gains.shape[0] == 1:
            K = self.gains[0]
            return -np.einsum("mn,...n->...m", K, e)
        h = self.ts.memberships(x)
        return -np.einsum("...j,jmn,...n->...m", h, self.gains, e)
