"""certify (check given gains) and synthesize (find gains), both re-verified in numpy.

See :mod:`tsfuzzy.certificates.formulation` for the LMIs and
:mod:`tsfuzzy.lmi.relaxations` for the relaxations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import check_finite_array
from ..exceptions import ShapeError
from ..lmi.relaxations import get_relaxation
from ..lmi.scaling import Scaling, balance
from ..lmi.solvers import check_solver
from .certificate import Certificate
from .formulation import Setup, build_problem, recheck, user_solution

__all__ = ["certify", "synthesize", "Design", "refusal"]


@dataclass(frozen=True, eq=False)
class Design:
    """Synthesized gains and their certificate."""

    gains: np.ndarray | None
    certificate: Certificate
    ts: object

    @property
    def verified(self) -> bool:
        return self.certificate.verified


def _output_vector(ts, output):
    n = ts.n_states
    if output is None:
        output = ts.state_names[0]
    if isinstance(output, str):
        if output not in ts.state_names:
            raise ShapeError(f"output {output!r} is not a state; states are {ts.state_names}")
        c = np.zeros(n)
        c[ts.state_names.index(output)] = 1.0
        return output, c
    c = check_finite_array("output", output).reshape(-1)
    if c.shape != (n,):
        raise ShapeError(f"output must be a state name or a vector of shape ({n},), found {c.shape}")
    return "c x", c


def _setup(ts, K, relaxation, degree):
    rel = get_relaxation(relaxation)
    if rel.name == "polya" and int(degree) < 0:
        raise ValueError(f"polya degree must be >= 0, got {degree!r}")
    common = not ts.has_memberships or (K is not None and K.shape[0] == 1)
    pairs = ts.pairs if ts.has_memberships else tuple((i, j) for i in range(ts.n_rules) for j in range(i + 1, ts.n_rules))
    E = W = None
    if ts.E is not None:
        E = ts.E_rules
        q = E.shape[2]
        W = np.sqrt(q) * np.asarray(ts.w_max, dtype=float)
        if np.any(W <= 0):
            raise ShapeError("w_max must be > 0 for an invariant-ellipsoid certificate")
    return Setup(ts.As, ts.Bs, K, common, pairs, ts.max_active if ts.has_memberships else ts.n_rules, rel,
                 int(degree), E, W)


def _check_gains(ts, gains):
    K = check_finite_array("gains", np.asarray(gains, dtype=float))
    if K.ndim == 2:
        K = K[None]
    if K.ndim != 3 or K.shape[1:] != (ts.n_inputs, ts.n_states) or K.shape[0] not in (1, ts.n_rules):
        raise ShapeError(f"gains must have shape ({ts.n_rules}, {ts.n_inputs}, {ts.n_states}) or "
                         f"({ts.n_inputs}, {ts.n_states}), found {np.shape(gains)}")
    if K.shape[0] > 1 and not ts.has_memberships:
        raise ShapeError("this TS model is a polytope without memberships: give one common gain (m, n)")
    return K


def _scope(ts):
    if ts.kind.startswith("friction-bounds"):
        return ("the true plant (LuGre/Stribeck friction as a bounded disturbance and uncertainty, exact), "
                "for trajectories that start with |sigma0 z| <= Fs")
    if ts.kind == "sector" and ts.exact:
        return "the plant, on the region where the sector model is exact"
    if ts.kind == "local":
        return ("the TS model only (a local model approximates the plant; max relative error "
                f"{ts.info.get('approximation_error', float('nan')):.3g}): not a certificate for the plant")
    if ts.exact:
        return "the plant, as represented exactly by the given rules"
    return "the TS model as given (rules, memberships and any disturbance bound)"


def _roa(ts, P):
    if not (ts.exact and ts.region):
        return None, []
    Pinv = np.linalg.inv(P)
    notes, levels = [], []
    for name, (lo, hi) in ts.region.items():
        k = ts.state_names.index(name)
        if not lo < 0 < hi:
            notes.append(f"the region's {name} in [{lo:g}, {hi:g}] does not contain the equilibrium 0")
            return {"level": 0.0, "extents": {}}, notes
        levels.append(min(-lo, hi) ** 2 / Pinv[k, k])
    c = float(min(levels))
    ext = {name: float(np.sqrt(c * Pinv[k, k])) for k, name in enumerate(ts.state_names)}
    return {"level": c, "extents": ext}, notes


def _precheck(ts, K, synthesis):
    """Necessary conditions: each rule's own closed loop (or pair) must be Hurwitz / stabilizable."""
    reasons = []
    diag = ts.diagnose()
    autonomous = all(not np.any(r.B) for r in ts.rules)
    for d in diag:
        if autonomous:
            worst = max(d.eigenvalues, key=lambda e: e.real)
            if worst.real >= -1e-12 * max(1.0, np.linalg.norm(ts.rules[d.index].A)):
                reasons.append(f"vertex {d.index + 1} ({d.label}) of the closed loop is not Hurwitz (eigenvalue "
                               f"{worst:.3g}): no quadratic certificate exists for these gains")
        elif not d.stabilizable:
            modes = "; ".join(str(m) for m in d.uncontrollable)
            reasons.append(
                f"rule {d.index + 1} ({d.label}) has an uncontrollable mode that is not stable ({modes}): no gain "
                "moves it, so V' cannot be negative along it and no quadratic certificate exists for any gains")
    if not synthesis and not reasons:
        for i, rule in enumerate(ts.rules):
            Kj = K[0] if K.shape[0] == 1 else K[i]
            lam = np.linalg.eigvals(rule.A - rule.B @ Kj)
            if np.max(lam.real) >= -1e-12 * max(1.0, np.linalg.norm(rule.A)):
                reasons.append(f"rule {i + 1} ({rule.label}) with its own gain has a closed-loop eigenvalue "
                               f"{lam[np.argmax(lam.real)]:.3g} with real part >= 0: U_ii < 0 is impossible")
    return reasons, tuple(d.summary() for d in diag)


