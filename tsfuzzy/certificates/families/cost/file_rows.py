"""The guaranteed-cost family's re-check from a certificate file.

U_ij = [[He(P (A_i - B_i K_j)) + Q, K_j^T R], [R K_j, -R]] in the relaxation
the file names (:func:`.build.recheck_cost`), P > 0, and the stated bound:
x0^T P x0, trace(P) or lambda_max(P) recomputed from P (rounded up) must not
exceed it; the objective and x0 must agree.
"""

from __future__ import annotations

import numpy as np

from ....exceptions import TsfuzzyError
from ....lmi.relaxations import get_relaxation
from ...core.certificate import Certificate
from ...core.file_data import CLAIM_SLACK, RecheckRow, bad, matrix, scaling_of
from ...core.problem import Setup
from .build import Problem, bound, recheck_cost

__all__ = ["cost_file_rows"]


def cost_file_rows(cert: Certificate, data) -> list:
    """Every guaranteed-cost LMI and the stated bound, rebuilt from the file (see the module notes)."""
    ev, b = cert.evidence, (cert.bounds or {}).get("cost")
    if ev is None or not isinstance(b, dict):
        raise bad("bounds/cost", "a guaranteed-cost certificate states its bound, Q, R and objective there")
    n, m, r = data.A.shape[1], data.B.shape[2], data.A.shape[0]
    Q = matrix("bounds/cost/Q", b["Q"], (n, n))
    R = matrix("bounds/cost/R", b["R"], (m, m))
    objective = b["objective"]
    x0 = None if b["x0"] is None else matrix("bounds/cost/x0", b["x0"], (n,))
    ev_x0 = None if ev.x0 is None else matrix("evidence/x0", ev.x0, (n,))
    if (objective == "x0") != (x0 is not None):
        raise bad("bounds/cost/x0", f"objective {objective!r} {'needs' if objective == 'x0' else 'takes no'} x0")
    try:
        rel = get_relaxation(cert.relaxation)
    except TsfuzzyError as exc:
        raise bad("relaxation/name", str(exc)) from None
    size = n + m
    names = sorted(sp.name for sp in rel.slacks(r))
    if sorted(ev.slacks) != names:
        raise bad("evidence/slacks", f"holds {sorted(ev.slacks)}; relaxation {rel.name} with {r} rules needs {names}")
    slacks = {k: matrix(f"evidence/slacks/{k}", v, (size, size)) for k, v in ev.slacks.items()}
    setup = Setup(data.A, data.B, data.K, data.K.shape[0] == 1, tuple(ev.pairs), ev.max_active, rel, cert.degree)
    prob = Problem(data.A, data.B, (Q + Q.T) / 2, (R + R.T) / 2, setup, objective, x0, "CLARABEL")
    sc = scaling_of(cert, n, m)
    _, _, rows = recheck_cost(prob, sc, data.P, data.K, slacks, cert.tolerance)
    out = [RecheckRow(str(label), mg, cert.tolerance) for label, mg in rows]
    same_x0 = (x0 is None and ev_x0 is None) or (x0 is not None and ev_x0 is not None and np.array_equal(x0, ev_x0))
    out.append(RecheckRow.check("the cost's x0 is the evidence's x0", same_x0))
    w = np.linalg.eigvalsh((Q + Q.T) / 2)
    out.append(RecheckRow("cost weight Q >= 0 (as cost= accepts it)",
                          float(w.min()) + 1e-12 * float(np.abs(w).max()), 0.0))
    stated = float(b["bound"])
    exact = bound(prob, data.P)
    out.append(RecheckRow(f"stated bound {stated:.6g} >= the objective recomputed from P ({b['objective']})",
                    (stated * (1 + CLAIM_SLACK) - exact) / max(abs(exact), 1e-300), 0.0))
    return out
