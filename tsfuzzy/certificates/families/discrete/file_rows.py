"""The discrete-time family's re-check from a certificate file.

[[sigma^2 P - (s - 1) Q, G_ii^T P], [P G_ii, P]] > 0 and the pair terms
(:func:`.recheck.recheck_discrete`), the input bound's LMI, Q >= 0; the
contraction sigma per step is the file's, and a stated decay rate must be
-ln(sigma) / T with the file's sampling time T (so a changed T, sigma or
rate fails); T must also agree with the scope and the model record.
"""

from __future__ import annotations

import numpy as np

from ...core.certificate import Certificate
from ...core.common import start_level
from ...core.file_data import RecheckRow, agreement_row, bad, input_reach, matrix, scaling_of
from ...core.verify import definiteness_margin, rounding_error
from .discrete import DISCRETE_RELAXATIONS
from .recheck import recheck_discrete

__all__ = ["discrete_file_rows"]

#: relative agreement of a stated decay rate with -ln(sigma) / T
RATE_SLACK = 1e-9


def _sampling_rows(cert: Certificate, T: float, sigma: float) -> list:
    """The stated decay rate is -ln(sigma) / T; T agrees with the scope and the model record."""
    out = []
    if cert.decay_rate is not None:
        alpha = float(cert.decay_rate)
        implied = -np.log(sigma) / T
        rel = abs(alpha - implied) / max(abs(implied), abs(alpha), 1e-300) if (alpha or implied) else 0.0
        out.append(RecheckRow(f"decay rate {alpha:.6g} 1/s = -ln(sigma) / T = {implied:.6g} (sigma = {sigma:.6g}, "
                        f"T = {T:g} s)", RATE_SLACK - rel, 0.0))
    said = f"sampling time T = {T:g} s" in cert.scope
    out.append(RecheckRow.check(f"the scope states the sampling time T = {T:g} s", said))
    record = ((cert.model or {}).get("info") or {}).get("discretized")
    if isinstance(record, dict) and "sampling_time" in record:
        given = float(record["sampling_time"])
        out.append(RecheckRow.check(f"the model record's sampling time {given:g} s is T", given == T))
    return out


def discrete_file_rows(cert: Certificate, data) -> list:
    """Every discrete-time LMI (and the input bound's), Q >= 0 and the sampling-time claims, from the file."""
    ev, rec = cert.evidence, (cert.bounds or {}).get("discrete")
    if ev is None or not isinstance(rec, dict):
        raise bad("bounds/discrete", "a discrete-time certificate states its sampling time and sigma there")
    if cert.relaxation not in DISCRETE_RELAXATIONS:
        raise bad("relaxation/name", f"{cert.relaxation!r} is not a discrete-time relaxation "
                                      f"({sorted(DISCRETE_RELAXATIONS)})")
    T, sigma = float(rec["sampling_time"]), float(rec["sigma"])
    if not (T > 0 and 0 < sigma <= 1):
        raise bad("bounds/discrete", f"sampling_time {T} must be > 0 and sigma {sigma} in (0, 1]")
    n, m = data.A.shape[1], data.B.shape[2]
    common = data.K.shape[0] == 1
    relaxed = cert.relaxation == "tanaka1998" and not common
    if sorted(ev.slacks) != (["Q"] if relaxed else []):
        raise bad("evidence/slacks", f"holds {sorted(ev.slacks)}; the {cert.relaxation} discrete-time conditions "
                                      f"{'with' if not common else 'with one common gain'} need "
                                      f"{['Q'] if relaxed else []}")
    Q = matrix("evidence/slacks/Q", ev.slacks["Q"], (n, n)) if relaxed else np.zeros((n, n))
    Q = (Q + Q.T) / 2
    mu = level = None
    if cert.input_bound is not None:
        mu = float(cert.input_bound["requested"])
        level = start_level(ev.x0, ev.phi, data.P)
        if level is None or not mu > 0:
            raise bad("input_bound", "needs evidence/x0 or evidence/phi (the level set it holds on) and a "
                                      "requested bound > 0")
    sc = scaling_of(cert, n, m)
    out = [RecheckRow("P > 0", definiteness_margin(data.P, sc.state, rounding_error(data.P)),
                cert.tolerance)]
    _, _, rows = recheck_discrete(data.A, data.B, data.K, data.P, Q, sigma, () if common else tuple(ev.pairs),
                                  int(ev.max_active), common, cert.tolerance, mu=mu, level=level,
                                  state_scale=sc.state)
    out += [RecheckRow(str(label), mg, cert.tolerance) for label, mg in rows]
    if relaxed:
        w = np.linalg.eigvalsh(Q)  # less LAPACK's eigenvalue error, ~n eps ||Q|| (the solve adds 4 n eps ||Q|| I)
        out.append(RecheckRow("slack Q >= 0 (tanaka1998)", float(w.min()) - 2 * n * np.finfo(float).eps *
                        float(np.abs(w).max()), 0.0))
    if cert.input_bound is not None and level is not None and out[0].passed:
        out.append(agreement_row("input bound: achieved max |u| on the ellipsoid", cert.input_bound["achieved"],
                                 input_reach(data.K, np.linalg.inv(data.P), level)))
    return out + _sampling_rows(cert, T, sigma)
