"""Diagonal scaling of states and inputs before an LMI solve.

The LuGre servo's raw numbers span 1e-3 m (bristles) to 1e4 N/m (sigma0).
With x = Ds x~ and u = Su u~ the rules become A~ = Ds^-1 A Ds and
B~ = Ds^-1 B Su. Ds comes from LAPACK's balancing of sum_j |A_j| (powers of
two, so no rounding), Su makes every column of B~ as large as A~.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import matrix_balance

__all__ = ["Scaling", "balance"]


@dataclass(frozen=True, eq=False)
class Scaling:
    """x = diag(state) x~, u = diag(input) u~."""

    state: np.ndarray
    input: np.ndarray

    @property
    def Ds(self):
        return np.diag(self.state)

    @property
    def Su(self):
        return np.diag(self.input)

    def rules(self, As, Bs):
        d, s = self.state, self.input
        return As / d[:, None] * d[None, :], Bs / d[:, None] * s[None, :]

    def to_dict(self):
        return {"state": self.state.tolist(), "input": self.input.tolist()}


def balance(As, Bs, *, enabled: bool = True) -> Scaling:
    """A :class:`Scaling` for the rules (identity when ``enabled`` is False)."""
    n, m = As.shape[1], Bs.shape[2]
    if not enabled:
        return Scaling(np.ones(n), np.ones(m))
    S = np.sum(np.abs(As), axis=0)
    # a faint coupling of every pair keeps a zero row or column (an integrator) from
    # sending its factor to infinity; the factors are then confined to 2^+-30
    S = S + 1e-9 * max(float(S.max()), 1.0) * np.ones((n, n))
    _, (d, _) = matrix_balance(S, permute=False, separate=True)
    d = np.clip(np.asarray(d, dtype=float), 2.0**-30, 2.0**30)
    At = np.abs(As / d[:, None] * d[None, :]).max()
    Bt = np.abs(Bs / d[None, :, None]).max(axis=(0, 1))
    target = max(At, 1.0)
    s = np.where(Bt > 0, target / np.where(Bt > 0, Bt, 1.0), 1.0)
    s = 2.0 ** np.round(np.log2(s))
    return Scaling(d, s)
