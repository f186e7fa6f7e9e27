"""The saturated family's re-check from a certificate file: :mod:`.saturation`'s LMIs and the claims of its region."""

from __future__ import annotations

import numpy as np

from ....lmi.scaling import Scaling
from ...core.verify import EPS
from ...core.certificate import Certificate
from ...core.file_data import (CLAIM_SLACK, FileData, RecheckRow, agreement_row, bad, extent_rows, rate_of,
                               relaxation_of, shaped, stored_slacks)
from .lmis import SaturatedSolution, recheck_saturated
from .saturation import output_bound_condition

__all__ = ["saturated_file_rows"]


def saturated_file_rows(cert: Certificate, data: FileData) -> list:
    """Every saturated-loop LMI of the file (sector condition, region box), then the claims of its region."""
    ev = cert.evidence
    if ev is None:
        raise bad("evidence", "is null")
    rel = relaxation_of(cert)
    r, n, m = data.A.shape[0], data.n, data.B.shape[2]
    sat = cert.saturation
    u_max = G = T = None
    if sat is not None:
        u_max = shaped("saturation/u_max", sat["u_max"], (m,))
        G = shaped("saturation/auxiliary_gains", sat["auxiliary_gains"], data.K.shape)
        T = np.diag(shaped("saturation/T", sat["T"], (m,)))
        if not (np.all(u_max > 0) and np.all(np.diag(T) > 0)):
            raise bad("saturation", "u_max and T must be > 0")
    roa = cert.region_of_attraction
    if roa is None:
        raise bad("region_of_attraction", "is null for a saturated-loop certificate (its level is there)")
    level = max(float(roa["level"]), float(sat["level"]) if sat is not None else 0.0)
    sc = cert.scaling
    if sc is None:
        raise bad("scaling", "is null; the saturated re-check uses the solve's congruence")
    d, su = shaped("scaling/state", sc["state"], (n,)), shaped("scaling/input", sc["input"], (m,))
    if not (np.all(d > 0) and np.all(su > 0)):
        raise bad("scaling", "state and input factors must be > 0")
    beta = None if ev.beta is None else shaped("evidence/beta", ev.beta, (data.q,))
    if (beta is None) != (data.E is None):
        raise bad("evidence/beta", "the S-procedure multipliers go with a disturbance, and only then")
    for k, b in ev.box:
        if not (0 <= k < n and b > 0):
            raise bad("evidence/box", f"[{k}, {b}] needs a state index 0..{n - 1} and a half-width > 0")
    alpha = rate_of(cert)
    prob = dict(A=data.A, B=data.B, E=data.E, w_max=data.w_max, r=r, pairs=tuple(ev.pairs), max_active=ev.max_active,
                degree=cert.degree, relaxation=rel, u_max=u_max, box=list(ev.box), scaling=Scaling(d, su),
                a=(lambda al: al) if data.E is not None else (lambda al: 2.0 * al))
    slacks = stored_slacks(cert, data, rel, n + (m if sat is not None else 0) + data.q)
    sol = SaturatedSolution(alpha, data.P, data.K, G, T, beta, slacks, None)
    _, _, rows = recheck_saturated(prob, sol, level, cert.tolerance)
    out = [RecheckRow(str(lab), float(mg), 4 * data.q * EPS if lab.startswith("sum beta") else cert.tolerance)
           for lab, mg in rows]
    if beta is not None:
        out.append(RecheckRow("beta >= 0 (S-procedure multipliers)", float(beta.min()), 0.0))
    if not out[0].passed:  # P > 0
        return out
    return out + _saturated_claims(cert, data, level, d)


def _saturated_claims(cert: Certificate, data: FileData, level: float, d: np.ndarray) -> list:
    """The saturated certificate's bounds: output (an LMI), gain bound, x0 inside, level >= 1, linear level."""
    ev = cert.evidence
    out = []
    Pinv = np.linalg.inv(data.P)
    if cert.bounds is not None and ev is not None:
        out.append(RecheckRow("region of attraction level >= 1 (it holds the invariant ellipsoid)", level - 1.0, 0.0))
        outputs = cert.bounds.get("outputs", {})
        c = ev.output_row
        if c is None or len(outputs) != 1:
            raise bad("bounds/outputs", f"{outputs} must state one output, with its row in evidence/output_row")
        (name, bound), = outputs.items()
        label, margin = output_bound_condition(data.P, c, float(bound), name, d)  # [[b^2, c], [c^T, P]] >= 0
        out.append(RecheckRow(label, margin, cert.tolerance))
    if cert.gain_bound is not None:
        kappa = float(cert.gain_bound["requested"])
        achieved = max(float(np.linalg.norm(Kj, 2)) for Kj in data.K)
        out.append(RecheckRow(f"||K_j||_2 <= gain_bound {kappa:g}", (kappa - achieved * (1 + 1e-10)) / kappa, 0.0))
        out.append(agreement_row("gain bound: achieved max_j ||K_j||_2", cert.gain_bound["achieved"], achieved))
    if ev is not None and ev.x0 is not None:
        v = float(ev.x0 @ data.P @ ev.x0)
        out.append(RecheckRow("x0 inside the region of attraction", 1.0 - v / (level * (1 - 1e-9)), 0.0))
    sat = cert.saturation
    if sat is not None and np.any(data.K):
        u = np.asarray(sat["u_max"], dtype=float)
        lin = min(u[l] ** 2 / float(data.K[j, l] @ Pinv @ data.K[j, l]) for j in range(data.K.shape[0])
                  for l in range(data.K.shape[1]) if np.any(data.K[j, l]))
        out.append(RecheckRow("stated linear region (no input saturates)",
                              (lin * (1 + CLAIM_SLACK) - float(sat["linear_level"])) / lin, 0.0))
    return out + extent_rows(cert, Pinv)
