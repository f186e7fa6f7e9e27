"""The pipeline a design file describes: plant -> TS model -> gains -> certificate -> validation."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..certificates.design import certify, refusal, synthesize
from ..controllers.base import StateFeedback
from ..controllers.pdc import PDC
from ..exceptions import DesignFileError, TsfuzzyError
from ..friction import CoulombViscous, LuGre, Stribeck
from ..gains.lqr import rulewise_lqr
from ..plants.motor import DCMotor
from ..plants.pendulum import inverted_pendulum, pendulum_sector_model, pendulum_two_rule_model
from ..plants.servo import Servo
from ..simulation.simulate import simulate
from ..ts.construct import local_model, sector_model
from ..ts.friction_bounds import closed_loop_model, friction_disturbance_model
from .spec import DesignSpec, load_design

__all__ = ["DesignResult", "run_design", "run_design_file", "SEED_TSLQR"]

#: The seed's TS-LQR as designs/lugre_tslqr_seed.toml states it (used for comparisons).
SEED_TSLQR = {"points": {"v": [-0.5, -0.01, 0.0, 0.01, 0.5]}, "Q": [1.0, 1.0, 1.0, 1.0], "R": [1e-3]}

_FRICTIONS = {"lugre": LuGre, "stribeck": Stribeck, "coulomb": CoulombViscous}


@dataclass(frozen=True, eq=False)
class DesignResult:
    spec: DesignSpec
    plant: object
    ts: object
    gains: object
    certificate: object
    comparisons: dict
    simulation: object
    validation: list
    validation_passed: bool
    timings: dict = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        return bool(self.certificate.verified)


def _weight(values, n, name, spec):
    a = np.asarray(values, dtype=float)
    if a.ndim == 1:
        if a.shape != (n,):
            raise DesignFileError(f"{spec.path}: gains.{name} as a diagonal needs {n} entries, got {a.shape[0]}")
        return np.diag(a)
    return a


def build_plant(spec: DesignSpec):
    p = spec.plant
    if p.type == "pendulum":
        return inverted_pendulum()
    cls = _FRICTIONS[p.friction]
    fr = _with_overrides(cls, p.friction_params, "plant.friction_params", spec)
    motor = _with_overrides(DCMotor, p.motor, "plant.motor", spec)
    return Servo(fr, motor, mass=p.mass)


def _with_overrides(cls, params, key, spec):
    """``"seed"`` or a table of parameters that override the seed's (Table 1) values."""
    from dataclasses import fields

    if params == "seed":
        return cls.seed()
    if not isinstance(params, dict):
        raise DesignFileError(f"{spec.path}: {key} must be \"seed\" or a table of parameters, got {params!r}")
    allowed = [f.name for f in fields(cls)]
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise DesignFileError(f"{spec.path}: unknown key {unknown[0]!r} in {key}; allowed: {allowed}")
    try:
        return cls.seed(**params)
    except ValueError as exc:
        raise DesignFileError(f"{spec.path}: {key}: {exc}") from None


def build_model(spec: DesignSpec, plant):
    m = spec.model
    if m.type == "sector":
        return sector_model(plant.quasi_lpv(), {k: tuple(v) for k, v in m.region.items()})
    if m.type == "local":
        return local_model(plant.quasi_lpv(), m.points, membership=m.membership)
    if m.type == "friction-bounds":
        return friction_disturbance_model(plant)
    if m.type == "pendulum-local":
        return pendulum_two_rule_model()
    ts, _ = pendulum_sector_model(np.radians(m.theta_max_deg), m.omega_max)
    return ts


def _controller(ts, K, plant):
    K = np.asarray(K, dtype=float)
    if ts.kind == "friction-bounds":
        K = K.reshape(plant.n_inputs, -1)
        if plant.n_states == 4:
            K = np.hstack([K, np.zeros((K.shape[0], 1))])
        return StateFeedback(K)
    return PDC(ts, K)


def _compare(spec, plant, ts):
    """Certify the seed's TS-LQR gains and the paper's PID against the friction-bounds model."""
    from ..controllers.pid import PID
    from ..reports.paper import PAPER_GAINS

    out = {}
    if ts.kind != "friction-bounds":
        return out
    c = spec.certificate
    for item in c.compare:
        if item == "pid":
            cl = closed_loop_model(ts, pid=PID(**PAPER_GAINS["pid"]))
            label = "paper PID (kp = {kp}, Ti = {Ti}, Td = {Td})".format(**PAPER_GAINS["pid"])
        else:
            loc = local_model(plant.quasi_lpv(), SEED_TSLQR["points"])
            g = rulewise_lqr(loc, np.diag(SEED_TSLQR["Q"]), np.diag(SEED_TSLQR["R"]), allow_unstabilizing=True)
            cl = closed_loop_model(ts, gains=np.asarray(g), sigma0=float(plant.friction.sigma0))
            label = "seed TS-LQR (rule-wise LQR, Q = I, R = 1e-3)"
        out[label] = certify(cl, np.zeros((1, 1, cl.n_states)), c.relaxation, degree=c.degree,
                             output=c.output or "x")
    return out


