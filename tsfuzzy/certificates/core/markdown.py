"""The Markdown of a :class:`~tsfuzzy.Certificate`: the verdict and its scope first, then the numbers.

:meth:`Certificate.to_markdown` and :meth:`Certificate.to_html` call
:func:`certificate_markdown` (the HTML is that text rendered once), and the
reports (:func:`tsfuzzy.write_report`, the design pipeline's report) embed
the same text.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..._markdown import fmt, fmt_down, fmt_up, matrix_table, named, render_html, round_long_numbers, table, unit_for
from .results import FuzzyLyapunov, L2Gain, result_of

__all__ = ["certificate_markdown", "certificate_html", "input_names_of", "recorded_units", "claim_sentence", "abs_tex"]



def _fuzzy_v(fl) -> str:
    """V(x) of a fuzzy-Lyapunov result, written out (linear in h, or a polynomial of its degree)."""
    if fl.F_j is not None:
        return "x^T (sum_k h_k X_k)^-1 x"
    if fl.exponents is None:
        return "x^T (sum_k h_k P_k) x"
    return f"x^T (sum_k h^alpha_k P_k) x (degree {int(fl.exponents[0].sum())} in h)"

def input_names_of(cert: Any, input_names: Sequence[str] | None = None) -> tuple[str, ...]:
    """The input names: given, the certificate's own (its evidence records them), else u or u1..um."""
    names = input_names or getattr(getattr(cert, "evidence", None), "input_names", None)
    if names:
        return tuple(str(n) for n in names)
    m = int(np.shape(cert.gains)[1]) if cert.gains is not None and np.ndim(cert.gains) == 3 else 1
    return ("u",) if m == 1 else tuple(f"u{k + 1}" for k in range(m))


def recorded_units(cert: Any, units: Mapping[str, str] | None = None) -> dict[str, str]:
    """The units the certificate's evidence records (the non-empty ones), overridden by ``units``."""
    ev = getattr(cert, "evidence", None)
    out: dict[str, str] = {}
    if ev is not None:
        pairs = list(zip(cert.state_names, getattr(ev, "state_units", ()) or ()))
        pairs += list(zip(getattr(ev, "input_names", ()) or (), getattr(ev, "input_units", ()) or ()))
        out = {str(n): str(u) for n, u in pairs if u}
    return {**out, **dict(units or {})}


def _title(cert: Any) -> str:
    if cert.verified:
        return "CONDITIONALLY CERTIFIED" if getattr(cert, "conditional", False) else "CERTIFIED"
    return "NOT CERTIFIED" + ("" if cert.status == "not certified" else f" ({cert.status})")


def _with(value: Any, unit: str) -> str:
    """An upper bound with its unit, rounded up (bounds, extents)."""
    return f"{fmt_up(value)} {unit}" if unit else fmt_up(value)


