"""Guaranteed ranges of a function over a box, by interval arithmetic with outward rounding.

A scheduling variable theta(x) is written once, with ordinary numpy operations
(``np.sin``, ``np.cos``, ``np.exp``, ``np.tanh``, ``np.sqrt``, ``np.sinc``,
``+ - * /`` and integer or real powers), and evaluated both on float arrays
and on :class:`Interval` objects: an interval overloads the arithmetic
operators and answers numpy's ufunc protocol (``__array_ufunc__``), so
``np.sin(I)`` returns an interval that contains sin(x) for every x in ``I``.

How the enclosure is guaranteed
-------------------------------
* ``+ - * /`` are IEEE 754 operations, correctly rounded, on the endpoints;
  each result endpoint is moved one unit in the last place outwards
  (:func:`math.nextafter`), so it bounds the exact result.
* The elementary functions are evaluated at the endpoints with python-flint's
  ``arb`` balls, whose radius bounds every rounding and truncation error, and
  the ball is converted to a float only after checking (again with ``arb``)
  that the float lies on the safe side. Monotone functions take their values
  at the endpoints; ``sin`` and ``cos`` also take +-1 where an interval may
  contain an extremum (checked with ``arb``'s pi); even powers and ``abs``
  take 0 where an interval contains 0.
* A division whose denominator interval contains 0, and ``sqrt`` or ``log`` of
  an interval reaching below their domain, raise; comparisons, branches and
  unsupported numpy functions raise :class:`~tsfuzzy.exceptions.NotEnclosableError`.

:func:`tsfuzzy.ts.enclosure.enclose` bisects the box (branch and bound on the
widest side) until the enclosure is within a requested tightness of the range
sampled on a grid.

References
----------
R. E. Moore, R. B. Kearfott, M. J. Cloud, Introduction to Interval Analysis, SIAM 2009,
ch. 5-6 (natural interval extension, subdivision).
F. Johansson, "Arb: efficient arbitrary-precision midpoint-radius interval arithmetic",
IEEE Trans. Computers 66(8), 2017.
E. Hansen, G. W. Walster, Global Optimization Using Interval Analysis, 2nd ed., Dekker 2004, ch. 12.
"""

from __future__ import annotations

import math
from typing import Callable, cast

import numpy as np
from flint import arb

from ..exceptions import NotEnclosableError

__all__ = ["Interval", "SUPPORTED_OPERATIONS", "DomainError"]

_INF = math.inf
_PI = arb.pi()
_SINC_MIN = -0.2173  # below min sin(x)/x = -0.21723362821... (at x = 4.4934...)
_SINC_MONOTONE = 1.43  # np.sinc(y) decreases in |y| for |y| <= 4.4934 / pi = 1.4303...


class _DomainError(NotEnclosableError):
    """An interval reached outside an operation's domain (e.g. a denominator containing 0).

    It may be an overestimate of a large box, so :func:`enclose` bisects and retries.
    """


#: the public name of an operation outside its domain on an interval (a divisor holding 0, sqrt below 0, ...)
DomainError = _DomainError


def _dn(v: float) -> float:
    return math.nextafter(v, -_INF)


def _up(v: float) -> float:
    return math.nextafter(v, _INF)


def _ball_lo(b: arb) -> float:
    """A float <= every point of the ball ``b`` (checked with arb's comparisons)."""
    if not b.is_finite():
        return -_INF
    v = float(b.lower())
    for _ in range(8):
        if arb(v) <= b:
            return v
        v = _dn(v)
    return -_INF


def _ball_hi(b: arb) -> float:
    """A float >= every point of the ball ``b``."""
    if not b.is_finite():
        return _INF
    v = float(b.upper())
    for _ in range(8):
        if b <= arb(v):
            return v
        v = _up(v)
    return _INF


def _coerce(v) -> "Interval":
    if isinstance(v, Interval):
        return v
    if isinstance(v, (int, float, np.integer, np.floating)) or (isinstance(v, np.ndarray) and v.ndim == 0):
        f = float(v)
        if math.isnan(f):
            raise NotEnclosableError("a constant in theta is NaN")
        return Interval(f, f)
    raise NotEnclosableError(f"an operand of type {type(v).__name__} cannot be combined with an interval: "
                             "write theta with scalar constants and the states x[..., k]")


def _monotone(name: str, lo: float, hi: float) -> "Interval":
    return Interval(_ball_lo(getattr(arb(lo), name)()), _ball_hi(getattr(arb(hi), name)()))


def _may_contain(lo: float, hi: float, phase: arb) -> bool:
    """Whether [lo, hi] may contain phase + 2 k pi for an integer k (True when in doubt)."""
    tl = (arb(lo) - phase) / (2 * _PI)
    th = (arb(hi) - phase) / (2 * _PI)
    return math.ceil(_ball_lo(tl)) <= math.floor(_ball_hi(th))


