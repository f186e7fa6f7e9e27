"""Batches that pay for themselves: the compiled per-member integrator behind ``simulate``'s batches.

A batch (``x0`` of shape (N, n), N setpoints, or plant parameters of length
N) run with the default ``method="lsoda"`` is integrated here, member by
member, when the closed loop is one the compiled kernel
(:mod:`tsfuzzy.simulation.batch_kernel`) knows:

* the plant is a :class:`~tsfuzzy.Servo` with :class:`~tsfuzzy.LuGre`,
  :class:`~tsfuzzy.Stribeck` or :class:`~tsfuzzy.CoulombViscous` friction
  (Karnopp band included), its parameters numbers or arrays of length N;
* the controller is a :class:`~tsfuzzy.PID` (every option: derivative
  filter, output limit with anti-windup, setpoint ramp and prefilter), a
  :class:`~tsfuzzy.controllers.StateFeedback` or a one-gain
  :class:`~tsfuzzy.PDC` (a linear state feedback);
* the setpoint is constant (a number or N of them), the law acts
  continuously (no sampling period ``dt``), with or without ``u_max``;
* numba is installed (a dependency of tsfuzzy; without it the batch takes
  the generic LSODA path as before).

Every other batch, and every single trajectory, keeps the generic path.

Why a compiled kernel (measured, ``benchmarks/simulate_speed.py``): LSODA on
a batch shares one step size and one error norm over all members, so the
whole batch takes the steps of its hardest member (200 PID members at rtol
1e-6: 163 times one trajectory; at 1e-8: 336 times). A vectorized numpy
integrator advancing the members in lockstep runs as many iterations as
its hardest member takes steps (some 700 here), each over the batch:
measured on 1000
PID members (shared, loaded 2-core machine), one iteration costs at least
8 ms (6 right-hand sides of 0.22 ms, 6 batched (1000, 8, 8) solves of
1.1 ms), some 6 s for the ~700 iterations, against 8.1 s for the kernel in
the same minutes; on a quieter machine the kernel took 1.5 ms per member
(1.5 s). The kernel gives each member its own Rosenbrock integration (its
own h, error estimate and accept/reject) at 1 to 3 microseconds per step:
Rodas5P (order 5) for loops without clips, Rodas 4(3) with an actuator or
PID limit or a Karnopp band (see the kernel's docstring for why). At equal
accuracy (scaled error <= 1e-6 against Radau at rtol 1e-11, which takes
rtol 3e-9 to 3e-7 for the batch here and 3e-8 to 1e-10 for one LSODA
trajectory), 1000 members cost 18 to 29 times one trajectory (the table of
``benchmarks/simulate_speed.py --quick``, 2 cores). Kernel against kernel,
interleaved in one process, each at the loosest rtol meeting the goal:
15 to 32 times one trajectory, where the Rodas 4(3)-only kernel took 20 to
66 times (PID and the ``lugre_certified`` feedback without limit: 50 and 66
before, 26 and 31 now); the two threads of a batch share the cores with any
other work, so a busy machine gives larger ratios.

The first call compiles the kernel (numba, ``cache=True``): minutes on a
loaded machine, once; later processes load it from numba's cache (seconds).
The kernel releases the GIL: a batch of at least 64 members is cut into
interleaved slices run on one thread per core (up to 8), which gives the
same arrays as one thread, since every member is integrated on its own.
"""

from __future__ import annotations

import os
import sys
import threading
from contextlib import contextmanager
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable

import numpy as np

from ..controllers.base import StateFeedback
from ..controllers.pdc import PDC
from ..controllers.pid import PID
from ..friction.lugre import LuGre
from ..friction.static import CoulombViscous, Stribeck
from ..plants.servo import Servo
from .reference import Constant, Step

__all__ = ["batch_integrator", "pack", "kernel_available"]

_KERNEL: Any = None


def kernel_available() -> bool:
    """True when numba imports (the kernel compiles on first use)."""
    return _kernel() is not None


def _kernel():
    global _KERNEL
    if _KERNEL is None:
        try:
            from . import batch_kernel
        except ImportError:  # numba missing: the generic path
            _KERNEL = False
        else:
            _KERNEL = batch_kernel
    return _KERNEL or None


