"""The saturated-loop family: u = sat(-K x) with |u| <= u_max, a gain bound, a region of attraction.

The LMIs are :mod:`.saturation`'s (the generalized sector condition); a
failed certificate is explained by :func:`.diagnosis.explain_saturated`
(re-solved without the gain bound and the decay rate).
"""

from __future__ import annotations

from dataclasses import replace


from ...core.arguments import check_explain
from ...core.certificate import Certificate
from ...core.family import Family, Request
from .diagnosis import explain_saturated
from .file_rows import saturated_file_rows
from .saturation import certify_saturated, synthesize_saturated, uses_this_path

__all__ = ["FAMILY"]

_OPTIONS = ("saturation", "gain_bound", "degree", "decay_rate", "output", "shape", "solver", "tolerance", "scale",
            "alphas")


def explained(cert: Certificate, explain, solve, options: dict, ts) -> Certificate:
    """A failed saturated-loop certificate with its explanation added (:func:`.diagnosis.explain_saturated`)."""
    if not explain or cert.verified:
        return cert
    told = explain_saturated(ts, solve, options)
    return replace(cert, reasons=cert.reasons + tuple(e.sentence for e in told),
                   diagnosis=tuple(cert.diagnosis) + tuple(e.record() for e in told))


def _explain(req: Request) -> bool:
    return check_explain(req["explain"])


def _certify(req: Request) -> Certificate:
    ts, gains, relaxation, options = req.ts, req.gains, req["relaxation"], req.pick(_OPTIONS)
    explain = _explain(req)
    cert = certify_saturated(ts, gains, relaxation, **options)
    return explained(cert, explain, lambda **kw: certify_saturated(ts, gains, relaxation, **kw), options, ts)


def _synthesize(req: Request):
    ts, relaxation, options = req.ts, req["relaxation"], req.pick(_OPTIONS + ("x0",))
    explain = _explain(req)
    design = synthesize_saturated(ts, relaxation, **options)
    cert = explained(design.certificate, explain,
                     lambda **kw: synthesize_saturated(ts, relaxation, **kw).certificate, options, ts)
    return replace(design, certificate=cert)


FAMILY = Family(
    name="saturated", trigger="saturation/gain_bound",
    takes=dict({k: None for k in _OPTIONS + ("relaxation", "x0", "explain")}, backend=("auto", "cvxpy")),
    why_not="the saturated loop's certificate bounds |u| by the actuator, not by a promise of the gain",
    applies=lambda req: uses_this_path(req.ts, req["saturation"], req["gain_bound"], req["shape"]),
    certify=_certify, synthesize=_synthesize, file_rows=saturated_file_rows,
    reference="J. M. Gomes da Silva Jr., S. Tarbouriech, IEEE TAC 50(1), 2005; S. Tarbouriech et al., Stability and "
              "Stabilization of Linear Systems with Saturating Actuators, Springer 2011, ch. 3")
