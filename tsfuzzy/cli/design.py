"""``tsfuzzy design FILE``: run a design file (or a shipped design by name), write its report, print the verdict.

Exit status: 0 certified and no validation run contradicts the
certificate; 1 not certified, or a run contradicts it (named in the verdict
line); 2 bad input (one line on stderr naming the key or file); 3 an
internal error (one line on stderr, the traceback in ``OUT/error.log``).
"""

from __future__ import annotations

import sys
import traceback
from pathlib import Path
from typing import Callable

from ..design import pipeline
from ..design.shipped import resolve_design
from ..design.spec import load_design
from ..exceptions import DesignFileError, TsfuzzyError
from ..reports.design_report import write_design_report

__all__ = ["run_design_file"]


def _error(msg: str | Exception) -> None:
    """One line on stderr."""
    print("tsfuzzy: error: " + " ".join(str(msg).split()), file=sys.stderr, flush=True)


def _writable(out: Path) -> str | None:
    """None when ``out`` can be created and written, else why not."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".tsfuzzy-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        return f"cannot write the output directory {out}: {exc.strerror or exc}"
    return None


def _internal(exc: BaseException, out: Path) -> int:
    log = out / "error.log"
    try:
        log.write_text(traceback.format_exc())
        where = f"the traceback is in {log}"
    except OSError:
        where = "no log could be written"
    print(f"tsfuzzy: internal error: {type(exc).__name__}: {' '.join(str(exc).split())} ({where})",
          file=sys.stderr, flush=True)
    return 3


class _Say:
    """The stage lines' printer, with ``bars``: whether the pipeline draws progress bars (on stderr)."""

    def __init__(self, say: Callable[[str], None], bars: bool):
        self.say, self.bars = say, bars

    def __call__(self, msg: str) -> None:
        self.say(msg)


def run_design_file(path: str | Path, out: str | Path | None = None,
                    progress: Callable[[str], None] | None = None, *, bars: bool = False) -> int:
    """Run a design file, write its report into ``out`` (default ``out/<name>``) and return the exit status.

    Parameters
    ----------
    path : str or Path
        The design file (TOML), or the name of a shipped design
        (:func:`~tsfuzzy.design.shipped.resolve_design`).
    out : str or Path, optional
        The output folder.
    progress : callable, optional
        Receives one line per stage, the report's path and the verdict line (default: ``print``).
    bars : bool
        Draw tqdm progress bars on stderr during the long steps (the
        validation's simulations, a ``[robustness]`` sweep); never in the
        report files.

    Returns
    -------
    int
        0, 1, 2 or 3 (see the module notes).
    """
    say = _Say(progress or print, bool(bars))
    try:
        path = resolve_design(path)
        spec = load_design(path)
    except DesignFileError as exc:
        _error(exc)
        return 2
    folder = Path(out) if out is not None else Path("out") / spec.name
    why = _writable(folder)
    if why:
        _error(why)
        return 2
    try:
        result = pipeline.run_design(spec, progress=say)
        files = write_design_report(result, folder)
    except DesignFileError as exc:
        _error(exc)
        return 2
    except TsfuzzyError as exc:
        if not isinstance(exc, ValueError):  # e.g. a SimulationError: not the input's fault
            return _internal(exc, folder)
        _error(f"{path}: {exc}")  # ParameterError, ShapeError, RegionError...: a bad value in the file
        return 2
    except Exception as exc:  # noqa: BLE001 - the CLI's promise: one line, the traceback in a log
        return _internal(exc, folder)
    say(f"report: {files['report.md']}")
    say("verdict: " + result.verdict_line())
    return result.exit_status
