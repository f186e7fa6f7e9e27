"""Caveats for certificates that are true but describe something no one should build.

A certificate whose re-check passes by a hair, whose gains are enormous for
the plant, or whose region reaches far beyond the model's, is still a proof;
these notes keep it from being mistaken for a design (issue 9, item 4).
"""

from __future__ import annotations

import numpy as np

__all__ = ["caveats", "certified_set", "set_is_empty", "advice", "MARGIN_FACTOR", "SPEED_FACTOR", "GAIN_FACTOR",
           "EXTENT_FACTOR", "SLIVER_FRACTION", "TINY_LEVEL"]

#: a verified margin below this multiple of the tolerance is "barely passing"
MARGIN_FACTOR = 10.0
#: closed-loop speed (or ||K|| max ||B_i||) beyond this multiple of the rules' own time scale is extreme
SPEED_FACTOR = 1e4
#: ||K|| max ||B_i|| beyond this multiple of the rules' own scale is a gain extreme for the plant
GAIN_FACTOR = 1e3
#: a certified start set narrower than this fraction of the model region's half-width, in some state, is a sliver
SLIVER_FRACTION = 0.01
#: a region of attraction's level below this is "tiny" (the set is all but the origin)
TINY_LEVEL = 1e-9
#: a certified set reaching beyond this multiple of the region's half-width is "far outside"
EXTENT_FACTOR = 10.0


def caveats(ts, cert) -> list[str]:
    """The caveats of ``cert`` (a :class:`~tsfuzzy.Certificate`) for the model ``ts``.

    Parameters
    ----------
    ts : TSModel
        The model the certificate is about.
    cert : Certificate
        Uses ``verified``, ``verified_margin``, ``tolerance``, ``gains``,
        ``region_of_attraction`` and ``bounds``.

    Returns
    -------
    list of str
        Empty when nothing is extreme. Notes when the certificate passes
        within ``MARGIN_FACTOR`` times its tolerance; when a closed-loop
        eigenvalue of A_i - B_i K_j, or ||K_j|| max_i ||B_i||, exceeds
        ``SPEED_FACTOR`` (``GAIN_FACTOR`` for ||K_j|| max_i ||B_i||) times the rules'
        own scale rho = max_i |eig(A_i)| + 1 (1/s); when a region of attraction's
        level is 0 or below ``TINY_LEVEL``, or its extent in a state of the model's
        region is below ``SLIVER_FRACTION`` of the region's half-width; when a certified set's extent exceeds ``EXTENT_FACTOR`` times
        the model region's half-width in that state.

    Notes
    -----
    The caveats never change ``verified``: the certificate is true. They say
    that what it certifies is probably not buildable (an amplifier clips
    long before 1e4 times the plant's own speed) or not robust (a margin of
    1e-9 at a tolerance of 1e-9 is decided by rounding).
    """
    out: list[str] = []
    if not cert.verified:
        return out
    out += _set_caveats(ts, cert)
    vm, tol = cert.verified_margin, float(cert.tolerance)
    if vm is not None and np.isfinite(vm) and vm < MARGIN_FACTOR * tol:
        out.append(f"caveat: the certificate passes within {MARGIN_FACTOR:g}x its tolerance (verified margin "
                   f"{vm:.3g}, tolerance {tol:.3g}): it is true but decided by a hair; do not treat it as a robust "
                   "design")
    rho = float(max(np.abs(np.linalg.eigvals(A)).max() for A in ts.As)) + 1.0
    K = None if cert.gains is None else np.asarray(cert.gains, dtype=float)
    if K is not None and K.ndim == 3 and K.shape[1:] == (ts.n_inputs, ts.n_states) and np.any(K):
        bmax = float(max(np.linalg.norm(B, 2) for B in ts.Bs))
        knorm = float(max(np.linalg.norm(Kj, 2) for Kj in K))
        # every A_i - B_i K_j at once (one batched eigvals call)
        fastest = float(np.abs(np.linalg.eigvals(np.asarray(ts.As)[:, None] - np.asarray(ts.Bs)[:, None] @ K[None])).max())
        if fastest > SPEED_FACTOR * rho:
            out.append(f"caveat: a closed-loop eigenvalue has |lambda| = {fastest:.3g} 1/s, more than "
                       f"{SPEED_FACTOR:g} x the rules' own scale {rho:.3g} 1/s: the gains are extreme for this plant")
        if knorm * bmax > GAIN_FACTOR * rho:
            sat = getattr(cert, "saturation", None)
            tail = (f"the certificate holds with the actuator clipping, but the law is close to a relay (linear "
                    f"region x^T P x <= {sat['linear_level']:.3g}): check chattering and sensor noise" if sat else
                    "an actuator would saturate long before such gains act")
            out.append(f"caveat: ||K|| = {knorm:.3g} (times max ||B_i|| = {bmax:.3g}) exceeds {GAIN_FACTOR:g} x "
                       f"the rules' scale {rho:.3g} 1/s: {tail}")
    if ts.region:
        for label, sets in (("region of attraction", cert.region_of_attraction), ("invariant ellipsoid", cert.bounds)):
            ext = (sets or {}).get("extents") or {}
            for name, (lo, hi) in ts.region.items():
                half = max(abs(lo), abs(hi))
                if name in ext and half > 0 and ext[name] > EXTENT_FACTOR * half:
                    out.append(f"caveat: the {label} reaches |{name}| <= {ext[name]:.3g}, more than "
                               f"{EXTENT_FACTOR:g} x the model's region ({name} in [{lo:g}, {hi:g}]): outside it "
                               "the model is not the plant")
    return out