def claim_sentence(cert: Any, units: Mapping[str, str] | None = None,
                   input_names: Sequence[str] | None = None) -> str:
    """One sentence: what a verified certificate promises about trajectories ("" when not verified)."""
    if not cert.verified:
        return ""
    names = tuple(cert.state_names)
    inputs = input_names_of(cert, input_names)

    def on(ext: Mapping[str, float]) -> str:
        return ", ".join(f"${abs_tex(k)} \\le$ {_with(v, unit_for(k, names, units))}" for k, v in ext.items())

    sat = (" with the actuator clipping at " + ", ".join(
        f"${abs_tex(n)} \\le$ {_with(u, unit_for(n, names, units))}" for n, u in zip(inputs, cert.saturation["u_max"]))
        if cert.saturation else "")
    if cert.bounds and "outputs" in cert.bounds:  # (an L2-gain certificate's bounds hold "l2_gain": hinf.py)
        b = cert.bounds
        outs = "; ".join(f"${abs_tex(k)} \\le$ {_with(v, unit_for(k, names, units))}" for k, v in b["outputs"].items())
        start = (f"for the loop{sat} and $x_0$ with $x_0^\\top P x_0 \\le {fmt_down(cert.saturation['level'])}$ (its "
                 "region of attraction), " if cert.saturation else "")
        return (f"**Claim:** {start}$V(x(t)) \\le 1 + (V(x_0) - 1)\\,e^{{-\\alpha t}}$ with $V = x^\\top P x$ and "
                f"$\\alpha = {fmt_down(b['alpha'])}$ 1/s, so the ellipsoid $x^\\top P x \\le 1$ is invariant and "
                f"attracts; on it {outs}.")
    fl = result_of(cert)
    if isinstance(fl, FuzzyLyapunov):  # conditional on the rates
        roa = cert.region_of_attraction or {}
        premise = (f"|dh_k/dt| <= phi_k holds on Omega_c (proved by interval arithmetic: |dh_k/dt| <= "
                   f"{fmt_up(float(fl.proved_rate.max()))})" if fl.proved_rate is not None else
                   f"conditionally certified: assuming |dh_k/dt| <= phi_k on Omega_c (sampled at "
                   f"{fl.sample_points} points, not proved)")
        return (f"**Claim:** {premise}, with phi = {fl.membership_rate.tolist()}: every "
                f"trajectory that starts in x^T P x <= {fmt_down(fl.level)} stays in Omega_c = {{{_fuzzy_v(fl)} <= "
                f"{fmt_down(fl.level)}}} and tends to 0; on that start set {on(roa.get('extents', {}))}.")
    roa = cert.region_of_attraction
    level = cert.saturation["level"] if cert.saturation else (roa["level"] if roa else None)
    decay = (f", with $\\dot V \\le -2\\alpha V$, $\\alpha = {fmt_down(cert.decay_rate)}$ 1/s" if cert.decay_rate
             else "")
    if level is not None and level > 0:
        ext = f"; on it {on(roa['extents'])}" if roa and roa.get("extents") else ""
        joint = cert.family == "observer-based"  # V of the joint state z = (x, e = x - x_hat)
        what = "$z^\\top P z" if joint else "$x^\\top P x"
        of = (" (z = (x, e = x - x_hat): the plant state and the initial estimate's error together)" if joint else "")
        return (f"**Claim (region of attraction):** every trajectory of the loop{sat} that starts in "
                f"{what} \\le {fmt_down(level)}${of} stays in it and tends to 0{decay}{ext}.")
    return f"**Claim:** $V(x) = x^\\top P x$ decreases along every trajectory of the model{decay}."


def abs_tex(name: str) -> str:
    """``|name|`` in LaTeX (Greek state names as letters)."""
    greek = ("theta", "omega", "alpha", "phi", "delta", "sigma")
    return f"|\\{name}|" if name in greek else f"|{name}|"


def _seconds(t: float) -> str:
    return f"{fmt(t * 1e3, 3)} ms" if t < 1.0 else f"{fmt(t, 3)} s"


