"""``tsfuzzy`` command line: ``tsfuzzy paper``, ``tsfuzzy design FILE|NAME``, ``tsfuzzy designs``, ``tsfuzzy verify``.

Exit status: 0 success (for ``design``: certified, and no validation run
contradicts the certificate); 1 not certified, or a validation run
contradicts it (named in the verdict line); 2 bad input (one line on stderr
naming the file, key or argument); 3 an internal error (one line on stderr,
the traceback in ``error.log`` in the output directory).
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from pathlib import Path

from .._version import __version__
from ..exceptions import TsfuzzyError
from .verify import add_verify_parser

__all__ = ["main"]


def _progress(msg: str) -> None:
    print(f"[tsfuzzy] {msg}", flush=True)


def _cmd_paper(args) -> int:
    from ..reports.paper import paper_runs, response_metrics, simulate_run, write_paper_figures, PAPER_GAINS

    results = {}
    for run in paper_runs():
        t0 = time.perf_counter()
        sim = simulate_run(run)
        results[run.key] = (run, sim, response_metrics(sim, PAPER_GAINS["setpoint_m"]))
        _progress(f"simulated {run.title} in {time.perf_counter() - t0:.1f} s")
    files = write_paper_figures(results, args.out)
    _progress(f"report: {files[-1]}")
    return 0


def _cmd_design(args) -> int:
    from .design import run_design_file

    bars = bool(args.progress) or sys.stderr.isatty()  # progress bars on stderr only: never in the report
    return run_design_file(args.file, args.out, progress=_progress, bars=bars)


def _cmd_designs(args) -> int:
    from ..design.shipped import design_summary, shipped_designs

    if getattr(args, "reference", False):  # the design-file reference, generated from the loader's own tables
        from ..design.reference import design_file_reference

        print(design_file_reference(heading_level=1))
        return 0
    names = shipped_designs()
    if not names:
        print("tsfuzzy: error: no shipped designs found (no designs folder next to the package)", file=sys.stderr)
        return 2
    width = max(map(len, names))
    for name, path in names.items():
        print(f"{name:<{width}}  {design_summary(path)}")
    return 0


#: Where ``tsfuzzy design --help`` sends a reader for the format of a design file.
DESIGN_FILE_REFERENCE = ("The design-file format (every table and key) is in the design-file reference: "
                         "tsfuzzy designs --reference prints it (the docs site's design-file page, "
                         "docs/design-file.md, is the same text), and the docstring of tsfuzzy.design.spec "
                         "(python -m pydoc tsfuzzy.design.spec).")


class _Parser(argparse.ArgumentParser):
    """argparse, with its usage errors as one line on stderr (exit 2)."""

    def error(self, message):
        self.exit(2, f"tsfuzzy: error: {' '.join(message.split())} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="tsfuzzy",
        description="Design and certify Takagi-Sugeno fuzzy controllers with LMIs.",
    )
    p.add_argument("--version", action="version", version=f"tsfuzzy {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    paper = sub.add_parser("paper", help="reproduce the seed paper's Figures 2-11 (PID, SMC on the servo)",
                           description="Simulate the seed's PID and SMC scenarios and write figures and paper.md.")
    paper.add_argument("--out", type=Path, default=Path("out/paper"), help="output folder (default out/paper)")
    paper.set_defaults(func=_cmd_paper)
    design = sub.add_parser("design", help="run a design file: gains, certificate, validation, report",
                            description="Run the pipeline of a designs/*.toml file and write report.md, "
                                        "report.html, certificate.json and figures. Exit 0 certified, "
                                        "and every validation run agrees or is not covered by the "
                                        "certificate; 1 not certified, or a run contradicts it; 2 bad input; "
                                        "3 internal error (traceback in OUT/error.log).",
                            epilog="FILE is a path, or the name of a shipped design (e.g. lugre_saturated; "
                                   "tsfuzzy designs lists them), run from any directory. "
                                   + DESIGN_FILE_REFERENCE)
    design.add_argument("file", metavar="FILE", help="a design file (TOML), or the name of a shipped design")
    design.add_argument("--out", type=Path, default=None, help="output folder (default out/<design name>)")
    design.add_argument("--progress", action="store_true",
                        help="progress bars on stderr during the validation and a [robustness] sweep (default: "
                             "only when stderr is a terminal)")
    design.set_defaults(func=_cmd_design)
    designs = sub.add_parser("designs", help="list the shipped designs (name and what each one is)",
                             description="List the design files shipped with tsfuzzy, one line each: its name "
                                         "(for tsfuzzy design NAME) and the first sentence of its description.")
    designs.add_argument("--reference", action="store_true",
                         help="print the design-file reference instead: every table and key, what it means, its "
                              "allowed values and default (generated from the loader's own tables)")
    designs.set_defaults(func=_cmd_designs)
    add_verify_parser(sub)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (TsfuzzyError, ValueError, TypeError, OSError) as exc:
        print(f"tsfuzzy: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - one line, the traceback in a log
        log = Path(getattr(args, "out", None) or ".") / "error.log"
        try:
            log.parent.mkdir(parents=True, exist_ok=True)
            log.write_text(traceback.format_exc())
            where = f"the traceback is in {log}"
        except OSError:
            where = "no log could be written"
        print(f"tsfuzzy: internal error: {type(exc).__name__}: {' '.join(str(exc).split())} ({where})",
              file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
