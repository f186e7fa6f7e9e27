"""Robust certification: one design's certificate over a grid of plant parameters, through :func:`tsfuzzy.sweep`.

The large job the sweep interface is for: each grid point is the servo with
the point's parameters, its exact polytopic model, and the certificate of the
fixed gains on it, computed by whichever executor runs the sweep.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from ..models.friction_bounds import friction_disturbance_model
from ..parallel import sweep
from ..plants.servo import Servo
from .entry import certify
from .families.saturated.compiled import compiled_builds

__all__ = ["RobustMap", "robust_certification", "check_grid_points"]


_PLANT_FIELDS = ("mass",)
#: points per task of a saturated (or velocity-band) map, whose points take seconds each
_SLOW_CHUNK = 4


@dataclass(frozen=True, eq=False)
class RobustMap:
    """One design's certificate over a grid of plant parameters.

    ``verified[i, j, ...]`` is the verdict of :func:`tsfuzzy.certify` for
    ``parameters[0] = values[0][i]``, ``parameters[1] = values[1][j]``, ...;
    ``bounds`` the certified bound on the output (NaN where not verified),
    ``margins`` the re-check's worst margin (NaN where the solver gave none);
    ``saturation`` the actuator limit the certificates are of (None: the
    linear loop u = -K x). What :func:`tsfuzzy.robust_certification` returns.

    Attributes
    ----------
    parameters : tuple of str
        The plant parameters of the grid's axes ("mass" or a field of the friction law).
    values : tuple of ndarray
        The values along each axis.
    output : str
        The state whose final value the certificates bound.
    verified : ndarray of bool
        The verdict at each grid point (one axis per parameter).
    bounds : ndarray
        The certified bound on the output (NaN where not verified).
    margins : ndarray
        The re-check's worst margin (NaN where the solver gave none).
    seconds : float
        The wall time of the whole map.
    saturation : ndarray or None
        The actuator limit of the certificates (None: the linear loop).
    fraction : float
        The share of the grid certified.
    worst : dict
        The worst grid point (see the property).
    """

    parameters: tuple[str, ...]
    values: tuple[np.ndarray, ...]
    output: str
    verified: np.ndarray
    bounds: np.ndarray
    margins: np.ndarray
    seconds: float
    saturation: np.ndarray | None = None

    @property
    def fraction(self) -> float:
        """Share of the grid certified."""
        return float(self.verified.mean())

    @property
    def worst(self) -> dict:
        """The worst grid point: among the points not certified the one with the lowest re-check margin (no
        margin counts as lowest; the first in grid order on a tie), else the certified point with the largest
        bound. A dict: ``parameters`` (name -> value), ``index``, ``verified``, ``bound``, ``margin``."""
        if not self.verified.all():
            score = np.where(self.verified, np.inf, np.nan_to_num(self.margins, nan=-np.inf))
            flat = int(np.argmin(score.reshape(-1)))
        else:
            flat = int(np.argmax(np.nan_to_num(self.bounds, nan=-np.inf).reshape(-1)))
        idx = np.unravel_index(flat, self.verified.shape)
        return {"parameters": {p: float(v[k]) for p, v, k in zip(self.parameters, self.values, idx)},
                "index": [int(k) for k in idx], "verified": bool(self.verified[idx]),
                "bound": _number(self.bounds[idx]), "margin": _number(self.margins[idx])}

    def to_dict(self) -> dict:
        """The map as JSON-ready values (NaN as None)."""
        return {"parameters": list(self.parameters), "values": [v.tolist() for v in self.values],
                "output": self.output, "verified": self.verified.tolist(),
                "bounds": _nested(self.bounds), "margins": _nested(self.margins),
                "fraction_certified": self.fraction, "certified": int(self.verified.sum()),
                "points": int(self.verified.size), "worst": self.worst, "seconds": float(self.seconds),
                "saturation": None if self.saturation is None else [float(u) for u in self.saturation]}

    def plot(self, ax=None):
        """Draw a 2-D map: certified points filled, colored by the output bound."""
        if len(self.parameters) != 2:
            raise ParameterError(f"RobustMap.plot draws two parameters, this map has {self.parameters}")
        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.gca()
        X, Y = np.meshgrid(*self.values, indexing="ij")
        ok = self.verified
        ax.scatter(X[~ok], Y[~ok], s=12, c="0.75", marker="x", label="not certified")
        sc = ax.scatter(X[ok], Y[ok], s=30, c=self.bounds[ok], marker="s", label="certified")
        if ok.any():
            ax.figure.colorbar(sc, ax=ax, label=f"certified bound on |{self.output}|")
        ax.set_xlabel(self.parameters[0])
        ax.set_ylabel(self.parameters[1])
        ax.set_title(f"{int(ok.sum())} of {ok.size} certified")
        return ax


def _number(x) -> float | None:
    return None if not np.isfinite(x) else float(x)


def _nested(a: np.ndarray) -> list:
    """Nested lists of floats, None where not finite."""
    return [_nested(row) for row in a] if a.ndim > 1 else [_number(x) for x in a]


@dataclass(frozen=True, eq=False)
class _ServoPoint:
    """Worker function: certify ``gains`` on the servo with the grid point's parameters."""

    servo: Any
    gains: np.ndarray
    parameters: tuple[str, ...]
    output: str
    relaxation: str
    backend: str
    model_options: dict
    certify_options: dict

    def __call__(self, point) -> tuple[bool, float, float]:

        servo = self.servo.with_parameters(**dict(zip(self.parameters, (float(p) for p in point))))
        ts = friction_disturbance_model(servo, **self.model_options)
        with compiled_builds():  # the saturated LMIs: compiled once per worker, the points only set their numbers
            cert = certify(ts, self.gains, self.relaxation, output=self.output, backend=self.backend,
                           **self.certify_options)
        bound = np.nan
        if cert.verified and cert.bounds:
            bound = float(cert.bounds["outputs"][self.output])
        margin = np.nan if cert.verified_margin is None else float(cert.verified_margin)
        return bool(cert.verified), bound, margin


