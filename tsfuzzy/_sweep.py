"""The executor-agnostic core of :func:`tsfuzzy.sweep` (a shared utility: every stage may import it).

:mod:`tsfuzzy.parallel` is the public face; this module holds the code so
that stages below ``parallel`` in the layering (``simulation``: batches run
in chunks on an executor, :mod:`tsfuzzy.simulation.distributed`) can use the
same interface without importing upward. It imports no stage of tsfuzzy.

:func:`sweep` maps a function over a list of items with any
:class:`concurrent.futures.Executor`: none (serial, the default), a
:class:`~concurrent.futures.ProcessPoolExecutor`, a
:class:`~concurrent.futures.ThreadPoolExecutor`, loky's executor, or a Dask
cluster (``dask.distributed.Client``, or its ``get_executor()``). The results
come back in the order of the items, the same whichever executor ran them.
The function and the items travel by cloudpickle (lambdas, closures and
functions of a notebook's ``__main__`` work with every executor).

Every item runs with one BLAS thread, on every executor (:mod:`tsfuzzy._blas`, in
the caller's process and in each worker's): Dask's workers start with one
(``OPENBLAS_NUM_THREADS=1``, its nanny's default), a process pool's inherit
the caller's, and a multi-threaded BLAS may round a product differently, so
that one LMI search took another path (measured: a robust map's bounds
differed by 0.5 % between Dask and a process pool until both ran
single-threaded). The small matrices of a sweep's points gain nothing from
BLAS threads, and the executor's workers are the parallelism.
"""

from __future__ import annotations

import math
import os
import reprlib
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ThreadPoolExecutor, wait
from typing import Any

import cloudpickle
import numpy as np

from ._blas import single_blas_thread
from .exceptions import ParameterError

__all__ = ["sweep", "compiled", "forget", "check_executor", "progress_bar"]

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 80


def check_executor(executor) -> Executor | None:
    """The executor to submit to: None, an Executor, or a Dask ``Client`` (its ``get_executor()``)."""
    if executor is None or isinstance(executor, Executor):
        return executor
    get = getattr(executor, "get_executor", None)
    if callable(get):
        ex = get()
        if isinstance(ex, Executor):
            return ex
    raise ParameterError(
        f"executor must be None (serial), a concurrent.futures.Executor (e.g. ProcessPoolExecutor(2), "
        f"dask.distributed.Client(...).get_executor()) or a dask.distributed.Client, got {executor!r}")


def _workers(executor: Executor) -> int:
    n = getattr(executor, "_max_workers", None)
    if not isinstance(n, int):
        client = getattr(executor, "_client", None)  # dask's ClientExecutor
        try:
            n = sum(client.nthreads().values()) if client is not None else None
        except Exception:  # noqa: BLE001 - only a hint for the chunk size
            n = None
    return max(1, n if isinstance(n, int) and n > 0 else (os.cpu_count() or 1))


def _run_chunk(fn, start: int, items: list) -> list:
    """fn over items; an exception is re-raised with the index and the item in a note."""
    out = []
    for k, item in enumerate(items):
        try:
            out.append(fn(item))
        except Exception as exc:
            exc.add_note(f"tsfuzzy.sweep: raised by fn(items[{start + k}]), item {_REPR.repr(item)}")
            raise
    return out


def _run_packed(fn_blob: bytes, start: int, items_blob: bytes) -> bytes:
    """Worker side: unpack fn and the items, run them (one BLAS thread: see the module notes), pack the results."""
    with single_blas_thread():
        return cloudpickle.dumps(_run_chunk(cloudpickle.loads(fn_blob), start, cloudpickle.loads(items_blob)))


def _pack(what: str, obj) -> bytes:
    try:
        return cloudpickle.dumps(obj)
    except Exception as exc:  # noqa: BLE001 - cloudpickle raises many types (TypeError, PicklingError, ...)
        raise ParameterError(
            f"sweep: cannot send {what} to the executor's workers, it cannot be pickled "
            f"({type(exc).__name__}: {exc}). Pass a function and items that hold no open files, locks or "
            "sockets, or use executor=None (serial) or a ThreadPoolExecutor") from exc


def progress_bar(progress, total: int):
    """A tqdm bar on stderr (``progress`` True or its label), or None when ``progress`` is False."""
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=progress if isinstance(progress, str) else "sweep", unit="item")


