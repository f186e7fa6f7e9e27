"""Guaranteed enclosures of a function's gradient over a box: forward differentiation on intervals.

A scheduling variable theta(x), written once with numpy operations (see
:mod:`tsfuzzy.ts.intervals`), is evaluated on a :class:`DualBox`: state k is
the pair (X_k, e_k), the interval of x_k and the k-th unit gradient, and
every operation carries the chain rule with interval arithmetic,

    (u, du) + (v, dv) = (u + v, du + dv),   (u, du) (v, dv) = (u v, du v + u dv),
    f((u, du)) = (f(u), f'(u) du)   for f in sin, cos, exp, tanh, sqrt, log, ...

so the result (Theta, dTheta) holds theta(x) and grad theta(x) for every x of
the box (each interval operation rounds outwards). ``abs``, ``maximum`` and
``minimum`` are differentiated only where the sign is known on the box (else
NotEnclosableError); ``np.sinc`` takes |sinc'(y)| <= pi min(1/2, pi |y| / 3)
(from sinc(y) = int_0^1 cos(pi y t) dt).

References
----------
L. B. Rall, Automatic Differentiation: Techniques and Applications, LNCS 120,
Springer 1981 (interval forward differentiation). R. E. Moore, R. B.
Kearfott, M. J. Cloud, Introduction to Interval Analysis, SIAM 2009, ch. 6.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

from ..exceptions import NotEnclosableError
from .enclosure import IntervalBox
from .intervals import Interval, _coerce

__all__ = ["Dual", "DualBox", "gradient_enclosure"]

_PI_OUT = Interval(math.nextafter(math.pi, 0.0), math.nextafter(math.pi, math.inf))


class Dual:
    """An interval value and the intervals of its partial derivatives (one per state of the box)."""

    __slots__ = ("value", "grad")
    __array_priority__ = 1001
    __hash__ = None  # type: ignore[assignment]

    def __init__(self, value: Interval, grad: Sequence[Interval]):
        self.value, self.grad = value, tuple(grad)

    @staticmethod
    def _of(other, n: int) -> "Dual":
        if isinstance(other, Dual):
            return other
        zero = Interval(0.0, 0.0)
        return Dual(_coerce(other), (zero,) * n)

    def _chain(self, value: Interval, slope: Interval) -> "Dual":
        return Dual(value, tuple(slope * g for g in self.grad))

    def __add__(self, other):
        o = Dual._of(other, len(self.grad))
        return Dual(self.value + o.value, tuple(a + b for a, b in zip(self.grad, o.grad)))

    __radd__ = __add__

    def __neg__(self):
        return Dual(-self.value, tuple(-g for g in self.grad))

    def __pos__(self):
        return self

    def __sub__(self, other):
        return self + (-Dual._of(other, len(self.grad)))

    def __rsub__(self, other):
        return Dual._of(other, len(self.grad)) - self

    def __mul__(self, other):
        o = Dual._of(other, len(self.grad))
        return Dual(self.value * o.value, tuple(a * o.value + self.value * b for a, b in zip(self.grad, o.grad)))

    __rmul__ = __mul__

    def __truediv__(self, other):
        o = Dual._of(other, len(self.grad))
        q = self.value / o.value
        return Dual(q, tuple((a - q * b) / o.value for a, b in zip(self.grad, o.grad)))

    def __rtruediv__(self, other):
        return Dual._of(other, len(self.grad)) / self

    def __pow__(self, p):
        if isinstance(p, Dual):
            raise NotEnclosableError("x ** y with y depending on the state is not differentiated on intervals")
        p = float(p)
        if p == 0.0:
            return Dual._of(1.0, len(self.grad))
        return self._chain(self.value ** p, (self.value ** (p - 1.0)) * p if p != 1.0 else Interval(1.0, 1.0))

    __rpow__ = Interval.__rpow__  # c ** x = exp(x log c), c > 0: the same formula carries the derivative

    def __abs__(self):
        if self.value.lo > 0:
            return self
        if self.value.hi < 0:
            return -self
        raise NotEnclosableError("abs of a state-dependent value that may be 0 on the box has no derivative there")

    def _refuse(self, *_):
        raise NotEnclosableError("a comparison or branch on the state has no derivative on intervals")

    __lt__ = __le__ = __gt__ = __ge__ = __bool__ = __float__ = _refuse

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs:
            raise NotEnclosableError(f"numpy.{ufunc.__name__}.{method} with {sorted(kwargs)} is not supported")
        impl = _UFUNCS.get(ufunc.__name__)
        if impl is None:
            raise NotEnclosableError(f"numpy.{ufunc.__name__} is not differentiated on intervals")
        return impl(*inputs)

    def __array_function__(self, func, types, args, kwargs):
        if func is np.sinc and len(args) == 1 and not kwargs:
            return _sinc(args[0])
        raise NotEnclosableError(f"numpy.{func.__name__} is not differentiated on intervals")


def _unary(f: Callable[[Interval], Any], slope: Callable[[Interval, Interval], Any]):
    def apply(a):
        if not isinstance(a, Dual):
            return f(_coerce(a))
        value = f(a.value)
        return a._chain(value, slope(a.value, value))
    return apply


def _sinc(a):
    if not isinstance(a, Dual):
        return np.sinc(_coerce(a))
    y = abs(a.value)
    top = min(0.5, math.pi * y.hi / 3.0) * 1.0000001
    bound = _PI_OUT * Interval(0.0, top)
    return a._chain(np.sinc(a.value), Interval(-bound.hi, bound.hi))


def _binary(name: str):
    def apply(a, b):
        n = len(a.grad) if isinstance(a, Dual) else len(b.grad)
        x, y = Dual._of(a, n), Dual._of(b, n)
        if name == "add":
            return x + y
        if name == "subtract":
            return x - y
        if name == "multiply":
            return x * y
        return x / y
    return apply


def _extreme(pick_first: Callable[[Interval, Interval], bool]):
    def apply(a, b):
        n = len(a.grad) if isinstance(a, Dual) else len(b.grad)
        x, y = Dual._of(a, n), Dual._of(b, n)
        if pick_first(x.value, y.value):
            return x
        if pick_first(y.value, x.value):
            return y
        raise NotEnclosableError("maximum/minimum whose branch depends on the state has no derivative on the box")
    return apply


_ONE = Interval(1.0, 1.0)
_UFUNCS: dict[str, Callable] = {
    "add": _binary("add"), "subtract": _binary("subtract"), "multiply": _binary("multiply"),
    "true_divide": _binary("divide"), "divide": _binary("divide"),
    "negative": lambda a: -a, "positive": lambda a: a,
    "power": lambda a, p: a ** p if isinstance(a, Dual) else p.__rpow__(a),
    "square": lambda a: a ** 2, "reciprocal": lambda a: 1.0 / a,
    "absolute": lambda a: abs(a),
    "sin": _unary(np.sin, lambda u, v: np.cos(u)),
    "cos": _unary(np.cos, lambda u, v: -np.sin(u)),
    "exp": _unary(np.exp, lambda u, v: v),
    "tanh": _unary(np.tanh, lambda u, v: _ONE - v ** 2),
    "sinh": _unary(np.sinh, lambda u, v: np.cosh(u)),
    "cosh": _unary(np.cosh, lambda u, v: np.sinh(u)),
    "sqrt": _unary(np.sqrt, lambda u, v: 0.5 / v),
    "log": _unary(np.log, lambda u, v: 1.0 / u),
    "arctan": _unary(np.arctan, lambda u, v: 1.0 / (_ONE + u ** 2)),
    "maximum": _extreme(lambda x, y: x.lo >= y.hi),
    "minimum": _extreme(lambda x, y: x.hi <= y.lo),
}


class DualBox(IntervalBox):
    """The argument ``x`` of theta on a box, with gradients: ``x[..., k]`` is the pair (X_k, e_k)."""

    __slots__ = ()

    def __init__(self, intervals: Sequence[Interval]):
        n = len(intervals)
        zero, one = Interval(0.0, 0.0), Interval(1.0, 1.0)
        duals: list[Any] = [Dual(I, tuple(one if j == k else zero for j in range(n))) for k, I in enumerate(intervals)]
        super().__init__(duals)


def gradient_enclosure(func: Callable, lo: Any, hi: Any) -> tuple[Interval, tuple]:
    """(theta's interval, its gradient's intervals) over the box [lo, hi] (one entry per state).

    Raises
    ------
    NotEnclosableError
        ``func`` uses an operation with no interval derivative here, or its
        result is not a function of the state (a constant is returned with a
        zero gradient).
    """
    box = DualBox([Interval(float(a), float(b)) for a, b in zip(lo, hi)])
    try:
        out = func(box)
    except ZeroDivisionError as exc:  # pragma: no cover - Interval raises its own domain error first
        raise NotEnclosableError(str(exc)) from None
    if isinstance(out, Dual):
        return out.value, out.grad
    if isinstance(out, Interval):
        raise NotEnclosableError("theta returned an interval without its derivative (it bypassed the state)")
    v = _coerce(out)
    zero = Interval(0.0, 0.0)
    return v, (zero,) * len(box)
