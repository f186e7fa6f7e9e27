"""Design files (``designs/*.toml``) parsed into validated frozen objects.

Every table accepts only the keys listed in ``ALLOWED``; an unknown key, a
wrong type or a bad value raises :class:`~tsfuzzy.DesignFileError` naming
the file, the key and what is allowed.

Layout::

    name = "lugre_certified"            # used for the output folder
    description = "..."

    [plant]        type = "servo" | "pendulum"; friction = "lugre" | "stribeck" | "coulomb";
                   friction_params = "seed" or a table overriding Table 1 (e.g. {Fs = 20.0});
                   motor = "seed" or such a table; mass = 1.0
    [model]        type = "sector" | "local" | "friction-bounds" | "pendulum-local" | "pendulum-sector";
                   region = {v = [-0.5, 0.5]}; points = {v = [...]}; membership = "triangular" | "gaussian";
                   theta_max_deg, omega_max (pendulum-sector)
    [gains]        method = "rulewise-lqr" | "synthesis"; Q = [diagonal] or [[matrix]]; R = ...;
                   relaxation; degree; decay_rate = number | "max"; input_bound; x0; phi
    [certificate]  relaxation; degree; decay_rate; output (a state name); compare = ["pid", "rulewise-lqr"]
    [validation]   setpoints = [...]; initial_states = [[...], ...]; t_final; method; dt; n_points
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..exceptions import DesignFileError

__all__ = ["DesignSpec", "PlantSpec", "ModelSpec", "GainsSpec", "CertificateSpec", "ValidationSpec",
           "load_design", "ALLOWED"]

ALLOWED = {
    "": {"name", "description", "plant", "model", "gains", "certificate", "validation"},
    "plant": {"type", "friction", "friction_params", "motor", "mass"},
    "model": {"type", "region", "points", "membership", "theta_max_deg", "omega_max"},
    "gains": {"method", "Q", "R", "relaxation", "degree", "decay_rate", "input_bound", "x0", "phi"},
    "certificate": {"relaxation", "degree", "decay_rate", "output", "compare"},
    "validation": {"setpoints", "initial_states", "t_final", "method", "dt", "n_points"},
}
CHOICES = {
    ("plant", "type"): ("servo", "pendulum"),
    ("plant", "friction"): ("lugre", "stribeck", "coulomb"),
    ("model", "type"): ("sector", "local", "friction-bounds", "pendulum-local", "pendulum-sector"),
    ("model", "membership"): ("triangular", "gaussian"),
    ("gains", "method"): ("rulewise-lqr", "synthesis"),
    ("validation", "method"): ("lsoda", "radau", "rk4"),
}


class _Reader:
    def __init__(self, path, table, data):
        self.path, self.table, self.data = path, table, data
        unknown = set(data) - ALLOWED[table]
        if unknown:
            where = f"[{table}]" if table else "the top level"
            raise DesignFileError(f"{path}: unknown key {sorted(unknown)[0]!r} in {where}; "
                                  f"allowed: {sorted(ALLOWED[table])}")

    def _err(self, key, what):
        where = f"{self.table}.{key}" if self.table else key
        return DesignFileError(f"{self.path}: {where} {what}")

    def get(self, key, kind, default=None, *, required=False, positive=False):
        if key not in self.data:
            if required:
                raise self._err(key, "is required")
            return default
        v = self.data[key]
        if kind is float:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise self._err(key, f"must be a number, got {v!r}")
            v = float(v)
            if positive and not v > 0:
                raise self._err(key, f"must be > 0, got {v!r}")
        elif kind is int:
            if isinstance(v, bool) or not isinstance(v, int):
                raise self._err(key, f"must be an integer, got {v!r}")
        elif kind is str:
            if not isinstance(v, str):
                raise self._err(key, f"must be a string, got {v!r}")
            choices = CHOICES.get((self.table, key))
            if choices and v not in choices:
                raise self._err(key, f"must be one of {list(choices)}, got {v!r}")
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
        return self.get(key, float)


@dataclass(frozen=True)
class PlantSpec:
    type: str = "servo"
    friction: str = "lugre"
    friction_params: object = "seed"
    motor: object = "seed"
    mass: float = 1.0


@dataclass(frozen=True)
class ModelSpec:
    type: str
    region: dict | None = None
    points: dict | None = None
    membership: str = "triangular"
    theta_max_deg: float = 60.0
    omega_max: float = 2.0


@dataclass(frozen=True)
class GainsSpec:
    method: str
    Q: list | None = None
    R: list | None = None
    relaxation: str = "wtg1996"
    degree: int = 1
    decay_rate: object = None
    input_bound: float | None = None
    x0: list | None = None
    phi: float | None = None


@dataclass(frozen=True)
class CertificateSpec:
    relaxation: str = "wtg1996"
    degree: int = 1
    decay_rate: object = None
    output: str | None = None
    compare: tuple = ()


@dataclass(frozen=True)
class ValidationSpec:
    setpoints: tuple = (0.0,)
    initial_states: tuple = ()
    t_final: float = 2.0
    method: str = "lsoda"
    dt: float | None = None
    n_points: int = 1001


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


def _number_list(reader, key, default=None):
    v = reader.get(key, list, default)
    if v is None:
        return None
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float, list)):
            raise reader._err(key, f"must hold numbers, got {x!r}")
    return v


def load_design(path) -> DesignSpec:
    """Read and validate a design file."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise DesignFileError(f"{path}: no such design file") from None
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(f"{path}: not valid TOML: {exc}") from None
    top = _Reader(path, "", raw)
    name = top.get("name", str, path.stem)
    tables = {}
    for t in ("plant", "model", "gains", "certificate", "validation"):
        tables[t] = _Reader(path, t, top.get(t, dict, {}, required=t in ("model", "gains")))
    p = tables["plant"]
    plant = PlantSpec(p.get("type", str, "servo"), p.get("friction", str, "lugre"),
                      p.data.get("friction_params", "seed"), p.data.get("motor", "seed"),
                      p.get("mass", float, 1.0, positive=True))
    m = tables["model"]
    model = ModelSpec(m.get("type", str, required=True), m.get("region", dict), m.get("points", dict),
                      m.get("membership", str, "triangular"), m.get("theta_max_deg", float, 60.0, positive=True),
                      m.get("omega_max", float, 2.0, positive=True))
    if model.type in ("sector",) and not model.region:
        raise m._err("region", "is required for a sector model")
    if model.type == "local" and not model.points:
        raise m._err("points", "is required for a local model")
    g = tables["gains"]
    gains = GainsSpec(g.get("method", str, required=True), _number_list(g, "Q"), _number_list(g, "R"),
                      g.get("relaxation", str, "wtg1996"), g.get("degree", int, 1), g.number_or_max("decay_rate"),
                      g.get("input_bound", float, None, positive=True), _number_list(g, "x0"),
                      g.get("phi", float, None, positive=True))
    if gains.method == "rulewise-lqr" and (gains.Q is None or gains.R is None):
        raise g._err("Q", "and gains.R are required for rule-wise LQR")
    c = tables["certificate"]
    cert = CertificateSpec(c.get("relaxation", str, gains.relaxation), c.get("degree", int, gains.degree),
                           c.number_or_max("decay_rate"), c.get("output", str), tuple(c.get("compare", list, [])))
    for item in cert.compare:
        if item not in ("pid", "rulewise-lqr"):
            raise c._err("compare", f"items must be 'pid' or 'rulewise-lqr', got {item!r}")
    v = tables["validation"]
    val = ValidationSpec(tuple(_number_list(v, "setpoints", [0.0])),
                         tuple(tuple(x) for x in (_number_list(v, "initial_states", []) or [])),
                         v.get("t_final", float, 2.0, positive=True), v.get("method", str, "lsoda"),
                         v.get("dt", float, None, positive=True), v.get("n_points", int, 1001))
    return DesignSpec(name, str(path), top.get("description", str, ""), plant, model, gains, cert, val)
