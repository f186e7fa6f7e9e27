"""A certificate family, and the request it answers: what every entry of the registry ``FAMILIES`` is.

A *family* is one kind of certificate with its own LMIs: PDC quadratic
stability (and the invariant ellipsoid), the saturated loop, the L2 gain,
the guaranteed cost, discrete time, the fuzzy Lyapunov function. Each is a
:class:`Family`, a small frozen object: its name, the options of
:func:`tsfuzzy.certify` / :func:`tsfuzzy.synthesize` it takes, when it
takes a call (``applies``), how it certifies and synthesizes, and how its
certificate file is re-checked. The entries try the families in order and
hand the call to the first that applies (the shape of scipy's
``solve_ivp`` METHODS registry); an option the family has no form for, set
to anything but its default, is refused here, by name, in one place, so no
requirement is ever silently dropped.

A certificate names its family (``Certificate.family``), and everything
downstream (the claim a validation checks, the Markdown, ``tsfuzzy verify``)
dispatches on that name, never on the keys of a record.
"""

from __future__ import annotations

import functools
import inspect
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping

from ...exceptions import ParameterError

__all__ = ["Family", "Request", "FAMILY_NAMES"]

#: every family's name, in the order the entries try them (the last, "pdc", takes any call)
FAMILY_NAMES = ("parameter-dependent", "norm-bounded", "sampled-data", "observer-based", "fuzzy-lyapunov", "discrete", "cost", "hinf", "saturated", "pdc")


def _is_default(value: Any, default: Any) -> bool:
    """Is ``value`` the entry's default (None, or an equal number, string or bool of the same type)?"""
    if value is default:
        return True
    scalar = (str, bool, int, float)
    return isinstance(value, scalar) and isinstance(default, scalar) and type(value) is type(default) \
        and value == default


@functools.lru_cache(maxsize=None)
def _defaults(entry: Callable) -> dict[str, Any]:
    """The entry's keyword options (all but ts and gains) and their defaults, read from its signature once."""
    return {k: p.default for k, p in inspect.signature(entry).parameters.items() if k not in ("ts", "gains")}


@dataclass(frozen=True, eq=False)
class Request:
    """One call of :func:`tsfuzzy.certify` or :func:`tsfuzzy.synthesize`: the model, the gains, every option.

    Attributes
    ----------
    entry : {"certify", "synthesize"}
    ts : TSModel
        The model (a ``control.StateSpace`` already converted).
    gains : array_like or None
        The gains of a ``certify`` call (None for ``synthesize``).
    options : mapping
        Every keyword option of the entry, as given (``relaxation`` included).
    defaults : mapping
        The entry's default of each option.
    """

    entry: str
    ts: Any
    gains: Any
    options: Mapping[str, Any]
    defaults: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def of(cls, entry: Callable, values: Mapping[str, Any]) -> "Request":
        """The request of an entry's call from its arguments (its ``locals()``)."""
        defaults = _defaults(entry)
        options = {k: v for k, v in values.items() if k in defaults}
        return cls(entry.__name__, values["ts"], values.get("gains"), MappingProxyType(options),
                   MappingProxyType({k: defaults[k] for k in options}))

    @property
    def synthesis(self) -> bool:
        return self.entry == "synthesize"

    def __getitem__(self, name: str) -> Any:
        return self.options[name]

    def get(self, name: str, default: Any = None) -> Any:
        return self.options.get(name, default)

    def given(self, name: str) -> bool:
        """Is the option set to something other than the entry's default?"""
        return name in self.options and not _is_default(self.options[name], self.defaults.get(name))

    def pick(self, names) -> dict[str, Any]:
        """The options named (those this entry has), as keywords."""
        return {k: self.options[k] for k in names if k in self.options}


@dataclass(frozen=True, eq=False)
class Family:
    """One certificate family: its name, the options it takes, when it applies, and how it runs.

    Attributes
    ----------
    name : str
        ``Certificate.family`` of its certificates (one of :data:`FAMILY_NAMES`).
    trigger : str
        The option(s) that select it, as a refusal names them ("saturation/gain_bound").
    takes : mapping of str to tuple or None
        The options it has a form for: None, any value; a tuple, those values only (besides the default).
        Every other option must be left at its default (:meth:`refuse_others`).
    why_not : str
        Why the options it does not take have no form here (said in the refusal).
    applies : callable (Request) -> bool
        Whether the family takes the call.
    certify, synthesize : callable (Request) -> Certificate / Design
        The family's two entries.
    file_rows : callable (Certificate, FileData) -> list of RecheckRow, or None
        The re-check of its certificate file (:func:`tsfuzzy.certificates.recheck_file`); None: not
        re-checkable from the file, with ``unchecked`` saying why.
    unchecked : str
        Why a file of this family cannot be re-checked (when ``file_rows`` is None).
    reference : str
        The LMIs' source.
    ties_gains : bool
        Its synthesis ties the gains of the rules of one premise across parameter vertices
        (``ts.premise_of``); a family that does not is refused such a model's synthesis.
    """

    name: str
    trigger: str
    takes: Mapping[str, tuple | None]
    why_not: str
    applies: Callable[[Request], bool]
    certify: Callable[[Request], Any]
    synthesize: Callable[[Request], Any]
    file_rows: Callable[..., list] | None = None
    unchecked: str = ""
    reference: str = ""
    ties_gains: bool = False

    def __post_init__(self):
        if self.name not in FAMILY_NAMES:
            raise ParameterError(f"family name {self.name!r} is not one of {FAMILY_NAMES}")
        if self.file_rows is None and not self.unchecked:
            raise ParameterError(f"family {self.name!r}: a family without file rows must say why (unchecked=...)")

    def refused(self, request: Request) -> dict[str, Any]:
        """The options set in ``request`` that this family has no form for (name -> value)."""
        out = {}
        for name, value in request.options.items():
            if not request.given(name):
                continue
            allowed = self.takes.get(name, ())
            if name not in self.takes or (allowed is not None and not any(_is_default(value, v) for v in allowed)):
                out[name] = value
        return out

    def refuse_others(self, request: Request) -> None:
        """Raise :class:`~tsfuzzy.ParameterError` naming every option set that the family has no form for."""
        given = self.refused(request)
        if given:
            raise ParameterError(f"{sorted(given)} do(es) not apply with {self.trigger} ({self.why_not}): leave "
                                 f"{', '.join(f'{k}={v!r}' for k, v in given.items())} out")

    def run(self, request: Request) -> Any:
        """Refuse what does not apply, then certify or synthesize."""
        self.refuse_others(request)
        if request.synthesis and getattr(request.ts, "premise_of", None) is not None and not self.ties_gains:
            raise ParameterError(f"synthesis with {self.trigger} on a model with premises and parameter vertices "
                                 "would give each vertex its own gain (a law that needs the unknown parameters); it "
                                 "is implemented for the PDC family (decay rate, input/output bounds, the invariant "
                                 "ellipsoid): synthesize without those options, or certify gains you give")
        return self.synthesize(request) if request.synthesis else self.certify(request)
