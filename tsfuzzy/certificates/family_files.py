"""The re-check from a certificate file of the guaranteed-cost and discrete-time families.

As :func:`tsfuzzy.certificates.families.hinf.hinf.file_rows` does for the L2 gain, each
function here rebuilds every LMI of its family from the file alone (the
rules and slacks of its evidence, P, the gains, and the claims of
``bounds``) with the same numpy test the library's own re-check uses, and
returns one :class:`~tsfuzzy.certificates.certificate_file.RecheckRow` per
condition, then one per claim recomputed from P:

``"cost"`` (:mod:`.cost`)
    U_ij = [[He(P (A_i - B_i K_j)) + Q, K_j^T R], [R K_j, -R]] in the
    relaxation the file names (:func:`.cost_build.recheck_cost`), P > 0, and
    the stated bound: x0^T P x0, trace(P) or lambda_max(P) recomputed from P
    (rounded up) must not exceed it; the objective and x0 must agree.
``"discrete"`` (:mod:`.discrete`)
    [[sigma^2 P - (s - 1) Q, G_ii^T P], [P G_ii, P]] > 0 and the pair terms
    (:func:`.discrete.recheck_discrete`), the input bound's LMI, Q >= 0; the
    contraction sigma per step is the file's, and a stated decay rate must be
    -ln(sigma) / T with the file's sampling time T (so a changed T, sigma or
    rate fails); T must also agree with the scope and the model record.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import CertificateFileError, TsfuzzyError
from ..lmi.relaxations import get_relaxation
from ..lmi.scaling import Scaling
from .core.certificate import Certificate

__all__ = ["cost_file_rows", "discrete_file_rows"]

#: relative slack of a claim recomputed from P
_CLAIM_SLACK = 1e-9
#: relative agreement of a stated decay rate with -ln(sigma) / T
_RATE_SLACK = 1e-9


def _bad(key: str, why: str) -> CertificateFileError:
    return CertificateFileError(f"certificate file: {key}: {why}")


def _matrix(key: str, value, shape: tuple) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _bad(key, "is not a rectangular array of numbers") from None
    if a.shape != shape:
        raise _bad(key, f"has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        raise _bad(key, "holds entries that are not finite numbers")
    return a


def _scaling(cert: Certificate, n: int, m: int) -> Scaling:
    """The solve's congruence (positive diagonal) from the file, else the identity; it never changes a verdict
    of definiteness, only how surely a graded matrix is resolved."""
    sc = cert.scaling or {}
    d, s = np.asarray(sc.get("state", np.ones(n)), dtype=float), np.asarray(sc.get("input", np.ones(m)), dtype=float)
    if d.shape != (n,) or s.shape != (m,) or not (np.all(d > 0) and np.all(s > 0)):
        raise _bad("scaling", f"state and input factors must be positive vectors of sizes {n} and {m}")
    return Scaling(d, s, str(sc.get("method", "identity")))


def _check(label: str, ok: bool):
    from .certificate_file import RecheckRow

    return RecheckRow.check(label, ok)


def _row(label: str, margin: float, threshold: float):
    from .certificate_file import RecheckRow

    return RecheckRow(label, float(margin), float(threshold))


# --- guaranteed cost -----------------------------------------------------------------------------------
def cost_file_rows(cert: Certificate, data) -> list:
    """Every guaranteed-cost LMI and the stated bound, rebuilt from the file (see the module notes)."""
    from .families.cost.build import Problem, bound, recheck_cost
    from .families.pdc.formulation import Setup

    ev, b = cert.evidence, (cert.bounds or {}).get("cost")
    if ev is None or not isinstance(b, dict):
        raise _bad("bounds/cost", "a guaranteed-cost certificate states its bound, Q, R and objective there")
    n, m, r = data.A.shape[1], data.B.shape[2], data.A.shape[0]
    Q = _matrix("bounds/cost/Q", b["Q"], (n, n))
    R = _matrix("bounds/cost/R", b["R"], (m, m))
    objective = b["objective"]
    x0 = None if b["x0"] is None else _matrix("bounds/cost/x0", b["x0"], (n,))
    ev_x0 = None if ev.x0 is None else _matrix("evidence/x0", ev.x0, (n,))
    if (objective == "x0") != (x0 is not None):
        raise _bad("bounds/cost/x0", f"objective {objective!r} {'needs' if objective == 'x0' else 'takes no'} x0")
    try:
        rel = get_relaxation(cert.relaxation)
    except TsfuzzyError as exc:
        raise _bad("relaxation/name", str(exc)) from None
    size = n + m
    names = sorted(sp.name for sp in rel.slacks(r))
    if sorted(ev.slacks) != names:
        raise _bad("evidence/slacks", f"holds {sorted(ev.slacks)}; relaxation {rel.name} with {r} rules needs {names}")
    slacks = {k: _matrix(f"evidence/slacks/{k}", v, (size, size)) for k, v in ev.slacks.items()}
    setup = Setup(data.A, data.B, data.K, data.K.shape[0] == 1, tuple(ev.pairs), ev.max_active, rel, cert.degree)
    prob = Problem(data.A, data.B, (Q + Q.T) / 2, (R + R.T) / 2, setup, objective, x0, "CLARABEL")
    sc = _scaling(cert, n, m)
    _, _, rows = recheck_cost(prob, sc, data.P, data.K, slacks, cert.tolerance)
    out = [_row(str(label), mg, cert.tolerance) for label, mg in rows]
    same_x0 = (x0 is None and ev_x0 is None) or (x0 is not None and ev_x0 is not None and np.array_equal(x0, ev_x0))
    out.append(_check("the cost's x0 is the evidence's x0", same_x0))
    w = np.linalg.eigvalsh((Q + Q.T) / 2)
    out.append(_row("cost weight Q >= 0 (as cost= accepts it)", float(w.min()) + 1e-12 * float(np.abs(w).max()), 0.0))
    stated = float(b["bound"])
    exact = bound(prob, data.P)
    out.append(_row(f"stated bound {stated:.6g} >= the objective recomputed from P ({b['objective']})",
                    (stated * (1 + _CLAIM_SLACK) - exact) / max(abs(exact), 1e-300), 0.0))
    return out


# --- discrete time -------------------------------------------------------------------------------------
def _sampling_rows(cert: Certificate, T: float, sigma: float) -> list:
    """The stated decay rate is -ln(sigma) / T; T agrees with the scope and the model record."""
    out = []
    if cert.decay_rate is not None:
        alpha = float(cert.decay_rate)
        implied = -np.log(sigma) / T
        rel = abs(alpha - implied) / max(abs(implied), abs(alpha), 1e-300) if (alpha or implied) else 0.0
        out.append(_row(f"decay rate {alpha:.6g} 1/s = -ln(sigma) / T = {implied:.6g} (sigma = {sigma:.6g}, "
                        f"T = {T:g} s)", _RATE_SLACK - rel, 0.0))
    said = f"sampling time T = {T:g} s" in cert.scope
    out.append(_check(f"the scope states the sampling time T = {T:g} s", said))
    record = ((cert.model or {}).get("info") or {}).get("discretized")
    if isinstance(record, dict) and "sampling_time" in record:
        given = float(record["sampling_time"])
        out.append(_check(f"the model record's sampling time {given:g} s is T", given == T))
    return out


def discrete_file_rows(cert: Certificate, data) -> list:
    """Every discrete-time LMI (and the input bound's), Q >= 0 and the sampling-time claims, from the file."""
    from .core.common import start_level
    from .families.discrete.discrete import DISCRETE_RELAXATIONS
    from .families.discrete.recheck import recheck_discrete
    from .core.verify import definiteness_margin, rounding_error

    ev, rec = cert.evidence, (cert.bounds or {}).get("discrete")
    if ev is None or not isinstance(rec, dict):
        raise _bad("bounds/discrete", "a discrete-time certificate states its sampling time and sigma there")
    if cert.relaxation not in DISCRETE_RELAXATIONS:
        raise _bad("relaxation/name", f"{cert.relaxation!r} is not a discrete-time relaxation "
                                      f"({sorted(DISCRETE_RELAXATIONS)})")
    T, sigma = float(rec["sampling_time"]), float(rec["sigma"])
    if not (T > 0 and 0 < sigma <= 1):
        raise _bad("bounds/discrete", f"sampling_time {T} must be > 0 and sigma {sigma} in (0, 1]")
    n, m = data.A.shape[1], data.B.shape[2]
    common = data.K.shape[0] == 1
    relaxed = cert.relaxation == "tanaka1998" and not common
    if sorted(ev.slacks) != (["Q"] if relaxed else []):
        raise _bad("evidence/slacks", f"holds {sorted(ev.slacks)}; the {cert.relaxation} discrete-time conditions "
                                      f"{'with' if not common else 'with one common gain'} need "
                                      f"{['Q'] if relaxed else []}")
    Q = _matrix("evidence/slacks/Q", ev.slacks["Q"], (n, n)) if relaxed else np.zeros((n, n))
    Q = (Q + Q.T) / 2
    mu = level = None
    if cert.input_bound is not None:
        mu = float(cert.input_bound["requested"])
        level = start_level(ev.x0, ev.phi, data.P)
        if level is None or not mu > 0:
            raise _bad("input_bound", "needs evidence/x0 or evidence/phi (the level set it holds on) and a "
                                      "requested bound > 0")
    sc = _scaling(cert, n, m)
    out = [_row("P > 0", definiteness_margin(data.P, sc.state, rounding_error(data.P)),
                cert.tolerance)]
    _, _, rows = recheck_discrete(data.A, data.B, data.K, data.P, Q, sigma, () if common else tuple(ev.pairs),
                                  int(ev.max_active), common, cert.tolerance, mu=mu, level=level,
                                  state_scale=sc.state)
    out += [_row(str(label), mg, cert.tolerance) for label, mg in rows]
    if relaxed:
        w = np.linalg.eigvalsh(Q)  # less LAPACK's eigenvalue error, ~n eps ||Q|| (the solve adds 4 n eps ||Q|| I)
        out.append(_row("slack Q >= 0 (tanaka1998)", float(w.min()) - 2 * n * np.finfo(float).eps *
                        float(np.abs(w).max()), 0.0))
    if cert.input_bound is not None and level is not None and out[0].passed:
        from .certificate_file import agreement_row, input_reach

        out.append(agreement_row("input bound: achieved max |u| on the ellipsoid", cert.input_bound["achieved"],
                                 input_reach(data.K, np.linalg.inv(data.P), level)))
    return out + _sampling_rows(cert, T, sigma)