def check_grid_points(friction, names, values) -> None:
    """Every point of the grid must give a servo: ParameterError naming the first point that does not.

    Checked before any solve (a point refused in a worker would end the map after the other points ran):
    each mass > 0, and every combination of the friction axes a friction law its class accepts (Fc <= Fs, ...).

    Parameters
    ----------
    friction : friction law
        The nominal servo's (a frozen dataclass: each point replaces the fields it names).
    names, values : sequence
        The grid's parameter names and their 1-D arrays of values, in the grid's order.

    Raises
    ------
    ParameterError
        Quoting the point and the friction law's own sentence.
    """
    axes = [(name, vals) for name, vals in zip(names, values) if name not in _PLANT_FIELDS]
    for name, vals in zip(names, values):
        if name == "mass" and np.any(np.asarray(vals) <= 0):
            raise ParameterError(f"grid['mass'] must hold masses > 0 kg, got {np.asarray(vals).tolist()}")
    fnames = [name for name, _ in axes]
    for point in itertools.product(*(vals for _, vals in axes)):
        try:
            replace(friction, **dict(zip(fnames, (float(p) for p in point))))
        except ValueError as exc:
            at = ", ".join(f"{n} = {p:g}" for n, p in zip(fnames, point))
            raise ParameterError(f"the grid point ({at}) gives no servo: {' '.join(str(exc).split())}; narrow "
                                 "the grid's ranges") from None


