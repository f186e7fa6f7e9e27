"""python-control objects as TS rules, and TS rules as python-control objects (see :mod:`tsfuzzy.interop`).

A continuous-time ``control.StateSpace`` is recognized without importing
python-control (none can exist unless the caller imported it): only its A and
B are used, C and D are ignored (tsfuzzy's laws feed back the whole state),
and a discrete-time system is refused.
"""

from __future__ import annotations

import re
import sys
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validation import check_finite_array
from ..exceptions import ArgumentTypeError, ParameterError, ShapeError

if TYPE_CHECKING:  # annotations only: no imports at run time
    from .model import Rule

__all__ = ["is_statespace", "statespace_parts", "rules_from", "rule_to_statespace", "as_ts_model"]

_DEFAULT_SIGNAL = re.compile(r"^[a-z]\[\d+\]$")  # python-control's generated labels: x[0], u[1], y[2]
_DEFAULT_SYSTEM = re.compile(r"^sys\[\d+\]$")


def _control_module():
    """The ``control`` module if it has been imported, else None."""
    return sys.modules.get("control")


def is_statespace(obj: Any) -> bool:
    """Whether ``obj`` is a ``control.StateSpace`` (False, without importing python-control, if it is not loaded)."""
    ct = _control_module()
    return ct is not None and isinstance(obj, getattr(ct, "StateSpace", ()))


def _is_other_system(obj: Any) -> bool:
    """A python-control system that is not a ``StateSpace`` (transfer function, nonlinear or FRD system)."""
    ct = _control_module()
    if ct is None:
        return False
    kinds = tuple(k for k in (getattr(ct, "InputOutputSystem", None), getattr(ct, "LTI", None))
                  if isinstance(k, type))
    return bool(kinds) and isinstance(obj, kinds)


def _refuse_system(obj: Any, where: str) -> ArgumentTypeError:
    return ArgumentTypeError(
        f"{where} is a {type(obj).__name__}; tsfuzzy takes a control.StateSpace (its A and B are the rule): "
        "convert a transfer function with control.ss(sys), knowing that its states are then those of the "
        "realization python-control chooses")


def statespace_parts(ss: Any, where: str, period: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], tuple[str, ...], str]:
    """(A, B, state names, input names, name) of a ``control.StateSpace`` in the model's time domain.

    ``period`` (the model's dt) None: the system must be continuous-time (``dt = 0``);
    T > 0: discrete-time with ``dt = T`` (e.g. from ``control.c2d``). A
    system with an unspecified time base (``dt = None`` or ``True``) is
    refused, since its A could mean either.

    C and D are ignored. Names are () (and the name "") where python-control
    generated them (``x[0]``, ``u[0]``, ``sys[3]``).

    Raises
    ------
    ParameterError
        A system whose time base is not the model's.
    ShapeError
        NaN or inf in A or B.
    """
    dt = ss.dt
    unspecified = dt is None or isinstance(dt, bool)
    if period is None and (unspecified or dt != 0):
        raise ParameterError(f"{where} has dt = {dt!r}, but the model is continuous-time: give a system with dt = 0, "
                             "or build a discrete-time model with dt= set to the systems' dt")
    if period is not None and (unspecified or dt == 0 or abs(float(dt) - period) >
                                      1e-12 * period):
        raise ParameterError(f"{where} has dt = {dt!r}, but the model is discrete-time with dt = "
                             f"{period!r} s: give systems sampled at that period (control.c2d)")
    A = check_finite_array(f"{where}.A", ss.A)
    B = check_finite_array(f"{where}.B", ss.B)

    def labels(values) -> tuple[str, ...]:
        values = tuple(str(v) for v in values)
        return () if all(_DEFAULT_SIGNAL.match(v) for v in values) else values

    name = str(getattr(ss, "name", "") or "")
    return A, B, labels(ss.state_labels), labels(ss.input_labels), "" if _DEFAULT_SYSTEM.match(name) else name


def _is_pair(item: Any) -> bool:
    if not isinstance(item, (tuple, list)) or len(item) != 2 or is_statespace(item):
        return False
    try:
        return all(np.ndim(part) == 2 for part in item)
    except ValueError:  # a ragged nested list is not a matrix
        return False


def _is_numeric(item: Any) -> bool:
    try:
        np.asarray(item, dtype=float)
    except (TypeError, ValueError):
        return False
    return not isinstance(item, str)


