"""Uncertain plant parameters: a box of intervals, and what a certificate over it covers.

A real servo's load mass and friction are known to an interval, not to
1e-9. :class:`ParameterBox` holds such intervals (``{"mass": (0.5, 2.0),
"Fs": (10.0, 20.0)}``), the nominal point inside them, and the box's
corners. A model builder that accepts ``uncertainty=`` (e.g.
:func:`tsfuzzy.friction_disturbance_model`) turns the box into the vertices
of a polytope of rules that no control law may schedule on: the certificate
of one common gain and one quadratic Lyapunov function at every vertex then
holds at every parameter in the box, constant or varying in time
(Boyd, El Ghaoui, Feron & Balakrishnan 1994, sec. 5.1; Tanaka & Wang 2001,
ch. 5). The builder records the box on the model (``ts.uncertainty``), the
certificate's scope names it, and the certificate file carries it.

The vertices cover the box exactly when the model's matrices are
*multi-affine* in the parameters (affine in each one with the others held),
because a multi-affine map sends a box into the convex hull of the images
of its corners. A builder may only accept a parameter for which it has
shown that (or, where a parameter enters only a disturbance bound, that the
bound is monotone in it, so the box's worst end covers the rest).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..exceptions import ArgumentTypeError, ParameterError

__all__ = ["ParameterBox", "VARIATION"]

#: What a quadratic certificate over a box covers (one P for every vertex).
VARIATION = ("every parameter in the box, constant or varying arbitrarily in time within it (one quadratic "
             "Lyapunov function common to every vertex)")


@dataclass(frozen=True)
class ParameterBox:
    """Intervals of uncertain plant parameters and the nominal point they surround.

    Parameters
    ----------
    names : tuple of str
        The parameters, e.g. ``("mass", "Fs")``.
    lower, upper : tuple of float
        The interval of each, ``lower[k] <= upper[k]``, finite.
    nominal : tuple of float
        The nominal value of each (the plant's own), inside its interval; the
        box is scaled about it (:meth:`scaled`).

    Examples
    --------
    >>> box = ParameterBox.of({"mass": (0.5, 2.0), "Fs": (10.0, 20.0)}, {"mass": 1.0, "Fs": 15.0})
    >>> box.describe()
    'mass in [0.5, 2], Fs in [10, 20]'
    >>> len(box.corners()), box.scaled(0.5).describe()
    (4, 'mass in [0.75, 1.5], Fs in [12.5, 17.5]')
    """

    names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    nominal: tuple[float, ...]

    def __post_init__(self) -> None:
        k = len(self.names)
        if k == 0:
            raise ParameterError("an uncertainty box needs at least one parameter, got none")
        if len(set(self.names)) != k:
            raise ParameterError(f"an uncertainty box names each parameter once, got {list(self.names)}")
        for field in ("lower", "upper", "nominal"):
            if len(getattr(self, field)) != k:
                raise ParameterError(f"ParameterBox.{field} must have one value per parameter ({k}), got "
                                     f"{list(getattr(self, field))}")
        for name, lo, hi, nom in zip(self.names, self.lower, self.upper, self.nominal):
            if not all(np.isfinite([lo, hi, nom])):
                raise ParameterError(f"uncertainty[{name!r}] = ({lo!r}, {hi!r}) must be finite numbers")
            if lo > hi:
                raise ParameterError(f"uncertainty[{name!r}] = ({lo:g}, {hi:g}) is an empty interval: give "
                                     "(lower, upper) with lower <= upper")
            if not lo <= nom <= hi:
                raise ParameterError(f"uncertainty[{name!r}] = ({lo:g}, {hi:g}) does not contain the plant's "
                                     f"nominal {name} = {nom:g}: the box must surround the plant it is about")

    @classmethod
    def of(cls, uncertainty: Mapping[str, Any], nominal: Mapping[str, float]) -> "ParameterBox":
        """The box of ``{name: (lower, upper)}`` about the plant's ``nominal`` values.

        A parameter whose nominal value lies outside its interval takes the
        interval's midpoint as its nominal (the point :meth:`scaled` shrinks
        the box to).

        Raises
        ------
        ArgumentTypeError
            ``uncertainty`` is not a mapping.
        ParameterError
            An interval that is not two finite numbers, an empty one, or a
            name with no nominal value.
        """
        if not isinstance(uncertainty, Mapping):
            raise ArgumentTypeError(f"uncertainty must be a mapping parameter -> (lower, upper), got "
                                    f"{uncertainty!r}")
        names, lower, upper, nom = [], [], [], []
        for name, interval in uncertainty.items():
            try:
                lo, hi = (float(v) for v in interval)
            except (TypeError, ValueError):
                raise ParameterError(f"uncertainty[{name!r}] = {interval!r} must be an interval (lower, upper) "
                                     "of two numbers") from None
            if name not in nominal:
                raise ParameterError(f"uncertainty: unknown parameter {name!r}; known: {sorted(nominal)}")
            names.append(str(name))
            lower.append(lo)
            upper.append(hi)
            value = float(nominal[name])
            nom.append(value if lo <= value <= hi else 0.5 * (lo + hi))  # a box beside the plant: its centre
        return cls(tuple(names), tuple(lower), tuple(upper), tuple(nom))

    def interval(self, name: str) -> tuple[float, float]:
        """(lower, upper) of ``name``."""
        k = self.names.index(name)
        return self.lower[k], self.upper[k]

    def corners(self) -> list[dict[str, float]]:
        """Every corner of the box (2^k of them, fewer where an interval is a point), as name -> value."""
        axes = [sorted({lo, hi}) for lo, hi in zip(self.lower, self.upper)]
        return [dict(zip(self.names, point)) for point in itertools.product(*axes)]

    def sample(self, count: int, seed: int = 0) -> list[dict[str, float]]:
        """``count`` points drawn uniformly inside the box (reproducible with ``seed``)."""
        rng = np.random.default_rng(seed)
        u = rng.uniform(size=(int(count), len(self.names)))
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        return [dict(zip(self.names, (float(v) for v in lo + row * (hi - lo)))) for row in u]

    def contains(self, point: Mapping[str, float]) -> bool:
        """True when every named parameter of ``point`` lies in its interval."""
        return all(lo <= float(point[n]) <= hi for n, lo, hi in zip(self.names, self.lower, self.upper))

    def scaled(self, factor: float) -> "ParameterBox":
        """The box scaled by ``factor >= 0`` about the nominal point (0: the point, 1: this box)."""
        if not np.isfinite(factor) or factor < 0:
            raise ParameterError(f"a box's scale factor must be a finite number >= 0, got {factor!r}")
        lo = tuple(n - factor * (n - a) for a, n in zip(self.lower, self.nominal))
        hi = tuple(n + factor * (b - n) for b, n in zip(self.upper, self.nominal))
        return ParameterBox(self.names, lo, hi, self.nominal)

    def describe(self) -> str:
        """``"mass in [0.5, 2], Fs in [10, 20]"``."""
        return ", ".join(f"{n} in [{a:.6g}, {b:.6g}]" for n, a, b in zip(self.names, self.lower, self.upper))

    def to_dict(self) -> dict[str, Any]:
        """The JSON form a certificate file carries: name -> {lower, upper, nominal}."""
        return {n: {"lower": a, "upper": b, "nominal": c}
                for n, a, b, c in zip(self.names, self.lower, self.upper, self.nominal)}

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any]) -> "ParameterBox":
        """The inverse of :meth:`to_dict` (a certificate file's ``model.uncertainty``)."""
        if not isinstance(doc, Mapping) or not doc:
            raise ParameterError(f"an uncertainty box must be a non-empty mapping, got {doc!r}")
        try:
            return cls(tuple(doc), tuple(float(v["lower"]) for v in doc.values()),
                       tuple(float(v["upper"]) for v in doc.values()),
                       tuple(float(v["nominal"]) for v in doc.values()))
        except (TypeError, KeyError, ValueError):
            raise ParameterError(f"an uncertainty box maps each name to {{lower, upper, nominal}}, got {doc!r}") \
                from None
