"""The pipeline a design file describes: plant -> TS model -> gains -> certificate -> validation.

It knows no plant and no model: :mod:`tsfuzzy.design.registry` maps the
spec's ``plant.type`` and ``model.type`` to their builders. It returns a
:class:`DesignResult` and writes and prints nothing (``progress`` receives
one line per stage); the command line (:mod:`tsfuzzy.cli.design`) writes the
report, prints and chooses the exit status.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .._markdown import fmt, quantity, unit_for
from ..certificates.core.caveats import certified_set, set_is_empty
from ..certificates.core.certificate import Certificate
from ..certificates.entry import certify, refusal, synthesize
from ..exceptions import DesignFileError
from ..gains.lqr import rulewise_lqr
from ..plants.base import Plant
from ..seed import SEED_TSLQR
from ..ts.discretize import discretize
from ..ts.model import TSModel
from .comparisons import quadratic_comparisons
from .cost_design import cost_comparison, cost_weights
from .fuzzy_claim import non_pdc, non_pdc_law
from .measurement import observer_law
from .registry import model_builder, plant_builder
from .robustness import run_robustness
from .spec import DesignSpec, check_x0_in_region
from .uncertainty import at_parameters, box_of, factory_model, largest_certified_box, validate_over_box
from .validation import run_validation

__all__ = ["DesignResult", "run_design", "SEED_TSLQR"]


@dataclass(frozen=True, eq=False)
class DesignResult:
    """Everything a design run produced.

    Attributes
    ----------
    spec : DesignSpec
    plant, ts, gains, certificate
        The plant, its TS model, the gains and their certificate.
    comparisons : dict
        Label -> Certificate of other gains checked against the same model.
    simulation : Simulation or None
        The validation runs as one batch (None when a run diverged and they were run one by one).
    validation : list of dict
        One row per run: x0, source, setpoint, V0, envelope ratio, peak |u|, verdict
        ("agrees", "contradicts", "not covered") and its detail.
    validation_passed : bool
        Certified, and no run contradicts the certificate.
    validation_summary : dict
        The validation's own verdict ("agrees", "contradicts", "no run covered",
        "not judged"), the claim judged, the counts, peak |u| and the limit.
    runs : tuple of Simulation or None
        One single-trajectory Simulation per row (None where it diverged).
    final : dict or None
        A moving-setpoint design (``model.setpoint_rate``) with a certified
        gain: the same gain certified with the setpoint at rest (rate 0, same
        saturation), its final bound, and whether the tube's ellipsoid lies in
        its region of attraction (so the bound applies once a move has ended).
    cost : dict or None
        A guaranteed-cost design: rule-wise LQR and the guaranteed-cost PDC on
        the same (Q, R), each certified and simulated from x0
        (:func:`tsfuzzy.design.cost_design.cost_comparison`).
    robustness : RobustMap or None
        A design file with a ``[robustness]`` table: the design's gains
        certified at every point of its grid of plant parameters
        (:func:`tsfuzzy.robust_certification`).
    """

    spec: DesignSpec
    plant: Plant
    ts: TSModel
    gains: object
    certificate: Certificate
    comparisons: dict
    simulation: object
    validation: list
    validation_passed: bool
    timings: dict = field(default_factory=dict)
    validation_summary: dict = field(default_factory=dict)
    runs: tuple = ()
    final: dict | None = None
    cost: dict | None = None
    robustness: Any = None

    @property
    def certified(self) -> bool:
        return bool(self.certificate.verified)

    @property
    def exit_status(self) -> int:
        """0 certified and no validation run contradicts the certificate, else 1."""
        return 0 if self.certified and self.validation_passed else 1

    def verdict_line(self) -> str:
        """One line: the certificate's verdict, the validation's, and peak |u| against the limit."""
        cert, s = self.certificate, self.validation_summary
        if set_is_empty(cert):  # a proof about the origin alone certifies no design
            head = "NOT certified: the certified set is empty (region of attraction x^T P x <= 0)"
        elif cert.verified:
            head = ("conditionally certified (|dh_k/dt| <= phi_k assumed, sampled)" if cert.conditional else
                    "certified (|dh_k/dt| <= phi_k proved)" if cert.family == "fuzzy-lyapunov" else "certified")
            box = getattr(self.ts, "uncertainty", None)
            if box is not None:
                head += f" for every parameter in {box.describe()}"
        else:
            head = "NOT certified: " + ("; ".join(cert.reasons) or cert.status)
        if not s:
            return f"{head}; validation: not run (no finite gains)"
        runs = s["runs"]
        if s["verdict"] == "contradicts":
            val = (f"validation CONTRADICTS the certificate in run(s) "
                   f"{', '.join(str(i + 1) for i in s['contradicted_runs'])} of {runs}: "
                   f"{self.validation[s['contradicted_runs'][0]]['detail']}")
        elif s["verdict"] == "not judged":
            val = f"validation: {runs} runs shown, not judged (no certificate)"
        elif s["verdict"] == "no run covered" and s.get("sample_time") is not None:
            val = (f"validation: {runs} runs of the continuous plant under the sampled law (T = "
                   f"{s['sample_time']:g} s) shown, not judged (the certificate covers the discretized TS model)")
        elif s["verdict"] == "no run covered" and cert.family == "hinf" and cert.bounds:
            val = (f"validation: {runs} runs shown, not judged (an L2-gain certificate bounds ||z||_2 / ||w||_2 "
                   "from x(0) = 0; it states no envelope for a run)")
        elif s["verdict"] == "no run covered":
            val = f"validation: none of the {runs} runs starts where the certificate applies"
        else:
            val = f"validation agrees: {s['agrees']} of {runs} runs within the certificate"
            if s["not_covered"]:
                val += f", {s['not_covered']} not covered"
        uu = unit_for(self.plant.input_names[0], self.plant.state_names) if getattr(self.plant, "input_names", None) else ""
        uu = " " + uu if uu else ""
        if s.get("peak_u") is not None:
            lim = s.get("u_limit")
            lim_txt = "no limit" if lim is None else \
                f"limit {', '.join(fmt(v) for v in lim) if isinstance(lim, list) else fmt(lim)}{uu}"
            over = lim is not None and s["peak_u"] > float(np.max(lim)) * (1 + 1e-9)
            val += (f"; peak |u| {fmt(s['peak_u'])}{uu} ({lim_txt}" + (f", {s['u_limit_source']}" if lim is not None
                                                                     else "") + ")" + (", ABOVE the limit" if over else ""))
        if cert.verified:
            val += self._set_clause()
        caveats = [r[len("caveat: "):].split(":")[0] for r in cert.reasons if r.startswith("caveat: ")]
        if cert.verified and caveats:  # true but not a design as it stands: said in the verdict, not a footnote
            val += "; caveats: " + "; ".join(caveats)
        return f"{head}; {val}"

    def _set_clause(self) -> str:
        """"; certified set: |x1| <= 0.0003 (0.02 % of the model's 1.5), ..." (the start set's extents per state)."""
        names = tuple(self.plant.state_names)
        parts = []
        for k, e, half in certified_set(self.ts.region, self.certificate):
            u = unit_for(k, names)
            share = (f" ({quantity(100 * e / half, '%', rounding='down')} of the model's {quantity(half, u)})"
                     if half else "")
            parts.append(f"|{k}| <= {quantity(e, u, rounding='down')}{share}")  # rounded down: never more
        return "; certified set: " + ", ".join(parts) if parts else ""


def _weight(values, n, name, spec):
    a = np.asarray(values, dtype=float)
    if a.ndim == 1:
        if a.shape != (n,):
            raise DesignFileError(f"{spec.path}: gains.{name} as a diagonal needs {n} entries, got {a.shape[0]}")
        return np.diag(a)
    return a


def _saturation_options(g) -> dict[str, Any]:
    return {} if g.saturation is None and g.gain_bound is None else {"saturation": g.saturation,
                                                                     "gain_bound": g.gain_bound}


def _gains_and_certificate(spec: DesignSpec, ts: TSModel) -> tuple[Any, Certificate]:
    """Rule-wise LQR certified with ``[certificate]``, or the synthesis of ``[gains]`` and its own certificate."""
    g, c = spec.gains, spec.certificate
    if g.method == "guaranteed-cost":  # J <= x0^T P x0 (Tanaka & Wang 2001, ch. 9)
        opts: dict[str, Any] = {"x0": g.x0} if g.x0 is not None else {"objective": g.objective}
        design = synthesize(ts, g.relaxation, degree=g.degree, cost=cost_weights(spec, ts), scale=g.scale, **opts)
        return design.gains, design.certificate
    if g.hinf is not None:  # ||z||_2 <= gamma ||w||_2 from x(0) = 0 (bounded-real lemma)
        if ts.E is None:
            raise DesignFileError(f"{spec.path}: gains.hinf needs a model with a disturbance input E w; this "
                                  f"{ts.kind} model has none")
        design = synthesize(ts, g.relaxation, degree=g.degree, hinf=g.hinf, scale=g.scale)
        return design.gains, design.certificate
    if g.lyapunov == "fuzzy":  # V = x^T P(h) x where |dh_k/dt| <= phi_k (proved or sampled)
        more: dict[str, Any] = {"law": "non-pdc", "input_bound": g.input_bound} if g.law == "non-pdc" else {}
        design = synthesize(ts, lyapunov="fuzzy", membership_rate=_rate(g.membership_rate, ts, spec, "gains"),
                            scale=g.scale, **_fuzzy_form(g), **more)
        return design.gains, design.certificate
    if spec.measurement is not None:  # a TS observer and the PDC law on its estimate, certified on the joint loop
        missing = [s for s in spec.measurement.outputs if s not in ts.state_names]
        if missing:
            raise DesignFileError(f"{spec.path}: measurement.outputs = {list(spec.measurement.outputs)}: {missing} "
                                  f"are not states of the model ({', '.join(ts.state_names)})")
        design = synthesize(ts, measured=list(spec.measurement.outputs), premises=spec.measurement.premises,
                            decay_rate=g.decay_rate, input_bound=g.input_bound)
        return design.gains, design.certificate
    if g.sampling_period is not None:  # a held law on the continuous model (input-delay approach)
        design = synthesize(ts, sampling_period=g.sampling_period, decay_rate=g.decay_rate, input_bound=g.input_bound)
        return design.gains, design.certificate
    if g.method == "synthesis":
        design = synthesize(ts, g.relaxation, degree=g.degree, decay_rate=g.decay_rate, input_bound=g.input_bound,
                            x0=g.x0, phi=g.phi, output=c.output, scale=g.scale, **_saturation_options(g))
        return design.gains, design.certificate
    Q = _weight(g.Q, ts.n_states, "Q", spec)
    R = _weight(g.R, ts.n_inputs, "R", spec)
    lqr = rulewise_lqr(ts, Q, R, allow_unstabilizing=True)
    K = np.asarray(lqr)
    if np.all(np.isfinite(K)) and c.lyapunov == "fuzzy":
        return lqr, certify(ts, K, lyapunov="fuzzy", membership_rate=_rate(c.membership_rate, ts, spec, "certificate"),
                            **_fuzzy_form(c))
    if np.all(np.isfinite(K)):
        return lqr, certify(ts, K, c.relaxation, degree=c.degree, decay_rate=c.decay_rate, output=c.output)
    failed = [f"rule {j + 1}: {why}" for j, why in enumerate(lqr.reasons) if not np.all(np.isfinite(K[j]))]
    return lqr, refusal(ts, ["rule-wise LQR gave no gain for " + "; ".join(failed)], c.relaxation, degree=c.degree)


def _fuzzy_form(table) -> dict:
    """The fuzzy conditions' form from a [gains] or [certificate] spec: rate_term, and P(h)'s degree with its
    Pólya degree (relaxation "polya" and degree d) when lyapunov_degree is set."""
    out: dict = {"rate_term": table.rate_term}
    if table.lyapunov_degree is not None:
        out["lyapunov_degree"] = table.lyapunov_degree
        if table.relaxation == "polya":
            out.update(relaxation="polya", degree=table.degree)
    elif getattr(table, "law", "pdc") == "non-pdc" and table.relaxation == "polya":
        out.update(relaxation="polya", degree=table.degree)
    return out


def _rate(phi: Any, ts: TSModel, spec: DesignSpec, table: str) -> Any:
    """A design file's membership_rate as certify takes it: a number, "max", or one number per rule."""
    if isinstance(phi, tuple) and phi and isinstance(phi[0], tuple):  # one bound per premise
        return dict(phi)
    if isinstance(phi, tuple):
        if len(phi) != ts.n_rules:
            raise DesignFileError(f"{spec.path}: {table}.membership_rate = {list(phi)} needs one number per rule: "
                                  f"the model has {ts.n_rules} rules (or give one number for all)")
        return list(phi)
    return phi


def _check_lengths(spec: DesignSpec, plant, ts: TSModel | None = None) -> None:
    if ts is None:
        for k, x in enumerate(spec.validation.initial_states):
            if len(x) != plant.n_states:
                raise DesignFileError(f"{spec.path}: validation.initial_states[{k}] = {list(x)} needs "
                                      f"{plant.n_states} entries ({', '.join(plant.state_names)})")
    elif spec.gains.x0 is not None and len(spec.gains.x0) != ts.n_states:
        raise DesignFileError(f"{spec.path}: gains.x0 = {spec.gains.x0} needs {ts.n_states} entries, in the model's "
                              f"states ({', '.join(ts.state_names)})")
    else:
        check_x0_in_region(spec, ts)  # every method that uses x0, before any solve


def _factory_plant(spec: DesignSpec) -> Callable[[dict], Plant]:
    """point -> the factory's plant with those keyword arguments (the validation at a box's corners)."""
    def plant_at(point: dict) -> Plant:
        s = at_parameters(spec, point)
        return plant_builder(s).build(s).plant

    return plant_at


def run_design(spec: DesignSpec, progress: Callable[[str], None] | None = None, *,
               executor: Any = None) -> DesignResult:
    """Run every stage of ``spec``; bad values raise DesignFileError, a failed certificate does not.

    Parameters
    ----------
    spec : DesignSpec
        A loaded design file (:func:`~tsfuzzy.design.spec.load_design`).
    progress : callable, optional
        Called with one line per stage (the command line prints them). When
        it has a true attribute ``bars``, the long steps (validation,
        robustness sweep) also draw tqdm progress bars on stderr.
    executor : optional
        Runs the validation's simulations (and the ``[robustness]`` sweep,
        overriding the file's ``executor``), as in :func:`tsfuzzy.sweep`;
        the results are the same whichever executor runs them. None: the
        validation in this process, the sweep on the file's executor.

    Returns
    -------
    DesignResult
    """
    say = progress or (lambda msg: None)
    bars = bool(getattr(progress, "bars", False))
    timings = {}
    t0 = time.perf_counter()
    built = plant_builder(spec).build(spec)
    plant = built.plant
    _check_lengths(spec, plant)
    models = model_builder(spec)
    ts = models.build(spec, built)

    def build_model(s):  # the design's model of the file ``s`` (a factory's at other parameters)
        return models.build(s, plant_builder(s).build(s))

    plant_at = None
    if spec.uncertainty is not None and spec.plant.type == "factory":  # its corners joined (tsf.uncertain_model)
        ts = factory_model(spec, box_of(spec, plant), build_model)
        plant_at = _factory_plant(spec)
    if spec.model.dt is not None:  # a digital PDC: the model sampled with a zero-order hold per rule
        ts = discretize(ts, spec.model.dt)
    timings["model"] = time.perf_counter() - t0
    say(f"model: {ts.kind}, {ts.n_rules} rules ({timings['model']:.1f} s)")
    _check_lengths(spec, plant, ts)
    t0 = time.perf_counter()
    found = None
    if spec.uncertainty is not None and spec.uncertainty.search == "largest":
        found = largest_certified_box(spec, plant, ts, _gains_and_certificate, build_model)
        ts, gains, cert = found.ts if found.ts is not None else ts, found.gains, found.certificate
        say(f"uncertainty: {found.message} ({len(found.steps)} syntheses)")
    else:
        gains, cert = _gains_and_certificate(spec, ts)
    timings["gains and certificate"] = time.perf_counter() - t0
    status = "conditionally certified" if cert.verified and cert.conditional else cert.status
    say(f"certificate: {status} ({timings['gains and certificate']:.1f} s)")
    comparisons = models.compare(spec, plant, ts) if models.compare is not None else {}
    if cert.family == "fuzzy-lyapunov" and cert.bounds and cert.gains is not None and not non_pdc(cert):
        # what the fuzzy V bought (a non-PDC law's vertex gains are not a PDC law: nothing to compare)
        comparisons = {**comparisons, **quadratic_comparisons(spec, ts, cert.gains)}
    final = models.final(spec, plant, ts, cert, gains) if models.final is not None else None
    if final is not None:
        say(f"final bound (setpoint at rest): {final['status']}")
    t0 = time.perf_counter()
    K = np.asarray(gains) if gains is not None else None
    if K is None and cert.gains is not None and cert.family != "observer-based":  # (its gains act on (x, e))
        K = np.asarray(cert.gains)
    sim, sims, rows, summary = (None, [], [], {})
    if K is not None and np.all(np.isfinite(K)) and ts.uncertainty is not None:
        sim, sims, rows, summary = validate_over_box(spec, plant, ts, K, cert, models.controller, final=final,
                                                     setpoints=built.tracks_setpoints, executor=executor,
                                                     progress="validation" if bars else False, plant_at=plant_at)
    elif K is not None and np.all(np.isfinite(K)):
        law = (observer_law(cert, ts) if cert.family == "observer-based" else
               non_pdc_law(cert, ts) if non_pdc(cert) else models.controller(ts, K, plant))
        sim, sims, rows, summary = run_validation(spec, plant, ts, law, cert, final=final,
                                                  setpoints=built.tracks_setpoints, executor=executor,
                                                  progress="validation" if bars else False)
    timings["validation"] = time.perf_counter() - t0
    say(f"validation: {len(rows)} simulations of the true plant ({timings['validation']:.1f} s)")
    cost = None
    if spec.gains.method == "guaranteed-cost":
        t0 = time.perf_counter()
        cost = cost_comparison(spec, plant, ts, cert, gains, models.controller)
        timings["cost comparison"] = time.perf_counter() - t0
        say("cost: " + "; ".join(f"{r['gains']} J = {r['simulated_J']:.6g}" for r in cost["rows"]
                                 if r.get("simulated_J") is not None))
    rmap = None
    if spec.robustness is not None and K is not None and np.all(np.isfinite(K)):
        r = spec.robustness
        say(f"robustness: {int(np.prod([n for *_, n in r.grid]))} grid points on {r.executor}"
            + (f" ({r.workers} workers)" if r.executor != "serial" and executor is None else ""))
        rmap, timings["robustness"] = run_robustness(spec, plant, cert, K, executor=executor,
                                                     progress="robustness" if bars else False)
        say(f"robustness: {int(rmap.verified.sum())} of {rmap.verified.size} points certified "
            f"({timings['robustness']:.1f} s)")
    passed = bool(cert.verified and not set_is_empty(cert) and summary and summary["verdict"] != "contradicts")
    return DesignResult(spec, plant, ts, gains, cert, comparisons, sim, rows, passed, timings, summary, tuple(sims),
                        final, cost, rmap)
