"""Markdown for people, rendered to HTML once.

Every report is written as one Markdown text; its HTML is that text rendered
by markdown-it-py (CommonMark with GFM tables, raw HTML escaped), with the
figures the text names embedded as base64 PNG. The helpers here round
numbers for a reader (4 significant digits), build tables whose cells never
break the row (``|`` escaped as ``\\|``, one line per cell), and attach units
to names.

Examples
--------
>>> fmt(1.0471975511965976)
'1.047'
>>> table(["state", "bound [m]"], [["x", 0.000501187], ["a|b", None]])
['| state | bound [m] |', '|---|---|', '| x | 0.0005012 |', '| a\\\\|b | - |']
>>> round_long_numbers("pi is 3.141592653589793, e is 2.71828.")
'pi is 3.142, e is 2.71828.'
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Iterable, Mapping, Sequence
from decimal import ROUND_CEILING, ROUND_FLOOR, Decimal
from typing import Any

import numpy as np

from ._display import unit_of

__all__ = ["fmt", "fmt_value", "cell", "table", "matrix_table", "round_long_numbers", "named", "unit_for",
           "units_for", "render_html", "html_document", "latex_mathml", "quantity", "tex_fragments", "DIGITS",
           "MAX_DIGITS"]

#: Significant digits of a number written for a reader.
DIGITS = 4
#: No number in a report keeps more significant digits than this (:func:`round_long_numbers`).
MAX_DIGITS = 6

#: Units of input names of the shipped plants that :func:`tsfuzzy._display.unit_of` does not know.
_INPUT_UNITS = {"F": "N"}

_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?!\w)(?!\.\d)")


def fmt(value: Any, digits: int = DIGITS) -> str:
    """A number for a reader: ``digits`` significant digits, "-" for None."""
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value)) if abs(int(value)) < 10 ** MAX_DIGITS else format(float(value), f".{digits}g")
    x = float(value)
    if not np.isfinite(x):
        return str(x)
    return format(x, f".{digits}g")


def _rounded(value: Any, digits: int, up: bool) -> str:
    """``digits`` significant digits of the float's exact (binary) value, rounded towards +inf or -inf."""
    x = float(value)
    if not np.isfinite(x) or x == 0.0:
        return fmt(x, digits)
    exact = Decimal(x)  # the float exactly: no rounding before the directed one
    quantum = Decimal(1).scaleb(exact.adjusted() - (digits - 1))
    r = exact.quantize(quantum, rounding=ROUND_CEILING if up else ROUND_FLOOR)
    return format(float(r), f".{digits}g")  # the nearest double to r prints as r at these digits


def fmt_up(value: Any, digits: int = DIGITS) -> str:
    """An upper bound for a reader, rounded up, so that "<= fmt_up(b)" stays true ("-" for None)."""
    return "-" if value is None else _rounded(value, digits, True)


def fmt_down(value: Any, digits: int = DIGITS) -> str:
    """A certified level or rate, rounded down, so that the set or rate printed is no more than certified."""
    return "-" if value is None else _rounded(value, digits, False)


def fmt_value(value: Any, digits: int = DIGITS) -> str:
    """Any value on one line: numbers rounded, sequences and mappings written out, text kept."""
    if isinstance(value, str):
        return round_long_numbers(value)
    if isinstance(value, Mapping):
        return "; ".join(f"{k}: {fmt_value(v, digits)}" for k, v in value.items())
    if isinstance(value, np.ndarray) or isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt_value(v, digits) for v in np.asarray(value, dtype=object).ravel()) + "]"
    if value is None or isinstance(value, (int, float, np.integer, np.floating, bool, np.bool_)):
        return fmt(value, digits)
    return round_long_numbers(str(value))


def _significant(token: str) -> int:
    mantissa = re.split("[eE]", token)[0].lstrip("+-")
    digits = mantissa.replace(".", "").lstrip("0")
    return len(digits if "." in mantissa else digits.rstrip("0"))


def round_long_numbers(text: str, max_digits: int = MAX_DIGITS) -> str:
    """``text`` with every number of more than ``max_digits`` significant digits rounded to :data:`DIGITS`."""
    def repl(m: re.Match) -> str:
        tok = m.group(0)
        return fmt(float(tok)) if _significant(tok) > max_digits else tok

    return _NUMBER.sub(repl, str(text))


