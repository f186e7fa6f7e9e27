"""A guaranteed-cost design's comparison: rule-wise LQR against the guaranteed-cost PDC, on the same Q, R and x0.

Rule-wise LQR minimizes J = int (x^T Q x + u^T R u) dt for each rule alone and
certifies nothing for the blend; the guaranteed-cost PDC (Tanaka and Wang
2001, ch. 9) certifies J(x0) <= x0^T P x0 for the whole TS closed loop. For
each, :func:`cost_comparison` gives the certificate of J with these gains
(``tsf.certify(ts, K, cost=(Q, R), x0=x0)``), its bound, and the J of the true
plant simulated from x0 (the trapezoidal rule on the validation's grid, up to
``validation.t_final``), with the residual V(x(t_final)) that bounds the rest
of the integral when the certificate holds.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from ..certificates.core.certificate import Certificate
from ..certificates.entry import certify
from ..exceptions import SimulationError
from ..gains.lqr import rulewise_lqr
from ..simulation.simulate import simulate
from ..ts.model import TSModel
from .spec import DesignSpec

__all__ = ["cost_weights", "simulated_cost", "cost_comparison"]


def cost_weights(spec: DesignSpec, ts: TSModel) -> tuple[np.ndarray, np.ndarray]:
    """(Q, R) of ``[gains]``: a list is a diagonal, a list of lists the matrix (sizes checked by the library).

    ``gains.x0`` was checked against the model's region before any solve, for every method that uses it
    (:func:`~tsfuzzy.design.spec.check_x0_in_region`, from the pipeline's length checks).
    """
    from ..exceptions import DesignFileError

    out = []
    for name, values, n in (("Q", spec.gains.Q, ts.n_states), ("R", spec.gains.R, ts.n_inputs)):
        a = np.asarray(values, dtype=float)
        if a.ndim == 1:
            if a.shape != (n,):
                raise DesignFileError(f"{spec.path}: gains.{name} as a diagonal needs {n} entries, got {a.shape[0]}")
            a = np.diag(a)
        out.append(a)
    return out[0], out[1]


def simulated_cost(t: np.ndarray, x: np.ndarray, u: np.ndarray, Q: np.ndarray, R: np.ndarray) -> float:
    """J = int_0^t_end (x^T Q x + u^T R u) dt by Simpson's rule on the simulation's grid.

    (The trapezoidal rule overestimates J by 0.6% on the pendulum's 2001-point grid; Simpson's rule agrees
    with an integration of the running cost as a state to 3e-5.)

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> x = np.stack([t, np.zeros_like(t)], -1)            # x = (t, 0), u = 0: J = int t^2 dt = 1/3
    >>> round(simulated_cost(t, x, np.zeros((11, 1)), np.eye(2), np.eye(1)), 12)
    0.333333333333
    """
    from scipy.integrate import simpson

    x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    f = np.einsum("ti,ij,tj->t", x, Q, x) + np.einsum("ti,ij,tj->t", u, R, u)
    return float(simpson(f, x=np.asarray(t, dtype=float)))


def _row(label: str, K: Any, cert: Certificate, plant: Any, ts: TSModel, controller: Callable, spec: DesignSpec,
         x0: np.ndarray, Q: np.ndarray, R: np.ndarray) -> dict[str, Any]:
    v = spec.validation
    row: dict[str, Any] = {"gains": label, "certificate": cert.status, "verified": bool(cert.verified),
                           "bound": None, "x0": x0.tolist(), "x0_in_region_of_attraction": None}
    if cert.verified and cert.family == "cost":
        P = np.asarray(cert.P, dtype=float)
        row["bound"] = float(x0 @ P @ x0)
        roa = cert.region_of_attraction
        row["x0_in_region_of_attraction"] = bool(roa and row["bound"] <= float(roa["level"]))
    else:
        row["why"] = "; ".join(cert.reasons[:1])
    K = np.asarray(K, dtype=float)
    if plant.n_states != ts.n_states:
        row["simulated_J"], row["note"] = None, "the plant's states are not the model's: J is not simulated"
        return row
    if not np.all(np.isfinite(K)):
        row["simulated_J"], row["note"] = None, "no finite gains"
        return row
    step: dict[str, Any] = {"step": v.step or 1e-4} if v.method == "rk4" else {}
    try:
        sim = simulate(plant, controller(ts, K, plant), v.t_final, x0=x0, method=v.method, n_points=v.n_points,
                       **step)
    except SimulationError as exc:
        row["simulated_J"], row["note"] = None, f"the simulation failed: {exc}"
        return row
    row["simulated_J"] = simulated_cost(sim.t, sim.x, sim.u, Q, R)
    row["t_final"] = float(sim.t[-1])
    if row["bound"] is not None:
        P = np.asarray(cert.P, dtype=float)
        row["V_final"] = float(sim.x[-1] @ P @ sim.x[-1])
    return row


def cost_comparison(spec: DesignSpec, plant: Any, ts: TSModel, cert: Certificate, gains: Any,
                    controller: Callable) -> dict[str, Any]:
    """Rule-wise LQR and the guaranteed-cost PDC on the same (Q, R), certified and simulated from x0.

    Parameters
    ----------
    spec : DesignSpec
        A ``gains.method = "guaranteed-cost"`` design.
    plant, ts
        The true plant and its TS model.
    cert, gains
        The guaranteed-cost design's certificate and gains (None when not certified).
    controller : callable
        ``controller(ts, K, plant)``: the law simulated (the model builder's).

    Returns
    -------
    dict
        ``{"x0", "Q", "R", "rows": [rule-wise LQR row, guaranteed-cost row], "lqr_certificate"}``;
        each row: certificate status, certified bound x0^T P x0 (None if not certified), simulated J on
        [0, t_final], V(x(t_final)), and whether x0 lies in the certificate's region of attraction.
        x0 is ``gains.x0``, else the first ``validation.initial_states`` (the bound x0^T P x0 holds for
        any x0 the certificate covers).
    """
    g = spec.gains
    Q, R = cost_weights(spec, ts)
    x0_list = g.x0 if g.x0 is not None else (spec.validation.initial_states[0] if spec.validation.initial_states
                                             else None)
    lqr = rulewise_lqr(ts, Q, R, allow_unstabilizing=True)
    K_lqr = np.asarray(lqr)
    opts: dict[str, Any] = dict(cost=(Q, R), relaxation=g.relaxation, degree=g.degree, scale=g.scale)
    opts.update(x0=g.x0) if g.x0 is not None else opts.update(objective=g.objective)
    if np.all(np.isfinite(K_lqr)):
        lqr_cert = certify(ts, K_lqr, **opts)
    else:
        from ..certificates.entry import refusal

        lqr_cert = refusal(ts, ["rule-wise LQR gave no gain for some rule"], g.relaxation, degree=g.degree)
    out: dict[str, Any] = {"x0": x0_list, "Q": Q.tolist(), "R": R.tolist(), "rows": [],
                           "lqr_certificate": lqr_cert}
    if x0_list is None:
        return out
    x0 = np.asarray(x0_list, dtype=float)
    out["rows"].append(_row("rule-wise LQR", K_lqr, lqr_cert, plant, ts, controller, spec, x0, Q, R))
    K_gc = gains if gains is not None else np.full_like(K_lqr, np.nan)
    out["rows"].append(_row("guaranteed-cost PDC", K_gc, cert, plant, ts, controller, spec, x0, Q, R))
    return out
