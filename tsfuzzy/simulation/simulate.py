"""The shared simulator: one entry point for every plant and controller."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import ArrayLike

from .._validation import renamed_keywords
from ..controllers.base import Controller, Feedback
from ..exceptions import ParameterError, SimulationError
from .checks import check_times, check_u_max
from .batch import batch_integrator
from .methods import METHODS, integrate
from .reference import as_reference
from .sampled import check_period, check_sample_times, check_sampled_controller, integrate_sampled
from .result import Simulation

if TYPE_CHECKING:  # for the annotations only: no new imports at run time
    from ..plants.base import Plant
    from .reference import Reference

__all__ = ["simulate", "check_output_size", "memory_budget"]

#: Copies of each output value that a run keeps at its peak (the integrator's output and its reshaped copy, the
#: states split off, the applied and commanded inputs, the friction and the setpoints on the grid, and the
#: validation's V(x(t)) and figures on top): 8 bytes each.
_COPIES = 8


def memory_budget() -> int:
    """Half of this machine's physical memory in bytes (4 GiB where the platform does not say)."""
    import os

    try:
        total = int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        total = 8 * 2**30
    return max(total, 2**30) // 2


def check_output_size(n_points: int, n_runs: int, n_columns: int, name: str = "n_points") -> None:
    """Refuse output arrays that would not fit in memory: ParameterError quoting ``name`` and the largest allowed.

    Parameters
    ----------
    n_points : int
        Output times per run.
    n_runs : int
        Runs kept at once (a batch's members).
    n_columns : int
        Values per output time and run (states, controller states, inputs).
    name : str
        How the caller spells the argument (``"validation.n_points"`` in a design file).

    Raises
    ------
    ParameterError
        The arrays would take more than half of the machine's memory (:func:`memory_budget`).
    """
    per_point = 8 * _COPIES * max(int(n_runs), 1) * (max(int(n_columns), 0) + 1)
    budget = memory_budget()
    if n_points * per_point > budget:
        cap = budget // per_point
        raise ParameterError(
            f"{name} = {n_points} output points would need about {n_points * per_point / 1e9:.3g} GB for "
            f"{n_runs} run(s) of {n_columns} values each, more than half of this machine's memory "
            f"({2 * budget / 1e9:.3g} GB); give {name} <= {cap} (the integrator's own steps do not depend on it)")


def _batch_size(*sizes):
    sizes = {s for s in sizes if s is not None and s != 1}
    if len(sizes) > 1:
        raise ParameterError(f"batch sizes do not agree: {sorted(sizes)}")
    return sizes.pop() if sizes else None


