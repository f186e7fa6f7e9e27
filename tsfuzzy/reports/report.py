"""A report for any plant: :func:`write_report` from a :class:`~tsfuzzy.Design` or a :class:`~tsfuzzy.Certificate`.

The report is one Markdown text (``report.md``), rendered once to a
self-contained ``report.html`` with its figures embedded, beside
``certificate.json`` and the figures as PNG files. The pieces (the model's
rules as tables, the runs' table, the sentence that says when a run shows a
controller doing nothing useful, the figures) are shared with the design
pipeline's report (:mod:`tsfuzzy.reports.design_report`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import ArgumentTypeError
from ..certificates.core.markdown import certificate_markdown, input_names_of, recorded_units
from .figures import memberships_figure, phase_figure, png, response_figure
from .._markdown import fmt, fmt_value, html_document, named, round_long_numbers, table, units_for

if TYPE_CHECKING:  # annotations only: reports never import the certificate layer at run time
    from ..certificates.core.certificate import Certificate
    from ..certificates.core.common import Design
    from ..simulation.result import Simulation

__all__ = ["write_report", "write_files", "model_markdown", "runs_markdown", "idle_sentence", "single_runs",
           "phase_runs", "IDLE_FRACTION"]

#: A run whose output covers less than this fraction of the move asked "never leaves its start".
IDLE_FRACTION = 0.01


def single_runs(simulations: Any) -> list[Any]:
    """The runs one by one: a batch Simulation split into its runs, a lone Simulation accepted."""
    from ..simulation.result import Simulation

    if isinstance(simulations, Simulation):
        simulations = (simulations,)
    if isinstance(simulations, (str, bytes)) or not hasattr(simulations, "__iter__"):
        raise ArgumentTypeError(f"simulations must be a Simulation or a sequence of them, got "
                                f"{type(simulations).__name__}")
    out = []
    for k, sim in enumerate(simulations):
        if not isinstance(sim, Simulation):
            raise ArgumentTypeError(f"simulations[{k}] must be a Simulation (what tsf.simulate returns), got "
                                    f"{type(sim).__name__}")
        if not sim.batch:
            out.append(sim)
            continue
        for b in range(sim.x.shape[0]):
            out.append(type(sim)(t=sim.t, x=sim.x[b], u=sim.u[b], friction=np.asarray(sim.friction)[b],
                                 reference=np.asarray(sim.reference)[b], controller_states=sim.controller_states[b],
                                 state_names=sim.state_names, method=sim.method, status=sim.status,
                                 message=sim.message,
                                 u_commanded=None if sim.u_commanded is None else sim.u_commanded[b],
                                 u_max=sim.u_max))
    return out


def model_markdown(ts: Any, *, units: Mapping[str, str] | None = None, level: int = 2) -> str:
    """The TS model: what it is, then each rule's [A_j | B_j] (and E) as a table, states and inputs with units."""
    h = "#" * level
    names, inputs = tuple(ts.state_names), tuple(ts.input_names)
    u = units_for(names + inputs, names, units)
    region = ", ".join(f"{k} in [{fmt(lo)}, {fmt(hi)}]" + (f" {u.get(k, '')}" if u.get(k) else "")
                       for k, (lo, hi) in (ts.region or {}).items())
    rules = f"{ts.n_rules} rule" + ("s" if ts.n_rules != 1 else "")
    L = [f"{h} TS model", "", f"- kind: {ts.kind}, {rules}, states {', '.join(names)}, inputs "
         f"{', '.join(inputs)}", f"- exact on its region: {'yes' if ts.exact else 'no'}" +
         (f" ({round_long_numbers(ts.info['exactness'])})" if ts.info.get("exactness") else "")]
    if region:
        L.append(f"- region: {region}")
    for k in ("derivation", "valid_for", "w_max", "delta_max", "approximation_error", "velocity_bound"):
        if k in ts.info:
            L.append(f"- {k.replace('_', ' ')}: {fmt_value(ts.info[k])}")
    for name, b in (ts.info.get("theta_bounds") or {}).items():
        if isinstance(b, Mapping) and "lo" in b:
            L.append(f"- {name} in [{fmt(b['lo'])}, {fmt(b['hi'])}] on the region ({b.get('method', '?')}"
                     f"{', guaranteed' if b.get('guaranteed') else ', an estimate'})")
    L += ["", f"Each rule is x' = A_j x + B_j u{' + E w' if ts.E is not None else ''}; row i of the table is the "
          "derivative of state i, the columns the states and inputs it multiplies (time in s).", ""]
    E = None if ts.E is None else np.atleast_2d(np.asarray(ts.E_rules[0], dtype=float))
    for j, rule in enumerate(ts.rules):
        M = np.hstack([np.asarray(rule.A, dtype=float), np.asarray(rule.B, dtype=float).reshape(len(names), -1)])
        cols = [named(s, u.get(s, "")) for s in names] + [named(i, u.get(i, "")) for i in inputs]
        if E is not None:
            Ej = np.atleast_2d(np.asarray(ts.E_rules[j], dtype=float)).reshape(len(names), -1)
            M = np.hstack([M, Ej])
            cols += [f"w{q + 1}" for q in range(Ej.shape[1])]
        rows = [[f"{s}'", *M[i]] for i, s in enumerate(names)]
        L += [f"{h}# Rule {j + 1}: {round_long_numbers(rule.label)}", ""] + table(["d/dt", *cols], rows) + [""]
    return "\n".join(L)


