"""L2-gain (H-infinity) certificates of the PDC loop, analysis and synthesis, re-checked in numpy.

The TS model with its disturbance, x' = sum_i h_i (A_i x + B_i u + E_i w),
the PDC law u = -sum_j h_j K_j x and a performance output z = C x + D u =
sum_j h_j (C - D K_j) x. With V = x^T P x, P > 0, if for every x, w::

    V' + z^T z / gamma - gamma w^T w < 0                               (*)

then integrating from x(0) = 0 gives ||z||_2 <= gamma ||w||_2 for every
w in L2 (and, at w = 0, V' < 0: quadratic stability). By a Schur complement
(the bounded-real lemma, Boyd et al. 1994, sec. 6.3.2) (*) holds when
sum_ij h_i h_j U_ij < 0 with, per rule pair (G_ij = A_i - B_i K_j)::

    U_ij = [[He(P G_ij),   P E_i,       (C - D K_j)^T],
            [E_i^T P,      -gamma I,    0            ],
            [C - D K_j,    0,           -gamma I     ]]

since sum_ij h_i h_j U_ij is this matrix for the frozen loop (A_h - B_h K_h,
E_h, C - D K_h). Each relaxation of :mod:`tsfuzzy.lmi.relaxations` makes the
double sum a finite set of LMIs (its slacks take the size n + q + p of U_ij).
Synthesis: the congruence diag(X, I, I), X = P^-1, M_j = K_j X, gives::

    [[He(A_i X - B_i M_j), E_i, (C X - D M_j)^T], [*, -gamma I, 0], [*, 0, -gamma I]] < 0

linear in (X, M_j, gamma); analysis is the same with M_j = K_j X (K_j given).
The LMIs are linear in gamma itself, so gamma (not gamma^2) is minimized.

For one rule (an LTI plant) the smallest gamma is the H-infinity norm of the
closed loop (the bounded-real lemma is exact, a theorem of Kalman,
Yakubovich and Popov); for several rules it is an upper bound of the L2 gain
of the TS loop, never below the largest frozen closed loop's norm.

Each solve is done twice in scaled states (x = D x~, u = Su u~: a congruence,
so the scaling never changes what is proved): the smallest gamma* (every LMI
<= -eps I), then the most interior point (max t, every LMI <= -t I, X >= t I)
with gamma <= (1 + delta) gamma*, so that the numpy re-check passes with a
margin (the optimum is on the boundary). Every LMI is then rebuilt in the
user's coordinates in the analysis form above, from (A_i, B_i, E_i, C, D,
K_j, P, gamma, slacks), at the certified gamma (that of the interior point,
slightly above gamma*), and tested with :func:`~tsfuzzy.certificates.core.verify.check_negative`
with a bound of the rounding made in forming it; ``verified`` is set only
when every one passes (the search: :mod:`.build`). A synthesis is
then polished: the gains of the points nearest the pass are certified again
with K fixed (LMIs in P alone, better conditioned), and the smaller certified
gamma is reported. The model's bound w_max is not used: the L2 gain holds for
every square-integrable w. ``certificate.json`` holds the rules, slacks, C, D
and gamma, so that ``tsfuzzy verify`` rebuilds every LMI (:func:`file_rows`).

References
----------
K. Tanaka, H. O. Wang, Fuzzy Control Systems Design and Analysis, Wiley 2001,
ch. on robust and H-infinity (L2-gain) control. X. Liu, Q. Zhang, New
approaches to H-infinity controller designs based on fuzzy observers for T-S
fuzzy systems via LMI, Automatica 39(9), 2003 (the relaxed form). S. Boyd,
L. El Ghaoui, E. Feron, V. Balakrishnan, Linear Matrix Inequalities in System
and Control Theory, SIAM 1994, sec. 6.3.2 (the bounded-real lemma).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from ...core.arguments import check_arguments, check_model
from ...core.caveats import caveats
from ...core.certificate import Certificate
from ...core.common import (Design, base_fields, check_gains, necessary_conditions, refusal_certificate,
                     region_of_attraction, setup_for)
from .build import polish, search, stability_margin
from .lmis import HinfSolution, check_performance, recheck_hinf

__all__ = ["certify_hinf", "synthesize_hinf", "hinf_certificate", "check_performance", "recheck_hinf",
           "HinfSolution"]

#: (the search, and its constants DELTAS, POLISH_POINTS and X_MAX, are in :mod:`.build`)



def _explain(prob: dict) -> str:
    """``explain=True`` on a failed L2-gain certificate: does quadratic stability alone hold (:func:`.build
    .stability_margin`)? The L2-gain certificate has no optional requirement to drop (gamma is minimized, not
    given), so what can bind is stability itself."""

    t, status = stability_margin(prob)
    given = prob["K"] is not None
    what, some = ("these gains", "these gains") if given else ("any PDC gains", "some PDC gains")
    if t is None:
        return (f"explain: the stability-only LMIs (without w and z) gave no point either ({status}): not "
                "diagnosed further")
    if abs(t) <= 1e-7:
        return (f"explain: the stability-only LMIs (without w and z) are marginal (largest margin t = {t:.3g} with "
                "X~ >= t I, trace(X~) = 1): too close to call whether stability or numerics bind")
    if t > 0:
        return (f"explain: quadratic stability alone holds for {some} in this relaxation (the LMIs without w and "
                f"z have margin t = {t:.3g}, not re-checked), so some finite gamma is certifiable in principle: the "
                "failure is numerical (a gamma beyond what X~ <= 1e6 I resolves, or the re-check margin); try "
                "another relaxation, or scale=False / True")
    return (f"explain: stability itself binds: the same relaxation's LMIs without w and z have no strictly "
            f"feasible point (largest margin t = {t:.3g} < 0 with X~ >= t I, trace(X~) = 1; {status}), so no "
            f"quadratic V of this relaxation proves {what} stable, and no gamma is finite; a relaxation with more "
            "slack (tuan2001, liu-zhang2003, polya) may")


def hinf_certificate(ts, gains=None, *, hinf, relaxation: str = "wtg1996", degree: int = 1,
                     solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True, explain: bool = True):
    """Certify given gains (``gains``) or synthesize them (``gains=None``): (Certificate, gains or None).

    See :func:`certify_hinf` for the parameters and the module notes for the LMIs; ``explain`` (a failed
    certificate only) adds the stability-only diagnosis of :func:`_explain` to its reasons.
    """
    C, D = check_performance(ts, hinf)
    args = check_arguments(ts, synthesis=gains is None, relaxation=relaxation, degree=degree, tolerance=tolerance,
                           solver=solver, scale=scale, explain=explain)
    K = None if gains is None else check_gains(ts, gains)
    setup = setup_for(ts, K, args.relaxation, args.degree)
    reasons, diagnosis = necessary_conditions(ts, K, gains is None)
    base = base_fields(ts, setup, args.solver, args.tolerance, diagnosis, family="hinf")
    base["kind"] = "quadratic-stability"  # an L2 gain from x(0) = 0, not an invariant ellipsoid
    if reasons:
        return refusal_certificate(base, reasons, K, "not run: a necessary condition fails"), None
    E = np.asarray(ts.E_rules, dtype=float)
    prob = dict(A=np.asarray(ts.As, float), B=np.asarray(ts.Bs, float), E=E, C=C, D=D, K=K, n=ts.n_states,
                m=ts.n_inputs, r=ts.n_rules, q=E.shape[2], p=C.shape[0], common=setup.common_gain,
                pairs=setup.pairs, max_active=setup.max_active, degree=setup.degree, relaxation=setup.relaxation,
                solver=args.solver, scale=args.scale)

    res = search(prob, args.tolerance)
    if K is None:
        res = polish(prob, res, args.tolerance)
    found = res["found"]
    if found is None:
        last = res.get("last")
        why = (res["why"],) + ((_explain(prob),) if args.explain else ())
        return Certificate(verified=False, status="not certified", reasons=why,
                           solver_status=res["solver_status"], solver_group=res["group"],
                           solve_seconds=res["seconds"], margin=None, verified_margin=res.get("worst"),
                           P=None if last is None else last.P, gains=None if last is None else last.K,
                           decay_rate=None, conditions=tuple(res.get("rows", ())), **base), None
    sol = found["solution"]
    roa, notes = region_of_attraction(ts, sol.P)
    plant_too = ts.origin is not None and ts.origin.covers == "plant"
    where = "for the TS model" + (
        " on the model's region (" + ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in ts.region.items())
        + ")" + (": for the plant it models only while x stays in the region (see the scope)" if plant_too else
                 ": not a statement about a plant (no builder marked the model exact for one)")
        if ts.region else " as given")
    opt = f"the smallest gamma of these LMIs with these gains is {found['gstar']:.6g}"
    if prob["K"] is None:
        gs = found.get("gstar_synthesis", found["gstar"])
        parts = [] if gs is None else [f"the synthesis step's optimum was gamma = {gs:.6g} (with X~ <= 1e6 I and a "
                                       "1e-7 margin: not the infimum over all gains)"]
        opt = "; ".join(parts + ([opt] if "gstar_synthesis" in found else []))
    notes.insert(0, f"certified: ||z||_2 <= {sol.gamma:.6g} ||w||_2 for x(0) = 0 and every square-integrable "
                    f"disturbance w (z = C x + D u, w entering as E_i w; w_max is not used), {where}; {opt} "
                    "(bounded-real lemma, Boyd et al. 1994 sec. 6.3.2)")
    if ts.origin is not None and ts.origin.note:
        notes.append(ts.origin.note)
    base["scaling"] = found["scaling"].to_dict()
    cert = Certificate(verified=True, status="certified", reasons=(), solver_status=res["solver_status"],
                       solver_group=res["group"], solve_seconds=res["seconds"], margin=sol.t,
                       verified_margin=found["worst"], P=sol.P, gains=sol.K, decay_rate=None,
                       region_of_attraction=roa,
                       bounds={"l2_gain": float(sol.gamma), "C": C.tolist(), "D": D.tolist()},
                       conditions=tuple(found["rows"]), evidence=_evidence(ts, prob, sol), **base)
    cert = replace(cert, reasons=tuple(notes) + tuple(caveats(ts, cert)))
    return cert, sol.K


def _evidence(ts, prob: dict, sol: HinfSolution):
    """What a certificate file needs to redo the re-check: the rules, which fire together, the slacks."""
    from ...core.evidence import Evidence, names_and_units

    return Evidence(lmis="hinf", A=np.asarray(prob["A"], dtype=float), B=np.asarray(prob["B"], dtype=float),
                    E=np.asarray(prob["E"], dtype=float), w_max=np.asarray(ts.w_max, dtype=float).reshape(-1),
                    pairs=tuple(tuple(p) for p in prob["pairs"]), max_active=int(prob["max_active"]),
                    slacks={k: np.asarray(v, dtype=float) for k, v in sol.slacks.items()}, **names_and_units(ts))


def certify_hinf(ts, gains: ArrayLike, *, hinf: tuple, relaxation: str = "wtg1996", degree: int = 1,
                 solver: str = "CLARABEL", tolerance: float = 1e-9, scale: bool = True,
                 explain: bool = True) -> Certificate:
    """The smallest certified L2 gain gamma of the PDC loop with these gains: ||z||_2 <= gamma ||w||_2.

    Parameters
    ----------
    ts : TSModel
        With a disturbance input E (``TSModel.from_matrices(..., E=E, w_max=w_max)``); w enters as E_i w.
    gains : array_like
        (r, m, n) PDC gains or (m, n) one common gain (u = -K x).
    hinf : tuple
        ``(C, D)``: the performance output z = C x + D u; C a (p, n) array
        or a state name, D a (p, m) array or None (D = 0).
    relaxation : {"wtg1996", "tanaka1998", "tuan2001", "liu-zhang2003", "polya"}
    degree : int
        Polya degree (``relaxation="polya"``).
    solver, tolerance, scale
        As :func:`tsfuzzy.certify`.
    explain : bool
        The L2-gain certificate has no optional requirement that could be
        dropped to see which binds (gamma is minimized, not given; decay
        rates and bounds are refused), so ``explain=True`` (the default)
        answers the one question left when no certificate comes out: does
        quadratic stability alone hold in this relaxation (the LMIs without
        w and z)? If not, stability binds and no gamma is finite; if so, the
        failure is numerical. The answer is appended to ``reasons``; a
        certified result is unchanged. ``explain=False`` skips that solve.

    Returns
    -------
    Certificate
        ``kind="quadratic-stability"``, ``bounds["l2_gain"]`` the certified
        gamma (the LMIs are re-checked at it), ``bounds["C"]``, ``bounds["D"]``.

    Notes
    -----
    The bounded-real lemma per relaxation pair (module notes); gamma is
    minimized, then the most interior point with gamma <= (1 + delta) gamma*
    is certified, delta from 1e-5 up (the first that passes the numpy
    re-check with 10x its tolerance).

    References
    ----------
    Tanaka and Wang 2001 (ch. on H-infinity control); Liu and Zhang,
    Automatica 39(9), 2003; Boyd et al. 1994, sec. 6.3.2.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[-1.0]]], [[[1.0]]], E=[[1.0]], w_max=1.0)
    >>> cert = tsf.certify(ts, [[1.0]], hinf=("x1", None))   # z = x, closed loop 1 / (s + 2)
    >>> round(cert.bounds["l2_gain"], 3)
    0.5
    """
    cert, _ = hinf_certificate(check_model(ts), gains, hinf=hinf, relaxation=relaxation, degree=degree,
                               solver=solver, tolerance=tolerance, scale=scale, explain=explain)
    return cert


def synthesize_hinf(ts, *, hinf: tuple, relaxation: str = "wtg1996", degree: int = 1, solver: str = "CLARABEL",
                    tolerance: float = 1e-9, scale: bool = True, explain: bool = True) -> Design:
    """PDC gains minimizing the certified L2 gain from w to z = C x + D u (X = P^-1, M_j = K_j X).

    Parameters are those of :func:`certify_hinf` (without ``gains``;
    ``explain`` likewise: when no gains are certified, whether quadratic
    stabilization alone is feasible in the relaxation says whether stability
    or numerics bind). With
    D = 0 the infimum may be approached only by unbounded gains (cheap
    control); penalize the input in z (a nonzero D) for a design.

    Returns
    -------
    Design
        Gains None when not certified; ``design.certificate.bounds["l2_gain"]``.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[-1.0]]], [[[1.0]]], E=[[1.0]], w_max=1.0)
    >>> design = tsf.synthesize(ts, hinf=([[1.0], [0.0]], [[0.0], [1.0]]))   # z = (x, u): min over K of
    >>> design.verified, round(design.certificate.bounds["l2_gain"], 3)   # sqrt(1 + K^2) / (1 + K), K = 1
    (True, 0.707)
    """
    cert, K = hinf_certificate(check_model(ts), None, hinf=hinf, relaxation=relaxation, degree=degree, solver=solver,
                               tolerance=tolerance, scale=scale, explain=explain)
    return Design(gains=K if cert.verified else None, certificate=cert, ts=ts)
