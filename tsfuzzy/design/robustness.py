"""The ``[robustness]`` table of a design file: the design's gains certified over a grid of plant parameters.

Layout::

    [robustness]
    grid = {mass = [0.5, 5.0, 20], Fs = [10.0, 40.0, 20]}   # parameter = [start, stop, count]
    executor = "serial" | "processes" | "dask"               # default "serial"
    workers = 2                                               # processes / dask only

Each axis is ``numpy.linspace(start, stop, count)``; a parameter is
``"mass"`` or a field of the servo's friction law (``Fs``, ``Fc``,
``sigma0``, ...). The pipeline (:func:`run_robustness`) certifies the
design's gains at every grid point with :func:`tsfuzzy.robust_certification`:
the servo with the point's parameters, its friction-bounds model with the
design's own model options (setpoint rate, velocity band), and the design's
actuator limit when the gains are of a saturated loop. ``"processes"`` runs
the points on a :class:`~concurrent.futures.ProcessPoolExecutor` of
``workers`` processes, ``"dask"`` on a ``dask.distributed.LocalCluster`` of
``workers`` single-threaded workers (``pip install "tsfuzzy[distributed]"``);
the map is the same whichever runs it.

``designs/lugre_saturated_robust.toml`` is the recommended design with the
20 x 20 map over (mass, Fs) on Dask: 400 saturated-loop certificates, about
2.4 s of CPU each (measured; the LMIs compiled once per worker), so about
8 minutes on two idle cores.
"""

from __future__ import annotations

import importlib.util
import time
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..friction import FRICTIONS

__all__ = ["RobustnessSpec", "parse_robustness", "check_robustness", "run_robustness", "ROBUST_MAX_COUNT",
           "ROBUST_MAX_POINTS"]

@dataclass(frozen=True)
class RobustnessSpec:
    """[robustness]: the design's gains certified over a grid of plant parameters.

    ``grid`` holds (parameter, start, stop, count) per axis, in the file's
    order; the axis's values are ``numpy.linspace(start, stop, count)``.
    """

    grid: tuple = ()
    executor: str = "serial"
    workers: int = 2

    def values(self) -> dict:
        """Parameter name -> the grid's values along it."""
        return {name: np.linspace(a, b, n) for name, a, b, n in self.grid}


#: The most points along one axis of a [robustness] grid.
ROBUST_MAX_COUNT = 200

#: The most points of a whole [robustness] grid (200 x 200; the shipped 20 x 20 map takes 16 minutes).
ROBUST_MAX_POINTS = 40_000


def parse_robustness(rb) -> RobustnessSpec:
    """[robustness]: grid = {name = [start, stop, count], ...}, executor, workers."""
    grid = rb.get("grid", dict, required=True)
    if not grid:
        raise rb._err("grid", "must name at least one parameter, e.g. grid = {mass = [0.5, 5.0, 20]}")
    axes = []
    for name, spec in grid.items():
        ok = (isinstance(spec, list) and len(spec) == 3
              and all(not isinstance(x, bool) and isinstance(x, (int, float)) for x in spec)
              and all(x == x and abs(x) != float("inf") for x in spec[:2])
              and isinstance(spec[2], int) and 1 <= spec[2] <= ROBUST_MAX_COUNT)
        if not ok:
            raise rb._err(f"grid.{name}", f"must be [start, stop, count] (finite numbers, count an integer in "
                                          f"[1, {ROBUST_MAX_COUNT}]), got {spec!r}")
        axes.append((name, float(spec[0]), float(spec[1]), int(spec[2])))
    executor = rb.get("executor", str, "serial")
    if rb.given("workers") and executor == "serial":
        raise rb._err("workers", "does not apply to robustness.executor = 'serial' (set executor = 'processes' "
                                 "or 'dask')")
    return RobustnessSpec(tuple(axes), executor, rb.get("workers", int, 2, minimum=1, maximum=256))


