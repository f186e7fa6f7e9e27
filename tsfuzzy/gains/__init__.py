"""Rule gains: rule-wise LQR (LMI synthesis lives in tsfuzzy.certificates)."""

from .lqr import Gains, check_weights, rulewise_lqr

__all__ = ["Gains", "rulewise_lqr", "check_weights"]
