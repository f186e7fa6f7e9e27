"""Reading a certificate file for its re-check: the rows, the arrays checked to fit, the claims every family shares.

A family's ``file_rows(cert, data)`` (:class:`~tsfuzzy.certificates.core.family.Family`)
rebuilds its LMIs from the file with these pieces: :class:`FileData` (the
rules, P and the gains, their sizes checked against each other), the
stored slacks named and sized as the relaxation needs, and the rows of the
claims more than one family states (the region-of-attraction level, the
extents of a set, the input reach, the ellipsoid's final bound). Every row
is a :class:`RecheckRow`: a margin that must reach its threshold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...exceptions import CertificateFileError, TsfuzzyError
from ...lmi.relaxations import get_relaxation
from ...lmi.scaling import Scaling
from .certificate import Certificate
from .common import start_level

__all__ = ["RecheckRow", "Uncovered", "FileRecheck", "FileData", "agreement_row", "finish", "bad", "shaped", "matrix",
           "stored_slacks", "lmi_rows", "relaxation_of", "level_of", "input_reach", "input_bound_rows", "region_input_bound_rows", "rate_of",
           "ellipsoid_bound_row", "region_level_row", "extent_rows", "region_rows", "with_region_rows", "scaling_of",
           "BOUND_SLACK", "CLAIM_SLACK"]

#: relative slack of the bounds the library itself allows (the PDC and saturated searches)
BOUND_SLACK = 1e-6
#: relative slack of a claim recomputed from P (extents, levels, ellipsoid bounds, achieved values)
CLAIM_SLACK = 1e-9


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
class Uncovered:
    """A stated item a family's ``file_rows`` cannot redo from the file, and why (among its rows: the re-check
    is then unsupported, ``tsfuzzy verify`` exits 2 naming it, never 0)."""

    item: str


@dataclass(frozen=True)
class FileRecheck:
    """The outcome of :func:`~tsfuzzy.certificates.recheck_file`.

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


def agreement_row(label: str, stated: float, exact: float, slack: float = CLAIM_SLACK) -> RecheckRow:
    """A stated value that must equal the one recomputed from the file, to ``slack`` relative, either way.

    For values, not bounds: an extent (what a set reaches), an achieved max |u|, a rate or level copied
    from a nested certificate. Passes iff |stated - exact| <= slack max(|exact|, 1e-300).
    """
    stated, exact = float(stated), float(exact)
    gap = abs(stated - exact) / max(abs(exact), 1e-300) if np.isfinite(stated) and np.isfinite(exact) else np.inf
    if stated == exact:
        gap = 0.0
    return RecheckRow(f"{label}: stated {stated:.9g}, recomputed {exact:.9g}", slack - gap, 0.0)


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
def bad(key: str, why: str) -> CertificateFileError:
    return CertificateFileError(f"certificate file: {key}: {why}")


def shaped(key: str, arr, shape: tuple) -> np.ndarray:
    a = np.asarray(arr, dtype=float)
    if a.shape != shape:
        raise bad(key, f"has shape {a.shape}, expected {shape}")
    return a


