"""The plant and model builders a design file chooses from, keyed by ``[plant] type`` and ``[model] type``.

The pipeline knows no plant and no model: it looks up ``spec.plant.type`` in
:data:`PLANTS` and ``spec.model.type`` in :data:`MODELS` and calls what it
finds. Whatever is special about a plant or a model (that a servo tracks
setpoints, that a bounded-friction model's common gain is fed back on the
servo's states, the comparisons with the seed's gains) lives in its entry.

A plant builder returns a :class:`BuiltPlant`: the plant, whether the
validation gives it setpoints, and what its factory supplied besides (a
:class:`~tsfuzzy.QuasiLPV` or a ready :class:`~tsfuzzy.TSModel`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Callable

import numpy as np

from ..controllers.base import Controller, StateFeedback
from ..controllers.pdc import PDC
from ..exceptions import DesignFileError, TsfuzzyError
from ..friction import FRICTIONS
from ..models import friction_disturbance_model, pendulum_sector_model, pendulum_two_rule_model, quasi_lpv
from ..plants.base import Plant
from ..plants.motor import DCMotor
from ..plants.pendulum import inverted_pendulum
from ..plants.servo import Servo
from ..ts.construct import local_model, sector_model
from ..ts.lpv import QuasiLPV
from ..ts.model import TSModel
from .comparisons import compare_seed_gains, final_certificate
from .factory import call_factory
from .spec import DesignSpec

__all__ = ["BuiltPlant", "PlantBuilder", "ModelBuilder", "PLANTS", "MODELS", "plant_builder", "model_builder",
           "embed_gain", "state_feedback"]


@dataclass(frozen=True, eq=False)
class BuiltPlant:
    """A design file's plant and what came with it.

    Attributes
    ----------
    plant : Plant
    tracks_setpoints : bool
        The validation moves it to ``validation.setpoints`` (a position servo);
        otherwise it is regulated to its equilibrium from initial states.
    lpv : QuasiLPV or None
        A quasi-LPV form supplied by a plant factory.
    ts : TSModel or None
        A TS model supplied by a plant factory (``model.type = "factory"``).
    """

    plant: Plant
    tracks_setpoints: bool = False
    lpv: QuasiLPV | None = None
    ts: TSModel | None = None


@dataclass(frozen=True)
class PlantBuilder:
    """``build(spec) -> BuiltPlant`` for one ``plant.type``."""

    name: str
    build: Callable[[DesignSpec], BuiltPlant]


@dataclass(frozen=True)
class ModelBuilder:
    """One ``model.type``: how its TS model is built and how its gains drive the plant.

    Attributes
    ----------
    build : callable
        ``build(spec, built) -> TSModel``.
    controller : callable
        ``controller(ts, K, plant) -> Controller``: the law the validation simulates.
    compare : callable or None
        ``compare(spec, plant, ts) -> {label: Certificate}``: other gains certified on the same model.
    final : callable or None
        ``final(spec, plant, ts, cert, gains) -> dict or None``: a second certificate judged after a move.
    """

    name: str
    build: Callable[[DesignSpec, BuiltPlant], TSModel]
    controller: Callable[[TSModel, np.ndarray, Plant], Controller]
    compare: Callable[[DesignSpec, Plant, TSModel], dict] | None = None
    final: Callable[..., dict | None] | None = None


# --- plants -------------------------------------------------------------------------------------------------------
_FRICTIONS: dict[str, Any] = FRICTIONS


def _with_overrides(cls, params, key, spec):
    """``"seed"`` or a table of parameters that override the seed's (Table 1) values."""
    if params == "seed":
        return cls.seed()
    if not isinstance(params, dict):
        raise DesignFileError(f"{spec.path}: {key} must be \"seed\" or a table of parameters, got {params!r}")
    allowed = [f.name for f in fields(cls)]
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise DesignFileError(f"{spec.path}: unknown key {unknown[0]!r} in {key}; allowed: {allowed}")
    try:
        return cls.seed(**params)
    except ValueError as exc:
        raise DesignFileError(f"{spec.path}: {key}: {exc}") from None


def _servo(spec: DesignSpec) -> BuiltPlant:
    p = spec.plant
    fr = _with_overrides(_FRICTIONS[p.friction], p.friction_params, "plant.friction_params", spec)
    motor = _with_overrides(DCMotor, p.motor, "plant.motor", spec)
    return BuiltPlant(Servo(fr, motor, mass=p.mass), tracks_setpoints=True)


def _pendulum(spec: DesignSpec) -> BuiltPlant:
    return BuiltPlant(inverted_pendulum())


def _factory(spec: DesignSpec) -> BuiltPlant:
    plant, extra = call_factory(spec)
    return BuiltPlant(plant, lpv=extra if isinstance(extra, QuasiLPV) else None,
                      ts=extra if isinstance(extra, TSModel) else None)