def _constant_setpoint(ref):
    """The setpoint of a reference constant on t >= 0 (a number or (N,)), or None when it moves."""
    if type(ref) not in (Step, Constant):
        return None
    if ref.time <= 0.0 or np.all(np.asarray(ref.final, dtype=float) == float(ref.initial)):
        return np.asarray(ref.final, dtype=float)
    return None


def _friction_row(fr):
    """(lugre, [sigma0, sigma1, sigma2, Fc, Fs, vs, delta, karnopp]) of a supported friction, else None."""
    if type(fr) is LuGre:
        return True, [fr.sigma0, fr.sigma1, fr.sigma2, fr.Fc, fr.Fs, fr.vs, fr.delta, 0.0]
    if type(fr) is Stribeck:
        return False, [1.0, 0.0, fr.sigma2, fr.Fc, fr.Fs, fr.vs, fr.delta, fr.karnopp_velocity or 0.0]
    if type(fr) is CoulombViscous:  # g = Fc: the Stribeck curve with Fs = Fc
        return False, [1.0, 0.0, fr.sigma2, fr.Fc, fr.Fc, 1.0, 1.0, fr.karnopp_velocity or 0.0]
    return None


def _controller_row(ctrl, npl):
    """(kind, {column: value}) of a supported bound controller, else None."""
    if type(ctrl) is PID:
        if ctrl._iy >= npl:
            return None
        return 2, {19: ctrl.kp, 20: 1.0 / ctrl.Ti, 21: ctrl.Td, 22: ctrl.N,
                   23: np.inf if ctrl.u_max is None else ctrl.u_max, 24: ctrl.Tt,
                   25: ctrl.setpoint_filter or 0.0, 26: ctrl.setpoint_rate or 0.0, 27: float(ctrl._iy),
                   # (I, y_f, r_ramp, r_filtered): the last two move only with a prefilter / a ramp
                   28: npl + (4 if ctrl.setpoint_filter else (3 if ctrl.setpoint_rate else 2))}
    if type(ctrl) is PDC and ctrl.gains.shape[0] == 1 or type(ctrl) is StateFeedback:
        K = np.asarray(ctrl.gains[0] if isinstance(ctrl, PDC) else ctrl.K, dtype=float)
        if K.shape != (1, npl) or ctrl.plant.index(ctrl.plant.position_state) != 0:
            return None
        return 1, {**{15 + j: K[0, j] for j in range(npl)}, 28: npl}
    return None


def pack(plant, ctrl, ref, limit, N: int):
    """The kernel's inputs ``(lugre, kind, P (N, 29))`` for a supported closed loop, else None."""
    if type(plant) is not Servo:
        return None
    fr_row = _friction_row(plant.friction)
    r = _constant_setpoint(ref)
    if fr_row is None or r is None or (limit is not None and np.size(limit) != 1):
        return None
    lugre, fr = fr_row
    npl = 4 if lugre else 3
    c_row = _controller_row(ctrl, npl)
    if c_row is None:
        return None
    kind, cols = c_row
    mo = plant.motor
    P = np.zeros((N, 29))
    P[:, 24] = 1.0  # the PID's Tt (unused by the other laws)
    values = {0: plant.mass, 1: mo.Km, 2: mo.a, 3: mo.b, 4: mo.c, 5: fr[0], 6: fr[1], 7: fr[2], 8: fr[3],
              9: fr[4], 10: fr[5], 11: fr[6], 12: fr[7], 13: np.inf if limit is None else float(limit[0]), 14: r}
    values.update(cols)
    try:
        for col, val in values.items():
            P[:, col] = np.broadcast_to(np.asarray(val, dtype=float), (N,))
    except ValueError:
        return None
    if not np.all(np.isfinite(P[:, :13])):
        return None
    return lugre, kind, P