@dataclass(frozen=True, eq=False)
class FileData:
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
    def of(cls, cert: Certificate) -> "FileData":
        ev = cert.evidence
        if ev is None:
            raise bad("evidence", "is null")
        n, m = len(cert.state_names), len(ev.input_names)
        A = np.asarray(ev.A, dtype=float)
        if A.ndim != 3 or A.shape[1:] != (n, n) or A.shape[0] < 1:
            raise bad("evidence/rules/A", f"has shape {A.shape}, expected (rules, {n}, {n}) for states "
                                           f"{list(cert.state_names)}")
        r = A.shape[0]
        B = shaped("evidence/rules/B", ev.B, (r, n, m))
        P = shaped("P", cert.P, (n, n))
        P = (P + P.T) / 2  # V(x) = x^T P x depends on the symmetric part only (the library stores P symmetric)
        K = np.asarray(cert.gains, dtype=float)
        if K.ndim != 3 or K.shape[1:] != (m, n) or K.shape[0] not in (1, r):
            raise bad("gains", f"has shape {K.shape}, expected (1 or {r}, {m}, {n})")
        E = w = None
        if (ev.E is None) != (ev.w_max is None):
            raise bad("evidence/rules", "E and w_max must be given together")
        if ev.E is not None and ev.w_max is not None:
            E = np.asarray(ev.E, dtype=float)
            if E.ndim != 3 or E.shape[:2] != (r, n):
                raise bad("evidence/rules/E", f"has shape {E.shape}, expected ({r}, {n}, disturbances)")
            w = shaped("evidence/rules/w_max", ev.w_max, (E.shape[2],))
            if not np.all(w > 0):
                raise bad("evidence/rules/w_max", f"{w.tolist()} must be > 0")
        if ev.lmis != "hinf" and (E is not None) != (cert.kind == "invariant-ellipsoid"):  # (hinf: E and stability)
            raise bad("kind", f"{cert.kind!r} does not fit evidence/rules/E (a disturbance makes an "
                               "invariant-ellipsoid certificate, none a quadratic-stability one)")
        for key, names in (("evidence/state_units", ev.state_units), ("evidence/input_units", ev.input_units)):
            if len(names) != (n if "state" in key else m):
                raise bad(key, f"has {len(names)} entries for {n if 'state' in key else m}")
        if not 1 <= ev.max_active <= r:
            raise bad("evidence/max_active", f"{ev.max_active} is not in 1..{r}")
        wrong = [list(p) for p in ev.pairs if not (0 <= p[0] < r and 0 <= p[1] < r and p[0] != p[1])]
        if wrong:
            raise bad("evidence/pairs", f"{wrong} are not pairs of distinct rules 0..{r - 1}")
        for key, v in (("evidence/x0", ev.x0), ("evidence/output_row", ev.output_row),
                       ("evidence/output_bound_row", ev.output_bound_row)):
            if v is not None:
                shaped(key, v, (n,))
        arrays = {"evidence/rules/A": A, "evidence/rules/B": B, "evidence/rules/E": E, "evidence/rules/w_max": w,
                  "P": P, "gains": K, **{f"evidence/slacks/{k}": v for k, v in ev.slacks.items()}}
        for key, v in arrays.items():
            if v is not None and not np.all(np.isfinite(np.asarray(v, dtype=float))):
                raise bad(key, "holds entries that are not finite numbers (JSON has no NaN or Infinity)")
        return cls(A, B, E, w, P, K)


def stored_slacks(cert: Certificate, data: FileData, rel, size: int) -> dict:
    """The stored slacks, named and sized as the relaxation needs."""
    ev = cert.evidence
    stored = {} if ev is None else ev.slacks
    names = [sp.name for sp in rel.slacks(data.A.shape[0])]
    if sorted(stored) != sorted(names):
        raise bad("evidence/slacks", f"holds {sorted(stored)}; relaxation {rel.name} with "
                                      f"{data.A.shape[0]} rules needs {sorted(names)}")
    return {k: shaped(f"evidence/slacks/{k}", v, (size, size)) for k, v in stored.items()}


def lmi_rows(rows, tolerance: float) -> list:
    return [RecheckRow(str(label), float(m), float(tolerance)) for label, m in rows]


def relaxation_of(cert: Certificate):
    try:
        rel = get_relaxation(cert.relaxation)
    except TsfuzzyError as exc:
        raise bad("relaxation/name", str(exc)) from None
    return rel  # the degree matters to "polya" only


# --- the PDC LMIs (formulation.py) -----------------------------------------------------------------
def level_of(cert: Certificate, P: np.ndarray, key: str) -> float:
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
        raise bad(key, "needs evidence/x0 or evidence/phi: the level set it holds on")
    return max(1.0, start) if cert.kind == "invariant-ellipsoid" else start


def input_reach(K: np.ndarray, Pinv: np.ndarray, level: float) -> float:
    """max_j max |u| = |K_j x| on x^T P x <= level: sqrt(level) max_j ||K_j P^-1/2||_2 (the stated "achieved")."""
    return float(np.sqrt(max(level, 0.0)) * max(np.sqrt(max(float(np.linalg.eigvalsh(Kj @ Pinv @ Kj.T).max()), 0.0))
                                                for Kj in K))


def input_bound_rows(cert: Certificate, K: np.ndarray, Pinv: np.ndarray, level: float, where: str) -> list:
    """The stated input bound: max |u| = |K_j x| on the set ``where`` (level ``level``) within the requested
    bound, and the stated achieved value that maximum (both recomputed from P)."""
    bound = cert.input_bound
    if bound is None:
        raise bad("input_bound", "is null: no input bound to re-check")
    achieved = input_reach(K, Pinv, level)
    req = float(bound["requested"])
    if not (np.isfinite(req) and req > 0):
        raise bad("input_bound/requested", f"{req!r} must be a number > 0 (a bound |u| <= requested)")
    return [RecheckRow(f"input bound max |u| <= {req:g} on {where} <= {level:.6g}",
                       1.0 - achieved / (req * (1 + BOUND_SLACK)), 0.0),
            agreement_row("input bound: achieved max |u| on the ellipsoid", bound["achieved"], achieved)]


