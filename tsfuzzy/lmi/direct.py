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

import numpy as np
import scipy.sparse as sp

from .solvers import SolveOutcome, clarabel_group

__all__ = ["VarSpec", "Slot", "solve_direct", "transpose", "bmat_any"]

SQRT2 = np.sqrt(2.0)


def transpose(M):
    """Matrix transpose for cvxpy expressions, 2-D arrays and batches of matrices."""
    if isinstance(M, np.ndarray):
        return np.swapaxes(M, -1, -2)
    return M.T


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


def _basis(specs):
    """Batched values: index 0 is x = 0, index 1 + k is the k-th basis vector."""
    sizes = []
    for v in specs:
        if v.symmetric:
            n = v.shape[0]
            sizes.append(n * (n + 1) // 2)
        else:
            sizes.append(int(np.prod(v.shape)) if v.shape else 1)
    k = sum(sizes)
    vals, offset = {}, 1
    for v, size in zip(specs, sizes):
        shape = v.shape if v.shape else (1, 1)
        arr = np.zeros((k + 1,) + shape)
        if v.symmetric:
            n = v.shape[0]
            iu = [(i, j) for j in range(n) for i in range(j + 1)]
            for q, (i, j) in enumerate(iu):
                arr[offset + q, i, j] = 1.0
                arr[offset + q, j, i] = 1.0
        else:
            flat = arr.reshape(k + 1, -1)
            flat[offset:offset + size, :] = np.eye(size)
        vals[v.name] = arr
        offset += size
    return vals, k, sizes


def _svec_index(s):
    rows = np.array([i for j in range(s) for i in range(j + 1)])
    cols = np.array([j for j in range(s) for i in range(j + 1)])
    scale = np.where(rows == cols, 1.0, SQRT2)
    return rows, cols, scale


def solve_direct(specs, psd_fn, objective_fn, *, settings=None):
    """Solve min objective s.t. every matrix of psd_fn(vals) is PSD; return (values, outcome).

    ``psd_fn(vals)`` and ``objective_fn(vals)`` must be affine in the variables
    and work on batches (see :func:`transpose`, :func:`bmat_any`).
    """
    import clarabel

    t0 = time.perf_counter()
    vals, k, sizes = _basis(specs)
    mats = psd_fn(vals)
    blocks_b, blocks_A, cones = [], [], []
    for M in mats:
        M = np.asarray(M, dtype=float)
        s = M.shape[-1]
        r, c, w = _svec_index(s)
        sv = M[:, r, c] * w  # (k + 1, s(s+1)/2)
        blocks_b.append(sv[0])
        blocks_A.append(-(sv[1:] - sv[0]).T)
        cones.append(clarabel.PSDTriangleConeT(s))
    obj = np.asarray(objective_fn(vals), dtype=float).reshape(k + 1)
    q = obj[1:] - obj[0]
    A = sp.csc_matrix(np.vstack(blocks_A))
    A.eliminate_zeros()
    b = np.concatenate(blocks_b)
    opts = clarabel.DefaultSettings()
    opts.verbose = False
    for key, value in (settings or {}).items():
        setattr(opts, key, value)
    solver = clarabel.DefaultSolver(sp.csc_matrix((k, k)), q, A, b, cones, opts)
    sol = solver.solve()
    status = str(sol.status)
    group = clarabel_group(status)
    x = np.asarray(sol.x, dtype=float)
    out, offset = {}, 0
    for v, size in zip(specs, sizes):
        seg = x[offset:offset + size]
        if v.symmetric:
            n = v.shape[0]
            M = np.zeros((n, n))
            for qq, (i, j) in enumerate([(i, j) for j in range(n) for i in range(j + 1)]):
                M[i, j] = M[j, i] = seg[qq]
            out[v.name] = M
        else:
            out[v.name] = seg.reshape(v.shape) if v.shape else float(seg[0])
        offset += size
    outcome = SolveOutcome(group, "CLARABEL", status, time.perf_counter() - t0,
                           message="direct backend", solver_seconds=float(sol.solve_time))
    return out, outcome
