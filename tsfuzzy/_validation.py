"""Input checks shared by every module: numbers, choices, matrices, finiteness.

Every public entry of tsfuzzy validates its arguments with these helpers, so
the same value gets the same answer everywhere: a boolean is never a number,
2.7 is never a degree, NaN is never a tolerance. Each raises a library
exception (a ``ValueError`` subclass) that quotes the argument and says what
is allowed.
"""

from __future__ import annotations

import functools
import numbers
from typing import Any, Callable, Iterable, TypeVar

import numpy as np

from .exceptions import ArgumentTypeError, ParameterError, ShapeError

_F = TypeVar("_F", bound=Callable[..., Any])

__all__ = [
    "check_parameter", "check_matrix", "check_finite_array", "check_real", "check_integer",
    "check_tolerance", "check_decay_rate", "check_degree", "check_choice", "check_vector", "check_names",
    "MAX_TOLERANCE", "MAX_DEGREE", "renamed_keywords",
]

#: The largest re-check tolerance accepted: above it "verified" would mean little.
MAX_TOLERANCE = 1e-3
#: The largest Polya degree accepted (the LMI count grows like r^(d+2)).
MAX_DEGREE = 100


def _is_bool(value: Any) -> bool:
    return isinstance(value, (bool, np.bool_)) or (isinstance(value, np.ndarray) and value.dtype == bool)


def _where(owner: str) -> str:
    return f"{owner}: " if owner else ""


def check_real(
    name: str,
    value: Any,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    strict_minimum: bool = False,
    owner: str = "",
) -> float:
    """Return ``value`` as a finite float within the given limits.

    Parameters
    ----------
    name : str
        The argument's name, quoted in the message.
    value : object
        A real number (Python or numpy scalar). Booleans, strings, complex
        numbers, NaN and infinities are refused.
    minimum, maximum : float, optional
        Inclusive limits; ``strict_minimum=True`` makes the lower one strict.

    Raises
    ------
    ParameterError
        Naming the argument, the value and the allowed range.

    Examples
    --------
    >>> check_real("phi", 0.5, minimum=0.0, strict_minimum=True)
    0.5
    """
    where = _where(owner)
    allowed = _range_text(minimum, maximum, strict_minimum)
    if _is_bool(value) or isinstance(value, str) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise ParameterError(f"{where}{name} must be a real number{allowed}, got {value!r}")
    arr = np.asarray(value)
    if arr.ndim != 0 or not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr):
        raise ParameterError(f"{where}{name} must be a real number{allowed}, got {value!r}")
    x = float(arr)
    if not np.isfinite(x):
        raise ParameterError(f"{where}{name} must be finite{allowed}, got {value!r}")
    if minimum is not None and (x < minimum or (strict_minimum and x <= minimum)):
        raise ParameterError(f"{where}{name} must be a real number{allowed}, got {value!r}")
    if maximum is not None and x > maximum:
        raise ParameterError(f"{where}{name} must be a real number{allowed}, got {value!r}")
    return x


def _range_text(minimum, maximum, strict_minimum) -> str:
    if minimum is None and maximum is None:
        return ""
    lo = "" if minimum is None else f"{'>' if strict_minimum else '>='} {minimum:g}"
    hi = "" if maximum is None else f"<= {maximum:g}"
    return " " + " and ".join(p for p in (lo, hi) if p)


def check_integer(name: str, value: Any, *, minimum: int | None = None, maximum: int | None = None,
                  owner: str = "") -> int:
    """Return ``value`` as an int; 2.0 is accepted, 2.7, True and "2" are not.

    Examples
    --------
    >>> check_integer("degree", 2.0, minimum=0)
    2
    """
    where = _where(owner)
    allowed = _range_text(minimum, maximum, False)
    ok = not _is_bool(value) and isinstance(value, (numbers.Integral, numbers.Real)) and not isinstance(value, str)
    if ok:
        x = float(value)
        ok = np.isfinite(x) and x == int(x)
    if not ok:
        raise ParameterError(f"{where}{name} must be an integer{allowed}, got {value!r}")
    k = int(value)
    if (minimum is not None and k < minimum) or (maximum is not None and k > maximum):
        raise ParameterError(f"{where}{name} must be an integer{allowed}, got {value!r}")
    return k


def check_tolerance(value: Any) -> float:
    """The re-check's pass mark: a real number in (0, 1e-3].

    A tolerance of 0, a negative one or -inf would let an indefinite matrix
    pass the re-check: this is the one argument that could turn a wrong
    answer into a certificate, so it is never taken on trust.
    """
    return check_real("tolerance", value, minimum=0.0, strict_minimum=True, maximum=MAX_TOLERANCE)


def check_decay_rate(value: Any, *, allow_max: bool = True) -> float | str | None:
    """A decay rate alpha >= 0 (V' <= -2 alpha V), None (plain stability) or "max"."""
    if value is None:
        return None
    if isinstance(value, str):
        if allow_max and value == "max":
            return "max"
        allowed = '>= 0, "max" or None' if allow_max else ">= 0"
        raise ParameterError(f"decay_rate must be a real number {allowed}, got {value!r}")
    return check_real("decay_rate", value, minimum=0.0)


def check_degree(value: Any) -> int:
    """A Polya degree: an integer 0..100."""
    return check_integer("degree", value, minimum=0, maximum=MAX_DEGREE)


