"""The parameter-dependent family's re-check from a certificate file.

The file's ``bounds.parameter_dependent`` holds the form ("polya": the P_k
and the degree; "dilated": the X_k, W and xi) and the decay rate; the
rules are the evidence's. Every condition of :mod:`.lmis` is rebuilt in
numpy from them and the stored gain (:func:`.pdlf.recheck_analysis`,
:func:`.pdlf.recheck_dilated`), and the stated decay rate must be the one
the conditions used.
"""

from __future__ import annotations

import numpy as np

from ...core.certificate import Certificate
from ...core.file_data import RecheckRow, bad, matrix
from .pdlf import recheck_analysis, recheck_dilated

__all__ = ["pdlf_file_rows"]


def pdlf_file_rows(cert: Certificate, data) -> list:
    """Every LMI of the stated form, rebuilt from the file (see the module notes)."""
    rec = (cert.bounds or {}).get("parameter_dependent")
    if not isinstance(rec, dict):
        raise bad("bounds/parameter_dependent", "a parameter-dependent certificate states its matrices there")
    r, n = data.A.shape[0], data.A.shape[1]
    if data.K.shape[0] != 1:
        raise bad("gains", f"holds {data.K.shape[0]} gains; a parameter-dependent certificate is of one")
    mats = rec["matrices"]
    if not isinstance(mats, list) or len(mats) != r:
        raise bad("bounds/parameter_dependent/matrices", f"must hold one matrix per vertex ({r})")
    Ms = [matrix(f"bounds/parameter_dependent/matrices/{k}", v, (n, n)) for k, v in enumerate(mats)]
    Ms = [(M + M.T) / 2 for M in Ms]
    lam = float(rec["decay_rate"])
    rows = [RecheckRow.check(f"the stated decay rate {cert.decay_rate!r} is the conditions' {lam:g}",
                             cert.decay_rate is not None and float(cert.decay_rate) == lam and lam >= 0)]
    if rec["form"] == "polya":
        degree = int(rec["degree"])
        if degree != cert.degree or not 0 <= degree <= 100:
            raise bad("bounds/parameter_dependent/degree", f"{degree} is not the certificate's degree {cert.degree}")
        _, _, lmis = recheck_analysis(data.A, data.B, data.K[0], Ms, lam, degree, cert.tolerance)
    elif rec["form"] == "dilated":
        W = matrix("bounds/parameter_dependent/W", rec["W"], (n, n))
        xi = float(rec["xi"])
        if not (np.isfinite(xi) and xi > 0):
            raise bad("bounds/parameter_dependent/xi", f"{xi!r} must be a positive number")
        _, _, lmis = recheck_dilated(data.A, data.B, data.K[0], Ms, W, xi, lam, cert.tolerance)
    else:
        raise bad("bounds/parameter_dependent/form", f"{rec['form']!r} is neither 'polya' nor 'dilated'")
    return rows + [RecheckRow(str(label), m, cert.tolerance) for label, m in lmis]