PLANTS: dict[str, PlantBuilder] = {b.name: b for b in (
    PlantBuilder("servo", _servo), PlantBuilder("pendulum", _pendulum), PlantBuilder("factory", _factory))}


# --- controllers --------------------------------------------------------------------------------------------------
def embed_gain(K: np.ndarray, ts: TSModel, plant: Plant) -> np.ndarray:
    """A common gain on the model's states as a gain on the plant's: columns placed by state name, zeros elsewhere.

    The bounded-friction model's states (x - r, v, i) are among the LuGre servo's (x, v, i, z): the gain
    on z is 0. When the names differ the states are taken in order (the counts must then agree).
    """
    K = np.asarray(K, dtype=float).reshape(plant.n_inputs, -1)
    if all(s in plant.state_names for s in ts.state_names):
        out = np.zeros((K.shape[0], plant.n_states))
        out[:, [plant.index(s) for s in ts.state_names]] = K
        return out
    if K.shape[1] != plant.n_states:
        raise DesignFileError(f"the model's states {ts.state_names} are not the plant's {plant.state_names}: "
                              "name the model's states after the plant's")
    return K


def state_feedback(ts: TSModel, K: np.ndarray, plant: Plant) -> Controller:
    """u = -K x on the plant's states, for a common gain of a model without memberships."""
    return StateFeedback(embed_gain(K, ts, plant))


def _pdc_or_common(ts: TSModel, K: np.ndarray, plant: Plant) -> Controller:
    """PDC with the model's memberships, or one common gain when the rules are polytope vertices."""
    if ts.has_memberships:
        return PDC(ts, np.asarray(K, dtype=float))
    return state_feedback(ts, K, plant)


# --- models -------------------------------------------------------------------------------------------------------
def _lpv_of(spec: DesignSpec, built: BuiltPlant) -> QuasiLPV:
    if built.lpv is not None:
        return built.lpv
    try:
        return quasi_lpv(built.plant)
    except TsfuzzyError as exc:
        raise DesignFileError(f"{spec.path}: model.type = {spec.model.type!r} needs a quasi-LPV form of the plant: "
                              f"{exc}") from None


def _sector(spec: DesignSpec, built: BuiltPlant) -> TSModel:
    region = spec.model.region or {}
    return sector_model(_lpv_of(spec, built), {k: tuple(v) for k, v in region.items()})


def _local(spec: DesignSpec, built: BuiltPlant) -> TSModel:
    return local_model(_lpv_of(spec, built), spec.model.points or {}, membership=spec.model.membership)


def _friction_bounds(spec: DesignSpec, built: BuiltPlant) -> TSModel:
    m = spec.model
    u = spec.uncertainty
    return friction_disturbance_model(built.plant, setpoint_rate=m.setpoint_rate,  # type: ignore[arg-type]
                                      velocity_bound=m.velocity_bound,  # type: ignore[arg-type]
                                      uncertainty=None if u is None else u.mapping())


def _pendulum_local(spec: DesignSpec, built: BuiltPlant) -> TSModel:
    return pendulum_two_rule_model()


def _pendulum_sector(spec: DesignSpec, built: BuiltPlant) -> TSModel:
    ts, _ = pendulum_sector_model(np.radians(spec.model.theta_max_deg), spec.model.omega_max)
    return ts


def _given(spec: DesignSpec, built: BuiltPlant) -> TSModel:
    if built.ts is None:
        raise DesignFileError(f"{spec.path}: model.type = 'factory' needs plant.factory to return a (plant, TSModel) "
                              "pair; it returned a plant" + (" and a QuasiLPV (use model.type = 'sector' or "
                                                             "'local')" if built.lpv is not None else " only"))
    return built.ts


MODELS: dict[str, ModelBuilder] = {b.name: b for b in (
    ModelBuilder("sector", _sector, _pdc_or_common), ModelBuilder("local", _local, _pdc_or_common),
    ModelBuilder("friction-bounds", _friction_bounds, state_feedback, compare_seed_gains, final_certificate),
    ModelBuilder("pendulum-local", _pendulum_local, _pdc_or_common),
    ModelBuilder("pendulum-sector", _pendulum_sector, _pdc_or_common),
    ModelBuilder("factory", _given, _pdc_or_common))}


def _registered(table: dict, key: str, spec: DesignSpec):
    """``table[spec.<key>]``, or a DesignFileError naming the key and what is allowed."""
    section, field = key.split(".")
    value = getattr(getattr(spec, section), field)
    try:
        return table[value]
    except KeyError:
        raise DesignFileError(f"{spec.path}: {key} must be one of {sorted(table)}, got {value!r}") from None


def plant_builder(spec: DesignSpec) -> PlantBuilder:
    """The registered builder of ``spec.plant.type``."""
    return _registered(PLANTS, "plant.type", spec)


def model_builder(spec: DesignSpec) -> ModelBuilder:
    """The registered builder of ``spec.model.type``."""
    return _registered(MODELS, "model.type", spec)
