"""The sampled-data family: a held PDC law with sampled premises on the continuous model (:mod:`.sampled`)."""

from __future__ import annotations

from ...core.family import Family, Request
from ...core.file_data import with_region_rows
from .file_rows import sampled_file_rows
from .lmis import REFERENCE
from .sampled import certify_sampled, synthesize_sampled

__all__ = ["FAMILY"]

_OPTIONS = ("sampling_period", "decay_rate", "input_bound", "solver", "tolerance")


def _certify(req: Request):
    return certify_sampled(req.ts, req.gains, **req.pick(_OPTIONS))


def _synthesize(req: Request):
    return synthesize_sampled(req.ts, **req.pick(_OPTIONS))


FAMILY = Family(
    name="sampled-data", trigger="sampling_period=T",
    takes=dict({k: None for k in _OPTIONS}, relaxation=("wtg1996",), degree=(1,), backend=("auto", "cvxpy"),
               explain=(True, False), scale=(True,)),
    why_not="its LMIs (the input-delay approach, every pair (rule, gain) a vertex) certify the stability of the "
            "undisturbed sampled loop, with a decay rate and an input bound on the certified set; no output bound, "
            "saturation, disturbance, cost or L2 gain yet",
    applies=lambda req: req.get("sampling_period") is not None,
    certify=_certify, synthesize=_synthesize, file_rows=with_region_rows(sampled_file_rows), ties_gains=True,
    reference=REFERENCE)