def sweep(fn: Callable[[Any], Any], items: Iterable, *, executor=None, progress: bool | str = False,
          chunksize: int | None = None) -> list:
    """``[fn(item) for item in items]``, serially or on any executor, in the order of ``items``.

    Parameters
    ----------
    fn : callable
        One argument, one item. With process or Dask executors ``fn``, the
        items and the results travel by cloudpickle: lambdas and closures are
        fine, open files, locks and sockets are not.
    items : iterable
        Materialized into a list first.
    executor : None, concurrent.futures.Executor or dask.distributed.Client
        None runs in this process. Any executor runs chunks of items as tasks
        (``ProcessPoolExecutor(2)``, ``ThreadPoolExecutor``, loky's
        ``get_reusable_executor()``, ``client.get_executor()``); a Dask
        ``Client`` is used through its ``get_executor()``. The executor is not
        shut down.
    progress : bool or str
        Show a tqdm progress bar (a string is its label), advanced per chunk.
    chunksize : int, optional
        Items per task; default about four tasks per worker (1 when serial).
        Each task unpacks ``fn`` once, so state that ``fn`` caches per process
        (compiled problems) is built once per worker.

    Returns
    -------
    list
        ``fn(item)`` for every item, in order.

    Raises
    ------
    ParameterError
        ``fn`` not callable, ``chunksize`` not a positive integer, ``executor``
        of another kind, or ``fn`` / items that cannot be pickled for a
        process executor.
    Exception
        The first (in the order of ``items``) exception raised by ``fn``,
        of its own type, with a note naming the index and the item.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.sweep(lambda k: k * k, range(5))
    [0, 1, 4, 9, 16]
    """
    if not callable(fn):
        raise ParameterError(f"sweep: fn must be a callable of one item, got {fn!r}")
    if chunksize is not None and (isinstance(chunksize, bool) or not isinstance(chunksize, (int, np.integer))
                                  or chunksize < 1):
        raise ParameterError(f"sweep: chunksize must be None or a positive integer, got {chunksize!r}")
    if not isinstance(progress, (bool, str)):
        raise ParameterError(f"sweep: progress must be True, False or a label (str), got {progress!r}")
    try:
        items = list(items)
    except TypeError:
        raise ParameterError(f"sweep: items must be an iterable, got {items!r}") from None
    ex = check_executor(executor)
    bar = progress_bar(progress, len(items))
    try:
        with single_blas_thread():  # in this process (serial, threads); a worker's: _run_packed
            if ex is None:
                if bar is None:
                    return _run_chunk(fn, 0, items)
                out = []
                for k, item in enumerate(items):
                    out.extend(_run_chunk(fn, k, [item]))
                    bar.update(1)
                return out
            return _submit_all(fn, items, ex, chunksize, bar)
    finally:
        if bar is not None:
            bar.close()


def _submit_all(fn, items: list, ex: Executor, chunksize: int | None, bar) -> list:
    n = len(items)
    if n == 0:
        return []
    size = int(chunksize) if chunksize is not None else max(1, math.ceil(n / (4 * _workers(ex))))
    starts = list(range(0, n, size))
    threads = isinstance(ex, ThreadPoolExecutor)  # same process: nothing to pickle
    fn_blob = None if threads else _pack(f"fn={_REPR.repr(fn)}", fn)  # once for every chunk
    futures: dict[Future[Any], int] = {}
    try:
        for c, s in enumerate(starts):
            chunk = items[s:s + size]
            f: Future[Any]
            if fn_blob is None:  # threads
                f = ex.submit(_run_chunk, fn, s, chunk)
            else:
                f = ex.submit(_run_packed, fn_blob, s, _pack(f"items[{s}:{s + len(chunk)}]", chunk))
            futures[f] = c
        results: list = [None] * len(starts)
        failure: tuple[int, BaseException] | None = None
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                c = futures[f]
                if f.cancelled():
                    continue
                exc = f.exception()
                if exc is None:
                    results[c] = f.result() if threads else cloudpickle.loads(f.result())
                    if bar is not None:
                        bar.update(len(results[c]))
                elif failure is None or c < failure[0]:
                    failure = (c, exc)
            if failure is not None:
                # the error of serial order: wait only for the chunks before the failed one
                for f in pending:
                    if futures[f] > failure[0]:
                        f.cancel()
                pending = {f for f in pending if futures[f] < failure[0]}
        if failure is not None:
            raise failure[1]
        return [r for chunk in results for r in chunk]
    finally:
        for f in futures:
            if not f.done():
                f.cancel()


# -- per-process caches of compiled work ---------------------------------------------------------------

_LOCAL = threading.local()
_CACHE_SIZE = 4


def compiled(token: str, build: Callable[[], Any]) -> Any:
    """``build()`` once per process and thread for ``token`` (the last few tokens are kept).

    For functions given to :func:`sweep` that compile a problem once per
    worker: ``token`` names the sweep (e.g. a ``uuid4().hex`` made by the
    caller), ``build`` makes the object. Thread-local, so a
    ThreadPoolExecutor's threads never share a mutable problem.
    """
    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = OrderedDict()
    if token in cache:
        cache.move_to_end(token)
        return cache[token]
    value = cache[token] = build()
    while len(cache) > _CACHE_SIZE:
        cache.popitem(last=False)
    return value


def forget(token: str) -> None:
    """Drop ``token``'s compiled object from this thread's cache (after a serial sweep)."""
    cache = getattr(_LOCAL, "cache", None)
    if cache is not None:
        cache.pop(token, None)
