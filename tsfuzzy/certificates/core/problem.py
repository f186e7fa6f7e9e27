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
    gain_of: tuple | None = None  # rule j -> its gain's index (a model with premises and parameter vertices)

    def gain_index(self, j: int) -> int:
        """The gain rule j's law uses: 0 for a common gain, ``gain_of[j]`` for gains tied across parameter
        vertices (the law uses the premise memberships only), else j."""
        if self.common_gain:
            return 0
        return j if self.gain_of is None else int(self.gain_of[j])

    def rule_gains(self, K):
        """One gain per rule from the gains a synthesis found (tied gains repeated for each parameter vertex)."""
        if K is None or self.gain_of is None or self.common_gain:
            return K
        K = np.asarray(K)
        return K[list(self.gain_of)] if K.shape[0] == self.n_gains != self.r else K

    @property
    def n_gains(self) -> int:
        """How many gains a synthesis finds (1, the premises', or one per rule)."""
        if self.common_gain:
            return 1
        return self.r if self.gain_of is None else max(self.gain_of) + 1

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
