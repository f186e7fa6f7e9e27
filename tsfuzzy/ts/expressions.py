"""Scheduling variables written as text: ``"sin(x1)"``, ``"g * sinc(theta / pi) / (1 + theta**2)"``.

A :class:`StateExpression` is a function of the states given as a formula
in the states' names, so that it can be written into a certificate file
and read back (``tsfuzzy verify`` then proves a fuzzy Lyapunov function's
rate bound again from the file: :mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.file_rows`).
The formula is parsed with :mod:`ast` and only this grammar is accepted:

- numbers, the names of the states, and the constants ``pi`` and ``e``;
- ``+ - * / **`` and unary ``-`` / ``+``;
- calls of the functions of :data:`FUNCTIONS` (numpy's, so the same
  expression runs on arrays, on intervals and on interval gradients:
  :mod:`tsfuzzy.ts.intervals`, :mod:`tsfuzzy.ts.derivatives`).

Anything else (attributes, subscripts, other names, keywords, comparisons)
is refused with the offending piece quoted, so that reading a file never
runs code it holds.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..exceptions import ParameterError

__all__ = ["StateExpression", "FUNCTIONS", "CONSTANTS", "MAX_LENGTH"]

#: the functions a formula may call, by name, with their number of arguments (numpy's: they act on arrays,
#: and on intervals through their ufunc protocol, alike)
FUNCTIONS: dict[str, tuple[Callable[..., Any], int]] = {
    "sin": (np.sin, 1), "cos": (np.cos, 1), "tan": (np.tan, 1), "exp": (np.exp, 1), "log": (np.log, 1),
    "sqrt": (np.sqrt, 1), "tanh": (np.tanh, 1), "sinh": (np.sinh, 1), "cosh": (np.cosh, 1),
    "arctan": (np.arctan, 1), "abs": (np.abs, 1), "sinc": (np.sinc, 1), "maximum": (np.maximum, 2),
    "minimum": (np.minimum, 2),
}
#: the longest formula accepted (a file is read, not trusted)
MAX_LENGTH = 2000
#: the named constants a formula may use
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e}

_BINARY: dict[type, Callable[..., Any]] = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.true_divide,
           ast.Pow: np.power}
_UNARY: dict[type, Callable[..., Any]] = {ast.USub: np.negative, ast.UAdd: np.positive}


def _bad(text: str, node: ast.AST, why: str, index: dict[str, int]) -> ParameterError:
    piece = ast.get_source_segment(text, node) or type(node).__name__
    return ParameterError(f"the expression {text!r}: {piece!r} {why}; allowed: numbers, the states "
                          f"{list(index)}, {sorted(CONSTANTS)}, + - * / **, and the functions {sorted(FUNCTIONS)}")


def _compile(text: str, node: ast.AST, index: dict[str, int]) -> Callable[[Any], Any]:
    """The function x -> value of one node (recursively), states read as ``x[..., k]``."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        try:
            value = float(node.value)
        except OverflowError:
            raise _bad(text, node, "is too large a number", index) from None
        if not math.isfinite(value):
            raise _bad(text, node, "is not a finite number", index)
        return lambda x: value
    if isinstance(node, ast.Name):
        if node.id in index:
            k = index[node.id]
            return lambda x: x[..., k]
        if node.id in CONSTANTS:
            c = CONSTANTS[node.id]
            return lambda x: c
        raise _bad(text, node, "is not a state or a constant", index)
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        op, left, right = _BINARY[type(node.op)], _compile(text, node.left, index), _compile(text, node.right, index)
        if isinstance(node.op, ast.Pow):  # Python's ** (intervals and duals define it; numpy's power agrees)
            return lambda x: left(x) ** right(x)
        return lambda x: op(left(x), right(x))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        uop, arg = _UNARY[type(node.op)], _compile(text, node.operand, index)
        return lambda x: uop(arg(x))
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            raise _bad(text, node.func, "is not one of the functions allowed", index)
        if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
            raise _bad(text, node, "passes keyword or starred arguments", index)
        fn, arity = FUNCTIONS[node.func.id]
        if len(node.args) != arity:
            raise _bad(text, node, f"gives {len(node.args)} argument(s) to {node.func.id}, which takes {arity}", index)
        args = [_compile(text, a, index) for a in node.args]
        return lambda x: fn(*(a(x) for a in args))
    raise _bad(text, node, "is not part of the expression grammar", index)


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


@dataclass(frozen=True, eq=False)
class StateExpression:
    """A function theta(x) of the states written as a formula in their names (module notes).

    Parameters
    ----------
    text : str
        The formula, e.g. ``"sin(x1)"``.
    state_names : sequence of str
        The model's states, in order: ``x[..., k]`` is ``state_names[k]``.

    Examples
    --------
    >>> import numpy as np
    >>> f = StateExpression("sin(x1) + x2**2 / 2", ("x1", "x2"))
    >>> float(f(np.array([np.pi / 2, 2.0])))
    3.0
    >>> f.depends_on
    ('x1', 'x2')
    """

    text: str
    state_names: tuple[str, ...]
    _func: Callable = field(init=False, repr=False)
    _depends: tuple[str, ...] = field(init=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.text, str) or not self.text.strip():
            raise ParameterError(f"an expression must be a non-empty string, got {self.text!r}")
        names = tuple(str(s) for s in self.state_names)
        clash = sorted(set(names) & (set(FUNCTIONS) | set(CONSTANTS)))
        if clash or len(set(names)) != len(names) or not all(s.isidentifier() for s in names):
            raise ParameterError(f"state names {list(names)} must be distinct identifiers, none of them a function "
                                 f"or constant of the expressions ({clash})")
        if len(self.text) > MAX_LENGTH:
            raise ParameterError(f"an expression may be {MAX_LENGTH} characters long, got {len(self.text)}")
        try:
            tree = ast.parse(self.text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ParameterError(f"the expression {self.text!r} is not a formula: {exc.msg}") from None
        except (RecursionError, MemoryError, ValueError) as exc:
            raise ParameterError(f"the expression {self.text[:60]!r}... cannot be parsed ({type(exc).__name__})") \
                from None
        index = {s: k for k, s in enumerate(names)}
        try:
            func = _compile(self.text.strip(), tree.body, index)
        except RecursionError:
            raise ParameterError(f"the expression {self.text[:60]!r}... is nested too deeply") from None
        object.__setattr__(self, "state_names", names)
        object.__setattr__(self, "_func", func)
        object.__setattr__(self, "_depends", tuple(s for s in names if s in _names(tree.body)))

    @property
    def depends_on(self) -> tuple[str, ...]:
        """The states the formula reads, in the model's order."""
        return self._depends

    def __call__(self, x):
        """theta at ``x`` (states of shape (..., n), an interval box, or a box of interval gradients)."""
        return self._func(x)

    def __repr__(self) -> str:
        return f"StateExpression({self.text!r})"
