"""What each field of a certificate file is to the re-check, and a design run's records re-checked.

Every field of :data:`~tsfuzzy.certificates.core.certificate_schema.CERTIFICATE_FIELDS`
and :data:`~tsfuzzy.certificates.core.certificate_schema.REPORT_FIELDS` has one
role (:data:`FIELD_ROLES`):

``claim``
    A statement re-checked from the file's matrices: the LMIs (with the
    decay rate, the ellipsoid's rate, the L2 gain, sigma), every stated
    bound (it may be looser than the recomputed one, never tighter), every
    level of a set (it may be below the one proved, never above), every
    stated extent, achieved value, reach and copied rate (they must agree
    with the recomputed ones, to 1e-9 relative, either way), the stated
    margins of ``conditions`` (never above the recomputed ones).
``evidence``
    What the proofs are made of (rules, gains, P, slacks, multipliers, the
    solve's congruence): a changed entry either breaks an LMI or leaves a
    valid proof of the same claims.
``premise``
    A fact about the model the file states and no file can prove: the box
    on which the TS model is the plant (``region``, ``scope``), the model's
    description (``model``: its kind, labels, memberships, builder's notes).
    It is checked for consistency only (the region holds 0, the model record
    agrees with the evidence); read it as the certificate's hypothesis.
``record``
    Report-only: the solver's own numbers (``solver``, ``margin``), the
    versions, ``reasons`` and ``diagnosis`` text, and a design run's
    ``design`` name and ``validation`` runs (simulations, not proofs).

A design run's ``final`` block (the rate-0 certificate of a moving-setpoint
design) and each of its ``comparisons`` are certificates: each is re-checked
whole with the same code (:func:`~tsfuzzy.certificates.certificate_file.recheck_certificate`;
one that says "not certified" claims nothing, so nothing of it is false),
and ``final``'s bound, rate, level, reach, P, verdict and status text are
recomputed from it and the file's own P. A ``[robustness]`` map is written
to ``robust.json``, not into ``certificate.json``; it is not a certificate
file (``tsfuzzy verify robust.json`` exits 2 on the schema). ``verdict`` must agree with the
file (status, verified, conditional, exit status). A field the re-check
does not know, or a ``final`` block without its certificate (files of
tsfuzzy before this layout wrote only its numbers), is reported as not
covered: ``tsfuzzy verify`` then exits 2, never 0 (1 when a condition it did
re-check fails: a false claim found is reported first).
"""

from __future__ import annotations

import numpy as np

from .core.certificate import Certificate
from .core.file_data import FileRecheck, RecheckRow, agreement_row, finish
from .recheck import recheck_certificate

__all__ = ["FIELD_ROLES", "recheck_report_fields", "final_status"]

_P, _E, _C, _R = "premise", "evidence", "claim", "record"
_row = RecheckRow.check  # a yes/no row