def cell(value: Any) -> str:
    """A table cell: one line, numbers rounded, ``|`` escaped as ``\\|``."""
    text = value if isinstance(value, str) else fmt_value(value)
    text = " ".join(round_long_numbers(text).split())
    return text.replace("\\|", "|").replace("|", "\\|") or " "


def table(header: Sequence[Any], rows: Iterable[Sequence[Any]]) -> list[str]:
    """The lines of a Markdown table; every row padded or cut to the header's width."""
    head = [cell(h) for h in header]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [cell(c) for c in row][: len(head)]
        cells += [" "] * (len(head) - len(cells))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def matrix_table(M: Any, row_names: Sequence[str], col_names: Sequence[str], corner: str = "") -> list[str]:
    """A matrix as a table: one row per row of ``M``, one column per column, entries rounded."""
    A = np.atleast_2d(np.asarray(M, dtype=float))
    return table([corner, *col_names], ([row_names[i], *A[i]] for i in range(A.shape[0])))


def unit_for(name: str, state_names: Sequence[str] = (), units: Mapping[str, str] | None = None) -> str:
    """The unit of a state or input: the user's ``units`` first, then the shipped plants' names; "" unknown."""
    if units and name in units:
        return str(units[name])
    return unit_of(name, state_names) or _INPUT_UNITS.get(name, "")


def units_for(names: Iterable[str], state_names: Sequence[str] = (),
              units: Mapping[str, str] | None = None) -> dict[str, str]:
    """{name: unit} for ``names`` (see :func:`unit_for`)."""
    return {n: unit_for(n, state_names, units) for n in names}


def quantity(value: float, unit: str, digits: int = 3, rounding: str = "nearest") -> str:
    """A value with its unit for a reader, metres below 0.1 in millimetres (0.0025 m -> "2.50 mm").

    ``rounding``: "nearest", or "up" for an upper bound (a tube, "<= 2.50 mm" stays true) and "down" for
    what a certificate covers (a set's extent, a setpoint rate: never more than certified).

    Examples
    --------
    >>> quantity(0.0025, "m"), quantity(0.045, "m/s"), quantity(100.0, "V"), quantity(0.3, "")
    ('2.50 mm', '45.0 mm/s', '100 V', '0.300')
    >>> quantity(0.00249449, "m", rounding="up"), quantity(0.00249951, "m", rounding="down")
    ('2.50 mm', '2.49 mm')
    """
    x = float(value)
    if unit in ("m", "m/s") and 0 < abs(x) < 0.1:
        x, unit = x * 1e3, "mm" + unit[1:]
    if rounding != "nearest" and np.isfinite(x) and x != 0.0:
        x = float(_rounded(x, digits, rounding == "up"))
    text = f"{x:#.{digits}g}".rstrip(".")
    return f"{text} {unit}" if unit else text


#: the plain-text math of the library's sentences (caveats, scopes) and its LaTeX, for a report's page
_TEX = [
    (re.compile(r"\|\|([A-Za-z]\w*)\|\|"), r"$\\lVert \1\\rVert$"),              # ||K||, ||B_i||
    (re.compile(r"\|lambda\|"), r"$|\\lambda|$"),                                   # |lambda|
    (re.compile(r"\b([xe])\^T P_(\w+) \1\b"), r"$\1^\\top P_{\\mathrm{\2}} \1$"),  # e^T P_final e
    (re.compile(r"\b([xe])\^T P \1\b"), r"$\1^\\top P \1$"),                        # x^T P x
    (re.compile(r"e\^\(-2 alpha t\)"), r"$e^{-2\\alpha t}$"),                       # e^(-2 alpha t)
    (re.compile(r"e\^\(-alpha t\)"), r"$e^{-\\alpha t}$"),                          # e^(-alpha t)
    (re.compile(r" <= "), " ≤ "), (re.compile(r" >= "), " ≥ "),
]