def idle_sentence(sims: Sequence[Any], *, units: Mapping[str, str], input_names: Sequence[str],
                  labels: Sequence[str] | None = None) -> str:
    """A plain sentence when runs show a controller doing nothing useful ("" otherwise).

    A run is idle when its setpoint asks the output (the first state) to move and the output covers
    less than :data:`IDLE_FRACTION` of that move: the output never leaves its start.
    """
    idle, moved, peaks = [], [], []
    for k, sim in enumerate(sims):
        y = np.asarray(sim.x)[:, 0]
        r = np.asarray(sim.reference)
        asked = float(abs(r[-1] - y[0])) if r.size else 0.0
        if asked > 0 and float(np.max(np.abs(y - y[0]))) < IDLE_FRACTION * asked:
            idle.append(labels[k] if labels else str(k + 1))
            moved.append(float(np.max(np.abs(y - y[0]))) / asked)
            peaks.append(float(np.max(np.abs(sim.u))) if np.size(sim.u) else 0.0)
    if not idle:
        return ""
    out = sims[0].state_names[0]
    uname = input_names[0] if input_names else "u"
    uu = units.get(uname, "")
    which = idle[0] if len(idle) == 1 else ", ".join(idle[:-1]) + " and " + idle[-1]
    runs = ("run " if len(idle) == 1 else "runs ") if not labels else ""
    return (f"**The controller does nothing useful in {runs}{which}** (of {len(sims)} runs): the output {out} "
            f"never leaves its start (it covers at most {fmt(100 * max(moved), 2)} % of the move its setpoint "
            f"asks) and the largest |{uname}| is {fmt(max(peaks))}{' ' + uu if uu else ''}.")


def runs_markdown(sims: Sequence[Any], *, units: Mapping[str, str], input_names: Sequence[str],
                  level: int = 2) -> str:
    """The runs' table (start, setpoint, final error, peak |u|, time saturated) and the idle sentence."""
    h = "#" * level
    if not sims:
        return ""
    names = tuple(sims[0].state_names)
    y, yu = names[0], units.get(names[0], "")
    uname = input_names[0] if input_names else "u"
    uu = units.get(uname, "")
    x0_head = "x0 (" + ", ".join(named(s, units.get(s, "")) for s in names) + ")"
    head = ["run", x0_head, named("setpoint", yu), named("t final", "s"), named(f"final |{y} - setpoint|", yu),
            named(f"peak |{uname}|", uu), "time saturated", "status"]
    rows = []
    for k, sim in enumerate(sims):
        r = np.asarray(sim.reference)
        frac = sim.saturated_fraction if len(sim.t) > 1 and sim.t[-1] > sim.t[0] else np.zeros(1)
        rows.append([k + 1, list(np.asarray(sim.x)[0]), float(r[-1]) if r.size else 0.0, float(sim.t[-1]),
                     abs(float(np.asarray(sim.x)[-1, 0] - (r[-1] if r.size else 0.0))),
                     float(np.max(np.abs(sim.u))) if np.size(sim.u) else 0.0,
                     f"{fmt(100 * float(np.max(frac)), 3)} %" if sim.u_max is not None else "no limit",
                     "reached t final" if sim.success else f"failed: {sim.message}"])
    L = [f"{h} Simulations", ""] + table(head, rows) + [""]
    idle = idle_sentence(sims, units=units, input_names=input_names)
    if idle:
        L += [idle, ""]
    return "\n".join(L)


def phase_runs(sims: Sequence[Any], state_names: Sequence[str]) -> list[tuple[np.ndarray, str]]:
    """The runs in the certificate's coordinates: those with every certificate state and a zero setpoint."""
    out = []
    for k, sim in enumerate(sims):
        if all(s in sim.state_names for s in state_names) and not np.any(np.asarray(sim.reference)):
            out.append((np.column_stack([sim.state(s) for s in state_names]), f"run {k + 1}"))
    return out


