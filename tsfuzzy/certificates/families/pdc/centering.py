"""Second chances for a stability point that failed the numpy re-check by a hair (synthesis and analysis).

Maximizing the margin t ends on the boundary of the scaled problem (X's
smallest eigenvalue = t, gains ~ 1 / t), where the re-check, in P = X^-1 and
relative to each matrix's diagonal, can see a margin of 1e-10 where the
solver saw 1e-4. Two ways back inside, each re-checked like any point (only
the re-check decides): the analytic center of the LMIs at a fixed smaller
margin, and solves at a faster decay rate re-checked at the one asked.
Measured by ``benchmarks/false_negatives.py``: 8 of 145 robustly feasible
random syntheses were "not certified" before, 1 after (and 0 of 200 once
the re-check also tries the congruence by P^-1, :mod:`.congruence`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .formulation import build_center, recheck
from .session import Point, _rho, _Session

__all__ = ["analytic_center", "decay_centering", "with_congruence"]


def analytic_center(session: _Session, p: Point, alpha: float) -> Point | None:
    """A stability point that failed the re-check: the analytic center at margin t / 10 (:func:`build_center`).

    The gains are bounded by twice the failed point's (scaled coordinates);
    an inaccurate answer is re-checked too (the re-check decides). One solve;
    the point is returned whether it passed or not (None: no point).
    """
    s, sc = session.spec, session.scaling
    M = np.linalg.inv(p.P).T @ np.swapaxes(p.K, 1, 2)  # M_j^T = X K_j^T (X symmetric)
    M = np.swapaxes(M, 1, 2) / sc.input[None, :, None] / sc.state[None, None, :]
    m_cap = 2.0 * max(float(np.linalg.norm(Mj, 2)) for Mj in M)
    if p.t is None or not np.isfinite(m_cap) or m_cap <= 0:
        return None
    built = build_center(s.setup, sc, alpha, 0.1 * p.t, m_cap, x0=s.x0, phi=s.phi, input_bound=s.input_bound,
                         output_bound=s.output_bound)
    outcome = built.solve(s.solver)
    session.tally[outcome.group] += 1
    return session._read(built, outcome, alpha, 1.0, False, any_answer=outcome.group == "inaccurate")


def decay_centering(session: _Session, alpha: float) -> Point | None:
    """A stability point that failed the re-check by a hair, re-solved with a faster decay rate a > alpha.

    Maximizing the margin t at alpha ends on the boundary of the scaled
    problem (X's smallest eigenvalue = t, gains ~ 1 / t), where the re-check,
    in P = X^-1 and relative to each matrix's diagonal, can see a margin of
    1e-10 where the solver saw 1e-4. A point with decay rate a > alpha
    proves alpha too (U + 2 alpha X <= U + 2 a X, X > 0) and has the slack
    2 (a - alpha) P in the re-checked matrices, relative to P itself. a grows
    from alpha by 1e-4 rho, x4 per step, while the solver's margin stays
    positive, then a few points around the largest such a are tried; each is
    re-checked at ``alpha``, which it then claims. At most 12 solves.
    """
    step, good, solves = 1e-4 * _rho(session.spec.setup), None, 0
    while solves < 8:
        solves += 1
        _, p = session.solve(alpha + step, check_alpha=alpha)
        if p is not None and p.passed:
            return p
        if p is None or p.t is None or p.t <= 0:
            break
        good, step = step, 4.0 * step
    if good is None:
        return None
    for f in (0.5, 2.0, 0.75, 1.5):
        _, p = session.solve(alpha + f * good, check_alpha=alpha)
        if p is not None and p.passed:
            return p
    return None


def with_congruence(session: _Session, points) -> Point | None:
    """Of ``points`` (None entries skipped), the one with the smallest gains that passes the full re-check.

    The last resort of a stability search: a point whose conditions are
    graded (huge gains, eigenvalues from -1e-3 to -1e7) fails the diagonal
    congruences and passes in the synthesis coordinates
    (:mod:`.congruence`: an exact congruence, with its own rounding bound).
    Tried after the centering steps, whose points have smaller gains when
    they pass. No solve; None when no point passes.
    """
    s = session.spec
    best: Point | None = None
    for p in points:
        if p is None:
            continue
        passed, worst, rows = recheck(s.setup, p.P, p.K, p.slacks, p.alpha, s.tolerance, from_synthesis=s.synthesis,
                                      congruence=True)
        if passed and (best is None or _gain(p) < _gain(best)):
            best = replace(p, passed=True, worst=float(worst), rows=tuple(rows))
    return best


def _gain(p: Point) -> float:
    """The largest ||K_j||_2 of a point (analysis: the user's gains, the same for every point)."""
    return max(float(np.linalg.norm(Kj, 2)) for Kj in np.asarray(p.K, dtype=float).reshape(-1, *p.K.shape[-2:]))
