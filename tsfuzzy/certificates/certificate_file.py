"""Re-check a certificate from its file alone: every LMI rebuilt in numpy from the stored rules, gains, P, slacks.

:func:`recheck_file` reads a ``certificate.json`` (validated against
:data:`~tsfuzzy.CERTIFICATE_SCHEMA`), checks that its arrays fit together,
and rebuilds each condition from the file's data: the LMIs of
:data:`~tsfuzzy.certificates.families.FAMILIES` family the file names
(``family``): each family's ``file_rows`` (PDC stability, decay rate and
invariant ellipsoid; the saturated loop; the L2 gain; the guaranteed cost;
discrete time; :mod:`tsfuzzy.certificates.core.file_data` holds what they
share), with the definiteness test of
:mod:`~tsfuzzy.certificates.core.verify` (every row with its rounding bound,
:func:`~tsfuzzy.certificates.core.verify.rounding_error`); then every number the
certificate states is recomputed from P and the gains: a stated bound (input,
output, the ellipsoid's, the gain bound) may be looser than the recomputed
one, never tighter; a level (region of attraction, linear region) may be
below the largest one the file proves, never above; a stated extent or
achieved value must agree with the recomputed one (:func:`agreement_row`: an
extent says what the set reaches, so an understatement is as false as an
overstatement); the
stated margins of ``conditions`` must not exceed the recomputed ones
(:func:`~tsfuzzy.certificates.file_claims.stated_margin_rows`). The stored
``verified`` flag is never trusted. :func:`recheck_file` also re-checks a
design run's records beside the certificate (nested certificates whole,
:mod:`~tsfuzzy.certificates.report_fields`).

What the file cannot prove: that its rules are the plant's (the scope says
what they model), and which rules fire together (``pairs``, ``max_active``):
those are facts about the memberships, checked when the certificate was made.
"""

from __future__ import annotations

from pathlib import Path

from .core.certificate import Certificate
from .core.file_data import FileRecheck, RecheckRow, agreement_row, finish
from .recheck import recheck_certificate
from .report_fields import recheck_report_fields

__all__ = ["RecheckRow", "FileRecheck", "recheck_file", "recheck_certificate", "agreement_row", "finish"]


def recheck_file(path: str | Path) -> FileRecheck:
    """Re-check the certificate in ``path`` (a ``certificate.json``, or a JSON string) from its contents alone.

    Parameters
    ----------
    path : str or Path
        A file written by :meth:`tsfuzzy.Certificate.write_json`, :func:`tsfuzzy.write_report` or
        ``tsfuzzy design`` (a string that starts with ``{`` is read as the JSON text itself).

    Returns
    -------
    FileRecheck

    Raises
    ------
    CertificateFileError
        The file is unreadable, not JSON, breaks the schema, or its arrays do not fit together (the
        message names the key).

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> from tsfuzzy.certificates import recheck_file
    >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
    ...                                memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
    >>> recheck_file(tsf.certify(ts, np.zeros((2, 1, 2))).to_json()).passed
    True
    """
    from .core.certificate import _load
    from .core.certificate_schema import CERTIFICATE_FIELDS, upgrade_document, validate_certificate_document

    doc = upgrade_document(_load(path))
    validate_certificate_document(doc)
    cert = Certificate.from_dict({k: v for k, v in doc.items() if k in CERTIFICATE_FIELDS})
    return recheck_report_fields(doc, cert, recheck_certificate(cert))
