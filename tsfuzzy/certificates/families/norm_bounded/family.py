"""The norm-bounded family: PDC quadratic stability for A_i + H F(t) E, ||F(t)|| <= 1 (:mod:`.norm_bounded`)."""

from __future__ import annotations

from ...core.family import Family, Request
from ...core.file_data import with_region_rows
from .file_rows import norm_bounded_file_rows
from .lmis import REFERENCE
from .norm_bounded import certify_norm_bounded, synthesize_norm_bounded

__all__ = ["FAMILY"]

_OPTIONS = ("norm_bounded", "decay_rate", "solver", "tolerance")


def _certify(req: Request):
    return certify_norm_bounded(req.ts, req.gains, **req.pick(_OPTIONS))


def _synthesize(req: Request):
    return synthesize_norm_bounded(req.ts, **req.pick(_OPTIONS))


FAMILY = Family(
    name="norm-bounded", trigger="norm_bounded=(H, E)",
    takes=dict({k: None for k in _OPTIONS}, relaxation=("wtg1996",), degree=(1,), backend=("auto", "cvxpy"),
               explain=(True, False), scale=(True,)),
    why_not="its LMIs are the PDC stability conditions with the S-procedure term, relaxed as in Wang, Tanaka & "
            "Griffin 1996, solved through cvxpy; no other relaxation, no bounds, saturation, disturbance, cost or "
            "L2 gain yet",
    applies=lambda req: req.get("norm_bounded") is not None,
    certify=_certify, synthesize=_synthesize, file_rows=with_region_rows(norm_bounded_file_rows), ties_gains=True,
    reference=REFERENCE)