def tex_fragments(text: str) -> str:
    """A sentence's plain-text math as inline LaTeX (``$...$``, MathML on the page), for a report's reader.

    The sentences themselves (a certificate's reasons and scope, the verdict line) stay plain text: they are
    read on a terminal and in certificate.json. Only known fragments are written as math.

    Examples
    --------
    >>> print(tex_fragments("||K|| = 1.2e+04 and x^T P x <= 1, |lambda| = 5"))
    $\\lVert K\\rVert$ = 1.2e+04 and $x^\\top P x$ ≤ 1, $|\\lambda|$ = 5
    """
    for pattern, tex in _TEX:
        text = pattern.sub(tex, text)
    return text


def named(name: str, unit: str) -> str:
    """``name [unit]``, or the name alone when the unit is unknown."""
    return f"{name} [{unit}]" if unit else name


def _math(state: Any, silent: bool) -> bool:
    """Inline math ``$...$`` (LaTeX, no space inside either dollar): one token, rendered to MathML."""
    src, start = state.src, state.pos
    if src[start] != "$" or start + 1 >= state.posMax or src[start + 1] in " $":
        return False
    end = src.find("$", start + 1)
    if end < 0 or end >= state.posMax or src[end - 1] == " " or src[end + 1:end + 2].isdigit():
        return False
    if not silent:
        state.push("math_inline", "math", 0).content = src[start + 1:end].replace("\\|", "|")
    state.pos = end + 1
    return True


def latex_mathml(latex: str) -> str:
    """MathML of a LaTeX formula (latex2mathml: the page needs no script and no network)."""
    from latex2mathml.converter import convert

    return convert(latex)


def _parser() -> Any:
    from markdown_it import MarkdownIt  # on first render (import tsfuzzy stays fast)

    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    md.inline.ruler.before("escape", "math_inline", _math)
    md.add_render_rule("math_inline", lambda self, tokens, idx, options, env: latex_mathml(tokens[idx].content))
    return md


def render_html(text: str, figures: Mapping[str, bytes] | None = None) -> str:
    """The HTML of a Markdown text; images naming a key of ``figures`` get it as an embedded PNG.

    A heading "Certificate: ..." is coloured by its verdict (red when it says NOT, else green).
    """
    md = _parser()
    tokens = md.parse(text)
    figures = figures or {}
    for k, tok in enumerate(tokens):
        title = tokens[k + 1].content if tok.type == "heading_open" and k + 1 < len(tokens) else ""
        if title.startswith("Certificate: "):
            tok.attrSet("style", "color:#b42318" if "NOT" in title else "color:#1a7f37")
        for child in tok.children or ():
            src = child.attrGet("src") if child.type == "image" else None
            if isinstance(src, str) and src in figures:
                child.attrSet("src", "data:image/png;base64," + base64.b64encode(figures[src]).decode())
    return md.renderer.render(tokens, md.options, {})


# A wide table scrolls inside its own box (display:block), never the page.
_STYLE = ("body{font-family:sans-serif;max-width:1000px;margin:auto;padding:0 1em;line-height:1.4}"
          "table{border-collapse:collapse;margin:0.5em 0;display:block;max-width:100%;overflow-x:auto}"
          "td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}th{background:#f4f4f4}img{max-width:100%}"
          "h1{margin:0.4em 0 0.2em}blockquote{border:2px solid #1a7f37;border-radius:6px;margin:0.5em 0;"
          "padding:0.1em 1em;background:#f6fff8}blockquote.not{border-color:#b42318;background:#fff6f5}"
          "details{margin:0.5em 0;color:#444}")

# Counts the images that loaded (a headless browser reads these attributes back).
_SCRIPT = ("<script>window.addEventListener('load',function(){var n=0;for(var i of document.images)"
           "{if(i.complete&&i.naturalWidth>0)n++;}document.body.setAttribute('data-images-loaded',n);"
           "document.body.setAttribute('data-images-total',document.images.length);});</script>")


def html_document(title: str, text: str, figures: Mapping[str, bytes] | None = None) -> str:
    """A self-contained HTML page: the rendered Markdown with its figures embedded."""
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'>"
            f"<title>{html.escape(title)}</title><style>{_STYLE}</style>{_SCRIPT}</head>"
            f"<body>{render_html(text, figures)}</body></html>")