@renamed_keywords(sample_time="dt")
def simulate(plant: Plant, controller: Controller | Callable[..., Any] | None = None, t_final: float = 1.0, *,
             x0: ArrayLike | None = None, reference: ArrayLike | Callable[..., Any] | Reference = 0.0,
             method: str = "lsoda", step: float | None = None, rtol: float = 1e-6,
             atol: ArrayLike | None = None, n_points: int = 2001, max_abs: float = 1e8,
             max_steps: int = 500_000, fast: bool = True, u_max: ArrayLike | None = None,
             dt: float | None = None, sample_times: ArrayLike | None = None, executor: Any = None) -> Simulation:
    """Simulate ``plant`` in closed loop with ``controller`` from 0 to ``t_final``.

    The controller's own states (integrators, filters, prefilters) are
    integrated together with the plant's. A batch is run when ``x0`` has shape
    (N, n), when ``reference`` holds N setpoints, or when the plant's parameters
    are arrays of length N; all members share one vectorized integration, except
    where the compiled per-member kernel applies (:mod:`tsfuzzy.simulation.batch`:
    the servo with a PID or a linear state feedback, constant setpoints, "lsoda"),
    which integrates each member with its own steps and reports ``method="rodas"``.

    Parameters
    ----------
    plant : Plant
    controller : Controller, callable or None
        A :class:`~tsfuzzy.controllers.Controller`, a vectorized law
        ``u = f(t, x, r)``, or None for zero input.
    t_final : float
        End time in s.
    x0 : array_like, optional
        Initial state(s), default the plant at rest at the origin.
    reference : float, array, callable or Reference
        Position setpoint r(t).
    method : {"lsoda", "radau", "rk4"}
        See :mod:`tsfuzzy.simulation.methods` for the accuracy of each.
    step : float, optional
        Step of "rk4" (required there, and at most ``t_final``); refused for the
        adaptive methods, which choose their own steps.
    rtol, atol : float
        Tolerances of the adaptive methods; ``atol`` defaults to
        ``rtol * plant.state_scale`` per state (1e-3 * rtol for the controller's).
    n_points : int
        Number of output times.
    max_abs : float
        Any state beyond this magnitude stops the run with a
        :class:`~tsfuzzy.SimulationError` naming the time and the state.
    max_steps : int
        The most integration steps a run may take.
    fast : bool
        For one trajectory with "lsoda" or "rk4", evaluate the right-hand side with
        plain floats when the plant, controller and reference offer it (the
        same formulas, :mod:`tsfuzzy._backend`); about 10 times cheaper per call.
    u_max : float or array_like of shape (m,), optional
        Actuator limit: the plant receives ``clip(u, -u_max, u_max)`` of what the
        controller commands, on every path (float, numpy batch, every method).
        ``Simulation.u`` is the applied input, ``u_commanded`` the controller's,
        and ``saturated_fraction`` / ``saturated_time`` say how long each input
        was at its limit. None (default): no limit.
    dt : float, optional
        The sampling period of a digital controller (python-control's name):
        the law is evaluated at t_k = k dt on x(t_k) and its output held
        (zero-order hold) until t_{k+1}, against the continuous plant,
        integrated period by period (:mod:`tsfuzzy.simulation.sampled`; static
        state feedback only). None (default): the law acts continuously.
        (Before tsfuzzy 0.2, ``dt`` was the rk4 step and the period
        ``sample_time``; ``sample_time=`` is refused, and so is ``dt`` with
        method "rk4" but no ``step``, which is how the old rk4 call reads.)
    sample_times : array_like, optional
        With ``dt``: the sampling instants themselves (aperiodic sampling,
        jitter): increasing, the first 0, no gap longer than ``dt``; instants
        past ``t_final`` are ignored, and the last one is held to the end.
    executor : None, concurrent.futures.Executor or dask.distributed.Client
        Run a batch as chunks of members on this executor, as in
        :func:`tsfuzzy.sweep` (e.g. ``ProcessPoolExecutor(2)``); the chunks
        are cut from the batch size alone, so every executor gives the same
        arrays, and they equal the one-call batch whenever the integrator
        treats members independently (:mod:`tsfuzzy.simulation.distributed`).
        None (default): the whole batch in one call, in this process.

    Returns
    -------
    Simulation

    Raises
    ------
    ParameterError
        ``t_final`` not in (0, 1e6] s, ``step`` missing, <= 0, not finite or longer
        than ``t_final`` for "rk4" (or given for an adaptive method), more rk4
        steps than ``max_steps``, ``u_max`` not positive and finite, ``dt``
        longer than ``t_final``, or output arrays (``n_points`` per member) that
        would not fit in half of the machine's memory.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> sim = tsf.simulate(tsf.Servo.seed("lugre"), tsf.PID(2000.0, 0.5, 0.05), 1.0, reference=0.01)
    >>> sim.state("x").shape
    (2001,)
    """
    if executor is not None:  # a batch cut into chunks of members, each run by the executor
        from .distributed import simulate_on
        return simulate_on(simulate, dict(locals()))
    if method not in METHODS:
        raise ParameterError(f"method={method!r} is not known; choose one of {sorted(METHODS)}")
    if method == "rk4" and step is None and dt is not None:
        raise ParameterError(f"method='rk4' needs its step as step=; dt={dt!r} is the sampling period of a digital "
                             "controller (python-control's name; before tsfuzzy 0.2 dt was the rk4 step): give "
                             "step= for the integrator, and dt= only for a law held between samples")
    period = None if dt is None else check_period(dt)  # the digital law's; ``step`` is the integrator's
    t_final, step, n_points = check_times(t_final, method, step, n_points, max_steps, rtol)
    instants = None if sample_times is None else check_sample_times(sample_times, period, t_final)
    if period is not None and period > t_final:
        raise ParameterError(f"dt={dt!r} s is longer than t_final={t_final:g} s: the law would be "
                             "evaluated once, at t = 0, and held for the whole run; give dt <= t_final")
    limit = check_u_max(u_max, plant.n_inputs, plant.input_names)
    ref = as_reference(reference)
    if controller is None:
        controller = Feedback(lambda t, x, r: np.zeros(np.shape(x)[:-1] + (plant.n_inputs,)))
    elif not isinstance(controller, Controller):
        controller = Feedback(controller)
    designed_T = getattr(controller, "dt", None)  # a digital PDC's period (None: a continuous law)
    if designed_T is not None and period is None:
        raise ParameterError(f"this controller was designed on a discrete-time model (dt={designed_T:g} s): "
                             f"run it as a digital controller with dt={designed_T:g}")
    if designed_T is not None and period is not None and abs(period - designed_T) > 1e-12 * designed_T:
        raise ParameterError(f"dt={dt!r} is not the period the controller was designed for "
                             f"(dt={designed_T:g} s): a digital PDC is certified at its own period only")
    ctrl = controller.bind(plant)
    if period is not None:
        check_sampled_controller(period, ctrl)
    n, nc = plant.n_states, ctrl.n_states

    x0 = plant.equilibrium(0.0) if x0 is None else plant.check_state(x0)
    probe = plant.dynamics(0.0, x0, np.zeros(x0.shape[:-1] + (plant.n_inputs,)))
    N = _batch_size(x0.shape[0] if x0.ndim == 2 else None, ref.size,
                    probe.shape[0] if probe.ndim == 2 else None)
    single = N is None
    N = 1 if single else N
    check_output_size(n_points, N, n + nc + plant.n_inputs)
    x0 = np.broadcast_to(x0, (N, n)).astype(float)
    ref0 = tuple(np.broadcast_to(a, (N,)) for a in ref.evaluate(0.0))
    xc0 = np.broadcast_to(ctrl.initial_state(x0, ref0), (N, nc))
    y0 = np.concatenate([x0, xc0], axis=1)

    names = tuple(plant.state_names) + tuple(f"controller.{s}" for s in ctrl.state_names)

    def rhs(t, y):
        x, xc = y[:, :n], y[:, n:]
        r = ref.evaluate(t)
        u = ctrl.output(t, x, xc, r)
        if limit is not None:
            u = np.clip(u, -limit, limit)
        dx = plant.dynamics(t, x, u)
        if nc:
            return np.concatenate([dx, ctrl.derivative(t, x, xc, r)], axis=1)
        return dx

    scalar_rhs = _float_rhs(plant, ctrl, ref, n, limit) if (fast and single and method in ("lsoda", "rk4")) else None
    # a batch on the compiled per-member kernel when it applies (batch.py), else the generic path
    compiled = (batch_integrator(plant, ctrl, ref, limit, N)
                if method == "lsoda" and not single and period is None else None)

    if atol is None:
        scale = np.asarray(getattr(plant, "state_scale", np.ones(n)), dtype=float)
        atol = np.concatenate([rtol * scale, np.full(nc, 1e-3 * rtol)])
    atol = np.broadcast_to(np.asarray(atol, dtype=float), (n + nc,))
    t_grid = np.linspace(0.0, t_final, n_points)
    u_held = None
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        if period is None:
            t, Y, failure = (integrate(method, rhs, y0, t_grid, dt=step, rtol=rtol, atol=atol, max_steps=max_steps,
                                       max_abs=max_abs, scalar_rhs=scalar_rhs) if compiled is None else
                             compiled(y0, t_grid, rtol=rtol, atol=atol, max_steps=max_steps, max_abs=max_abs))
        else:  # a sampled law held between samples (sampled.py)
            t, Y, u_held, failure = integrate_sampled(method, plant, ctrl, ref, limit, y0, t_final, period, n_points,
                                                      dt=step, rtol=rtol, atol=atol, max_steps=max_steps,
                                                      max_abs=max_abs, instants=instants)
    _check_divergence(t, Y, names, max_abs, failure)

    x, xc = Y[..., :n], Y[..., n:]
    refs = _ref_on_grid(ref, t, N)
    u_cmd = (np.broadcast_to(ctrl.output(t[:, None], x, xc, refs), (len(t), N, plant.n_inputs))
             if u_held is None else u_held)
    u = u_cmd if limit is None else np.clip(u_cmd, -limit, limit)
    F = plant.friction_force(x, u)
    out = dict(x=x, u=u, friction=np.broadcast_to(F, (len(t), N)), reference=refs[0], controller_states=xc,
               u_commanded=u_cmd)
    if single:
        out = {k: v[:, 0] for k, v in out.items()}
    else:
        out = {k: np.moveaxis(v, 1, 0) for k, v in out.items()}
    return Simulation(t=t, state_names=tuple(plant.state_names), method=method if compiled is None else "rodas",
                      u_max=limit, **out)


