"""Guaranteed-cost PDC: a certified bound on J = int_0^inf (x^T Q x + u^T R u) dt, re-checked in numpy.

For the PDC loop x' = sum_ij h_i h_j (A_i - B_i K_j) x, u = -K(h) x with
K(h) = sum_j h_j K_j, a quadratic V = x^T P x with

    V' + x^T Q x + u^T R u < 0   for every x != 0 and every membership h        (1)

gives, integrating along a trajectory and using V >= 0,
J(x0) <= V(x0) - lim V(x(t)) <= x0^T P x0 (Tanaka and Wang 2001, ch. 9, the
guaranteed-cost / optimal fuzzy control chapter). Since (1) makes
He(P G(h)) < 0, it certifies quadratic stability too.

Analysis (gains given). With sum_k h_k = 1, Q = sum_ij h_i h_j Q and
K(h)^T = sum_ij h_i h_j K_j^T, so by a Schur complement (exact: an
equivalence for each h, R > 0) (1) is sum_ij h_i h_j U_ij < 0 with

    U_ij = [[He(P (A_i - B_i K_j)) + Q,  K_j^T R],
            [R K_j,                      -R     ]]

(the Schur complement of -R is He(P G(h)) + Q + K(h)^T R R^-1 R K(h)). The
cross terms K_i^T R K_j of u^T R u, not symmetric in (i, j), are never
formed: the product sits in the Schur complement, where K(h) enters
linearly. So the only conservatism is that of the relaxation chosen for
sum_ij h_i h_j U_ij < 0 (:mod:`tsfuzzy.lmi.relaxations`: pairs U_ij + U_ji,
slacks of the size of U_ij); with one rule the condition is exactly the
Riccati inequality, whose smallest x0^T P x0 is the LQR cost x0^T P_are x0.

Synthesis. The congruence by diag(X, I), X = P^-1, M_j = K_j X, and a Schur
complement of X Q X = (X L)(L^T X) with Q = L L^T give

    [[He(A_i X - B_i M_j),  X L,  M_j^T R^1/2],
     [L^T X,                -I,   0          ],
     [R^1/2 M_j,            0,    -I         ]]

in the relaxation. For wtg1996, tuan2001 and polya every condition is a
positive combination of these blocks, whose Schur complement is the same
combination of the congruent analysis blocks: exact. For tanaka1998 and
liu-zhang2003 the slacks act on this larger matrix: sufficient, and used
only to find gains. The gains found are then certified by
the analysis LMIs above (a second solve with the gains fixed), so that
every certificate, synthesized or not, is re-checked in one form: the
analysis U_ij in the user's coordinates from (A_i, B_i, K_j, P, Q, R), no
square root and no inverse of the user's data.

Objectives (``objective``): "x0", the bound x0^T P x0 for a given x0
(synthesis: min gamma with [[gamma, x0^T], [x0, X]] >= 0); "trace", trace(P)
(n times the average of x0^T P x0 over x0 uniform on the unit sphere;
synthesis: [[Z, I], [I, X]] >= 0, min trace(Z)); "worst", lambda_max(P), the
bound for the worst x0 with ||x0|| <= 1 (synthesis: [[lam I, I], [I, X]] >= 0).
Each solve is made twice: the optimum f*, then the most interior point
(max t, every LMI <= -t I) with f <= (1 + delta) f*, so that the numpy re-check
passes with a margin; the bound reported is that of the re-checked point.
When the first solve fails, f* is bracketed by centering solves (the
smallest cap with a strictly feasible point, to 5 %), not replaced by the
free point's objective (measured: 8e4 times the LQR cost on a one-rule plant
where it was forced to fail); the certificate's reasons then say so. The
solves use x0 / ||x0|| (x0^T P x0 is homogeneous of degree 2 in x0, so the
minimizing P depends on x0's direction only); x0 with max |x0_k| outside
[1e-100, 1e100] is refused (ParameterError), since its bound would not be a
finite float.

Scope: what is certified is a property of the TS model; for the plant it
holds on trajectories that stay in the model's region (for an exact sector
model, from x0 inside the largest level set of V in the region, which V' < 0
keeps invariant; the certificate says which).

References
----------
K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis: A Linear
Matrix Inequality Approach, Wiley 2001, ch. 9 (optimal fuzzy control,
guaranteed cost). S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, Linear
Matrix Inequalities in System and Control Theory, SIAM 1994, sec. 7.2.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ....lmi.direct import sym
from ...._validation import check_choice, check_finite_array, check_vector
from ....exceptions import ArgumentTypeError, ParameterError, ShapeError
from ....ts.model import TSModel
from ...core.arguments import check_arguments, check_model
from ...core.caveats import caveats
from ...core.certificate import Certificate
from ...core.common import (Design, base_fields, check_gains, necessary_conditions, refusal_certificate,
                     region_of_attraction, setup_for)
from .build import Problem, bound as certified_value, search

__all__ = ["certify_cost", "synthesize_cost", "check_cost", "OBJECTIVES", "REFERENCE"]

#: the objectives of a guaranteed-cost certificate
OBJECTIVES = ("x0", "trace", "worst")
#: a synthesized bound more than this factor above the synthesis LMIs' optimum is stated as possibly loose
LOOSE = 1.1
#: the sizes max |x0_k| accepted (the solve uses x0 / ||x0||; the bound scales as ||x0||^2)
X0_RANGE = (1e-100, 1e100)
REFERENCE = ("K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001, ch. 9 "
             "(guaranteed-cost / optimal fuzzy control)")



def check_cost(ts: TSModel, cost: Any) -> tuple[np.ndarray, np.ndarray]:
    """``cost = (Q, R)``: Q (n, n) symmetric PSD, R (m, m) symmetric PD; else a library exception naming it.

    Raises
    ------
    ArgumentTypeError
        ``cost`` is not a pair.
    ShapeError
        A wrong shape, NaN or inf.
    ParameterError
        Q not symmetric positive semidefinite, R not symmetric positive definite.
    """
    if not isinstance(cost, (tuple, list)) or len(cost) != 2:
        raise ArgumentTypeError(f"cost must be a pair (Q, R) of weight matrices, got {cost!r}")
    n, m = ts.n_states, ts.n_inputs
    out = []
    for name, value, size in (("Q", cost[0], n), ("R", cost[1], m)):
        M = check_finite_array(f"cost {name}", value)
        if M.ndim == 0 and size == 1:
            M = M.reshape(1, 1)
        if M.shape != (size, size):
            raise ShapeError(f"cost {name} must have shape ({size}, {size}) for this model, found {M.shape}")
        if not np.allclose(M, M.T, rtol=1e-12, atol=1e-300):
            raise ParameterError(f"cost {name} must be symmetric, got {M.tolist()}")
        w = np.linalg.eigvalsh(sym(M))
        floor = 1e-12 * max(float(np.abs(w).max()), 1e-300)
        if name == "Q" and w.min() < -floor:
            raise ParameterError(f"cost Q must be positive semidefinite (Q >= 0); its smallest eigenvalue is "
                                 f"{w.min():.4g}: Q = {M.tolist()}")
        if name == "R" and not w.min() > floor:
            raise ParameterError(f"cost R must be positive definite (R > 0); its smallest eigenvalue is "
                                 f"{w.min():.4g}: R = {M.tolist()}")
        out.append(sym(M))
    return out[0], out[1]


def _objective(objective: Any, x0: Any, n: int) -> tuple[str, np.ndarray | None]:
    """The objective and x0: "x0" needs x0; "trace" and "worst" refuse it. Default: "x0" with x0, else "trace"."""
    x = None if x0 is None else check_vector("x0", x0, n)
    if objective is None:
        obj = "x0" if x is not None else "trace"
    else:
        obj = check_choice("objective", objective, OBJECTIVES)
    if obj == "x0" and x is None:
        raise ParameterError("objective='x0' needs x0=: the bound x0^T P x0 is minimized for that initial state")
    if obj != "x0" and x is not None:
        raise ParameterError(f"objective={obj!r} bounds the cost over a set of initial states; x0={x0!r} would "
                             "not be used: give objective='x0' (or leave objective out)")
    if x is not None and not np.any(x):
        raise ParameterError("x0 = 0 has cost 0: give a nonzero initial state")
    if x is not None and not X0_RANGE[0] <= float(np.abs(x).max()) <= X0_RANGE[1]:
        raise ParameterError(f"x0 = {x.tolist()}: its largest entry must be between {X0_RANGE[0]:g} and "
                             f"{X0_RANGE[1]:g} in size, so that the bound x0^T P x0 (of the order of ||x0||^2) is a "
                             "finite float; the bound is homogeneous of degree 2 in x0 (the bound for c x0 is c^2 "
                             "times that for x0, with the same P and gains): certify a scaled x0 and multiply")
    return obj, x


_MEANING = {"x0": "J(x0) = int_0^inf (x^T Q x + u^T R u) dt <= x0^T P x0 = bound",
            "trace": "trace(P) = bound, so the average of J(x0) over x0 uniform on the unit sphere is at most "
                     "bound / n",
            "worst": "lambda_max(P) = bound: J(x0) <= bound ||x0||^2 for every x0"}


def _cost_notes(ts, prob, P, bound, synthesis) -> tuple[list[str], dict | None]:
    """The reasons of a certified bound: what is bounded, from where, and for what (model or plant)."""
    what = "the synthesized PDC gains" if synthesis else "the given PDC gains"
    notes = [f"guaranteed cost for {what}: {_MEANING[prob.objective]} ({bound:.6g}), with V' + x^T Q x + u^T R u "
             f"< 0 for every membership (the analysis LMIs, re-checked in numpy; {REFERENCE})"]
    roa, roa_notes = region_of_attraction(ts, P)
    notes += roa_notes
    if roa:
        if prob.x0 is not None:
            v = float(prob.x0 @ P @ prob.x0)
            inside = v <= roa["level"]
            where = (f"x0 is inside it (x0^T P x0 = {v:.4g}), so the bound holds for the plant from x0" if inside
                     else f"x0 is outside it (x0^T P x0 = {v:.4g}): from x0 the bound holds for the TS model, and "
                          "for the plant only while the trajectory stays in the region")
        else:
            where = "the bound holds for the plant from initial states inside it"
        notes.append(f"the level set x^T P x <= {roa['level']:.4g} lies in the model's region and is invariant "
                     f"(V' < 0): {where}")
    else:
        notes.append("the bound is a property of the TS model; for a plant it holds on trajectories that stay where "
                     "the model represents it (see the scope)")
    return notes, roa


def _run(ts, K, cost, *, x0, objective, relaxation, degree, solver, tolerance, scale) -> Certificate:
    """Validate, check the necessary conditions, search, and build the certificate."""
    ts = check_model(ts)
    synthesis = K is None
    if ts.E is not None:
        raise ParameterError("cost applies to models without a disturbance (ts.E is set): the guaranteed cost "
                             "bounds J for the undisturbed loop; build the model without E")
    if getattr(ts, "is_discrete", False):  # a TSModel with dt set (a control.StateSpace has a dt of its own)
        raise ParameterError("cost is implemented for continuous-time TS models; this model is discrete-time")
    Q, R = check_cost(ts, cost)
    obj, x = _objective(objective, x0, ts.n_states)
    args = check_arguments(ts, synthesis=synthesis, relaxation=relaxation, degree=degree, tolerance=tolerance,
                           solver=solver, scale=scale)
    setup = setup_for(ts, K, args.relaxation, args.degree)
    reasons, diagnosis = necessary_conditions(ts, K, synthesis)
    base = base_fields(ts, setup, args.solver, args.tolerance, diagnosis, family="cost")
    if reasons:
        return refusal_certificate(base, reasons, K, "not run: a necessary condition fails")
    prob = Problem(ts.As, ts.Bs, Q, R, setup, obj, x, args.solver)
    out = search(prob, K, args.tolerance, args.scale)
    found = out["found"]
    if found is None:
        last = out.get("last")
        why = ("no guaranteed-cost certificate: " + (
            f"the solver found no point (last status {out['solver_status']}); not proved infeasible"
            if last is None else "every solved point failed the numpy re-check"
            f" (worst margin {out.get('worst', float('nan')):.3g}, tolerance {args.tolerance:g})"))
        return Certificate(verified=False, status="not certified", reasons=(why,), solver_status=out["solver_status"],
                           solver_group=out["group"], solve_seconds=out["seconds"], margin=None,
                           verified_margin=out.get("worst"), P=None if last is None else last[0],
                           gains=K if last is None else last[1], decay_rate=None,
                           conditions=tuple(out.get("rows", ())), scaling=out["scaling"].to_dict(), **base)
    P, Kc = found["P"], found["K"]
    bound = certified_value(prob, P)
    notes, roa = _cost_notes(ts, prob, P, bound, synthesis)
    best = out.get("synthesis_bound")
    if synthesis and best is not None and bound > LOOSE * best:
        notes.append(f"caveat: the certified bound is {bound / best:.3g} times the synthesis LMIs' own optimum "
                     f"({best:.6g}, not re-checked): the analysis of the gains found resolved no tighter point "
                     "(ill-conditioned near the optimum); the bound is true, but may be loose by up to that factor")
    if found.get("step1_failed") is not None:
        br = found.get("bracket")
        notes.append(f"the solver's minimization of the bound failed for the certified gains ({found['step1_failed']}"
                     "); the bound comes from centering solves whose cap on the objective was lowered until no "
                     "strictly feasible point was left" + ("" if br is None else
                     f" (bracketed to a factor {br[1] / br[0]:.3g})") + ": it is true, and near the LMIs' optimum "
                     "only to that factor and the centering's slack")
    if ts.origin is not None and ts.origin.note:
        notes.append(ts.origin.note)
    cost_rec = {"objective": obj, "x0": None if x is None else x.tolist(), "bound": bound,
                "Q": Q.tolist(), "R": R.tolist(), "meaning": _MEANING[obj], "reference": REFERENCE}
    cert = Certificate(verified=True, status="certified", reasons=tuple(notes), solver_status=out["solver_status"],
                       solver_group=out["group"], solve_seconds=out["seconds"], margin=found["t"],
                       verified_margin=found["worst"], P=P, gains=Kc, decay_rate=None, region_of_attraction=roa,
                       bounds={"cost": cost_rec}, scaling=found["scaling"].to_dict(),
                       conditions=tuple(found["rows"]), evidence=_evidence(ts, prob, found), **base)
    return replace(cert, reasons=cert.reasons + tuple(caveats(ts, cert)))


def _evidence(ts, prob, found: dict):
    """What ``tsfuzzy verify`` needs to rebuild every analysis LMI U_ij: the rules, which fire together, the slacks
    (analysis form, user coordinates) and x0 (:func:`tsfuzzy.certificates.families.cost.file_rows.cost_file_rows`)."""
    from ...core.evidence import Evidence, names_and_units

    return Evidence(lmis="cost", A=np.asarray(prob.As, dtype=float), B=np.asarray(prob.Bs, dtype=float), E=None,
                    w_max=None, pairs=tuple(tuple(p) for p in prob.setup.pairs),
                    max_active=int(prob.setup.max_active),
                    slacks={k: np.asarray(v, dtype=float) for k, v in found["slacks"].items()}, x0=prob.x0,
                    **names_and_units(ts))


def certify_cost(ts: TSModel, gains: ArrayLike, *, cost: tuple[ArrayLike, ArrayLike], x0: ArrayLike | None = None,
                 objective: str | None = None, relaxation: str = "wtg1996", degree: int = 1,
                 solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True) -> Certificate:
    """Certify a bound on J = int (x^T Q x + u^T R u) dt for the PDC closed loop with these gains.

    Parameters
    ----------
    ts : TSModel
        A continuous-time model without disturbance.
    gains : array_like
        (r, m, n) PDC gains or (m, n) one common gain (u = -K x).
    cost : (Q, R)
        Q (n, n) symmetric >= 0, R (m, m) symmetric > 0.
    x0 : array_like, optional
        With ``objective="x0"`` (the default when x0 is given): the bound x0^T P x0 is minimized.
    objective : {"x0", "trace", "worst"}, optional
        What is minimized: x0^T P x0, trace(P) (n times the average over the unit sphere), or
        lambda_max(P) (the worst x0 with ||x0|| <= 1). Default "x0" with x0, else "trace".
    relaxation, degree, solver, tolerance, scale
        As :func:`tsfuzzy.certify`.

    Returns
    -------
    Certificate
        kind "quadratic-stability"; ``bounds["cost"]`` = {"objective", "x0", "bound", "Q", "R",
        "meaning", "reference"} when verified.

    Notes
    -----
    The LMIs and their exactness are in the module notes (:mod:`tsfuzzy.certificates.families.cost.cost`):
    the Schur complement form is exact, the conservatism is the relaxation's.

    References
    ----------
    K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001, ch. 9.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    >>> cert = certify_cost(ts, [[1.0, np.sqrt(3.0)]], cost=(np.eye(2), np.eye(1)), x0=[1.0, 0.0])
    >>> cert.verified, round(cert.bounds["cost"]["bound"], 3)  # the LQR cost: P_are[0, 0] = sqrt(3)
    (True, 1.732)
    """
    K = check_gains(check_model(ts), gains)
    return _run(ts, K, cost, x0=x0, objective=objective, relaxation=relaxation, degree=degree, solver=solver,
                tolerance=tolerance, scale=scale)


def synthesize_cost(ts: TSModel, *, cost: tuple[ArrayLike, ArrayLike], x0: ArrayLike | None = None,
                    objective: str | None = None, relaxation: str = "wtg1996", degree: int = 1,
                    solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True) -> Design:
    """Find PDC gains minimizing a certified bound on J = int (x^T Q x + u^T R u) dt.

    Parameters are those of :func:`certify_cost` (without gains). The gains
    come from the synthesis LMIs in X = P^-1, M_j = K_j X (module notes);
    their certificate is the analysis of those gains, re-checked in numpy.

    Returns
    -------
    Design
        ``gains`` None when not certified; the bound in ``certificate.bounds["cost"]``.

    References
    ----------
    K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001, ch. 9.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    >>> d = synthesize_cost(ts, cost=(np.eye(2), np.eye(1)), x0=[1.0, 0.0])
    >>> d.verified, np.round(d.gains[0], 2).tolist()  # the LQR gain [1, sqrt(3)]
    (True, [[1.0, 1.73]])
    """
    ts = check_model(ts)
    cert = _run(ts, None, cost, x0=x0, objective=objective, relaxation=relaxation, degree=degree, solver=solver,
                tolerance=tolerance, scale=scale)
    return Design(gains=cert.gains if cert.verified else None, certificate=cert, ts=ts)
