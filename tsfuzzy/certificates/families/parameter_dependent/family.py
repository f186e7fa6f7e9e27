"""The parameter-dependent family: V = x^T P(alpha) x for every constant parameter of a box (:mod:`.pdlf`)."""

from __future__ import annotations

from ...core.family import Family, Request
from .file_rows import pdlf_file_rows
from .lmis import REFERENCE
from .pdlf import certify_pdlf, synthesize_pdlf

__all__ = ["FAMILY"]


def _certify(req: Request):
    return certify_pdlf(req.ts, req.gains, **req.pick(("decay_rate", "degree", "solver", "tolerance")))


def _synthesize(req: Request):
    return synthesize_pdlf(req.ts, **req.pick(("decay_rate", "solver", "tolerance")))


FAMILY = Family(
    name="parameter-dependent", trigger="lyapunov='parameter-dependent'",
    takes=dict({k: None for k in ("lyapunov", "decay_rate", "degree", "solver", "tolerance")},
               relaxation=("wtg1996", "polya"), backend=("auto", "cvxpy"), explain=(True, False), scale=(True,)),
    why_not="it certifies the decay rate of the undisturbed loop over a box of constant parameters, with one gain "
            "(degree is its Pólya degree in the parameters); no bounds, saturation, cost or L2 gain",
    applies=lambda req: req.get("lyapunov", "quadratic") == "parameter-dependent",
    certify=_certify, synthesize=_synthesize, file_rows=pdlf_file_rows, reference=REFERENCE)
