"""The re-check of one certificate from what its file holds: the family's LMIs, then the claims every file makes.

:func:`recheck_certificate` hands the file's data to the ``file_rows`` of
the family the certificate names (:data:`~tsfuzzy.certificates.families.FAMILIES`),
then adds the rows every family shares: the family agrees with the
evidence, the stated margins are not above the recomputed ones, the
structure (pairs, max_active) fits, and no claim is stated that the family
does not prove (:mod:`~tsfuzzy.certificates.file_claims`).
"""

from __future__ import annotations

import numpy as np

from .core.certificate import Certificate
from .core.file_data import FileData, FileRecheck, RecheckRow, Uncovered, finish
from .families import by_name
from .file_claims import box_rows, stated_margin_rows, structure_rows, unproved_claims

__all__ = ["recheck_certificate"]


def recheck_certificate(cert: Certificate) -> FileRecheck:
    """:func:`recheck_file` for a :class:`~tsfuzzy.Certificate` object (its stored margins are claims re-checked,
    never trusted; a design run's records beside it are :func:`recheck_file`'s)."""
    ev = cert.evidence
    if cert.P is None or cert.gains is None or (ev is None and not cert.verified):
        why = cert.reasons[0] if cert.reasons else "no reason recorded"
        return FileRecheck(False, cert.kind, "none", (), None,
                           f"nothing to re-check: the file records no certificate ({cert.status}: {why})")
    family = by_name(cert.family)
    if family.file_rows is None:
        return FileRecheck(False, cert.kind, "none", (), None,
                           f"cannot re-check a {cert.family} certificate from its file: {family.unchecked}",
                           supported=False)
    if ev is None:
        return FileRecheck(False, cert.kind, "none", (), None,
                           f"cannot re-check a {cert.kind} certificate from its file yet: it holds no evidence "
                           "(rules, slacks)", supported=False)
    same = RecheckRow.check(f"family {cert.family!r} is the evidence's LMIs ({ev.lmis!r})", cert.family == ev.lmis)
    if not same.passed:  # the family's rows would read another family's data: the file contradicts itself
        return finish(cert, ev.lmis, [same])
    data = FileData.of(cert)
    with np.errstate(all="ignore"):  # overflow in a tampered file shows as a failing margin, not a warning
        found = list(family.file_rows(cert, data))
    rows = [same] + [r for r in found if not isinstance(r, Uncovered)]
    uncovered = [r.item for r in found if isinstance(r, Uncovered)]
    stated, unmatched = stated_margin_rows(cert, rows)
    rows += unproved_claims(cert, ev.lmis) + structure_rows(cert, data) + box_rows(cert, data) + stated
    return finish(cert, ev.lmis, rows, tuple(uncovered + unmatched))
