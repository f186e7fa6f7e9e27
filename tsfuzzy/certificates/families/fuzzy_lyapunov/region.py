"""The region of a fuzzy Lyapunov certificate: the level c, the sampled rate bound, the inner ellipsoid.

See :mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov` for why: Omega_c = {V <= c}
lies in the union of the ellipsoids {x^T P_k x <= c}, which c keeps inside
the model's region; |dh_k/dt| <= phi_k is then sampled on Omega_c (rays
from 0 in jittered, seeded directions, with the boundary point of each ray
refined by bisection), and c is shrunk until the sampled max is within phi.
Everything is vectorized numpy.

The rate at a sample point x is the largest of three estimates of
|dh_k/dt| = |(dh_k/dx) x'|: central differences with a tiny step (1e-6 of
Omega_c's extent), and two secants with a step delta(x) of the order of the
sample spacing there (1.5 max(|x| dtheta, s_max / radii), dtheta the angular
spacing of the rays): along the coordinates, sum_s x'_s (h(x + delta e_s) -
h(x - delta e_s)) / (2 delta), and along the flow, |x'| (h(x + d) - h(x - d))
/ (2 delta) with d = delta x' / |x'|. A jump or a steep band of h lying
between the sample points is within delta of one of them, so a secant
straddles it and its slope (the jump over 2 delta, times the flow speed)
shows it; the tiny step alone never crosses it. For a C1 h a secant is, by
the mean value theorem, a derivative at a point within delta of x, so it does
not raise the estimate above the true sup of |dh/dt| on Omega_c enlarged by
delta (for the flow secant, up to the change of x' over delta). This remains
a sample: a narrow bump that rises and falls back between two sample points
(or within one secant step) can still be missed.
"""

from __future__ import annotations

from math import gamma, pi

import numpy as np

from ....exceptions import ParameterError
from ....lmi.simplex_polynomial import FuzzyMatrix
from ...core.verify import definiteness_margin, rounding_error
from .laws import loop_velocity

__all__ = ["FuzzyMatrix", "fuzzy_matrix", "region_level", "box_level", "reach_level", "sample_level_set", "lyapunov_values", "level_extent", "membership_rates", "rate_level",
           "inner_matrix", "sample_warnings",
           "RAYS", "MAX_RAYS", "RADII", "LINE_POINTS", "SEED"]

#: rays from the origin (directions, in 2 states; times 2^(n - 2) in n states, at most MAX_RAYS) and points
#: per ray of the sample of Omega_c (plus one boundary point per ray); LINE_POINTS per half-line in one state
RAYS = 1440
MAX_RAYS = 8000
RADII = 40
LINE_POINTS = 4000
#: the seed of the jittered ray directions (the sample is random but reproducible)
SEED = 20030401
#: a secant slope above this many times the tiny-step slope (max over the sample) flags a discontinuous h
JUMP_RATIO = 10.0


def fuzzy_matrix(P):
    """``P`` as a :class:`FuzzyMatrix` (itself, or the stack (r, n, n) of a linear P(h) = sum_k h_k P_k), or an
    :class:`~.non_pdc.InverseFuzzyMatrix` as it is (both have ``hull``, whose ellipsoids cover Omega_c, and
    ``at``)."""
    if isinstance(P, FuzzyMatrix) or hasattr(P, "X_hi"):
        return P
    return FuzzyMatrix.linear(P)


def region_level(ts, P) -> float:
    """The largest c with every ellipsoid {x^T P_k x <= c} inside the region's box (the states it bounds);
    for a polynomial P(h), the ellipsoids of its hull (whose union holds Omega_c)."""
    if hasattr(P, "reach"):  # P(h) = X(h)^-1: |x_s| <= sqrt(c max_k (X_k)_ss) on Omega_c
        return reach_level(P.reach(), ts.region, ts.state_names)
    return box_level(fuzzy_matrix(P).hull, ts.region, ts.state_names)


def reach_level(reach, region, state_names) -> float:
    """The largest c with sqrt(c reach_s) <= min(-lo, hi) for every state s the box ``region`` bounds."""
    names = list(state_names)
    return float(min(min(-lo, hi) ** 2 / reach[names.index(name)] for name, (lo, hi) in region.items()))


