"""The sampled-data family's re-check from a certificate file.

The file's ``bounds.sampled_data`` holds the period T and the functional's
matrices P2, P3, R, S, U and the free weighting N (P is the certificate's); the rules are the
evidence's and the gains the file's, one per rule (a law that holds each
rule's gain at the last sample). Every condition of :mod:`.lmis` is rebuilt
in numpy from them (:func:`.sampled.recheck`), and the scope must state the
period the conditions used.
"""

from __future__ import annotations

import numpy as np

from ...core.certificate import Certificate
from ...core.file_data import RecheckRow, bad, matrix, rate_of, region_input_bound_rows
from .sampled import SAMPLED_MARK, recheck, scope_clause

__all__ = ["sampled_file_rows"]


def sampled_file_rows(cert: Certificate, data) -> list:
    """P > 0, the Park block and every Phi(rule, gain), rebuilt from the file."""
    rec = (cert.bounds or {}).get("sampled_data")
    if not isinstance(rec, dict):
        raise bad("bounds/sampled_data", "a sampled-data certificate states its period and matrices there")
    n, r = data.n, data.A.shape[0]
    T = float(rec["sampling_period"])
    if not (np.isfinite(T) and T > 0):
        raise bad("bounds/sampled_data/sampling_period", f"{T!r} must be a positive number")
    P2, P3, R, S, U = (matrix(f"bounds/sampled_data/{k}", rec[k], (n, n)) for k in ("P2", "P3", "R", "S", "U"))
    N = matrix("bounds/sampled_data/N", rec["N"], (4 * n, n))
    R, U = (R + R.T) / 2, (U + U.T) / 2
    K = data.K
    per_rule = K.shape[0] == r

    def gain_index(j: int) -> int:
        return j if per_rule else 0

    alpha = rate_of(cert)
    _, _, rows = recheck(data.A, data.B, K, gain_index, data.P, P2, P3, R, S, U, N, T, cert.tolerance, alpha)
    out = [RecheckRow(str(label), m, cert.tolerance) for label, m in rows]
    out += region_input_bound_rows(cert, data)
    scope = cert.scope or ""
    out.append(RecheckRow.check(f"the scope states the period the conditions used (T = {T:g} s), once, at its end",
                                scope.endswith("; " + scope_clause(T)) and scope.count(SAMPLED_MARK) == 1))
    return out
