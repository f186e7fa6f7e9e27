"""Input checks shared by every module: parameters, matrices, finiteness."""

from __future__ import annotations

from typing import Any

import numpy as np

from .exceptions import ParameterError, ShapeError

__all__ = ["check_parameter", "check_matrix", "check_finite_array"]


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
    finite real number, or violates the requested sign.
    """
    where = f"{owner}: " if owner else ""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{where}{name} must be a real number, got {value!r}") from None
    if arr.ndim > 1:
        raise ParameterError(f"{where}{name} must be a scalar or a 1-D batch, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{where}{name} must be finite, got {value!r}")
    if positive and np.any(arr <= 0):
        raise ParameterError(f"{where}{name} must be > 0, got {value!r}")
    if nonnegative and np.any(arr < 0):
        raise ParameterError(f"{where}{name} must be >= 0, got {value!r}")
    return float(arr) if arr.ndim == 0 else arr


def check_finite_array(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as a float array, raising :class:`ShapeError` on NaN/inf."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a numeric array, got {type(value).__name__}") from None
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
