"""The L2-gain family: ||z||_2 <= gamma ||w||_2 from x(0) = 0 (the bounded real lemma, :mod:`.hinf`)."""

from __future__ import annotations

from ...core.family import Family, Request
from ...core.file_data import with_region_rows
from .hinf import certify_hinf, synthesize_hinf
from .lmis import file_rows

__all__ = ["FAMILY"]

_OPTIONS = ("hinf", "relaxation", "degree", "solver", "tolerance", "scale", "explain")


def _certify(req: Request):
    return certify_hinf(req.ts, req.gains, **req.pick(_OPTIONS))


def _synthesize(req: Request):
    return synthesize_hinf(req.ts, **req.pick(_OPTIONS))


FAMILY = Family(
    name="hinf", trigger="hinf",
    takes=dict({k: None for k in _OPTIONS}, backend=("auto", "cvxpy")),
    why_not="the L2-gain certificate has no decay rate, saturation, gain bound, shape or input/output bound, and "
            "is solved through cvxpy",
    applies=lambda req: req["hinf"] is not None, certify=_certify, synthesize=_synthesize,
    file_rows=with_region_rows(file_rows),
    reference="K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001, ch. 8 (the bounded "
              "real lemma of the PDC loop)")