#: role of every field of a certificate file, and what it is (see the module notes)
FIELD_ROLES: dict[str, tuple[str, str]] = {
    "schema_version": (_R, "the layout's version"),
    "tsfuzzy_version": (_R, "the tsfuzzy that wrote the file"),
    "kind": (_C, "checked against the evidence's family of LMIs"),
    "family": (_C, "the family whose LMIs are rebuilt: must be the evidence's LMIs"),
    "verified": (_C, "the file's own verdict: the re-check's verdict is recomputed, the flag never trusted"),
    "status": (_C, "the file's own verdict, in words; must agree with verdict/certificate"),
    "reasons": (_R, "text: why not certified, and caveats"),
    "relaxation": (_E, "the relaxation whose LMIs are rebuilt (its name and degree)"),
    "solver": (_R, "the solver's own record (name, status, group, seconds)"),
    "tolerance": (_C, "the pass mark of every LMI margin"),
    "margin": (_R, "the solver's strictness margin in its scaled problem (the solver's number, not a proof)"),
    "verified_margin": (_C, "must be the smallest stated margin of conditions"),
    "decay_rate": (_C, "in the LMIs"),
    "P": (_E, "V = x^T P x"),
    "gains": (_E, "the gains certified"),
    "state_names": (_E, "names the states of every matrix"),
    "scope": (_P, "what the certificate is about (the model, on its region)"),
    "region": (_P, "the box on which the TS model is the plant: a fact about the model, checked to hold 0"),
    "region_of_attraction": (_C, "its level inside the region, its extents recomputed"),
    "bounds": (_C, "each bound, rate and extent recomputed (Q, R, C, D, x0: the data of the claim)"),
    "input_bound": (_C, "requested bound re-checked, achieved value recomputed"),
    "output_bound": (_C, "requested bound re-checked, achieved value recomputed"),
    "scaling": (_E, "the solve's congruence (a positive diagonal: it never changes a verdict)"),
    "conditions": (_C, "each stated margin must not exceed the recomputed one"),
    "model": (_P, "the model's record; its rules, states, w_max and rule structure must agree with the evidence, "
                  "and the rules of a parameter box must be its vertices, rebuilt from the plant record"),
    "diagnosis": (_R, "text: per-rule diagnosis"),
    "saturation": (_C, "the saturated loop's LMIs, level and linear level (u_max, G_j, T: the LMIs' data)"),
    "gain_bound": (_C, "requested bound re-checked, achieved value recomputed"),
    "evidence": (_E, "the rules, slacks and multipliers"),
    "design": (_R, "the design file's name"),
    "validation": (_R, "the validation runs on the true plant: simulations, not proofs, not re-checked"),
    "verdict": (_C, "status, verified, conditional, exit status: must agree with the file (its line: text)"),
    "comparisons": (_C, "each a certificate, re-checked whole"),
    "final": (_C, "the rate-0 certificate, re-checked whole, and the bound, rate, level and reach it gives"),
}

#: fields inside a claim that are records, not claims (path -> why)
SUB_RECORDS = {
    ("bounds", "fuzzy_lyapunov", "sampled_max_rate"): "the sampled max |dh_k/dt| on the level set that guided the "
                                                      "rate proof (a sample: not re-checked)",
    ("bounds", "fuzzy_lyapunov", "sample_points"): "the size of that sample",
}

_VERDICT_KEYS = {"certificate", "certified", "conditional", "validation", "line", "exit_status"}
_FINAL_KEYS = {"certificate", "status", "verified", "bound", "output", "applies_after_move", "alpha", "level",
               "reach", "P"}


def final_status(verified: bool, output: str, bound: float | None, reach: float | None, level: float | None,
                 applies: bool, reason: str = "") -> str:
    """The ``final`` block's status sentence, from its numbers (written by the design, recomputed by verify)."""
    if not verified:
        return "not certified: " + reason
    if applies:
        return f"certified, |{output}| <= {bound:.4g} once at rest"
    return (f"certified, but the tube's ellipsoid (V_final up to {reach:.4g}) is not inside its region "
            f"of attraction (level {level:.4g}): the tube bound is the final one")


def _tube_reach(P: np.ndarray, P_final: np.ndarray) -> float:
    """The largest V_final = e^T P_final e on {e^T P e <= 1}: lambda_max(L^T P_final L), L L^T = P^-1."""
    L = np.linalg.cholesky(np.linalg.inv(P))
    return float(np.linalg.eigvalsh(L.T @ P_final @ L).max())


def _nested(prefix: str, doc: dict) -> tuple[list, list, Certificate, FileRecheck | None]:
    """A nested certificate re-checked whole: (rows, unchecked, certificate, its re-check or None)."""
    c = Certificate.from_dict(doc)
    if not c.verified:  # it claims no certificate: nothing to re-check, nothing false
        return [_row(f"{prefix}: says {c.status!r} (claims no certificate)", True)], [], c, None
    sub = recheck_certificate(c)
    rows = [RecheckRow(f"{prefix}: {r.label}", r.margin, r.threshold) for r in sub.rows]
    unchecked = [f"{prefix}: {u}" for u in sub.unchecked]
    if not sub.supported and not sub.unchecked:
        unchecked.append(f"{prefix}: {sub.message}")
    elif not sub.passed and all(r.passed for r in sub.rows):  # says verified, but holds nothing to re-check
        rows.append(_row(f"{prefix}: {sub.message}", False))
    return rows, unchecked, c, sub