def check_choice(name: str, value: Any, choices: Iterable[str], *, normalize=None) -> str:
    """``value`` if it is one of ``choices`` (after ``normalize``), else a ParameterError listing them."""
    choices = tuple(choices)
    if not isinstance(value, str):
        raise ParameterError(f"{name} must be one of {choices}, got {value!r}")
    key = normalize(value) if normalize else value
    if key not in choices:
        raise ParameterError(f"{name} must be one of {choices}, got {value!r}")
    return key


def check_vector(name: str, value: Any, n: int) -> np.ndarray:
    """A finite vector of length ``n`` (a column or row of n entries is accepted)."""
    if _is_bool(value):
        raise ShapeError(f"{name} must be a vector of {n} real numbers, got {value!r}")
    arr = check_finite_array(name, value)
    if arr.size != n or (arr.ndim > 1 and max(arr.shape) != n):
        raise ShapeError(f"{name} must have shape ({n},), found {arr.shape}")
    return arr.reshape(n)


def check_parameter(
    name: str,
    value: Any,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    owner: str = "",
) -> float | np.ndarray:
    """Return ``value`` as a float (or a float array for parameter batches).

    Raises :class:`ParameterError` naming the parameter when the value is not a
    finite real number (booleans are not numbers), or violates the requested sign.
    """
    where = _where(owner)
    if _is_bool(value) or isinstance(value, str):
        raise ParameterError(f"{where}{name} must be a real number, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{where}{name} must be a real number, got {value!r}") from None
    if arr.ndim > 1:
        raise ParameterError(f"{where}{name} must be a scalar or a 1-D batch, got shape {arr.shape}")
    if arr.size == 0:
        raise ParameterError(f"{where}{name} must not be empty, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{where}{name} must be finite, got {value!r}")
    if positive and np.any(arr <= 0):
        raise ParameterError(f"{where}{name} must be > 0, got {value!r}")
    if nonnegative and np.any(arr < 0):
        raise ParameterError(f"{where}{name} must be >= 0, got {value!r}")
    return float(arr) if arr.ndim == 0 else arr


def check_finite_array(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as a float array, raising :class:`ShapeError` on NaN/inf or non-numbers.

    Booleans are not numbers here (a ``[[True, False]]`` gain is a mistake, not [[1, 0]]), in arrays or lists.
    """
    try:
        given = np.asarray(value)
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a numeric array, got {type(value).__name__}") from None
    if isinstance(value, str) or given.dtype == bool:
        raise ShapeError(f"{name} must be a numeric array, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} contains NaN or inf; every entry must be finite")
    return arr


def check_matrix(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """Check that ``value`` is a finite array of the given shape.

    ``None`` in ``shape`` accepts any size on that axis. A 1-D input is not
    silently reshaped: the message says the expected and the found shape.

    Examples
    --------
    >>> check_matrix("B", [[0.0], [1.0]], (2, None)).shape
    (2, 1)
    """
    arr = check_finite_array(name, value)
    expected = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
    if arr.ndim != len(shape) or any(s is not None and s != f for s, f in zip(shape, arr.shape)):
        raise ShapeError(f"{name} must have shape {expected}, found {arr.shape}")
    return arr


def check_names(name: str, names: Any, count: int | None = None) -> tuple[str, ...]:
    """``names`` as a tuple of distinct, non-empty strings (``count`` of them when given), else ShapeError.

    A bare string is refused (``"xv"`` would be read as the names "x" and "v"), as are repeated names: states
    and inputs are looked up by name (regions, outputs, ``state("x")``), so two with one name are ambiguous.

    Examples
    --------
    >>> check_names("state_names", ["x", "v"], 2)
    ('x', 'v')
    """
    if isinstance(names, (str, bytes)) or not isinstance(names, Iterable):
        raise ShapeError(f"{name} must be a sequence of names, e.g. ['x', 'v'], got {names!r}")
    out = tuple(names)
    if not all(isinstance(s, str) and s for s in out):
        raise ShapeError(f"{name} must hold non-empty strings, got {names!r}")
    repeated = sorted({s for s in out if out.count(s) > 1})
    if repeated:
        raise ShapeError(f"{name} = {list(out)} repeats {', '.join(repr(s) for s in repeated)}: names must be "
                         "unique (they are looked up by name); rename the repeated ones")
    if count is not None and len(out) != count:
        raise ShapeError(f"{name} has {len(out)} names for {count} {name.split('_')[0]}s")
    return out


def renamed_keywords(**renames: str) -> Callable[[_F], _F]:
    """Refuse keywords a public entry no longer takes, with a sentence naming the new one.

    ``@renamed_keywords(sampling_time="dt")``: a call with ``sampling_time=`` raises
    :class:`~tsfuzzy.ArgumentTypeError` (a TypeError, as Python's own for an unknown keyword) that says
    to use ``dt=``, the sampling period's name in python-control and in every tsfuzzy entry.
    """
    def decorate(fn: _F) -> _F:
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            old = [k for k in kwargs if k in renames]
            if old:
                k = old[0]
                raise ArgumentTypeError(f"{fn.__qualname__}() takes no keyword {k!r} any more: it is "
                                        f"{renames[k]}= now (the sampling period is dt, as in python-control)")
            return fn(*args, **kwargs)
        return wrapper  # type: ignore[return-value]
    return decorate
