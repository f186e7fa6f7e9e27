"""Other certificates a design's report sets beside its own.

- A bounded-friction design: the seed's gains certified on the same model,
  and the rate-0 certificate (the ``friction-bounds`` entry of
  :data:`tsfuzzy.design.registry.MODELS`).
- A fuzzy-Lyapunov design: the same gains with a quadratic V, and quadratic
  PDC synthesis on the same model (:func:`quadratic_comparisons`), so the
  report shows what the non-quadratic function bought.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..certificates.core.certificate import Certificate
from ..certificates.core.common import refusal
from ..certificates.entry import certify, synthesize
from ..certificates.report_fields import final_status
from ..controllers.pid import PID
from ..gains.lqr import rulewise_lqr
from ..models import closed_loop_model, friction_disturbance_model, quasi_lpv
from ..plants.base import Plant
from ..seed import PAPER_GAINS, SEED_TSLQR
from ..ts.construct import local_model
from ..ts.model import TSModel
from .spec import DesignSpec

__all__ = ["compare_seed_gains", "final_certificate", "quadratic_comparisons"]


def quadratic_comparisons(spec: DesignSpec, ts: TSModel, K: Any) -> dict[str, Certificate]:
    """A fuzzy-Lyapunov design's gains certified with a quadratic V, and quadratic PDC synthesis, on ``ts``."""
    out = {"these gains, quadratic V (wtg1996)": certify(ts, np.asarray(K), "wtg1996", explain=False)}
    if spec.gains.method == "synthesis":
        out["quadratic PDC synthesis (wtg1996)"] = synthesize(ts, "wtg1996", explain=False).certificate
    return out


def compare_seed_gains(spec: DesignSpec, plant: Plant, ts: TSModel) -> dict[str, Certificate]:
    """Certify the seed's TS-LQR gains and the paper's PID (``certificate.compare``) against the same model."""
    out = {}
    c = spec.certificate
    for item in c.compare:
        if item == "pid":
            cl = closed_loop_model(ts, pid=PID(**PAPER_GAINS["pid"]))
            label = "paper PID (kp = {kp}, Ti = {Ti}, Td = {Td})".format(**PAPER_GAINS["pid"])
        else:
            loc = local_model(quasi_lpv(plant), SEED_TSLQR["points"])
            g = rulewise_lqr(loc, np.diag(SEED_TSLQR["Q"]), np.diag(SEED_TSLQR["R"]), allow_unstabilizing=True)
            label = "seed TS-LQR (rule-wise LQR, Q = I, R = 1e-3)"
            diagnosis = loc.diagnose()
            missing = [f"rule {j + 1} ({d.label}) has no LQR gain (uncontrollable mode "
                       f"{'; '.join(str(m) for m in d.uncontrollable) or 'unknown'})"
                       for j, d in enumerate(diagnosis) if g.no_lqr[j]]
            if missing:  # the seed's eq. (16)-(17) has no solution there: nothing to certify, said as such
                out[label] = refusal(ts, missing, c.relaxation, degree=c.degree)
                continue
            cl = closed_loop_model(ts, gains=np.asarray(g), sigma0=float(plant.friction.sigma0))  # type: ignore
        out[label] = certify(cl, np.zeros((1, 1, cl.n_states)), c.relaxation, degree=c.degree,
                             output=c.output or "x")
    return out


def final_certificate(spec: DesignSpec, plant: Plant, ts: TSModel, cert: Certificate,
                      gains: Any) -> dict[str, Any] | None:
    """The rate-0 certificate of a moving-setpoint design's gain: the bound once the setpoint is at rest.

    None unless ``model.setpoint_rate`` is set and the design is certified. Otherwise a dict: the
    certificate, its status, the final bound, and whether the tube's ellipsoid {e^T P e <= 1} lies in
    the rate-0 certificate's region of attraction (then that bound applies once a move has ended). The
    report writes the certificate whole beside its numbers, so that ``tsfuzzy verify`` re-checks both
    (:mod:`tsfuzzy.certificates.report_fields`, which also words the status).
    """
    m, g = spec.model, spec.gains
    if m.setpoint_rate is None or not cert.verified or gains is None:
        return None
    ts0 = friction_disturbance_model(plant, velocity_bound=m.velocity_bound,  # type: ignore[arg-type]
                                     uncertainty=ts.uncertainty)  # the box the tube's certificate proves
    K = np.asarray(gains, dtype=float)
    sat: dict[str, Any] = ({} if g.saturation is None and g.gain_bound is None
                           else {"saturation": g.saturation, "gain_bound": g.gain_bound})
    c0 = certify(ts0, K, g.relaxation, degree=g.degree, output=spec.certificate.output, scale=g.scale, **sat)
    out: dict[str, Any] = {"certificate": c0, "status": c0.status, "verified": bool(c0.verified), "bound": None,
                           "applies_after_move": False, "output": spec.certificate.output or ts.state_names[0]}
    if not c0.verified:
        out["status"] = final_status(False, out["output"], None, None, None, False, "; ".join(c0.reasons[:1]))
        return out
    level = float((c0.region_of_attraction or {}).get("level", np.inf) or np.inf)
    # the largest V_final on the tube's ellipsoid {e^T P e <= 1}: the top eigenvalue of L^T P_final L, L L^T = P^-1
    L = np.linalg.cholesky(np.linalg.inv(np.asarray(cert.P, dtype=float)))
    reach = float(np.linalg.eigvalsh(L.T @ np.asarray(c0.P, dtype=float) @ L).max())
    bounds: dict[str, Any] = c0.bounds or {}
    out.update(bound=float(next(iter(bounds["outputs"].values()))), alpha=float(bounds["alpha"]),
               P=np.asarray(c0.P, dtype=float), level=level, reach=reach, applies_after_move=bool(reach <= level))
    out["status"] = final_status(True, out["output"], out["bound"], reach, level, out["applies_after_move"])
    return out