def _figures(cert: Any, ts: Any, sims: Sequence[Any], units: Mapping[str, str], inputs: Sequence[str]) -> dict:
    figs: dict[str, Any] = {}
    if sims:
        lim = cert.saturation["u_max"] if cert.saturation else (None if sims[0].u_max is None else
                                                               list(np.atleast_1d(sims[0].u_max)))
        ib = cert.input_bound["requested"] if cert.input_bound and lim is None else None
        figs["response.png"] = response_figure(sims, [f"run {k + 1}" for k in range(len(sims))], units=units,
                                               input_names=inputs, u_limit=lim, input_bound=ib,
                                               title="closed-loop runs")
    roa = cert.region_of_attraction
    level = cert.saturation["level"] if cert.saturation else (roa["level"] if roa else None)
    if cert.verified and cert.P is not None and level and len(cert.state_names) >= 2:
        figs["region_of_attraction.png"] = phase_figure(
            cert.P, level, state_names=cert.state_names, units=units, region=cert.region,
            linear_level=cert.saturation["linear_level"] if cert.saturation else None,
            runs=phase_runs(sims, cert.state_names), title="region of attraction")
    if ts is not None:
        mf = memberships_figure(ts)
        if mf is not None:
            figs["memberships.png"] = mf
    return {name: png(fig) for name, fig in figs.items()}


def write_files(out_dir: str | os.PathLike, title: str, markdown: str, figures: Mapping[str, bytes],
                json_text: str) -> dict[str, Path]:
    """Write the figures, report.md, report.html (rendered from the same text) and certificate.json."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    for name, data in figures.items():
        (out / name).write_bytes(data)
        files[name] = out / name
    text = round_long_numbers(markdown)
    for name, content in (("report.md", text), ("report.html", html_document(title, text, figures)),
                          ("certificate.json", json_text)):
        (out / name).write_text(content, encoding="utf-8")
        files[name] = out / name
    return files


def _unpack(obj: Any) -> tuple[Any, Any, Any]:
    if hasattr(obj, "certificate") and hasattr(obj, "ts"):
        return obj.certificate, obj.ts, obj.gains
    if all(hasattr(obj, a) for a in ("verified", "status", "to_json", "state_names")):
        return obj, None, obj.gains
    raise ArgumentTypeError("write_report needs a Design (what tsf.synthesize returns) or a Certificate (what "
                            f"tsf.certify returns), got {type(obj).__name__}")


def write_report(design_or_certificate: Design | Certificate, out_dir: str | os.PathLike, *,
                 simulations: Simulation | Sequence[Simulation] = (), title: str | None = None,
                 units: Mapping[str, str] | None = None) -> dict[str, Path]:
    """Write report.md, report.html, certificate.json and the figures of a design or certificate.

    Parameters
    ----------
    design_or_certificate : Design or Certificate
        What :func:`tsfuzzy.synthesize` or :func:`tsfuzzy.certify` returned, for any plant.
    out_dir : str or path
        Created when missing.
    simulations : Simulation or sequence of Simulation
        Runs of the closed loop (:func:`tsfuzzy.simulate`; batches are split into runs).
    title : str, optional
        The report's title (default "tsfuzzy report").
    units : mapping, optional
        ``{state or input name: unit}`` for the tables' headers and the axes; the shipped plants'
        names (x, v, i, z, theta, omega, F) have theirs already.

    Returns
    -------
    dict
        ``{file name: path}``: report.md, report.html, certificate.json and each figure.

    Notes
    -----
    The report leads with the verdict and its scope, then the certificate's numbers as tables, the TS
    model's rules (from a Design), the runs and the figures: the runs against time (the actuator limit
    drawn on the input), the region of attraction in a phase plane for a stability certificate, the
    memberships. When a run's output never leaves its start although its setpoint asks it to move, a
    sentence says the controller does nothing useful there. The HTML is the same Markdown rendered once.

    Examples
    --------
    >>> import tempfile, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [-1.0, -1.0]]], [[[0.0], [1.0]]])
    >>> files = write_report(tsf.synthesize(ts), tempfile.mkdtemp())
    >>> sorted(files)
    ['certificate.json', 'report.html', 'report.md']
    """
    cert, ts, gains = _unpack(design_or_certificate)
    if not isinstance(out_dir, (str, os.PathLike)):
        raise ArgumentTypeError(f"out_dir must be a path, got {type(out_dir).__name__}")
    if title is not None and not isinstance(title, str):
        raise ArgumentTypeError(f"title must be a string or None, got {type(title).__name__}")
    if units is not None and not isinstance(units, Mapping):
        raise ArgumentTypeError(f"units must be a mapping {{name: unit}} or None, got {type(units).__name__}")
    sims = single_runs(simulations)
    inputs = tuple(ts.input_names) if ts is not None else input_names_of(cert)
    names = tuple(cert.state_names)
    u = units_for(names + inputs + tuple(sims[0].state_names if sims else ()), names, recorded_units(cert, units))
    heading = title or "tsfuzzy report"
    L = [f"# {heading}", "", certificate_markdown(cert, units=u, input_names=inputs, level=2)]
    if gains is None and not cert.verified:
        L += ["No gains: the synthesis found no certified design.", ""]
    if ts is not None:
        L += [model_markdown(ts, units=u), ""]
    if sims:
        L += [runs_markdown(sims, units=u, input_names=inputs), ""]
    figures = _figures(cert, ts, sims, u, inputs)
    if figures:
        L += ["## Figures", ""] + [f"![{name[:-4].replace('_', ' ')}]({name})\n" for name in figures]
    return write_files(out_dir, heading, "\n".join(L), figures, cert.to_json())
