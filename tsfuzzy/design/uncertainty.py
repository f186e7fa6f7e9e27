"""The ``[uncertainty]`` table of a design file: one certificate for a whole box of servo parameters.

Layout (a factory plant names its own keyword arguments instead, each with its nominal value in
``plant.parameters``; its models at the box's corners are joined by :func:`tsfuzzy.uncertain_model`)::

    [uncertainty]
    mass = [0.5, 2.0]        # parameter = [lower, upper]: "mass" or a field of the servo's friction law
    Fs = [10.0, 20.0]
    search = "given"         # or "largest": the largest scaling of the box about the servo's own values
    interior = 4             # validation runs at this many random parameters inside the box (besides its corners)
    seed = 0                 # of those random parameters

The model becomes :func:`tsfuzzy.friction_disturbance_model` with
``uncertainty=`` (its rules the vertices of the box; which parameters it
takes and why its vertices cover the box is in
:func:`tsfuzzy.models.friction_bounds.uncertain_vertices`), and the
certificate holds at every parameter in the box. With ``search =
"largest"`` the pipeline bisects the box's scale about the nominal servo
(:func:`tsfuzzy.certificates.robust_box.search_box`), each step the file's
own synthesis, and keeps the largest box certified; the report names it.
The validation runs the true plant at every corner of the box proved and at
``interior`` random parameters inside it, each judged against the claim.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any, Callable

from ..certificates.robust_box import RobustBox, search_box
from ..exceptions import DesignFileError
from ..friction import FRICTIONS
from ..models.friction_bounds import friction_disturbance_model
from ..ts.uncertainty import ParameterBox

__all__ = ["UncertaintySpec", "parse_uncertainty", "largest_certified_box", "validate_over_box", "parameter_points",
           "at_parameters", "factory_model", "model_over", "box_of",
           "UNCERTAINTY_KEYS", "PARAMETER_NAMES"]

#: Every name a parameter of [uncertainty] may have (the model builder refuses those it has no vertex form for).
PARAMETER_NAMES = tuple(sorted({"mass"} | {f.name for cls in FRICTIONS.values() for f in fields(cls)}))
#: The table's other keys.
UNCERTAINTY_KEYS = ("search", "interior", "seed")
#: The most random interior validation points.
MAX_INTERIOR = 64


@dataclass(frozen=True)
class UncertaintySpec:
    """[uncertainty]: the box (parameter, lower, upper) in the file's order, and how to use it."""

    box: tuple[tuple[str, float, float], ...]
    search: str = "given"
    interior: int = 4
    seed: int = 0

    def mapping(self) -> dict[str, tuple[float, float]]:
        """name -> (lower, upper), as ``friction_disturbance_model(uncertainty=...)`` takes it."""
        return {name: (lo, hi) for name, lo, hi in self.box}


def parse_uncertainty(reader, spec: Any) -> UncertaintySpec:
    """Read [uncertainty]: a servo with a friction-bounds model, or a factory plant (its keyword arguments)."""
    factory = spec.plant.type == "factory"
    if not factory and (spec.plant.type != "servo" or spec.model.type != "friction-bounds"):
        raise DesignFileError(f"{reader.path}: [uncertainty] applies to plant.type = 'servo' with model.type = "
                              "'friction-bounds' (the servo's exact polytopic model, whose vertices cover the box) "
                              "or to a plant.factory (its keyword arguments), not to plant.type = "
                              f"{spec.plant.type!r}, model.type = {spec.model.type!r}")
    params = dict(spec.plant.parameters or {})
    box = []
    for name, value in reader.data.items():
        if name in UNCERTAINTY_KEYS:
            continue
        ok = (isinstance(value, list) and len(value) == 2
              and all(not isinstance(x, bool) and isinstance(x, (int, float)) for x in value)
              and all(x == x and abs(x) != float("inf") for x in value))
        if not ok:
            raise reader._err(name, f"must be [lower, upper] (two finite numbers), got {value!r}")
        if value[0] > value[1]:
            raise reader._err(name, f"= {value!r} is an empty interval: give [lower, upper] with lower <= upper")
        if factory and not (isinstance(params.get(name), (int, float)) and value[0] <= params[name] <= value[1]):
            raise reader._err(name, f"= {value!r} needs the factory's nominal value in plant.parameters, inside the "
                                    f"interval (plant.parameters.{name} = {params.get(name)!r})")
        box.append((name, float(value[0]), float(value[1])))
    if not box:
        raise DesignFileError(f"{reader.path}: [uncertainty] must name at least one parameter, e.g. "
                              "mass = [0.5, 2.0]")
    search = reader.get("search", str, "given")
    return UncertaintySpec(tuple(box), search, reader.get("interior", int, 4, minimum=0, maximum=MAX_INTERIOR),
                           reader.get("seed", int, 0, minimum=0))


