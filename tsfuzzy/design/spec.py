"""Design files (``designs/*.toml``) parsed into validated frozen objects.

Every table accepts only the keys listed in ``ALLOWED``; an unknown key, a
wrong type or a bad value raises :class:`~tsfuzzy.DesignFileError` naming
the file, the key and what is allowed.

Layout::

    name = "lugre_certified"            # used for the output folder
    description = "..."

    [plant]        type = "servo" | "pendulum" | "factory"; friction = "lugre" | "stribeck" | "coulomb";
                   friction_params = "seed" or a table overriding Table 1 (e.g. {Fs = 20.0});
                   motor = "seed" or such a table; mass = 1.0;
                   factory = "package.module:function" (a user's plant; implies type = "factory") and
                   parameters = {...} (its keyword arguments): see :mod:`tsfuzzy.design.factory`
    [model]        type = "sector" | "local" | "friction-bounds" | "pendulum-local" | "pendulum-sector" |
                   "factory" (the TS model a plant factory returned);
                   region = {v = [-0.5, 0.5]}; points = {v = [...]}; membership = "triangular" | "gaussian";
                   theta_max_deg, omega_max (pendulum-sector); setpoint_rate = rho (m/s) and
                   velocity_bound = "auto" | number (m/s, LuGre only) for friction-bounds;
                   dt = T (s): the sampling period; the model discretized (zero-order hold), a digital PDC
    [gains]        method = "rulewise-lqr" | "synthesis" | "guaranteed-cost"; Q = [diagonal] or [[matrix]]; R = ...;
                   objective = "x0" | "trace" | "worst" (guaranteed-cost; see tsfuzzy.design.toolbox_keys);
                   hinf = {C = "x" or [[...]], D = [[...]]} (synthesis: the smallest certified L2 gain);
                   relaxation; degree; decay_rate = number | "max"; input_bound; x0; phi;
                   saturation = u_max (the actuator clips at it: the saturated loop is certified);
                   gain_bound = kappa (||K_j||_2 <= kappa); scale = true | false (the LMIs' state scaling,
                   default true; false solves in the user's units); sampling_period = T (s: the held law
                   certified on the continuous model, gaps between samples <= T; see tsfuzzy.design.toolbox_keys)
    [reference]    rate = rho (servo): the validation's setpoints move from 0 as a SetpointRamp at
                   |r'| = rho (at most model.setpoint_rate, the rate the certificate covers)
    [certificate]  relaxation; degree; decay_rate; output (a state name); compare = ["pid", "rulewise-lqr"];
                   lyapunov = "quadratic" | "fuzzy" and membership_rate = phi | [phi_k] | "max",
                   lyapunov_degree = g, rate_term = "auto" | "vertices" | "slack" (also in [gains] for a
                   synthesis; see tsfuzzy.design.toolbox_keys)
    [validation]   setpoints = [...] (servo); initial_states = [[...], ...]; t_final; method; step (rk4 only,
                   default 1e-4 s); n_points; u_max (actuator limit in the simulations; default
                   gains.saturation, the certified limit)
    [measurement]  outputs = ["theta"] (the measured states: the gains act on a TS observer's estimate, certified
                   on the joint loop); premises = "auto" | "estimated" (see tsfuzzy.design.measurement)
    [robustness]   grid = {mass = [0.5, 5.0, 20], Fs = [10.0, 40.0, 20]} (parameter = [start, stop, count]:
                   "mass" or a field of the friction law); executor = "serial" | "processes" | "dask";
                   workers = 2 (processes / dask): the design's gains certified at every grid point
                   (:func:`tsfuzzy.robust_certification`; servo with a friction-bounds model only)

A key that does not apply to the design is refused, not ignored
(:func:`check_applicability`): the ``[certificate]`` relaxation, degree and
decay rate of a synthesis design (its certificate is the synthesis's own; set
them in ``[gains]``) unless equal to those of ``[gains]``; a decay rate on a
friction-bounds (invariant-ellipsoid) model, whose rate is searched; ``degree``
for a relaxation other than ``polya``; ``step`` for an adaptive method; the
synthesis keys of a rule-wise LQR design and Q/R of a synthesis; model keys
of another model type; keys renamed in tsfuzzy 0.2 by their new name
(``model.sampling_time`` is ``model.dt``, as in python-control, and
``validation.dt``, the rk4 step, is ``validation.step``: :data:`RENAMED`);
servo keys on the pendulum; input_bound or phi with
gains.saturation / gain_bound (the saturated loop bounds |u| by the actuator);
velocity_bound on a friction other than LuGre; [reference] rate without a
model.setpoint_rate, or larger than it. Booleans are never
numbers, integers must be integers (``degree = 1.5`` is refused).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..certificates.families.saturated.lmis import SATURATION_MAX
from ..exceptions import DesignFileError, ParameterError
from ..friction import FRICTIONS
from ..simulation.checks import ADAPTIVE, T_FINAL_MAX
from ..simulation.simulate import check_output_size
from .factory import parse_factory
from .robustness import RobustnessSpec, check_robustness, parse_robustness
from .measurement import MEASUREMENT_KEYS, MeasurementSpec, check_measurement, parse_measurement
from .uncertainty import PARAMETER_NAMES, UNCERTAINTY_KEYS, UncertaintySpec, parse_uncertainty
from .toolbox_keys import OBJECTIVES, check_toolbox_keys, parse_fuzzy_form, parse_hinf, parse_law, parse_lyapunov

from .._validation import MAX_DEGREE  # the library-wide limit on Polya degrees

__all__ = ["DesignSpec", "PlantSpec", "ModelSpec", "GainsSpec", "CertificateSpec", "ValidationSpec", "ReferenceSpec",
           "RobustnessSpec", "load_design", "check_x0_in_region", "ALLOWED"]

ALLOWED = {
    "": {"name", "description", "plant", "model", "gains", "certificate", "validation", "reference", "robustness",
         "uncertainty", "measurement"},
    "plant": {"type", "friction", "friction_params", "motor", "mass", "factory", "parameters"},
    "model": {"type", "region", "points", "membership", "theta_max_deg", "omega_max", "setpoint_rate",
              "velocity_bound", "dt"},
    "gains": {"method", "Q", "R", "relaxation", "degree", "decay_rate", "input_bound", "x0", "phi", "saturation",
              "gain_bound", "scale", "objective", "hinf", "lyapunov", "membership_rate", "sampling_period",
              "lyapunov_degree", "rate_term", "law"},
    "reference": {"rate"},
    "certificate": {"relaxation", "degree", "decay_rate", "output", "compare", "lyapunov", "membership_rate",
                    "lyapunov_degree", "rate_term"},
    "validation": {"setpoints", "initial_states", "t_final", "method", "step", "n_points", "u_max"},
    "robustness": {"grid", "executor", "workers"},
    "uncertainty": set(PARAMETER_NAMES) | set(UNCERTAINTY_KEYS),
    "measurement": set(MEASUREMENT_KEYS),
}
#: keys a design file of an earlier tsfuzzy used, refused with their new name
RENAMED = {
    ("model", "sampling_time"): "model.dt (the sampling period, named as in python-control)",
    ("validation", "dt"): "validation.step (the rk4 step; dt is the sampling period, model.dt)",
}
CHOICES = {
    ("plant", "type"): ("servo", "pendulum", "factory"),
    ("plant", "friction"): tuple(FRICTIONS),
    ("model", "type"): ("sector", "local", "friction-bounds", "pendulum-local", "pendulum-sector", "factory"),
    ("model", "membership"): ("triangular", "gaussian"),
    ("gains", "method"): ("rulewise-lqr", "synthesis", "guaranteed-cost"),
    ("gains", "objective"): OBJECTIVES,
    ("validation", "method"): ("lsoda", "radau", "rk4"),
    ("robustness", "executor"): ("serial", "processes", "dask"),
    ("uncertainty", "search"): ("given", "largest"),
}


class _Reader:
    def __init__(self, path, table, data, extra=frozenset()):
        self.path, self.table, self.data = path, table, data
        unknown = set(data) - ALLOWED[table] - set(extra)  # extra: keys a table takes from another (a factory's)
        for key in sorted(unknown):
            if (table, key) in RENAMED:
                raise DesignFileError(f"{path}: {table}.{key} is {RENAMED[table, key]} now; rename the key")
        if unknown:
            where = f"[{table}]" if table else "the top level"
            raise DesignFileError(f"{path}: unknown key {sorted(unknown)[0]!r} in {where}; "
                                  f"allowed: {sorted(ALLOWED[table])}")

    def _err(self, key, what):
        where = f"{self.table}.{key}" if self.table else key
        return DesignFileError(f"{self.path}: {where} {what}")

    def get(self, key, kind, default=None, *, required=False, positive=False, minimum=None, maximum=None):
        if key not in self.data:
            if required:
                raise self._err(key, "is required")
            return default
        v = self.data[key]
        if kind is float:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise self._err(key, f"must be a number, got {v!r}")
            v = float(v)
            if v != v or v in (float("inf"), -float("inf")):
                raise self._err(key, f"must be a finite number, got {v!r}")
            if positive and not v > 0:
                raise self._err(key, f"must be > 0, got {v!r}")
        elif kind is int:
            if isinstance(v, bool) or not isinstance(v, int):
                raise self._err(key, f"must be an integer, got {v!r}")
            if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
                bounds = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
                raise self._err(key, f"must be an integer {bounds}, got {v!r}")
        elif kind is str:
            if not isinstance(v, str):
                raise self._err(key, f"must be a string, got {v!r}")
            choices = CHOICES.get((self.table, key))
            if choices and v not in choices:
                raise self._err(key, f"must be one of {list(choices)}, got {v!r}")
        elif kind is bool:
            if not isinstance(v, bool):
                raise self._err(key, f"must be true or false, got {v!r}")
        elif kind is list:
            if not isinstance(v, list):
                raise self._err(key, f"must be a list, got {v!r}")
        elif kind is dict:
            if not isinstance(v, dict):
                raise self._err(key, f"must be a table, got {v!r}")
        return v

    def number_or_max(self, key):
        v = self.data.get(key)
        if v is None or v == "max":
            return v
        if isinstance(v, str):
            raise self._err(key, f"must be a number >= 0 or \"max\", got {v!r}")
        v = self.get(key, float)
        if v < 0:
            raise self._err(key, f"must be a number >= 0 or \"max\", got {v!r}")
        return v

    def given(self, key) -> bool:
        return key in self.data


@dataclass(frozen=True)
class PlantSpec:
    type: str = "servo"
    friction: str = "lugre"
    friction_params: object = "seed"
    motor: object = "seed"
    mass: float = 1.0
    factory: str | None = None
    parameters: dict | None = None


@dataclass(frozen=True)
class ModelSpec:
    type: str
    region: dict | None = None
    points: dict | None = None
    membership: str = "triangular"
    theta_max_deg: float = 60.0
    omega_max: float = 2.0
    setpoint_rate: float | None = None
    velocity_bound: object = None
    dt: float | None = None  # the sampling period of a digital PDC


@dataclass(frozen=True)
class GainsSpec:
    method: str
    Q: list | None = None
    R: list | None = None
    relaxation: str = "wtg1996"
    degree: int = 1
    decay_rate: float | str | None = None  # a number or "max"
    input_bound: float | None = None
    x0: list | None = None
    phi: float | None = None
    saturation: float | None = None
    gain_bound: float | None = None
    scale: bool = True
    objective: str | None = None
    hinf: tuple | None = None  # (C, D): the L2 gain from w to z = C x + D u
    lyapunov: str = "quadratic"  # or "fuzzy" (with membership_rate)
    membership_rate: object = None  # phi: a number, one per rule, or "max"
    sampling_period: float | None = None  # T: a held law on the continuous model, gaps <= T
    lyapunov_degree: int | None = None  # g: P(h) a polynomial of degree g (lyapunov = "fuzzy")
    rate_term: str = "auto"  # how the fuzzy conditions take the rate term: "auto", "vertices" or "slack"
    law: str = "pdc"  # or "non-pdc": u = -F(h) X(h)^-1 x (lyapunov = "fuzzy", method = "synthesis")


@dataclass(frozen=True)
class ReferenceSpec:
    rate: float | None = None


@dataclass(frozen=True)
class CertificateSpec:
    relaxation: str = "wtg1996"
    degree: int = 1
    decay_rate: float | str | None = None  # a number or "max"
    output: str | None = None
    compare: tuple = ()
    lyapunov: str = "quadratic"
    membership_rate: object = None
    lyapunov_degree: int | None = None
    rate_term: str = "auto"


@dataclass(frozen=True)
class ValidationSpec:
    setpoints: tuple = (0.0,)
    initial_states: tuple = ()
    t_final: float = 2.0
    method: str = "lsoda"
    step: float | None = None  # the rk4 step
    n_points: int = 1001
    u_max: object = None


@dataclass(frozen=True)
class DesignSpec:
    name: str
    path: str
    description: str
    plant: PlantSpec
    model: ModelSpec
    gains: GainsSpec
    certificate: CertificateSpec
    validation: ValidationSpec = field(default_factory=ValidationSpec)
    reference: ReferenceSpec = field(default_factory=ReferenceSpec)
    robustness: RobustnessSpec | None = None
    uncertainty: UncertaintySpec | None = None
    measurement: MeasurementSpec | None = None


def _number_list(reader, key, default=None, *, depth=(1, 2)):
    """A list of finite numbers (depth 1) or of lists of them (depth 2), rectangular."""
    v = reader.get(key, list, default)
    if not v:
        return v

    def bad(x):
        raise reader._err(key, f"must hold {'lists of ' if depth == (2,) else ''}numbers, got {x!r}")

    nested = [isinstance(x, list) for x in v]
    if any(nested) and not all(nested):
        bad(v)
    if (2 if v and all(nested) else 1) not in depth:
        bad(v)
    rows = v if v and all(nested) else [v]
    for row in rows:
        if len(row) != len(rows[0]):
            raise reader._err(key, f"rows must have equal lengths, got {v!r}")
        for x in row:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or x != x or abs(x) == float("inf"):
                bad(x)
    return v


def load_design(path) -> DesignSpec:
    """Read and validate a design file."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise DesignFileError(f"{path}: no such design file") from None
    except IsADirectoryError:
        raise DesignFileError(f"{path}: is a directory, not a design file") from None
    except UnicodeDecodeError as exc:
        raise DesignFileError(f"{path}: not a text (UTF-8) file: {exc.reason}") from None
    except OSError as exc:
        raise DesignFileError(f"{path}: cannot read the design file: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(f"{path}: not valid TOML: {' '.join(str(exc).split())}") from None
    top = _Reader(path, "", raw)
    name = top.get("name", str, path.stem)
    tables = {}
    for t in ("plant", "model", "gains", "certificate", "validation", "reference", "robustness", "measurement"):
        tables[t] = _Reader(path, t, top.get(t, dict, {}, required=t in ("model", "gains")))
    plant = _plant_spec(tables["plant"])
    # a factory's [uncertainty] names its keyword arguments (plant.parameters holds their nominal values)
    tables["uncertainty"] = _Reader(path, "uncertainty", top.get("uncertainty", dict, {}),
                                    extra=set(plant.parameters or {}) if plant.factory else frozenset())
    m = tables["model"]
    model = ModelSpec(m.get("type", str, required=True), m.get("region", dict), m.get("points", dict),
                      m.get("membership", str, "triangular"), m.get("theta_max_deg", float, 60.0, positive=True),
                      m.get("omega_max", float, 2.0, positive=True), m.get("setpoint_rate", float, positive=True),
                      _velocity_bound(m), m.get("dt", float, None, positive=True))
    if model.type in ("sector",) and not model.region:
        raise m._err("region", "is required for a sector model")
    if model.type == "local" and not model.points:
        raise m._err("points", "is required for a local model")
    g = tables["gains"]
    lyapunov, membership_rate = parse_lyapunov(g)
    gains = GainsSpec(g.get("method", str, required=True), _number_list(g, "Q"), _number_list(g, "R"),
                      g.get("relaxation", str, "wtg1996"), g.get("degree", int, 1, minimum=0, maximum=MAX_DEGREE),
                      g.number_or_max("decay_rate"),
                      g.get("input_bound", float, None, positive=True), _number_list(g, "x0", depth=(1,)),
                      g.get("phi", float, None, positive=True), g.get("saturation", float, None, positive=True),
                      g.get("gain_bound", float, None, positive=True), g.get("scale", bool, True),
                      g.get("objective", str), parse_hinf(g), lyapunov, membership_rate,
                      g.get("sampling_period", float, None, positive=True))
    lyapunov_degree, rate_term = parse_fuzzy_form(g, gains.lyapunov)
    gains = replace(gains, lyapunov_degree=lyapunov_degree, rate_term=rate_term, law=parse_law(g, gains.lyapunov))
    if gains.method != "synthesis" and (gains.Q is None or gains.R is None):
        raise g._err("Q", "and gains.R are required for "
                     + ("rule-wise LQR" if gains.method == "rulewise-lqr" else "a guaranteed-cost design"))
    c = tables["certificate"]
    cert = CertificateSpec(c.get("relaxation", str, gains.relaxation),
                           c.get("degree", int, gains.degree, minimum=0, maximum=MAX_DEGREE),
                           c.number_or_max("decay_rate"), c.get("output", str), tuple(c.get("compare", list, [])),
                           *parse_lyapunov(c, (gains.lyapunov, gains.membership_rate)))
    cert = replace(cert, **dict(zip(("lyapunov_degree", "rate_term"), parse_fuzzy_form(
        c, cert.lyapunov, (gains.lyapunov_degree, gains.rate_term)))))
    for item in cert.compare:
        if item not in ("pid", "rulewise-lqr"):
            raise c._err("compare", f"items must be 'pid' or 'rulewise-lqr', got {item!r}")
    v = tables["validation"]
    u_max = v.data.get("u_max")
    if isinstance(u_max, list):
        u_max = tuple(_number_list(v, "u_max", depth=(1,)))
        if not u_max or any(x <= 0 for x in u_max):
            raise v._err("u_max", f"must be a number > 0 or a list of them, got {list(u_max)!r}")
    elif u_max is not None:
        u_max = v.get("u_max", float, positive=True)
    val = ValidationSpec(tuple(_number_list(v, "setpoints", [0.0], depth=(1,))),
                         tuple(tuple(x) for x in (_number_list(v, "initial_states", [], depth=(2,)) or [])),
                         v.get("t_final", float, 2.0, positive=True), v.get("method", str, "lsoda"),
                         v.get("step", float, None, positive=True), v.get("n_points", int, 1001, minimum=2), u_max)
    ref = ReferenceSpec(tables["reference"].get("rate", float, None, positive=True))
    robust = parse_robustness(tables["robustness"]) if top.given("robustness") else None
    spec = DesignSpec(name, str(path), top.get("description", str, ""), plant, model, gains, cert, val, ref, robust)
    if top.given("uncertainty"):
        spec = replace(spec, uncertainty=parse_uncertainty(tables["uncertainty"], spec))
    if top.given("measurement"):
        spec = replace(spec, measurement=parse_measurement(tables["measurement"]))
    check_applicability(spec, tables)
    check_measurement(spec, tables)
    check_robustness(spec, tables["robustness"])
    return spec


#: The most rk4 steps a validation run may take (t_final / step).
RK4_MAX_STEPS = 2_000_000

#: Values per output point of a validation run assumed before the plant is built (states, controller states and
#: inputs; generous for the plants here), for the memory check of validation.n_points.
VALIDATION_COLUMNS = 16

_MODEL_KEYS: dict[str, set[str]] = {"sector": {"region"}, "local": {"points", "membership"},
                                    "friction-bounds": {"setpoint_rate", "velocity_bound"},
                                    "pendulum-local": set(), "pendulum-sector": {"theta_max_deg", "omega_max"},
                                    "factory": set()}
_SYNTHESIS_KEYS = ("relaxation", "degree", "decay_rate", "input_bound", "x0", "phi", "saturation", "gain_bound", "scale")


def _plant_spec(p) -> PlantSpec:
    """[plant]: a built-in plant, or a factory (``factory`` given: ``type`` is "factory", given or not)."""
    factory = p.get("factory", str)
    kind = p.get("type", str, "factory" if factory is not None else "servo")
    if factory is not None:
        if kind != "factory":
            raise p._err("factory", f"names a user's plant: it does not apply to plant.type = {kind!r} (leave "
                                    "plant.type out or set it to 'factory')")
        parse_factory(p.path, factory)
    elif kind == "factory":
        raise p._err("factory", "is required for plant.type = 'factory' (\"package.module:function\")")
    parameters = p.get("parameters", dict)
    if parameters is not None and factory is None:
        raise p._err("parameters", "applies to plant.factory only (the factory's keyword arguments)")
    return PlantSpec(kind, p.get("friction", str, "lugre"), p.data.get("friction_params", "seed"),
                     p.data.get("motor", "seed"), p.get("mass", float, 1.0, positive=True), factory, parameters)


def _velocity_bound(m):
    """model.velocity_bound: "auto" or a positive finite speed (m/s)."""
    v = m.data.get("velocity_bound")
    if v is None or v == "auto":
        return v
    if isinstance(v, str):
        raise m._err("velocity_bound", f"must be \"auto\" or a positive finite speed (m/s), got {v!r}")
    return m.get("velocity_bound", float, positive=True)


def check_applicability(spec: DesignSpec, tables: dict) -> None:
    """Refuse every key that the design given would not use (see the module notes)."""
    p, m, g, c, v, ref = [tables[t] for t in ("plant", "model", "gains", "certificate", "validation", "reference")]
    _check_plant_and_model(spec, p, m, v)
    check_toolbox_keys(spec, m, g, c, v)  # guaranteed cost, model.dt (issue 10)
    for key in ("region", "points", "membership", "theta_max_deg", "omega_max", "setpoint_rate", "velocity_bound"):
        if m.given(key) and key not in _MODEL_KEYS[spec.model.type]:
            raise m._err(key, f"does not apply to model.type = {spec.model.type!r}"
                         + (" (it is for 'friction-bounds')" if key in ("setpoint_rate", "velocity_bound") else ""))
    if m.given("velocity_bound") and spec.plant.friction != "lugre":
        raise m._err("velocity_bound", f"applies to plant.friction = 'lugre' only (the sigma1 term of the bristles); "
                                       f"plant.friction = {spec.plant.friction!r} has no such term")
    _check_saturation_keys(spec, g)
    _check_reference(spec, m, v, ref)
    ellipsoid = spec.model.type == "friction-bounds"
    if spec.gains.method == "synthesis":
        for key in ("Q", "R"):
            if g.given(key):
                raise g._err(key, "does not apply to gains.method = 'synthesis' (it is for 'rulewise-lqr')")
        for key, own in (("relaxation", spec.gains.relaxation), ("degree", spec.gains.degree),
                         ("decay_rate", spec.gains.decay_rate)):
            if c.given(key) and getattr(spec.certificate, key) != own:
                raise c._err(key, f"= {c.data[key]!r} does not apply to a synthesis design: its certificate is "
                                  f"the synthesis's own (gains.{key} = {own!r}); set gains.{key} instead")
    elif spec.gains.method == "rulewise-lqr":
        for key in _SYNTHESIS_KEYS:
            if g.given(key):
                raise g._err(key, "does not apply to gains.method = 'rulewise-lqr'"
                             + ("; set it in [certificate]" if key in ("relaxation", "degree", "decay_rate") else ""))
    active: GainsSpec | CertificateSpec = spec.gains if spec.gains.method != "rulewise-lqr" else spec.certificate
    where = g if spec.gains.method != "rulewise-lqr" else c
    table = "gains" if where is g else "certificate"
    if where.given("degree") and active.relaxation != "polya":
        raise where._err("degree", f"applies to relaxation 'polya' only, not to {table}.relaxation = "
                                   f"{active.relaxation!r}")
    if ellipsoid:
        for r in (g, c):
            if r.given("decay_rate"):
                raise r._err("decay_rate", "does not apply to model.type = 'friction-bounds': an invariant-"
                             "ellipsoid certificate searches its own rate alpha (reported in its bounds)")
    else:
        if c.given("output"):
            raise c._err("output", "applies to model.type = 'friction-bounds' only (the output whose final "
                                   "value an invariant ellipsoid bounds)")
        if c.given("compare"):
            raise c._err("compare", "applies to model.type = 'friction-bounds' only")
    val = spec.validation
    if val.t_final > T_FINAL_MAX:
        raise v._err("t_final", f"= {val.t_final:g} s is longer than the {T_FINAL_MAX:g} s tsfuzzy simulates")
    if val.method in ADAPTIVE and val.step is not None:
        raise v._err("step", f"applies to method = 'rk4' only; validation.method = {val.method!r} chooses its "
                             "own steps")
    step = val.step if val.step is not None else (1e-4 if val.method == "rk4" else None)
    if step is not None:
        if step > val.t_final:
            raise v._err("step", f"= {step:g} s is longer than validation.t_final = {val.t_final:g} s")
        if val.t_final / step > RK4_MAX_STEPS:
            raise v._err("t_final", f"/ validation.step = {val.t_final:g} / {step:g} = {val.t_final / step:.3g} "
                                    f"rk4 steps; at most {RK4_MAX_STEPS:g}")
    runs = max(len(val.initial_states), 1) * max(len(val.setpoints), 1)
    try:  # the validation's arrays, before any solve: a plant of up to VALIDATION_COLUMNS values per point
        check_output_size(val.n_points, runs, VALIDATION_COLUMNS, name="validation.n_points")
    except ParameterError as exc:
        raise DesignFileError(f"{spec.path}: {exc}") from None


def check_x0_in_region(spec: DesignSpec, ts) -> None:
    """``gains.x0`` must lie in the model's region (where its rules are the plant): checked before any solve.

    A cost bound x0^T P x0, or a region of attraction stretched towards x0,
    speaks of the TS model; outside its region the model is not the plant,
    so no certificate says anything of the plant's run from x0 (and the
    comparison's simulation from there may never end: measured, rule-wise LQR
    on the pendulum from 1.5 rad took lsoda more than 15 minutes).

    Parameters
    ----------
    spec : DesignSpec
    ts : TSModel
        The design's model (``ts.region``: {state: (lo, hi)}, ``ts.state_names``).

    Raises
    ------
    DesignFileError
        A coordinate of x0 outside the region, naming the state and its interval.
    """
    x0 = spec.gains.x0
    if x0 is None or len(x0) != ts.n_states:  # a wrong length is the pipeline's length check's to report
        return
    for name, (lo, hi) in (ts.region or {}).items():
        value = x0[ts.state_names.index(name)]
        if not lo <= value <= hi:
            raise DesignFileError(
                f"{spec.path}: gains.x0 = {list(x0)} lies outside the model's region: {name} = {value:g} is not in "
                f"[{lo:.6g}, {hi:.6g}], where the TS model is the plant; give an x0 inside the region, or widen "
                "the model's region")


#: The model types each plant type takes.
_PLANT_MODELS = {"servo": ("sector", "local", "friction-bounds"), "pendulum": ("pendulum-local", "pendulum-sector"),
                 "factory": ("sector", "local", "factory")}


def _check_plant_and_model(spec, p, m, v):
    """model.type must suit plant.type; servo keys apply to the servo only; setpoints to a servo only."""
    kind = spec.plant.type
    if spec.model.type not in _PLANT_MODELS[kind]:
        raise m._err("type", f"= {spec.model.type!r} does not apply to plant.type = {kind!r}; plant.type = "
                             f"{kind!r} takes model.type = " + " or ".join(repr(t) for t in _PLANT_MODELS[kind]))
    if kind == "servo":
        return
    why = ("Tanaka and Wang's parameters" if kind == "pendulum"
           else "a factory's plant takes its values from plant.parameters")
    for key in ("friction", "friction_params", "motor", "mass"):
        if p.given(key):
            raise p._err(key, f"does not apply to plant.type = {kind!r} ({why})")
    if v.given("setpoints"):
        what = "the pendulum (it is stabilized at the upright position)" if kind == "pendulum" else \
            "a factory's plant (it is regulated to its equilibrium)"
        raise v._err("setpoints", f"does not apply to {what}; give validation.initial_states")


def _check_saturation_keys(spec, g):
    """gains.saturation / gain_bound route the synthesis to the saturated loop's LMIs: refuse what they exclude."""
    gs = spec.gains
    sat_keys = [f"gains.{k}" for k in ("saturation", "gain_bound") if g.given(k)]
    if spec.model.velocity_bound is not None:  # a model exact on a band only: the same LMIs keep the set in it
        sat_keys.append("model.velocity_bound")
    if not sat_keys:
        return
    which = " / ".join(sat_keys)
    if gs.saturation is not None and gs.saturation > SATURATION_MAX:
        raise g._err("saturation", f"= {gs.saturation:g} is larger than {SATURATION_MAX:g}, a limit that never "
                                   "acts and that the saturated LMIs cannot hold (they square it); leave "
                                   "gains.saturation out for the unsaturated design")
    for key in ("input_bound", "phi"):
        if g.given(key):
            raise g._err(key, f"does not apply with {which}: the saturated loop's certificate bounds |u| by the "
                              "actuator (gains.saturation), not by a promise of the linear gain; leave it out")
    if gs.decay_rate == "max":
        raise g._err("decay_rate", f"= \"max\" is not available with {which}: give a rate >= 0")
    if g.given("x0") and spec.model.type != "friction-bounds":
        raise g._err("x0", f"does not apply with {which} on model.type = {spec.model.type!r}: the region of "
                           "attraction is maximized by volume here (x0 applies to friction-bounds models)")


def _check_reference(spec, m, v, ref):
    """[reference] rate: a servo setpoint ramp covered by the model's setpoint_rate."""
    rate = spec.reference.rate
    if rate is None:
        return
    if spec.plant.type != "servo":
        raise ref._err("rate", f"does not apply to plant.type = {spec.plant.type!r} (it ramps the servo's "
                               "position setpoints)")
    model_rate = spec.model.setpoint_rate
    if model_rate is None:
        raise ref._err("rate", "needs model.setpoint_rate (model.type = 'friction-bounds'): a certificate covers a "
                               "moving setpoint only when its model has one; set model.setpoint_rate >= "
                               f"reference.rate = {rate:g}")
    if rate > model_rate:
        raise ref._err("rate", f"= {rate:g} m/s is larger than model.setpoint_rate = {model_rate:g} m/s, the rate "
                               "the certificate covers; lower reference.rate or raise model.setpoint_rate")
    move = max(abs(r) for r in spec.validation.setpoints)
    if move / rate >= spec.validation.t_final:
        raise v._err("t_final", f"= {spec.validation.t_final:g} s ends before the largest move does "
                                f"(validation.setpoints up to {move:g} m at reference.rate = {rate:g} m/s take "
                                f"{move / rate:.4g} s)")
