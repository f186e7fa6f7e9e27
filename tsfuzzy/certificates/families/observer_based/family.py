"""The observer-based family: the PDC law on a TS observer's estimate, certified on the joint loop (:mod:`.observer`)."""

from __future__ import annotations

from ....exceptions import ParameterError
from ...core.family import Family, Request
from ...core.file_data import with_region_rows
from .file_rows import observer_file_rows
from .lmis import REFERENCE
from .observer import certify_observer, synthesize_observer

__all__ = ["FAMILY"]

_OPTIONS = ("measured", "observer_gains", "premises", "decay_rate", "input_bound", "solver", "tolerance")


def _certify(req: Request):
    return certify_observer(req.ts, req.gains, **req.pick(_OPTIONS))


def _synthesize(req: Request):
    if req.given("observer_gains"):
        raise ParameterError("synthesize(ts, measured=...) designs the observer gains itself: leave observer_gains "
                             "out (or certify gains and observer gains you give with certify)")
    return synthesize_observer(req.ts, **req.pick(_OPTIONS[:1] + _OPTIONS[2:]))


FAMILY = Family(
    name="observer-based", trigger="measured=",
    takes=dict({k: None for k in _OPTIONS}, relaxation=("wtg1996",), degree=(1,), backend=("auto", "cvxpy"),
               explain=(True, False), scale=(True,)),
    why_not="its LMIs (the joint loop of the plant, the TS observer and the PDC law on the estimate) certify the "
            "undisturbed loop with a decay rate and an input bound on the certified set; no output bound, "
            "saturation, disturbance, cost or L2 gain yet",
    applies=lambda req: req.get("measured") is not None,
    certify=_certify, synthesize=_synthesize, file_rows=with_region_rows(observer_file_rows), reference=REFERENCE)