def _validation_runs(spec, plant, ts, controller, cert):
    v = spec.validation
    opts = dict(method=v.method, n_points=v.n_points)
    if v.method == "rk4":
        opts["dt"] = v.dt or 1e-4
    if isinstance(plant, Servo):
        sp = np.asarray(v.setpoints, dtype=float)
        x0s = np.asarray(v.initial_states, dtype=float) if v.initial_states else np.zeros((1, plant.n_states))
        if x0s.shape[1] != plant.n_states:
            raise DesignFileError(f"{spec.path}: validation.initial_states need {plant.n_states} entries "
                                  f"({', '.join(plant.state_names)})")
        SP, IX = np.meshgrid(sp, np.arange(len(x0s)), indexing="ij")
        X0 = x0s[IX.ravel()]
        sim = simulate(plant, controller, v.t_final, x0=X0, reference=SP.ravel(), **opts)
        err = sim.state("x")[:, -1] - SP.ravel()
        bound = cert.bounds["outputs"].get("x") if (cert.verified and cert.bounds) else None
        rows = [{"setpoint": float(s), "x0": X0[k].tolist(), "final_error": float(err[k]),
                 "bound": bound, "within": None if bound is None else bool(abs(err[k]) <= bound)}
                for k, s in enumerate(SP.ravel())]
        passed = bound is not None and all(r["within"] for r in rows)
        return sim, rows, passed
    X0 = np.asarray(v.initial_states, dtype=float)
    sim = simulate(plant, controller, v.t_final, x0=X0, **opts)
    final = np.linalg.norm(sim.x[:, -1], axis=-1)
    roa = cert.region_of_attraction if cert.verified else None
    rows = []
    for k in range(len(X0)):
        inside = None
        if roa:
            inside = bool(X0[k] @ cert.P @ X0[k] <= roa["level"])
        rows.append({"x0": X0[k].tolist(), "final_norm": float(final[k]), "inside_roa": inside,
                     "converged": bool(final[k] < 1e-3)})
    passed = cert.verified and all(r["converged"] for r in rows if r["inside_roa"] is not False)
    return sim, rows, passed


def run_design(spec: DesignSpec, progress=None) -> DesignResult:
    """Run every stage of ``spec``; bad values raise DesignFileError, a failed certificate does not."""
    say = progress or (lambda msg: None)
    timings = {}
    t0 = time.perf_counter()
    plant = build_plant(spec)
    ts = build_model(spec, plant)
    timings["model"] = time.perf_counter() - t0
    say(f"model: {ts.kind}, {ts.n_rules} rules ({timings['model']:.1f} s)")
    g, c = spec.gains, spec.certificate
    t0 = time.perf_counter()
    if g.method == "rulewise-lqr":
        Q = _weight(g.Q, ts.n_states, "Q", spec)
        R = _weight(g.R, ts.n_inputs, "R", spec)
        gains = rulewise_lqr(ts, Q, R, allow_unstabilizing=True)
        K = np.asarray(gains)
        if np.all(np.isfinite(K)):
            cert = certify(ts, K, c.relaxation, degree=c.degree, decay_rate=c.decay_rate, output=c.output)
        else:
            failed = [f"rule {j + 1}: {why}" for j, why in enumerate(gains.reasons) if not np.all(np.isfinite(K[j]))]
            cert = refusal(ts, ["rule-wise LQR gave no gain for " + "; ".join(failed)], c.relaxation,
                           degree=c.degree)
    else:
        design = synthesize(ts, g.relaxation, degree=g.degree, decay_rate=g.decay_rate, input_bound=g.input_bound,
                            x0=g.x0, phi=g.phi, output=c.output)
        cert, gains = design.certificate, design.gains
    timings["gains and certificate"] = time.perf_counter() - t0
    say(f"certificate: {cert.status} ({timings['gains and certificate']:.1f} s)")
    comparisons = _compare(spec, plant, ts)
    t0 = time.perf_counter()
    K = np.asarray(gains) if gains is not None else None
    if K is None and cert.gains is not None:
        K = np.asarray(cert.gains)
    sim, rows, passed = (None, [], False)
    if K is not None and np.all(np.isfinite(K)):
        sim, rows, passed = _validation_runs(spec, plant, ts, _controller(ts, K, plant), cert)
    timings["validation"] = time.perf_counter() - t0
    say(f"validation: {len(rows)} simulations of the true plant ({timings['validation']:.1f} s)")
    return DesignResult(spec, plant, ts, gains, cert, comparisons, sim, rows, passed, timings)


def run_design_file(path, out=None, progress=None) -> int:
    """Run a design file and write its report; exit status 0 certified, 1 not certified, 2 bad input."""
    from ..reports.design_report import write_design_report

    say = progress or print
    try:
        spec = load_design(path)
    except DesignFileError as exc:
        print(f"tsfuzzy: error: {exc}")
        return 2
    out = Path(out) if out is not None else Path("out") / spec.name
    try:
        result = run_design(spec, progress=say)
    except DesignFileError as exc:
        print(f"tsfuzzy: error: {exc}")
        return 2
    except (ValueError, TsfuzzyError) as exc:
        print(f"tsfuzzy: error: {path}: {exc}")
        return 2
    files = write_design_report(result, out)
    say(f"report: {files['report.md']}")
    if result.certified and result.validation_passed:
        say("verdict: certified, and every validation run ends within the certificate")
        return 0
    why = "; ".join(result.certificate.reasons) or result.certificate.status
    if result.certified and not result.validation_passed:
        why = "a validation run ended outside the certified bound"
    say(f"verdict: NOT certified: {why}")
    return 1