def _trig(name: str, x: "Interval") -> "Interval":
    lo, hi = x.lo, x.hi
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo >= 6.283:
        return Interval(-1.0, 1.0)
    top, bottom = (_PI / 2, -_PI / 2) if name == "sin" else (arb(0), _PI)
    a, b = getattr(arb(lo), name)(), getattr(arb(hi), name)()
    rlo = -1.0 if _may_contain(lo, hi, bottom) else min(_ball_lo(a), _ball_lo(b))
    rhi = 1.0 if _may_contain(lo, hi, top) else max(_ball_hi(a), _ball_hi(b))
    return Interval(max(rlo, -1.0), min(rhi, 1.0))


def _power(x: "Interval", p) -> "Interval":
    if isinstance(p, Interval):
        if p.lo == p.hi:
            p = p.lo
        else:  # x ** y = exp(y log x), x > 0
            return np.exp(p * np.log(x))
    p = float(p)
    if math.isfinite(p) and p == int(p) and abs(p) <= 64:
        n = int(p)
        if n == 0:
            return Interval(1.0, 1.0)
        if n < 0:
            return 1.0 / _power(x, -n)
        if n == 1:
            return x
        if n % 2 == 0:
            if x.lo < 0:
                return _power(abs(x), n)
            if n == 2:
                return Interval(max(0.0, _dn(x.lo * x.lo)), _up(x.hi * x.hi))  # a square is >= 0
        return Interval(_ball_lo(arb(x.lo) ** n), _ball_hi(arb(x.hi) ** n))  # increasing: odd n, or x >= 0
    if x.lo < 0:
        raise _DomainError(f"x ** {p:g} needs x >= 0, but an interval of x is [{x.lo:.6g}, {x.hi:.6g}]")
    if x.lo == 0 and p < 0:
        raise _DomainError(f"x ** {p:g} is unbounded at x = 0, inside [{x.lo:.6g}, {x.hi:.6g}]")
    pa = arb(p)
    a, b = arb(x.lo) ** pa, arb(x.hi) ** pa
    return Interval(_ball_lo(a), _ball_hi(b)) if p > 0 else Interval(_ball_lo(b), _ball_hi(a))


def _sinc(y: "Interval") -> "Interval":
    """numpy's normalized sinc: sin(pi y) / (pi y), 1 at y = 0."""
    lo, hi = y.lo, y.hi
    amax = max(abs(lo), abs(hi))
    amin = 0.0 if lo <= 0 <= hi else min(abs(lo), abs(hi))
    if amax <= _SINC_MONOTONE:  # even, decreasing in |y| on [0, 1.43]
        top = 1.0 if amin == 0.0 else _ball_hi(arb(amin).sinc_pi())
        return Interval(_ball_lo(arb(amax).sinc_pi()), top)
    if amin > 0:  # sin(z) / z on z = pi y, with pi y enclosed by arb
        z = Interval(_ball_lo(arb(lo) * _PI), _ball_hi(arb(hi) * _PI))
        # Interval.__array_ufunc__ makes np.sin an Interval; numpy's stubs say ndarray
        return cast("Interval", np.sin(z) / z)
    return Interval(_SINC_MIN, 1.0)


def _refusing(what: str):
    def refuse(self, *args, **kwargs):
        raise NotEnclosableError(f"{what} on an interval is not supported: write theta without comparisons or "
                                 "branches on its argument (or give analytic bounds= for it)")
    return refuse


def _unsupported(name: str) -> NotEnclosableError:
    return NotEnclosableError(
        f"numpy.{name} has no interval enclosure in tsfuzzy; the supported operations are "
        f"{', '.join(SUPPORTED_OPERATIONS)}. Rewrite theta with them, or give analytic bounds= for it")


