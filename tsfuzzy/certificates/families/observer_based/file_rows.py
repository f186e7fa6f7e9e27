"""The observer-based family's re-check from a certificate file.

The file's ``bounds.observer`` holds the plant's rules, C, the gains K_j and
the observer gains L_j, the premises and the plant's rule pairs. The joint
vertices are rebuilt from them (:func:`.joint.joint_loop`) and must be the
evidence's rules and gains, so neither can be edited alone; then every
condition of :mod:`.lmis` is checked with the file's P, and the scope must
state the observer-based law once, at its end.
"""

from __future__ import annotations

import numpy as np

from ...core.certificate import Certificate
from ...core.file_data import RecheckRow, bad, matrix, rate_of, region_input_bound_rows
from ....exceptions import ParameterError
from .joint import Premises, error_names, joint_loop
from .measured import describe_outputs
from .observer import OBSERVER_MARK, recheck, scope_clause

__all__ = ["observer_file_rows"]


def observer_file_rows(cert: Certificate, data) -> list:
    """The joint loop rebuilt from the record, then P > 0 and every joint condition."""
    rec = (cert.bounds or {}).get("observer")
    if not isinstance(rec, dict):
        raise bad("bounds/observer", "an observer-based certificate states its plant, C and gains there")
    A = np.asarray(rec.get("plant_A"), dtype=float)
    if A.ndim != 3 or A.shape[1] != A.shape[2] or A.shape[0] < 1:
        raise bad("bounds/observer/plant_A", f"has shape {A.shape}, expected (rules, n, n)")
    r, n = A.shape[0], A.shape[1]
    B = np.asarray(rec.get("plant_B"), dtype=float)
    if B.ndim != 3 or B.shape[:2] != (r, n):
        raise bad("bounds/observer/plant_B", f"has shape {B.shape}, expected ({r}, {n}, inputs)")
    m = B.shape[2]
    C = np.asarray(rec.get("C"), dtype=float)
    if C.ndim != 2 or C.shape[1] != n or C.shape[0] < 1:
        raise bad("bounds/observer/C", f"has shape {C.shape}, expected (outputs, {n})")
    p = C.shape[0]
    K = np.stack([matrix(f"bounds/observer/gains/{j}", k, (m, n)) for j, k in enumerate(rec.get("gains") or [])]
                 or [np.zeros((0,))])
    L = np.stack([matrix(f"bounds/observer/observer_gains/{j}", l_, (n, p))
                  for j, l_ in enumerate(rec.get("observer_gains") or [])] or [np.zeros((0,))])
    if K.shape != (r, m, n) or L.shape != (r, n, p):
        raise bad("bounds/observer", f"needs one gain ({m}, {n}) and one observer gain ({n}, {p}) per rule ({r})")
    rp = rec.get("rule_premises")
    if not isinstance(rp, dict):
        raise bad("bounds/observer/rule_premises", "must hold each rule's measured and estimated index")
    try:
        raw = rp.get("pairs")
        pairs = None if raw is None else tuple(tuple(int(v) for v in q) for q in raw)
        if pairs is not None and any(len(q) != 2 or not (0 <= q[0] < r and 0 <= q[1] < r and q[0] != q[1])
                                     for q in pairs):
            raise ParameterError(f"pairs {[list(q) for q in pairs]} are not pairs of distinct rules 0..{r - 1}")
        premises = Premises(tuple(int(v) for v in rp["measured"]), tuple(int(v) for v in rp["estimated"]), pairs)
    except (KeyError, TypeError, ValueError, ParameterError) as err:
        raise bad("bounds/observer/rule_premises", str(err)) from None
    if len(premises.measured) != r or rec.get("premises") != premises.kind:
        raise bad("bounds/observer/premises", f"{rec.get('premises')!r} with {len(premises.measured)} rules does "
                                              f"not fit the rule premises ({premises.kind!r}, {r} rules)")
    names = list(cert.state_names)[:n]
    out_rows = [RecheckRow.check("the states are the plant's and their estimation errors, in that order, and the "
                                 "region bounds plant states only",
                                 list(cert.state_names) == names + list(error_names(names))
                                 and set(cert.region or {}) <= set(names))]
    loop = joint_loop(A, B, C, K, L, premises)
    same = (loop.A.shape == data.A.shape and np.array_equal(loop.A, data.A) and loop.B.shape == data.B.shape
            and np.array_equal(loop.B, data.B) and data.K.shape == loop.K.shape and np.array_equal(loop.K, data.K))
    out = out_rows + [RecheckRow.check("the evidence's rules and gains are the joint loop of the recorded plant, C, "
                                       "K and L", same)]
    alpha = rate_of(cert)
    if not same:
        return out
    _, _, rows = recheck(loop, data.P, cert.tolerance, alpha)
    out += [RecheckRow(str(label), m_, cert.tolerance) for label, m_ in rows]
    out += region_input_bound_rows(cert, data, "z")
    scope = cert.scope or ""
    outputs = describe_outputs(C, list(cert.state_names)[:n])  # the outputs C measures, never the record's text
    out.append(RecheckRow.check(f"the stated outputs are those C measures: y = {outputs}",
                                rec.get("outputs") == outputs))
    out.append(RecheckRow.check("the scope states the observer-based law with its premises and outputs, once, at "
                                "its end", scope.endswith("; " + scope_clause(premises.kind, outputs))
                                and scope.count(OBSERVER_MARK) == 1))
    return out
