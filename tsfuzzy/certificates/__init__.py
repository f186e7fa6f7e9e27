"""Certificates: PDC LMI analysis and synthesis, re-verified in numpy."""

from .core.certificate import CERTIFICATE_SCHEMA, Certificate
from .entry import Design, certify, synthesize
from .certificate_file import FileRecheck, RecheckRow, recheck_certificate, recheck_file

__all__ = ["Certificate", "CERTIFICATE_SCHEMA", "Design", "certify", "synthesize", "recheck_file",
           "recheck_certificate", "FileRecheck", "RecheckRow"]
