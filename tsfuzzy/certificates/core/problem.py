"""The typed problem of the rule-wise LMI families: the rules, the gains, which rules fire together, the relaxation.

:class:`Setup` is what the PDC, saturated, L2-gain and guaranteed-cost LMIs
are built from (:func:`~tsfuzzy.certificates.core.common.setup_for` makes
it from a TS model, a certificate file's re-check from the file).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...lmi.relaxations import Relaxation

__all__ = ["Setup"]


@dataclass(frozen=True, eq=False)
class Setup:
    """Everything an LMI problem needs, in the user's coordinates."""

    As: np.ndarray
    Bs: np.ndarray
    K: np.ndarray | None  # (rK, m, n) for analysis, None for synthesis
    common_gain: bool
    pairs: tuple
    max_active: int
    relaxation: Relaxation
    degree: int
    E: np.ndarray | None = None  # (r, n, q): one disturbance matrix per rule
    W: np.ndarray | None = None  # effective ellipsoid weight diag (q,)

    @property
    def r(self):
        return len(self.As)

    @property
    def n(self):
        return self.As.shape[1]

    @property
    def analysis(self):
        return self.K is not None

    @property
    def ellipsoid(self):
        return self.E is not None
