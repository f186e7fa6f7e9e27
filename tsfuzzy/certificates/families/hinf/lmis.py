"""The L2-gain conditions (the bounded real lemma of the PDC loop) and their numpy re-check.

See :mod:`.hinf` for the mathematics and references; this module holds the
solution record, the check of the performance output z = C x + D u, the
blocks of each condition, :func:`recheck_hinf` (the independent re-check in
the user's coordinates) and :func:`file_rows` (the same from a file).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...._validation import check_finite_array
from ....exceptions import ParameterError, ShapeError
from ...core.verify import check_negative, definiteness_margin, project_psd, rounding_error

__all__ = ["HinfSolution", "check_performance", "recheck_hinf", "file_rows"]

#: (the search, and its constants DELTAS, POLISH_POINTS and X_MAX, are in :mod:`.build`)



@dataclass(frozen=True, eq=False)
class HinfSolution:
    """A solved point in user coordinates: gamma, P, the gains K_j, the slacks (analysis form), t."""

    gamma: float
    P: np.ndarray
    K: np.ndarray
    slacks: dict
    t: float | None


def check_performance(ts, hinf) -> tuple[np.ndarray, np.ndarray]:
    """The performance output z = C x + D u of ``hinf=(C, D)`` as (C (p, n), D (p, m)); the library's errors.

    Parameters
    ----------
    ts : TSModel
        Must have a disturbance input (``ts.E``).
    hinf : tuple
        ``(C, D)``: C a (p, n) array, an (n,) row, or a state name (z = that
        state); D a (p, m) array or None (D = 0).

    Returns
    -------
    (C, D) : tuple of ndarray

    Raises
    ------
    ParameterError
        ``hinf`` is not a pair, or the model has no disturbance input.
    ShapeError
        C or D of the wrong shape, NaN or inf, or an unknown state name.
    """
    n, m = ts.n_states, ts.n_inputs
    if not isinstance(hinf, (tuple, list)) or len(hinf) != 2:
        raise ParameterError(f"hinf must be a pair (C, D) with z = C x + D u (C a (p, {n}) array or a state "
                             f"name, D a (p, {m}) array or None), got {hinf!r}")
    if ts.E is None:
        raise ParameterError("hinf needs the disturbance input of the model: w enters as E_i w, and this model has "
                             "no E; build it with TSModel.from_matrices(..., E=E, w_max=w_max) (E (n, q) or "
                             "(rules, n, q); w_max any positive bound, which the L2 gain does not use)")
    C, D = hinf
    if isinstance(C, str):
        if C not in ts.state_names:
            raise ShapeError(f"hinf C={C!r} is not a state; states are {list(ts.state_names)}")
        row = np.zeros((1, n))
        row[0, ts.state_names.index(C)] = 1.0
        C = row
    Cm = check_finite_array("hinf C", C)
    if Cm.ndim == 1:
        Cm = Cm[None, :]
    if Cm.ndim != 2 or Cm.shape[1] != n or Cm.shape[0] == 0:
        raise ShapeError(f"hinf C must have shape (p, {n}) (one row per performance output) or be a state name, "
                         f"found shape {np.shape(C)}")
    p = Cm.shape[0]
    if D is None:
        return Cm, np.zeros((p, m))
    Dm = check_finite_array("hinf D", D)
    if Dm.ndim == 1 and p == 1:
        Dm = Dm[None, :]
    if Dm.shape != (p, m):
        raise ShapeError(f"hinf D must have shape ({p}, {m}) (outputs x inputs) or be None, found {np.shape(D)}")
    return Cm, Dm


# --- the numpy re-check, user coordinates, analysis form ----------------------------------------------
def _blocks(prob: dict, P, K, gamma: float, mag: bool = False):
    """U_ij of the module notes in numpy (``mag``: entrywise magnitudes of its terms, for the rounding bound)."""
    A, B, E, C, D = prob["A"], prob["B"], prob["E"], prob["C"], prob["D"]
    q, p = prob["q"], prob["p"]
    ab = np.abs if mag else (lambda v: v)

    def U(i, j):
        Kj = K[0 if K.shape[0] == 1 else j]
        G = ab(A[i]) + ab(B[i]) @ ab(Kj) if mag else A[i] - B[i] @ Kj
        Z = ab(C) + ab(D) @ ab(Kj) if mag else C - D @ Kj
        PG = ab(P) @ G
        PE = ab(P) @ ab(E[i])
        g = gamma if mag else -gamma
        M = np.block([[PG + PG.T, PE, Z.T], [PE.T, g * np.eye(q), np.zeros((q, p))],
                      [Z, np.zeros((p, q)), g * np.eye(p)]])
        return (M + M.T) / 2

    return U


def recheck_hinf(prob: dict, sol: HinfSolution, tolerance: float, state_scale=None):
    """Every LMI rebuilt from (A_i, B_i, E_i, C, D, K_j, P, gamma, slacks) in numpy: (passed, worst, rows).

    ``state_scale``: the positive diagonal congruence tried besides each matrix's own (the solve's scaling).
    """
    rel = prob["relaxation"]
    slacks = {k: v.copy() for k, v in sol.slacks.items()}
    for spec in rel.slacks(prob["r"]):
        if spec.psd:
            slacks[spec.name] = project_psd(slacks[spec.name])

    def conds(mag: bool, sign: float = 1.0):
        U = _blocks(prob, np.abs(sol.P) if mag else sol.P, sol.K, sol.gamma, mag=mag)
        S = {k: (sign * np.abs(v) if mag else v) for k, v in slacks.items()}
        return rel.conditions(U, S, prob["r"], prob["pairs"], prob["max_active"], prob["degree"], np.block)

    main = conds(False)
    mags = [np.maximum(np.abs(a), np.abs(b)) for (_, a), (_, b) in zip(conds(True, 1.0), conds(True, -1.0))]
    errors = [rounding_error(M) for M in mags]
    d = np.ones(prob["n"]) if state_scale is None else np.asarray(state_scale, dtype=float)
    t = np.concatenate([d, np.ones(prob["q"] + prob["p"])])
    ok, worst, rows = check_negative(main, tolerance, congruence=t, errors=errors)
    pm = definiteness_margin(sol.P, d, rounding_error(sol.P))
    ok = bool(ok and pm >= tolerance and sol.gamma > 0)
    return ok, float(min(worst, pm)), [("P > 0", pm)] + list(rows)


def file_rows(cert, data) -> list:
    """The re-check of a certificate file's L2-gain LMIs (:func:`tsfuzzy.certificates.recheck_file`).

    Rebuilds every LMI from the file alone (the rules and slacks of its
    evidence, P, the gains, and ``bounds``: the claimed gamma, C, D) and
    returns one :class:`~tsfuzzy.certificates.certificate_file.RecheckRow` per
    condition; ``data`` holds the arrays the caller has checked to fit.
    """
    from ....exceptions import CertificateFileError, TsfuzzyError
    from ....lmi.relaxations import get_relaxation
    from ...core.file_data import RecheckRow

    def bad(key: str, why: str) -> CertificateFileError:
        return CertificateFileError(f"certificate file: {key}: {why}")

    ev, b = cert.evidence, cert.bounds or {}
    if "l2_gain" not in b or data.E is None:
        raise bad("bounds", "an hinf certificate states l2_gain, C and D, and its evidence holds the rules' E")
    n, m, r, q = data.A.shape[1], data.B.shape[2], data.A.shape[0], data.E.shape[2]
    C, D = np.asarray(b["C"], dtype=float), np.asarray(b["D"], dtype=float)
    if C.ndim != 2 or C.shape[1] != n or C.shape[0] == 0:
        raise bad("bounds/C", f"has shape {C.shape}, expected (outputs, {n})")
    if D.shape != (C.shape[0], m):
        raise bad("bounds/D", f"has shape {D.shape}, expected ({C.shape[0]}, {m})")
    gamma = float(b["l2_gain"])
    if not gamma > 0:
        raise bad("bounds/l2_gain", f"{gamma} must be > 0")
    try:
        rel = get_relaxation(cert.relaxation)
    except TsfuzzyError as exc:
        raise bad("relaxation/name", str(exc)) from None
    size = n + q + C.shape[0]
    names = sorted(sp.name for sp in rel.slacks(r))
    if sorted(ev.slacks) != names:
        raise bad("evidence/slacks", f"holds {sorted(ev.slacks)}; relaxation {rel.name} with {r} rules needs {names}")
    slacks = {k: np.asarray(v, dtype=float) for k, v in ev.slacks.items()}
    if any(v.shape != (size, size) for v in slacks.values()):
        raise bad("evidence/slacks", f"every slack must be ({size}, {size}) (states + disturbances + outputs)")
    prob = dict(A=data.A, B=data.B, E=data.E, C=C, D=D, n=n, q=q, p=C.shape[0], r=r, pairs=tuple(ev.pairs),
                max_active=ev.max_active, degree=cert.degree, relaxation=rel)
    d = (cert.scaling or {}).get("state")
    d = np.asarray(d, dtype=float) if d is not None and np.shape(d) == (n,) and np.all(np.asarray(d) > 0) else None
    _, _, rows = recheck_hinf(prob, HinfSolution(gamma, data.P, data.K, slacks, None), cert.tolerance, d)
    return [RecheckRow(str(label), float(mg), float(cert.tolerance)) for label, mg in rows]


# --- the certificate ----------------------------------------------------------------------------------