def _half_widths(region) -> dict[str, float]:
    return {k: float(max(abs(lo), abs(hi))) for k, (lo, hi) in (region or {}).items()}


def _start_set(cert) -> tuple[float | None, dict[str, float]]:
    """The level and extents of the set the certificate's trajectories start in (its region of attraction)."""
    roa = cert.region_of_attraction or {}
    sat = getattr(cert, "saturation", None) or {}
    level = roa.get("level", sat.get("level"))
    return (None if level is None else float(level)), dict(roa.get("extents") or {})


def set_is_empty(cert) -> bool:
    """True when a verified certificate's region of attraction is only the origin (its level is 0 or less)."""
    level, _ = _start_set(cert)
    return bool(cert.verified and level is not None and not level > 0.0)


def certified_set(region, cert) -> list[tuple[str, float, float | None]]:
    """The certified start set's extent per state: ``(state, largest |state| on it, region half-width or None)``.

    Parameters
    ----------
    region : mapping or None
        The model's region ``{state: (lo, hi)}``.
    cert : Certificate
        Its ``region_of_attraction`` extents are used (an invariant ellipsoid's extents when it has none).

    Returns
    -------
    list of tuple
        One entry per state with an extent; the half-width is None for a state the region does not bound.
    """
    _, ext = _start_set(cert)
    if not ext:
        ext = dict((cert.bounds or {}).get("extents") or {})
    half = _half_widths(region)
    return [(name, float(e), half.get(name)) for name, e in ext.items()]


def _set_caveats(ts, cert) -> list[str]:
    level, ext = _start_set(cert)
    out = []
    if level is not None and not level > TINY_LEVEL:
        out.append(f"caveat: the region of attraction's level is {level:.3g} (x^T P x <= {level:.3g}): the certified "
                   "set is all but the origin, so the certificate promises nothing for a start a reader would use")
        return out
    thin = [(k, ext[k], h) for k, h in _half_widths(ts.region).items() if k in ext and h > 0
            and ext[k] < SLIVER_FRACTION * h]
    if thin:
        out.append("caveat: the certified set is a sliver of the model's region: " + ", ".join(
            f"|{k}| <= {e:.3g} of {h:.3g} ({100 * e / h:.2g} %)" for k, e, h in thin)
            + f" (less than {100 * SLIVER_FRACTION:g} % of the half-width)")
    return out


#: What to do about each kind of caveat (a key found in its text).
_ADVICE = {"within": "ask for less (a smaller decay rate or setpoint rate, a looser bound) so that the LMIs have room; a "
                     "margin this close to the tolerance is decided by rounding",
           "closed-loop eigenvalue": "lower decay_rate or add gains.gain_bound: the closed loop is faster than any "
                                     "actuator and sensor can follow",
           "||K||": "add gains.gain_bound (or lower decay_rate): the gain amplifies sensor noise and chatters at "
                    "the actuator's limit",
           "sliver": "lower decay_rate, loosen the input limit or add gain_bound: the certified starts are too close "
                     "to the origin to be of use",
           "level": "the design certifies no useful set: lower decay_rate or loosen the input limit",
           "reaches": "shrink the certified set or widen the model's region: the model is not the plant outside it"}


def advice(caveat: str) -> str:
    """What to do about a caveat of :func:`caveats` ("" for a note it does not know)."""
    return next((v for k, v in _ADVICE.items() if k in caveat), "")
