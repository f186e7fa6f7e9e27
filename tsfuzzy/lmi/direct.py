"""A direct Clarabel backend: an LMI program compiled by evaluating its affine maps on a basis.

Every constraint of an LMI program is an affine matrix function F(x) that
must be PSD. Evaluated once at x = 0 and once per basis vector of the
decision variables (all in one batched numpy call, the same code that builds
the cvxpy problem), it gives F0 and F_k; Clarabel then solves
min q^T x s.t. b - A x in PSD cones with b = svec(F0), A[:, k] = -svec(F_k)
(svec: upper triangle by columns, off-diagonals times sqrt 2, Clarabel's
convention). This skips cvxpy's compile, which dominates small LMIs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from .solvers import SolveOutcome, clarabel_group, guarded_call

__all__ = ["VarSpec", "Slot", "solve_direct", "transpose", "bmat_any"]

SQRT2 = np.sqrt(2.0)


def transpose(M):
    """Matrix transpose for cvxpy expressions, 2-D arrays and batches of matrices."""
    if isinstance(M, np.ndarray):
        return np.swapaxes(M, -1, -2)
    return M.T


def sym(M):
    """The symmetric part (M + M^T) / 2 of a cvxpy expression, a 2-D array or a batch of matrices."""
    return (M + transpose(M)) / 2


def bmat_any(rows):
    """np.block for batches: 2-D blocks are broadcast to the batch of the others."""
    lead = ()
    for row in rows:
        for b in row:
            if isinstance(b, np.ndarray) and b.ndim > 2:
                lead = b.shape[:-2]
    if not lead:
        return np.block([[np.asarray(b, dtype=float) for b in row] for row in rows])
    return np.block([[np.broadcast_to(np.asarray(b, dtype=float), lead + np.shape(b)[-2:]) for b in row]
                     for row in rows])


@dataclass(frozen=True)
class VarSpec:
    name: str
    shape: tuple
    symmetric: bool = False


class Slot:
    """Holds a solved variable's value (the interface of a cvxpy Variable that callers read)."""

    def __init__(self, value=None):
        self.value = value


def _size(v: VarSpec) -> int:
    if v.symmetric:
        n = v.shape[0]
        return n * (n + 1) // 2
    return int(np.prod(v.shape)) if v.shape else 1


@lru_cache(maxsize=64)
def _triangle(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows i and columns j of the upper triangle (i <= j), by columns: the order of the basis and of svec."""
    j, i = np.tril_indices(n)  # the lower triangle by rows, transposed
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def _basis(specs):
    """Batched values: index 0 is x = 0, index 1 + k is the k-th basis vector.

    A symmetric variable's coordinates are its svec (the basis is orthonormal,
    as Clarabel's own PSD cones are): the solver sees the same geometry in
    the variables as in the cones, which keeps the Newton systems of larger
    problems as well conditioned as a hand-written svec formulation.
    """
    sizes = [_size(v) for v in specs]
    k = sum(sizes)
    vals, offset = {}, 1
    for v, size in zip(specs, sizes):
        shape = v.shape if v.shape else (1, 1)
        arr = np.zeros((k + 1,) + shape)
        idx = offset + np.arange(size)
        if v.symmetric:  # the orthonormal basis of svec: off-diagonal pairs (e_i e_j^T + e_j e_i^T) / sqrt 2
            rows, cols, w = _svec_index(v.shape[0])
            arr[idx, rows, cols] = 1.0 / w
            arr[idx, cols, rows] = 1.0 / w
        else:
            arr.reshape(k + 1, -1)[idx, np.arange(size)] = 1.0
        vals[v.name] = arr
        offset += size
    return vals, k, sizes


@lru_cache(maxsize=64)
def _svec_index(s: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows, cols = _triangle(s)
    scale = np.where(rows == cols, 1.0, SQRT2)
    scale.setflags(write=False)
    return rows, cols, scale


def _assemble(mats, k):
    """b = svec(F0) and A (CSC, nonzeros only) with A[:, j] = -svec(F_j - F0), and the cone sizes."""
    blocks, sizes = [], []
    for M in mats:
        M = np.asarray(M, dtype=float)
        s = M.shape[-1]
        r, c, w = _svec_index(s)
        blocks.append(M[:, r, c] * w)  # (k + 1, s(s+1)/2)
        sizes.append(s)
    sv = np.concatenate(blocks, axis=1)  # (k + 1, rows)
    b = sv[0].copy()
    D = sv[1:] - sv[0]  # (k, rows): row j is column j of -A, so nonzero() lists A column by column
    cols, rows = np.nonzero(D)
    indptr = np.zeros(k + 1, dtype=np.int64)
    np.cumsum(np.bincount(cols, minlength=k), out=indptr[1:])
    A = sp.csc_matrix((-D[cols, rows], rows, indptr), shape=(D.shape[1], k))
    return A, b, sizes


def solve_direct(specs, psd_fn, objective_fn, *, settings=None):
    """Solve min objective s.t. every matrix of psd_fn(vals) is PSD; return (values, outcome).

    ``psd_fn(vals)`` and ``objective_fn(vals)`` must be affine in the variables
    and work on batches (see :func:`transpose`, :func:`bmat_any`).
    """
    import clarabel

    t0 = time.perf_counter()
    vals, k, sizes = _basis(specs)
    A, b, cone_sizes = _assemble(psd_fn(vals), k)
    cones = [clarabel.PSDTriangleConeT(s) for s in cone_sizes]
    obj = np.asarray(objective_fn(vals), dtype=float).reshape(k + 1)
    q = obj[1:] - obj[0]
    opts = clarabel.DefaultSettings()
    opts.verbose = False
    for key, value in (settings or {}).items():
        setattr(opts, key, value)
    sol, crash = guarded_call(lambda: clarabel.DefaultSolver(sp.csc_matrix((k, k)), q, A, b, cones, opts).solve())
    if crash is not None:  # a panic: no point, every value NaN (callers read the group first)
        status, group, x, own = "solver_crash", "error", np.full(k, np.nan), None
    else:
        status, own = str(sol.status), float(sol.solve_time)
        group, x = clarabel_group(status), np.asarray(sol.x, dtype=float)
    out, offset = {}, 0
    for v, size in zip(specs, sizes):
        seg = x[offset:offset + size]
        if v.symmetric:
            n = v.shape[0]
            rows, cols, w = _svec_index(n)
            M = np.zeros((n, n))
            M[rows, cols] = seg / w
            M[cols, rows] = seg / w
            out[v.name] = M
        else:
            out[v.name] = seg.reshape(v.shape) if v.shape else float(seg[0])
        offset += size
    outcome = SolveOutcome(group, "CLARABEL", status, time.perf_counter() - t0,
                           message=crash or "direct backend", solver_seconds=own)
    return out, outcome