def box_level(hull, region, state_names) -> float:
    """The largest c with each ellipsoid {x^T P_b x <= c} of the stack ``hull`` inside the box ``region``
    ({state: (lo, hi)}, lo < 0 < hi): min over b and the bounded states s of min(-lo, hi)^2 / (P_b^-1)_ss."""
    names = list(state_names)
    levels = []
    for Pb in np.asarray(hull, dtype=float):
        Pinv = np.linalg.inv(Pb)
        for name, (lo, hi) in region.items():
            s = names.index(name)
            levels.append(min(-lo, hi) ** 2 / Pinv[s, s])
    return float(min(levels))


def lyapunov_values(ts, P, X: np.ndarray) -> np.ndarray:
    """V(x) = x^T P(h(x)) x at the rows of X (P(h) = sum_k h_k(x) P_k for a stack P)."""
    X = np.asarray(X, dtype=float)
    return np.einsum("nab,na,nb->n", fuzzy_matrix(P).at(ts.memberships(X)), X, X)


def lyapunov_value_at(ts, P, x) -> float:
    """V(x) at one point x (n,)."""
    return float(lyapunov_values(ts, P, np.asarray(x, dtype=float)[None])[0])


def level_extent(P, c: float) -> np.ndarray:
    """Per state, the largest |x_s| on the union of the ellipsoids x^T P_k x <= c (which holds Omega_c); for
    P(h) = X(h)^-1, sqrt(c max_k (X_k)_ss)."""
    if hasattr(P, "reach"):
        return np.sqrt(c * P.reach())
    return np.sqrt(c * np.max([np.diag(np.linalg.inv(Pk)) for Pk in fuzzy_matrix(P).hull], axis=0))


def _directions(n: int, count: int) -> tuple[np.ndarray, float]:
    """Unit directions and their angular spacing: +-1 in one state; in two, one angle drawn uniformly in each
    of ``count`` equal sectors (seeded); in more, seeded Gaussian directions (spacing from the sphere's area)."""
    rng = np.random.default_rng(SEED)
    if n == 1:
        return np.array([[1.0], [-1.0]]), 0.0
    if n == 2:
        a = 2 * np.pi * (np.arange(count) + rng.uniform(size=count)) / count
        return np.stack([np.cos(a), np.sin(a)], axis=1), 2 * np.pi / count
    u = rng.standard_normal((count, n))
    area = 2 * pi ** (n / 2) / gamma(n / 2)
    return u / np.linalg.norm(u, axis=1, keepdims=True), float((area / count) ** (1 / (n - 1)))