def _ref_on_grid(ref, t, N):
    vals = ref.evaluate(t[:, None] + np.zeros((1, N)))
    return tuple(np.broadcast_to(v, (len(t), N)) for v in vals)


def _float_rhs(plant, ctrl, ref, n, limit=None):
    """The closed loop on Python floats when plant, controller and reference all offer it, else None.

    With an actuator ``limit`` (array (m,)) the law's output is clipped to it before the plant sees it.
    """
    parts = (getattr(plant, "scalar_dynamics", lambda: None)(), ctrl.scalar_law(), ref.scalar())
    if any(p is None for p in parts):
        return None
    f_plant, law, r_of_t = parts
    if limit is not None:
        bounds = [float(b) for b in limit]
        unclipped = law

        def law(t, x, xc, r):
            u, dxc = unclipped(t, x, xc, r)
            return [-b if v < -b else (b if v > b else v) for v, b in zip(u, bounds)], dxc

    def rhs(t, y):
        ys = y.tolist() if isinstance(y, np.ndarray) else y
        u, dxc = law(t, ys[:n], ys[n:], r_of_t(t))
        return f_plant(t, ys[:n], u) + dxc

    return rhs


def _check_divergence(t, Y, names, max_abs, failure):
    """Raise SimulationError at the first output time where a state left its bound."""
    bad = ~np.isfinite(Y) | (np.abs(Y) > max_abs)
    if bad.any():
        k_t = int(np.argmax(bad.any(axis=(1, 2))))
        k_s = int(np.argmax(bad[k_t].any(axis=0)))
        raise SimulationError(f"the simulation diverged at t = {t[k_t]:.6g} s: state {names[k_s]!r} "
                              f"left |value| <= {max_abs:g}" + (f" ({failure})" if failure else ""))
    if failure:
        raise SimulationError(failure)
