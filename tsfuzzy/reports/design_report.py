"""The design pipeline's report: report.md, report.html (the same Markdown rendered once), certificate.json, figures.

A design file with a ``[robustness]`` table adds a section (the share of its
grid certified, the worst point), ``robustness.png`` and ``robust.json``
(the whole map).

Built from the pieces every report shares (:mod:`tsfuzzy.reports.report`,
:mod:`tsfuzzy.certificates.core.markdown`, :mod:`tsfuzzy.reports.figures`):
the verdicts first, then what was designed, the model's rules and the
certificate as tables, the validation runs with units, and the figures.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..certificates.core.markdown import certificate_markdown
from ..certificates.core.results import FuzzyLyapunov, GuaranteedCost, L2Gain, result_of
from .figures import active_time, legends, memberships_figure, phase_figure, png, response_figure, run_style
from .._markdown import (fmt, fmt_down, fmt_up, fmt_value, named, round_long_numbers, table, tex_fragments,
                         units_for)
from .report import idle_sentence, model_markdown, write_files
from .summary import command_line_markdown, summary_markdown

__all__ = ["write_design_report", "design_certificate_json"]

#: Validation columns: (header, unit kind); "pos" is the position's unit, "u" the input's, "states" the states'.
_COLUMNS = {"setpoint": ("setpoint", "pos"), "rate": ("setpoint rate", "pos/s"), "move_time": ("move time", "s"),
            "x0": ("x0", "states"), "source": ("start", ""), "V0": ("V(x0)", ""),
            "max_V_over_envelope": ("max V / envelope", ""), "max_abs_error": ("max |x - r(t)|", "pos"),
            "tube": ("certified tube", "pos"), "final_error": ("final error", "pos"), "bound": ("bound", "pos"),
            "within": ("within", ""), "final_norm": ("final ||x||", ""), "peak_u": ("peak |u|", "u"),
            "saturated_fraction": ("fraction of time saturated", ""), "J": ("J(0..t_final)", ""),
            "cost_bound": ("certified J <= V(x0)", ""),
            "max_V_over_envelope_at_samples": ("max V(x(kT)) / model envelope", ""),
            "max_V_over_prior_min": ("max V / earlier min V", ""), "max_rate_over_phi": ("max |dh/dt| / phi", ""), "verdict": ("verdict", ""),
            "detail": ("detail", "")}


#: The columns of the first validation table (where each run starts); the others say how it went.
_START_COLUMNS = ("setpoint", "rate", "move_time", "x0", "source", "V0")


def _units(result: Any) -> dict[str, str]:
    names = tuple(result.plant.state_names)
    inputs = tuple(getattr(result.plant, "input_names", ("u",)))
    return units_for(names + tuple(result.ts.state_names) + inputs + tuple(result.ts.input_names), names)


def _runs(result: Any) -> list:
    return [s for s in result.runs if s is not None]


def _u_limit(result: Any) -> float | None:
    lim = result.validation_summary.get("u_limit") if result.validation_summary else None
    return None if lim is None or isinstance(lim, list) else float(lim)


def _servo_figure(result: Any, runs: list, units: dict[str, str]) -> Any:
    """x - r, friction and u against time: the start zoomed (left), the whole runs (right), one style per run."""
    from matplotlib.figure import Figure

    uname = result.plant.input_names[0]
    fig = Figure(figsize=(11.0, 7.5), layout="constrained")
    ax: Any = fig.subplots(3, 2, sharex="col", sharey="row", width_ratios=(1.0, 1.4))  # a (3, 2) array
    labels = [_run_label(k, row, sim) for k, (row, sim) in enumerate(zip(
        [r for r, s in zip(result.validation, result.runs) if s is not None], runs))]
    b = (result.certificate.bounds or {}).get("outputs", {}).get("x")
    lim = _u_limit(result)
    for col in (0, 1):
        for k, (sim, lab) in enumerate(zip(runs, labels)):
            style = run_style(k)
            ax[0, col].plot(sim.t, (sim.state("x") - sim.reference) * 1e3, lw=1, label=lab, **style)
            ax[1, col].plot(sim.t, sim.friction, lw=1, label=lab, **style)
            ax[2, col].plot(sim.t, sim.u[:, 0], lw=1, label=lab, **style)
        if b:
            what = "tube |x - r(t)|" if result.spec.model.setpoint_rate is not None else "bound"
            ax[0, col].axhline(b * 1e3, color="k", ls="--", lw=1, label=f"certified {what} +-{fmt(b * 1e3)} mm")
            ax[0, col].axhline(-b * 1e3, color="k", ls="--", lw=1)
            ax[0, col].set_ylim(-3 * b * 1e3, 3 * b * 1e3)
        if lim is not None:
            ax[2, col].axhline(lim, color="r", ls=":", lw=1, label=f"actuator limit +-{fmt(lim)} {units.get(uname, '')}")
            ax[2, col].axhline(-lim, color="r", ls=":", lw=1)
    ax[0, 0].set_ylabel("x - r [mm]")
    ax[1, 0].set_ylabel("friction [N]")
    ax[2, 0].set_ylabel(named(uname, units.get(uname, "")))
    t_max = max(float(np.asarray(s.t)[-1]) for s in runs)
    # the start: until the runs that are not long moves settle (a 100 mm move at 45 mm/s lasts 2.2 s)
    moves = [abs(float(np.asarray(s.reference)[-1])) / result.spec.reference.rate if result.spec.reference.rate
             else 0.0 for s in runs]
    short = [s for s, m in zip(runs, moves) if m < 0.02 * t_max] or runs
    t_fast = active_time(short)
    ax[2, 0].set_xlim(float(np.asarray(runs[0].t)[0]), t_fast)
    ax[2, 0].set_xlabel(f"t [s] (the first {fmt(t_fast, 2)} s)")
    ax[2, 1].set_xlabel(f"t [s] (the whole runs, {fmt(t_max, 2)} s)")
    ax[0, 0].set_title("the start of the runs")
    ax[0, 1].set_title("validation runs on the true plant")
    for a in ax[:, 0]:
        a.grid(alpha=0.3)
    legends(list(ax[:, 1]), labels)
    return fig


def _run_label(k: int, row: dict, sim: Any) -> str:
    """"run 4: 1 mm, from x0 = (0.72 mm, 0 m/s, ...)": the move and where the run starts, so runs differ."""
    r = float(np.asarray(sim.reference)[-1])
    x0 = np.asarray(sim.x)[0]
    if row.get("source") == "at rest at 0" or not np.any(x0):
        return f"run {k + 1}: move {fmt(r * 1e3, 3)} mm from rest"
    start = ", ".join(fmt(v * 1e3 if s == "x" else v, 2) for s, v in zip(sim.state_names[:3], x0[:3]))
    return f"run {k + 1}: {fmt(r * 1e3, 3)} mm from (x [mm], v, i) = ({start})"


def _figures(result: Any, units: dict[str, str]) -> dict[str, bytes]:
    figs: dict[str, Any] = {}
    plant, ts, cert = result.plant, result.ts, result.certificate
    runs = _runs(result)
    if runs:
        if "i" in plant.state_names and "x" in plant.state_names:
            figs["validation.png"] = _servo_figure(result, runs, units)
        else:
            lim = _u_limit(result)
            ib = cert.input_bound["requested"] if cert.input_bound and lim is None else None
            figs["validation.png"] = response_figure(runs, [f"run {k + 1}" for k in range(len(runs))], units=units,
                                                     input_names=plant.input_names, u_limit=None if lim is None
                                                     else [lim], input_bound=ib,
                                                     title="validation runs on the true plant")
    roa = cert.region_of_attraction
    if cert.verified and cert.P is not None and roa and ts.n_states == 2 and plant.n_states == 2:
        lim = _u_limit(result)
        figs["phase_plane.png"] = phase_figure(
            cert.P, roa["level"], state_names=ts.state_names, units=units, region=ts.region,
            linear_level=cert.saturation["linear_level"] if cert.saturation else None,
            runs=[(np.asarray(s.x), f"run {k + 1}") for k, s in enumerate(runs)],
            title="phase plane" + (f" (actuator clipped at {fmt(lim)} {units.get(plant.input_names[0], '')})".replace(
                " )", ")") if lim is not None else ""))
    mf = memberships_figure(ts)
    if mf is not None:
        figs["memberships.png"] = mf
    rmap = getattr(result, "robustness", None)
    if rmap is not None and len(rmap.parameters) == 2:
        figs["robustness.png"] = _robustness_figure(rmap)
    return {name: png(fig) for name, fig in figs.items()}


def _designed(result: Any, units: dict[str, str]) -> list[str]:
    spec, ts, cert, plant = result.spec, result.ts, result.certificate, result.plant
    uu = units.get(plant.input_names[0], "")
    uu = " " + uu if uu else ""
    fr = getattr(plant, "friction", None)
    L = ["## What was designed", "",
         f"- plant: {type(plant).__name__}" + (f" with {type(fr).__name__} friction, mass {fmt(plant.mass)} kg"
                                               if fr is not None and hasattr(plant, "mass") else ""),
         f"- TS model: {ts.kind}, {ts.n_rules} rule{'s' if ts.n_rules != 1 else ''}, exact: "
         f"{'yes' if ts.exact else 'no'}",
         f"- gains: {spec.gains.method}"
         + (" (fuzzy Lyapunov function)" if spec.gains.lyapunov == "fuzzy" else
            f" ({spec.gains.relaxation})" if spec.gains.method != "rulewise-lqr" else "")]
    own = result_of(cert)  # the family's typed result (a refused certificate records none)
    if isinstance(own, FuzzyLyapunov):
        L.append(f"- fuzzy Lyapunov function V = x^T (sum_k h_k(x) P_k) x, "
                 + (f"|dh_k/dt| <= phi_k = {fmt_value(own.membership_rate.tolist())} proved on the certified set "
                    f"(interval arithmetic: |dh_k/dt| <= {fmt_value(own.proved_rate.tolist())}; sampled max "
                    f"{fmt_value(own.sampled_max_rate.tolist())})" if own.proved_rate is not None else
                    f"assumed |dh_k/dt| <= phi_k = {fmt_value(own.membership_rate.tolist())} (sampled max "
                    f"{fmt_value(own.sampled_max_rate.tolist())} over {own.sample_points} points of the certified "
                    "set: a sample, not a proof)")
                 + (f"; the largest phi certified: {fmt(own.phi_max)}" if own.phi_max is not None else ""))
    if spec.model.dt is not None:
        L.append(f"- digital PDC: the TS model sampled with a zero-order hold at T = {fmt(spec.model.dt)} s "
                 "(model.dt); the certificate is of that discrete-time model, the validation runs the "
                 "sampled law (held between samples) on the continuous plant")
    if isinstance(own, L2Gain):
        L.append(f"- certified L2 gain: ||z||_2 <= {fmt(own.gamma)} ||w||_2 from x(0) = 0, z = C x + D u "
                 f"with C = {fmt_value(own.C.tolist())}, D = {fmt_value(own.D.tolist())} (gains.hinf)")
    if spec.gains.method == "guaranteed-cost" and isinstance(own, GuaranteedCost):
        L.append(f"- guaranteed cost: {round_long_numbers(own.meaning)}, bound {fmt(own.bound)} "
                 f"({own.reference})")
    if spec.gains.saturation is not None:
        L.append(f"- actuator: clips at |u| <= {fmt(spec.gains.saturation)}{uu} (gains.saturation); the certificate "
                 "is of the saturated loop u = clip(-K x, -u_max, u_max)")
    if spec.gains.gain_bound is not None:
        L.append(f"- gain bound: ||K_j||_2 <= {fmt(spec.gains.gain_bound)} (gains.gain_bound)")
    if spec.model.setpoint_rate is not None:
        L.append(f"- moving setpoint: |r'| <= {fmt(spec.model.setpoint_rate)} m/s (model.setpoint_rate)" +
                 (f"; the validation ramps its setpoints at {fmt(spec.reference.rate)} m/s (reference.rate)"
                  if spec.reference.rate is not None else ""))
    if spec.model.velocity_bound is not None:
        L.append(f"- velocity band: |v| <= {fmt(ts.info.get('velocity_bound', float('nan')))} m/s "
                 f"(model.velocity_bound = {spec.model.velocity_bound!r}); the model is the plant on it")
    sat = cert.saturation
    if sat:
        L.append(f"- saturation certificate: |u| <= {', '.join(fmt(u) + uu for u in sat['u_max'])}, region of "
                 f"attraction x^T P x <= {fmt_down(sat['level'])}, linear region x^T P x <= {fmt(sat['linear_level'])}")
    if cert.bounds and cert.bounds.get("outputs"):
        name, b = next(iter(cert.bounds["outputs"].items()))  # an invariant ellipsoid's bound
        what = f"tube |{name} - r(t)|" if spec.model.setpoint_rate is not None else f"final bound |{name} - r|"
        L.append(f"- certified {what} <= {fmt_up(b)} m")
    if result.final is not None:
        L.append(f"- with the setpoint at rest (rate 0, same gain): {round_long_numbers(result.final['status'])}")
    return L + [""]


def _gains(result: Any) -> list[str]:
    if result.gains is None:
        return ["No gains: synthesis found no certified design.", ""]
    notes = [r for r in (getattr(result.gains, "reasons", None) or ()) if r]
    return (["Notes on the gains:", ""] + [f"- {round_long_numbers(r)}" for r in notes] + [""]) if notes else []


def _comparisons(result: Any) -> list[str]:
    if not result.comparisons:
        return []
    rows = []
    bounds = result.spec.model.type == "friction-bounds"
    for label, c in result.comparisons.items():
        b = (c.bounds or {}).get("outputs", {}).get("x")
        if bounds:
            said = f"{fmt(b)} m" if b else "none exists: " + "; ".join(c.reasons[:1])
        elif c.verified:
            said = "certified" + ("" if not c.region_of_attraction else ", region of attraction " + ", ".join(
                f"|{s}| <= {fmt(v)}" for s, v in c.region_of_attraction["extents"].items()))
        else:
            said = "none exists: " + round_long_numbers("; ".join(c.reasons[:1]))
        rows.append([label, c.status, said])
    header = "certified bound on |x - r|" if bounds else "what it certifies"
    return (["## The other gains, checked against the same model", ""] +
            table(["gains", "verdict", header], rows) + [""])


def _weight_text(M: Any) -> str:
    """A weight matrix as diag(...) when it is diagonal, else its rows."""
    A = np.asarray(M, dtype=float)
    if np.array_equal(A, np.diag(np.diag(A))):
        return "diag(" + ", ".join(fmt(float(x)) for x in np.diag(A)) + ")"
    return "[" + "; ".join(", ".join(fmt(float(x)) for x in row) for row in A) + "]"


def _cost(result: Any) -> list[str]:
    """Rule-wise LQR against the guaranteed-cost PDC: certified bound and simulated J from the same x0."""
    cost = result.cost
    if not cost or not cost["rows"]:
        return []
    rows = []
    for r in cost["rows"]:
        bound = fmt(r["bound"]) if r["bound"] is not None else "none: " + round_long_numbers(r.get("why", ""))
        J = fmt(r["simulated_J"]) if r.get("simulated_J") is not None else r.get("note", "")
        roa = {None: "", True: "yes", False: "no (the bound holds for the TS model)"}[r["x0_in_region_of_attraction"]]
        rows.append([r["gains"], r["certificate"], bound, J, fmt(r["V_final"]) if "V_final" in r else "", roa])
    t_end = next((r["t_final"] for r in cost["rows"] if "t_final" in r), None)
    return (["## Guaranteed cost against rule-wise LQR", "",
             f"The same weights (Q = {_weight_text(cost['Q'])}, R = {_weight_text(cost['R'])}) and x0 = "
             f"{fmt_value(cost['x0'])}. Rule-wise LQR minimizes J for each rule alone; its J for the blend is "
             "certified here or not by the same guaranteed-cost LMIs (certify(..., cost=(Q, R))). The simulated J is "
             "that of the true plant" + (f" on [0, {fmt(t_end)} s]" if t_end is not None else "") +
             "; V(x(t_final)) bounds the rest of the integral when the certificate holds.", ""] +
            table(["gains", "certificate", "certified bound x0^T P x0", "simulated J", "V(x(t_final))",
                   "x0 in the region of attraction"], rows) + [""])


def _grid_sentence(v: Any) -> str:
    """Runs are judged at their output points only: say how far apart those are."""
    if v.n_points < 2:
        return ""
    dt = v.t_final / (v.n_points - 1)
    return (f" Runs are judged at their {v.n_points} output points (every {fmt(dt)} s, validation.n_points): what "
            "happens between two of them is not judged" + ("; this grid is coarse for it, raise n_points"
                                                            if v.n_points < 101 else "") + ".")


def _validation(result: Any, units: dict[str, str], idle: str) -> list[str]:
    summary = result.validation_summary
    L = ["## Validation on the true nonlinear plant", ""]
    if not result.validation:
        return L + ["Not run (no finite gains).", ""]
    L += [f"Each run is judged against the certificate's claim: {round_long_numbers(summary['claim'])}. Numerical "
          f"slack {fmt(summary['rel_slack'])} relative to the envelope. A run the certificate does not cover is "
          "reported, not judged."
          + _grid_sentence(result.spec.validation), ""]
    names = tuple(result.plant.state_names)
    unit = {"pos": units.get(names[0], ""), "u": units.get(result.plant.input_names[0], ""), "s": "s",
            "pos/s": units.get(names[0], "") + "/s" if units.get(names[0]) else ""}
    rows = result.validation
    cols = [k for k in _COLUMNS if any(k in row for row in rows)]

    def header(k: str) -> str:
        label, kind = _COLUMNS[k]
        return (label + " (" + ", ".join(named(s, units.get(s, "")) for s in names) + ")" if kind == "states"
                else named(label, unit.get(kind, "")))

    # a value every run shares is said once, above the tables; the rest in two tables that fit the page
    same = [k for k in cols if len(rows) > 1 and all(k in r for r in rows)
            and len({fmt_value(r[k]) for r in rows}) == 1 and k not in ("verdict", "detail")]
    if same:
        L += ["In every run: " + "; ".join(f"{header(k)} {fmt_value(rows[0][k])}" for k in same) + ".", ""]
    cols = [k for k in cols if k not in same and not (k == "detail" and not any(r.get(k) for r in rows))]
    split = [k for k in cols if k in _START_COLUMNS]
    parts = [split, [k for k in cols if k not in split]] if len(cols) > 8 and split else [cols]
    for part in parts:
        L += table(["run", *map(header, part)], ([i + 1, *(row.get(k, "") for k in part)]
                                                 for i, row in enumerate(rows))) + [""]
    L += [f"Runs: {summary['runs']}; agree: {summary['agrees']}; contradict: {summary['contradicts']}; "
          f"not covered: {summary['not_covered']}. Validation verdict: **{summary['verdict']}**", ""]
    if idle:
        L += [idle, ""]
    if summary.get("peak_u") is not None:
        lim = summary.get("u_limit")
        lim_text = "" if lim is None else (f" against {fmt_value(lim)}{' ' + unit['u'] if unit['u'] else ''} "
                                           f"({summary['u_limit_source']})")
        L += [f"Largest |u| in these runs: {fmt(summary['peak_u'])} {unit['u']}".rstrip() + lim_text +
              ". An input bound in the certificate holds on its level set; the transient of a step that "
              "starts outside it is not bounded by it.", ""]
    return L


def _robustness_figure(rmap: Any) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 5.5), layout="constrained")
    ax = fig.add_subplot()
    rmap.plot(ax=ax)
    ax.set_title(f"robust certification: {int(rmap.verified.sum())} of {rmap.verified.size} grid points certified")
    ax.legend(loc="upper right", fontsize=8)
    return fig


def _robustness(result: Any, units: dict[str, str]) -> list[str]:
    """The [robustness] map: the share certified along the first parameter, and the worst point."""
    rmap = getattr(result, "robustness", None)
    if rmap is None:
        return []
    r = result.spec.robustness
    names, values = rmap.parameters, rmap.values
    out = rmap.output
    unit = units.get(out, "")
    sat = "" if rmap.saturation is None else (", the saturated loop with the actuator clipping at |u| <= "
                                              + fmt_value([float(u) for u in rmap.saturation]))
    L = ["## Robustness over a grid of plant parameters", "",
         f"The design's gains certified at each of {rmap.verified.size} points of the grid "
         + " x ".join(f"{n} in [{fmt(v[0])}, {fmt(v[-1])}] ({len(v)} values)" for n, v in zip(names, values))
         + f" (the servo with the point's parameters, its exact friction-bounds model, the invariant ellipsoid "
           f"bounding |{out}|{sat}; run on {r.executor}"
         + (f", {r.workers} workers" if r.executor != "serial" else "") + f", {rmap.seconds:.1f} s).", "",
         f"Certified: **{int(rmap.verified.sum())} of {rmap.verified.size}** points "
         f"({100 * rmap.fraction:.1f}%).", ""]
    head = [names[0], "points", "certified", "fraction certified", named(f"largest certified bound on |{out}|", unit)]
    rows = []
    for k, v in enumerate(values[0]):
        ok, b = rmap.verified[k], rmap.bounds[k]
        big = np.nanmax(b) if np.any(np.isfinite(b)) else None
        rows.append([fmt(v), int(np.size(ok)), int(np.sum(ok)), f"{100 * float(np.mean(ok)):.1f}%",
                     "" if big is None else fmt(big)])
    L += table(head, rows) + [""]
    w = rmap.worst
    where = ", ".join(f"{n} = {fmt(x)}" for n, x in w["parameters"].items())
    if w["verified"]:
        L += [f"Worst point (every point certified: the largest bound): {where}, |{out}| <= {fmt(w['bound'])} "
              f"{unit}".rstrip() + ".", ""]
    else:
        margin = "no margin from the solver" if w["margin"] is None else f"re-check margin {fmt(w['margin'])}"
        L += [f"Worst point (not certified, the lowest re-check margin): {where} ({margin}).", ""]
    L += ["The whole map is in robust.json.", ""]
    return L


def _markdown(result: Any, figures: dict[str, bytes], units: dict[str, str]) -> str:
    spec, cert = result.spec, result.certificate
    idle = idle_sentence(_runs(result), units=units, input_names=result.plant.input_names)
    L = [f"# Design report: {spec.name}", ""] + summary_markdown(result, units)
    if idle:
        L += [idle, ""]
    scope = tex_fragments(round_long_numbers(cert.scope))
    L += [round_long_numbers(spec.description), "", f"Scope of the certificate: {scope}"
          + (" (the rate bound |dh_k/dt| <= phi_k assumed, sampled)" if cert.verified and cert.conditional else ""),
          ""]
    L += _designed(result, units)
    L += [certificate_markdown(cert, units=units, input_names=result.ts.input_names, level=2), ""]
    L += _gains(result) + _comparisons(result) + _cost(result) + _validation(result, units, idle)
    L += _robustness(result, units)
    L += [model_markdown(result.ts, units=units), ""]
    if figures:
        L += ["## Figures", ""] + [f"![{name}]({name})\n" for name in figures]
    L += command_line_markdown(result)
    L += ["Timings: " + ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items())]
    return "\n".join(L) + "\n"


def design_certificate_json(result: Any) -> str:
    """The ``certificate.json`` text of a design run: the certificate, and the run's records beside it
    (validated against the schema; ``tsfuzzy verify`` re-checks it, :mod:`tsfuzzy.certificates.report_fields`)."""
    doc = result.certificate.to_dict()
    doc["design"] = result.spec.name
    doc["validation"] = {"passed": result.validation_passed, **result.validation_summary,
                         "runs": result.validation}
    doc["verdict"] = {"certificate": result.certificate.status, "certified": result.certified,
                      "conditional": bool(result.certificate.conditional),
                      "validation": result.validation_summary.get("verdict", "not run"),
                      "line": result.verdict_line(), "exit_status": result.exit_status}
    doc["comparisons"] = {k: c.to_dict() for k, c in result.comparisons.items()}
    cost = getattr(result, "cost", None)
    if cost is not None:  # rule-wise LQR's guaranteed-cost certificate, and both gains' simulated J
        doc["comparisons"]["rule-wise LQR (guaranteed cost)"] = cost["lqr_certificate"].to_dict()
        doc["validation"]["cost_comparison"] = {k: v for k, v in cost.items() if k != "lqr_certificate"}
    if result.final is not None:
        f = result.final
        doc["final"] = {"certificate": f["certificate"].to_dict(), "status": f["status"], "verified": f["verified"],
                        "bound": f["bound"],
                        "output": f["output"], "applies_after_move": f["applies_after_move"],
                        **({"alpha": f["alpha"], "level": f["level"], "reach": f["reach"], "P": f["P"].tolist()}
                           if f.get("P") is not None else {})}
    from ..certificates.core.certificate_schema import certificate_document_json  # validated against the schema
    return certificate_document_json(doc)


def write_design_report(result: Any, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write the figures, report.md, report.html and certificate.json of a design run; returns {name: path}."""
    units = _units(result)
    figures = _figures(result, units)
    files = write_files(out_dir, f"tsfuzzy report: {result.spec.name}", _markdown(result, figures, units), figures,
                        design_certificate_json(result))
    rmap = getattr(result, "robustness", None)
    if rmap is not None:  # the [robustness] map, whole
        r = result.spec.robustness
        doc = {"design": result.spec.name, "executor": r.executor, "workers": r.workers if r.executor != "serial"
               else 1, **rmap.to_dict()}
        path = Path(out_dir) / "robust.json"
        path.write_text(json.dumps(doc, indent=1), encoding="utf-8")
        files["robust.json"] = path
    return files
