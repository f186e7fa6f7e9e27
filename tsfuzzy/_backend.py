"""Two array backends for the same physics: numpy (batches) and plain floats (one trajectory).

The plant and controller formulas are written once against this small
interface; with floats and the ``math`` module a single trajectory's
right-hand side costs a few microseconds instead of tens (numpy's per-call
overhead dominates for 4-state systems), which is what makes LSODA fast.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["NUMPY", "SCALAR"]


class _Numpy:
    exp = staticmethod(np.exp)
    tanh = staticmethod(np.tanh)
    sign = staticmethod(np.sign)
    abs = staticmethod(np.abs)
    clip = staticmethod(np.clip)
    where = staticmethod(np.where)


def _sign(v):
    return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)


def _clip(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


class _Scalar:
    exp = staticmethod(math.exp)
    tanh = staticmethod(math.tanh)
    sign = staticmethod(_sign)
    abs = staticmethod(abs)
    clip = staticmethod(_clip)
    where = staticmethod(lambda c, a, b: a if c else b)


NUMPY = _Numpy()
SCALAR = _Scalar()