def _final_rows(final: dict, cert: Certificate) -> tuple[list, list]:
    """The ``final`` block: its certificate re-checked, and each number it states recomputed from it."""
    unchecked = [f"final/{k} (a field the re-check does not know)" for k in sorted(set(final) - _FINAL_KEYS)]
    if not isinstance(final.get("certificate"), dict):
        return [], unchecked + ["final: holds no certificate, so its bound, rate, level and P cannot be re-checked "
                                "(re-run the design with this tsfuzzy to write it)"]
    rows, more, c0, sub = _nested("final", final["certificate"])
    unchecked += more
    ok = sub is not None and sub.passed
    rows.append(_row(f"final/verified {final.get('verified')} is the re-check's verdict of its certificate",
                     final.get("verified") is ok))
    output = str(final.get("output"))
    if not ok:
        rows.append(_row("final: not certified, so it states no bound", final.get("bound") is None))
        reason = "; ".join(c0.reasons[:1])
        rows.append(_row("final/status is the sentence of its verdict",
                         final.get("status") == final_status(False, output, None, None, None, False, reason)))
        return rows, unchecked
    bounds, ev = c0.bounds or {}, c0.evidence
    outputs = bounds.get("outputs") or {}
    if output not in outputs or ev is None or ev.output_row is None or cert.P is None:
        return rows + [_row(f"final/output {output!r} is the output its certificate bounds", False)], unchecked
    P0 = np.asarray(c0.P, dtype=float)
    c = np.asarray(ev.output_row, dtype=float)
    exact = float(np.sqrt(max(float(c @ np.linalg.solve(P0, c)), 0.0)))
    bound = float(final["bound"])
    rows.append(RecheckRow(f"final/bound |{output}| <= {bound:.6g} >= sqrt(c P_final^-1 c^T) = {exact:.6g}",
                           (bound * (1 + 1e-9) - exact) / max(exact, 1e-300), 0.0))
    rows.append(agreement_row("final/alpha is its certificate's rate", final["alpha"], bounds["alpha"], 1e-12))
    rows.append(_row("final/P is its certificate's P", np.array_equal(np.asarray(final["P"], dtype=float), P0)))
    roa = c0.region_of_attraction
    level0 = float(roa["level"]) if roa else np.inf
    level = float(final["level"])
    rows.append(RecheckRow(f"final/level {level:.6g} <= its certificate's region-of-attraction level {level0:.6g}",
                           1.0 if level == level0 else (level0 - level) / max(abs(level0), 1e-300), 0.0))
    try:
        reach = _tube_reach(np.asarray(cert.P, dtype=float), P0)
    except np.linalg.LinAlgError:  # the file's P is not positive definite (its own "P > 0" row fails too)
        return rows + [_row("final/reach: the file's P is positive definite", False)], unchecked
    rows.append(agreement_row("final/reach: the largest V_final on the tube's ellipsoid", final["reach"], reach))
    applies = bool(reach <= level)
    rows.append(_row(f"final/applies_after_move is (reach <= level) = {applies}",
                     final.get("applies_after_move") is applies))
    rows.append(_row("final/status is the sentence of its numbers",
                     final.get("status") == final_status(True, output, bound, float(final["reach"]), level,
                                                         bool(final.get("applies_after_move")))))
    return rows, unchecked