def batch_integrator(plant, ctrl, ref, limit, N: int) -> Callable[..., Any] | None:
    """An ``integrate``-like function for this batch on the compiled kernel, or None (use the generic path).

    The returned ``fn(y0, t_grid, *, rtol, atol, max_steps, max_abs)`` gives
    ``(t, Y, failure)`` as the methods of :mod:`tsfuzzy.simulation.methods` do.
    """
    packed = pack(plant, ctrl, ref, limit, N)
    if packed is None:
        return None
    kernel = _kernel()
    if kernel is None:
        return None
    lugre, kind, P = packed
    # Rodas5P (order 5) without clips; Rodas 4(3) with an actuator or PID limit or a Karnopp band, whose kinks and
    # jumps Rodas5P's order-4 error estimate and dense output resolve less well (measured: module docstring)
    clipped = (np.any(np.isfinite(P[:, 13])) or np.any(P[:, 12] > 0.0)
               or kind == kernel.PID and np.any(np.isfinite(P[:, 23])))
    method = kernel.RODAS4 if clipped else kernel.RODAS5P

    def run(y0, t_grid, *, rtol, atol, max_steps, max_abs, **_):
        y0 = np.ascontiguousarray(y0, dtype=float)
        args = (method, np.asarray(t_grid, dtype=float), float(rtol), np.ascontiguousarray(atol, dtype=float),
                int(max_steps), float(max_abs))
        Y, status, last = _on_threads(kernel, y0, P, lugre, kind, args)
        Y = np.moveaxis(Y, 1, 0)
        if not np.any((status == 1) | (status == 3)):
            return t_grid, Y, None
        k = int(np.argmin(np.where((status == 1) | (status == 3), last, len(t_grid))))
        why = "more than max_steps steps" if status[k] == 1 else "the step size fell below 1e-14 t_final"
        done = int(last[k]) + 1
        return t_grid[:done], Y[:done], (f"rodas stopped for batch member {k} near t = {t_grid[done - 1]:.6g} s: "
                                         f"{why}; try a looser rtol or method='radau'")

    return run


#: members per thread below which one thread runs the whole batch (a thread costs more than it saves)
MIN_MEMBERS_PER_THREAD = 32


#: seconds a first kernel call may take before the compilation is announced (loading numba's cache takes less)
COMPILE_NOTICE_AFTER = 2.0


@contextmanager
def _compile_notice(kernel):
    """Announce on stderr, once, a first kernel call still running after COMPILE_NOTICE_AFTER s: numba compiling.

    numba compiles the kernel on its first use after an install (about 30 s here) and caches it on disk; a
    timer, not a guess about the cache, decides, so a cached load says nothing.
    """
    if kernel.integrate_members.signatures:
        yield
        return
    timer = threading.Timer(COMPILE_NOTICE_AFTER, lambda: print(
        "[tsfuzzy] compiling the batch simulation kernel (numba, once per install: about 30 s; it is cached "
        "for later runs) ...", file=sys.stderr, flush=True))
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def _on_threads(kernel, y0, P, lugre, kind, args):
    """``kernel.integrate_members`` on interleaved slices of the members, one per core, on threads.

    The kernel releases the GIL (``nogil``), and every member is integrated on its own (its own steps), so
    the slices give exactly the arrays of one call, whatever the number of threads.
    """
    N = y0.shape[0]
    threads = max(1, min(os.cpu_count() or 1, 8, N // MIN_MEMBERS_PER_THREAD))
    if threads == 1 or not kernel.integrate_members.signatures:  # (the first call compiles: one thread)
        with _compile_notice(kernel):
            Y, status, _, _, last = kernel.integrate_members(y0, P, lugre, kind, *args)
        return Y, status, last
    # interleaved (members k, k + threads, ...): neighbouring members cost alike, so the threads finish together
    with ThreadPoolExecutor(threads) as pool:
        parts = list(pool.map(lambda j: kernel.integrate_members(np.ascontiguousarray(y0[j::threads]),
                                                                 np.ascontiguousarray(P[j::threads]), lugre, kind,
                                                                 *args), range(threads)))
    Y = np.empty((N,) + parts[0][0].shape[1:])
    status, last = np.empty(N, dtype=parts[0][1].dtype), np.empty(N, dtype=parts[0][4].dtype)
    for j, part in enumerate(parts):
        Y[j::threads], status[j::threads], last[j::threads] = part[0], part[1], part[4]
    return Y, status, last