def sample_level_set(ts, P, c: float, *, rays: int | None = None,
                     radii: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Points of Omega_c (a grid along each ray up to the union of the ellipsoids, and each ray's boundary)
    and, per point, the secant step delta (of the order of the sample spacing there; module notes).

    Along the ray s u, s <= s_max(u) = max_k sqrt(c / u^T P_k u) (beyond it
    V >= min_k x^T P_k x > c); the first grid point with V > c and the one
    before bracket a boundary point, refined by 24 bisection steps.
    """
    hull = fuzzy_matrix(P).hull
    n = hull.shape[1]
    rays = min(RAYS * 2 ** max(n - 2, 0), MAX_RAYS) if rays is None else rays
    radii = (LINE_POINTS if n == 1 else RADII) if radii is None else radii
    U, dtheta = _directions(n, rays)
    rays = U.shape[0]
    smax = np.sqrt(c / np.min(np.einsum("na,kab,nb->nk", U, hull, U), axis=1))
    f = np.linspace(0.0, 1.0, radii + 1)[1:]
    X = (smax[:, None, None] * f[None, :, None]) * U[:, None, :]  # (rays, radii, n)
    V = lyapunov_values(ts, P, X.reshape(-1, n)).reshape(rays, radii)
    inside = V <= c
    # the first grid radius outside on each ray (at s_max, V >= c: a ray all inside ends on the boundary)
    all_in = inside.all(axis=1)
    first_out = np.where(all_in, radii - 1, np.argmax(~inside, axis=1))
    s_hi = smax * f[first_out]
    s_lo = np.where(all_in, smax, np.where(first_out > 0, smax * f[np.maximum(first_out - 1, 0)], 0.0))
    for _ in range(24):
        mid = (s_lo + s_hi) / 2
        v = lyapunov_values(ts, P, mid[:, None] * U)
        s_lo = np.where(v <= c, mid, s_lo)
        s_hi = np.where(v <= c, s_hi, mid)
    boundary = s_lo[:, None] * U
    radial = np.broadcast_to((smax / radii)[:, None], (rays, radii))
    pts = np.concatenate([X[inside], boundary, np.zeros((1, n))])
    spacing = np.concatenate([radial[inside], smax / radii, [float(np.min(smax)) / radii]])
    delta = 1.5 * np.maximum(np.linalg.norm(pts, axis=1) * dtheta, spacing)
    return pts, delta


def _check_simplex(ts, X: np.ndarray, H: np.ndarray) -> None:
    """h_k(x) >= -1e-12 and |sum_k h_k(x) - 1| <= 1e-9 at every sample point of Omega_c, else ParameterError."""
    bad = ~np.all(np.isfinite(H), axis=1) | np.any(H < -1e-12, axis=1) | (np.abs(H.sum(axis=1) - 1) > 1e-9)
    if np.any(bad):
        i = int(np.argmax(bad))
        x = ", ".join(f"{s} = {v:.6g}" for s, v in zip(ts.state_names, X[i]))
        vals = "[" + ", ".join(f"{v:.6g}" for v in H[i]) + "]"
        raise ParameterError(
            f"the memberships are not firing strengths on the certified level set: at x = ({x}) h(x) = {vals} "
            f"(sum {H[i].sum():.6g}; {int(bad.sum())} of {X.shape[0]} sample points of Omega_c fail). The fuzzy "
            "Lyapunov certificate needs h_k(x) >= 0 and sum_k h_k(x) = 1 everywhere on it")


def _secants(of, X: np.ndarray, xdot: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """|d of(x)/dt| by secants of step delta: along the coordinates (dotted with x') and along the flow."""
    N, n = X.shape
    E = np.eye(n)[:, None, :] * delta[None, :, None]  # (n, N, n)
    Hp = of((X[None] + E).reshape(-1, n)).reshape(n, N, -1)
    Hm = of((X[None] - E).reshape(-1, n)).reshape(n, N, -1)
    coord = np.abs(np.einsum("sNk,Ns->Nk", (Hp - Hm) / (2 * delta[None, :, None]), xdot))
    speed = np.linalg.norm(xdot, axis=1)
    d = xdot * (delta / np.where(speed > 0, speed, 1.0))[:, None]
    flow = np.abs(of(X + d) - of(X - d)) / (2 * delta[:, None]) * speed[:, None]
    return np.maximum(coord, flow)


def membership_rates(ts, K: np.ndarray, X: np.ndarray, extent: np.ndarray,
                     delta: np.ndarray | None = None, of=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|dh/dt| at the rows of X along the TS closed loop: (tiny-step estimate, secant estimate, h(X)).

    The tiny step is (dh/dx by central differences of step 1e-6 ``extent``)
    times x'; the secants (step ``delta`` per point, zeros when None) are
    those of the module notes. ``K`` is the law: PDC gains (rules or 1, m, n) or a non-PDC law
    (:func:`.laws.loop_velocity`). ``of``: the functions whose rates are estimated (default the
    memberships; the premise weights for rate bounds per premise, :mod:`.premise_rates`), then
    returned in place of h(X).
    """
    of = ts.memberships if of is None else of
    N, n = X.shape
    step = 1e-6 * np.maximum(extent, 1e-12)
    E = np.eye(n) * step[:, None]
    Xp = (X[None, :, :] + E[:, None, :]).reshape(-1, n)
    Xm = (X[None, :, :] - E[:, None, :]).reshape(-1, n)
    J = (of(Xp) - of(Xm)).reshape(n, N, -1) / (2 * step[:, None, None])  # (n, N, r)
    h, xdot = loop_velocity(ts, K, X)
    tiny = np.abs(np.einsum("sNk,Ns->Nk", J, xdot))
    secant = np.zeros_like(tiny) if delta is None else _secants(of, X, xdot, delta)
    return tiny, secant, (h if of is ts.memberships else of(X))


def _check_at(ts, P, K, phi, c, rays=None, radii=None, of=None) -> dict:
    X, delta = sample_level_set(ts, P, c, rays=rays, radii=radii)
    tiny, secant, h = membership_rates(ts, K, X, level_extent(P, c), delta, of)
    if of is None:
        _check_simplex(ts, X, h)
    rates = np.maximum(tiny, secant)
    ratio = rates / phi[None, :]
    idx = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    t_max, s_max = tiny.max(axis=0), secant.max(axis=0)
    return dict(ok=bool(ratio.max() <= 1.0), level=float(c), points=int(X.shape[0]),
                max_rates=rates.max(axis=0), worst_rule=int(idx[1]), worst_point=X[idx[0]],
                worst_rate=float(rates[idx]), tiny_max=t_max, secant_max=s_max,
                jumps=[k for k in range(h.shape[1]) if s_max[k] > JUMP_RATIO * t_max[k] and s_max[k] > 1e-9],
                flat=[(k, float(h[:, k].min()), float(h[:, k].max())) for k in range(h.shape[1])
                      if rates[:, k].max() == 0.0 and np.ptp(h[:, k]) > 0])


def sample_warnings(lv: dict) -> list:
    """What a level's rate sample suggests about the memberships: a jump (a secant far above the tiny step),
    or a rule whose h_k varies on the sample while every sampled rate is exactly 0 (piecewise constant)."""
    out = [f"h_{k + 1} looks discontinuous on Omega_c (or steeper than the sample resolves): its secant rate "
           f"over the sample spacing ({lv['secant_max'][k]:.4g}) is far above its finite-difference rate "
           f"({lv['tiny_max'][k]:.4g}); the certificate assumes continuous, piecewise C1 memberships, and a "
           "jump has an unbounded rate" for k in lv["jumps"]]
    out += [f"the sampled |dh_{k + 1}/dt| is exactly 0 although h_{k + 1} varies on the sample (from {lo:.4g} to "
            f"{hi:.4g}): h_{k + 1} may be piecewise constant, with jumps between the sample points that no "
            "estimate saw (a jump has an unbounded rate; the certificate assumes continuous memberships)"
            for k, lo, hi in lv["flat"]]
    return out


def rate_level(ts, P, K, phi, c_region: float, *, steps: int = 30, coarse: bool = False, of=None) -> dict:
    """The largest c <= c_region (found by quartering, then bisection on log c to 1%) whose sample keeps
    |dh_k/dt| <= phi_k; ``ok`` False with the worst rule, point and rate when none down to c_region 1e-12 does.

    ``coarse``: a sample a quarter as dense (rays and radii halved), when the level only guides a proof of the
    rate bound (:mod:`.rate_proof`) that decides. ``of``: as :func:`membership_rates` (phi then bounds its rates).
    """
    n = fuzzy_matrix(P).hull.shape[1]
    rays = min(RAYS * 2 ** max(n - 2, 0), MAX_RAYS) // 2 if coarse else None
    radii = RADII // 2 if coarse and n > 1 else None

    def _check_level(ts, P, K, phi, c):  # noqa: F811 - the sample density fixed for this search
        return _check_at(ts, P, K, phi, c, rays, radii, of)

    first = _check_level(ts, P, K, phi, c_region)
    if first["ok"]:
        return dict(first, shrunk=False)
    bad, good, res = c_region, None, first
    c = c_region
    while c > c_region * 1e-12:
        c /= 4
        res = _check_level(ts, P, K, phi, c)
        if res["ok"]:
            good = res
            break
        bad = c
    if good is None:
        return dict(res, ok=False, shrunk=True, first=first)
    for _ in range(steps):
        mid = float(np.sqrt(good["level"] * bad))
        res = _check_level(ts, P, K, phi, mid)
        if res["ok"]:
            good = res
        else:
            bad = mid
        if bad / good["level"] < (1.1 if coarse else 1.01):  # a coarse search only guides the proof
            break
    return dict(good, shrunk=True, first=first)


def inner_matrix(P) -> tuple[np.ndarray, float]:
    """P_hi >= P_k for every k (numpy-checked, strictly: P_hi - P_k > 0), and the smallest such margin
    (for a polynomial P(h), P_hi above every matrix of its hull, so P_hi >= P(h); for P(h) = X(h)^-1,
    :meth:`~.non_pdc.InverseFuzzyMatrix.inner`).

    P_hi = lambda S with S the mean of the P_k and lambda slightly above the
    largest eigenvalue of S^-1/2 P_k S^-1/2 over k.
    """
    if hasattr(P, "inner"):
        return P.inner()
    P = fuzzy_matrix(P).hull
    S = P.mean(axis=0)
    w, V = np.linalg.eigh(S)
    T = V / np.sqrt(w)[None, :]  # S^-1/2 in V's basis: T^T S T = I
    lam = max(float(np.linalg.eigvalsh(T.T @ Pk @ T).max()) for Pk in P)
    Phi = (1 + 1e-6) * lam * S
    Phi = (Phi + Phi.T) / 2
    margins = [definiteness_margin(Phi - Pk, None, rounding_error(np.abs(Phi) + np.abs(Pk)))
               for Pk in P]
    return Phi, float(min(margins))