def check_robustness(spec, rb) -> None:
    """The grid's parameters must be the servo's; the map needs a friction-bounds model of a servo."""
    r = spec.robustness
    if r is None:
        return
    if spec.plant.type != "servo" or spec.model.type != "friction-bounds":
        raise rb._err("grid", f"applies to plant.type = 'servo' with model.type = 'friction-bounds' (the servo's "
                              f"exact polytopic model at every point), not to plant.type = {spec.plant.type!r}, "
                              f"model.type = {spec.model.type!r}")
    known = ["mass"] + [f.name for f in fields(FRICTIONS[spec.plant.friction])]
    for name, a, b, _ in r.grid:
        if name not in known:
            raise rb._err("grid", f"names an unknown parameter {name!r}; the {spec.plant.friction} servo's are "
                                  f"{known}")
        low = 0.0 if name != "mass" else None
        if (low is None and not (a > 0 and b > 0)) or (low is not None and not (a >= 0 and b >= 0)):
            raise rb._err(f"grid.{name}", f"must run over {'positive' if low is None else 'non-negative'} values, "
                                          f"got [{a:g}, {b:g}]")
    total = int(np.prod([n for *_, n in r.grid]))
    if total > ROBUST_MAX_POINTS:
        raise rb._err("grid", f"has {' x '.join(str(n) for *_, n in r.grid)} = {total} points; at most "
                              f"{ROBUST_MAX_POINTS} (each point is a certificate of its own): lower the counts")
    _check_points(spec, rb)
    if r.executor == "dask":
        if importlib.util.find_spec("distributed") is None:
            raise rb._err("executor", "= 'dask' needs dask.distributed, which is not installed: "
                                      "pip install \"tsfuzzy[distributed]\" (or use executor = 'processes')")




def _check_points(spec, rb) -> None:
    """Every grid point must give a servo (Fc <= Fs, ...), on the file's own friction law, before any solve.

    A point the servo refuses is named here instead of failing in a worker after the design ran.
    """
    from ..certificates.robust import check_grid_points
    from ..exceptions import ParameterError

    cls, params = FRICTIONS[spec.plant.friction], spec.plant.friction_params
    try:
        nominal = cls.seed(**params) if isinstance(params, dict) else cls.seed()  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        return  # plant.friction_params itself is wrong: the plant's builder names it
    values = spec.robustness.values()
    try:
        check_grid_points(nominal, list(values), list(values.values()))
    except ParameterError as exc:
        raise rb._err("grid", f"has a point the {spec.plant.friction} servo refuses: {exc}") from None


def _executor(r: RobustnessSpec):
    """(executor or None, a function that shuts what was started down) for robustness.executor."""
    if r.executor == "processes":
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(r.workers)
        return pool, pool.shutdown
    if r.executor == "dask":
        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=r.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)

        def close():
            client.close()
            cluster.close()

        return client, close
    return None, lambda: None


def run_robustness(spec, plant, cert, gains, *, progress: bool | str = False, executor: Any = None):
    """The design's gains certified over ``spec.robustness``'s grid: a :class:`~tsfuzzy.RobustMap`.

    Parameters
    ----------
    spec : DesignSpec
        With a ``[robustness]`` table.
    plant : Servo
        The design's (nominal) servo.
    cert : Certificate
        The design's certificate: its relaxation, and its actuator limit when
        the gains are of a saturated loop (each point then certifies the
        saturated loop, as the design did).
    gains : array_like
        The design's common gain on the model's states.
    progress : bool or str
        A progress bar over the grid (see :func:`tsfuzzy.sweep`).
    executor : optional
        Overrides the file's ``executor`` (an executor, as in :func:`tsfuzzy.sweep`).

    Returns
    -------
    (RobustMap, float)
        The map and the seconds it took (executor start-up included).
    """
    from ..certificates.robust import robust_certification
    from ..exceptions import DesignFileError

    r = spec.robustness
    sat = cert.saturation["u_max"] if cert.saturation else None
    relaxation = spec.gains.relaxation if spec.gains.method == "synthesis" else spec.certificate.relaxation
    own, close = (executor, lambda: None) if executor is not None else _executor(r)
    t0 = time.perf_counter()
    try:
        rmap = robust_certification(plant, np.asarray(gains, dtype=float), r.values(),
                                    output=spec.certificate.output or plant.state_names[0], relaxation=relaxation,
                                    saturation=sat, setpoint_rate=spec.model.setpoint_rate,
                                    velocity_bound=spec.model.velocity_bound, explain=False, executor=own,
                                    progress=progress)
    except ValueError as exc:  # a grid point the plant refuses (e.g. Fs < Fc): a bad value in the file
        raise DesignFileError(f"{spec.path}: robustness.grid: {' '.join(str(exc).split())}") from None
    finally:
        close()
    return rmap, time.perf_counter() - t0
