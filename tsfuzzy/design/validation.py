"""Validation runs of a design on the true plant, each judged against what its certificate claims.

What a certificate claims, and so what a run is checked against:

* quadratic stability with decay rate alpha (sector models, exact on their
  region): for the plant started inside the region-of-attraction estimate
  {x^T P x <= c}, V(x(t)) <= V(x0) e^{-2 alpha t} for all t (so the run stays
  in the region and tends to the equilibrium);
* an invariant ellipsoid (friction-bounds models, exact for the true servo when
  |sigma0 z(0)| <= Fs): V' <= -alpha (V - 1), so V(e(t)) <= 1 + (V(e0) - 1)
  e^{-alpha t} in the error coordinates e = (x - r, v, i): the tube around the
  ellipsoid, and the output bound once inside it;
* an input bound: |u| <= the achieved bound wherever V <= the level it was
  certified on;
* a fuzzy (membership-dependent) Lyapunov function (``cert.bounds
  ["fuzzy_lyapunov"]``): for runs that start in the reported ellipsoid
  {x^T P_hi x <= c}, V = x^T (sum_k h_k(x) P_k) x nonincreasing and the
  assumed |dh_k/dt| <= phi_k along the run (:mod:`tsfuzzy.design.fuzzy_claim`).

Each check allows a numerical slack of 1e-3 relative to the envelope plus
1e-9 V(x0) (the integrator's error; the envelope itself is not loosened).
* a saturated loop (``cert.saturation``: the certificate is of
  u = clip(-K x, -u_max, u_max) as the actuator applies it): the same decay or
  ellipsoid envelope for runs that start in the region of attraction
  {V <= c} (c = the certificate's level), with the simulated actuator
  clipping at the certified u_max (or a larger limit: the sector condition
  holds on a larger set then); a run that saturates is judged, not excused;
* a moving setpoint (``model.setpoint_rate`` rho, ``[reference] rate`` <= rho):
  the setpoints move from 0 as a :class:`~tsfuzzy.SetpointRamp`, e = x - r(t)
  is taken about the moving setpoint, and a run that starts inside the
  invariant ellipsoid (V(e0) <= 1, e.g. at rest) must stay in the tube
  |output - r(t)| <= the certified bound during and after the move; once the
  move has ended, the rate-0 certificate of the same gain (when the tube's
  ellipsoid lies in its region of attraction) is judged from there on:
  V_f(e(t)) <= 1 + (V_f(e(T)) - 1) exp(-alpha_f (t - T)), T the move's end.

A run that starts outside what the certificate covers (outside the region of
attraction, with |sigma0 z0| > Fs, any run of a local model's certificate,
which holds for the TS model only, a run whose actuator saturated when the
certificate is of the linear loop, or an actuator that clips below the
certified saturation) is "not covered": it is reported, not judged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._markdown import fmt_down, fmt_up
from ..certificates.core.results import GuaranteedCost, result_of
from ..exceptions import DesignFileError, SimulationError
from ..models.friction_bounds import SetpointRamp
from ..parallel import sweep
from ..simulation.distributed import simulate_on
from ..simulation.result import Simulation
from ..simulation.simulate import simulate
from .fuzzy_claim import fuzzy_claim, judge_fuzzy

__all__ = ["Claim", "claim_of", "initial_runs", "run_validation", "validation_limit", "REL_SLACK", "ABS_SLACK"]

REL_SLACK = 1e-3
ABS_SLACK = 1e-9


@dataclass(frozen=True, eq=False)
class Claim:
    """What a certificate says about the plant, in its own coordinates.

    Attributes
    ----------
    kind : {"decay", "ellipsoid", "fuzzy", "model only", "none"}
    P : ndarray or None
    alpha : float
        Decay rate (V' <= -2 alpha V) or ellipsoid rate (V' <= -alpha (V - 1)).
    level : float or None
        Decay claims: the region-of-attraction level c (covered: V(x0) <= c).
    idx : tuple of int
        The plant states that are the certificate's states, in its order.
    input_bound : tuple (bound, level) or None
    text : str
    """

    kind: str
    P: np.ndarray | None = None
    alpha: float = 0.0
    level: float | None = None
    idx: tuple = ()
    input_bound: tuple | None = None
    output_bound: float | None = None
    text: str = ""
    saturation: np.ndarray | None = None
    output_index: int | None = None
    cost: tuple | None = None
    sample_time: float | None = None
    sigma: float | None = None
    short: str = ""  # a run's detail when the claim covers no run by nature (digital PDC, L2 gain)
    fuzzy: Any = None  # a FuzzyClaim: V = x^T (sum_k h_k P_k) x and the assumed rate bounds
    observer: bool = False  # P is of z = (x, e = x - x_hat), x_hat the controller's states (observer-based)


def _ts_index(plant, ts):
    """Indices of the TS model's states among the plant's (by name; by position when the names differ)."""
    if all(s in plant.state_names for s in ts.state_names):
        return tuple(plant.index(s) for s in ts.state_names)
    return tuple(range(ts.n_states))


def claim_of(spec, plant, ts, cert) -> Claim:
    """The claim of ``cert`` about ``plant`` (see the module notes)."""
    if not cert.verified or cert.P is None:
        return Claim("none", text="no certificate: the runs are shown, not judged")
    idx = _ts_index(plant, ts)
    P = np.asarray(cert.P, dtype=float)
    g = spec.gains
    sat = None if not cert.saturation else np.asarray(cert.saturation["u_max"], dtype=float)
    if cert.family == "discrete":  # a digital PDC: the certificate is of the discretized TS model (issue 10)
        T = float(ts.dt)
        sigma = float(np.exp(-float(cert.decay_rate or 0.0) * T))
        return Claim("model only", P, idx=idx, sample_time=float(T), sigma=sigma,
                     short="shown, not judged: the certificate covers the discretized TS model, not the continuous "
                           "plant",
                     text=f"the certificate holds for the discretized TS model (zero-order hold, T = {T:g} s) only, "
                          "not for the continuous plant: the plant's runs under the sampled law are shown, with "
                          f"V(x(kT)) against the model's envelope sigma^(2k) V(x0), sigma = {sigma:.6g}, not judged")
    if cert.family == "hinf":  # a statement from x(0) = 0 over all w: no envelope of a run
        return Claim("model only", P, idx=idx, short="shown, not judged: an L2-gain certificate states no envelope "
                                                    "for a run", text=(
            f"the L2-gain certificate bounds ||z||_2 <= {float(cert.bounds['l2_gain']):.6g} ||w||_2 from x(0) = 0 "
            "over every square-integrable disturbance w; it states no envelope for a run, which is shown, not "
            "judged"))
    if cert.bounds and "alpha" in cert.bounds:
        alpha = float(cert.bounds["alpha"])
        ib = None
        if cert.input_bound:
            ib_level = max(1.0, float(np.asarray(g.x0) @ P @ np.asarray(g.x0))) if g.x0 is not None else 1.0
            ib = (float(cert.input_bound["achieved"]), ib_level)
        name, out = next(iter(cert.bounds["outputs"].items()), (None, None))
        k_out = ts.state_names.index(name) if name in ts.state_names else None
        roa = cert.region_of_attraction
        # a saturated loop (or a model exact on a band only) is covered on its region of attraction only
        level = float(roa["level"]) if roa and (sat is not None or ts.region) else None
        moving = getattr(spec, "reference", None) is not None and spec.reference.rate is not None
        where = "the moving setpoint r(t)" if moving else "the setpoint"
        text = (f"V(e(t)) <= 1 + (V(e0) - 1) exp(-{alpha:.4g} t), e = ({', '.join(ts.state_names)}) about {where}, "
                "for runs with |sigma0 z0| <= Fs")
        if level is not None:
            text += f" and V(e0) <= {fmt_down(level)} (the region of attraction)"  # rounded down: no larger set
        if sat is not None:
            text += (f", the actuator clipping at {_limit_text(sat)} (the saturated loop is what is certified)")
        if out is not None and k_out is not None:
            text += f"; from V(e0) <= 1 (e.g. at rest) |{name} - r(t)| <= {fmt_up(out)} at all times (the tube)"
        return Claim("ellipsoid", P, alpha, level, idx, ib, out, text, sat, k_out)
    if not ts.exact or (ts.origin is not None and not ts.origin.covers_plant):
        return Claim("model only", P, idx=idx, text="the certificate holds for the TS model only, not for the plant: "
                                           "plant runs are not covered")
    roa = cert.region_of_attraction
    if not roa or roa["level"] <= 0:
        return Claim("model only", P, idx=idx, text="no region of attraction: the certificate covers no plant run")
    if cert.family == "observer-based":  # V(z) of z = (x, e), the observer started at x_hat(0) = 0: e(0) = x(0)
        rate = float(cert.decay_rate or 0.0)
        ib = (float(cert.input_bound["achieved"]), float(roa["level"])) if cert.input_bound else None
        text = (f"z(t)^T P z(t) <= z0^T P z0 exp(-2 * {rate:.4g} t), z = (x, e = x - x_hat), for starts with z0^T P "
                f"z0 <= {fmt_down(float(roa['level']))} (the region-of-attraction estimate of the joint loop), the "
                "observer started at x_hat(0) = 0 (so e(0) = x(0)) and the law reading the measured outputs only")
        if ib:
            text += f"; |u| <= {fmt_up(ib[0])} inside that set"
        return Claim("decay", P, rate, float(roa["level"]), idx, ib, observer=True, text=text)
    if cert.family == "sampled-data":  # x^T P x <= V(t) <= V(0) = x0^T P x0 (the state held before t = 0)
        T = float(cert.bounds["sampled_data"]["sampling_period"])
        rate = float(cert.decay_rate or 0.0)
        ib = (float(cert.input_bound["achieved"]), float(roa["level"])) if cert.input_bound else None
        return Claim("decay", P, rate, float(roa["level"]), idx, ib, text=(
            f"x(t)^T P x(t) <= x0^T P x0 exp(-2 * {rate:.4g} t) at all t for x0 with x0^T P x0 <= {fmt_down(float(roa['level']))} (the "
            f"region-of-attraction estimate), under the law sampled every {T:g} s and held (P bounds the "
            "certified functional V from below, and V(0) = x0^T P x0)"
            + (f"; |u| <= {fmt_up(ib[0])} along every such run" if ib else "")))
    if cert.family == "fuzzy-lyapunov":  # V non-quadratic: P (= P_hi) only says who is covered
        fc, text = fuzzy_claim(ts, cert)
        return Claim("fuzzy", P, 0.0, float(roa["level"]), idx, text=text, fuzzy=fc)
    alpha = float(cert.decay_rate or 0.0)
    ib = None
    if cert.input_bound:
        if g.x0 is not None:
            level = float(np.asarray(g.x0) @ P @ np.asarray(g.x0))
        else:
            level = float(g.phi) ** 2 * float(np.linalg.eigvalsh(P).max()) if g.phi else 1.0
        ib = (float(cert.input_bound["achieved"]), level)
    text = (f"V(x(t)) <= V(x0) exp(-2 * {alpha:.4g} t) for x0 with V(x0) <= {roa['level']:.4g} "
            "(the region-of-attraction estimate)")
    cost = None
    result = result_of(cert)
    if isinstance(result, GuaranteedCost):  # V' + x^T Q x + u^T R u < 0: J(0..t) + V(x(t)) <= V(x0)
        cost = (result.Q, result.R)
        text += ", and the guaranteed cost: J(0..t) + V(x(t)) <= V(x0), J = int (x^T Q x + u^T R u) dt"
    if sat is not None:
        text += f", the actuator clipping at {_limit_text(sat)} (the saturated loop is what is certified)"
    return Claim("decay", P, alpha, float(roa["level"]), idx, ib, None, text, sat, cost=cost)


def _limit_text(u):
    u = np.asarray(u, dtype=float).reshape(-1)
    return f"|u| <= {u[0]:g}" if u.size == 1 else f"|u| <= {[float(x) for x in u]}"


def _whitened_directions(n):
    dirs = [s * e for e in np.eye(n) for s in (1.0, -1.0)]
    if n <= 3:
        for signs in np.ndindex(*(2,) * n):
            dirs.append(np.where(np.array(signs) == 0, 1.0, -1.0) / np.sqrt(n))
    return dirs


def _on_level_set(P, level, n):
    """Points with x^T P x = 0.999 level: unit directions in the coordinates where P = I."""
    L = np.linalg.cholesky(P)
    return [np.linalg.solve(L.T, d) * np.sqrt(0.999 * level) for d in _whitened_directions(n)]


def initial_runs(spec, plant, ts, claim, *, setpoints: bool = False):
    """[(setpoint, x0, source)]: the design file's states, or states on the certified set's boundary.

    ``setpoints``: the plant tracks ``validation.setpoints`` (a position servo); otherwise it is regulated to
    its equilibrium. With a moving setpoint ([reference] rate) every run's setpoint starts at 0 and ramps to
    its value, so the boundary states are taken about 0 (where the setpoint is at t = 0).
    """
    moving = getattr(spec, "reference", None) is not None and spec.reference.rate is not None
    v = spec.validation
    n = plant.n_states
    given = [np.asarray(x, dtype=float) for x in v.initial_states]
    for k, x in enumerate(given):
        if x.shape != (n,):
            raise DesignFileError(f"{spec.path}: validation.initial_states[{k}] = {list(v.initial_states[k])} "
                                  f"needs {n} entries ({', '.join(plant.state_names)})")
    targets = list(v.setpoints) if setpoints else [None]
    runs = [(r, x, "design file") for r in targets for x in given]
    if given:
        return runs
    if setpoints:
        runs = [(r, plant.equilibrium(0.0), "at rest at 0") for r in targets]
    boundary = []
    if claim.kind in ("decay", "ellipsoid", "fuzzy"):
        level = claim.level if claim.level is not None else 1.0
        n_ts = len(claim.idx)
        stack = np.vstack([np.eye(n_ts)] * 2) if claim.observer else np.eye(n_ts)  # z0 = (x0, x0): x_hat(0) = 0
        boundary = _on_level_set(stack.T @ claim.P @ stack, level, n_ts)
        source = "on the region-of-attraction boundary" if claim.level is not None else "on the ellipsoid"
    elif ts.region:
        source = "on the model's region boundary"
        for name, (lo, hi) in ts.region.items():
            k = ts.state_names.index(name)
            for edge in (lo, hi):
                z = np.zeros(ts.n_states)
                z[k] = 0.999 * edge
                boundary.append(z)
    elif not setpoints:
        raise DesignFileError(f"{spec.path}: validation.initial_states is required: the certificate has no "
                              "region to take initial states from")
    r0 = targets[0]
    for z in boundary:
        x = plant.equilibrium(0.0 if (r0 is None or moving) else r0).astype(float)
        x[list(_ts_index(plant, ts))] += z
        runs.append((r0, x, source))
    return runs


def _coords(claim, plant, x, r, P=None, x_hat=None):
    """The certificate's coordinates of plant states x (T, n) about setpoint r (a number, or (T,) values r(t));
    an observer-based claim's z = (x, x - x_hat), x_hat the controller's states (0 at the start)."""
    e = np.array(x, dtype=float) - plant.equilibrium(0.0)
    if r is not None and plant.position_state in plant.state_names:
        e[..., plant.index(plant.position_state)] -= r
    e = e[..., list(claim.idx)]
    if claim.observer:
        x_hat = np.zeros_like(e) if x_hat is None else np.asarray(x_hat, dtype=float)
        return np.concatenate([e, e - x_hat], axis=-1)
    return e


def _r0(r):
    """The setpoint at t = 0: a ramp starts at its initial value."""
    return r.initial if isinstance(r, SetpointRamp) else r


def _covered(claim, plant, x0, r, limit=None):
    if claim.kind == "none":
        return False, "no certificate"
    if claim.kind == "model only":
        return False, claim.short or claim.text
    e0 = _coords(claim, plant, x0, _r0(r))
    V0 = float(e0 @ claim.P @ e0)
    if claim.level is not None and V0 > claim.level * (1 + 1e-9):
        return False, f"starts outside the region-of-attraction estimate (V(x0) = {V0:.4g} > {claim.level:.4g})"
    if claim.saturation is not None and limit is not None:
        lim = np.broadcast_to(np.asarray(limit, dtype=float), claim.saturation.shape)
        if np.any(lim < claim.saturation * (1 - 1e-12)):
            return False, (f"the actuator clips at {_limit_text(lim)}, below the certified saturation "
                           f"{_limit_text(claim.saturation)}")
    fr = getattr(plant, "friction", None)
    if claim.kind == "ellipsoid" and getattr(plant, "has_bristles", False):
        z0 = float(x0[plant.index("z")])
        if abs(float(fr.sigma0) * z0) > float(fr.Fs) * (1 + 1e-12):
            return False, f"starts with |sigma0 z0| = {abs(float(fr.sigma0) * z0):.4g} > Fs = {float(fr.Fs):.4g}"
    return True, ""


def judge(claim, plant, sim_k, x0, r, limited=False, limit=None, final=None):
    """(verdict, detail, numbers) of one run against ``claim``.

    ``limited``: the run had an actuator limit (``limit``, the validation's u_max); ``r`` a number or a
    :class:`SetpointRamp`; ``final``: the rate-0 certificate judged once a ramp has ended (see the module notes).
    """
    covered, why = _covered(claim, plant, x0, r, limit)
    sat_ok = claim.saturation is not None  # the saturated loop is certified: clipping is part of the claim
    nums = {}
    if sim_k is None:
        if covered and limited and not sat_ok:
            covered, why = False, "an actuator limit was set (the certificate assumes u = -K x)"
        return ("contradicts" if covered else "not covered"), "the simulation diverged" + (
            "" if covered else f"; {why}"), nums
    moving = isinstance(r, SetpointRamp)
    rr = np.asarray(sim_k.reference, dtype=float) if moving else r
    e = _coords(claim, plant, sim_k.x, rr, x_hat=sim_k.controller_states if claim.observer else None) \
        if claim.P is not None else None
    if e is not None:
        V = np.einsum("ti,ij,tj->t", e, claim.P, e)
        nums["V0"] = float(V[0])
        if claim.output_index is not None:
            nums["max_abs_error"] = float(np.max(np.abs(e[:, claim.output_index])))
    if covered and sim_k.saturated.any() and not sat_ok:
        t_sat = float(sim_k.t[np.argmax(sim_k.saturated.any(axis=-1))])
        return "not covered", f"the actuator saturated from t = {t_sat:.4g} s (the certificate assumes u = -K x)", nums
    if not covered:
        if claim.sample_time is not None and e is not None:
            nums.update(_at_samples(claim, sim_k.t, V))
        return "not covered", why, nums
    t = sim_k.t
    if claim.fuzzy is not None:
        verdict, detail, more = judge_fuzzy(claim.fuzzy, t, e, REL_SLACK, ABS_SLACK)
        return verdict, detail, {**nums, **more}
    if claim.kind == "decay":
        env = V[0] * np.exp(-2 * claim.alpha * t)
    else:
        env = 1.0 + (V[0] - 1.0) * np.exp(-claim.alpha * t)
    allowed = env * (1 + REL_SLACK) + ABS_SLACK * max(V[0], 1.0 if claim.kind == "ellipsoid" else 0.0)
    ratio = V[1:] / np.maximum(env[1:], 1e-300)
    nums["max_V_over_envelope"] = float(np.max(ratio)) if len(ratio) else 1.0
    nums["V_final"], nums["envelope_final"] = float(V[-1]), float(env[-1])
    if np.any(V > allowed):
        k = int(np.argmax(V > allowed))
        return "contradicts", (f"V = {V[k]:.6g} exceeds the certified envelope {env[k]:.6g} at t = {t[k]:.4g} s"), nums
    if claim.cost is not None:
        J = _running_cost(t, e, np.asarray(sim_k.u, dtype=float), *claim.cost)
        nums["J"], nums["cost_bound"] = float(J[-1]), float(V[0])
        over = J + V > V[0] * (1 + REL_SLACK) + ABS_SLACK
        if np.any(over):
            k = int(np.argmax(over))
            return "contradicts", (f"J(0..t) + V(x(t)) = {J[k] + V[k]:.6g} exceeds the certified V(x0) = "
                                   f"{V[0]:.6g} at t = {t[k]:.4g} s"), nums
    if claim.kind == "ellipsoid" and claim.output_bound is not None and claim.output_index is not None \
            and V[0] <= 1.0:
        err = np.abs(e[:, claim.output_index])
        tube = claim.output_bound * (1 + REL_SLACK) + 1e-12
        nums["tube"] = float(claim.output_bound)
        if np.any(err > tube):
            k = int(np.argmax(err > tube))
            return "contradicts", (f"|e| = {err[k]:.6g} leaves the certified tube {claim.output_bound:.6g} at "
                                   f"t = {t[k]:.4g} s (the run started inside the invariant ellipsoid)"), nums
    if final is not None and moving and final.get("applies_after_move"):
        T_end = r.start + r.duration
        after = t >= T_end
        if np.any(after) and V[np.argmax(after)] <= 1.0:
            k0 = int(np.argmax(after))
            ef = e[k0:]
            Vf = np.einsum("ti,ij,tj->t", ef, final["P"], ef)
            envf = 1.0 + (Vf[0] - 1.0) * np.exp(-final["alpha"] * (t[k0:] - t[k0]))
            nums["V_final_cert_end"] = float(Vf[-1])
            allowed_f = envf * (1 + REL_SLACK) + ABS_SLACK * max(Vf[0], 1.0)
            if np.any(Vf > allowed_f):
                k = int(np.argmax(Vf > allowed_f))
                return "contradicts", (f"after the move (t >= {t[k0]:.4g} s) V_final = {Vf[k]:.6g} exceeds the "
                                       f"rate-0 certificate's envelope {envf[k]:.6g} at t = {t[k0 + k]:.4g} s"), nums
    if claim.input_bound is not None:
        bound, level = claim.input_bound
        inside = V <= level * (1 - 1e-9)
        ucmd = np.max(np.abs(sim_k.u_commanded), axis=-1)
        if np.any(inside & (ucmd > bound * (1 + 1e-6) + 1e-12)):
            k = int(np.argmax(inside & (ucmd > bound * (1 + 1e-6) + 1e-12)))
            return "contradicts", (f"|u| = {ucmd[k]:.6g} > the certified {bound:.6g} at t = {t[k]:.4g} s inside the "
                                   f"level set V <= {level:.4g}"), nums
    return "agrees", "", nums


def _running_cost(t, x, u, Q, R):
    """int_0^t (x^T Q x + u^T R u) ds at every grid time: cumulative Simpson's rule (the trapezoidal rule
    overestimates a fast decaying integrand: 0.6% on the pendulum's 2001-point grid)."""
    from scipy.integrate import cumulative_simpson

    f = np.einsum("ti,ij,tj->t", x, Q, x) + np.einsum("ti,ij,tj->t", u, R, u)
    if len(t) < 3:
        return np.concatenate([[0.0], np.cumsum(np.diff(t) * (f[1:] + f[:-1]) / 2)])
    return cumulative_simpson(f, x=np.asarray(t, dtype=float), initial=0.0)


def _at_samples(claim, t, V):
    """V(x(kT)) / (sigma^(2k) V(x0)) at the samples of a sampled run: shown, not judged (the model's envelope)."""
    k = np.round(t / claim.sample_time)
    at = np.abs(t - k * claim.sample_time) <= 1e-9 * max(1.0, float(t[-1]))
    at &= k > 0
    env = V[0] * claim.sigma ** (2 * k[at])
    ratio = V[at] / np.maximum(env, 1e-300)
    return {"max_V_over_envelope_at_samples": float(np.max(ratio)) if ratio.size else 1.0, "V_final": float(V[-1])}


def _split(sim, N):
    """Single-trajectory views of a batch Simulation (or the single one, as a list)."""
    if not sim.batch:
        return [sim]
    out = []
    for k in range(N):
        out.append(Simulation(t=sim.t, x=sim.x[k], u=sim.u[k], friction=sim.friction[k],
                              reference=sim.reference[k], controller_states=sim.controller_states[k],
                              state_names=sim.state_names, method=sim.method, u_commanded=sim.u_commanded[k],
                              u_max=sim.u_max))
    return out


def validation_limit(spec):
    """(the simulated actuator's u_max or None, where it comes from): validation.u_max, else gains.saturation."""
    v = spec.validation
    if v.u_max is not None:
        return (list(v.u_max) if isinstance(v.u_max, tuple) else v.u_max), "validation.u_max (actuator limit)"
    sat = getattr(spec.gains, "saturation", None)
    if sat is not None:
        return sat, "gains.saturation (the certified actuator limit)"
    return None, None


@dataclass(frozen=True, eq=False)
class _OneRun:
    """Worker function: one validation run ``(setpoint or ramp, x0)``; None where it diverged."""

    plant: Any
    controller: Any
    t_final: float
    options: dict
    setpoints: bool

    def __call__(self, run):
        r, x0 = run
        try:
            return simulate(self.plant, self.controller, self.t_final, x0=x0,
                            **({"reference": r} if self.setpoints else {}), **self.options)
        except SimulationError:
            return None


def _simulate_runs(plant, controller, v, runs, opts, setpoints, rate, executor, progress):
    """(batch Simulation or None, one Simulation or None per run): chunks of one batch, or run by run."""
    X0 = np.stack([x for _, x, _ in runs])
    refs = np.array([0.0 if r is None else (r.final if isinstance(r, SetpointRamp) else r) for r, _, _ in runs])
    try:
        if rate is not None:  # one SetpointRamp per run (each its own move), one by one
            raise SimulationError("ramps are simulated one by one")
        if len(runs) == 1:
            batch = simulate(plant, controller, v.t_final, x0=X0[0], **({"reference": refs[0]} if setpoints else {}),
                             **opts)
        else:  # chunks of members cut from the batch size alone: the same arrays whichever executor runs them
            args = dict(plant=plant, controller=controller, t_final=v.t_final, x0=X0,
                        reference=refs if setpoints else 0.0, executor=executor, **opts)
            batch = simulate_on(simulate, args, progress=progress)
        return batch, _split(batch, len(runs))
    except SimulationError:
        one = _OneRun(plant, controller, v.t_final, opts, setpoints)
        return None, sweep(one, [(r, x0) for r, x0, _ in runs], executor=executor, progress=progress, chunksize=1)


def jittered_instants(T: float, t_final: float, seed: int = 0) -> np.ndarray:
    """Sampling instants from 0 with gaps drawn uniformly in [T/2, T] (seeded: the same runs every time)."""
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(T / 2, T, int(np.ceil(2 * t_final / T)) + 1)
    return np.concatenate([[0.0], np.cumsum(gaps)])


def run_validation(spec, plant, ts, controller, cert, final=None, *, setpoints: bool = False, executor: Any = None,
                   progress: bool | str = False):
    """Simulate every validation run and judge it; returns (batch simulation or None, per-run sims, rows, summary).

    ``setpoints``: the plant tracks ``validation.setpoints`` (the design's plant builder says so).
    ``executor``: runs the simulations, as in :func:`tsfuzzy.sweep` (None: in this process). The runs are
    one batch cut into chunks of members (:mod:`tsfuzzy.simulation.distributed`) or, with moving setpoints
    or after a divergence, one simulation each: the chunks do not depend on the executor, so neither do the
    rows. ``progress``: a progress bar over the chunks or runs (True or its label).
    """
    v = spec.validation
    claim = claim_of(spec, plant, ts, cert)
    runs = initial_runs(spec, plant, ts, claim, setpoints=setpoints)
    u_lim, _ = validation_limit(spec)
    rate = spec.reference.rate if getattr(spec, "reference", None) is not None else None
    if rate is not None:
        runs = [(None if r is None else SetpointRamp(r, rate), x, src) for r, x, src in runs]
    opts: dict[str, Any] = dict(method=v.method, n_points=v.n_points, u_max=u_lim)
    if getattr(ts, "dt", None) is not None:  # the digital PDC, held between samples
        opts["dt"] = float(ts.dt)
    elif cert.verified and cert.family == "sampled-data":  # the certified held law, at its longest period
        opts["dt"] = float(cert.bounds["sampled_data"]["sampling_period"])
    if v.method == "rk4":
        opts["step"] = v.step or 1e-4
        opts["max_steps"] = int(np.ceil(v.t_final / opts["step"])) + 1
    batch, sims = _simulate_runs(plant, controller, v, runs, opts, setpoints, rate, executor, progress)
    if cert.verified and cert.family == "sampled-data":  # the claim is for every sequence of gaps <= T: jitter too
        T = opts["dt"]
        instants = jittered_instants(T, v.t_final)
        _, more = _simulate_runs(plant, controller, v, runs, dict(opts, sample_times=instants), setpoints, rate,
                                 executor, progress)
        runs = runs + [(r, x, f"{src}; jittered sampling, gaps {T / 2:g}-{T:g} s") for r, x, src in runs]
        sims = list(sims) + list(more)
    rows = []
    for (r, x0, source), s in zip(runs, sims):
        verdict, detail, nums = judge(claim, plant, s, x0, r, limited=u_lim is not None, limit=u_lim, final=final)
        row = {"x0": x0.tolist(), "source": source}
        ramp = isinstance(r, SetpointRamp)
        if r is not None:
            row["setpoint"] = float(r.final if ramp else r)
            if ramp:
                row["rate"] = float(r.rate)
                row["move_time"] = float(r.duration)
        if s is not None:
            if r is not None:
                err = float(s.state(plant.position_state)[-1] - (r.final if ramp else r))
                row["final_error"] = err
                bound = claim.output_bound
                if final is not None and final.get("applies_after_move"):
                    bound = min(bound, final["bound"]) if bound is not None else final["bound"]
                if bound is not None:
                    row["bound"] = bound
                    row["within"] = bool(abs(err) <= bound)
            else:
                row["final_norm"] = float(np.linalg.norm(s.x[-1]))
            row["peak_u"] = float(np.max(np.abs(s.u)))
            row["saturated_fraction"] = float(np.max(s.saturated_fraction))
        row.update(nums)
        row["verdict"] = verdict
        row["detail"] = detail
        rows.append(row)
    return batch, sims, rows, summarize(claim, cert, spec, rows)


def summarize(claim, cert, spec, rows) -> dict:
    """The validation's own verdict, separate from the certificate's."""
    count = {k: sum(r["verdict"] == k for r in rows) for k in ("agrees", "contradicts", "not covered")}
    peaks = [r["peak_u"] for r in rows if "peak_u" in r]
    limit, source = validation_limit(spec)
    if limit is not None:
        pass
    elif cert.input_bound:
        limit, source = cert.input_bound["requested"], "certified input bound (holds on its level set only)"
    else:
        limit, source = None, None
    if claim.kind == "none":
        verdict = "not judged"
    elif count["contradicts"]:
        verdict = "contradicts"
    elif count["agrees"]:
        verdict = "agrees"
    else:
        verdict = "no run covered"
    contradicted = [i for i, r in enumerate(rows) if r["verdict"] == "contradicts"]
    return {"verdict": verdict, "claim": claim.text, "sample_time": claim.sample_time, "runs": len(rows),
            **{k.replace(" ", "_"): v for k, v in count.items()},
            "contradicted_runs": contradicted, "peak_u": max(peaks) if peaks else None,
            "u_limit": None if limit is None else (list(limit) if isinstance(limit, (tuple, list)) else float(limit)),
            "u_limit_source": source, "rel_slack": REL_SLACK, "abs_slack": ABS_SLACK}
