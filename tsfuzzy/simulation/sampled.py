"""A sampled (digital) controller against the continuous plant: zero-order hold at period T.

The controller is evaluated at the sampling instants t_k = k T on the plant's
state x(t_k) and its output is held constant until t_{k+1}; between samples
the continuous plant is integrated with that constant input, period by
period, with the method the caller chose. This is how a digital PDC runs on
the real plant, so the run validates the implementation that a
discrete-time certificate (:mod:`tsfuzzy.certificates.families.discrete.discrete`) is about.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import ParameterError
from .checks import positive_number
from .methods import integrate

__all__ = ["check_period", "check_sample_times", "check_sampled_controller", "integrate_sampled"]


def check_period(dt) -> float:
    """simulate's sampling period ``dt`` in s, or ParameterError: not a positive finite number."""
    return positive_number("dt", dt, what="a positive finite sampling period in s")


def check_sample_times(sample_times, period: float | None, t_final: float) -> np.ndarray:
    """simulate's ``sample_times``: finite, increasing, starting at 0, gaps <= ``period`` (required); those up to
    t_final, or ParameterError saying which rule fails."""
    if period is None:
        raise ParameterError("sample_times= needs dt= (the longest gap between two samples): a law held between "
                             "samples")
    try:
        s = np.asarray(sample_times, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"sample_times must be a list of numbers (s), got {sample_times!r}") from None
    if s.ndim != 1 or s.size == 0 or not np.all(np.isfinite(s)):
        raise ParameterError(f"sample_times must be a non-empty 1-D list of finite times (s), got shape {s.shape}")
    if s[0] != 0.0 or np.any(np.diff(s) <= 0):
        raise ParameterError("sample_times must start at 0 and increase strictly (the law samples at t = 0 first)")
    s = s[s < t_final]
    gaps = np.diff(np.append(s, t_final))
    long = gaps > period * (1 + 1e-12)
    if np.any(long):
        k = int(np.argmax(long))
        raise ParameterError(f"sample_times has a gap of {gaps[k]:.6g} s after t = {s[k]:.6g} s, longer than "
                             f"dt = {period:g} s (the longest gap the law allows); add instants up to t_final")
    return s


def check_sampled_controller(T: float, ctrl) -> None:
    """A digital law at period ``T`` is static state feedback: a controller with its own states is refused
    (it needs a discretization of its own)."""
    if ctrl.n_states:
        raise ParameterError(
            f"dt={T!r} (a digital law) applies to static state feedback (PDC, StateFeedback, Feedback); this "
            f"controller has {ctrl.n_states} states of its own ({', '.join(ctrl.state_names)}), whose digital "
            "form (a discretization of its own) tsfuzzy does not choose for you")


def _output_times(t_final: float, T: float, n_points: int,
                  instants: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(output times, period edges): the user's grid merged with every sample k T <= t_final (or the instants
    given)."""
    if instants is not None:
        samples = np.asarray(instants, dtype=float)
    else:
        n_samples = int(np.floor(t_final / T * (1 + 1e-12)))
        samples = np.arange(n_samples + 1) * T
    edges = samples if samples[-1] >= t_final * (1 - 1e-12) else np.append(samples, t_final)
    edges[-1] = t_final
    grid = np.linspace(0.0, t_final, n_points)
    near = np.min(np.abs(grid[:, None] - edges[None, :]), axis=1) <= 1e-12 * t_final
    return np.union1d(grid[~near], edges), edges


def _segment(method, rhs, y, times, *, dt, rtol, atol, max_steps, max_abs):
    """Integrate over one period's output times (shifted to start at 0): (t, Y, failure)."""
    rel = times - times[0]
    if method != "rk4":
        return integrate(method, rhs, y, rel, rtol=rtol, atol=atol, max_steps=max_steps, max_abs=max_abs,
                         dt=dt)
    out_t, out_y = [0.0], [y]
    for a, b in zip(rel[:-1], rel[1:]):  # rk4 records its own grid: one call per output interval
        t_k, Y_k, _ = integrate("rk4", lambda tau, yy, a=a: rhs(a + tau, yy), out_y[-1], np.array([0.0, b - a]),
                                dt=dt, max_abs=max_abs)
        out_t.append(b)
        out_y.append(Y_k[-1])
        if len(t_k) < 2 or not np.all(np.isfinite(Y_k[-1])) or np.abs(Y_k[-1]).max() > max_abs:
            break
    return np.asarray(out_t), np.stack(out_y), None


def integrate_sampled(method, plant, ctrl, ref, limit, y0, t_final: float, T: float, n_points: int, *, dt, rtol,
                      atol, max_steps, max_abs, instants: np.ndarray | None = None):
    """Period-by-period integration under a zero-order-held law: (t, Y, u_commanded, failure).

    ``Y`` has shape (len(t), N, n); ``u_commanded`` (len(t), N, m) is the held command at each output
    time (the value computed at the last sample at or before it). The plant sees
    ``clip(u_commanded, -limit, limit)`` when ``limit`` is set. ``instants``: the sampling instants (checked
    by :func:`check_sample_times`) instead of k T.
    """
    times, edges = _output_times(t_final, T, n_points, instants)
    n = plant.n_states
    y = np.asarray(y0, dtype=float)
    ts, Ys, Us = [], [], []
    failure = None
    for k in range(len(edges) - 1):
        a, b = float(edges[k]), float(edges[k + 1])
        seg = times[(times >= a) & (times <= b)]
        r = ref.evaluate(a)
        u_cmd = np.broadcast_to(ctrl.output(a, y[:, :n], y[:, n:], tuple(np.broadcast_to(v, (y.shape[0],))
                                                                        for v in r)), (y.shape[0], plant.n_inputs))
        u = u_cmd if limit is None else np.clip(u_cmd, -limit, limit)

        def rhs(tau, yy, a=a, u=u):
            return plant.dynamics(a + tau, yy, u)

        t_seg, Y_seg, failure = _segment(method, rhs, y, seg, dt=dt, rtol=rtol, atol=atol, max_steps=max_steps,
                                         max_abs=max_abs)
        last = k == len(edges) - 2 or failure is not None or len(t_seg) < len(seg)
        keep = len(t_seg) if last else len(t_seg) - 1
        ts.append(a + t_seg[:keep])
        Ys.append(Y_seg[:keep])
        Us.append(np.broadcast_to(u_cmd, (keep,) + u_cmd.shape))
        y = Y_seg[-1]
        bad = not np.all(np.isfinite(y)) or np.abs(y).max() > max_abs
        if failure is not None or len(t_seg) < len(seg) or bad:
            failure = failure or (None if bad else f"{method} stopped in the period starting at t = {a:.6g} s")
            break
    t_out, Y, U = np.concatenate(ts), np.concatenate(Ys), np.array(np.concatenate(Us))
    if failure is None and len(t_out) and abs(t_out[-1] - t_final) <= 1e-12 * t_final \
            and instants is None and abs(t_final / T - round(t_final / T)) <= 1e-9:  # t_final is a sample too
        r = tuple(np.broadcast_to(v, (y.shape[0],)) for v in ref.evaluate(t_final))
        U[-1] = np.broadcast_to(ctrl.output(t_final, y[:, :n], y[:, n:], r), U[-1].shape)
    return t_out, Y, U, failure