def _verdict_rows(verdict: dict, doc: dict, cert: Certificate) -> tuple[list, list]:
    """``verdict`` must say what the file says: its status, verified, conditional, and the exit status."""
    unchecked = [f"verdict/{k} (a field the re-check does not know)" for k in sorted(set(verdict) - _VERDICT_KEYS)]
    rows = []
    if "certificate" in verdict:
        rows.append(_row(f"verdict/certificate {verdict['certificate']!r} is the file's status {cert.status!r}",
                         verdict["certificate"] == cert.status))
    if "certified" in verdict:
        rows.append(_row("verdict/certified is the file's verified", verdict["certified"] is bool(cert.verified)))
    if "conditional" in verdict:
        rows.append(_row("verdict/conditional is the certificate's", verdict["conditional"] is cert.conditional))
    line = verdict.get("line")
    box = (cert.model or {}).get("uncertainty")
    if isinstance(line, str) and (box is not None or "for every parameter in" in line):
        from ..ts.uncertainty import ParameterBox
        from ..exceptions import TsfuzzyError

        try:
            named = f"for every parameter in {ParameterBox.from_dict(box).describe()}" if box is not None else None
        except TsfuzzyError:
            named = None
        says = "for every parameter in" in line
        rows.append(_row("verdict/line names the file's parameter box (and only when certified)",
                         (named is not None and named in line) if (says or cert.verified and box is not None)
                         else True))
    validation = doc.get("validation") or {}
    if "validation" in verdict and "verdict" in validation:
        rows.append(_row("verdict/validation is the validation's verdict", verdict["validation"] == validation["verdict"]))
    if "exit_status" in verdict and "passed" in validation:
        code = 0 if cert.verified and validation["passed"] is True else 1
        rows.append(_row(f"verdict/exit_status {verdict['exit_status']} is {code} (certified and validation passed)",
                         verdict["exit_status"] == code))
    return rows, unchecked


def _holds(doc: dict, path: tuple) -> bool:
    for k in path:
        if not isinstance(doc, dict) or k not in doc:
            return False
        doc = doc[k]
    return doc is not None


def recheck_report_fields(doc: dict, cert: Certificate, main: FileRecheck) -> FileRecheck:
    """``main`` (the certificate's re-check) with a design run's records re-checked and every field's role named."""
    rows, unchecked = list(main.rows), list(main.unchecked)
    if not main.supported and not main.unchecked:  # a kind the file cannot re-check: its records still are
        unchecked.append(main.message)
    for label, sub in (doc.get("comparisons") or {}).items():
        r, u, _, _ = _nested(f"comparisons/{label}", sub)
        rows, unchecked = rows + r, unchecked + u
    if "final" in doc:
        r, u = _final_rows(doc["final"], cert)
        rows, unchecked = rows + r, unchecked + u
    if isinstance(doc.get("verdict"), dict):
        r, u = _verdict_rows(doc["verdict"], doc, cert)
        rows, unchecked = rows + r, unchecked + u
    unchecked += [f"{k} (a field the re-check does not know)" for k in doc if k not in FIELD_ROLES]
    notes = tuple(f"{k}: {FIELD_ROLES[k][1]}" for k in doc
                  if k in FIELD_ROLES and FIELD_ROLES[k][0] in (_P, _R) and doc[k] not in (None, [], {}, ""))
    notes += tuple(f"{'/'.join(path)}: {why}" for path, why in SUB_RECORDS.items() if _holds(doc, path))
    if cert.conditional and cert.verified:
        notes += ("status: conditionally certified: the rate bound |dh_k/dt| <= phi_k on the level set is the "
                  "file's premise (sampled when the certificate was made, not proved), and so are the rule pairs "
                  "that fire together (evidence/pairs: the memberships are not in the file); the LMIs and the level "
                  "set are re-checked under them",)
    out = finish(cert, main.lmis, rows, tuple(unchecked), notes)
    if not main.rows and main.supported:  # the file records no certificate: that verdict stands first
        return FileRecheck(False, main.kind, main.lmis, out.rows, out.failing, main.message + (
            "" if not rows else f"; its records: {out.message}"), out.supported, out.unchecked, notes)
    return out