def region_input_bound_rows(cert: Certificate, data: "FileData", var: str = "x") -> list:
    """:func:`input_bound_rows` of a family whose input bound holds on its region of attraction
    ``var^T P var <= level`` (none stated: no rows; a bound without a region: the file is refused)."""
    if cert.input_bound is None:
        return []
    roa = cert.region_of_attraction
    if not roa:
        raise bad("input_bound", f"a {cert.family} input bound holds on the region of attraction; none is stated")
    return input_bound_rows(cert, data.K, np.linalg.inv(data.P), float(roa["level"]), f"{var}^T P {var}")


def rate_of(cert: Certificate) -> float:
    if cert.kind == "invariant-ellipsoid":
        if cert.bounds is None:
            raise bad("bounds", "is null for an invariant-ellipsoid certificate (its rate alpha is there)")
        alpha = float(cert.bounds["alpha"])
    else:
        alpha = 0.0 if cert.decay_rate is None else float(cert.decay_rate)
    if not (np.isfinite(alpha) and alpha >= 0):
        raise bad("bounds/alpha" if cert.kind == "invariant-ellipsoid" else "decay_rate",
                  f"{alpha} must be a number >= 0")
    return alpha


def ellipsoid_bound_row(cert: Certificate, c, Pinv) -> RecheckRow:
    """The stated final bound on the output: at least sqrt(c P^-1 c^T), the largest |c x| on x^T P x <= 1."""
    outputs = (cert.bounds or {}).get("outputs", {})
    if c is None or len(outputs) != 1:
        raise bad("bounds/outputs", f"{outputs} must state one output, with its row in evidence/output_row")
    (name, bound), = outputs.items()
    exact = float(np.sqrt(max(float(c @ Pinv @ c), 0.0)))
    return RecheckRow(f"final bound |{name}| <= {bound:.6g} on x^T P x <= 1",
                      (float(bound) * (1 + CLAIM_SLACK) - exact) / max(exact, 1e-300), 0.0)


def region_level_row(cert: Certificate, Pinv) -> RecheckRow:
    """The region-of-attraction level c: {x^T P x <= c} inside the region, c <= min b_k^2 / (P^-1)_kk."""
    level = float((cert.region_of_attraction or {})["level"])
    if not cert.region:
        raise bad("region", "is null but the certificate states a region of attraction")
    names = list(cert.state_names)
    largest = np.inf
    for name, (lo, hi) in cert.region.items():
        if name not in names:
            raise bad("region", f"names {name!r}, not a state of {names}")
        k = names.index(name)
        largest = min(largest, min(-lo, hi) ** 2 / Pinv[k, k])
    return RecheckRow(f"region of attraction x^T P x <= {level:.6g} inside the region",
                      (largest * (1 + CLAIM_SLACK) - level) / max(abs(largest), 1e-300), 0.0)


def extent_rows(cert: Certificate, Pinv) -> list:
    """Stated half-widths of the ellipsoids: each must be sqrt(level (P^-1)_kk), to CLAIM_SLACK either way.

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
                raise bad("extents", f"names {name!r}, not a state of {names}")
            k = names.index(name)
            out.append(agreement_row(f"extent |{name}| of {what}", e, np.sqrt(max(level, 0.0) * Pinv[k, k])))
    return out




def matrix(key: str, value, shape: tuple) -> np.ndarray:
    """A stored array of the given shape with finite entries (CertificateFileError naming ``key`` if not)."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise bad(key, "is not a rectangular array of numbers") from None
    if a.shape != shape:
        raise bad(key, f"has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        raise bad(key, "holds entries that are not finite numbers")
    return a


def scaling_of(cert: Certificate, n: int, m: int) -> Scaling:
    """The solve's congruence (positive diagonal) from the file, else the identity; it never changes a verdict
    of definiteness, only how surely a graded matrix is resolved."""
    sc = cert.scaling or {}
    d, s = np.asarray(sc.get("state", np.ones(n)), dtype=float), np.asarray(sc.get("input", np.ones(m)), dtype=float)
    if d.shape != (n,) or s.shape != (m,) or not (np.all(d > 0) and np.all(s > 0)):
        raise bad("scaling", f"state and input factors must be positive vectors of sizes {n} and {m}")
    return Scaling(d, s, str(sc.get("method", "identity")))


def with_region_rows(file_rows):
    """A family's ``file_rows`` followed by :func:`region_rows` (for families whose LMIs do not state the region)."""
    def rows(cert: Certificate, data: FileData) -> list:
        return region_rows(cert, data, file_rows(cert, data))

    return rows


def region_rows(cert: Certificate, data: FileData, rows: list) -> list:
    """``rows`` and, when P > 0 passed (row 0) and a region of attraction is stated, its level and extents."""
    rows = list(rows)
    if rows and rows[0].passed and cert.region_of_attraction is not None:
        Pinv = np.linalg.inv(data.P)
        rows.append(region_level_row(cert, Pinv))
        rows += extent_rows(cert, Pinv)
    return rows
