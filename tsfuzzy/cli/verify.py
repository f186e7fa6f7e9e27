"""``tsfuzzy verify certificate.json``: redo the numpy re-check of every LMI and every stated number from the file.

Every LMI is rebuilt from the file's matrices; every bound, extent, level,
rate, achieved value and stated margin is recomputed and compared; the
nested certificates of a design run (``final``, ``comparisons``) are
re-checked whole; fields that are records or premises, not claims, are
named as such (:mod:`tsfuzzy.certificates.report_fields`).

Exit status: 0 every condition passes; 1 one fails (named on stdout), or the
file holds no solved point to re-check; 2 the file is malformed (unreadable,
not JSON, a schema violation, arrays that do not fit together: one line on
stderr naming the key), its kind cannot be re-checked from a file yet, or
it states something the re-check does not cover (each named; never 0). A
failing condition wins over a field not covered: 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

__all__ = ["add_verify_parser", "run_verify", "exit_status"]


def add_verify_parser(sub) -> argparse.ArgumentParser:
    """Register ``verify`` on the ``tsfuzzy`` command's subparsers."""
    p = sub.add_parser("verify", help="re-check every LMI of a certificate.json from the file alone",
                       description="Rebuild every LMI of a certificate file (rules A_i, B_i, E_i, gains K_j, P, "
                                   "slacks) in numpy and test each for definiteness, as the library's own "
                                   "re-check does; the file's verified flag and margins are not trusted. "
                                   "Every stated bound, extent, level and rate is recomputed, nested "
                                   "certificates re-checked. "
                                   "Exit 0 every condition passes; 1 one fails (named); 2 malformed file, or "
                                   "a stated field the re-check does not cover.")
    p.add_argument("file", type=Path, help="a certificate.json (Certificate.write_json or tsfuzzy design)")
    p.add_argument("--quiet", action="store_true", help="print the verdict line only")
    p.set_defaults(func=run_verify)
    return p


def _report(result, path: Path, quiet: bool) -> None:
    if not quiet:
        for row in result.rows:
            mark = "pass" if row.passed else "FAIL"
            print(f"  {mark}  {row.margin: .3e} (>= {row.threshold:g})  {row.label}")
        for note in result.not_claims:
            print(f"  note  not a claim re-checked: {note}")
        for item in result.unchecked:
            print(f"  NOT COVERED  {item}")
    print(f"{path}: {result.message}")


def run_verify(args) -> int:
    """Re-check ``args.file``; returns the exit status (see the module notes)."""
    from ..certificates.certificate_file import recheck_file  # the LMI stack, loaded only for this command
    from ..exceptions import CertificateFileError

    path = Path(args.file)
    try:
        result = recheck_file(path)
    except CertificateFileError as exc:
        print(f"tsfuzzy: error: {path}: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except (KeyError, IndexError, TypeError, ValueError, OverflowError, RecursionError,
            np.linalg.LinAlgError) as exc:
        # a file that passes the schema but whose fields do not fit together (e.g. relabelled from another
        # kind of certificate): malformed, not an internal error
        print(f"tsfuzzy: error: {path}: the file's fields do not fit together ({type(exc).__name__}: {exc})",
              file=sys.stderr)
        return 2
    quiet = bool(getattr(args, "quiet", False))
    code = exit_status(result)
    if result.rows or result.unchecked or code != 2:  # what was re-checked, then what was not
        _report(result, path, quiet)
    if code == 2:
        print(f"tsfuzzy: error: {path}: {result.message}", file=sys.stderr)
    return code


def exit_status(result) -> int:
    """The exit status of a :class:`~tsfuzzy.certificates.certificate_file.FileRecheck` (see the module notes):
    1 a condition fails (even where other fields could not be re-checked), 2 not re-checkable or a stated field
    not covered, 0 every condition passes, 1 nothing to re-check (the file records no certificate)."""
    if result.failing is not None:
        return 1
    if not result.supported:
        return 2
    return 0 if result.passed else 1
