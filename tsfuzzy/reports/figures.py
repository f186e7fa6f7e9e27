"""The figures of the reports, drawn on :class:`matplotlib.figure.Figure` (no pyplot, no backend change).

Every curve has a legend entry, the inputs carry their unit, an actuator
limit is drawn on the input plot, and a stability certificate's region of
attraction is drawn in a phase plane with the runs that start in it.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._markdown import fmt, named

__all__ = ["png", "ellipse", "response_figure", "phase_figure", "memberships_figure", "in_display_units", "legends",
           "run_style", "active_time"]


def png(fig: Any, dpi: int = 90) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _figure(rows: int, cols: int = 1, size: tuple[float, float] = (7.5, 5.5), sharex: bool = True):
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    return fig, list(axes.ravel())


def in_display_units(unit: str) -> tuple[float, str]:
    """(factor, unit) to plot a quantity: angles in degrees, everything else as it is."""
    return (180.0 / np.pi, "deg") if unit == "rad" else (1.0, unit)


def ellipse(P: Any, level: float, n: int = 400) -> np.ndarray:
    """Points (2, n) of {z : z^T P z = level} for a 2 x 2 positive definite P."""
    L = np.linalg.cholesky(np.asarray(P, dtype=float))
    th = np.linspace(0.0, 2.0 * np.pi, n)
    return np.asarray(np.linalg.solve(L.T, np.vstack([np.cos(th), np.sin(th)])) * np.sqrt(level))


def run_style(k: int) -> dict[str, Any]:
    """Colour and line style of run ``k``: 10 colours, then the same colours dashed, dotted, dash-dotted."""
    from matplotlib import colormaps

    return {"color": colormaps["tab10"](k % 10), "ls": ("-", "--", ":", "-.")[(k // 10) % 4]}


def active_time(sims: Sequence[Any], share: float = 0.02) -> float:
    """The time by which every run has settled: after it, no state nor input moves more than ``share`` of its range.

    The validation figures are drawn on [0, 1.2 x this time] (at most the runs' end): a run that settles in
    0.05 s is not drawn on 3 s.
    """
    end = 0.0
    for sim in sims:
        t = np.asarray(sim.t, dtype=float)
        for y in (np.asarray(sim.x, dtype=float).T, np.atleast_2d(np.asarray(sim.u, dtype=float).T),
                  np.atleast_2d(np.asarray(sim.x, dtype=float)[:, 0] - np.asarray(sim.reference, dtype=float))):
            dev = np.abs(y - y[:, -1:])
            span = np.ptp(y, axis=1, keepdims=True)
            moving = np.any(dev > share * np.where(span > 0, span, np.inf), axis=0)
            if np.any(moving):
                end = max(end, float(t[min(np.flatnonzero(moving)[-1] + 1, len(t) - 1)]))
    t_max = max(float(np.asarray(s.t)[-1]) for s in sims)
    return t_max if end <= 0 else min(t_max, 1.2 * end)


#: The most runs the legend names one by one (a robust design's validation has a hundred; the table lists each).
LEGEND_RUNS = 12


def legends(axes: Sequence[Any], run_labels: Sequence[str] = ()) -> None:
    """A legend right of each panel: the runs once (first panel), then each panel's own lines (limits, bounds).

    At most :data:`LEGEND_RUNS` runs are named; the rest are counted in one entry.
    """
    from matplotlib.lines import Line2D

    runs = set(run_labels)
    for k, ax in enumerate(axes):
        handles, labels = ax.get_legend_handles_labels()
        keep = [(h, lab) for h, lab in zip(handles, labels) if k == 0 or lab not in runs]
        named_runs = [pair for pair in keep if pair[1] in runs]
        if len(named_runs) > LEGEND_RUNS:
            extra = len(named_runs) - LEGEND_RUNS
            others = [pair for pair in keep if pair[1] not in runs]
            keep = named_runs[:LEGEND_RUNS] + [(Line2D([], [], ls="none"), f"... {extra} more runs")] + others
        if keep:
            ax.legend(*zip(*keep), fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        ax.grid(alpha=0.3)


def _limit_lines(ax: Any, limit: float | None, label: str, style: str, colour: str) -> None:
    if limit is None or not np.isfinite(limit):
        return
    ax.axhline(limit, color=colour, ls=style, lw=1, label=label)
    ax.axhline(-limit, color=colour, ls=style, lw=1)


def response_figure(sims: Sequence[Any], labels: Sequence[str], *, units: Mapping[str, str],
                    input_names: Sequence[str], u_limit: Sequence[float] | None = None,
                    input_bound: float | None = None, title: str = "") -> Any:
    """States (one panel each, at most four), then each input, against time, one curve per run.

    ``u_limit`` (the actuator's, per input) is drawn dotted red; ``input_bound`` (a certified bound that
    holds on the certificate's ellipsoid) dashed orange.
    """
    names = tuple(sims[0].state_names)[:4]
    m = int(np.shape(sims[0].u)[-1])
    fig, axes = _figure(len(names) + m, size=(9.0, 1.9 * (len(names) + m) + 0.6))
    for k, name in enumerate(names):
        f, unit = in_display_units(units.get(name, ""))
        for j, (sim, lab) in enumerate(zip(sims, labels)):
            axes[k].plot(sim.t, f * sim.state(name), lw=1, label=lab, **run_style(j))
        if k == 0 and any(np.any(np.asarray(s.reference) != 0) for s in sims):
            for j, sim in enumerate(sims):
                axes[k].plot(sim.t, f * np.asarray(sim.reference), "k--", lw=0.8,
                             label="setpoint" if j == 0 else None)
        axes[k].set_ylabel(named(name, unit))
    for i in range(m):
        ax = axes[len(names) + i]
        name = input_names[i] if i < len(input_names) else f"u{i + 1}"
        unit = units.get(name, "")
        for j, (sim, lab) in enumerate(zip(sims, labels)):
            ax.plot(sim.t, sim.u[:, i], lw=1, label=lab, **run_style(j))
        if u_limit is not None and i < len(u_limit):
            _limit_lines(ax, float(u_limit[i]), f"actuator limit {_unit_text(u_limit[i], unit)}", ":", "r")
        if input_bound is not None:
            _limit_lines(ax, float(input_bound), f"certified bound on the ellipsoid {_unit_text(input_bound, unit)}",
                         "--", "tab:orange")
        ax.set_ylabel(named(name, unit))
    legends(axes, labels)
    t_end, t_max = active_time(sims), max(float(np.asarray(s.t)[-1]) for s in sims)
    axes[-1].set_xlim(float(np.asarray(sims[0].t)[0]), t_end)
    axes[-1].set_xlabel("t [s]" + (f" (the runs settle by {fmt(t_end, 2)} s; they end at {fmt(t_max, 2)} s)"
                                   if t_end < t_max else ""))
    if title:
        axes[0].set_title(title)
    return fig


def _unit_text(value: float, unit: str) -> str:
    return f"+-{fmt(value)}" + (f" {unit}" if unit else "")


def phase_figure(P: Any, level: float, *, state_names: Sequence[str], units: Mapping[str, str],
                 states: tuple[int, int] = (0, 1), linear_level: float | None = None,
                 region: Mapping[str, tuple[float, float]] | None = None,
                 runs: Sequence[tuple[np.ndarray, str]] = (), title: str = "phase plane") -> Any:
    """The region of attraction {x^T P x <= level} projected on two states, the model's box and the runs.

    The projection of the ellipsoid on states (i, k) is {z : z^T (Q_ik)^-1 z <= level} with Q = P^-1
    restricted to those two states: the exact shadow of the n-dimensional set. ``runs`` are
    ``(x, label)`` with ``x`` of shape (T, n) in the certificate's coordinates.
    """
    i, k = states
    Q = np.linalg.inv(np.asarray(P, dtype=float))[np.ix_([i, k], [i, k])]
    Pz = np.linalg.inv(Q)
    fi, ui = in_display_units(units.get(state_names[i], ""))
    fk, uk = in_display_units(units.get(state_names[k], ""))
    fig, axes = _figure(1, size=(9.5, 5.5), sharex=False)
    ax = axes[0]
    z = ellipse(Pz, level)
    shadow = "" if len(state_names) == 2 else f" (its shadow on {state_names[i]}, {state_names[k]})"
    ax.plot(fi * z[0], fk * z[1], "k-", lw=2, label=f"region of attraction x^T P x <= {fmt(level)}{shadow}")
    if linear_level is not None and 0 < linear_level < level:
        zl = ellipse(Pz, linear_level)
        ax.plot(fi * zl[0], fk * zl[1], "k:", lw=1, label=f"linear region, no input saturates "
                                                          f"(x^T P x <= {fmt(linear_level)})")
    if region and state_names[i] in region and state_names[k] in region:
        (a0, a1), (b0, b1) = region[state_names[i]], region[state_names[k]]
        if np.all(np.isfinite([a0, a1, b0, b1])):
            ax.plot(fi * np.array([a0, a1, a1, a0, a0]), fk * np.array([b0, b0, b1, b1, b0]), color="0.6", ls="--",
                    lw=1, label="the model's region")
    for j, (x, lab) in enumerate(runs):
        line, = ax.plot(fi * x[:, i], fk * x[:, k], lw=1, label=lab, **run_style(j))
        ax.plot(fi * x[0, i], fk * x[0, k], "o", ms=4, color=line.get_color(), label="starts" if j == 0 else None)
    ax.plot([0], [0], "k+", ms=10, label="equilibrium")
    ax.set_xlabel(named(state_names[i], ui))
    ax.set_ylabel(named(state_names[k], uk))
    ax.set_title(title)
    legends([ax])
    return fig


def memberships_figure(ts: Any) -> Any | None:
    """The memberships along the first state of the model's region (None without memberships or region)."""
    if not ts.has_memberships or not ts.region:
        return None
    name, (lo, hi) = next(iter(ts.region.items()))
    grid = np.linspace(lo, hi, 801)
    x = np.zeros((801, ts.n_states))
    x[:, ts.state_names.index(name)] = grid
    h = ts.memberships(x)
    fig, axes = _figure(1, size=(9.0, 3.0), sharex=False)
    for j in range(ts.n_rules):
        axes[0].plot(grid, h[:, j], label=ts.rules[j].label)
    others = [s for s in ts.state_names if s != name]
    axes[0].set_xlabel(name + (f" (the other states at 0: {', '.join(others)})" if others else ""))
    axes[0].set_ylabel("h_j")
    axes[0].set_title("memberships")
    legends(axes)
    return fig
