"""The figure of a certificate (:meth:`tsfuzzy.Certificate.plot_region`; matplotlib imported only when drawn).

The certified set x^T P x <= c projected on the plane of two states, the box
on which the model holds, and simulated trajectories.

Notes
-----
The projection of the ellipsoid {x : x^T P x <= c} on the plane of states
(i, j) is the ellipse {y : y^T S^-1 y <= c} with S the (i, j) block of P^-1
(the shadow of an ellipsoid is the ellipse of the marginal of its "covariance"
P^-1). Its extreme value of x_i is sqrt(c (P^-1)_ii).
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol, Sequence

import numpy as np

from ..._figures import as_runs, axis_label, check_units
from ..._validation import check_integer, check_real
from ...exceptions import ArgumentTypeError, ParameterError, UnknownNameError



class Certificate(Protocol):
    """What a figure reads of a :class:`tsfuzzy.Certificate` (so this module needs no import of it)."""

    @property
    def verified(self) -> bool: ...

    @property
    def status(self) -> str: ...

    @property
    def P(self) -> Any: ...

    @property
    def bounds(self) -> dict | None: ...

    @property
    def region(self) -> dict | None: ...

    @property
    def region_of_attraction(self) -> dict | None: ...

    @property
    def saturation(self) -> dict | None: ...

    @property
    def state_names(self) -> tuple: ...

__all__ = ["plot_region", "projected_ellipse", "certified_level"]


def certified_level(cert: Certificate) -> tuple[float, str]:
    """The level c of the certified set x^T P x <= c and what it is.

    Parameters
    ----------
    cert : Certificate
        A verified certificate.

    Returns
    -------
    level : float
    meaning : str
        "region of attraction" (sector models, saturated loops) or "invariant
        ellipsoid" (bounded-disturbance models).

    Raises
    ------
    ParameterError
        When the certificate is not verified or names no level set (a quadratic
        stability certificate of a model without a region: every level set is
        invariant; give the level yourself).
    """
    if not cert.verified or cert.P is None:
        raise ParameterError(f"the certificate is {cert.status!r}, not verified: it certifies no set to draw")
    if cert.saturation:
        return float(cert.saturation["level"]), "region of attraction (saturated loop)"
    if cert.region_of_attraction:
        return float(cert.region_of_attraction["level"]), "region of attraction"
    if cert.bounds and "alpha" in cert.bounds:
        return 1.0, "invariant ellipsoid"
    raise ParameterError("the certificate names no level set (no region of attraction, no invariant ellipsoid): "
                         "give level=c to draw x^T P x <= c")


def projected_ellipse(P: Any, level: float, i: int, j: int, *, n_points: int = 361) -> np.ndarray:
    """Boundary points of the projection of {x : x^T P x <= level} on the plane of states (i, j).

    Parameters
    ----------
    P : array_like, shape (n, n)
        Symmetric positive definite.
    level : float
        c > 0.
    i, j : int
        The two distinct state indices.
    n_points : int
        Points on the boundary (closed: the last equals the first).

    Returns
    -------
    ndarray, shape (n_points, 2)

    Examples
    --------
    >>> import numpy as np
    >>> pts = projected_ellipse(np.diag([1.0, 4.0, 9.0]), 1.0, 0, 2)
    >>> print(np.round(pts[:, 0].max(), 6), np.round(pts[:, 1].max(), 6))
    1.0 0.333333
    """
    P = np.asarray(P, dtype=float)
    S = np.linalg.inv(0.5 * (P + P.T))[np.ix_([i, j], [i, j])]
    L = np.linalg.cholesky(0.5 * (S + S.T))
    phi = np.linspace(0.0, 2.0 * np.pi, n_points)
    return np.sqrt(level) * (L @ np.vstack([np.cos(phi), np.sin(phi)])).T


def _state_index(value: Any, names: Sequence[str]) -> int:
    if isinstance(value, str):
        if value not in names:
            raise UnknownNameError(f"no state {value!r} in the certificate; states are {tuple(names)}")
        return list(names).index(value)
    return check_integer("states", value, minimum=0, maximum=len(names) - 1, owner="plot_region")


def _simulation_list(simulations: Any) -> list:
    from ...simulation.result import Simulation

    if simulations is None:
        return []
    sims = [simulations] if isinstance(simulations, Simulation) else list(simulations)
    for s in sims:
        if not isinstance(s, Simulation):
            raise ArgumentTypeError(f"simulations must be Simulation results, got {type(s).__name__}")
    return sims


def _draw_box(ax: Any, region: dict, xi: str, xj: str) -> None:
    lo_i, hi_i = region[xi] if xi in region else (None, None)
    lo_j, hi_j = region[xj] if xj in region else (None, None)
    style = {"color": "0.35", "ls": "--", "lw": 1.0}
    if lo_i is not None and lo_j is not None:
        ax.plot([lo_i, hi_i, hi_i, lo_i, lo_i], [lo_j, lo_j, hi_j, hi_j, lo_j], label="model region", **style)
    elif lo_i is not None:
        ax.axvline(lo_i, label=f"model region ({xi})", **style)
        ax.axvline(hi_i, **style)
    elif lo_j is not None:
        ax.axhline(lo_j, label=f"model region ({xj})", **style)
        ax.axhline(hi_j, **style)


def plot_region(cert: Certificate, *, states: Sequence[Any] = (0, 1), simulations: Any = None,
                level: float | None = None, ax: Any = None, units: Mapping[str, str] | None = None) -> Any:
    """Draw the certified set x^T P x <= c on the plane of two states, the model's region and trajectories.

    Parameters
    ----------
    cert : Certificate
        A verified certificate.
    states : pair of int or str
        The two states (indices or names of ``cert.state_names``).
    simulations : Simulation or sequence of Simulation, optional
        Runs to draw (every run of a batch); their states are found by name.
    level : float, optional
        The level c (default: the certificate's region of attraction or invariant ellipsoid).
    ax : matplotlib Axes, optional
    units : mapping, optional
        ``{state: unit}`` for the axis labels of states the shipped plants do not name.

    Returns
    -------
    matplotlib Axes
        With a legend.

    Notes
    -----
    The ellipse drawn is the projection of the ellipsoid (see the module
    notes): the shadow of every state of the ellipsoid lies inside it, but a
    point of the plane stands for a whole line of states, so a trajectory whose
    start is drawn inside the ellipse may start outside the ellipsoid when n > 2.
    """
    import matplotlib.pyplot as plt

    units = check_units(units)
    if isinstance(states, (str, bytes)) or len(states) != 2:
        raise ParameterError(f"states must be a pair of state indices or names, got {states!r}")
    names = tuple(cert.state_names)
    i, j = (_state_index(s, names) for s in states)
    if i == j:
        raise ParameterError(f"states must name two different states, got {states!r}")
    if level is None:
        c, meaning = certified_level(cert)
    else:
        if not cert.verified or cert.P is None:
            raise ParameterError(f"the certificate is {cert.status!r}, not verified: it certifies no set to draw")
        c, meaning = check_real("level", level, minimum=0.0, strict_minimum=True, owner="plot_region"), "level set"
    sims = _simulation_list(simulations)
    ax = ax if ax is not None else plt.subplots(figsize=(6.0, 4.5))[1]
    pts = projected_ellipse(cert.P, c, i, j)
    ax.fill(pts[:, 0], pts[:, 1], color="tab:green", alpha=0.15)
    ax.plot(pts[:, 0], pts[:, 1], color="tab:green", lw=1.8, label=f"{meaning}: x^T P x <= {c:.4g}")
    xi, xj = names[i], names[j]
    if cert.region:
        _draw_box(ax, cert.region, xi, xj)
    first = True
    for sim in sims:
        for name in (xi, xj):
            if name not in sim.state_names:
                raise UnknownNameError(f"no state {name!r} in a simulation; its states are {sim.state_names}")
        a, b = as_runs(sim.state(xi), sim.batch), as_runs(sim.state(xj), sim.batch)
        for ra, rb in zip(a, b):
            ax.plot(ra, rb, color="tab:blue", lw=0.9, alpha=0.8, label="simulated trajectory" if first else None)
            ax.plot(ra[:1], rb[:1], "o", color="tab:blue", ms=3, label="start" if first else None)
            first = False
    ax.plot([0.0], [0.0], "k+", ms=8, label="equilibrium")
    ax.set_xlabel(axis_label(xi, names, units))
    ax.set_ylabel(axis_label(xj, names, units))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small", framealpha=0.9)  # inside: beside a neighbouring panel it is not cut
    return ax
