"""The one definition of a certificate file's fields, the JSON schema generated from it, and its validation.

:data:`CERTIFICATE_FIELDS` lists every key of
:meth:`tsfuzzy.Certificate.to_dict` with its schema; ``to_dict`` refuses to
return a dict whose keys differ from it, and :data:`CERTIFICATE_SCHEMA` is
generated from it: every field required, no other field allowed, at every
object level the certificate defines. A design run's ``certificate.json``
adds the run's own records (:data:`REPORT_FIELDS`: the design's name, its
validation, verdict, comparisons and final-error certificate), optional
and open inside; ``tsfuzzy verify`` re-checks the comparisons and the final
certificate whole, checks the verdict against the file, and names each
field it reads as a record (:mod:`tsfuzzy.certificates.report_fields`).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

from ...exceptions import CertificateFileError
from .family import FAMILY_NAMES
from .evidence import EVIDENCE_SCHEMA, _MATRICES, _MATRIX, _NAMES, _NUMBER, _VECTOR, _nullable, _strict

__all__ = ["CERTIFICATE_FIELDS", "REPORT_FIELDS", "CERTIFICATE_SCHEMA", "SCHEMA_VERSION", "CertificateFileError",
           "upgrade_document", "validate_certificate_document", "certificate_document_json",
           "write_certificate_document"]

#: Version of the certificate file's layout (2: the evidence, the tsfuzzy version and a strict schema;
#: 3: the certificate's family). A version-2 file still reads: :func:`upgrade_document`.
SCHEMA_VERSION = 4


_NUM_OR_NULL = {"type": ["number", "null"]}
_NUMBER_MAP = {"type": "object", "additionalProperties": _NUMBER}
_INTEGERS = {"type": "array", "items": {"type": "integer"}}
_REQUESTED = {"requested": _NUMBER, "achieved": _NUMBER}
#: the rate bound of a fuzzy Lyapunov certificate, when proved (fuzzy_lyapunov/rate_proof.py); absent when sampled
_RATE_PROOF = {"rate_proof": _strict({"status": {"enum": ["proved"]}, "bound": _VECTOR,
                                      "boxes": {"type": "integer", "minimum": 1}, "method": {"type": "string"}}),
               "premises": {"anyOf": [
                   _strict({"names": _NAMES, "expressions": {"type": "array", "items": {"type": ["string", "null"]}},
                            "bounds": _MATRIX, "vertices": {"type": "array", "items": _INTEGERS}},
                           "the memberships h_j = prod_k w_k^(v_jk)(theta_k(x)), theta_k a formula in the states "
                           "(null: a Python callable), w_k^1 = clip((theta_k - lo_k) / (hi_k - lo_k), 0, 1) "
                           "(ts/premises.py)"),
                   _strict({"kind": {"enum": ["grid"]}, "names": _NAMES, "states": _INTEGERS, "grids": _MATRIX,
                            "combos": {"type": "array", "items": _INTEGERS}},
                           "a local model's memberships: products of 1-D triangles on each axis's grid, one rule per "
                           "grid point (ts/grid_premises.py)")]},
               "rate_of": {"enum": ["premises"], "description": "membership_rate bounds |dw_k/dt| per premise weight "
                           "(in the order of premises/names), not |dh_k/dt| per rule (premise_rates.py)"}}

#: Every key of :meth:`tsfuzzy.Certificate.to_dict` and its schema (the one definition of the fields).
CERTIFICATE_FIELDS: dict[str, dict] = {
    "schema_version": {"const": SCHEMA_VERSION},
    "tsfuzzy_version": {"type": "string", "description": "the tsfuzzy that made the certificate"},
    "kind": {"enum": ["quadratic-stability", "invariant-ellipsoid", "fuzzy-lyapunov", "parameter-dependent",
                      "lyapunov-krasovskii"]},
    "family": {"enum": list(FAMILY_NAMES),
               "description": "which LMIs the certificate solved and re-checks (its family)"},
    "verified": {"type": "boolean", "description": "set only by the numpy re-check of every LMI"},
    "status": {"enum": ["certified", "conditionally certified", "not certified", "solver inaccurate", "solver error"],
               "description": "conditionally certified: the claim rests on an assumption sampled, not proved "
                              "(a fuzzy Lyapunov function's |dh_k/dt| <= phi_k); files of tsfuzzy before it "
                              "said 'certified' there, their kind tells"},
    "reasons": _NAMES,
    "relaxation": _strict({"name": {"type": "string"}, "reference": {"type": "string"},
                           "degree": {"type": "integer", "minimum": 0, "maximum": 100}}),
    "solver": _strict({"name": {"type": "string"}, "status": {"type": "string"}, "group": {"type": "string"},
                       "seconds": _NUMBER}),
    "tolerance": {"type": "number", "exclusiveMinimum": 0, "maximum": 1e-3,
                  "description": "pass mark of the re-check: every equilibrated LMI's margin >= tolerance"},
    "margin": dict(_NUM_OR_NULL, description="solver's strictness margin t (scaled problem)"),
    "verified_margin": dict(_NUM_OR_NULL, description="smallest margin over all LMIs in the numpy re-check"),
    "decay_rate": dict(_NUM_OR_NULL, description="alpha with V' <= -2 alpha V (stability certificates)"),
    "P": _nullable(_MATRIX),
    "gains": _nullable(_MATRICES),
    "state_names": _NAMES,
    "scope": {"type": "string"},
    "region": _nullable({"type": "object", "additionalProperties": {"type": "array", "items": _NUMBER,
                                                                    "minItems": 2, "maxItems": 2}}),
    "region_of_attraction": _nullable(_strict({"level": _NUMBER, "extents": _NUMBER_MAP},
                                              "{x^T P x <= level} lies in the region")),
    "bounds": _nullable({"anyOf": [
        _strict({"alpha": _NUMBER, "outputs": _NUMBER_MAP, "extents": _NUMBER_MAP},
                "invariant ellipsoid x^T P x <= 1 with rate alpha, final bounds"),
        _strict({"l2_gain": _NUMBER, "C": _MATRIX, "D": _MATRIX},
                "L2 gain ||z||_2 <= l2_gain ||w||_2 from x(0) = 0, z = C x + D u (hinf.py)"),
        _strict({"cost": _strict({"objective": {"enum": ["x0", "trace", "worst"]}, "x0": _nullable(_VECTOR),
                                  "bound": _NUMBER, "Q": _MATRIX, "R": _MATRIX, "meaning": {"type": "string"},
                                  "reference": {"type": "string"}})}, "guaranteed cost J <= bound (cost.py)"),
        _strict({"norm_bounded": _strict({
            "H": _MATRIX, "E": _MATRIX, "epsilon": {"type": "number", "exclusiveMinimum": 0},
            "meaning": {"type": "string"}, "reference": {"type": "string"}})},
                "every norm-bounded uncertainty H F(t) E, ||F|| <= 1 (norm_bounded/norm_bounded.py)"),
        _strict({"observer": _strict({
            "C": _MATRIX, "outputs": {"type": "string"},
            "premises": {"enum": ["measured", "estimated", "partly measured"]},
            "rule_premises": _strict({"measured": _INTEGERS, "estimated": _INTEGERS,
                                      "pairs": _nullable({"type": "array", "items": _INTEGERS})}),
            "gains": _MATRICES, "observer_gains": _MATRICES, "plant_A": _MATRICES, "plant_B": _MATRICES,
            "meaning": {"type": "string"}, "reference": {"type": "string"}})},
                "a PDC law on the estimate of a TS observer: the joint loop (observer/observer.py)"),
        _strict({"sampled_data": _strict({
            "sampling_period": {"type": "number", "exclusiveMinimum": 0}, "P2": _MATRIX, "P3": _MATRIX,
            "R": _MATRIX, "S": _MATRIX, "U": _MATRIX, "N": _MATRIX, "meaning": {"type": "string"},
            "reference": {"type": "string"}})},
                "a held PDC law, gaps between samples <= sampling_period (sampled_data/sampled.py)"),
        _strict({"parameter_dependent": _strict({
            "form": {"enum": ["polya", "dilated"]}, "matrices": _MATRICES, "W": _nullable(_MATRIX),
            "xi": _NUM_OR_NULL, "degree": {"type": "integer", "minimum": 0}, "decay_rate": _NUMBER,
            "meaning": {"type": "string"}, "reference": {"type": "string"}})},
                "V = x^T P(alpha) x for every constant parameter of a box (parameter_dependent/pdlf.py)"),
        _strict({"discrete": _strict({"sampling_time": {"type": "number", "exclusiveMinimum": 0},
                                      "sigma": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
                                      "meaning": {"type": "string"}})},
                "discrete time: V(x(k+1)) <= sigma^2 V(x(k)), sampling time T (discrete.py)"),
        _strict({"fuzzy_lyapunov": _strict({  # V = x^T (sum_k h_k P_k) x (fuzzy_lyapunov.py)
            "P_k": _MATRICES, "R": _MATRIX, "M": _MATRIX, "N": _MATRIX, "membership_rate": _VECTOR, "level": _NUMBER,
            "region_level": _NUMBER, "sampled_max_rate": _VECTOR, "sample_points": {"type": "integer"},
            "mu": _NUM_OR_NULL, "phi_max": _NUM_OR_NULL, "meaning": {"type": "string"},
            "reference": {"type": "string"}}, optional=dict(_RATE_PROOF, rate_term={"enum": ["slack", "vertices"]}))},
                "fuzzy Lyapunov function, assuming |dh_k/dt| <= membership_rate_k"),
        _strict({"fuzzy_lyapunov": _strict({  # V = x^T P(h) x, P(h) polynomial in h (fuzzy_lyapunov/polynomial.py)
            "P_k": _MATRICES, "exponents": {"type": "array", "items": _INTEGERS}, "hull": _MATRICES,
            "lyapunov_degree": {"type": "integer", "minimum": 1}, "polya_degree": {"type": "integer", "minimum": 0},
            "rate_term": {"enum": ["vertices"]}, "membership_rate": _VECTOR, "level": _NUMBER,
            "region_level": _NUMBER, "sampled_max_rate": _VECTOR, "sample_points": {"type": "integer"},
            "phi_max": _NUM_OR_NULL, "meaning": {"type": "string"}, "reference": {"type": "string"}},
            optional=dict(_RATE_PROOF, M=_MATRIX, N=_MATRIX, mu=_NUMBER))},
                "fuzzy Lyapunov function with P(h) = sum_alpha h^alpha P_k (P_k one per row of exponents), "
                "assuming |dh_k/dt| <= membership_rate_k"),
        _strict({"fuzzy_lyapunov": _strict({  # the non-PDC law (fuzzy_lyapunov/non_pdc.py)
            "law": {"enum": ["non-pdc"]}, "X_k": _MATRICES, "F_j": _MATRICES, "X_hi": _MATRIX,
            "polya_degree": {"type": "integer", "minimum": 0}, "rate_term": {"enum": ["vertices"]},
            "membership_rate": _VECTOR, "level": _NUMBER, "region_level": _NUMBER, "sampled_max_rate": _VECTOR,
            "sample_points": {"type": "integer"}, "phi_max": _NUM_OR_NULL, "meaning": {"type": "string"},
            "reference": {"type": "string"}}, optional=_RATE_PROOF)},
                "the non-PDC law u = -F(h) X(h)^-1 x with V = x^T X(h)^-1 x, X(h) = sum_k h_k X_k, assuming "
                "|dh_k/dt| <= membership_rate_k")]}),
    "input_bound": _nullable(_strict(_REQUESTED, "max |u| on the ellipsoid, a promise of the linear gain")),
    "output_bound": _nullable(_strict(dict(_REQUESTED, output={"type": "string"}), "max |c x| from x0")),
    "scaling": _nullable(_strict({"state": _VECTOR, "input": _VECTOR, "method": {"type": "string"}})),
    "conditions": {"type": "array", "items": _strict({"lmi": {"type": "string"}, "margin": _NUM_OR_NULL})},
    "model": _strict({
        "kind": {"type": "string"}, "rules": {"type": "integer", "minimum": 1}, "exact": {"type": "boolean"},
        "states": _NAMES, "labels": _NAMES, "max_active": {"type": "integer", "minimum": 1},
        "pairs": _nullable({"type": "array", "items": {"type": "array", "items": {"type": "integer"}}}),
        "memberships": {"type": ["string", "null"]},
        "disturbance": _nullable(_strict({"E": {"anyOf": [_MATRIX, _MATRICES]}, "w_max": _VECTOR})),
        "info": {"type": "object", "description": "the model builder's own notes (open)"},
        "uncertainty": _nullable({"type": "object", "minProperties": 1, "additionalProperties": _strict(
            {"lower": _NUMBER, "upper": _NUMBER, "nominal": _NUMBER}),
            "description": "the parameter box the rules' vertices cover (ts/uncertainty.py), name -> interval"})}),
    "diagnosis": _NAMES,
    "saturation": _nullable(_strict({
        "u_max": _VECTOR, "level": _NUMBER, "linear_level": _NUMBER, "auxiliary_gains": _MATRICES, "T": _VECTOR,
        "meaning": {"type": "string"}, "reference": {"type": "string"}},
        "the certificate holds for the loop with the actuator clipping at u_max")),
    "gain_bound": _nullable(_strict(_REQUESTED, "max_j ||K_j||_2")),
    "evidence": _nullable(EVIDENCE_SCHEMA),
}

#: The design run's records a ``certificate.json`` written by ``tsfuzzy design`` adds (optional, open inside).
REPORT_FIELDS: dict[str, dict] = {
    "design": {"type": "string", "description": "the design file's name"},
    "validation": {"type": "object", "description": "the validation runs on the true plant"},
    "verdict": {"type": "object", "description": "the run's verdict line and exit status"},
    "comparisons": {"type": "object", "additionalProperties": {"$ref": "#/$defs/certificate"}},
    "final": {"type": "object", "additionalProperties": False,
              "required": ["status", "verified", "bound", "output", "applies_after_move"],
              "description": "the final-error certificate of a tracking design: the certificate whole (files before "
                             "it was written are read, not re-checked), the bound, rate, level and reach it gives",
              "properties": {"certificate": {"$ref": "#/$defs/certificate"}, "status": {"type": "string"},
                             "verified": {"type": "boolean"}, "bound": _NUM_OR_NULL, "output": {"type": "string"},
                             "applies_after_move": {"type": "boolean"}, "alpha": _NUMBER, "level": _NUMBER,
                             "reach": _NUMBER, "P": _MATRIX}},
}


def _schema() -> dict:
    cert = {"type": "object", "additionalProperties": False, "required": list(CERTIFICATE_FIELDS),
            "properties": CERTIFICATE_FIELDS}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "tsfuzzy certificate",
            "type": "object", "additionalProperties": False, "required": list(CERTIFICATE_FIELDS),
            "properties": dict(CERTIFICATE_FIELDS, **REPORT_FIELDS), "$defs": {"certificate": cert}}


#: JSON schema (draft 2020-12) of a certificate file, generated from :data:`CERTIFICATE_FIELDS`.
CERTIFICATE_SCHEMA: dict = _schema()


@lru_cache(maxsize=1)
def _validator():
    import jsonschema

    return jsonschema.Draft202012Validator(CERTIFICATE_SCHEMA)  # the schema itself is checked by the tests


def _message(error) -> str:
    """The error's key path and a short reason (the offending value is not repeated when it is large)."""
    where = "/".join(str(p) for p in error.absolute_path) or "(top level)"
    if error.validator == "additionalProperties":
        extra = sorted(set(error.instance) - set(error.schema.get("properties", {})))
        return f"at {where}: unknown field(s) {extra} (the schema allows only its own fields)"
    if error.validator == "required":
        return f"at {where}: {error.message}"
    value = repr(error.instance)
    value = value if len(value) <= 60 else value[:57] + "..."
    rule = {k: v for k, v in error.schema.items() if k not in ("description", "properties", "items",
                                                                  "additionalProperties", "prefixItems")}
    return f"at {where}: {value} breaks {error.validator} ({' '.join(str(rule).split())[:160]})"


