"""The norm-bounded family's re-check from a certificate file: every WTG condition of the analysis form
(:mod:`.lmis`) rebuilt in numpy from the evidence's rules, the stored gains, P, and the file's H, E and eps."""

from __future__ import annotations

import numpy as np

from ....lmi.relaxations import get_relaxation
from ...core.certificate import Certificate
from ...core.file_data import RecheckRow, bad, matrix
from ...core.problem import Setup
from .norm_bounded import recheck

__all__ = ["norm_bounded_file_rows"]


def norm_bounded_file_rows(cert: Certificate, data) -> list:
    """The analysis conditions and P > 0, rebuilt from the file."""
    rec = (cert.bounds or {}).get("norm_bounded")
    ev = cert.evidence
    if not isinstance(rec, dict) or ev is None:
        raise bad("bounds/norm_bounded", "a norm-bounded certificate states H, E and eps there")
    n = data.n
    H = np.asarray(rec["H"], dtype=float)
    E = np.asarray(rec["E"], dtype=float)
    if H.ndim != 2 or H.shape[0] != n:
        raise bad("bounds/norm_bounded/H", f"has shape {H.shape}, expected ({n}, p)")
    E = matrix("bounds/norm_bounded/E", rec["E"], (E.shape[0] if E.ndim == 2 else -1, n))
    eps = float(rec["epsilon"])
    if not (np.isfinite(eps) and eps > 0):
        raise bad("bounds/norm_bounded/epsilon", f"{eps!r} must be a positive number")
    alpha = 0.0 if cert.decay_rate is None else float(cert.decay_rate)
    setup = Setup(data.A, data.B, data.K, data.K.shape[0] == 1, tuple(ev.pairs), ev.max_active,
                  get_relaxation("wtg1996"), 1)
    _, _, rows = recheck(setup, data.K, H, E, data.P, eps, alpha, cert.tolerance)
    return [RecheckRow(str(label), m, cert.tolerance) for label, m in rows]
