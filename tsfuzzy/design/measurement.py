"""The ``[measurement]`` table of a design file: what the controller measures, for an observer-based design.

Layout::

    [measurement]
    outputs = ["theta"]      # the measured states (y = C x selects them); the others are estimated
    premises = "auto"        # or "estimated": how the law gets its memberships (see tsfuzzy.certify)

With it, the gains are synthesized together with a TS observer
(:func:`tsfuzzy.synthesize` with ``measured=outputs``: the two-step
procedure, certified on the joint loop of the plant state and the
estimation error), and the validation runs the true plant with the
observer-based law (:class:`tsfuzzy.ObserverPDC`) started at the
equilibrium, x_hat(0) = 0, so every run starts with the estimation error
e(0) = x(0); each run is judged against V(x, e) <= e^(-2 alpha t) V(x0, x0).
Only ``gains.method = "synthesis"`` with a decay rate and an input bound
applies (the bound holds on the certified set, shrunk to where it holds; no
output bound, saturation, disturbance model, parameter box, sampled-data or
discrete-time law yet); every other key is refused by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..controllers.observer import ObserverPDC
from .toolbox_keys import refuse_beside

__all__ = ["MeasurementSpec", "parse_measurement", "check_measurement", "observer_law", "MEASUREMENT_KEYS"]

#: the table's keys
MEASUREMENT_KEYS = ("outputs", "premises")

#: the keys of [gains] an observer-based synthesis does not combine with its LMIs
_NOT_WITH_OBSERVER = ("relaxation", "degree", "x0", "phi", "saturation", "gain_bound", "hinf",
                      "lyapunov", "membership_rate", "sampling_period", "objective")


@dataclass(frozen=True)
class MeasurementSpec:
    """[measurement]: the measured states and how the law's premises are computed."""

    outputs: tuple[str, ...]
    premises: str | None = None  # None ("auto") or "estimated"


def parse_measurement(reader: Any) -> MeasurementSpec:
    """The table's values, each checked (the state names against the model later: :func:`check_measurement`)."""
    outputs = reader.get("outputs", list, required=True)
    if not outputs or not all(isinstance(s, str) for s in outputs) or len(set(outputs)) != len(outputs):
        raise reader._err("outputs", f"must be a non-empty list of distinct state names, got {outputs!r}")
    premises = reader.get("premises", str, "auto")
    if premises not in ("auto", "estimated"):
        raise reader._err("premises", f"must be 'auto' or 'estimated', got {premises!r}")
    return MeasurementSpec(tuple(outputs), None if premises == "auto" else premises)


def check_measurement(spec: Any, tables: dict) -> None:
    """Refuse what an observer-based design would not use (see the module notes)."""
    if spec.measurement is None:
        return
    g, m, c = tables["gains"], tables["model"], tables["certificate"]
    if spec.gains.method != "synthesis":
        raise tables["measurement"]._err("outputs", f"applies to gains.method = 'synthesis' only (an observer-based "
                                                    f"synthesis), not to {spec.gains.method!r}")
    if m.given("dt"):
        raise m._err("dt", "does not apply with [measurement]: the observer-based law is continuous-time")
    if spec.model.type == "friction-bounds":
        raise m._err("type", "= 'friction-bounds' has a disturbance E w, which the observer-based certificate "
                             "does not cover yet (it states the decay of the undisturbed joint loop)")
    if spec.uncertainty is not None:
        raise tables["measurement"]._err("outputs", "does not apply with an [uncertainty] table yet (the observer "
                                                    "would need the unknown parameters)")
    refuse_beside(spec, g, c, "[measurement]", _NOT_WITH_OBSERVER, "the observer-based LMIs",
                  "the observer-based certificate states the joint loop's decay and an input bound only")


def observer_law(cert: Any, ts: Any) -> ObserverPDC:
    """The observer-based law of a certificate's record, the estimate started at the equilibrium (x_hat(0) = 0)."""
    rec = cert.bounds["observer"]
    return ObserverPDC(ts, rec["gains"], rec["observer_gains"], measured=rec["C"], premises=rec["rule_premises"])