def at_parameters(spec: Any, point: dict) -> Any:
    """The design spec with a factory's keyword arguments set to ``point`` (the rest from plant.parameters)."""
    return replace(spec, plant=replace(spec.plant, parameters={**(spec.plant.parameters or {}), **point}))


def factory_model(spec: Any, box: Any, build_model: Callable) -> Any:
    """A factory plant's model over ``box``: ``build_model(spec)`` at its corners, joined by
    :func:`tsfuzzy.uncertain_model` (premises the same at every corner; the cover checked at samples)."""
    from ..ts.robust import uncertain_model

    return uncertain_model(lambda point: build_model(at_parameters(spec, point)), box)


def model_over(spec: Any, plant: Any, build_model: Callable) -> Callable:
    """box -> the design's model over that box (the servo's vertex model, or a factory's joined corners)."""
    m = spec.model
    if spec.plant.type == "factory":
        return lambda box: factory_model(spec, box, build_model)
    return lambda box: friction_disturbance_model(plant, setpoint_rate=m.setpoint_rate,
                                                  velocity_bound=m.velocity_bound, uncertainty=box)


def box_of(spec: Any, plant: Any) -> ParameterBox:
    """The file's box about the plant's own values (the servo's parameters, or the factory's plant.parameters)."""
    if spec.plant.type == "factory":
        return ParameterBox.of(spec.uncertainty.mapping(), dict(spec.plant.parameters or {}))
    nominal = {"mass": float(plant.mass), **{f.name: getattr(plant.friction, f.name) for f in fields(plant.friction)
                                             if isinstance(getattr(plant.friction, f.name), (int, float))}}
    return ParameterBox.of(spec.uncertainty.mapping(), nominal)


def largest_certified_box(spec: Any, plant: Any, ts: Any, gains_and_certificate: Callable,
                          build_model: Callable) -> RobustBox:
    """``search = "largest"``: the file's synthesis on scalings of the box (:func:`search_box`), the largest kept."""
    return search_box(model_over(spec, plant, build_model), ts.uncertainty, lambda t: gains_and_certificate(spec, t))


def parameter_points(spec: Any, ts: Any) -> list[dict[str, float]]:
    """The validation's parameters: every corner of the box proved, then the file's random interior points."""
    box = ts.uncertainty
    u = spec.uncertainty
    interior = box.sample(u.interior, u.seed) if u is not None else []
    return box.corners() + interior


def validate_over_box(spec: Any, plant: Any, ts: Any, K: Any, cert: Any, controller_of: Callable, *,
                      final: Any = None, setpoints: bool = False, executor: Any = None,
                      progress: bool | str = False, plant_at: Callable | None = None):
    """The validation run on the servo at every point of :func:`parameter_points`, every run judged.

    Returns what :func:`~tsfuzzy.design.validation.run_validation` returns (no batch: the plants differ), each
    row carrying its ``parameters`` and naming them in its ``source``.
    """
    from .validation import claim_of, run_validation, summarize

    sims, rows = [], []
    for k, point in enumerate(parameter_points(spec, ts)):
        servo = plant.with_parameters(**point) if plant_at is None else plant_at(point)
        where = ("corner" if k < len(ts.uncertainty.corners()) else "inside") + ": " + ", ".join(
            f"{n}={v:.4g}" for n, v in point.items())
        _, s, r, _ = run_validation(spec, servo, ts, controller_of(ts, K, servo), cert, final=final,
                                    setpoints=setpoints, executor=executor, progress=progress)
        for row in r:
            row["parameters"] = dict(point)
            row["source"] = f"{row['source']} ({where})"
        sims += s
        rows += r
    return None, sims, rows, summarize(claim_of(spec, plant, ts, cert), cert, spec, rows)
