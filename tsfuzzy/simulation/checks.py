"""Argument checks of :func:`tsfuzzy.simulate`: times, steps, tolerances and the input limit.

Every check raises :class:`~tsfuzzy.ParameterError` quoting the argument and
saying what is allowed. Booleans and strings are not numbers here (numpy
would turn ``True`` into 1.0 and ``"2"`` into 2.0).
"""

from __future__ import annotations

import numbers

import numpy as np

from .._validation import check_integer, check_real
from ..exceptions import ParameterError

__all__ = ["T_FINAL_MAX", "positive_number", "check_times", "check_u_max", "ADAPTIVE"]

#: The longest simulated time accepted, in s (about 11.6 days). Longer runs of the
#: plants modelled here (time constants of ms to s) cannot finish in reasonable time.
T_FINAL_MAX = 1e6

#: Methods that choose their own steps: ``dt`` does not apply to them.
ADAPTIVE = ("lsoda", "radau")


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def positive_number(name: str, value, *, what: str = "a positive finite number") -> float:
    """``value`` as a float when it is a real, finite and > 0 number, else ParameterError quoting it."""
    try:
        return check_real(name, value, minimum=0.0, strict_minimum=True)
    except ParameterError:
        raise ParameterError(f"{name} must be {what}, got {value!r}") from None


def check_times(t_final, method, dt, n_points, max_steps, rtol):
    """Validate the time arguments of simulate; returns ``(t_final, dt, n_points)``.

    Refused: t_final not in (0, T_FINAL_MAX]; ``step`` (the rk4 step, ``dt`` here) for an adaptive
    method (it would be ignored); for "rk4" a missing, non-positive or non-finite step,
    ``step > t_final`` (one coarse step), or more than ``max_steps`` steps.
    """
    t_final = positive_number("t_final", t_final, what="a positive finite number of seconds")
    if t_final > T_FINAL_MAX:
        raise ParameterError(f"t_final = {t_final:g} s is longer than the {T_FINAL_MAX:g} s tsfuzzy simulates; "
                             "split the run or rescale time")
    n_points = check_integer("n_points", n_points, minimum=2)
    positive_number("rtol", rtol)
    max_steps = check_integer("max_steps", max_steps, minimum=1)
    if method in ADAPTIVE:
        if dt is not None:
            raise ParameterError(f"step={dt!r} applies to method='rk4' only; method={method!r} chooses its own "
                                 "steps (set rtol/atol instead, or use method='rk4')")
        return t_final, None, int(n_points)
    if dt is None:
        raise ParameterError("method='rk4' needs a positive step, got step=None")
    dt = positive_number("step", dt, what="a positive finite step in s for method='rk4'")
    if dt > t_final:
        raise ParameterError(f"step = {dt:g} s is longer than t_final = {t_final:g} s: rk4 would take one coarse "
                             "step; give step <= t_final")
    n_steps = int(np.ceil(t_final / dt - 1e-9))
    if n_steps > max_steps:
        raise ParameterError(f"t_final / step = {t_final:g} / {dt:g} is {n_steps} rk4 steps, more than "
                             f"max_steps = {max_steps}; raise step or max_steps")
    return t_final, dt, int(n_points)


def check_u_max(u_max, n_inputs: int, input_names=()):
    """The actuator limit as a float array of shape (n_inputs,), or None.

    ``u_max`` is a positive finite number (every input) or a sequence of
    ``n_inputs`` of them; ``np.inf`` is not allowed (give None for no limit).
    """
    if u_max is None:
        return None
    names = f" for inputs {tuple(input_names)}" if input_names else ""
    allowed = f"a positive finite number or {n_inputs} of them{names}"
    if isinstance(u_max, np.ndarray) and u_max.ndim == 0:
        u_max = u_max.item()
    if _is_real(u_max):
        values = [u_max]
    elif isinstance(u_max, (list, tuple, np.ndarray)) and np.ndim(u_max) == 1:
        values = list(np.asarray(u_max, dtype=object))
    else:
        raise ParameterError(f"u_max must be {allowed}, got {u_max!r}")
    if not all(_is_real(v) and np.isfinite(float(v)) and float(v) > 0 for v in values) or \
            len(values) not in (1, n_inputs):
        raise ParameterError(f"u_max must be {allowed}, got {u_max!r}")
    return np.broadcast_to(np.asarray(values, dtype=float), (n_inputs,)).copy()
