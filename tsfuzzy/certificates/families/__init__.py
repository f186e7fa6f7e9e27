"""The certificate families, one folder each, and their registry :data:`FAMILIES`.

Each folder holds one family's LMIs, its search, its re-check and its
:class:`~tsfuzzy.certificates.core.family.Family` object (``family.py``);
a family imports only :mod:`tsfuzzy.certificates.core` and
:mod:`tsfuzzy.lmi` (and the model and utility layers below them), never
another family. The entries (:func:`tsfuzzy.certify`,
:func:`tsfuzzy.synthesize`, :func:`tsfuzzy.certificates.recheck_file`) are
the only readers of this registry.
"""

from __future__ import annotations

from ..core.family import Family
from .cost.family import FAMILY as COST
from .discrete.family import FAMILY as DISCRETE
from .fuzzy_lyapunov.family import FAMILY as FUZZY_LYAPUNOV
from .hinf.family import FAMILY as HINF
from .norm_bounded.family import FAMILY as NORM_BOUNDED
from .observer_based.family import FAMILY as OBSERVER
from .parameter_dependent.family import FAMILY as PARAMETER_DEPENDENT
from .pdc.family import FAMILY as PDC
from .sampled_data.family import FAMILY as SAMPLED_DATA
from .saturated.family import FAMILY as SATURATED

__all__ = ["FAMILIES", "family_of", "by_name"]

#: the families in the order the entries try them: the first whose ``applies`` is true takes the call
#: (parameter-dependent first, by its own lyapunov value; norm-bounded, sampled-data and observer-based, by their
#: own options; then fuzzy Lyapunov, so that it refuses discrete models itself; PDC last, it takes any call)
FAMILIES: tuple[Family, ...] = (PARAMETER_DEPENDENT, NORM_BOUNDED, SAMPLED_DATA, OBSERVER, FUZZY_LYAPUNOV, DISCRETE, COST, HINF, SATURATED, PDC)


def by_name(name: str) -> Family:
    """The family called ``name`` (``Certificate.family``)."""
    for family in FAMILIES:
        if family.name == name:
            return family
    raise KeyError(f"no certificate family {name!r}; the families are {[f.name for f in FAMILIES]}")


def family_of(request) -> Family:
    """The first family of :data:`FAMILIES` that takes ``request``."""
    return next(f for f in FAMILIES if f.applies(request))
