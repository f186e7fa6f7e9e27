"""The saturated loop's conditions and their numpy re-check (the LMIs :mod:`.build` poses for the solver).

See :mod:`.saturation` for the conditions' mathematics and references; this
module holds the solution record, the checks of the actuator limit and the
gain bound, and :func:`recheck_saturated`, the independent re-check of a
solved point in the user's coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...._validation import check_real
from ....exceptions import ParameterError
from ...core.verify import EPS, check_negative, definiteness_margin, project_psd, rounding_error

__all__ = ["SATURATION_MAX", "check_saturation", "check_gain_bound", "SaturatedSolution", "recheck_saturated"]


#: The largest actuator limit taken: the saturated LMIs hold u_max^2 next to O(1) entries, and beyond this its
#: square (1e200) leaves no room for the products the solver forms (1e300 squared overflows to inf).
SATURATION_MAX = 1e100


def check_saturation(ts, value):
    """u_max as an (m,) array of positive finite limits, or ParameterError naming it.

    Refused besides non-numbers: a nested list (``[[100]]``: one number, or a flat list of one limit per
    input), and limits above :data:`SATURATION_MAX`, which no actuator reaches and the LMIs cannot hold.
    """
    if value is None:
        return None
    m = ts.n_inputs
    if np.ndim(value) > 1:
        raise ParameterError(f"saturation={value!r} is a nested list: give one positive limit for every input, "
                             f"or a flat list of one limit per input ({m} input(s) here), e.g. saturation=100.0")
    arr = np.asarray(value, dtype=object).reshape(-1)
    try:
        u = np.array([check_real("saturation", v, minimum=0.0, strict_minimum=True) for v in arr])
    except ParameterError:
        raise ParameterError(f"saturation={value!r} must be a positive finite number (volts, one per input, "
                             f"{m} input(s) here)") from None
    if np.any(u > SATURATION_MAX):
        raise ParameterError(f"saturation={value!r} is larger than {SATURATION_MAX:g}: the saturated LMIs hold "
                             "u_max^2 beside entries of order 1, which no float resolves at this size; a limit "
                             "this large never acts, so leave saturation out (None) for the unsaturated "
                             "certificate, or give the limit in units where it is a moderate number")
    if u.size == 1:
        u = np.full(m, u[0])
    if u.size != m:
        raise ParameterError(f"saturation={value!r} gives {u.size} limits; this model has {m} input(s) "
                             f"{ts.input_names}: give one positive limit, or one per input")
    dead = [ts.input_names[l] for l in range(m) if not np.any(ts.Bs[:, :, l])]
    if dead:
        raise ParameterError(f"saturation={value!r} limits input(s) {dead} that do not exist in this model "
                             "(their B columns are zero in every rule, e.g. a closed-loop model): nothing to "
                             "saturate")
    return u


def check_gain_bound(value):
    if value is None:
        return None
    try:
        return check_real("gain_bound", value, minimum=0.0, strict_minimum=True)
    except ParameterError:
        raise ParameterError(f"gain_bound={value!r} must be a positive finite number (the largest "
                             "||K_j||_2 allowed, in the user's units)") from None


@dataclass(frozen=True, eq=False)
class SaturatedSolution:
    """A solved point in user coordinates: P, K_j, G_j (auxiliary gains), T (diagonal), beta, slacks."""

    alpha: float
    P: np.ndarray
    K: np.ndarray
    G: np.ndarray | None
    T: np.ndarray | None
    beta: np.ndarray | None
    slacks: dict
    t: float | None


# --- the analysis-form blocks in user coordinates (and their magnitudes, for the rounding bound) --------
def _blocks(P, A, B, K, G, Td, E, bw, a, mag=False):
    m = B.shape[2]
    q = 0 if E is None else E.shape[2]
    ab = np.abs if mag else (lambda v: v)
    sg = 1.0 if mag else -1.0

    def U(i, j):
        jj = 0 if K.shape[0] == 1 else j
        Gcl = A[i] + sg * B[i] @ K[jj] if not mag else ab(A[i]) + ab(B[i]) @ ab(K[jj])
        PG = ab(P) @ Gcl
        top = PG + PG.T + a * ab(P)
        rows = [[top]]
        if Td is not None:
            off = sg * ab(P) @ ab(B[i]) + sg * ab(G[jj]).T @ ab(Td) if mag else -P @ B[i] - G[jj].T @ Td
            rows = [[top, off], [off.T, (2.0 if mag else -2.0) * ab(Td)]]
        if q:
            PE = ab(P) @ ab(E[i])
            for row in rows[1:]:
                row.append(np.zeros((m, q)))
            rows[0].append(PE)
            rows.append([PE.T] + ([np.zeros((q, m))] if Td is not None else []) + [np.diag(bw) * (1 if mag else -1)])
        M = np.block(rows)
        return (M + M.T) / 2

    return U


def _region_rows(P, K, G, u_max, level, lo_region, mag=False):
    """[[P, k^T], [k, u0^2 / c]] >= 0 for every k = (K_j - G_j)_l, and [[P, e_k], [e_k^T, b_k^2 / c]] >= 0."""
    out = []
    n = P.shape[0]
    if G is not None:
        for j in range(K.shape[0]):
            for l in range(K.shape[1]):
                k = (K[j, l] - G[j, l]) if not mag else np.abs(K[j, l]) + np.abs(G[j, l])
                M = np.block([[np.abs(P) if mag else P, k[:, None]], [k[None, :], np.array([[u_max[l] ** 2 / level]])]])
                out.append((f"E(P, c) in |((K_{j + 1} - G_{j + 1}) x)_{l + 1}| <= u_max", M,
                            np.concatenate([np.ones(n), [1.0 / u_max[l]]])))
    for k, b in lo_region:
        e = np.zeros(n)
        e[k] = 1.0
        M = np.block([[np.abs(P) if mag else P, e[:, None]], [e[None, :], np.array([[b ** 2 / level]])]])
        out.append((f"E(P, c) in the region (state {k + 1})", M, np.concatenate([np.ones(n), [1.0 / b]])))
    return out


def recheck_saturated(prob, sol: SaturatedSolution, level: float, tolerance: float):
    """Every LMI in numpy, user coordinates, analysis form; (passed, worst, rows)."""
    rel = prob["relaxation"]
    P, K, G, Td = sol.P, sol.K, sol.G, sol.T
    E, bw = prob["E"], None if sol.beta is None else sol.beta / prob["w_max"] ** 2
    slacks = {k: v.copy() for k, v in sol.slacks.items()}
    for spec in rel.slacks(prob["r"]):
        if spec.psd:
            slacks[spec.name] = project_psd(slacks[spec.name])

    def conds(mag, sign=1.0):
        U = _blocks(np.abs(P) if mag else P, prob["A"], prob["B"], K, G, Td, E, bw, prob["a"](sol.alpha), mag=mag)
        S = {k: (sign * np.abs(v) if mag else v) for k, v in slacks.items()}
        return rel.conditions(U, S, prob["r"], prob["pairs"], prob["max_active"], prob["degree"], np.block)

    main = conds(False)
    mags = [np.maximum(np.abs(a), np.abs(b)) for (_, a), (_, b) in zip(conds(True, 1.0), conds(True, -1.0))]
    errors = [rounding_error(M) for M in mags]
    # the congruence of the solve's own scaling (x = D x~, psi = Su psi~, w = diag(w_max) w~): any positive
    # diagonal congruence preserves definiteness, and this one equilibrates what the solver saw
    d, su = prob["scaling"].state, prob["scaling"].input
    t = np.concatenate([d] + ([su] if Td is not None else []) + ([prob["w_max"]] if E is not None else []))
    ok, worst, rows = check_negative(main, tolerance, congruence=t, errors=errors)
    pm = definiteness_margin(P, d, rounding_error(P))
    rows = [("P > 0", pm)] + list(rows)
    ok = ok and pm >= tolerance
    worst = min(worst, pm)
    reg = _region_rows(P, K, G, prob["u_max"], level, prob["box"])
    regm = _region_rows(P, K, G, prob["u_max"], level, prob["box"], mag=True)
    for (lab, M, tt), (_, Mm, _) in zip(reg, regm):
        tt = np.concatenate([d, tt[-1:]])  # [[P, k^T], [k, u0^2 / c]]: x = D x~, the last row by 1 / u0
        mg = definiteness_margin(M, tt, rounding_error(Mm))
        rows.append((lab, mg))
        ok = ok and mg >= tolerance
        worst = min(worst, mg)
    if sol.beta is not None:
        slackb = sol.alpha - float(np.sum(sol.beta))
        ok = ok and bool(np.all(sol.beta >= 0)) and slackb >= 4 * len(sol.beta) * EPS * sol.alpha
        rows.append(("sum beta <= alpha (S-procedure)", slackb / max(sol.alpha, 1e-300)))
    return ok, worst, rows


def _largest_level(P, K, G, u_max, box):
    """The largest c with E(P, c) inside S (and the region): min u0^2 / (k P^-1 k^T), b^2 / P^-1_kk."""
    Pinv = np.linalg.inv(P)
    c = np.inf
    if G is not None:
        for j in range(K.shape[0]):
            for l in range(K.shape[1]):
                k = K[j, l] - G[j, l]
                den = float(k @ Pinv @ k)
                c = min(c, u_max[l] ** 2 / den if den > 0 else np.inf)
    for k, b in box:
        c = min(c, b ** 2 / Pinv[k, k])
    return c


def _linear_level(P, K, u_max):
    Pinv = np.linalg.inv(P)
    return float(min(u_max[l] ** 2 / float(K[j, l] @ Pinv @ K[j, l]) for j in range(K.shape[0])
                     for l in range(K.shape[1]) if np.any(K[j, l])) if np.any(K) else np.inf)
