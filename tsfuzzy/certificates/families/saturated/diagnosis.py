"""Why a saturated-loop design failed: its whole search re-run without each optional requirement.

The saturated path (:mod:`tsfuzzy.certificates.families.saturated.saturation`) is not one LMI
problem but a search (scalings, rates, centering), so each "without it" is a
full re-run: at most MAX_SATURATED_CALLS of them. The records and sentences
are those of :mod:`tsfuzzy.certificates.families.pdc.diagnosis`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...core.diagnosis import _HEADROOM, Explanation, _margin_text, _round_out, _safe

__all__ = ["explain_saturated", "MAX_SATURATED_CALLS"]


#: full saturated-loop searches an explanation of a saturated design may spend
MAX_SATURATED_CALLS = 3


@_safe
def explain_saturated(ts, solve, options: dict, *, calls: int = MAX_SATURATED_CALLS) -> tuple[Explanation, ...]:
    """Explain a failed saturated-loop certificate (``saturation=`` / ``gain_bound=``): gain bound, decay rate.

    Parameters
    ----------
    ts : TSModel
        The model of the failed call.
    solve : callable
        ``solve(**options) -> Certificate``: the same entry again, without an explanation.
    options : dict
        The failed call's options (``gain_bound``, ``decay_rate``, ``saturation``, ...).
    calls : int
        Full searches the explanation may spend (each is the saturated search of
        :mod:`.search`, several solves).

    Returns
    -------
    tuple of Explanation
        As :func:`explain`. A gain bound found binding gets as suggestion the
        ||K|| of the design without it, rounded up, verified by one more search;
        a decay rate a bisection from 0 with the searches left.
    """
    req = {}
    if options.get("gain_bound") is not None:
        req["gain_bound"] = float(options["gain_bound"])
    rate = options.get("decay_rate")
    if isinstance(rate, (int, float)) and not isinstance(rate, bool) and float(rate) > 0:
        req["decay_rate"] = float(rate)
    hint = (f"with the actuator clipping at {options.get('saturation')!r}, try a larger saturation level, a "
            "smaller region or relaxation='polya' with degree=2")
    if not req:
        return (Explanation("optional requirements", None, False, None, None, None,
                            "no optional requirement (gain bound, decay rate) was asked, so none is the cause: "
                            + hint),)
    used, out = 0, []
    for name, value in req.items():
        if used >= calls:
            break
        cert = solve(**dict(options, **{name: None}))
        used += 1
        title = "the gain bound ||K|| <= " if name == "gain_bound" else "the decay rate (1/s) alpha = "
        if not cert.verified:
            out.append(Explanation(name, value, False, cert.margin, None, None,
                                   f"without {title}{value:.4g} the saturated-loop LMIs stay infeasible "
                                   f"({_margin_text(cert.margin)}): it is not what binds by itself"))
            continue
        good, bad, tail = None, None, ""
        if name == "gain_bound" and cert.gains is not None and used < calls:
            reach = _round_out(float(max(np.linalg.norm(Kj, 2) for Kj in np.asarray(cert.gains))) * _HEADROOM,
                               up=True)
            used += 1
            if solve(**dict(options, gain_bound=reach)).verified:
                good = reach
                tail = f"; a gain bound of {good:.3g} is feasible (the design without the bound, re-solved with it)"
        elif name == "decay_rate":
            lo, hi = 0.0, value
            while used < calls:
                mid = 0.5 * (lo + hi)
                used += 1
                lo, hi = (mid, hi) if solve(**dict(options, decay_rate=mid)).verified else (lo, mid)
            good, bad = (_round_out(lo, up=False) if lo > 0 else None), hi
            tail = (f"; the largest decay rate found feasible is about {good:.3g} 1/s ({hi:.3g} 1/s is not)"
                    if good is not None else f"; decay rates down to {hi:.3g} 1/s are not feasible either")
        out.append(Explanation(name, value, True, cert.margin, good, bad,
                               f"without {title}{value:.4g} the saturated-loop LMIs are feasible (re-checked): "
                               f"it is the requirement that binds{tail}"))
    if len(req) == 1 and out and not out[0].feasible_without:
        out.append(Explanation("optional requirements", None, False, out[0].margin_without, None, None,
                               f"infeasible even without the optional requirement: it is not the cause; {hint}"))
    return tuple(replace(e, solves=used) for e in out)
