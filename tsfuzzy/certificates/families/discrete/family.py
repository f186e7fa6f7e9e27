"""The discrete-time family: x(k+1) = sum h_i (A_i x + B_i u) with V(k+1) <= sigma^2 V(k) (:mod:`.discrete`)."""

from __future__ import annotations

from ...core.family import Family, Request
from ...core.file_data import with_region_rows
from .discrete import certify_discrete, synthesize_discrete
from .file_rows import discrete_file_rows

__all__ = ["FAMILY"]

_OPTIONS = ("degree", "decay_rate", "tolerance", "solver", "backend", "scale", "explain", "input_bound", "x0", "phi")


def _certify(req: Request):
    return certify_discrete(req.ts, req.gains, req["relaxation"], **req.pick(_OPTIONS))


def _synthesize(req: Request):
    return synthesize_discrete(req.ts, req["relaxation"], **req.pick(_OPTIONS))


FAMILY = Family(
    name="discrete", trigger="a discrete-time model",
    takes={k: None for k in _OPTIONS + ("relaxation",)},
    why_not="they are not implemented for discrete-time models: leave them at their defaults",
    applies=lambda req: bool(getattr(req.ts, "is_discrete", False)),  # (a control.StateSpace has a dt of its own)
    certify=_certify, synthesize=_synthesize, file_rows=with_region_rows(discrete_file_rows),
    reference="K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001, ch. 2 and 3 "
              "(discrete-time PDC)")
