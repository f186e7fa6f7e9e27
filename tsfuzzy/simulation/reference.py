"""Setpoint signals with the derivatives that model-based controllers need."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from ..exceptions import ParameterError

__all__ = ["Reference", "Constant", "Step", "as_reference"]


class Reference:
    """A position setpoint r(t). ``evaluate(t)`` returns (r, r', r'', r''').

    Values may be arrays of shape (N,) for a batch of setpoints. A subclass
    implements ``evaluate``; calling a reference gives r(t) alone.

    Attributes
    ----------
    size : int or None
        The batch size of the setpoints, or None for a single one.

    See Also
    --------
    Constant, Step, SetpointRamp
    """

    def evaluate(self, t):  # pragma: no cover - abstract
        raise NotImplementedError

    def __call__(self, t):
        return self.evaluate(t)[0]

    def scalar(self):
        """A float-only ``f(t)`` giving r and its first three derivatives, or None for a batch."""
        return None

    @property
    def size(self) -> int | None:
        """Batch size of the setpoints, or None for a single one."""
        return None


@dataclass(frozen=True, eq=False)
class Step(Reference):
    """A step from ``initial`` to ``final`` at ``time`` (derivatives zero away from it).

    Parameters
    ----------
    final : float or ndarray of shape (N,)
        The setpoint after the step (an array: a batch of N setpoints).
    time : float
        When the step happens (s).
    initial : float
        The setpoint before it.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> tsf.Step(1.0, time=0.5)(np.array([0.0, 1.0]))
    array([0., 1.])
    """

    final: float | np.ndarray = 1.0
    time: float = 0.0
    initial: float = 0.0

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        r = np.where(t >= self.time, np.asarray(self.final, dtype=float), self.initial) + 0.0 * t
        z = np.zeros_like(r)
        return r, z, z, z

    @property
    def size(self):
        v = np.asarray(self.final)
        return None if v.ndim == 0 else v.shape[0]

    def scalar(self):
        if self.size is not None:
            return None
        before, after, t0 = (float(self.initial), 0.0, 0.0, 0.0), (float(self.final), 0.0, 0.0, 0.0), self.time
        return lambda t: after if t >= t0 else before


class Constant(Step):
    """A constant setpoint (or a batch of them): a step that happened at t = -inf.

    Parameters
    ----------
    value : float or ndarray of shape (N,)
        The setpoint (an array: a batch of N setpoints, one run each).

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> float(tsf.Constant(0.2)(3.0)), tsf.Constant(np.array([0.001, 0.01])).size
    (0.2, 2)
    """

    def __init__(self, value: float | np.ndarray = 0.0):
        super().__init__(final=value, time=-np.inf, initial=0.0)

    @property
    def value(self):
        return self.final


@dataclass(frozen=True, eq=False)
class _Callable(Reference):
    func: Callable

    def evaluate(self, t):
        r = np.asarray(np.vectorize(self.func, otypes=[float])(t), dtype=float)
        z = np.zeros_like(r)
        return r, z, z, z


def as_reference(reference) -> Reference:
    """Accept a :class:`Reference`, a number or array (constant), or a callable r(t).

    A callable's derivatives are taken as zero; give a :class:`Reference`
    subclass when a controller needs them (the sliding-mode law does).
    """
    if isinstance(reference, Reference):
        return reference
    if callable(reference):
        return _Callable(reference)
    arr = np.asarray(reference, dtype=float)
    if arr.ndim > 1 or not np.all(np.isfinite(arr)):
        raise ParameterError(f"reference must be a finite number or a 1-D array of setpoints, got {reference!r}")
    return Constant(arr if arr.ndim else float(arr))