def _model_info(ts):
    return {"kind": ts.kind, "rules": ts.n_rules, "exact": bool(ts.exact), "states": list(ts.state_names),
            "labels": [r.label for r in ts.rules], "max_active": ts.max_active,
            "disturbance": None if ts.E is None else {"E": np.asarray(ts.E).tolist(),
                                                      "w_max": np.asarray(ts.w_max).tolist()},
            "info": {k: v for k, v in ts.info.items() if isinstance(v, (int, float, str, dict, list))}}


def _base(ts, setup, solver, tolerance, diagnosis):
    kind = "invariant-ellipsoid" if setup.ellipsoid else "quadratic-stability"
    return dict(kind=kind, relaxation=setup.relaxation.name, relaxation_reference=setup.relaxation.reference,
                degree=setup.degree, solver=solver, tolerance=tolerance, region=ts.region, scope=_scope(ts),
                state_names=ts.state_names, model=_model_info(ts), diagnosis=diagnosis)


def _refusal(base, reasons, K, why_not_run):
    return Certificate(verified=False, status="not certified", reasons=tuple(reasons), solver_status=why_not_run,
                       solver_group="not run", solve_seconds=0.0, margin=None, verified_margin=None, P=None,
                       gains=None if K is None else K, decay_rate=None, **base)


def refusal(ts, reasons, relaxation: str = "wtg1996", *, degree: int = 1, solver: str = "CLARABEL",
            tolerance: float = 1e-9) -> Certificate:
    """A "not certified" certificate with the given reasons, for when no LMI can be posed (e.g. no gains)."""
    setup = _setup(ts, None, relaxation, degree)
    diagnosis = tuple(d.summary() for d in ts.diagnose())
    return _refusal(_base(ts, setup, check_solver(solver), tolerance, diagnosis), reasons, None,
                    "not run: nothing to check")


