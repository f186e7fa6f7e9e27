"""One BLAS thread for the library's own numerical work, so that a result does not depend on the machine's cores.

A multi-threaded BLAS may sum a product in another order than a single thread
does; the LMI searches take discrete steps (scalings, centering, re-checks at
a margin), so a last-bit difference can change which point a search returns
(measured with numpy 1.26's OpenBLAS 0.3.23: a robust map's bound differed by
0.5 % between one and two BLAS threads). :func:`one_blas_thread` runs its
function with one thread (threadpoolctl), once per call chain: a nested call
(a sweep's points, each a ``certify``) does not set the limit again. The
matrices here are small and Clarabel does its own linear algebra, so nothing
is lost; a caller's own numpy work outside tsfuzzy keeps its threads.
"""

from __future__ import annotations

import functools
import threading
from contextlib import contextmanager
from typing import Any, Callable, Iterator, TypeVar

from threadpoolctl import threadpool_limits

__all__ = ["one_blas_thread", "single_blas_thread"]

_F = TypeVar("_F", bound=Callable[..., Any])
_STATE = threading.local()


@contextmanager
def single_blas_thread() -> Iterator[None]:
    """BLAS limited to one thread inside the block (set once: nested blocks cost nothing)."""
    if getattr(_STATE, "depth", 0):
        _STATE.depth += 1
        try:
            yield
        finally:
            _STATE.depth -= 1
        return
    _STATE.depth = 1
    try:
        with threadpool_limits(limits=1, user_api="blas"):
            yield
    finally:
        _STATE.depth = 0


def one_blas_thread(fn: _F) -> _F:
    """Decorate a public entry: ``fn`` runs inside :func:`single_blas_thread`."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with single_blas_thread():
            return fn(*args, **kwargs)
    return wrapper  # type: ignore[return-value]