class Interval:
    """A closed interval [lo, hi] of reals whose operations round outwards.

    Parameters
    ----------
    lo, hi : float
        The endpoints, lo <= hi.

    Notes
    -----
    Supports ``+ - * /``, ``**``, ``abs`` and the numpy functions in
    :data:`SUPPORTED_OPERATIONS`; anything else (comparisons, ``if``,
    ``float()``, ``np.where``, an unlisted ufunc) raises
    :class:`~tsfuzzy.exceptions.NotEnclosableError` saying what is unsupported.

    Examples
    --------
    >>> I = Interval(0.0, 2.0)
    >>> J = np.sin(I)
    >>> J.lo <= 0.0 and J.hi >= 1.0
    True
    """

    __slots__ = ("lo", "hi")
    __array_priority__ = 1000
    __hash__ = None  # type: ignore[assignment]  # unhashable on purpose; typeshed types object.__hash__ as a method

    def __init__(self, lo: float, hi: float):
        if math.isnan(lo) or math.isnan(hi):
            raise _DomainError("an interval operation gave NaN (e.g. 0 * inf or inf - inf)")
        self.lo, self.hi = lo, hi

    def __repr__(self) -> str:
        return f"Interval({self.lo!r}, {self.hi!r})"

    # arithmetic ---------------------------------------------------------
    def __add__(self, other):
        o = _coerce(other)
        return Interval(_dn(self.lo + o.lo), _up(self.hi + o.hi))

    __radd__ = __add__

    def __sub__(self, other):
        o = _coerce(other)
        return Interval(_dn(self.lo - o.hi), _up(self.hi - o.lo))

    def __rsub__(self, other):
        return _coerce(other) - self

    def __neg__(self):
        return Interval(-self.hi, -self.lo)

    def __pos__(self):
        return self

    def __mul__(self, other):
        if other is self:  # x * x is a square: >= 0 (the product of two independent intervals is not)
            return _power(self, 2)
        o = _coerce(other)
        if o.lo == o.hi and o.lo >= 0:  # scalar constant >= 0: two products, no min/max
            return Interval(_dn(self.lo * o.lo), _up(self.hi * o.lo))
        p = (self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi)
        return Interval(_dn(min(p)), _up(max(p)))

    __rmul__ = __mul__

    def __truediv__(self, other):
        o = _coerce(other)
        if o.lo <= 0.0 <= o.hi:
            raise _DomainError(f"a denominator interval [{o.lo:.6g}, {o.hi:.6g}] contains zero")
        q = (self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi)
        return Interval(_dn(min(q)), _up(max(q)))

    def __rtruediv__(self, other):
        return _coerce(other) / self

    def __pow__(self, p):
        return _power(self, p)

    def __rpow__(self, base):
        b = _coerce(base)
        if b.lo <= 0:
            raise NotEnclosableError(f"c ** x needs c > 0, got c in [{b.lo:.6g}, {b.hi:.6g}]")
        return np.exp(self * np.log(b))

    def __abs__(self):
        if self.lo >= 0:
            return self
        if self.hi <= 0:
            return -self
        return Interval(0.0, max(-self.lo, self.hi))

    # what intervals cannot do: a branch on theta's argument has no interval extension here
    __lt__ = _refusing("a comparison (<)")
    __le__ = _refusing("a comparison (<=)")
    __gt__ = _refusing("a comparison (>)")
    __ge__ = _refusing("a comparison (>=)")
    __bool__ = _refusing("truth testing (if / and / or)")
    __float__ = _refusing("float()")
    __array__ = _refusing("conversion to a numpy array (np.asarray, np.array)")

    # numpy protocols ----------------------------------------------------
    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs:
            raise NotEnclosableError(f"numpy.{ufunc.__name__}.{method} with {sorted(kwargs)} is not supported "
                                     "on intervals: call the plain function, without out= or where=")
        impl = _UFUNCS.get(ufunc.__name__)
        if impl is None:
            raise _unsupported(ufunc.__name__)
        return impl(*inputs)

    def __array_function__(self, func, types, args, kwargs):
        if func is np.sinc and len(args) == 1 and not kwargs:
            return _sinc(_coerce(args[0]))
        raise _unsupported(func.__name__)


def _mono(arb_name: str, domain: float | None = None, open_domain: bool = False):
    """An increasing elementary function, from its values at the endpoints (x >= domain, or > if open)."""
    def f(a):
        a = _coerce(a)
        if domain is not None and (a.lo < domain or (open_domain and a.lo <= domain)):
            raise _DomainError(f"{arb_name} of an interval [{a.lo:.6g}, {a.hi:.6g}] reaching outside its domain")
        return _monotone(arb_name, a.lo, a.hi)
    return f


def _extreme(pick):
    def f(a, b):
        a, b = _coerce(a), _coerce(b)
        return Interval(pick(a.lo, b.lo), pick(a.hi, b.hi))
    return f


_UFUNCS: dict[str, Callable] = {
    "add": lambda a, b: _coerce(a) + b,
    "subtract": lambda a, b: _coerce(a) - b,
    "multiply": lambda a, b: _coerce(a) * b,
    "true_divide": lambda a, b: _coerce(a) / b,
    "divide": lambda a, b: _coerce(a) / b,
    "negative": lambda a: -_coerce(a),
    "positive": lambda a: _coerce(a),
    "power": lambda a, b: _coerce(a) ** b,
    "square": lambda a: _coerce(a) ** 2,
    "reciprocal": lambda a: 1.0 / _coerce(a),
    "absolute": lambda a: abs(_coerce(a)),
    "sqrt": _mono("sqrt", 0.0),
    "log": _mono("log", 0.0, open_domain=True),
    "exp": _mono("exp"),
    "tanh": _mono("tanh"),
    "sinh": _mono("sinh"),
    "arctan": _mono("atan"),
    "cosh": lambda a: _mono("cosh")(abs(_coerce(a))),
    "sin": lambda a: _trig("sin", _coerce(a)),
    "cos": lambda a: _trig("cos", _coerce(a)),
    "maximum": _extreme(max),
    "minimum": _extreme(min),
}

#: The operations an :class:`Interval` encloses (numpy names; ``sinc`` is numpy's normalized sinc).
SUPPORTED_OPERATIONS: tuple[str, ...] = ("+", "-", "*", "/", "**", "abs", *sorted(set(_UFUNCS) - {
    "add", "subtract", "multiply", "true_divide", "divide", "negative", "positive", "power", "absolute"}), "sinc")
