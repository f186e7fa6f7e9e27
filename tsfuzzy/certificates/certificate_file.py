"""Re-check a certificate from its file alone: every LMI rebuilt in numpy from the stored rules, gains, P, slacks.

:func:`recheck_file` reads a ``certificate.json`` (validated against
:data:`~tsfuzzy.CERTIFICATE_SCHEMA`), checks that its arrays fit together,
and rebuilds each condition from the file's data: the LMIs of
:mod:`~tsfuzzy.certificates.families.pdc.formulation` (PDC stability, decay rate,
invariant ellipsoid), of :mod:`~tsfuzzy.certificates.families.saturated.saturation` (the
saturated loop), or of the L2-gain, guaranteed-cost and discrete-time
families (:func:`~tsfuzzy.certificates.families.hinf.hinf.file_rows`,
:mod:`~tsfuzzy.certificates.family_files`), with the definiteness test of
:mod:`~tsfuzzy.certificates.core.verify` (every row with its rounding bound,
:func:`~tsfuzzy.certificates.core.verify.rounding_error`); then every number the
certificate states is recomputed from P and the gains: a stated bound (input,
output, the ellipsoid's, the gain bound) may be looser than the recomputed
one, never tighter; a level (region of attraction, linear region) may be
below the largest one the file proves, never above; a stated extent or
achieved value must agree with the recomputed one (:func:`agreement_row`: an
extent says what the set reaches, so an understatement is as false as an
overstatement); the
stated margins of ``conditions`` must not exceed the recomputed ones
(:func:`~tsfuzzy.certificates.file_claims.stated_margin_rows`). The stored
``verified`` flag is never trusted. :func:`recheck_file` also re-checks a
design run's records beside the certificate (nested certificates whole,
:mod:`~tsfuzzy.certificates.report_fields`).

What the file cannot prove: that its rules are the plant's (the scope says
what they model), and which rules fire together (``pairs``, ``max_active``):
those are facts about the memberships, checked when the certificate was made.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import CertificateFileError, TsfuzzyError
from ..lmi.relaxations import get_relaxation
from ..lmi.scaling import Scaling
from .core.certificate import Certificate
from .core.common import start_level
from .families.pdc.formulation import Setup, recheck
from .families.saturated.saturation import SaturatedSolution, output_bound_condition, recheck_saturated

__all__ = ["RecheckRow", "FileRecheck", "recheck_file", "recheck_certificate", "agreement_row"]

_EPS = float(np.finfo(float).eps)
#: relative slack of the bounds the library itself allows (design.py, saturation.py)
_BOUND_SLACK = 1e-6
#: relative slack of a claim recomputed from P (extents, levels, ellipsoid bounds, achieved values)
_CLAIM_SLACK = 1e-9


@dataclass(frozen=True)
class RecheckRow:
    """One re-checked condition: ``margin`` must be >= ``threshold``."""

    label: str
    margin: float
    threshold: float

    def __post_init__(self):
        object.__setattr__(self, "margin", float(self.margin))
        object.__setattr__(self, "threshold", float(self.threshold))

    @property
    def passed(self) -> bool:
        return bool(self.margin >= self.threshold)

    @classmethod
    def check(cls, label: str, ok: bool) -> "RecheckRow":
        """A yes/no condition (a record that must agree, a structure that must hold): margin 0 passes, -1 fails."""
        return cls(label, 0.0 if ok else -1.0, 0.0)


@dataclass(frozen=True)
class FileRecheck:
    """The outcome of :func:`recheck_file`.

    Attributes
    ----------
    passed : bool
        Every condition passed (a file that holds no solved point does not pass).
    kind : str
        The certificate's kind ("quadratic-stability", "invariant-ellipsoid"), "saturated" noted in ``lmis``.
    lmis : str
        "pdc", "saturated", "hinf", "cost", "discrete", or "none" when there was nothing to re-check.
    rows : tuple of RecheckRow
        Every condition, in order: the LMIs, then the bounds and claims.
    failing : str or None
        The label of the first condition that failed.
    message : str
        One line: the verdict and, when it fails, why.
    supported : bool
        False when this kind of certificate cannot be re-checked from its file, or when the file states
        something the re-check does not cover (``unchecked``): ``tsfuzzy verify`` exits 2.
    unchecked : tuple of str
        Each stated field (or nested certificate) the re-check does not cover, and why.
    not_claims : tuple of str
        The fields read as records or premises, not as claims re-checked (the solver's own numbers, the
        validation runs, the model's region), each with why (:mod:`~tsfuzzy.certificates.report_fields`).
    """

    passed: bool
    kind: str
    lmis: str
    rows: tuple
    failing: str | None
    message: str
    supported: bool = True
    unchecked: tuple = ()
    not_claims: tuple = ()

    @property
    def margins(self) -> dict:
        """{label: margin} of every condition."""
        return {r.label: r.margin for r in self.rows}


def agreement_row(label: str, stated: float, exact: float, slack: float = _CLAIM_SLACK) -> RecheckRow:
    """A stated value that must equal the one recomputed from the file, to ``slack`` relative, either way.

    For values, not bounds: an extent (what a set reaches), an achieved max |u|, a rate or level copied
    from a nested certificate. Passes iff |stated - exact| <= slack max(|exact|, 1e-300).
    """
    stated, exact = float(stated), float(exact)
    gap = abs(stated - exact) / max(abs(exact), 1e-300) if np.isfinite(stated) and np.isfinite(exact) else np.inf
    if stated == exact:
        gap = 0.0
    return RecheckRow(f"{label}: stated {stated:.9g}, recomputed {exact:.9g}", slack - gap, 0.0)


def recheck_file(path: str | Path) -> FileRecheck:
    """Re-check the certificate in ``path`` (a ``certificate.json``, or a JSON string) from its contents alone.

    Parameters
    ----------
    path : str or Path
        A file written by :meth:`tsfuzzy.Certificate.write_json`, :func:`tsfuzzy.write_report` or
        ``tsfuzzy design`` (a string that starts with ``{`` is read as the JSON text itself).

    Returns
    -------
    FileRecheck

    Raises
    ------
    CertificateFileError
        The file is unreadable, not JSON, breaks the schema, or its arrays do not fit together (the
        message names the key).

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> from tsfuzzy.certificates import recheck_file
    >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
    ...                                memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
    >>> recheck_file(tsf.certify(ts, np.zeros((2, 1, 2))).to_json()).passed
    True
    """
    from .core.certificate import _load
    from .core.certificate_schema import CERTIFICATE_FIELDS, upgrade_document, validate_certificate_document
    from .report_fields import recheck_report_fields

    doc = upgrade_document(_load(path))
    validate_certificate_document(doc)
    cert = Certificate.from_dict({k: v for k, v in doc.items() if k in CERTIFICATE_FIELDS})
    return recheck_report_fields(doc, cert, recheck_certificate(cert))


def recheck_certificate(cert: Certificate) -> FileRecheck:
    """:func:`recheck_file` for a :class:`~tsfuzzy.Certificate` object (its stored margins are claims re-checked,
    never trusted; a design run's records beside it are :func:`recheck_file`'s)."""
    ev = cert.evidence
    if cert.P is None or cert.gains is None or (ev is None and not cert.verified):
        why = cert.reasons[0] if cert.reasons else "no reason recorded"
        return FileRecheck(False, cert.kind, "none", (), None,
                           f"nothing to re-check: the file records no certificate ({cert.status}: {why})")
    if ev is None and cert.kind == "fuzzy-lyapunov":
        return FileRecheck(False, cert.kind, "none", (), None,
                           "cannot re-check a fuzzy-lyapunov certificate from its file: its LMIs hold only where "
                           "|dh_k/dt| <= phi_k, a bound tsfuzzy sampled on the memberships, which a file does not "
                           "hold; re-run certify with the model", supported=False)
    if ev is None:
        return FileRecheck(False, cert.kind, "none", (), None,
                           f"cannot re-check a {cert.kind} certificate from its file yet: it holds no evidence "
                           "(rules, slacks)", supported=False)
    data = _Data.of(cert)
    with np.errstate(all="ignore"):  # overflow in a tampered file shows as a failing margin, not a warning
        if ev.lmis in ("hinf", "cost", "discrete"):
            from .family_files import cost_file_rows, discrete_file_rows  # cost.py, discrete.py
            from .families.hinf.hinf import file_rows  # the L2-gain LMIs (hinf.py)
            rows = list({"hinf": file_rows, "cost": cost_file_rows, "discrete": discrete_file_rows}[ev.lmis](
                cert, data))
            if rows and rows[0].passed and cert.region_of_attraction is not None:  # row 0: P > 0
                Pinv = np.linalg.inv(data.P)
                rows.append(_region_level_row(cert, Pinv))
                rows += _extent_rows(cert, Pinv)
        else:
            rows = _pdc_rows(cert, data) if ev.lmis == "pdc" else _saturated_rows(cert, data)
    from .file_claims import stated_margin_rows, structure_rows, unproved_claims  # (they use RecheckRow)

    rows = [RecheckRow.check(f"family {cert.family!r} is the evidence's LMIs ({ev.lmis!r})",
                             cert.family == ev.lmis)] + list(rows)
    stated, unmatched = stated_margin_rows(cert, rows)
    rows += unproved_claims(cert, ev.lmis) + structure_rows(cert, data) + stated
    return finish(cert, ev.lmis, rows, tuple(unmatched))


def finish(cert: Certificate, lmis: str, rows: list, unchecked: tuple = (), not_claims: tuple = ()) -> FileRecheck:
    """The :class:`FileRecheck` of ``rows``: the first failing row, or the smallest LMI margin; ``unchecked``
    fields make it unsupported (``tsfuzzy verify`` exits 2 and names them)."""
    failing = next((r for r in rows if not r.passed), None)
    if not rows:
        msg = "nothing re-checked"
    elif failing is None:
        conds = [r for r in rows if r.threshold == cert.tolerance] or list(rows)
        worst = min(conds, key=lambda r: r.margin)
        msg = (f"verified: all {len(rows)} conditions pass the numpy re-check from the file (smallest LMI "
               f"margin {worst.margin:.3e} >= tolerance {cert.tolerance:g}, at {worst.label})")
        if not cert.verified:
            msg += f"; note: the file itself says {cert.status!r}"
    else:
        msg = f"FAILED: {failing.label}: margin {failing.margin:.3e} < {failing.threshold:g}"
    if unchecked:
        msg = (f"cannot re-check the whole file: {len(unchecked)} stated item(s) not covered by the re-check: "
               + "; ".join(unchecked) + f" (the rest: {msg})")
    return FileRecheck(bool(rows) and failing is None and not unchecked, cert.kind, lmis, tuple(rows),
                       None if failing is None else failing.label, msg, supported=not unchecked,
                       unchecked=tuple(unchecked), not_claims=tuple(not_claims))


# --- the file's arrays, checked to fit together ------------------------------------------------------
def _bad(key: str, why: str) -> CertificateFileError:
    return CertificateFileError(f"certificate file: {key}: {why}")


def _shape(key: str, arr, shape: tuple) -> np.ndarray:
    a = np.asarray(arr, dtype=float)
    if a.shape != shape:
        raise _bad(key, f"has shape {a.shape}, expected {shape}")
    return a


@dataclass(frozen=True, eq=False)
class _Data:
    """The certificate's arrays with their sizes checked (r rules, n states, m inputs, q disturbances)."""

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray | None
    w_max: np.ndarray | None
    P: np.ndarray
    K: np.ndarray

    @property
    def n(self) -> int:
        return self.A.shape[1]

    @property
    def q(self) -> int:
        return 0 if self.E is None else self.E.shape[2]

    @classmethod
    def of(cls, cert: Certificate) -> "_Data":
        ev = cert.evidence
        if ev is None:
            raise _bad("evidence", "is null")
        n, m = len(cert.state_names), len(ev.input_names)
        A = np.asarray(ev.A, dtype=float)
        if A.ndim != 3 or A.shape[1:] != (n, n) or A.shape[0] < 1:
            raise _bad("evidence/rules/A", f"has shape {A.shape}, expected (rules, {n}, {n}) for states "
                                           f"{list(cert.state_names)}")
        r = A.shape[0]
        B = _shape("evidence/rules/B", ev.B, (r, n, m))
        P = _shape("P", cert.P, (n, n))
        P = (P + P.T) / 2  # V(x) = x^T P x depends on the symmetric part only (the library stores P symmetric)
        K = np.asarray(cert.gains, dtype=float)
        if K.ndim != 3 or K.shape[1:] != (m, n) or K.shape[0] not in (1, r):
            raise _bad("gains", f"has shape {K.shape}, expected (1 or {r}, {m}, {n})")
        E = w = None
        if (ev.E is None) != (ev.w_max is None):
            raise _bad("evidence/rules", "E and w_max must be given together")
        if ev.E is not None and ev.w_max is not None:
            E = np.asarray(ev.E, dtype=float)
            if E.ndim != 3 or E.shape[:2] != (r, n):
                raise _bad("evidence/rules/E", f"has shape {E.shape}, expected ({r}, {n}, disturbances)")
            w = _shape("evidence/rules/w_max", ev.w_max, (E.shape[2],))
            if not np.all(w > 0):
                raise _bad("evidence/rules/w_max", f"{w.tolist()} must be > 0")
        if ev.lmis != "hinf" and (E is not None) != (cert.kind == "invariant-ellipsoid"):  # (hinf: E and stability)
            raise _bad("kind", f"{cert.kind!r} does not fit evidence/rules/E (a disturbance makes an "
                               "invariant-ellipsoid certificate, none a quadratic-stability one)")
        for key, names in (("evidence/state_units", ev.state_units), ("evidence/input_units", ev.input_units)):
            if len(names) != (n if "state" in key else m):
                raise _bad(key, f"has {len(names)} entries for {n if 'state' in key else m}")
        if not 1 <= ev.max_active <= r:
            raise _bad("evidence/max_active", f"{ev.max_active} is not in 1..{r}")
        bad = [list(p) for p in ev.pairs if not (0 <= p[0] < r and 0 <= p[1] < r and p[0] != p[1])]
        if bad:
            raise _bad("evidence/pairs", f"{bad} are not pairs of distinct rules 0..{r - 1}")
        for key, v in (("evidence/x0", ev.x0), ("evidence/output_row", ev.output_row),
                       ("evidence/output_bound_row", ev.output_bound_row)):
            if v is not None:
                _shape(key, v, (n,))
        arrays = {"evidence/rules/A": A, "evidence/rules/B": B, "evidence/rules/E": E, "evidence/rules/w_max": w,
                  "P": P, "gains": K, **{f"evidence/slacks/{k}": v for k, v in ev.slacks.items()}}
        for key, v in arrays.items():
            if v is not None and not np.all(np.isfinite(np.asarray(v, dtype=float))):
                raise _bad(key, "holds entries that are not finite numbers (JSON has no NaN or Infinity)")
        return cls(A, B, E, w, P, K)


def _slacks(cert: Certificate, data: _Data, rel, size: int) -> dict:
    """The stored slacks, named and sized as the relaxation needs."""
    ev = cert.evidence
    stored = {} if ev is None else ev.slacks
    names = [sp.name for sp in rel.slacks(data.A.shape[0])]
    if sorted(stored) != sorted(names):
        raise _bad("evidence/slacks", f"holds {sorted(stored)}; relaxation {rel.name} with "
                                      f"{data.A.shape[0]} rules needs {sorted(names)}")
    return {k: _shape(f"evidence/slacks/{k}", v, (size, size)) for k, v in stored.items()}


def _lmi_rows(rows, tolerance: float) -> list:
    return [RecheckRow(str(label), float(m), float(tolerance)) for label, m in rows]


def _relaxation(cert: Certificate):
    try:
        rel = get_relaxation(cert.relaxation)
    except TsfuzzyError as exc:
        raise _bad("relaxation/name", str(exc)) from None
    return rel  # the degree matters to "polya" only


# --- the PDC LMIs (formulation.py) -----------------------------------------------------------------
def _start_level(cert: Certificate, P: np.ndarray, key: str) -> float:
    """The level x^T P x <= L a bound was checked on (x0, or the ball ||x0|| <= phi; ellipsoids: >= 1)."""
    ev = cert.evidence
    x0 = None if ev is None else ev.x0
    phi = None if ev is None else ev.phi
    given = start_level(x0, phi, P)
    if given is not None:
        start = given
    elif cert.kind == "invariant-ellipsoid":
        return 1.0
    else:
        raise _bad(key, "needs evidence/x0 or evidence/phi: the level set it holds on")
    return max(1.0, start) if cert.kind == "invariant-ellipsoid" else start


def _pdc_rows(cert: Certificate, data: _Data) -> list:
    ev = cert.evidence
    if ev is None:
        raise _bad("evidence", "is null")
    rel = _relaxation(cert)
    W = None if data.w_max is None else np.sqrt(data.q) * data.w_max  # as setup_for: sum w^2/w_max^2 <= q
    setup = Setup(data.A, data.B, data.K, data.K.shape[0] == 1, tuple(ev.pairs), ev.max_active, rel, cert.degree,
                  data.E, W)
    alpha = _rate(cert)
    slacks = _slacks(cert, data, rel, data.n + data.q)
    _, _, rows = recheck(setup, data.P, data.K, slacks, alpha, cert.tolerance)
    out = _lmi_rows(rows, cert.tolerance)
    Pinv = np.linalg.inv(data.P) if out[0].passed else None  # row 0: P > 0
    if Pinv is None:
        return out
    if cert.input_bound is not None:
        level = _start_level(cert, data.P, "input_bound")
        achieved = input_reach(data.K, Pinv, level)
        req = float(cert.input_bound["requested"])
        out.append(RecheckRow(f"input bound max |u| <= {req:g} on x^T P x <= {level:.6g}",
                              1.0 - achieved / (req * (1 + _BOUND_SLACK)), 0.0))
        out.append(agreement_row("input bound: achieved max |u| on the ellipsoid", cert.input_bound["achieved"],
                                 achieved))
    if cert.output_bound is not None:
        c = ev.output_bound_row
        if c is None:
            raise _bad("evidence/output_bound_row", "is null but the certificate states an output bound")
        level = _start_level(cert, data.P, "output_bound")
        lam = float(cert.output_bound["requested"])
        achieved = float(np.sqrt(level * max(float(c @ Pinv @ c), 0.0)))
        out.append(RecheckRow(f"output bound max |{cert.output_bound['output']}| <= {lam:g} from x0",
                              1.0 - achieved / (lam * (1 + _BOUND_SLACK)), 0.0))
        out.append(agreement_row(f"output bound: achieved max |{cert.output_bound['output']}| from x0",
                                 cert.output_bound["achieved"], achieved))
    if cert.bounds is not None:
        out.append(_ellipsoid_bound_row(cert, ev.output_row, Pinv))
    if cert.region_of_attraction is not None:
        out.append(_region_level_row(cert, Pinv))
    return out + _extent_rows(cert, Pinv)


def input_reach(K: np.ndarray, Pinv: np.ndarray, level: float) -> float:
    """max_j max |u| = |K_j x| on x^T P x <= level: sqrt(level) max_j ||K_j P^-1/2||_2 (the stated "achieved")."""
    return float(np.sqrt(max(level, 0.0)) * max(np.sqrt(max(float(np.linalg.eigvalsh(Kj @ Pinv @ Kj.T).max()), 0.0))
                                                for Kj in K))


def _rate(cert: Certificate) -> float:
    if cert.kind == "invariant-ellipsoid":
        if cert.bounds is None:
            raise _bad("bounds", "is null for an invariant-ellipsoid certificate (its rate alpha is there)")
        alpha = float(cert.bounds["alpha"])
    else:
        alpha = 0.0 if cert.decay_rate is None else float(cert.decay_rate)
    if not alpha >= 0:
        raise _bad("decay_rate" if cert.kind == "quadratic-stability" else "bounds/alpha", f"{alpha} must be >= 0")
    return alpha


def _ellipsoid_bound_row(cert: Certificate, c, Pinv) -> RecheckRow:
    """The stated final bound on the output: at least sqrt(c P^-1 c^T), the largest |c x| on x^T P x <= 1."""
    outputs = (cert.bounds or {}).get("outputs", {})
    if c is None or len(outputs) != 1:
        raise _bad("bounds/outputs", f"{outputs} must state one output, with its row in evidence/output_row")
    (name, bound), = outputs.items()
    exact = float(np.sqrt(max(float(c @ Pinv @ c), 0.0)))
    return RecheckRow(f"final bound |{name}| <= {bound:.6g} on x^T P x <= 1",
                      (float(bound) * (1 + _CLAIM_SLACK) - exact) / max(exact, 1e-300), 0.0)


def _region_level_row(cert: Certificate, Pinv) -> RecheckRow:
    """The region-of-attraction level c: {x^T P x <= c} inside the region, c <= min b_k^2 / (P^-1)_kk."""
    level = float((cert.region_of_attraction or {})["level"])
    if not cert.region:
        raise _bad("region", "is null but the certificate states a region of attraction")
    names = list(cert.state_names)
    largest = np.inf
    for name, (lo, hi) in cert.region.items():
        if name not in names:
            raise _bad("region", f"names {name!r}, not a state of {names}")
        k = names.index(name)
        largest = min(largest, min(-lo, hi) ** 2 / Pinv[k, k])
    return RecheckRow(f"region of attraction x^T P x <= {level:.6g} inside the region",
                      (largest * (1 + _CLAIM_SLACK) - level) / max(abs(largest), 1e-300), 0.0)


def _extent_rows(cert: Certificate, Pinv) -> list:
    """Stated half-widths of the ellipsoids: each must be sqrt(level (P^-1)_kk), to _CLAIM_SLACK either way.

    An extent states what the set reaches (the pendulum's region of attraction reaches 37 degrees): an
    overstatement claims states the certificate does not cover, an understatement hides states it does
    cover, so both fail (one row per stated extent).
    """
    out = []
    names = list(cert.state_names)
    sets = []
    if cert.bounds is not None:
        sets.append(("the invariant ellipsoid x^T P x <= 1", 1.0, cert.bounds.get("extents") or {}))
    roa = cert.region_of_attraction
    if roa is not None:
        level = float(roa["level"])
        sets.append((f"the region of attraction x^T P x <= {level:.6g}", level, roa.get("extents") or {}))
    for what, level, ext in sets:
        for name, e in ext.items():
            if name not in names:
                raise _bad("extents", f"names {name!r}, not a state of {names}")
            k = names.index(name)
            out.append(agreement_row(f"extent |{name}| of {what}", e, np.sqrt(max(level, 0.0) * Pinv[k, k])))
    return out


# --- the saturated loop's LMIs (saturation.py) ----------------------------------------------------
def _saturated_rows(cert: Certificate, data: _Data) -> list:
    ev = cert.evidence
    if ev is None:
        raise _bad("evidence", "is null")
    rel = _relaxation(cert)
    r, n, m = data.A.shape[0], data.n, data.B.shape[2]
    sat = cert.saturation
    u_max = G = T = None
    if sat is not None:
        u_max = _shape("saturation/u_max", sat["u_max"], (m,))
        G = _shape("saturation/auxiliary_gains", sat["auxiliary_gains"], data.K.shape)
        T = np.diag(_shape("saturation/T", sat["T"], (m,)))
        if not (np.all(u_max > 0) and np.all(np.diag(T) > 0)):
            raise _bad("saturation", "u_max and T must be > 0")
    roa = cert.region_of_attraction
    if roa is None:
        raise _bad("region_of_attraction", "is null for a saturated-loop certificate (its level is there)")
    level = max(float(roa["level"]), float(sat["level"]) if sat is not None else 0.0)
    sc = cert.scaling
    if sc is None:
        raise _bad("scaling", "is null; the saturated re-check uses the solve's congruence")
    d, su = _shape("scaling/state", sc["state"], (n,)), _shape("scaling/input", sc["input"], (m,))
    if not (np.all(d > 0) and np.all(su > 0)):
        raise _bad("scaling", "state and input factors must be > 0")
    beta = None if ev.beta is None else _shape("evidence/beta", ev.beta, (data.q,))
    if (beta is None) != (data.E is None):
        raise _bad("evidence/beta", "the S-procedure multipliers go with a disturbance, and only then")
    for k, b in ev.box:
        if not (0 <= k < n and b > 0):
            raise _bad("evidence/box", f"[{k}, {b}] needs a state index 0..{n - 1} and a half-width > 0")
    alpha = _rate(cert)
    prob = dict(A=data.A, B=data.B, E=data.E, w_max=data.w_max, r=r, pairs=tuple(ev.pairs), max_active=ev.max_active,
                degree=cert.degree, relaxation=rel, u_max=u_max, box=list(ev.box), scaling=Scaling(d, su),
                a=(lambda al: al) if data.E is not None else (lambda al: 2.0 * al))
    slacks = _slacks(cert, data, rel, n + (m if sat is not None else 0) + data.q)
    sol = SaturatedSolution(alpha, data.P, data.K, G, T, beta, slacks, None)
    _, _, rows = recheck_saturated(prob, sol, level, cert.tolerance)
    out = [RecheckRow(str(lab), float(mg), 4 * data.q * _EPS if lab.startswith("sum beta") else cert.tolerance)
           for lab, mg in rows]
    if beta is not None:
        out.append(RecheckRow("beta >= 0 (S-procedure multipliers)", float(beta.min()), 0.0))
    if not out[0].passed:  # P > 0
        return out
    return out + _saturated_claims(cert, data, level, d)


def _saturated_claims(cert: Certificate, data: _Data, level: float, d: np.ndarray) -> list:
    """The saturated certificate's bounds: output (an LMI), gain bound, x0 inside, level >= 1, linear level."""
    ev = cert.evidence
    out = []
    Pinv = np.linalg.inv(data.P)
    if cert.bounds is not None and ev is not None:
        out.append(RecheckRow("region of attraction level >= 1 (it holds the invariant ellipsoid)", level - 1.0, 0.0))
        outputs = cert.bounds.get("outputs", {})
        c = ev.output_row
        if c is None or len(outputs) != 1:
            raise _bad("bounds/outputs", f"{outputs} must state one output, with its row in evidence/output_row")
        (name, bound), = outputs.items()
        label, margin = output_bound_condition(data.P, c, float(bound), name, d)  # [[b^2, c], [c^T, P]] >= 0
        out.append(RecheckRow(label, margin, cert.tolerance))
    if cert.gain_bound is not None:
        kappa = float(cert.gain_bound["requested"])
        achieved = max(float(np.linalg.norm(Kj, 2)) for Kj in data.K)
        out.append(RecheckRow(f"||K_j||_2 <= gain_bound {kappa:g}", (kappa - achieved * (1 + 1e-10)) / kappa, 0.0))
        out.append(agreement_row("gain bound: achieved max_j ||K_j||_2", cert.gain_bound["achieved"], achieved))
    if ev is not None and ev.x0 is not None:
        v = float(ev.x0 @ data.P @ ev.x0)
        out.append(RecheckRow("x0 inside the region of attraction", 1.0 - v / (level * (1 - 1e-9)), 0.0))
    sat = cert.saturation
    if sat is not None and np.any(data.K):
        u = np.asarray(sat["u_max"], dtype=float)
        lin = min(u[l] ** 2 / float(data.K[j, l] @ Pinv @ data.K[j, l]) for j in range(data.K.shape[0])
                  for l in range(data.K.shape[1]) if np.any(data.K[j, l]))
        out.append(RecheckRow("stated linear region (no input saturates)",
                              (lin * (1 + _CLAIM_SLACK) - float(sat["linear_level"])) / lin, 0.0))
    return out + _extent_rows(cert, Pinv)
