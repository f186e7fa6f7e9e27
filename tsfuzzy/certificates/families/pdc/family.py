"""The PDC family: quadratic stability, decay rate, input/output bounds, and the invariant ellipsoid.

The LMIs are :mod:`.formulation`'s (Wang, Tanaka & Griffin 1996; Tanaka &
Wang 2001, ch. 3), solved by :func:`.search.search` over the candidate
scalings and re-checked in numpy in the user's coordinates; a failed search
is explained by :func:`.diagnosis.explain`. The family takes every call no
other family of :data:`~tsfuzzy.certificates.families.FAMILIES` takes.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ....exceptions import ParameterError
from ...core.arguments import check_arguments, check_model
from ...core.caveats import caveats
from ...core.certificate import Certificate
from ...core.common import (Design, base_fields, check_gains, necessary_conditions, output_vector, start_level,
                            refusal_certificate, region_of_attraction, setup_for)
from ...core.evidence import pdc_evidence
from ...core.family import Family, Request
from .diagnosis import explain as explain_failure
from .file_rows import pdc_file_rows
from .search import Spec, failure_reason, search

__all__ = ["FAMILY"]


def _run(ts, K, *, relaxation, degree, decay_rate, output, input_bound, x0, phi, solver, tolerance, scale,
         alphas, fallback_solver="SCS", backend="auto", output_bound=None, explain=True):
    """Validate, check the necessary conditions, search, and build the certificate: (cert, gains or None)."""
    synthesis = K is None
    args = check_arguments(ts, synthesis=synthesis, relaxation=relaxation, degree=degree, decay_rate=decay_rate,
                           tolerance=tolerance, solver=solver, fallback_solver=fallback_solver, backend=backend,
                           input_bound=input_bound, x0=x0, phi=phi, output_bound=output_bound, scale=scale,
                           alphas=alphas, explain=explain)
    setup = setup_for(ts, K, args.relaxation, args.degree)
    reasons, diagnosis = necessary_conditions(ts, K, synthesis)
    base = base_fields(ts, setup, args.solver, args.tolerance, diagnosis)
    if reasons:
        return refusal_certificate(base, reasons, K, "not run: a necessary condition fails"), None
    name, c = output_vector(ts, output)
    ob = None
    if args.output_bound is not None:
        ob_name, ob_c = output_vector(ts, args.output_bound[0])
        ob = (ob_name, ob_c, float(args.output_bound[1]))
    spec = Spec(setup, c, args.input_bound, args.x0, args.phi, None if ob is None else ob[1:], args.backend,
                args.solver, args.fallback_solver, args.tolerance, synthesis, args.alphas, args.decay_rate,
                args.scale)
    result = search(spec)
    if not result.passed:
        return _not_certified(spec, result, base, ts if args.explain else None), None
    cert = _certified(ts, spec, result, base, name, ob)
    return cert, cert.gains


def _not_certified(spec: Spec, result, base: dict, ts=None) -> Certificate:
    """The failed certificate; with ``ts``, its reasons and diagnosis say which requirement binds (diagnosis.py)."""
    status, why = failure_reason(spec, result)
    out, fail = result.last, result.best
    told: tuple = ()
    if ts is not None:
        told = explain_failure(ts, spec, result)
        base = dict(base, diagnosis=tuple(base.get("diagnosis", ())) + tuple(e.record() for e in told))
    return Certificate(verified=False, status=status, reasons=(why,) + tuple(e.sentence for e in told),
                       solver_status=out.solver_status,
                       solver_group=out.group, solve_seconds=out.seconds,
                       margin=None if fail is None else fail.t,
                       verified_margin=None if fail is None else fail.worst,
                       P=None if fail is None else fail.P,
                       gains=None if fail is None else spec.setup.rule_gains(fail.K),
                       decay_rate=None, conditions=() if fail is None else tuple(fail.rows),
                       scaling=result.scaling.to_dict(), **base)


def _start_level(spec: Spec, P: np.ndarray) -> float | None:
    """x0^T P x0, or the largest V on the ball ||x0|| <= phi; None when neither is given."""
    return start_level(spec.x0, spec.phi, P)


def _input_bound_report(spec: Spec, P: np.ndarray, K: np.ndarray) -> dict:
    """The largest |u| = |K_j x| on the level set the bound was imposed on."""
    if spec.input_bound is None:
        raise ParameterError("an input-bound report needs the input bound that was imposed")
    start = _start_level(spec, P)
    if spec.setup.ellipsoid:  # on the invariant set {V <= max(1, V(x0))}
        level = max(1.0, start) if spec.x0 is not None and start is not None else 1.0
    elif start is None:
        raise ParameterError("an input bound needs x0= or phi=: the level set it holds on")
    else:
        level = start
    Pinv = np.linalg.inv(P)
    achieved = float(np.sqrt(level) * max(np.sqrt(np.linalg.eigvalsh(Kj @ Pinv @ Kj.T).max()) for Kj in K))
    return {"requested": float(spec.input_bound), "achieved": achieved}


def _certified(ts, spec: Spec, result, base: dict, name: str, ob) -> Certificate:
    """The certificate of a re-checked point, with its bounds, notes and caveats."""
    best = result.best
    P, K = best.P, spec.setup.rule_gains(best.K)
    notes, roa, bounds = [], None, None
    if spec.setup.ellipsoid:
        Pinv = np.linalg.inv(P)
        bounds = {"alpha": best.alpha, "outputs": {name: best.bound},
                  "extents": {s: float(np.sqrt(Pinv[k, k])) for k, s in enumerate(ts.state_names)}}
        notes.append("every trajectory enters the ellipsoid x^T P x <= 1 and stays there, for any disturbance "
                     "within its bound; outputs end within the bounds listed")
    else:
        roa, roa_notes = region_of_attraction(ts, P)
        notes += roa_notes
        start = _start_level(spec, P)
        if roa and start is not None and start > roa["level"]:
            notes.append(f"the initial states (x^T P x up to {start:.4g}) reach outside the region-of-attraction "
                         f"estimate (level {roa['level']:.4g}): the input and output bounds from them hold for "
                         "the TS model, and for the plant only while it stays in the region")
    verified = best.passed
    ib = None if spec.input_bound is None else _input_bound_report(spec, P, K)
    if ib is not None and ib["achieved"] > ib["requested"] * (1 + 1e-6):
        verified = False
        notes.append(f"the input bound is exceeded: {ib['achieved']:.4g} > {ib['requested']:g}")
    obr = None
    if ob is not None:
        ob_name, ob_c, lam = ob
        achieved = float(np.sqrt(_start_level(spec, P) * (ob_c @ np.linalg.solve(P, ob_c))))
        obr = {"output": ob_name, "requested": lam, "achieved": achieved}
        if achieved > lam * (1 + 1e-6):
            verified = False
            notes.append(f"the output bound is exceeded: {achieved:.4g} > {lam:g}")
    if ts.origin is not None and ts.origin.note:
        notes.append(ts.origin.note)
    cert = Certificate(verified=verified, status="certified" if verified else "not certified",
                       reasons=tuple(notes), solver_status=best.outcome.solver_status,
                       solver_group=best.outcome.group, solve_seconds=best.outcome.seconds, margin=best.t,
                       verified_margin=best.worst, P=P, gains=K,
                       decay_rate=None if spec.setup.ellipsoid else best.alpha, region_of_attraction=roa,
                       bounds=bounds, input_bound=ib, output_bound=obr, scaling=result.scaling.to_dict(),
                       conditions=tuple(best.rows), evidence=pdc_evidence(ts, spec, best), **base)
    return replace(cert, reasons=cert.reasons + tuple(caveats(ts, cert)))


_OPTIONS = ("relaxation", "degree", "decay_rate", "output", "input_bound", "solver", "tolerance", "scale", "alphas",
            "backend", "explain")


def _certify(req: Request) -> Certificate:
    K = check_gains(check_model(req.ts), req.gains)
    cert, _ = _run(req.ts, K, x0=None, phi=None, **req.pick(_OPTIONS))
    return cert


def _synthesize(req: Request) -> Design:
    cert, K = _run(check_model(req.ts), None, **req.pick(_OPTIONS + ("x0", "phi", "output_bound")))
    return Design(gains=K if cert.verified else None, certificate=cert, ts=req.ts)


FAMILY = Family(
    name="pdc", trigger="the PDC LMIs",
    takes={k: None for k in _OPTIONS + ("x0", "phi", "output_bound")},
    why_not="they belong to another certificate family", applies=lambda req: True,
    certify=_certify, synthesize=_synthesize, file_rows=pdc_file_rows, ties_gains=True,
    reference="H. O. Wang, K. Tanaka, M. F. Griffin, IEEE TFS 4(1), 1996; K. Tanaka, H. O. Wang, Fuzzy Control "
              "Systems Design and Analysis, Wiley 2001, ch. 3")
