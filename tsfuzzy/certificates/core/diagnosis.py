"""What every family's diagnosis shares: the record of one requirement's part in a failed certificate.

A failed certificate is explained by re-solving without each optional
requirement the family has (the PDC family: input bound, output bound,
decay rate, :func:`tsfuzzy.certificates.families.pdc.diagnosis.explain`;
the saturated loop: gain bound and decay rate,
:func:`tsfuzzy.certificates.families.saturated.diagnosis.explain_saturated`).
Each answer is an :class:`Explanation` with one plain sentence, written to
``cert.reasons`` and, as a one-line record, to ``cert.diagnosis``
(:func:`explanations` reads them back). An explanation only explains: the
verdict never changes, and a re-solve that fails becomes a sentence
(:func:`_safe`).
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass
from typing import Callable, TypeVar, cast

import numpy as np

__all__ = ["Explanation", "explanations"]

#: the relaxed value first tried above the value the unconstrained point achieves
_HEADROOM = 1.05


@dataclass(frozen=True)
class Explanation:
    """One requirement's part in a failed certificate.

    Attributes
    ----------
    requirement : str
        ``"input_bound"``, ``"output_bound"``, ``"decay_rate"``, or
        ``"optional requirements"`` (all of them together, or none asked).
    requested : float or None
        The value asked for (mu, lam or alpha).
    feasible_without : bool
        Whether the LMIs, re-solved without this requirement (the others
        kept), gave a point that passes the numpy re-check.
    margin_without : float or None
        The solver's largest strictness margin t in that re-solve (> 0: a
        strictly feasible point; None when the solver gave no point).
    suggested : float or None
        The tightest value of the requirement whose re-solve passed the
        re-check (a larger bound, a smaller decay rate), or None.
    infeasible_at : float or None
        The loosest value tried that still failed (the other end of the
        bisection), or None.
    sentence : str
        The explanation in one plain sentence.
    solves : int
        Solver calls spent by the whole explanation (the same in every record of one call).
    """

    requirement: str
    requested: float | None
    feasible_without: bool
    margin_without: float | None
    suggested: float | None
    infeasible_at: float | None
    sentence: str
    solves: int = 0

    def record(self) -> str:
        """The record on one line, for ``cert.diagnosis`` (read back by :func:`explanations`)."""
        def num(v):
            return "none" if v is None else f"{v:.6g}"
        return (f"{_PREFIX}{self.requirement}: requested {num(self.requested)}, feasible without it: "
                f"{'yes' if self.feasible_without else 'no'} (margin {num(self.margin_without)}), suggested "
                f"{num(self.suggested)}, infeasible at {num(self.infeasible_at)}; {self.solves} solves")


_PREFIX = "infeasibility, "
_RECORD = re.compile(r"^infeasibility, (?P<req>[a-z_ ]+): requested (?P<requested>\S+), feasible without it: "
                     r"(?P<fw>yes|no) \(margin (?P<margin>\S+)\), suggested (?P<suggested>\S+), "
                     r"infeasible at (?P<bad>\S+); (?P<solves>\d+) solves$")


def explanations(cert) -> tuple[Explanation, ...]:
    """The explanation records of a failed certificate, read back from ``cert.diagnosis`` and ``cert.reasons``.

    Parameters
    ----------
    cert : Certificate
        A certificate from :func:`~tsfuzzy.synthesize` or :func:`~tsfuzzy.certify`.

    Returns
    -------
    tuple of Explanation
        Empty when the certificate holds none (certified, ``explain=False``,
        or refused before any solve).
    """
    def num(text):
        return None if text == "none" else float(text)
    found = [m for m in (_RECORD.match(str(d)) for d in cert.diagnosis) if m is not None]
    sentences = list(cert.reasons[len(cert.reasons) - len(found):]) if found else []
    return tuple(Explanation(m["req"], num(m["requested"]), m["fw"] == "yes", num(m["margin"]),
                             num(m["suggested"]), num(m["bad"]), sentence, int(m["solves"]))
                 for m, sentence in zip(found, sentences))


def _round_out(value: float, up: bool) -> float:
    """``value`` to 3 significant digits, rounded up (a bound) or down (a decay rate): still feasible.

    The LMIs' feasible set only grows when a bound is raised or a decay rate lowered, so a rounded value
    stays as feasible as the one verified.
    """
    if value <= 0 or not np.isfinite(value):
        return value
    step = 10.0 ** (math.floor(math.log10(value)) - 2)
    q = value / step
    r = (math.ceil(q - 1e-9) if up else math.floor(q + 1e-9)) * step
    return float(f"{r:.3g}")


def _margin_text(margin: float | None) -> str:
    return "the solver gave no point: infeasible or failed" if margin is None else f"margin {margin:.3g}"


_F = TypeVar("_F", bound=Callable[..., tuple])


def _safe(fn: _F) -> _F:
    """An explanation must never break the answer it explains: a failed re-solve becomes a sentence."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except (ValueError, ArithmeticError, RuntimeError, np.linalg.LinAlgError) as exc:
            return (Explanation("optional requirements", None, False, None, None, None,
                                f"the explanation could not be computed: a re-solve failed ({type(exc).__name__}: "
                                f"{str(exc)[:200]})"),)
    return cast(_F, wrapper)
