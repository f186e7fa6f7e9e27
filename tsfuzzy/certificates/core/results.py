"""The typed results of the families that state more than P, the gains and a region: one record each.

A certificate of the L2-gain, guaranteed-cost, discrete-time or
fuzzy-Lyapunov family states its own result in ``cert.bounds`` (the layout
of the certificate file, :data:`~tsfuzzy.certificates.core.certificate_schema.CERTIFICATE_FIELDS`).
Code that reads one does it through :func:`result_of`, which dispatches on
``cert.family`` and returns the family's frozen record, never by probing
the keys of ``bounds``:

======================  ======================  ==================================================
``cert.family``         record                  what it states
======================  ======================  ==================================================
``"hinf"``              :class:`L2Gain`         ||z||_2 <= gamma ||w||_2 from x(0) = 0, z = C x + D u
``"cost"``              :class:`GuaranteedCost` J = int (x^T Q x + u^T R u) dt <= bound
``"discrete"``          :class:`SampledDecay`   V(x(k+1)) <= sigma^2 V(x(k)), sampling period T
``"fuzzy-lyapunov"``    :class:`FuzzyLyapunov`  V = x^T (sum_k h_k P_k) x, assuming |dh_k/dt| <= phi_k
======================  ======================  ==================================================

Every other family (and a certificate that records no result, a refused
one) gives None.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["L2Gain", "GuaranteedCost", "SampledDecay", "FuzzyLyapunov", "result_of"]


@dataclass(frozen=True, eq=False)
class L2Gain:
    """The L2-gain family's result: ||z||_2 <= ``gamma`` ||w||_2 from x(0) = 0, z = C x + D u."""

    gamma: float
    C: np.ndarray
    D: np.ndarray

    @classmethod
    def of(cls, bounds: dict) -> "L2Gain":
        return cls(float(bounds["l2_gain"]), np.asarray(bounds["C"], dtype=float),
                   np.asarray(bounds["D"], dtype=float))


@dataclass(frozen=True, eq=False)
class GuaranteedCost:
    """The guaranteed-cost family's result: J <= ``bound`` for the ``objective`` ("x0", "trace", "worst")."""

    objective: str
    x0: np.ndarray | None
    bound: float
    Q: np.ndarray
    R: np.ndarray
    meaning: str
    reference: str

    @classmethod
    def of(cls, bounds: dict) -> "GuaranteedCost":
        c = bounds["cost"]
        return cls(str(c["objective"]), None if c["x0"] is None else np.asarray(c["x0"], dtype=float),
                   float(c["bound"]), np.asarray(c["Q"], dtype=float), np.asarray(c["R"], dtype=float),
                   str(c["meaning"]), str(c["reference"]))


@dataclass(frozen=True, eq=False)
class SampledDecay:
    """The discrete-time family's result: V(x(k+1)) <= ``sigma``^2 V(x(k)) at the sampling period ``dt``."""

    dt: float
    sigma: float
    meaning: str

    @classmethod
    def of(cls, bounds: dict) -> "SampledDecay":
        d = bounds["discrete"]
        return cls(float(d["sampling_time"]), float(d["sigma"]), str(d["meaning"]))


@dataclass(frozen=True, eq=False)
class FuzzyLyapunov:
    """The fuzzy-Lyapunov family's result: the P_k, the assumed rate bounds phi and the certified level."""

    P_k: np.ndarray
    membership_rate: np.ndarray
    level: float
    region_level: float
    sampled_max_rate: np.ndarray
    sample_points: int
    phi_max: float | None
    meaning: str
    reference: str
    exponents: np.ndarray | None = None
    hull: np.ndarray | None = None
    proved_rate: np.ndarray | None = None
    F_j: np.ndarray | None = None  # the non-PDC law's F_j (P_k then holds its X_k: V = x^T X(h)^-1 x)
    X_hi: np.ndarray | None = None

    @classmethod
    def of(cls, bounds: dict) -> "FuzzyLyapunov":
        f = bounds["fuzzy_lyapunov"]
        polynomial = f.get("exponents") is not None
        if f.get("law") == "non-pdc":
            return cls(np.asarray(f["X_k"], dtype=float), np.asarray(f["membership_rate"], dtype=float),
                       float(f["level"]), float(f["region_level"]), np.asarray(f["sampled_max_rate"], dtype=float),
                       int(f["sample_points"]), None if f.get("phi_max") is None else float(f["phi_max"]),
                       str(f["meaning"]), str(f["reference"]),
                       proved_rate=np.asarray(f["rate_proof"]["bound"], dtype=float) if f.get("rate_proof") else None,
                       F_j=np.asarray(f["F_j"], dtype=float), X_hi=np.asarray(f["X_hi"], dtype=float))
        return cls(np.asarray(f["P_k"], dtype=float), np.asarray(f["membership_rate"], dtype=float),
                   float(f["level"]), float(f["region_level"]), np.asarray(f["sampled_max_rate"], dtype=float),
                   int(f["sample_points"]), None if f.get("phi_max") is None else float(f["phi_max"]),
                   str(f["meaning"]), str(f["reference"]),
                   np.asarray(f["exponents"], dtype=int) if polynomial else None,
                   np.asarray(f["hull"], dtype=float) if polynomial else None,
                   np.asarray(f["rate_proof"]["bound"], dtype=float) if f.get("rate_proof") else None)

    @property
    def lyapunov_matrix(self):
        """P(h) as a :class:`~tsfuzzy.certificates.families.fuzzy_lyapunov.region.FuzzyMatrix` (a non-PDC law's
        V = x^T X(h)^-1 x is the family's own: :func:`tsfuzzy.design.fuzzy_claim.fuzzy_claim` builds it)."""
        from ...lmi.simplex_polynomial import FuzzyMatrix

        if self.X_hi is not None:
            raise TypeError("a non-PDC certificate's V = x^T X(h)^-1 x has no P(h) polynomial (P_k holds its X_k)")
        if self.exponents is None:
            return FuzzyMatrix.linear(self.P_k)
        return FuzzyMatrix(self.P_k, self.exponents, self.hull)


_RECORDS: dict[str, Any] = {"hinf": L2Gain, "cost": GuaranteedCost, "discrete": SampledDecay,
                            "fuzzy-lyapunov": FuzzyLyapunov}


def result_of(cert) -> L2Gain | GuaranteedCost | SampledDecay | FuzzyLyapunov | None:
    """The typed result of ``cert``'s family (see the module notes), or None when it states none."""
    record = _RECORDS.get(cert.family)
    if record is None or not cert.bounds:
        return None
    return record.of(cert.bounds)
