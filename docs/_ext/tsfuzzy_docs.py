"""Sphinx directives that generate pages from the code, so that they cannot drift from it.

``design-file-reference``
    every table and key of a design file, from :func:`tsfuzzy.design.reference.design_file_reference`
    (the loader's own key tables), parsed as Markdown (use it in a MyST page);
``cli-help``
    the argparse help of ``tsfuzzy`` and of each of its sub-commands, from
    :func:`tsfuzzy.cli.main.build_parser`;
``api-reference``
    an autosummary table and an autodoc entry for every name of ``tsfuzzy.__all__``
    (use it in a reST page).
"""

from __future__ import annotations

import argparse
import re
import inspect
import os

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

#: the API reference's sections: a public name listed in none of them goes to "Other names", so none is lost
API_GROUPS: dict[str, tuple[str, ...]] = {
    "Friction models": ("CoulombViscous", "Stribeck", "LuGre"),
    "Plants": ("Plant", "NonlinearPlant", "DCMotor", "Servo", "FrictionMass", "inverted_pendulum"),
    "Controllers": ("Controller", "Feedback", "StateFeedback", "PID", "SlidingMode", "PDC"),
    "Simulation": ("simulate", "Simulation", "Reference", "Constant", "Step", "SetpointRamp"),
    "Takagi-Sugeno models": ("QuasiLPV", "SchedulingVariable", "TSModel", "Rule", "sector_model", "local_model",
                             "discretize", "quasi_lpv", "friction_disturbance_model", "closed_loop_model",
                             "pendulum_sector_model", "pendulum_two_rule_model"),
    "Gains and certificates": ("Gains", "rulewise_lqr", "certify", "synthesize", "Design", "Certificate",
                               "CERTIFICATE_SCHEMA", "RELAXATIONS"),
    "Sweeps and robustness": ("feasibility_map", "FeasibilityMap", "sweep", "robust_certification", "RobustMap"),
    "Reports and interoperability": ("write_report", "to_iosystem"),
    "Exceptions": ("TsfuzzyError", "ParameterError", "ShapeError", "RegionError", "NotStabilizableError",
                   "NoExactModelError", "NotEnclosableError", "SolverNotInstalledError", "UnknownRelaxationError",
                   "SimulationError", "DesignFileError", "ArgumentTypeError", "UnknownNameError", "ImmutableError"),
}

#: data (not callables): where their ``#:`` documentation lives
_DATA_HOME = {"RELAXATIONS": "tsfuzzy.lmi.relaxations", "CERTIFICATE_SCHEMA": "tsfuzzy.certificates.core.certificate_schema",
              "__version__": "tsfuzzy._version"}


def api_names() -> dict[str, list[str]]:
    """``tsfuzzy.__all__`` by section, in the order of :data:`API_GROUPS`, the ungrouped ones last."""
    import tsfuzzy

    public = [n for n in tsfuzzy.__all__ if n != "__version__"]
    grouped = {title: [n for n in names if n in public] for title, names in API_GROUPS.items()}
    seen = {n for names in grouped.values() for n in names}
    rest = [n for n in public if n not in seen]
    if rest:
        grouped["Other names"] = rest
    return {t: ns for t, ns in grouped.items() if ns}


def data_doc(name: str) -> list[str]:
    """The ``#:`` documentation comment of a public data name, read from the module that defines it."""
    from sphinx.pycode import ModuleAnalyzer

    home = _DATA_HOME[name]
    docs = ModuleAnalyzer.for_module(home).find_attr_docs()
    return list(docs.get(("", name), []))


def _api_lines() -> list[str]:
    import tsfuzzy

    lines: list[str] = []
    for title, names in api_names().items():
        lines += [title, "-" * len(title), "", ".. autosummary::", "   :nosignatures:", ""]
        lines += [f"   tsfuzzy.{n}" for n in names]
        lines.append("")
        for n in names:
            obj = getattr(tsfuzzy, n)
            if inspect.isclass(obj):
                if issubclass(obj, BaseException):
                    lines += [f".. autoexception:: tsfuzzy.{n}", "   :show-inheritance:", ""]
                else:
                    lines += [f".. autoclass:: tsfuzzy.{n}", "   :members:", "   :show-inheritance:", ""]
            elif callable(obj):
                lines += [f".. autofunction:: tsfuzzy.{n}", ""]
            else:  # data: its ``#:`` comment in the module that defines it
                lines += [f".. py:data:: tsfuzzy.{n}", ""]
                lines += [f"   {line}" for line in data_doc(n)] + [""]
    return lines


