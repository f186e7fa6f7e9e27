"""report.md, a self-contained report.html, certificate.json and figures for a design run."""

from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path

import numpy as np

__all__ = ["write_design_report"]


def _figures(result):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = {}
    sim, plant, ts = result.simulation, result.plant, result.ts
    if sim is not None:
        names = plant.state_names
        if "i" in names:
            fig, ax = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
            err = sim.state("x") - sim.reference
            for k in range(err.shape[0]):
                ax[0].plot(sim.t, err[k] * 1e3, lw=1)
                ax[1].plot(sim.t, sim.friction[k], lw=1)
                ax[2].plot(sim.t, sim.u[k, :, 0], lw=1)
            b = result.certificate.bounds["outputs"].get("x") if result.certificate.bounds else None
            if b:
                for s in (-1, 1):
                    ax[0].axhline(s * b * 1e3, color="k", ls="--", lw=1)
                ax[0].set_ylim(-3 * b * 1e3, 3 * b * 1e3)
                ax[0].set_title("position error (dashed: certified bound)")
            ax[0].set_ylabel("x - r [mm]")
            ax[1].set_ylabel("friction [N]")
            ax[2].set_ylabel("u [V]")
            ax[2].set_xlabel("t [s]")
        else:
            fig, ax = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
            for k in range(sim.x.shape[0]):
                ax[0].plot(sim.t, np.degrees(sim.x[k, :, 0]), lw=1)
                ax[1].plot(sim.t, sim.u[k, :, 0], lw=1)
            ax[0].set_ylabel(f"{names[0]} [deg]")
            ax[1].set_ylabel("u")
            ax[1].set_xlabel("t [s]")
        fig.tight_layout()
        figs["validation.png"] = fig
    if ts.has_memberships and ts.region:
        name, (lo, hi) = next(iter(ts.region.items()))
        grid = np.linspace(lo, hi, 801)
        x = np.zeros((801, ts.n_states))
        x[:, ts.state_names.index(name)] = grid
        h = ts.memberships(x)
        fig, ax = plt.subplots(figsize=(7.5, 3))
        for j in range(ts.n_rules):
            ax.plot(grid, h[:, j], label=ts.rules[j].label)
        ax.set_xlabel(name)
        ax.set_ylabel("h_j")
        ax.legend(fontsize=7)
        fig.tight_layout()
        figs["memberships.png"] = fig
    out = {}
    for fname, fig in figs.items():
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=90)
        plt.close(fig)
        out[fname] = buf.getvalue()
    return out


def _markdown(result, figures):
    spec, ts, cert = result.spec, result.ts, result.certificate
    L = [f"# Design report: {spec.name}", "", spec.description, "",
         f"Verdict: **{cert.status}**" + (" (verified)" if cert.verified else "") +
         ("" if result.validation_passed or not cert.verified else " — but a validation run ended outside it"), ""]
    L += ["## What was designed", "", f"- plant: {type(result.plant).__name__} " +
          (f"with {type(result.plant.friction).__name__} friction, mass {result.plant.mass} kg"
           if hasattr(result.plant, "friction") else "(inverted pendulum on a cart)"),
          f"- TS model: {ts.kind}, {ts.n_rules} rules, exact: {ts.exact}" +
          (f", region {ts.region}" if ts.region else ""),
          f"- gains: {spec.gains.method}" + (f" ({spec.gains.relaxation})" if spec.gains.method == "synthesis" else ""),
          ""]
    if ts.info:
        for k in ("derivation", "valid_for", "w_max", "delta_max", "approximation_error", "theta_bounds"):
            if k in ts.info:
                L.append(f"- {k}: {ts.info[k]}")
        L.append("")
    L += ["### Rules", "", "| rule | A | B |", "|---|---|---|"]
    for r in ts.rules:
        L.append(f"| {r.label} | `{np.array2string(r.A, precision=4, max_line_width=10**6)}` | "
                 f"`{np.array2string(r.B.ravel(), precision=4)}` |")
    L += ["", "### Gains (u = -K (x - x_ref))", ""]
    if result.gains is not None:
        L += ["```", np.array2string(np.asarray(result.gains), precision=5, max_line_width=120), "```"]
        stab = getattr(result.gains, "reasons", None)
        if stab:
            L += [f"- {r}" for r in stab if r]
    else:
        L.append("no gains: synthesis found no certified design")
    L += ["", cert.to_markdown()]
    if result.comparisons:
        L += ["## The other gains, checked against the same model", "", "| gains | verdict | certified bound on x |",
              "|---|---|---|"]
        for label, c in result.comparisons.items():
            b = c.bounds["outputs"].get("x") if c.bounds else None
            L.append(f"| {label} | {c.status} | {'%.4g m' % b if b else 'none exists: ' + '; '.join(c.reasons[:1])} |")
        L.append("")
    L += ["## Validation on the true nonlinear plant", ""]
    if result.validation:
        keys = list(result.validation[0])
        L += ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
        for row in result.validation:
            L.append("| " + " | ".join(_fmt(row[k]) for k in keys) + " |")
        L += ["", f"Every run within the certificate: **{result.validation_passed}**", ""]
        if result.simulation is not None:
            umax = float(np.max(np.abs(result.simulation.u)))
            L += [f"Largest |u| in these runs: {umax:.4g}. An input bound in the certificate holds on its "
                  "ellipsoid; the transient of a step that starts outside it is not bounded by it.", ""]
    else:
        L.append("not run (no finite gains)")
    for fname in figures:
        L.append(f"![{fname}]({fname})")
    L += ["", "Timings: " + ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items())]
    return "\n".join(L) + "\n"


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:.3g}" for x in v) + "]"
    return str(v)


def _html(result, markdown_text, figures):
    e = html.escape
    body = []
    for line in markdown_text.splitlines():
        if line.startswith("!["):
            continue
        body.append(e(line))
    imgs = "".join(f"<figure><img alt='{e(n)}' src='data:image/png;base64,{base64.b64encode(b).decode()}'>"
                   f"<figcaption>{e(n)}</figcaption></figure>" for n, b in figures.items())
    script = ("<script>window.addEventListener('load',function(){var n=0;for(var i of document.images)"
              "{if(i.complete&&i.naturalWidth>0)n++;}document.body.setAttribute('data-images-loaded',n);"
              "document.body.setAttribute('data-images-total',document.images.length);});</script>")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>tsfuzzy report: "
            f"{e(result.spec.name)}</title><style>body{{font-family:sans-serif;max-width:1000px;margin:auto}}"
            "pre{white-space:pre-wrap}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}"
            f"</style>{script}</head><body><h1>tsfuzzy report: {e(result.spec.name)}</h1>"
            f"{result.certificate.to_html()}{imgs}<h2>Full report</h2><pre>{chr(10).join(body)}</pre></body></html>")


def write_design_report(result, out_dir) -> dict:
    """Write the files; returns {name: path}."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures = _figures(result)
    files = {}
    for name, data in figures.items():
        (out / name).write_bytes(data)
        files[name] = out / name
    md = _markdown(result, figures)
    (out / "report.md").write_text(md)
    (out / "report.html").write_text(_html(result, md, figures))
    doc = result.certificate.to_dict()
    doc["design"] = result.spec.name
    doc["validation"] = {"passed": result.validation_passed, "runs": result.validation}
    doc["comparisons"] = {k: c.to_dict() for k, c in result.comparisons.items()}
    (out / "certificate.json").write_text(json.dumps(doc, indent=2))
    for name in ("report.md", "report.html", "certificate.json"):
        files[name] = out / name
    return files