def _summary(cert: Any, units: Mapping[str, str] | None, inputs: Sequence[str]) -> list[tuple[str, str]]:
    names = tuple(cert.state_names)
    u_unit = unit_for(inputs[0], names, units) if inputs else ""
    rows = [("kind", cert.kind),
            ("relaxation", cert.relaxation + (f" (degree {cert.degree})" if cert.relaxation == "polya" else "")
             + (f": {cert.relaxation_reference}" if cert.relaxation_reference else "")),
            ("verified margin (re-check)", f"{fmt(cert.verified_margin)} (passes when >= {fmt(cert.tolerance)})"),
            ("solver margin t (scaled problem)", fmt(cert.margin)),
            ("solver", f"{cert.solver}: {cert.solver_status} ({_seconds(cert.solve_seconds)})")]
    if cert.decay_rate is not None:
        rows.append(("decay rate alpha (V' <= -2 alpha V)", f"{fmt_down(cert.decay_rate)} 1/s"))
    if cert.region is not None:
        for k, (lo, hi) in cert.region.items():
            unit = unit_for(k, names, units)
            rows.append((f"model's region: {k}", f"[{fmt(lo)}, {fmt(hi)}]" + (f" {unit}" if unit else "")))
    if cert.region_of_attraction:
        roa = cert.region_of_attraction
        var = "z" if cert.family == "observer-based" else "x"  # (the joint state of an observer-based loop)
        rows.append(("region of attraction", f"{var}^T P {var} <= {fmt_down(roa['level'])}"))
        rows += [(f"largest |{k}| on it", _with(v, unit_for(k, names, units))) for k, v in roa["extents"].items()]
    l2 = result_of(cert)
    if isinstance(l2, L2Gain):  # (a refused one records no bounds)
        rows.append(("L2 gain ||z||_2 / ||w||_2 from x(0) = 0", f"<= {fmt_up(l2.gamma)}"))
    if cert.bounds and "outputs" in cert.bounds:
        rows.append(("invariant ellipsoid", f"x^T P x <= 1, alpha = {fmt_down(cert.bounds['alpha'])} 1/s"))
        rows += [(f"certified bound on |{k}|", _with(v, unit_for(k, names, units)))
                 for k, v in cert.bounds["outputs"].items()]
        rows += [(f"largest |{k}| on the ellipsoid", _with(v, unit_for(k, names, units)))
                 for k, v in (cert.bounds.get("extents") or {}).items()]
    if cert.output_bound:
        ob = cert.output_bound
        unit = unit_for(ob["output"], names, units)
        rows.append((f"max |{ob['output']}| from x0", f"{_with(ob['achieved'], unit)} (asked <= "
                     f"{_with(ob['requested'], unit)})"))
    if cert.input_bound:
        ib = cert.input_bound
        rows.append((f"max |{', '.join(inputs)}| on the ellipsoid", f"{_with(ib['achieved'], u_unit)} (asked <= "
                     f"{_with(ib['requested'], u_unit)})"))
    if cert.saturation:
        sat = cert.saturation
        rows += [("saturation: the actuator's limit", ", ".join(f"|{n}| <= {_with(u, u_unit)}"
                                                               for n, u in zip(inputs, sat["u_max"]))),
                 ("saturation: linear region (no input saturates)", f"x^T P x <= {fmt(sat['linear_level'])}")]
        if not cert.region_of_attraction:
            rows.append(("saturation: region of attraction", f"x^T P x <= {fmt_down(sat['level'])}"))
    if cert.gain_bound:
        rows.append(("max_j ||K_j||_2", f"{fmt(cert.gain_bound['achieved'])} (asked <= "
                     f"{fmt(cert.gain_bound['requested'])})"))
    if cert.scaling and cert.scaling.get("method"):
        rows.append(("scaling that proved it", str(cert.scaling["method"])))
    return rows


def _lists(cert: Any, h: str) -> list[str]:
    L: list[str] = []
    if cert.reasons:
        L += [f"{h}# Reasons and caveats", ""] + [f"- {round_long_numbers(r)}" for r in cert.reasons] + [""]
    if cert.diagnosis:
        L += [f"{h}# Per-rule diagnosis", ""] + [f"- {round_long_numbers(d)}" for d in cert.diagnosis] + [""]
    if cert.conditions:
        L += [f"{h}# Re-checked LMIs", "", "Margin: the smallest eigenvalue of the equilibrated matrix; an LMI "
              f"passes when it is >= {fmt(cert.tolerance)}.", ""]
        L += table(["LMI", "margin", "passes"],
                   ([lab, "-" if m is None else format(float(m), ".3e"),
                     "yes" if m is not None and m >= cert.tolerance else "no"] for lab, m in cert.conditions))
        L.append("")
    return L


