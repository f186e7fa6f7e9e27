"""The guaranteed-cost family: J = int (x^T Q x + u^T R u) dt <= x0^T P x0 (:mod:`.cost`)."""

from __future__ import annotations

from ....exceptions import ParameterError
from ...core.family import Family, Request
from ...core.file_data import with_region_rows
from .cost import REFERENCE, certify_cost, synthesize_cost
from .file_rows import cost_file_rows

__all__ = ["FAMILY"]

_OPTIONS = ("cost", "x0", "objective", "relaxation", "degree", "solver", "tolerance", "scale")


def _options(req: Request) -> dict:
    if req["cost"] is None:
        raise ParameterError(f"objective={req['objective']!r} and x0 (in certify) apply with cost=(Q, R) only")
    return req.pick(_OPTIONS)


def _certify(req: Request):
    return certify_cost(req.ts, req.gains, **_options(req))


def _synthesize(req: Request):
    return synthesize_cost(req.ts, **_options(req))


FAMILY = Family(
    name="cost", trigger="cost=(Q, R)",
    takes=dict({k: None for k in _OPTIONS}, backend=("auto", "cvxpy"), explain=(True, False)),
    why_not="the guaranteed-cost LMIs are solved with cvxpy, without decay rate, bounds, saturation or disturbance",
    applies=lambda req: (req["cost"] is not None or req["objective"] is not None
                         or (not req.synthesis and req["x0"] is not None)),
    certify=_certify, synthesize=_synthesize, file_rows=with_region_rows(cost_file_rows), reference=REFERENCE)
