"""Certificates: PDC LMI analysis and synthesis, re-verified in numpy."""

from .certificate import CERTIFICATE_SCHEMA, Certificate
from .design import Design, certify, synthesize

__all__ = ["Certificate", "CERTIFICATE_SCHEMA", "Design", "certify", "synthesize"]
