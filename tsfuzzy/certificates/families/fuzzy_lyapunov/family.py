"""The fuzzy-Lyapunov family: V = x^T (sum_k h_k P_k) x with |dh_k/dt| <= phi_k (:mod:`.fuzzy_lyapunov`).

Its file is re-checked by :mod:`.file_rows`: the LMIs and the level set from
the file alone, the rate bound from the memberships' structure when the
file holds it as formulas.
"""

from __future__ import annotations

from ....exceptions import ParameterError
from ...core.family import Family, Request
from .file_rows import fuzzy_file_rows
from .fuzzy_lyapunov import REFERENCE, certify_fuzzy, synthesize_fuzzy

__all__ = ["FAMILY"]

_OPTIONS = ("membership_rate", "solver", "tolerance", "scale", "lyapunov_degree", "relaxation", "degree",
            "rate_term", "law", "input_bound")


def _options(req: Request) -> dict:
    lyap = req.get("lyapunov", "quadratic")
    if not isinstance(lyap, str) or lyap.lower() not in ("quadratic", "fuzzy"):
        raise ParameterError(f'lyapunov must be "quadratic" (the default), "fuzzy" or "parameter-dependent", '
                             f'got {lyap!r}')
    if lyap.lower() == "quadratic":
        raise ParameterError(f"membership_rate={req['membership_rate']!r} applies to lyapunov='fuzzy' only (a "
                             "quadratic V has no membership rates); leave it out or set lyapunov='fuzzy'")
    return req.pick(_OPTIONS)


def _certify(req: Request):
    return certify_fuzzy(req.ts, req.gains, **_options(req))


def _synthesize(req: Request):
    return synthesize_fuzzy(req.ts, **_options(req))


FAMILY = Family(
    name="fuzzy-lyapunov", trigger="lyapunov='fuzzy'",
    takes=dict({k: None for k in _OPTIONS + ("lyapunov",)}, relaxation=("wtg1996", "polya"), degree=None,
               backend=("auto", "cvxpy"), explain=(True, False)),
    why_not="it certifies stability with the triple-sum conditions (or, with lyapunov_degree, the polynomial "
            "P(h) conditions and their Pólya degree); no other relaxation, decay rate, saturation, input or "
            "output bound, cost or L2 gain",
    applies=lambda req: req.get("lyapunov", "quadratic") != "quadratic" or req.get("membership_rate") is not None,
    certify=_certify, synthesize=_synthesize, file_rows=fuzzy_file_rows, reference=REFERENCE)
