"""What a certificate file must hold so that anyone can redo its numpy re-check: the :class:`Evidence` record.

A :class:`~tsfuzzy.Certificate` states its claims (P, the gains, the decay
rate, the ellipsoid's rate and bounds, the region-of-attraction level, the
saturation data, the tolerance). The evidence is the rest of what the LMIs
are made of: the rules (A_i, B_i, and E_i, w_max for a disturbance), which
rules fire together (``pairs``, ``max_active``), the slack matrices and
multipliers of the relaxation, and the
data the bounds were checked with (x0, phi, output rows, the region box).
:func:`tsfuzzy.certificates.recheck_file` rebuilds every LMI from these
alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..._display import unit_of
from ...exceptions import CertificateFileError

__all__ = ["Evidence", "EVIDENCE_SCHEMA", "pdc_evidence", "saturated_evidence", "names_and_units"]

_NUMBER = {"type": "number"}
_VECTOR = {"type": "array", "items": _NUMBER}
_MATRIX = {"type": "array", "items": _VECTOR}
_MATRICES = {"type": "array", "items": _MATRIX}
_NAMES = {"type": "array", "items": {"type": "string"}}


def _nullable(schema: dict) -> dict:
    return {"anyOf": [schema, {"type": "null"}]}


def _strict(properties: dict, description: str = "", optional: dict | None = None) -> dict:
    """An object with exactly these properties, all required (and the ``optional`` ones, which may be absent)."""
    out = {"type": "object", "additionalProperties": False, "required": sorted(properties),
           "properties": dict(properties, **(optional or {}))}
    if description:
        out["description"] = description
    return out


#: JSON schema of :meth:`Evidence.to_dict`; every key required, no other key allowed.
EVIDENCE_SCHEMA = _strict({
    "lmis": {"enum": ["pdc", "saturated", "hinf", "cost", "discrete", "parameter-dependent",
                      "norm-bounded", "sampled-data", "observer-based", "fuzzy-lyapunov"],
             "description": "pdc: formulation.py's LMIs; saturated: the generalized sector LMIs of saturation.py; "
                            "hinf: the bounded-real LMIs of hinf.py"},
    "rules": _strict({"A": _MATRICES, "B": _MATRICES, "E": _nullable(_MATRICES), "w_max": _nullable(_VECTOR)},
                     "the TS rules x' = A_i x + B_i u + E_i w, |w_k| <= w_max_k"),
    "input_names": _NAMES,
    "state_units": _NAMES,
    "input_units": _NAMES,
    "pairs": {"type": "array", "items": {"type": "array", "items": {"type": "integer", "minimum": 0},
                                         "minItems": 2, "maxItems": 2},
              "description": "the rule pairs (i, j) that fire together (0-based)"},
    "max_active": {"type": "integer", "minimum": 1, "description": "most rules active at once"},
    "slacks": {"type": "object", "additionalProperties": _MATRIX, "propertyNames": {"pattern": "^[A-Za-z][0-9]*$"},
               "description": "the relaxation's slack matrices, analysis form, user coordinates"},
    "x0": _nullable(_VECTOR),
    "phi": _nullable({"type": "number", "exclusiveMinimum": 0}),
    "output_row": _nullable(_VECTOR),
    "output_bound_row": _nullable(_VECTOR),
    "box": {"type": "array", "items": {"type": "array", "prefixItems": [{"type": "integer", "minimum": 0}, _NUMBER],
                                       "items": False, "minItems": 2},
            "description": "[state index, half-width]: the region the saturated certificate's set stays in"},
    "beta": _nullable(_VECTOR),
}, "what the re-check needs beyond the certificate's own claims")


def as_array(key: str, x: Any) -> np.ndarray | None:
    """``x`` as a float array (None stays None); :class:`CertificateFileError` naming ``key`` when it is ragged."""
    if x is None:
        return None
    try:
        return np.asarray(x, dtype=float)
    except (ValueError, TypeError):
        raise CertificateFileError(f"certificate file: {key}: not a rectangular array of numbers") from None


_arr = as_array


def _lst(x: Any) -> list | None:
    return None if x is None else np.asarray(x, dtype=float).tolist()


@dataclass(frozen=True, eq=False)
class Evidence:
    """The data of a certificate's LMIs beyond its claims (see the module notes); user coordinates.

    Attributes
    ----------
    lmis : str
        Which family of LMIs the certificate comes from (a name of
        :data:`~tsfuzzy.certificates.core.family.FAMILY_NAMES`; a fuzzy
        Lyapunov certificate's P_k and multipliers are in its
        ``bounds["fuzzy_lyapunov"]``).
    A, B : ndarray
        (r, n, n) and (r, n, m): the rules.
    E, w_max : ndarray or None
        (r, n, q) disturbance matrices and the bound |w_k| <= w_max_k.
    input_names, state_units, input_units : tuple of str
        Names and units ("" when unknown).
    pairs : tuple of (int, int)
        The rule pairs that fire together; ``max_active`` the most rules active at once.
    slacks : dict of str to ndarray
        The relaxation's slack matrices in the analysis form.
    x0, phi : ndarray or float or None
        The initial state (or ball radius) the input and output bounds were checked from.
    output_row, output_bound_row : ndarray or None
        The row c of the ellipsoid's bounded output, and of the synthesis output bound.
    box : tuple of (int, float)
        The region's half-widths the saturated certificate's set must stay in.
    beta : ndarray or None
        The S-procedure multipliers of the saturated disturbance LMIs.
    """

    lmis: str
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray | None
    w_max: np.ndarray | None
    input_names: tuple
    state_units: tuple
    input_units: tuple
    pairs: tuple
    max_active: int
    slacks: dict = field(default_factory=dict)
    x0: np.ndarray | None = None
    phi: float | None = None
    output_row: np.ndarray | None = None
    output_bound_row: np.ndarray | None = None
    box: tuple = ()
    beta: np.ndarray | None = None

    def to_dict(self) -> dict:
        """A JSON-ready dict following :data:`EVIDENCE_SCHEMA`."""
        return {
            "lmis": self.lmis,
            "rules": {"A": _lst(self.A), "B": _lst(self.B), "E": _lst(self.E), "w_max": _lst(self.w_max)},
            "input_names": list(self.input_names), "state_units": list(self.state_units),
            "input_units": list(self.input_units),
            "pairs": [[int(i), int(j)] for i, j in self.pairs], "max_active": int(self.max_active),
            "slacks": {k: _lst(v) for k, v in self.slacks.items()},
            "x0": _lst(self.x0), "phi": None if self.phi is None else float(self.phi),
            "output_row": _lst(self.output_row), "output_bound_row": _lst(self.output_bound_row),
            "box": [[int(k), float(b)] for k, b in self.box], "beta": _lst(self.beta),
        }

    @classmethod
    def from_dict(cls, doc: dict) -> "Evidence":
        """The record of a dict that follows :data:`EVIDENCE_SCHEMA` (validated by the caller)."""
        rules = doc["rules"]
        A, B = _arr("evidence/rules/A", rules["A"]), _arr("evidence/rules/B", rules["B"])
        return cls(lmis=doc["lmis"], A=A, B=B,  # type: ignore[arg-type]  # never None: the schema says arrays
                   E=_arr("evidence/rules/E", rules["E"]), w_max=_arr("evidence/rules/w_max", rules["w_max"]),
                   input_names=tuple(doc["input_names"]),
                   state_units=tuple(doc["state_units"]), input_units=tuple(doc["input_units"]),
                   pairs=tuple((int(i), int(j)) for i, j in doc["pairs"]), max_active=int(doc["max_active"]),
                   slacks={k: _arr(f"evidence/slacks/{k}", v) for k, v in doc["slacks"].items()},
                   x0=_arr("evidence/x0", doc["x0"]), phi=doc["phi"],
                   output_row=_arr("evidence/output_row", doc["output_row"]),
                   output_bound_row=_arr("evidence/output_bound_row", doc["output_bound_row"]),
                   box=tuple((int(k), float(b)) for k, b in doc["box"]), beta=_arr("evidence/beta", doc["beta"]))


def names_and_units(ts) -> dict:
    """The input names and the state and input units of ``ts`` (the fields every evidence record carries)."""
    return dict(input_names=tuple(ts.input_names),
                state_units=tuple(unit_of(s, ts.state_names) for s in ts.state_names),
                input_units=tuple(unit_of(u, ts.state_names) for u in ts.input_names))


def _analysis_slacks(slacks: dict, P: np.ndarray, q: int, synthesis: bool) -> dict:
    """The slacks in the analysis form: a synthesis slack Y maps to T Y T, T = diag(P, I_q) (formulation.recheck)."""
    if not synthesis:
        return {k: np.asarray(v, dtype=float) for k, v in slacks.items()}
    n = P.shape[0]
    T = np.block([[P, np.zeros((n, q))], [np.zeros((q, n)), np.eye(q)]]) if q else P
    return {k: T @ v @ T for k, v in slacks.items()}


def pdc_evidence(ts, spec, point) -> Evidence:
    """The evidence of a certificate of :func:`tsfuzzy.certify` / :func:`tsfuzzy.synthesize` (a search point)."""
    setup = spec.setup
    q = 0 if setup.E is None else setup.E.shape[2]
    ob = spec.output_bound
    return Evidence(lmis="pdc", A=np.asarray(setup.As, dtype=float), B=np.asarray(setup.Bs, dtype=float),
                    E=None if setup.E is None else np.asarray(setup.E, dtype=float),
                    w_max=None if setup.E is None else np.asarray(ts.w_max, dtype=float).reshape(-1),
                    pairs=tuple(tuple(p) for p in setup.pairs), max_active=int(setup.max_active),
                    slacks=_analysis_slacks(point.slacks or {}, point.P, q, spec.synthesis),
                    x0=spec.x0, phi=spec.phi, output_row=spec.c if setup.ellipsoid else None,
                    output_bound_row=None if ob is None else np.asarray(ob[0], dtype=float),
                    **names_and_units(ts))


def saturated_evidence(ts, prob: dict, sol) -> Evidence:
    """The evidence of a saturated-loop certificate (:mod:`tsfuzzy.certificates.families.saturated.saturation`)."""
    return Evidence(lmis="saturated", A=np.asarray(prob["A"], dtype=float), B=np.asarray(prob["B"], dtype=float),
                    E=_arr("E", prob["E"]), w_max=_arr("w_max", prob["w_max"]), pairs=tuple(tuple(p) for p in prob["pairs"]),
                    max_active=int(prob["max_active"]), slacks={k: np.asarray(v, dtype=float)
                                                                for k, v in sol.slacks.items()},
                    x0=prob["x0"], output_row=prob["c"] if prob["E"] is not None else None,
                    box=tuple((int(k), float(b)) for k, b in prob["box"]), beta=sol.beta, **names_and_units(ts))