def _entries(value: Any, name: str) -> list:
    """``value`` as a list of per-rule entries (a single matrix or StateSpace is one entry)."""
    if is_statespace(value):
        return [value]
    if _is_other_system(value):
        raise _refuse_system(value, name)
    if isinstance(value, (str, bytes)):
        raise ShapeError(f"{name} must be a sequence of matrices, got {value!r}")
    try:
        if np.ndim(value) == 2:  # one matrix, not a list of its rows
            return [value]
    except ValueError:
        pass
    try:
        return list(value)
    except TypeError:
        raise ArgumentTypeError(f"{name} must be a sequence of rules (matrices, (A, B) pairs or "
                                f"control.StateSpace), got {type(value).__name__}") from None


def _with_own_b(entries: list, period: float | None = None
                ) -> list[tuple[Any, Any, tuple[str, ...], tuple[str, ...], str]]:
    """(A, B, states, inputs, name) of each entry of ``As`` when ``Bs`` is not given."""
    parts = []
    for j, item in enumerate(entries):
        where = f"As[{j}]"
        if is_statespace(item):
            parts.append(statespace_parts(item, where, period))
        elif _is_other_system(item):
            raise _refuse_system(item, where)
        elif _is_pair(item):
            parts.append((item[0], item[1], (), (), ""))
        elif _is_numeric(item):
            raise ShapeError(f"{where} is a matrix but Bs is not given: give Bs, or each rule as an (A, B) pair "
                             "or a control.StateSpace")
        else:
            raise ArgumentTypeError(f"{where} must be an (n, n) matrix, an (A, B) pair or a control.StateSpace, "
                                    f"got {type(item).__name__}")
    return parts


def rules_from(As: Any, Bs: Any = None, labels: Any = None, period: float | None = None) -> list[Rule]:
    """The rules of :meth:`tsfuzzy.TSModel.from_matrices` (see there for what ``As`` and ``Bs`` may hold)."""
    from .model import Rule

    if callable(Bs) and not is_statespace(Bs):
        raise ArgumentTypeError("Bs is a callable: pass the memberships by keyword, "
                                "TSModel.from_matrices(rules, memberships=h)")
    entries = _entries(As, "As")
    if not entries:
        raise ShapeError("a TS model needs at least one rule: As is empty")
    if Bs is None:
        parts = _with_own_b(entries, period)
    else:
        for j, item in enumerate(entries):
            if is_statespace(item) or _is_pair(item) or _is_other_system(item):
                kind = "control.StateSpace" if is_statespace(item) else type(item).__name__
                raise ShapeError(f"As[{j}] is a {kind} that holds its own B, and Bs is given too: give Bs=None "
                                 "with pairs or StateSpace rules, or plain matrices in As with Bs")
        B_list = _entries(Bs, "Bs")
        if len(B_list) == 1 and len(entries) > 1:
            B_list = B_list * len(entries)
        if len(entries) != len(B_list):
            raise ShapeError(f"got {len(entries)} A matrices and {len(B_list)} B matrices; "
                             "give one B per rule or one for all")
        parts = [(a, b, (), (), "") for a, b in zip(entries, B_list)]
    if labels is not None and (isinstance(labels, str) or len(labels) != len(parts)):
        raise ShapeError(f"labels must give one name per rule ({len(parts)}), got {labels!r}")
    rules = []
    for j, (a, b, states, inputs, name) in enumerate(parts):
        label = str(labels[j]) if labels is not None else (name or f"rule {j + 1}")
        rules.append(Rule(check_finite_array(f"A_{j + 1}", a), check_finite_array(f"B_{j + 1}", b), label,
                          states, inputs))
    return rules


def rule_to_statespace(rule: Rule) -> Any:
    """``rule`` as ``control.StateSpace(A, B, I, 0)`` with named states, inputs and outputs (= the states)."""
    import control

    n, m = rule.B.shape
    states = list(rule.state_names or [f"x{k + 1}" for k in range(n)])
    inputs = list(rule.input_names or [f"u{k + 1}" for k in range(m)])
    return control.ss(rule.A, rule.B, np.eye(n), np.zeros((n, m)), rule.dt or 0, states=states,
                      inputs=inputs, outputs=states, name=rule.label or None)


def as_ts_model(value: Any) -> Any:
    """A ``control.StateSpace`` as a one-rule TS model (no memberships, one common gain); anything else as is.

    The model is not marked exact: its certificate is about the linear
    system given, whatever plant it came from.
    """
    if not is_statespace(value):
        return value
    from .model import TSModel

    dt = value.dt
    T = float(dt) if dt is not None and not isinstance(dt, bool) and dt > 0 else None  # a discrete system, dt = T
    return TSModel(rules_from([value], period=T), info={"source": "control.StateSpace"}, dt=T)