class APIReference(SphinxDirective):
    """Every public name of tsfuzzy, grouped, with its docstring."""

    def run(self):
        node = nodes.section()
        node.document = self.state.document
        nested_parse_with_titles(self.state, StringList(_api_lines(), source="tsfuzzy.__all__"), node)
        return node.children


class DesignFileReference(SphinxDirective):
    """The design-file reference, generated from the loader's key tables."""

    option_spec = {"heading-level": int}

    def run(self):
        from tsfuzzy.design.reference import design_file_reference

        text = design_file_reference(self.options.get("heading-level", 2))
        node = nodes.section()
        node.document = self.state.document
        self.state.nested_parse(StringList(text.splitlines(), source="tsfuzzy.design.reference"),
                                self.content_offset, node)
        return node.children


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


class CLIHelp(SphinxDirective):
    """``tsfuzzy --help`` and ``tsfuzzy COMMAND --help`` as literal blocks, from the parser the CLI runs."""

    optional_arguments = 1

    def run(self):
        from tsfuzzy.cli.main import build_parser

        old = os.environ.get("COLUMNS")
        os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal's width: a fixed one for the page
        try:
            parser = build_parser()
            which = self.arguments[0] if self.arguments else None
            if which is None:
                text = parser.format_help()
            else:
                text = _subparsers(parser)[which].format_help()
        finally:
            if old is None:
                del os.environ["COLUMNS"]
            else:
                os.environ["COLUMNS"] = old
        block = nodes.literal_block(text, text)
        block["language"] = "text"
        return [block]


class CLICommands(SphinxDirective):
    """The help of every sub-command not described elsewhere on the page (so a new one is never missing)."""

    option_spec = {"described": str}

    def run(self):
        from tsfuzzy.cli.main import build_parser

        described = set((self.options.get("described") or "design verify paper").split())
        out = []
        old = os.environ.get("COLUMNS")
        os.environ["COLUMNS"] = "100"
        try:
            for name, parser in _subparsers(build_parser()).items():
                if name in described:
                    continue
                out.append(nodes.rubric("", f"tsfuzzy {name}"))
                text = parser.format_help()
                block = nodes.literal_block(text, text)
                block["language"] = "text"
                out.append(block)
        finally:
            if old is None:
                del os.environ["COLUMNS"]
            else:
                os.environ["COLUMNS"] = old
        return out or [nodes.paragraph("", "None: the commands above are all of them.")]


def cli_commands() -> list[str]:
    """The sub-commands of ``tsfuzzy``, from its parser."""
    from tsfuzzy.cli.main import build_parser

    return list(_subparsers(build_parser()))


_LITERAL = re.compile(r"(``.*?``|:[\w:.-]+:`[^`]*`|`[^`]*`_?|\$[^$]*\$)")


def _escape_bars(line: str) -> str:
    """``|x|`` in plain text is the project's notation for a norm, not a reST substitution: escape it."""
    parts = _LITERAL.split(line)
    return "".join(p if i % 2 else p.replace("|", "\\|") for i, p in enumerate(parts))


def escape_ascii_math(app, what, name, obj, options, lines):
    """autodoc-process-docstring: the docstrings write math in ASCII (``|u| <= 100``); keep it as text.

    Bars outside inline literals, doctest blocks and literal blocks are escaped, so that
    reST does not read ``|u|`` as a substitution reference.
    """
    in_doctest = False
    literal_indent = None
    for i, line in enumerate(lines):
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if stripped and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if stripped.startswith(">>>"):
            in_doctest = True
        elif not stripped:
            in_doctest = False
        if in_doctest:
            continue
        if stripped.startswith(("+-", "+=")) or (stripped.startswith("|") and stripped.endswith("|")
                                                  and stripped.count("|") > 2 and "--" in stripped):
            continue
        lines[i] = _escape_bars(line)
        if stripped.startswith((".. math::", ".. code", ".. literalinclude", ".. parsed-literal")):
            literal_indent = indent  # the directive's content is not reST text
            lines[i] = line
        elif stripped.endswith("::") and not stripped.startswith(".."):
            literal_indent = indent


def setup(app):
    app.connect("autodoc-process-docstring", escape_ascii_math, priority=400)
    app.add_directive("api-reference", APIReference)
    app.add_directive("design-file-reference", DesignFileReference)
    app.add_directive("cli-help", CLIHelp)
    app.add_directive("cli-commands", CLICommands)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
