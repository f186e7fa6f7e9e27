"""The result of :func:`tsfuzzy.certify` and :func:`tsfuzzy.synthesize`, and its reports."""

from __future__ import annotations

import html
import json
from dataclasses import dataclass, field

import numpy as np

from ..._display import cut, input_unit, list_html, section_html, table_html, unit_of, verdict_html, with_unit
from ..._version import __version__
from ...exceptions import CertificateFileError
from .certificate_schema import (CERTIFICATE_FIELDS, CERTIFICATE_SCHEMA, SCHEMA_VERSION, upgrade_document,
                                 validate_certificate_document, write_certificate_document)
from .evidence import Evidence, as_array
from .results import GuaranteedCost, L2Gain, result_of

__all__ = ["Certificate", "CERTIFICATE_SCHEMA", "CertificateFileError", "CONDITIONAL"]

#: the status of a certificate that rests on an assumption sampled, not proved (``conditional``)
CONDITIONAL = "conditionally certified"


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


def _mat(M):
    return None if M is None else np.asarray(M, dtype=float).tolist()




def _load(source) -> dict:
    """The JSON document of a path or a JSON string; CertificateFileError when unreadable or not JSON."""
    from pathlib import Path

    text = source
    if isinstance(source, Path) or (isinstance(source, str) and not source.lstrip().startswith("{")):
        try:
            text = Path(source).read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise CertificateFileError(f"certificate file {str(source)!r} cannot be read: {exc}") from None
    if not isinstance(text, str):
        raise CertificateFileError(f"a certificate is read from a path or a JSON string, got {type(source).__name__}")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CertificateFileError(f"certificate file is not JSON: {exc}") from None
    if not isinstance(doc, dict):
        raise CertificateFileError(f"certificate file holds a JSON {type(doc).__name__}, not an object")
    return doc


