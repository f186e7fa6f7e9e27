"""The fuzzy-Lyapunov family's options, checked: the form of P(h), the rate term, the law and its input bound.

Each function takes an option of :func:`tsfuzzy.certify` / :func:`tsfuzzy.synthesize` with
``lyapunov="fuzzy"`` and returns what the conditions use, or raises
:class:`~tsfuzzy.ParameterError` saying what to change
(:mod:`.fuzzy_lyapunov` calls them in :func:`~.fuzzy_lyapunov.fuzzy_certificate`).
"""

from __future__ import annotations

import numpy as np

from ...._validation import check_choice, check_integer, check_real
from ....exceptions import ParameterError
from .lmis import RATE_TERMS, rate_vertices
from .non_pdc import LAWS
from .polynomial import PolynomialForm

__all__ = ["polynomial_form", "rate_term_of", "law_degree", "input_bound_of", "AUTO_VERTICES"]


def polynomial_form(lyapunov_degree, relaxation, degree) -> PolynomialForm | None:
    """The :class:`PolynomialForm` asked for, or None for the published conditions (lyapunov_degree=None)."""
    rel = relaxation.lower() if isinstance(relaxation, str) else relaxation
    if lyapunov_degree is None:
        if rel == "polya":
            raise ParameterError("relaxation='polya' with lyapunov='fuzzy' is the Pólya degree of the polynomial "
                                 "conditions: give lyapunov_degree=g too (g = 1: P(h) = sum_k h_k P_k)")
        return None
    if rel not in ("wtg1996", "polya"):
        raise ParameterError(f"with lyapunov='fuzzy' the relaxation is 'wtg1996' (the default: Pólya degree 0) or "
                             f"'polya' with degree=d; got {relaxation!r}")
    if rel != "polya" and degree != 1:
        raise ParameterError(f"degree={degree!r} applies to relaxation='polya' only (the Pólya degree d); "
                             "leave it at 1, or set relaxation='polya'")
    return PolynomialForm(lyapunov_degree, degree if rel == "polya" else 0)


#: rate_term="auto" takes the vertex form up to this many vertices of the rate polytope (its LMIs are that
#: many times the slack form's), the slack form beyond
AUTO_VERTICES = 16


def rate_term_of(ts, rate_term, phi, form) -> str:
    """"vertices" or "slack" (see :func:`.lmis.rate_terms`) for the option ``rate_term``."""
    choice = check_choice("rate_term", rate_term, RATE_TERMS, normalize=str.lower)
    if form is not None:
        if choice == "slack":
            raise ParameterError('rate_term="slack" has no polynomial form: lyapunov_degree=g checks the rate term '
                                 'at its vertices; leave rate_term at "auto"')
        return "vertices"
    if choice != "auto":
        return choice
    rates = np.ones(ts.n_rules) if isinstance(phi, str) else phi
    return "vertices" if len(rate_vertices(rates)) <= AUTO_VERTICES else "slack"


def law_degree(law: str, synthesis: bool, form, rate_term: str, relaxation, degree) -> int | None:
    """The Pólya degree of the non-PDC conditions (``law="non-pdc"``), or None for the PDC law."""
    choice = check_choice("law", law, LAWS, normalize=str.lower)
    if choice == "pdc":
        return None
    if not synthesis:
        raise ParameterError("law='non-pdc' designs F_j and X_k with synthesize(..., lyapunov='fuzzy', "
                             "law='non-pdc'); certify takes PDC gains")
    if form is not None:
        raise ParameterError("law='non-pdc' takes X(h) = sum_k h_k X_k (degree 1): leave lyapunov_degree out (the "
                             "Pólya degree of its double sum is relaxation='polya', degree=d)")
    if str(rate_term).lower() == "slack":
        raise ParameterError('law=\'non-pdc\' checks the rate term at its vertices: leave rate_term at "auto"')
    rel = relaxation.lower() if isinstance(relaxation, str) else relaxation
    if rel not in ("wtg1996", "polya"):
        raise ParameterError(f"with law='non-pdc' the relaxation is 'wtg1996' (the default: Pólya degree 0) or "
                             f"'polya' with degree=d; got {relaxation!r}")
    if rel != "polya" and degree != 1:
        raise ParameterError(f"degree={degree!r} applies to relaxation='polya' only; leave it at 1")
    return check_integer("degree", degree, minimum=0, maximum=30) if rel == "polya" else 0


def input_bound_of(input_bound, polya: int | None) -> float | None:
    """mu of ``input_bound`` (every input |u_s| <= mu on the certified set), imposed by the non-PDC synthesis only."""
    if input_bound is None:
        return None
    if polya is None:
        raise ParameterError(f"input_bound={input_bound!r} with lyapunov='fuzzy' is imposed by the non-PDC synthesis "
                             "(law='non-pdc'); the PDC fuzzy Lyapunov conditions have no input-bound form")
    return check_real("input_bound", input_bound, minimum=0.0, strict_minimum=True)