def _matrices(cert: Any, h: str, units: Mapping[str, str] | None, inputs: Sequence[str]) -> list[str]:
    names = tuple(cert.state_names)
    su = [unit_for(s, names, units) for s in names]
    L: list[str] = []
    rows_text = "Rows and columns are the states" + (
        "; entry (i, k) is in 1 / (unit of state i x unit of state k)" if any(su) else "") + "."
    heads = [named(s, u) for s, u in zip(names, su)]
    own = result_of(cert)
    fuzzy = own if isinstance(own, FuzzyLyapunov) else None
    if fuzzy is not None:  # V = x^T (sum_k h_k P_k) x: the P_k are the Lyapunov matrices, P only bounds them
        name = "X" if fuzzy.F_j is not None else "P"
        for k, Pk in enumerate(fuzzy.P_k):
            what = (f"of rule {k + 1} (V(x) = {_fuzzy_v(fuzzy)})" if fuzzy.exponents is None else
                    f"of the monomial h^{tuple(int(e) for e in fuzzy.exponents[k])} (V(x) = {_fuzzy_v(fuzzy)})")
            L += [f"{h}# Lyapunov matrix {name}_{k + 1} {what}", "",
                  rows_text, ""] + matrix_table(np.asarray(Pk, dtype=float), heads, heads,
                                                corner=f"{name}_{k + 1}") + [""]
    if cert.P is not None:
        title = (f"{h}# Inner-ellipsoid matrix P_hi (P_hi >= every P_k, so V(x) <= x^T P_hi x; not a Lyapunov "
                 "function of this loop)") if fuzzy is not None else (f"{h}# Lyapunov matrix P (V(z) = z^T P z, z = (x, e = x - x_hat))" if cert.family == "observer-based" else f"{h}# Lyapunov matrix P (V(x) = x^T P x)")
        L += [title, "", rows_text, ""]
        L += matrix_table(cert.P, heads, heads, corner="P") + [""]
    K = None if cert.gains is None else np.asarray(cert.gains, dtype=float)
    if K is not None and K.ndim == 3 and K.shape[2] == len(names):
        labels = list((cert.model or {}).get("labels") or [])
        if K.shape[0] != len(labels):
            labels = ["common gain"] if K.shape[0] == 1 else [f"rule {j + 1}" for j in range(K.shape[0])]
        u_units = [unit_for(n, names, units) for n in inputs]
        one = u_units[0] if len(set(u_units)) == 1 else ""
        cols = [f"{s} [{one}/" + (f"({u})" if "/" in u else u) + "]" if one and u else s for s, u in zip(names, su)]
        rows = [[f"{labels[j]}: {inputs[i] if i < len(inputs) else i + 1}", *K[j, i]]
                for j in range(K.shape[0]) for i in range(K.shape[1])]
        title = ("Gains K_j = F_j X_j^-1: the non-PDC law u = -F(h) X(h)^-1 x at each rule (between the rules it "
                 "is not their PDC blend)" if fuzzy is not None and fuzzy.F_j is not None else "Gains K_j (u = -K_j x)")
        L += [f"{h}# {title}", ""] + table(["rule: input", *cols], rows) + [""]
    return L


def certificate_markdown(cert: Any, *, units: Mapping[str, str] | None = None,
                         input_names: Sequence[str] | None = None, level: int = 2) -> str:
    """The certificate in Markdown: the verdict and its scope first, then tables of its numbers.

    Parameters
    ----------
    cert : Certificate
    units : mapping, optional
        ``{state or input name: unit}``; by default the units of the shipped plants' names.
    input_names : sequence of str, optional
        The inputs' names (default: the certificate's, else ``u``).
    level : int
        Heading level of the certificate's title (its sections one deeper).

    Returns
    -------
    str
        Markdown; its first line is ``## Certificate: CERTIFIED`` (``CONDITIONALLY CERTIFIED`` when it rests on a
        sampled assumption) or ``## Certificate: NOT CERTIFIED``.
    """
    h = "#" * level
    inputs = input_names_of(cert, input_names)
    units = recorded_units(cert, units)
    if cert.verified:
        verdict = ("**Verdict: conditionally certified** (the rate bound |dh_k/dt| <= phi_k on Omega_c is assumed: "
                   "sampled, not proved). " if getattr(cert, "conditional", False) else "**Verdict: certified.** ")
        verdict += (f"Every LMI passed the numpy re-check in the user's coordinates "
                   f"(smallest equilibrated eigenvalue {fmt(cert.verified_margin)} >= tolerance "
                   f"{fmt(cert.tolerance)}).")
    else:
        why = cert.reasons[0] if cert.reasons else cert.status
        verdict = f"**Verdict: NOT certified.** {round_long_numbers(why)}"
    L = [f"{h} Certificate: {_title(cert)}", "", verdict, "", f"**Scope:** {round_long_numbers(cert.scope)}", ""]
    claim = claim_sentence(cert, units, inputs)
    if claim:
        L += [claim, ""]
    L += [f"{h}# Summary", ""] + table(["item", "value"], _summary(cert, units, inputs)) + [""]
    L += _lists(cert, h) + _matrices(cert, h, units, inputs)
    return "\n".join(L).rstrip("\n") + "\n"


def certificate_html(cert: Any, **options: Any) -> str:
    """:func:`certificate_markdown` rendered to HTML (one ``<section class='certificate'>``)."""
    return "<section class='certificate'>" + render_html(certificate_markdown(cert, **options)) + "</section>"