def _upgraded_certificate(doc: Any) -> Any:
    if not isinstance(doc, dict) or doc.get("schema_version") not in (2, 3):
        return doc
    version = doc["schema_version"]
    if version == 2 and "family" in doc:
        return doc
    evidence = doc.get("evidence")
    lmis = evidence.get("lmis") if isinstance(evidence, dict) else None
    family = "fuzzy-lyapunov" if doc.get("kind") == "fuzzy-lyapunov" else lmis if lmis in FAMILY_NAMES else "pdc"
    out = {}
    for key, value in doc.items():
        out[key] = SCHEMA_VERSION if key == "schema_version" else value
        if key == "kind" and version == 2:
            out["family"] = family
        if key == "model" and isinstance(value, dict) and "uncertainty" not in value:  # version 4: the box, if any
            out["model"] = dict(value, uncertainty=None)
    return out


def upgrade_document(doc: Any) -> Any:
    """A version-2 or -3 certificate document in the current layout.

    Version 4 added ``model.uncertainty`` (the parameter box a robust certificate covers; null for the
    models of earlier files, which had none). Version 2 carried the family only implicitly, in ``evidence.lmis`` (the LMIs re-checked) and in ``kind``
    (a fuzzy Lyapunov function); it is read from there once, here, and carried by the value from then on.
    The certificates a design run's file nests (``comparisons``, ``final``) are upgraded too. Any other
    document is returned as it is (validation names what is wrong with it).
    """
    out = _upgraded_certificate(doc)
    if not isinstance(out, dict):
        return out
    if isinstance(out.get("comparisons"), dict):
        out = dict(out, comparisons={k: _upgraded_certificate(v) for k, v in out["comparisons"].items()})
    if isinstance(out.get("final"), dict) and "certificate" in out["final"]:
        out = dict(out, final=dict(out["final"], certificate=_upgraded_certificate(out["final"]["certificate"])))
    return out


def validate_certificate_document(doc: Any) -> None:
    """Raise :class:`CertificateFileError` naming the key where ``doc`` breaks :data:`CERTIFICATE_SCHEMA`."""
    import jsonschema

    error = jsonschema.exceptions.best_match(_validator().iter_errors(doc))
    if error is not None:
        raise CertificateFileError(f"certificate file: {_message(error)}")


def certificate_document_json(doc: dict, *, indent: int = 2) -> str:
    """``doc`` as JSON text, after validating it against :data:`CERTIFICATE_SCHEMA` (CertificateFileError if not)."""
    validate_certificate_document(doc)
    return json.dumps(doc, indent=indent)


def write_certificate_document(doc: dict, path: str | Path, *, indent: int = 2) -> Path:
    """Validate ``doc`` against :data:`CERTIFICATE_SCHEMA`, then write it as JSON to ``path``; returns the path."""
    path = Path(path)
    path.write_text(certificate_document_json(doc, indent=indent), encoding="utf-8")
    return path