def robust_certification(servo, gains, grid: Mapping[str, ArrayLike], *, output: str = "x",
                         relaxation: str = "wtg1996", backend: str = "auto", saturation: ArrayLike | None = None,
                         setpoint_rate: float | None = None, velocity_bound: float | str | None = None,
                         explain: bool = True, executor=None, progress: bool | str = False,
                         chunksize: int | None = None) -> RobustMap:
    """Certify one servo design at every point of a grid of plant parameters, through :func:`sweep`.

    Each point is the servo with the point's parameters, its exact polytopic
    model :func:`tsfuzzy.friction_disturbance_model`, and
    :func:`tsfuzzy.certify` of the fixed ``gains`` on it (an invariant
    ellipsoid bounding ``output``).

    Parameters
    ----------
    servo : Servo
        The nominal servo, with LuGre or static friction.
    gains : array_like
        The design's gain, e.g. ``tsf.synthesize(tsf.friction_disturbance_model(servo), ...).gains``.
    grid : mapping
        Parameter name -> values; the grid is their product, in the mapping's
        order. Names: ``"mass"``, or a field of the servo's friction
        (``"Fs"``, ``"Fc"``, ``"sigma0"``, ``"sigma1"``, ``"sigma2"``, ``"vs"``).
    output, relaxation, backend : as in :func:`tsfuzzy.certify`.
    saturation : float or array_like, optional
        The actuator limit u_max of a saturated-loop design: every point
        certifies u = clip(-K x, -u_max, u_max) as the actuator applies it
        (:func:`tsfuzzy.certify` with ``saturation=``), not the linear gain.
    setpoint_rate, velocity_bound : optional
        The model's options, as in :func:`tsfuzzy.friction_disturbance_model`
        (a moving setpoint; the velocity band of a LuGre model): each point's
        model is built with the same ones as the design's.
    explain : bool
        Diagnose the points that fail (as :func:`tsfuzzy.certify`); False
        skips the diagnosis, the verdicts are the same.
    executor, progress : as in :func:`sweep`.
    chunksize : int, optional
        As in :func:`sweep`; by default, with ``saturation`` or
        ``velocity_bound`` (points of seconds each, some several times
        others), chunks of 4 points, so that no worker is left alone with a
        long last chunk; otherwise :func:`sweep`'s default.

    Returns
    -------
    RobustMap

    Raises
    ------
    ParameterError
        ``servo`` not a Servo, an unknown or empty parameter, non-finite values,
        or a grid point that gives no servo (a mass <= 0, Fs < Fc, ...: see
        :func:`check_grid_points`), all before any point is certified.

    Notes
    -----
    With ``saturation`` (or a velocity band) every point is the saturated
    certificate's search: up to about 200 small SDPs over scalings and rates.
    Their structure is the same at every point, only their numbers change, so
    each worker process compiles those LMIs once, with the numbers as cvxpy
    parameters (:mod:`tsfuzzy.certificates.families.saturated.compiled`), and every
    point only sets its own (measured on the servo's map: 0.6-0.7 times the
    time of building them per point; ``python benchmarks/sweep_speed.py
    --compile-once 3``). The verdicts are those of :func:`tsfuzzy.certify` on
    the point; the bounds agree to rounding (the solver's data are the same
    numbers summed in another order), and every certified point is re-checked
    in numpy as always. Whichever executor runs the map, its values are the
    same bit for bit.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> servo = tsf.Servo.seed("lugre")
    >>> K = tsf.synthesize(tsf.friction_disturbance_model(servo), output="x", input_bound=300.0,
    ...                    backend="direct").gains
    >>> rmap = tsf.robust_certification(servo, K, {"mass": [1.0, 2.0], "Fs": [15.0, 40.0]})
    >>> rmap.verified.tolist()
    [[True, False], [True, False]]
    """
    if not isinstance(servo, Servo):
        raise ParameterError(f"robust_certification needs a Servo, got {servo!r}")
    if not isinstance(grid, Mapping) or not grid:
        raise ParameterError(f"grid must be a non-empty mapping parameter name -> values, got {grid!r}")
    known = _PLANT_FIELDS + tuple(f.name for f in fields(servo.friction))
    names, values = [], []
    for name, vals in grid.items():
        if name not in known:
            raise ParameterError(f"grid: unknown parameter {name!r}; this servo's are {list(known)}")
        arr = np.asarray(vals, dtype=float).reshape(-1) if np.ndim(vals) <= 1 else np.empty(0)
        if arr.size == 0 or not np.all(np.isfinite(arr)):
            raise ParameterError(f"grid[{name!r}] must be a non-empty 1-D list of finite numbers, got {vals!r}")
        names.append(name)
        values.append(arr)
    check_grid_points(servo.friction, names, values)
    K = np.asarray(gains, dtype=float)
    model_options: dict[str, Any] = {k: v for k, v in (("setpoint_rate", setpoint_rate),
                                                       ("velocity_bound", velocity_bound)) if v is not None}
    sat = None if saturation is None else np.atleast_1d(np.asarray(saturation, dtype=float))
    certify_options: dict[str, Any] = {"explain": bool(explain)}
    if sat is not None:
        certify_options["saturation"] = sat
    point_fn = _ServoPoint(servo, K, tuple(names), output, relaxation, backend, model_options, certify_options)
    if chunksize is None and (sat is not None or velocity_bound is not None):
        chunksize = _SLOW_CHUNK
    t0 = time.perf_counter()
    results = sweep(point_fn, itertools.product(*values), executor=executor, progress=progress,
                    chunksize=chunksize)
    shape = tuple(len(v) for v in values)
    verified = np.array([r[0] for r in results], dtype=bool).reshape(shape)
    bounds = np.array([r[1] for r in results], dtype=float).reshape(shape)
    margins = np.array([r[2] for r in results], dtype=float).reshape(shape)
    return RobustMap(tuple(names), tuple(values), output, verified, bounds, margins, time.perf_counter() - t0, sat)
