"""The top of a design report: what is guaranteed, for which set, with units, and the caveats in plain words.

A reader sees first a boxed verdict (certified or not, the guarantee in one
sentence with its units, the certified set against the model's region, the
validation), then each caveat with what to do about it. The command line's
verdict line and exit status are kept at the end of the report as a table
(:func:`command_line_markdown`), not as body text.
"""

from __future__ import annotations

from typing import Any

from .._markdown import fmt, quantity, round_long_numbers, table, tex_fragments
from ..certificates.core.caveats import advice, certified_set, set_is_empty
from ..certificates.core.markdown import abs_tex
from ..certificates.core.results import GuaranteedCost, L2Gain, result_of

__all__ = ["summary_markdown", "command_line_markdown"]


def _head(result: Any) -> str:
    cert = result.certificate
    if set_is_empty(cert):
        return "Certificate: **NOT certified** (the certified set is empty)"
    if not cert.verified:
        return "Certificate: **NOT certified**"
    return "Certificate: **conditionally certified**" if cert.conditional else "Certificate: **certified**"


def _input_limit(result: Any, units: dict[str, str]) -> str:
    sat = result.certificate.saturation
    if not sat:
        return ""
    uname = result.plant.input_names[0]
    what = "amplifier" if units.get(uname) == "V" else "actuator"
    return f", {what} clipped at ±{quantity(max(sat['u_max']), units.get(uname, ''))}"


def _set_text(result: Any, units: dict[str, str]) -> str:
    parts = []
    for k, e, half in certified_set(result.ts.region, result.certificate):
        share = (f" ({quantity(100 * e / half, '%', rounding='down')} of the model's "
                 f"{quantity(half, units.get(k, ''))})" if half else "")
        parts.append(f"${abs_tex(k)} \\le$ {quantity(e, units.get(k, ''), rounding='down')}{share}")
    return ", ".join(parts)


def _guarantee(result: Any, units: dict[str, str]) -> str:
    """The guarantee in one sentence, its numbers with units."""
    cert, spec = result.certificate, result.spec
    b = cert.bounds or {}
    if b.get("outputs"):
        name, bound = next(iter(b["outputs"].items()))
        unit = units.get(name, "")
        rate = spec.model.setpoint_rate
        if rate is not None:
            return (f"tube $|{name} - r(t)| \\le$ {quantity(bound, unit, rounding='up')} for setpoints moving at "
                    f"$\\le$ {quantity(rate, unit + '/s' if unit else '', rounding='down')}"
                    + _input_limit(result, units))
        return f"final bound $|{name} - r| \\le$ {quantity(bound, unit, rounding='up')}" + _input_limit(result, units)
    family_result = result_of(cert)
    if isinstance(family_result, L2Gain):
        return f"L2 gain $\\lVert z\\rVert_2 \\le {fmt(family_result.gamma)}\\,\\lVert w\\rVert_2$ from $x(0) = 0$"
    if isinstance(family_result, GuaranteedCost):
        return f"guaranteed cost $J \\le$ {fmt(family_result.bound)} from x0" + _input_limit(result, units)
    decay = f" with decay rate $\\alpha =$ {fmt(cert.decay_rate)} 1/s" if cert.decay_rate else ""
    if cert.region_of_attraction:
        return "every start in the region of attraction tends to 0" + decay + _input_limit(result, units)
    return "the model's origin is stable" + decay + _input_limit(result, units)


def _validation(result: Any, units: dict[str, str]) -> str:
    s = result.validation_summary
    if not s:
        return "Validation: not run (no finite gains)."
    text = f"Validation on the true plant: **{s['verdict']}**"
    if s["verdict"] in ("agrees", "contradicts"):
        text += f" ({s['agrees']} of {s['runs']} runs within the certificate"
        text += f", {s['not_covered']} not covered)" if s.get("not_covered") else ")"
    else:
        text += f" ({s['runs']} runs)"
    if s.get("peak_u") is not None:
        uu = units.get(result.plant.input_names[0], "")
        lim = s.get("u_limit")
        text += f"; peak |u| {quantity(s['peak_u'], uu)}" + (
            "" if lim is None or isinstance(lim, list) else f" (limit {quantity(lim, uu)})")
    return text + "."


def summary_markdown(result: Any, units: dict[str, str]) -> list[str]:
    """The report's first lines: the verdict box and the caveats, each with what to do about it."""
    cert = result.certificate
    L = []
    if cert.verified and not set_is_empty(cert):
        L.append(f"> {_head(result)}: {_guarantee(result, units)}.")
        where = _set_text(result, units)
        if where:
            L += [">", f"> Certified set (the starts it covers): {where}."]
    else:
        why = cert.reasons[0] if cert.reasons else cert.status
        L.append(f"> {_head(result)}: {round_long_numbers(why)}")
    L += [">", f"> {_validation(result, units)}", ""]
    notes = [r[len("caveat: "):] for r in cert.reasons if r.startswith("caveat: ")]
    if set_is_empty(cert):
        notes.insert(0, "the region of attraction is the origin alone: no start but the equilibrium is certified")
    if cert.verified and notes:
        L += ["**Caveats** (the certificate is true, but read these before building it):", ""]
        for n in notes:
            todo = advice(n)
            L.append(f"- {tex_fragments(round_long_numbers(n))}." + (f" *What to do:* {tex_fragments(todo)}."
                                                                     if todo else ""))
        L.append("")
    return L


def command_line_markdown(result: Any) -> list[str]:
    """The command line's verdict line and exit status, as a table."""
    code = result.exit_status
    meaning = "certified, no run contradicts it" if code == 0 else "not certified, or a run contradicts it"
    return (["## Command line", ""] + table(["item", "value"], [["verdict line", result.verdict_line()],
                                                               ["exit status", f"{code} ({meaning})"]]) + [""])
