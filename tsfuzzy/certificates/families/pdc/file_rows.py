"""The PDC family's re-check from a certificate file: :mod:`.formulation`'s LMIs and the bounds they carry."""

from __future__ import annotations

import numpy as np

from ...core.certificate import Certificate
from ...core.file_data import (BOUND_SLACK, FileData, RecheckRow, agreement_row, bad, ellipsoid_bound_row,
                               extent_rows, input_bound_rows, level_of, lmi_rows, rate_of, region_level_row,
                               relaxation_of, stored_slacks)
from ...core.problem import Setup
from .formulation import recheck

__all__ = ["pdc_file_rows"]


def pdc_file_rows(cert: Certificate, data: FileData) -> list:
    """Every PDC LMI of the file (the relaxation it names), then its input, output and ellipsoid bounds."""
    ev = cert.evidence
    if ev is None:
        raise bad("evidence", "is null")
    rel = relaxation_of(cert)
    W = None if data.w_max is None else np.sqrt(data.q) * data.w_max  # as setup_for: sum w^2/w_max^2 <= q
    setup = Setup(data.A, data.B, data.K, data.K.shape[0] == 1, tuple(ev.pairs), ev.max_active, rel, cert.degree,
                  data.E, W)
    alpha = rate_of(cert)
    slacks = stored_slacks(cert, data, rel, data.n + data.q)
    _, _, rows = recheck(setup, data.P, data.K, slacks, alpha, cert.tolerance)
    out = lmi_rows(rows, cert.tolerance)
    Pinv = np.linalg.inv(data.P) if out[0].passed else None  # row 0: P > 0
    if Pinv is None:
        return out
    if cert.input_bound is not None:
        out += input_bound_rows(cert, data.K, Pinv, level_of(cert, data.P, "input_bound"), "x^T P x")
    if cert.output_bound is not None:
        c = ev.output_bound_row
        if c is None:
            raise bad("evidence/output_bound_row", "is null but the certificate states an output bound")
        level = level_of(cert, data.P, "output_bound")
        lam = float(cert.output_bound["requested"])
        achieved = float(np.sqrt(level * max(float(c @ Pinv @ c), 0.0)))
        out.append(RecheckRow(f"output bound max |{cert.output_bound['output']}| <= {lam:g} from x0",
                              1.0 - achieved / (lam * (1 + BOUND_SLACK)), 0.0))
        out.append(agreement_row(f"output bound: achieved max |{cert.output_bound['output']}| from x0",
                                 cert.output_bound["achieved"], achieved))
    if cert.bounds is not None:
        out.append(ellipsoid_bound_row(cert, ev.output_row, Pinv))
    if cert.region_of_attraction is not None:
        out.append(region_level_row(cert, Pinv))
    return out + extent_rows(cert, Pinv)
