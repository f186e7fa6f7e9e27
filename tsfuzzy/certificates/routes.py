"""Which certificate a call of :func:`tsfuzzy.certify` / :func:`tsfuzzy.synthesize` asks for: one registry.

Each route is (name, applies(entry, args) -> bool, run(entry, fn, args)): the
first that applies takes the call, in this order: fuzzy Lyapunov function
(``lyapunov="fuzzy"``, first so that it refuses discrete models itself),
discrete time, guaranteed cost, L2 gain, saturated loop; none: the PDC LMIs of
:mod:`tsfuzzy.certificates.entry`. ``args`` is the entry's own arguments (its
``locals()``), so every route sees every option and refuses, by name, those it
has no form for.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Callable

import numpy as np

from ..exceptions import ParameterError

__all__ = ["ROUTES", "route"]

_COST_OWN = ("ts", "gains", "cost", "x0", "objective", "relaxation", "degree", "solver", "tolerance", "scale")


def _discrete(entry: str, fn: Callable, a: dict) -> Any:
    from .families.discrete.discrete import dispatch  # x(k+1) = sum h_i (A_i x + B_i u): its own LMIs

    return dispatch(fn, a)


def _cost(entry: str, fn: Callable, a: dict) -> Any:
    from .families.cost.cost import from_api  # J <= x0^T P x0 (issue 10)

    others = {k: v for k, v in a.items() if k not in _COST_OWN}
    return from_api(a["ts"], a.get("gains"), cost=a["cost"], x0=a["x0"], objective=a["objective"],
                    relaxation=a["relaxation"], degree=a["degree"], solver=a["solver"], tolerance=a["tolerance"],
                    scale=a["scale"], others=others)


def _hinf(entry: str, fn: Callable, a: dict) -> Any:
    from .families.hinf.hinf import certify_hinf, synthesize_hinf  # ||z||_2 <= gamma ||w||_2 (issue 10)

    options = {k: v for k, v in a.items() if k not in ("ts", "gains", "cost", "objective")}
    if entry == "certify":
        options.pop("x0", None)
        return certify_hinf(a["ts"], a["gains"], **options)
    return synthesize_hinf(a["ts"], **options)


def _fuzzy(entry: str, fn: Callable, a: dict) -> Any:
    from .families.fuzzy_lyapunov.fuzzy_lyapunov import certify_fuzzy, synthesize_fuzzy  # V = x^T (sum_k h_k P_k) x (issue 10)

    lyap = a.get("lyapunov", "quadratic")
    if not isinstance(lyap, str) or lyap.lower() not in ("quadratic", "fuzzy"):
        raise ParameterError(f'lyapunov must be "quadratic" (the default) or "fuzzy", got {lyap!r}')
    if lyap.lower() == "quadratic":
        raise ParameterError(f"membership_rate={a['membership_rate']!r} applies to lyapunov='fuzzy' only (a "
                             "quadratic V has no membership rates); leave it out or set lyapunov='fuzzy'")
    options = {k: v for k, v in a.items() if k not in ("ts", "gains", "lyapunov", "membership_rate")}
    if entry == "certify":
        return certify_fuzzy(a["ts"], a["gains"], membership_rate=a["membership_rate"], **options)
    return synthesize_fuzzy(a["ts"], membership_rate=a["membership_rate"], **options)


def _saturated(entry: str, fn: Callable, a: dict) -> Any:
    from .entry import explained
    from .families.saturated.saturation import certify_saturated, synthesize_saturated  # |u| <= u_max, ||K|| <= kappa (issue 9)

    explain = a["explain"]
    if not isinstance(explain, (bool, np.bool_)):
        raise ParameterError(f"explain must be True or False, got {explain!r}")
    keys = ["saturation", "gain_bound", "degree", "decay_rate", "output", "shape", "solver", "tolerance", "scale",
            "alphas", "input_bound", "backend"]
    if entry == "synthesize":
        keys += ["x0", "phi", "output_bound"]
    options = {k: a[k] for k in keys}
    ts, relaxation = a["ts"], a["relaxation"]
    if entry == "certify":
        gains = a["gains"]
        cert = certify_saturated(ts, gains, relaxation, **options)
        return explained(cert, explain, lambda **kw: certify_saturated(ts, gains, relaxation, **kw), options, ts)
    design = synthesize_saturated(ts, relaxation, **options)
    cert = explained(design.certificate, explain, lambda **kw: synthesize_saturated(ts, relaxation, **kw).certificate,
                     options, ts)
    return replace(design, certificate=cert)


def _uses_saturation(entry: str, a: dict) -> bool:
    from .families.saturated.saturation import uses_this_path

    return uses_this_path(a["ts"], a["saturation"], a["gain_bound"], a["shape"])


#: (name, applies, run), tried in order
ROUTES: tuple[tuple[str, Callable[[str, dict], bool], Callable[[str, Callable, dict], Any]], ...] = (
    ("fuzzy Lyapunov", lambda entry, a: (a.get("lyapunov", "quadratic") != "quadratic"
                                         or a.get("membership_rate") is not None), _fuzzy),
    # a TSModel with dt set (is_discrete: a control.StateSpace has a dt of its own)
    ("discrete-time", lambda entry, a: getattr(a["ts"], "is_discrete", False), _discrete),
    ("guaranteed cost", lambda entry, a: (a["cost"] is not None or a["objective"] is not None
                                          or (entry == "certify" and a["x0"] is not None)), _cost),
    ("L2 gain", lambda entry, a: a["hinf"] is not None, _hinf),
    ("saturated loop", _uses_saturation, _saturated),
)


def route(entry: str, fn: Callable, args: dict) -> tuple[bool, Any]:
    """(True, the result) of the first route that applies to ``args``, else (False, None)."""
    for _, applies, run in ROUTES:
        if applies(entry, args):
            return True, run(entry, fn, args)
    return False, None