@dataclass(frozen=True, eq=False)
class Certificate:
    """A stability (or bounded-state) certificate and why it holds or does not.

    Attributes
    ----------
    kind : {"quadratic-stability", "invariant-ellipsoid", "fuzzy-lyapunov"}
    family : {"pdc", "saturated", "hinf", "cost", "discrete", "fuzzy-lyapunov"}
        The certificate family whose LMIs were solved and re-checked
        (:data:`tsfuzzy.certificates.families.FAMILIES`); everything that reads a certificate dispatches on it.
    verified : bool
        True only when every LMI passed the independent numpy re-check in the
        user's coordinates (:mod:`tsfuzzy.certificates.core.verify`).
    status : str
        "certified", "conditionally certified" (verified, but resting on a sampled assumption: see
        ``conditional``), "not certified", "solver inaccurate" or "solver error".
    reasons : tuple of str
        Why it is not certified (empty when it is), and caveats.
    P : ndarray or None
        V(x) = x^T P x, user coordinates.
    gains : ndarray or None
        The gains certified, (r, m, n).
    margin : float or None
        The solver's strictness margin t in the scaled problem (maximized).
    verified_margin : float or None
        The smallest equilibrated eigenvalue over every LMI in the re-check.
    decay_rate : float or None
        alpha with V' <= -2 alpha V.
    region : dict or None
        The box on which the TS model equals the plant (sector models).
    scope : str
        What the certificate is about: the plant on the region, or only the TS model.
    region_of_attraction : dict or None
        {"level": c, "extents": {state: half-width}}: {x^T P x <= c} lies in the region.
    bounds : dict or None
        Invariant-ellipsoid certificates: {"alpha", "outputs": {name: bound}, "extents": {state: half-width}}.
    input_bound : dict or None
        {"requested", "achieved"}: max |u| on the ellipsoid, a promise of the linear gain.
    saturation : dict or None
        Set when the certificate is of the saturated loop u = clip(-K x, -u_max, u_max) (the actuator's
        limit, not a promise of the gain): {"u_max", "level" (region of attraction x^T P x <= level),
        "linear_level" (where no input saturates), "auxiliary_gains" G_j, "T", "meaning", "reference"}.
    gain_bound : dict or None
        {"requested", "achieved"}: max_j ||K_j||_2.
    evidence : Evidence or None
        What a re-check from the file needs beyond the claims above: the rules, which rules fire together,
        the relaxation's slacks and multipliers, the data the bounds were checked with
        (:class:`~tsfuzzy.certificates.core.evidence.Evidence`); None when no point was solved.
    tsfuzzy_version : str
        The tsfuzzy that made the certificate.
    """

    kind: str
    family: str
    verified: bool
    status: str
    reasons: tuple
    relaxation: str
    relaxation_reference: str
    degree: int
    solver: str
    solver_status: str
    solver_group: str
    solve_seconds: float
    tolerance: float
    margin: float | None
    verified_margin: float | None
    P: np.ndarray | None
    gains: np.ndarray | None
    decay_rate: float | None
    region: dict | None
    scope: str
    state_names: tuple
    region_of_attraction: dict | None = None
    bounds: dict | None = None
    input_bound: dict | None = None
    output_bound: dict | None = None
    scaling: dict | None = None
    conditions: tuple = ()
    model: dict = field(default_factory=dict)
    diagnosis: tuple = ()
    saturation: dict | None = None
    gain_bound: dict | None = None
    evidence: Evidence | None = None
    tsfuzzy_version: str = __version__

    def __bool__(self):
        return self.verified

    # --- machine-readable -----------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The certificate as a JSON-ready dict, one key per entry of :data:`CERTIFICATE_FIELDS`."""
        doc = {
            "schema_version": SCHEMA_VERSION,
            "tsfuzzy_version": self.tsfuzzy_version,
            "kind": self.kind,
            "family": self.family,
            "verified": bool(self.verified),
            "status": self.status,
            "reasons": list(self.reasons),
            "relaxation": {"name": self.relaxation, "reference": self.relaxation_reference, "degree": self.degree},
            "solver": {"name": self.solver, "status": self.solver_status, "group": self.solver_group,
                       "seconds": float(self.solve_seconds)},
            "tolerance": float(self.tolerance),
            "margin": _num(self.margin),
            "verified_margin": _num(self.verified_margin),
            "decay_rate": _num(self.decay_rate),
            "P": _mat(self.P),
            "gains": _mat(self.gains),
            "state_names": list(self.state_names),
            "scope": self.scope,
            "region": None if self.region is None else {k: list(v) for k, v in self.region.items()},
            "region_of_attraction": self.region_of_attraction,
            "bounds": self.bounds,
            "input_bound": self.input_bound,
            "output_bound": self.output_bound,
            "scaling": self.scaling,
            "conditions": [{"lmi": lab, "margin": _num(m)} for lab, m in self.conditions],
            "model": self.model,
            "diagnosis": list(self.diagnosis),
            "saturation": self.saturation,
            "gain_bound": self.gain_bound,
            "evidence": None if self.evidence is None else self.evidence.to_dict(),
        }
        if list(doc) != list(CERTIFICATE_FIELDS):  # the one definition of the fields (certificate_schema.py)
            raise RuntimeError(f"Certificate.to_dict keys {sorted(set(doc) ^ set(CERTIFICATE_FIELDS))} differ "
                               "from CERTIFICATE_FIELDS: update tsfuzzy/certificates/core/certificate_schema.py")
        return doc

    def to_json(self, indent: int = 2) -> str:
        """JSON following :data:`CERTIFICATE_SCHEMA` (validated before it is returned)."""
        doc = self.to_dict()
        validate_certificate_document(doc)
        return json.dumps(doc, indent=indent)

    def write_json(self, path, *, indent: int = 2):
        """Write ``certificate.json`` (validated against :data:`CERTIFICATE_SCHEMA`); returns the path.

        ``tsfuzzy verify PATH`` re-checks every LMI of the file from its contents alone
        (:func:`tsfuzzy.certificates.recheck_file`).
        """
        return write_certificate_document(self.to_dict(), path, indent=indent)

    @classmethod
    def from_dict(cls, doc: dict) -> "Certificate":
        """The certificate of a dict following :data:`CERTIFICATE_SCHEMA` (validated first).

        Raises
        ------
        CertificateFileError
            When ``doc`` breaks the schema (the message names the key).
        """
        doc = upgrade_document(doc)
        validate_certificate_document(doc)
        rel, sol = doc["relaxation"], doc["solver"]
        inf = float("inf")
        return cls(kind=doc["kind"], family=doc["family"], verified=doc["verified"], status=doc["status"],
                   reasons=tuple(doc["reasons"]),
                   relaxation=rel["name"], relaxation_reference=rel["reference"], degree=rel["degree"],
                   solver=sol["name"], solver_status=sol["status"], solver_group=sol["group"],
                   solve_seconds=sol["seconds"], tolerance=doc["tolerance"], margin=doc["margin"],
                   verified_margin=doc["verified_margin"], P=as_array("P", doc["P"]),
                   gains=as_array("gains", doc["gains"]),
                   decay_rate=doc["decay_rate"], scope=doc["scope"], state_names=tuple(doc["state_names"]),
                   region=None if doc["region"] is None else {k: tuple(v) for k, v in doc["region"].items()},
                   region_of_attraction=doc["region_of_attraction"], bounds=doc["bounds"],
                   input_bound=doc["input_bound"], output_bound=doc["output_bound"], scaling=doc["scaling"],
                   conditions=tuple((c["lmi"], -inf if c["margin"] is None else c["margin"])
                                    for c in doc["conditions"]),
                   model=doc["model"], diagnosis=tuple(doc["diagnosis"]), saturation=doc["saturation"],
                   gain_bound=doc["gain_bound"],
                   evidence=None if doc["evidence"] is None else Evidence.from_dict(doc["evidence"]),
                   tsfuzzy_version=doc["tsfuzzy_version"])

    @classmethod
    def from_json(cls, source) -> "Certificate":
        """Read a certificate back from a ``certificate.json`` path or a JSON string.

        Arrays come back as numpy arrays, every other field as written (to the
        JSON's precision: Python writes floats so that they read back exactly;
        a margin of -inf, written as null, reads back as -inf). A design run's
        extra records (validation, verdict, ...) are checked by the schema and
        dropped.

        Raises
        ------
        CertificateFileError
            Unreadable, not JSON, or not following :data:`CERTIFICATE_SCHEMA` (naming the key).

        Examples
        --------
        >>> import numpy as np, tsfuzzy as tsf
        >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
        ...                                memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
        >>> cert = tsf.certify(ts, np.zeros((2, 1, 2)))
        >>> back = tsf.Certificate.from_json(cert.to_json())
        >>> back.verified, bool(np.array_equal(back.P, cert.P))
        (True, True)
        """
        doc = upgrade_document(_load(source))
        validate_certificate_document(doc)
        return cls.from_dict({k: v for k, v in doc.items() if k in CERTIFICATE_FIELDS})

    # --- for a reviewer ---------------------------------------------------------------------------
    def to_markdown(self) -> str:
        """The certificate in Markdown, the verdict and its scope first (:mod:`tsfuzzy.certificates.core.markdown`)."""
        from .markdown import certificate_markdown

        return certificate_markdown(self)

    def to_html(self) -> str:
        """:meth:`to_markdown` rendered to HTML once (markdown-it-py), in one ``<section class='certificate'>``."""
        from .markdown import certificate_html

        return certificate_html(self)

    # --- for a notebook ---------------------------------------------------------------------------
    @property
    def conditional(self) -> bool:
        """True when the claim rests on an assumption sampled, not proved: a fuzzy Lyapunov function's
        bound |dh_k/dt| <= phi_k on its level set
        (:mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov`); its file's
        ``status`` (and a design file's ``verdict``) then says "conditionally certified". A fuzzy Lyapunov
        certificate whose rate bound was proved (``bounds["fuzzy_lyapunov"]["rate_proof"]``,
        :mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.rate_proof`) with status "certified" is not."""
        if self.status == CONDITIONAL:
            return True
        if self.family != "fuzzy-lyapunov":
            return False
        proof = (self.bounds or {}).get("fuzzy_lyapunov", {}).get("rate_proof")
        return not (self.status == "certified" and isinstance(proof, dict) and proof.get("status") == "proved")

    def _verdict(self) -> str:
        if self.verified:
            if self.conditional:
                return "conditionally certified (|dh/dt| <= phi assumed, sampled)"
            return "certified (|dh/dt| <= phi proved)" if self.family == "fuzzy-lyapunov" else "certified"
        return "NOT certified" if self.status == "not certified" else f"NOT certified ({self.status})"

    def __repr__(self) -> str:
        if not self.verified:
            why = cut(self.reasons[0]) if self.reasons else "no reason recorded"
            return f"Certificate({self._verdict()}: {why})"
        parts = [self._verdict(), self.kind, self.relaxation + (f" degree {self.degree}"
                                                               if self.relaxation == "polya" else "")]
        if self.decay_rate:
            parts.append(f"decay rate {self.decay_rate:.3g} 1/s")
        if self.saturation:
            parts.append("saturated |u| <= " + ", ".join(f"{u:g}" for u in self.saturation["u_max"]))
        margin = self.verified_margin if self.verified_margin is not None else self.margin
        if margin is not None:
            parts.append(f"margin {margin:.2g}")
        return f"Certificate({', '.join(parts)})"

    def _display_rows(self):
        """(item, value with unit) rows of the numbers that matter, for :meth:`_repr_html_`."""
        names = self.state_names
        u_unit = input_unit(names)
        rows = [("kind", self.kind),
                ("relaxation", f"{self.relaxation} (degree {self.degree})" if self.relaxation == "polya"
                 else self.relaxation)]
        if self.decay_rate is not None:
            rows.append(("decay rate alpha (V' <= -2 alpha V)", f"{self.decay_rate:.4g} 1/s"))
        if self.verified_margin is not None:
            rows.append(("verified margin (re-check)", f"{self.verified_margin:.3e} (pass >= {self.tolerance:g})"))
        if self.margin is not None:
            rows.append(("solver margin t", f"{self.margin:.3e}"))
        if self.region is not None:
            for k, (lo, hi) in self.region.items():
                unit = unit_of(k, names)
                rows.append((f"region: {k}", f"[{lo:g}, {hi:g}]" + (f" {unit}" if unit else "")))
        if self.region_of_attraction:
            roa = self.region_of_attraction
            rows.append(("region of attraction", f"x^T P x <= {roa['level']:.4g}"))
            for k, v in roa["extents"].items():
                rows.append((f"  |{k}| on it", with_unit(v, unit_of(k, names))))
        result = result_of(self)  # the family's typed result, when it states one (a refused certificate has none)
        if isinstance(result, L2Gain):
            rows.append(("L2 gain ||z||_2 / ||w||_2 from x(0) = 0", f"<= {result.gamma:.6g}"))
        if isinstance(result, GuaranteedCost):
            rows.append(("guaranteed cost", f"{result.meaning}, bound {result.bound:.6g}"))
        if self.bounds and "alpha" in self.bounds:
            rows.append(("invariant ellipsoid", f"x^T P x <= 1, alpha = {self.bounds['alpha']:.4g}"))
            for k, v in self.bounds["outputs"].items():
                rows.append((f"certified bound on |{k}|", with_unit(v, unit_of(k, names))))
            for k, v in (self.bounds.get("extents") or {}).items():
                rows.append((f"  |{k}| on the ellipsoid", with_unit(v, unit_of(k, names))))
        if self.output_bound:
            ob = self.output_bound
            unit = unit_of(ob["output"], names)
            rows.append((f"max |{ob['output']}| from x0", f"{with_unit(ob['achieved'], unit)} "
                         f"(asked <= {with_unit(ob['requested'], unit)})"))
        if self.input_bound:
            ib = self.input_bound
            rows.append(("max |u| on the ellipsoid", f"{with_unit(ib['achieved'], u_unit)} "
                         f"(asked <= {with_unit(ib['requested'], u_unit)})"))
        if self.saturation:
            sat = self.saturation
            rows.append(("actuator limit |u| <=", ", ".join(with_unit(u, u_unit, "g") for u in sat["u_max"])))
            rows.append(("region of attraction (saturated)", f"x^T P x <= {sat['level']:.4g}"))
            rows.append(("linear region (no input saturates)", f"x^T P x <= {sat['linear_level']:.4g}"))
        if self.gain_bound:
            rows.append(("max ||K_j||", f"{self.gain_bound['achieved']:.4g} "
                         f"(asked <= {self.gain_bound['requested']:.4g})"))
        if self.gains is not None:
            rows.append(("gains", "x".join(str(s) for s in np.shape(self.gains)) + " (rules x inputs x states)"))
        rows.append(("solver", f"{self.solver}: {self.solver_status} ({self.solve_seconds * 1e3:.1f} ms)"))
        if self.conditions:
            rows.append(("LMIs re-checked", str(len(self.conditions))))
        return rows

    def _repr_html_(self) -> str:
        e = html.escape
        verdict = f"Certificate: {self._verdict()}" + (" (every LMI re-checked in numpy)" if self.verified else "")
        return section_html("certificate", verdict_html(self.verified, verdict),
                            f"<p style='margin:0.2em 0'>{e(self.scope)}</p>",
                            table_html(self._display_rows(), header=("item", "value")),
                            list_html("Reasons and caveats", self.reasons),
                            list_html("Per-rule diagnosis", self.diagnosis))

    def plot_region(self, *, states=(0, 1), simulations=None, level: float | None = None, ax=None, units=None):
        """Draw the certified set x^T P x <= c on the plane of two states (:func:`tsfuzzy.plotting.plot_region`).

        Parameters
        ----------
        states : pair of int or str
            Two states, by index or name.
        simulations : Simulation or sequence of Simulation, optional
            Trajectories to draw on it.
        level : float, optional
            c (default: the region of attraction's level, or 1 for an invariant ellipsoid).
        ax : matplotlib Axes, optional
        units : mapping, optional
            ``{state: unit}`` for the axis labels of states the shipped plants do not name.

        Returns
        -------
        matplotlib Axes
            The projected ellipse, the model's region box and the trajectories, with a legend.
        """
        from .plot import plot_region

        return plot_region(self, states=states, simulations=simulations, level=level, ax=ax, units=units)
