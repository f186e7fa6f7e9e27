"""The LMIs of PDC analysis and synthesis, built once for cvxpy and once for the numpy re-check.

Closed loop of a TS model with PDC gains: x' = sum_i sum_j h_i h_j G_ij x,
G_ij = A_i - B_i K_j (for a polytope with a common gain K, G_i = A_i - B_i K).

Quadratic stability with decay rate alpha (Tanaka and Wang 2001, ch. 3):
V = x^T P x, P > 0, V' <= -2 alpha V. Blocks, in the analysis variable P::

    U_ij = G_ij^T P + P G_ij + 2 alpha P

and in the synthesis variables X = P^-1, M_j = K_j X (congruence by X)::

    U_ij = A_i X + X A_i^T - B_i M_j - M_j^T B_i^T + 2 alpha X

Invariant, attractive ellipsoid for x' = ... + E w, |w_k| <= w_max_k
(Boyd, El Ghaoui, Feron, Balakrishnan, LMIs in System and Control Theory,
SIAM 1994, sec. 6.1.3 and 5.2): V' <= -alpha (V - 1) whenever
sum_k w_k^2 / w_max_k^2 <= 1... is implied, by the S-procedure, by::

    [[G_ij^T P + P G_ij + alpha P,  P E],
     [E^T P,                       -alpha W^-2]]  <= 0,   W = diag(w_max)

(synthesis: [[A_i X + X A_i^T - B_i M_j - M_j^T B_i^T + alpha X, E], [E^T, -alpha W^-2]]).
For a componentwise bound |w_k| <= w_max_k, sum_k w_k^2 / w_max_k^2 <= q,
so W is taken as sqrt(q) diag(w_max). Then {x^T P x <= 1} is invariant and
attracts every trajectory, and an output c x ends within sqrt(c P^-1 c^T).
The relaxation (:mod:`tsfuzzy.lmi.relaxations`) turns the double sum into
finitely many LMIs in either case.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ....exceptions import ParameterError
from ...._lazy import LazyModule
from ....lmi.direct import Slot, VarSpec, bmat_any, solve_direct, sym, transpose
from ....lmi.solvers import solve
from ....lmi.scaling import Scaling, balance
from ...core.congruence import synthesis_congruence_margins
from ...core.problem import Setup
from ...core.verify import check_negative, definiteness_margin, project_psd, rounding_error

if TYPE_CHECKING:
    import cvxpy as cp
else:
    cp = LazyModule("cvxpy")  # imported on first use (import tsfuzzy stays fast)

__all__ = ["Setup", "blocks", "build_problem", "build_center", "user_solution", "recheck"]



def _weight(setup: Setup) -> np.ndarray:
    """``setup.W``, which every setup with a disturbance (``setup.E``) has."""
    if setup.W is None:
        raise ParameterError("an LMI setup with a disturbance matrix E needs its weight W")
    return setup.W


#: the largest batch of blocks (floats) :func:`_all_cores` forms at once (larger ones: one pair at a time,
#: which measured faster there: the batched products then stream through memory several times)
MAX_BATCH = 400_000


def _all_cores(setup: Setup, As, Bs, K, V, Ms, rate):
    """Every core block of :func:`blocks` at once, (r, r_gains, ..., n, n), for numpy values; else None.

    The formula of one block at a time (G_ij^T V + V G_ij + rate V, or
    A_i V - B_i M_j + its transpose + rate V) for every pair in a few large
    products: V a matrix (the re-check, analysis form) or a batch (k, n, n)
    of symmetric matrices (the direct backend's basis values), each product
    one matrix multiplication over the whole batch. None for cvxpy
    expressions, or when the batch would exceed :data:`MAX_BATCH` floats.
    """
    if not isinstance(V, np.ndarray) or V.ndim not in (2, 3):
        return None
    As, Bs, V = np.asarray(As, dtype=float), np.asarray(Bs, dtype=float), np.asarray(V, dtype=float)
    r, n, m = As.shape[0], As.shape[1], Bs.shape[2]
    if setup.analysis:
        if not isinstance(K, np.ndarray):
            return None
        Gall = As[:, None] - Bs[:, None] @ np.asarray(K, dtype=float)[None]  # (r, rK, n, n)
        rK = Gall.shape[1]
        if V.ndim == 2:
            return np.swapaxes(Gall, -1, -2) @ V + V @ Gall + rate * V
        k = V.shape[0]
        if r * rK * k * n * n > MAX_BATCH:
            return None
        Vt = V.transpose(1, 0, 2).reshape(n, k * n)  # [b, (k, c)]
        GtV = (np.swapaxes(Gall, -1, -2).reshape(r * rK * n, n) @ Vt).reshape(r, rK, n, k, n)
        VG = (V.reshape(k * n, n) @ Gall.transpose(2, 0, 1, 3).reshape(n, r * rK * n)).reshape(k, n, r, rK, n)
        return GtV.transpose(0, 1, 3, 2, 4) + VG.transpose(2, 3, 0, 1, 4) + rate * V
    if V.ndim != 3 or not Ms or not all(isinstance(M, np.ndarray) and M.shape[:1] == V.shape[:1] for M in Ms):
        return None
    k, rg = V.shape[0], len(Ms)
    if r * rg * k * n * n > MAX_BATCH:
        return None
    Mst = np.stack([np.asarray(M, dtype=float) for M in Ms])  # (rg, k, m, n)
    Vt = V.transpose(1, 0, 2).reshape(n, k * n)
    AX = (As.reshape(r * n, n) @ Vt).reshape(r, n, k, n).transpose(0, 2, 1, 3)  # (r, k, n, n)
    BM = (Bs.reshape(r * n, m) @ Mst.transpose(2, 0, 1, 3).reshape(m, rg * k * n)).reshape(r, n, rg, k, n)
    AXM = AX[:, None] - BM.transpose(0, 2, 3, 1, 4)  # (r, rg, k, n, n)
    return AXM + np.swapaxes(AXM, -1, -2) + rate * V


def blocks(setup: Setup, As, Bs, K, E, V, Ms, alpha, bmat, G=None):
    """U(i, j) for either cvxpy (V, Ms variables) or numpy (values); V = P (analysis) or X (synthesis).

    ``G[i][j]`` may give the closed-loop matrices directly (cvxpy parameters in a sweep).
    """

    jj = setup.gain_index

    def one(i, j, rate):
        if setup.analysis:
            Gij = G[i][jj(j)] if G is not None else As[i] - Bs[i] @ K[jj(j)]
            return transpose(Gij) @ V + V @ Gij + rate * V
        AX = As[i] @ V - Bs[i] @ Ms[jj(j)]
        return AX + transpose(AX) + rate * V

    core = one
    rate_all = (2 * alpha) if not setup.ellipsoid else alpha
    core_all = _all_cores(setup, As, Bs, K, V, Ms, rate_all) if G is None else None
    if core_all is not None:
        if not setup.ellipsoid:
            sym_all = sym(core_all)
            return lambda i, j: sym_all[i, jj(j)]
        core = lambda i, j, rate: core_all[i, jj(j)]  # noqa: E731  (rate = alpha, as core_all was formed)

    if not setup.ellipsoid:
        return lambda i, j: sym(core(i, j, 2 * alpha))
    Winv2 = np.diag(1.0 / _weight(setup)**2)

    def U(i, j):
        top = core(i, j, alpha)
        cross = (V @ E[i]) if setup.analysis else E[i]
        return sym(bmat([[top, cross], [transpose(cross), -alpha * Winv2]]))

    return U


@dataclass(eq=False)
class Built:
    """An LMI problem ready to solve: cvxpy (``problem``) or direct Clarabel (``direct`` set).

    Either way the decision variables are read through ``.value`` (V, Ms,
    slacks, t, gamma) and alpha is set through ``alpha.value`` before
    :meth:`solve`.
    """

    problem: cp.Problem | None
    V: Any  # a cvxpy Variable or a direct-backend Slot
    Ms: list
    slacks: dict
    t: Any
    gamma: Any
    alpha: Any
    scaled: tuple  # (As~, Bs~, K~, E~)
    scaling: Scaling
    params: dict | None = None
    direct: dict | None = None
    cap: Any = None  # the centering step's gamma <= cap (ellipsoids), settable like alpha

    def solve(self, solver: str = "CLARABEL"):
        """Solve; returns a :class:`~tsfuzzy.lmi.solvers.SolveOutcome`."""
        if self.direct is None:
            if self.problem is None:
                raise ParameterError("a Built problem needs either a cvxpy problem or a direct backend")
            return solve(self.problem, solver)
        d = self.direct
        values, outcome = solve_direct(d["specs"], lambda v: d["psd"](v, float(self.alpha.value)),
                                       d["objective"])
        self.V.value = values["V"]
        for j, M in enumerate(self.Ms):
            M.value = values[f"M{j}"]
        for name, S in self.slacks.items():
            S.value = values[name]
        for slot, name in ((self.t, "t"), (self.gamma, "gamma")):
            if slot is not None:
                slot.value = float(np.asarray(values[name]).ravel()[0])
        return outcome

    def set_rules(self, setup: "Setup") -> None:
        """Give a parametric problem the (scaled) rule data of ``setup``; the scaling stays fixed."""
        d, s = self.scaling.state, self.scaling.input
        As, Bs = self.scaling.rules(setup.As, setup.Bs)
        if self.direct is not None:
            K = None if setup.K is None else setup.K / s[None, :, None] * d[None, None, :]
            self.direct["rules"] = (As, Bs, K)
            return
        if self.params is None:
            raise ParameterError("set_rules needs a parametric problem (build_problem(..., parametric=True))")
        if "G" in self.params:
            if setup.K is None:
                raise ParameterError("a parametric analysis problem needs the gains K of the setup")
            K = setup.K / s[None, :, None] * d[None, None, :]
            for i, row in enumerate(self.params["G"]):
                for j, P in enumerate(row):
                    P.value = As[i] - Bs[i] @ K[j]
        else:
            for i in range(len(As)):
                self.params["A"][i].value = As[i]
                self.params["B"][i].value = Bs[i]


#: analysis ellipsoids: every relaxation matrix C satisfies -C >= REL_MARGIN diag(-C) (+ eps I)
REL_MARGIN = 1e-6


def _diagonal(C):
    """The diagonal part of C (a cvxpy expression, a matrix, or a batch of matrices) as a matrix."""
    eye = np.eye(C.shape[-1])
    return C * eye if isinstance(C, np.ndarray) else cp.multiply(C, eye)


def _gamma_unit(setup, scaling, output) -> float:
    """The unit of gamma in the scaled problem: ||c~||^2 for analysis ellipsoids, else 1.

    gamma = bound^2 (user units) is of the order of ||c~||^2 in the scaled
    coordinates (unit extents), tiny for an output in metres; the solver's
    absolute gap tolerance (1e-8) would then stop it percents away from the
    smallest gamma. The analysis problem states the bound and the cap on
    gamma in this unit (a congruence of [[gamma, c~], [c~^T, V]]).
    """
    if not setup.ellipsoid or not setup.analysis or output is None:
        return 1.0
    c = np.atleast_2d(np.asarray(output, dtype=float)) * scaling.state[None, :]
    unit = float(np.sum(c * c))
    return unit if np.isfinite(unit) and unit > 0 else 1.0


def _bound_parts(V, Ms, d, s, I, bmat, *, output_bound, input_bound, x0, phi, level) -> list:
    """The synthesis bounds as PSD matrices: |c x| <= lam, |u| <= mu on the ellipsoid, x0 (or ||x0|| <= phi) in it.

    |c x| <= lam on {x^T P x <= 1}: [[X, X c^T], [c X, lam^2]] >= 0 (Tanaka
    and Wang 2001, sec. 3.4). On {x^T P x <= L}: |u| <= mu <=> L K X K^T <=
    mu^2 <=> [[X, M^T], [M, mu^2 / L]] >= 0, and x0 in it <=> [[L, x0^T],
    [x0, X]] >= 0. L = 1 for stability designs; for ellipsoid designs L >= 1
    is the level of the invariant set {V <= L} that holds the trajectories
    from x0.
    """
    psd = []
    if output_bound is not None:
        c_out, lam = output_bound
        co = np.atleast_2d(np.asarray(c_out, dtype=float)) * d[None, :]
        Vc = V @ co.T
        psd.append(sym(bmat([[V, Vc], [transpose(Vc), np.eye(co.shape[0]) * float(lam) ** 2]])))
    if input_bound is not None or output_bound is not None:
        L = float(level)
        mu = None if input_bound is None else float(input_bound) / s  # u = s u~ (scalar input scaling)
        if mu is not None:
            for Mj in Ms:
                psd.append(sym(bmat([[V, transpose(Mj)], [Mj, np.diag(mu**2 / L)]])))
        if x0 is not None:
            x0s = (np.asarray(x0, dtype=float) / d).reshape(-1, 1)
            psd.append(sym(bmat([[L * np.eye(1), x0s.T], [x0s, V]])))
        elif phi is not None:
            # ||x0|| <= phi implies ||x0~|| <= phi / min(d); X~ >= that^2 I puts the ball in the ellipsoid
            psd.append(V - (float(phi) / float(np.min(d))) ** 2 * I)
    return psd


def _parts(setup, scaling, rules, E, V, Ms, slacks, t, gamma, alpha, bmat, *, output, input_bound, x0, phi, eps,
           output_bound=None, level=1.0, G=None, cap=None):
    """Every constraint as a matrix that must be PSD, and the objective to minimize; backend-agnostic.

    Quadratic stability: maximize t with V <= rho I, V >= t I, every relaxation
    matrix <= -t I (rho = 1, or larger to fit x0). Ellipsoid: minimize gamma
    >= c V^-1 c^T (analysis) or c X c^T (synthesis), every relaxation matrix
    <= -eps I, and V not flat.

    Ellipsoid with ``cap`` (the centering step): maximize t subject to
    gamma <= cap, every relaxation matrix <= -t I, t I <= V (<= 1e6 I for
    analysis), all in the scaled coordinates. The minimum of gamma is
    typically approached by flat ellipsoids and ever larger gains (V -> its
    lower bound, K -> infinity), a point that fails any honest re-check by a
    hair; with cap = (1 + delta) gamma_min the most interior point of the
    slightly larger set is well-conditioned, and its bound
    sqrt(c P^-1 c^T) <= sqrt(cap).
    """
    n, r = setup.n, setup.r
    d, s = scaling.state, scaling.input
    As, Bs, K = rules
    I = np.eye(n)
    scaled_setup = setup if setup.W is None else replace(setup, W=np.ones_like(setup.W))
    U = blocks(scaled_setup, As, Bs, K, E, V, Ms, alpha, bmat, G=G)
    psd = [S for spec in setup.relaxation.slacks(r) if spec.psd for S in [slacks[spec.name]]]
    conds = setup.relaxation.conditions(U, slacks, r, setup.pairs, setup.max_active, setup.degree,
                                        lambda rows: sym(bmat(rows)))
    if not setup.ellipsoid:
        rho = 1.0
        if x0 is not None:
            x0s = np.asarray(x0, dtype=float) / d
            rho = max(1.0, 4.0 * float(x0s @ x0s))
        elif phi is not None:
            rho = max(1.0, 4.0 * (float(phi) / float(np.min(d))) ** 2)
        psd += [rho * I - V, V - t * I]
        psd += [-C - t * np.eye(C.shape[-1]) for _, C in conds]  # every C is symmetric already
        objective = -t
    else:
        c = np.atleast_2d(np.asarray(output, dtype=float)) * d[None, :]
        # keep the ellipsoid from going flat (its optimum tends to), so that P = X^-1 stays well defined:
        # in the scaled coordinates (unit extents after the trial solve) every semi-axis is >= 1e-4
        if cap is None:
            psd += [V - 1e-8 * I] if not setup.analysis else [V - 1e-9 * I, 1e6 * I - V]
            if setup.analysis:
                # -C >= eps diag(-C) + eps I: a margin relative to C's own diagonal too, i.e. on the
                # diagonally equilibrated matrix, which no diagonal congruence (scaling) changes and which is
                # what the re-check measures; an absolute eps alone is nothing next to entries ~1e3 and
                # leaves the smallest bound on the boundary, failing the re-check by a hair
                psd += [-C + REL_MARGIN * _diagonal(C) - eps * np.eye(C.shape[-1]) for _, C in conds]
            else:
                psd += [-C - eps * np.eye(C.shape[-1]) for _, C in conds]
            objective = gamma
        else:
            psd += [V - t * I] if not setup.analysis else [V - t * I, 1e6 * I - V]
            psd += [-C - t * np.eye(C.shape[-1]) for _, C in conds]
            psd.append((cap * np.eye(1) - gamma * np.eye(1)) * (1.0 / _gamma_unit(setup, scaling, output)))
            objective = -t
        if setup.analysis:
            g = _gamma_unit(setup, scaling, output)  # gamma / g and c~ / sqrt(g): both of order 1
            psd.append(sym(bmat([[gamma * np.eye(1) * (1.0 / g), c / np.sqrt(g)], [c.T / np.sqrt(g), V]])))
            if cap is None:
                objective = gamma * (1.0 / g)
        else:
            cV = c @ V
            psd.append(sym(bmat([[gamma * np.eye(1), cV], [transpose(cV), V]])))
    if not setup.analysis:
        psd += _bound_parts(V, Ms, d, s, I, bmat, output_bound=output_bound, input_bound=input_bound, x0=x0,
                            phi=phi, level=level)
    return psd, objective


def build_problem(setup: Setup, scaling: Scaling, *, output=None, input_bound=None, x0=None,
                  phi=None, eps=1e-6, parametric: bool = False, backend: str = "cvxpy",
                  output_bound=None, level: float = 1.0, centered: bool = False) -> Built:
    """The LMI problem of :func:`_parts` in scaled coordinates, alpha settable before each solve.

    ``backend="cvxpy"`` builds a cvxpy problem (alpha a parameter; with
    ``parametric`` the rule data are parameters too, so a sweep compiles
    once). ``backend="direct"`` compiles for Clarabel directly at each solve
    (:mod:`tsfuzzy.lmi.direct`), skipping cvxpy's compile.

    ``centered`` (ellipsoid problems): the centering step of :func:`_parts`,
    maximize the margin t with gamma <= cap; set ``cap.value`` (and alpha)
    before each solve.
    """
    centered = bool(centered and setup.E is not None)
    n, m, r = setup.n, setup.Bs.shape[2], setup.r
    d, s = scaling.state, scaling.input
    As, Bs = scaling.rules(setup.As, setup.Bs)
    K = None if setup.K is None else setup.K / s[None, :, None] * d[None, None, :]
    # the disturbance is scaled too: w = W w~ with |w~| <= 1, so E~ = Ds^-1 E W and the weight is I
    E = None if setup.E is None else setup.E / d[None, :, None] * _weight(setup)[None, None, :]
    n_gains = setup.n_gains
    size = n + (E.shape[2] if E is not None else 0)
    slack_specs = setup.relaxation.slacks(r)
    opts = dict(output=output, input_bound=input_bound, x0=x0, phi=phi, eps=eps, output_bound=output_bound,
                level=level)
    if backend == "direct":
        # analysis has no gain variables (the gains are data): none is given to the solver
        specs = [VarSpec("V", (n, n), True)] + [VarSpec(f"M{j}", (m, n)) for j in range(0 if setup.analysis
                                                                                         else n_gains)]
        specs += [VarSpec(sp_.name, (size, size), sp_.kind == "sym") for sp_ in slack_specs]
        specs.append(VarSpec("gamma" if setup.ellipsoid else "t", ()))
        if centered:
            specs.append(VarSpec("t", ()))
        state: dict[str, Any] = {"rules": (As, Bs, K)}
        cap: Slot | cp.Parameter | None = Slot(0.0) if centered else None

        def psd(v, alpha):
            Ms_ = [] if setup.analysis else [v[f"M{j}"] for j in range(n_gains)]
            sl = {sp_.name: v[sp_.name] for sp_ in slack_specs}
            mats, _ = _parts(setup, scaling, state["rules"], E, v["V"], Ms_, sl, v.get("t"), v.get("gamma"),
                             alpha, bmat_any, cap=None if cap is None else float(cap.value), **opts)
            return mats

        unit = _gamma_unit(setup, scaling, output)

        def objective(v):
            return (v["gamma"] / unit if setup.ellipsoid and not centered else -v["t"]).reshape(-1)

        state.update(specs=specs, psd=psd, objective=objective)
        built = Built(None, Slot(), [Slot() for _ in range(0 if setup.analysis else n_gains)],
                      {sp_.name: Slot() for sp_ in slack_specs}, Slot() if centered or not setup.ellipsoid else None,
                      Slot() if setup.ellipsoid else None, Slot(0.0), (As, Bs, K, E), scaling, direct=state,
                      cap=cap)
        if parametric:
            built.set_rules(setup)
        return built
    V = cp.Variable((n, n), symmetric=True, name="P" if setup.analysis else "X")
    Ms = [] if setup.analysis else [cp.Variable((m, n), name=f"M{j + 1}") for j in range(n_gains)]
    alpha = cp.Parameter(nonneg=True, name="alpha", value=0.0)
    G = params = None
    if parametric:
        if setup.analysis:
            G = [[cp.Parameter((n, n), name=f"G{i}{j}") for j in range(n_gains)] for i in range(r)]
            params = {"G": G}
        else:
            As = [cp.Parameter((n, n), name=f"A{i}") for i in range(r)]
            Bs = [cp.Parameter((n, m), name=f"B{i}") for i in range(r)]
            params = {"A": As, "B": Bs}
    slacks = {sp_.name: cp.Variable((size, size), symmetric=(sp_.kind == "sym"), name=sp_.name)
              for sp_ in slack_specs}
    t = cp.Variable(name="t") if centered or not setup.ellipsoid else None
    gamma = cp.Variable(name="gamma") if setup.ellipsoid else None
    cap = cp.Parameter(nonneg=True, name="cap", value=1.0) if centered else None
    mats, objective = _parts(setup, scaling, (As, Bs, K), E, V, Ms, slacks, t, gamma, alpha, cp.bmat, G=G, cap=cap,
                             **opts)
    problem = cp.Problem(cp.Minimize(objective), [M >> 0 for M in mats])
    built = Built(problem, V, Ms, slacks, t, gamma, alpha, (As, Bs, K, E), scaling, params=params, cap=cap)
    if parametric:
        built.set_rules(setup)
    return built


def build_center(setup: Setup, scaling: Scaling, alpha: float, tau: float, m_cap: float, *, x0=None, phi=None,
                 input_bound=None, output_bound=None) -> Built:
    """Stability synthesis: the analytic center of the LMIs of :func:`_parts` with the margin t fixed at ``tau``.

    Maximizes sum log det Z over every matrix Z that must be PSD (V <= rho I,
    V >= tau I, every relaxation matrix <= -tau I, the bounds), plus log det
    [[m_cap I, M_j], [M_j^T, m_cap I]] (||M_j|| <= m_cap keeps the set
    bounded), in the scaled coordinates, by cvxpy. The point maximizing t
    lies on the boundary (V's smallest eigenvalue = t, gains ~ 1 / t); with
    tau a fraction of that t the center is as far from every face as the set
    allows, a point whose re-check margin is orders of magnitude larger. It
    proves nothing by itself: :func:`recheck` decides, as for every point.
    """
    n, m, r = setup.n, setup.Bs.shape[2], setup.r
    n_gains = setup.n_gains
    As, Bs = scaling.rules(setup.As, setup.Bs)
    V = cp.Variable((n, n), symmetric=True, name="X")
    Ms = [cp.Variable((m, n), name=f"M{j + 1}") for j in range(n_gains)]
    slacks = {sp_.name: cp.Variable((n, n), symmetric=(sp_.kind == "sym"), name=sp_.name)
              for sp_ in setup.relaxation.slacks(r)}
    mats, _ = _parts(setup, scaling, (As, Bs, None), None, V, Ms, slacks, float(tau), None, float(alpha), cp.bmat,
                     output=None, input_bound=input_bound, x0=x0, phi=phi, eps=0.0, output_bound=output_bound)
    mats += [cp.bmat([[m_cap * np.eye(m), Mj], [transpose(Mj), m_cap * np.eye(n)]]) for Mj in Ms]
    problem = cp.Problem(cp.Maximize(sum(cp.log_det(Z) for Z in mats)))
    return Built(problem, V, Ms, slacks, Slot(float(tau)), None, Slot(float(alpha)), (As, Bs, None, None), scaling)


def user_solution(setup: Setup, built: Built):
    """P (user coordinates), gains K_j (user), slacks (user) from the scaled solution."""
    d, s = built.scaling.state, built.scaling.input
    Vs = np.asarray(built.V.value, dtype=float)
    Vs = (Vs + Vs.T) / 2
    q = 0 if setup.E is None else setup.E.shape[2]
    if setup.analysis:
        P = Vs / d[:, None] / d[None, :]
        T = np.concatenate([1.0 / d, 1.0 / _weight(setup)]) if q else 1.0 / d  # x = D x~, w = W w~
        K = setup.K
        X = None
    else:
        X = Vs * d[:, None] * d[None, :]
        Ms = [np.asarray(M.value, dtype=float) * s[:, None] * d[None, :] for M in built.Ms]
        K = np.array([np.linalg.solve(X.T, Mj.T).T for Mj in Ms])
        P = np.linalg.inv(X)
        P = (P + P.T) / 2
        T = np.concatenate([d, 1.0 / _weight(setup)]) if q else d
    slacks = {k: np.asarray(v.value, dtype=float) * T[:, None] * T[None, :] for k, v in built.slacks.items()}
    return P, X, K, slacks


def recheck(setup: Setup, P, K, slacks, alpha: float, tolerance: float, *, from_synthesis: bool = False,
            congruence: bool = True):
    """Re-check every LMI in numpy, in user coordinates, from (A_i, B_i, K_j, P) directly.

    Synthesis answers are re-checked in the analysis form: with P = X^-1 the
    synthesis matrices are congruent (by diag(P, I)) to the analysis ones, so
    the slacks are mapped by that congruence and the blocks are rebuilt from
    G_ij = A_i - B_i K_j and P alone. PSD slacks are projected onto the PSD
    cone first, so the conditions checked are exactly those the relaxation's
    proof needs. A condition that neither diagonal congruence proves is
    tried once more after the congruence by T = P^-1 per block, i.e. in the
    synthesis coordinates (:mod:`.congruence`: exact for any nonsingular T,
    with its own rounding bound), unless ``congruence`` is False (the search
    tries it last, after its centering steps, whose points have smaller
    gains). Returns (passed, worst_margin, rows).
    """
    q = 0 if setup.E is None else setup.E.shape[2]
    if from_synthesis:
        T = np.block([[P, np.zeros((setup.n, q))], [np.zeros((q, setup.n)), np.eye(q)]]) if q else P
        slacks = {k: T @ v @ T for k, v in slacks.items()}
    slacks = dict(slacks)
    for spec in setup.relaxation.slacks(setup.r):
        if spec.psd:
            slacks[spec.name] = project_psd(slacks[spec.name])
    K_check = np.asarray(K, dtype=float)
    check = replace(setup, K=K_check)
    rel = check.relaxation

    def conditions(As, Bs, K_, E, V, S):
        U = blocks(check, As, Bs, K_, E, V, None, alpha, np.block)
        return rel.conditions(U, S, check.r, check.pairs, check.max_active, check.degree, np.block)

    conds = conditions(check.As, check.Bs, check.K, check.E, P, slacks)
    # Entrywise bounds on the rounding in forming each condition: the same formulas on magnitudes
    # (|G| <= |A| + |B||K|, |P|, |E|), with the slacks' sign both ways, times gamma = 32 (size + 10) eps.
    # U-terms enter every relaxation with nonnegative coefficients, so the larger of the two evaluations
    # is sum |coefficient| |term| entrywise.
    absE = None if check.E is None else np.abs(check.E)
    mags = [np.maximum(np.abs(a), np.abs(b)) for (_, a), (_, b) in zip(
        conditions(np.abs(check.As), -np.abs(check.Bs), np.abs(K_check), absE, np.abs(P),
                   {k: np.abs(v) for k, v in slacks.items()}),
        conditions(np.abs(check.As), -np.abs(check.Bs), np.abs(K_check), absE, np.abs(P),
                   {k: -np.abs(v) for k, v in slacks.items()}))]
    errors = [rounding_error(M) for M in mags]
    # a second, independent diagonal congruence: numpy's balancing of the user's rules
    # (x = D x~, and w = W w~ for the disturbance); either equilibration may prove definiteness
    d = balance(setup.As, setup.Bs).state
    t = np.concatenate([d, setup.W]) if setup.E is not None else d
    ok, worst, rows = check_negative(conds, tolerance, congruence=t, errors=errors)
    if not ok and congruence:  # a third congruence, by T = P^-1: the synthesis coordinates (see .congruence for the proof)
        again = synthesis_congruence_margins(conds, errors, P, q)
        rows = [(label, max(m, float(m2))) for (label, m), m2 in zip(rows, again)]
        worst = min((m for _, m in rows), default=np.inf)
        ok = worst >= tolerance
    pm = definiteness_margin(P, d, rounding_error(P))
    rows = [("P > 0", pm)] + rows
    return ok and pm >= tolerance, min(worst, pm), rows