def _run(ts, K, *, relaxation, degree, decay_rate, output, input_bound, x0, phi, solver, tolerance, scale,
         alphas, fallback_solver="SCS", backend="cvxpy", output_bound=None):
    if backend not in ("cvxpy", "direct"):
        raise ValueError(f"backend must be 'cvxpy' or 'direct', got {backend!r}")
    solver = check_solver(solver)
    if backend == "direct" and solver != "CLARABEL":
        raise ValueError(f"backend='direct' solves with Clarabel only, got solver={solver!r}")
    synthesis = K is None
    if decay_rate is not None and decay_rate != "max":
        if isinstance(decay_rate, str) or not (np.isfinite(float(decay_rate)) and float(decay_rate) >= 0):
            raise ValueError(f"decay_rate must be >= 0, 'max' or None, got {decay_rate!r}")
    setup = _setup(ts, K, relaxation, degree)
    if input_bound is not None and ts.n_inputs > 1:
        raise ShapeError("input_bound is implemented for one input")
    if x0 is not None:
        x0 = check_finite_array("x0", x0).reshape(-1)
        if x0.shape != (ts.n_states,):
            raise ShapeError(f"x0 must have shape ({ts.n_states},), found {x0.shape}")
    reasons, diagnosis = _precheck(ts, K, synthesis)
    base = _base(ts, setup, solver, tolerance, diagnosis)
    if reasons:
        return _refusal(base, reasons, K, "not run: a necessary condition fails"), None
    scaling = balance(setup.As, setup.Bs, enabled=scale)
    if input_bound is not None:
        scaling = Scaling(scaling.state, np.ones_like(scaling.input))
    name, c = _output_vector(ts, output)
    ob = None
    if output_bound is not None:
        if synthesis is False or setup.ellipsoid:
            raise ValueError("output_bound is a synthesis specification for stability designs")
        if x0 is None and phi is None:
            raise ValueError("output_bound needs x0 or phi: the bound holds on the ellipsoid through them")
        ob_name, ob_c = _output_vector(ts, output_bound[0])
        ob = (ob_c, float(output_bound[1]))
    built = build_problem(setup, scaling, output=c, input_bound=input_bound, x0=x0, phi=phi, backend=backend,
                          output_bound=ob)
    rho = max(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in setup.As) + 1.0  # the rules' time scale
    if setup.ellipsoid and scale:
        # the ellipsoid's size is set by the disturbance, not by A: one trial solve, then a per-state
        # rescaling so that the scaled ellipsoid is of unit size
        for a in ([alphas[len(alphas) // 2]] if alphas is not None else []) + list(np.geomspace(0.05, 2.0, 5) * rho):
            built.alpha.value = float(a)
            built.solve(solver)  # any point will do here: it only sets the scaling
            if built.V.value is not None:
                dv = np.abs(np.diag(built.V.value))
                if np.all(np.isfinite(dv)) and np.all(dv > 0):
                    # per state: the trial ellipsoid's extent becomes 1 in the scaled coordinates
                    kappa = np.sqrt(dv) if not setup.analysis else 1.0 / np.sqrt(dv)
                    kappa = 2.0 ** np.round(np.log2(np.clip(kappa, 2.0**-40, 2.0**40)))
                    scaling = Scaling(scaling.state * kappa, scaling.input)
                    built = build_problem(setup, scaling, output=c, input_bound=input_bound, x0=x0, phi=phi,
                                          backend=backend, output_bound=ob)
                break

    level_now = [1.0]  # the level set of the current problem (ellipsoid designs from x0)
    tally = {}  # solver outcome groups over every attempt, for the reason when nothing verifies

    def attempt(alpha, fallback=True):
        built.alpha.value = float(alpha)
        outcome = built.solve(solver)
        if outcome.group == "inaccurate" and fallback and fallback_solver and fallback_solver.upper() != solver:
            if built.problem is None:  # the direct backend: rebuild in cvxpy for the second solver
                fb = build_problem(setup, scaling, output=c, input_bound=input_bound, x0=x0, phi=phi,
                                   output_bound=ob, level=level_now[0])
                fb.alpha.value = float(alpha)
                outcome = fb.solve(check_solver(fallback_solver))
                built_now = fb
            else:
                outcome = built.solve(check_solver(fallback_solver))
                built_now = built
        else:
            built_now = built
        tally[outcome.group] = tally.get(outcome.group, 0) + 1
        return _read(built_now, outcome, alpha)

    def _read(built, outcome, alpha):
        if not outcome.has_solution or built.V.value is None:
            return outcome, None
        P, X, Kout, slacks = user_solution(setup, built)
        if not np.all(np.isfinite(P)) or not np.all(np.isfinite(Kout)):
            return outcome, None
        passed, worst, rows = recheck(setup, P, Kout, slacks, alpha, tolerance, from_synthesis=synthesis)
        t = None if built.t is None else float(built.t.value)
        return outcome, dict(alpha=float(alpha), P=P, K=Kout, passed=passed, worst=worst, rows=rows, t=t,
                             gamma=None if built.gamma is None else float(built.gamma.value))

    best, last_outcome = None, None
    if setup.ellipsoid:
        # with x0 and an input bound, the bound must hold on an invariant level set {V <= L} that holds x0:
        # L is searched on a grid together with alpha (both enter bilinearly)
        levels = [1.0] if (x0 is None or input_bound is None) else list(np.geomspace(1.0, 1e6, 13))
        n_alpha = 28 if len(levels) == 1 else 12
        grid = alphas if alphas is not None else np.geomspace(1e-4 * rho, 2.0 * rho, n_alpha)
        # the grid is first swept without the second solver (an inaccurate point is skipped); only when
        # no point at all is verified is it swept again with it
        for fallback in (False, True):
            for L in levels:
                if len(levels) > 1:
                    level_now[0] = L
                    built = build_problem(setup, scaling, output=c, input_bound=input_bound, x0=x0, phi=phi,
                                          backend=backend, output_bound=ob, level=L)
                for a in grid:
                    last_outcome, res = attempt(a, fallback)
                    if res and res["passed"]:
                        res["bound"] = float(np.sqrt(c @ np.linalg.solve(res["P"], c)))
                        res["level"] = L
                        if best is None or res["bound"] < best["bound"]:
                            best, best_outcome = res, last_outcome
            if best is not None:
                break
        if best is not None and alphas is None:  # refine around the best grid point
            if len(levels) > 1:
                level_now[0] = best["level"]
                built = build_problem(setup, scaling, output=c, input_bound=input_bound, x0=x0, phi=phi,
                                      backend=backend, output_bound=ob, level=best["level"])
            lo, hi = best["alpha"] / 1.4, best["alpha"] * 1.4
            for a in np.geomspace(lo, hi, 7):
                outcome, res = attempt(a, fallback=False)
                if res and res["passed"]:
                    res["bound"] = float(np.sqrt(c @ np.linalg.solve(res["P"], c)))
                    res["level"] = best["level"]
                    if res["bound"] < best["bound"]:
                        best, best_outcome = res, outcome
    elif decay_rate == "max":
        outcome, res = attempt(0.0)
        last_outcome = outcome
        if res and res["passed"]:
            best, best_outcome = res, outcome
            lo, hi = 0.0, 1.0
            while True:
                o2, r2 = attempt(hi)
                if r2 and r2["passed"]:
                    best, best_outcome, lo = r2, o2, hi
                    hi *= 4.0
                    if hi > 1e8:
                        break
                else:
                    break
            for _ in range(30):
                if hi - lo <= 1e-3 * max(hi, 1e-9):
                    break
                mid = (lo + hi) / 2
                o2, r2 = attempt(mid)
                if r2 and r2["passed"]:
                    best, best_outcome, lo = r2, o2, mid
                else:
                    hi = mid
    else:
        last_outcome, res = attempt(0.0 if decay_rate is None else float(decay_rate))
        if res:
            best, best_outcome = res, last_outcome

    if best is None or not best["passed"]:
        out = last_outcome
        if out.group == "inaccurate":
            status, why = "solver inaccurate", f"the solver's answer is inaccurate ({out.solver_status})"
        elif out.group == "error":
            status, why = "solver error", f"the solver failed ({out.solver_status}: {out.message})"
        else:
            status = "not certified"
            if best is not None and best.get("t") is not None and best["t"] <= 0:
                why = (f"no strictly feasible point: the largest margin the solver found is t = {best['t']:.3g} <= 0 "
                       f"for relaxation {setup.relaxation.name}")
            elif best is not None:
                why = (f"the solver's point fails the independent re-check (worst margin {best['worst']:.3g} "
                       f"< tolerance {tolerance:g})")
            else:
                why = f"the LMIs are infeasible for relaxation {setup.relaxation.name} ({out.solver_status})"
        n_solves = sum(tally.values())
        if n_solves > 1:  # a search (alpha grid, bisection): say what every solve gave, not only the last
            if tally.get("solution") or tally.get("infeasible"):
                status = "not certified"
            why += f"; over {n_solves} solves: " + ", ".join(f"{v} {k}" for k, v in sorted(tally.items()))
        cert = Certificate(verified=False, status=status, reasons=(why,), solver_status=out.solver_status,
                           solver_group=out.group, solve_seconds=out.seconds,
                           margin=None if best is None else best.get("t"),
                           verified_margin=None if best is None else best.get("worst"),
                           P=None if best is None else best["P"], gains=None if best is None else best["K"],
                           decay_rate=None, conditions=() if best is None else tuple(best["rows"]), **base)
        return cert, None

    P, Kf = best["P"], best["K"]
    notes = []
    roa = None
    bounds = None
    if setup.ellipsoid:
        Pinv = np.linalg.inv(P)
        bounds = {"alpha": best["alpha"], "outputs": {name: best["bound"]},
                  "extents": {s: float(np.sqrt(Pinv[k, k])) for k, s in enumerate(ts.state_names)}}
        notes.append("every trajectory enters the ellipsoid x^T P x <= 1 and stays there, for any disturbance "
                     "within its bound; outputs end within the bounds listed")
    else:
        roa, roa_notes = _roa(ts, P)
        notes += roa_notes
        if roa and (x0 is not None or phi is not None):
            level0 = float(x0 @ P @ x0) if x0 is not None else float(phi) ** 2 * float(np.linalg.eigvalsh(P).max())
            if level0 > roa["level"]:
                notes.append(f"the initial states (x^T P x up to {level0:.4g}) reach outside the region-of-attraction "
                             f"estimate (level {roa['level']:.4g}): the input and output bounds from them hold for "
                             "the TS model, and for the plant only while it stays in the region")
    ib = None
    if input_bound is not None:
        Pinv = np.linalg.inv(P)
        if setup.ellipsoid:  # on the invariant set {V <= max(1, V(x0))}
            level = max(1.0, float(x0 @ P @ x0)) if x0 is not None else 1.0
        elif x0 is not None:
            level = float(x0 @ P @ x0)
        else:
            level = float(phi) ** 2 * float(np.linalg.eigvalsh(P).max()) if phi else 1.0
        achieved = float(np.sqrt(level) * max(np.sqrt(np.linalg.eigvalsh(Kj @ Pinv @ Kj.T).max()) for Kj in Kf))
        ib = {"requested": float(input_bound), "achieved": achieved}
        if achieved > float(input_bound) * (1 + 1e-6):
            notes.append(f"the input bound is exceeded: {achieved:.4g} > {input_bound:g}")
    obr = None
    if ob is not None:
        level = float(x0 @ P @ x0) if x0 is not None else float(phi) ** 2 * float(np.linalg.eigvalsh(P).max())
        achieved = float(np.sqrt(level * (ob[0] @ np.linalg.solve(P, ob[0]))))
        obr = {"output": ob_name, "requested": ob[1], "achieved": achieved}
        if achieved > ob[1] * (1 + 1e-6):
            notes.append(f"the output bound is exceeded: {achieved:.4g} > {ob[1]:g}")
    verified = (best["passed"] and (ib is None or ib["achieved"] <= float(input_bound) * (1 + 1e-6))
                and (obr is None or obr["achieved"] <= ob[1] * (1 + 1e-6)))
    if ts.kind == "local":
        notes.append("local TS model: this certificate holds for the TS model, not for the plant")
    cert = Certificate(verified=verified, status="certified" if verified else "not certified",
                       reasons=tuple(notes), solver_status=best_outcome.solver_status,
                       solver_group=best_outcome.group, solve_seconds=best_outcome.seconds, margin=best["t"],
                       verified_margin=best["worst"], P=P, gains=Kf,
                       decay_rate=None if setup.ellipsoid else best["alpha"], region_of_attraction=roa,
                       bounds=bounds, input_bound=ib, output_bound=obr, scaling=scaling.to_dict(),
                       conditions=tuple(best["rows"]),
                       **base)
    return cert, Kf


def certify(ts, gains, relaxation: str = "wtg1996", *, degree: int = 1, decay_rate=None, output=None,
            input_bound=None, solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True,
            alphas=None, backend: str = "cvxpy") -> Certificate:
    """Is there a quadratic Lyapunov function for the PDC closed loop with these gains?

    Solves the LMIs of :mod:`tsfuzzy.certificates.formulation` with the
    relaxation chosen, maximizing the strictness margin, then re-checks every
    LMI in numpy in the user's coordinates; ``verified`` comes only from that
    re-check. A TS model with a disturbance (``ts.E``) gets an
    invariant-ellipsoid certificate with the smallest bound on ``output``.

    Parameters
    ----------
    ts : TSModel
    gains : array_like
        (r, m, n) PDC gains, or (m, n) one common gain (u = -K x).
    relaxation : {"wtg1996", "tanaka1998", "tuan2001", "liu-zhang2003", "polya"}
    degree : int
        Polya degree d (``relaxation="polya"``).
    decay_rate : None, float or "max"
        Require V' <= -2 alpha V, or find the largest alpha (bisection on the GEVP).
    output : str or array, optional
        Ellipsoid certificates: the output c x whose final value is bounded (default: the first state).
    solver : str
        A cvxpy SDP solver (default Clarabel). When it reports an inaccurate
        answer the problem is solved again with SCS, and the certificate names
        the solver whose answer it used; an inaccurate answer is never verified.
    tolerance : float
        Pass mark of the re-check (smallest eigenvalue of each equilibrated LMI).
    scale : bool
        Balance states and inputs before solving (reported in ``cert.scaling``).
    backend : {"cvxpy", "direct"}
        Build the problem with cvxpy (default), or compile it for Clarabel
        directly (:mod:`tsfuzzy.lmi.direct`; much less overhead for small
        LMIs). The numpy re-check is the same either way.

    Returns
    -------
    Certificate

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
    ...                                memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
    >>> tsf.certify(ts, np.zeros((2, 1, 2))).verified
    True
    """
    K = _check_gains(ts, gains)
    cert, _ = _run(ts, K, relaxation=relaxation, degree=degree, decay_rate=decay_rate, output=output,
                   input_bound=input_bound, x0=None, phi=None, solver=solver, tolerance=tolerance, scale=scale,
                   alphas=alphas, backend=backend)
    return cert


def synthesize(ts, relaxation: str = "wtg1996", *, degree: int = 1, decay_rate=None, input_bound=None,
               x0=None, phi=None, output=None, output_bound=None, solver: str = "CLARABEL",
               tolerance: float = 1e-9, scale: bool = True, alphas=None, backend: str = "cvxpy") -> Design:
    """Find PDC gains and their certificate together (X = P^-1, M_j = K_j X).

    A TS model without memberships (a polytope) gets one common gain. With a
    disturbance (``ts.E``) the gain minimizes the certified bound on
    ``output`` over the invariant ellipsoid. ``input_bound`` mu adds
    |u| <= mu: on the ellipsoid {x^T P x <= x0^T P x0} through x0 (or
    ||x0|| <= phi) for stability designs; for disturbance designs on the
    invariant ellipsoid {V <= 1}, or, with ``x0``, on the invariant set
    {V <= L} that holds x0 (L searched with alpha), so |u| <= mu along the
    whole trajectory from x0.

    Parameters are those of :func:`certify`, plus ``input_bound``, ``x0`` and
    ``phi``, and ``output_bound=(output, lam)``: |c x(t)| <= lam for all t >= 0 from x0
    (or ||x0|| <= phi), by [[X, X c^T], [c X, lam^2]] >= 0 on the same ellipsoid.
    Returns a :class:`Design` (gains None when not certified).
    """
    cert, K = _run(ts, None, relaxation=relaxation, degree=degree, decay_rate=decay_rate, output=output,
                   input_bound=input_bound, x0=x0, phi=phi, solver=solver, tolerance=tolerance, scale=scale,
                   alphas=alphas, backend=backend, output_bound=output_bound)
    return Design(gains=K if cert.verified else None, certificate=cert, ts=ts)
