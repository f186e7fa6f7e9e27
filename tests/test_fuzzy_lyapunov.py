"""Fuzzy (non-quadratic) Lyapunov certificates: lyapunov="fuzzy", membership_rate=phi (issue 10, item 3).

Expected results come from outside the code under test:

- Tanaka, Hori & Wang 2003 (IEEE TFS 11(4)) two-rule example A1 = [[-5, -4], [-1, -2]],
  A2 = [[-2, -4], [20, -2]]: no common quadratic P exists. Shown here by an elementary
  argument (a common P for A1, A2 is one for A2^-1 too, so A1 + mu A2^-1 is Hurwitz for every
  mu > 0; a negative real eigenvalue -mu of A1 A2 makes it singular; this is one half of the
  Shorten-Narendra condition), and by a second solver (SCS through cvxpy: the best margin with
  P >= I is negative).
- The four-rule example of Rhee & Won 2006 (FSS 157) as quoted in the brief (A1 = [[-5, -4],
  [-1, a]], ..., A4 = [[-2, -4], [b, -2]]): at (a, b) = (-5, 100), A1 A2 has negative real
  eigenvalues, so no common quadratic P exists (same argument), and SCS agrees.
- Published maximal phi: the stored corpus (pages, docs and code searched for both examples,
  for "Tanaka Hori Wang 2003", "Mozelli Palhares Avellar 2009", "Rhee Won") holds neither the
  papers' tables nor the example matrices of Rhee & Won, so no published phi is reproduced
  here, and the Rhee & Won matrices are taken from the brief unverified. What is checked is
  what can be checked independently: the quadratic infeasibility, and that every certificate
  issued satisfies its own inequalities re-derived here and behaves in simulation.
- One rule: certified iff the closed loop is Hurwitz (numpy eigenvalues).

Soundness of every verified certificate: the inequality Q(h) < 0 is rebuilt in this file from
the certificate's P_k, R, M, N, phi and gains, at every h of a simplex grid (not through the
library's relaxation), P_k > 0, P_k + R >= 0, P_hi >= P_k; and the TS closed loop is integrated
(solve_ivp, rtol 1e-10) from the boundary of the certified ellipsoid: V(x(t)) decreases and
|dh_k/dt| along the trajectory stays within phi_k.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tsfuzzy as tsf
from tsfuzzy.exceptions import ParameterError

A1_THW = [[-5.0, -4.0], [-1.0, -2.0]]
A2_THW = [[-2.0, -4.0], [20.0, -2.0]]
REGION2 = {"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)}


def h2(x):
    s = np.sin(x[..., 0])
    return np.stack([(1 + s) / 2, (1 - s) / 2], -1)


def h4(x):
    w1, w2 = (1 + np.sin(x[..., 0])) / 2, (1 + np.sin(x[..., 1])) / 2
    return np.stack([w1 * w2, w1 * (1 - w2), (1 - w1) * w2, (1 - w1) * (1 - w2)], -1)


def rhee_won(a, b):
    return [np.array(M, dtype=float) for M in ([[-5, -4], [-1, a]], [[-4, -4], [(3 * b - 2) / 5, (3 * a - 4) / 5]],
                                                [[-3, -4], [(2 * b - 3) / 5, (2 * a - 6) / 5]], [[-2, -4], [b, -2]])]


def thw_model(B=None):
    return tsf.TSModel.from_matrices([A1_THW, A2_THW], np.zeros((2, 1)) if B is None else B, memberships=h2,
                                     region=REGION2)


def three_state_model():
    """The THW pair as an autonomous (x1, x2) block, x3 unstable, driven by x1 and actuated: quadratic PDC
    synthesis is impossible (X11 of any X = P^-1 would be a common quadratic P for the THW pair)."""
    As = []
    for T in (A1_THW, A2_THW):
        A = np.zeros((3, 3))
        A[:2, :2] = T
        A[2, 0], A[2, 2] = 1.0, 1.0
        As.append(A)
    return tsf.TSModel.from_matrices(As, [[0.0], [0.0], [1.0]], memberships=h2,
                                     region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0), "x3": (-1.0, 1.0)})


# --- independent facts ---------------------------------------------------------------------------------
def no_common_quadratic_by_eigenvalues(A1, A2) -> bool:
    """True when A1 A2 has a negative real eigenvalue: then no common quadratic Lyapunov P exists."""
    lam = np.linalg.eigvals(np.asarray(A1) @ np.asarray(A2))
    return bool(np.any((np.abs(lam.imag) < 1e-9) & (lam.real < 0)))


def scs_quadratic_margin(As) -> float:
    """max t with A_i^T P + P A_i <= -t I, I <= P <= 1e3 I, by SCS (a second solver)."""
    import cvxpy as cp

    n = np.shape(As[0])[0]
    P, t = cp.Variable((n, n), symmetric=True), cp.Variable()
    cons = [np.asarray(A).T @ P + P @ np.asarray(A) << -t * np.eye(n) for A in As]
    problem = cp.Problem(cp.Maximize(t), cons + [P >> np.eye(n), P << 1e3 * np.eye(n)])
    problem.solve(solver="SCS", eps=1e-8)
    return float(t.value)


def admissible_rates(phi, count: int = 40) -> np.ndarray:
    """Rate vectors v with |v_k| <= phi_k and sum_k v_k = 0: vertices found by scipy's linprog on random
    objectives (independent of the library's enumeration), and random convex mixtures of them."""
    from scipy.optimize import linprog

    phi = np.asarray(phi, dtype=float)
    r = phi.shape[0]
    rng = np.random.default_rng(3)
    found = []
    for _ in range(count):
        res = linprog(rng.standard_normal(r), A_eq=np.ones((1, r)), b_eq=[0.0],
                      bounds=list(zip(-phi, phi)), method="highs")
        found.append(res.x)
    V = np.unique(np.round(np.array(found), 12), axis=0)
    mixes = rng.dirichlet(np.ones(len(V)), size=5) @ V
    return np.concatenate([V, mixes])


def own_recheck(ts, cert, grid: int = 12) -> None:
    """Rebuild V' <= xi^T Q(h, hdot) xi at every h of a simplex grid from the certificate's matrices, in numpy:
    with the slack form's bound sum_k phi_k (P_k + R), or (the vertex form) at admissible rates hdot
    (:func:`admissible_rates`), sum_k hdot_k P_k."""
    fl = cert.bounds["fuzzy_lyapunov"]
    P, R = np.array(fl["P_k"]), np.array(fl["R"])
    M, N, phi = np.array(fl["M"]), np.array(fl["N"]), np.array(fl["membership_rate"])
    K = np.asarray(cert.gains, dtype=float)
    A, B = np.asarray(ts.As, dtype=float), np.asarray(ts.Bs, dtype=float)
    r = P.shape[0]
    for Pk in P:
        assert np.linalg.eigvalsh(Pk).min() > 0
    if fl.get("rate_term", "slack") == "slack":
        for Pk in P:
            assert np.linalg.eigvalsh(Pk + R).min() >= 0
        rate_mats = [sum(phi[k] * (P[k] + R) for k in range(r))]
    else:
        rate_mats = [np.einsum("k,kab->ab", v, P) for v in admissible_rates(phi)]
    Phi = np.asarray(cert.P, dtype=float)
    for Pk in P:
        assert np.linalg.eigvalsh(Phi - Pk).min() >= 0
    worst = -np.inf
    for idx in itertools.product(range(grid + 1), repeat=r):
        if sum(idx) != grid:
            continue
        h = np.array(idx, dtype=float) / grid
        Kh = K[0] if K.shape[0] == 1 else np.einsum("j,jmn->mn", h, K)
        G = np.einsum("i,iab->ab", h, A) - np.einsum("i,iab->ab", h, B) @ Kh
        Ph = np.einsum("k,kab->ab", h, P)
        for S in rate_mats:
            Q = np.block([[S - M @ G - G.T @ M.T, Ph + M - G.T @ N.T], [(Ph + M - G.T @ N.T).T, N + N.T]])
            worst = max(worst, np.linalg.eigvalsh((Q + Q.T) / 2).max())
    assert worst < 0, f"Q(h) has eigenvalue {worst} >= 0 on the simplex grid"


def closed_loop(ts, K):
    def f(t, x):
        h = ts.memberships(x)
        Kh = K[0] if K.shape[0] == 1 else np.einsum("j,jmn->mn", h, K)
        return ts.dynamics(x, -Kh @ x)
    return f


def rate_along(ts, K, X):
    """dh/dt along the rows of X, by central differences of h (this file's own)."""
    f = closed_loop(ts, K)
    out = []
    for x in X:
        xdot = f(0.0, x)
        eps = 1e-7 * max(np.linalg.norm(xdot), 1e-12)
        out.append((ts.memberships(x + eps * xdot / np.linalg.norm(xdot)) - ts.memberships(
            x - eps * xdot / np.linalg.norm(xdot))) / (2 * eps) * np.linalg.norm(xdot))
    return np.abs(np.array(out))


def simulate_and_check(ts, cert, directions: int = 6, T: float = 4.0) -> None:
    fl = cert.bounds["fuzzy_lyapunov"]
    P, phi, c = np.array(fl["P_k"]), np.array(fl["membership_rate"]), fl["level"]
    K = np.asarray(cert.gains, dtype=float)
    Phi = np.asarray(cert.P, dtype=float)
    n = Phi.shape[0]
    rng = np.random.default_rng(7)
    for _ in range(directions):
        u = rng.standard_normal(n)
        x0 = 0.999 * u * np.sqrt(c / (u @ Phi @ u))  # on the certified ellipsoid x^T P_hi x = c
        sol = solve_ivp(closed_loop(ts, K), (0.0, T), x0, method="DOP853", rtol=1e-10, atol=1e-13,
                        dense_output=True)
        assert sol.success
        ts_grid = np.linspace(0.0, T, 400)
        X = sol.sol(ts_grid).T
        V = np.einsum("nk,kab,na,nb->n", ts.memberships(X), P, X, X)
        assert V[0] <= c
        assert np.all(np.diff(V) <= 1e-9 * V[0]), "V(x(t)) increased along the TS closed loop"
        assert V[-1] < V[0]
        rates = rate_along(ts, K, X[V > 1e-14 * V[0]])
        assert np.all(rates <= phi[None, :] * (1 + 1e-6)), f"|dh/dt| {rates.max(axis=0)} exceeds phi {phi}"


# --- Tanaka, Hori & Wang 2003 ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def thw_certificate():
    return tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)


def test_thw_has_no_common_quadratic_p():
    assert no_common_quadratic_by_eigenvalues(A1_THW, A2_THW)
    assert scs_quadratic_margin([A1_THW, A2_THW]) < -0.1
    cert = tsf.certify(thw_model(), np.zeros((1, 2)))
    assert not cert.verified


@pytest.mark.parametrize("phi", [0.1, [0.3, 0.6]])
def test_thw_fuzzy_certificate_exists_for_small_phi(phi):
    cert = tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=phi)
    assert cert.verified and cert.kind == "fuzzy-lyapunov"
    own_recheck(thw_model(), cert)


def test_thw_certificate_is_sound_and_says_what_it_assumes(thw_certificate):
    cert, ts = thw_certificate, thw_model()
    assert cert.verified
    own_recheck(ts, cert)
    simulate_and_check(ts, cert)
    assert "assumes |dh_k/dt| <= phi_k" in cert.scope and "a sample, not a proof" in cert.scope
    assert "sampled max" in cert.scope
    # the inner ellipsoid {x^T P_hi x <= c} lies in the region (its extents, from P_hi independently)
    c, Pinv = cert.region_of_attraction["level"], np.linalg.inv(cert.P)
    assert np.all(np.sqrt(c * np.diag(Pinv)) <= 1.0)
    # and every ellipsoid {x^T P_k x <= c} (Omega_c is in their union) too
    for Pk in np.array(cert.bounds["fuzzy_lyapunov"]["P_k"]):
        assert np.all(np.sqrt(c * np.diag(np.linalg.inv(Pk))) <= 1.0 + 1e-12)


def test_level_shrinks_until_the_sampled_rate_fits():
    """dh_1/dt = cos(x1) x1' / 2: on the largest level that fits the region the rate exceeds 0.1, so c shrinks."""
    cert = tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.1)
    fl = cert.bounds["fuzzy_lyapunov"]
    assert cert.verified and fl["level"] < fl["region_level"]
    assert max(fl["sampled_max_rate"]) <= 0.1
    assert any("shrunk" in s for s in cert.reasons)
    simulate_and_check(thw_model(), cert, directions=3)


def test_no_level_fits_a_discontinuous_like_membership():
    """h_1 = (1 + tanh(x1 / 1e-9)) / 2: |dh/dt| near x1 = 0 is ~1e9 |x1'|, so no level keeps it below phi."""
    def steep(x):
        s = np.tanh(x[..., 0] / 1e-9)
        return np.stack([(1 + s) / 2, (1 - s) / 2], -1)

    ts = tsf.TSModel.from_matrices([A1_THW, A2_THW], np.zeros((2, 1)), memberships=steep, region=REGION2)
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)
    assert not cert.verified
    why = cert.reasons[0]
    assert "rate assumption fails" in why and "dh_" in why and "x1 = " in why and "phi_" in why


def test_max_rate_is_bracketed(thw_certificate):
    cert = tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate="max")
    assert cert.verified
    phi_max = cert.bounds["fuzzy_lyapunov"]["phi_max"]
    assert phi_max >= 0.5  # 0.5 certifies (the fixture)
    own_recheck(thw_model(), cert)
    above = tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=phi_max * 1.05)
    assert not above.verified
    assert any("largest uniform phi" in s for s in cert.reasons)


def test_change_of_units_keeps_the_verdict():
    """x2 in thousandths: A' = D A D^-1, h'(x') = h(D^-1 x'), region scaled; the same verdicts."""
    D = np.diag([1.0, 1000.0])
    As = [D @ np.array(A) @ np.linalg.inv(D) for A in (A1_THW, A2_THW)]
    ts = tsf.TSModel.from_matrices(As, np.zeros((2, 1)), memberships=lambda x: h2(x / np.array([1.0, 1000.0])),
                                   region={"x1": (-1.0, 1.0), "x2": (-1000.0, 1000.0)})
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)
    assert cert.verified
    own_recheck(ts, cert)
    assert not tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=20.0).verified
    assert not tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=20.0).verified


# --- Rhee & Won 2006 (four rules) ---------------------------------------------------------------------
def test_rhee_won_point_where_only_the_fuzzy_function_certifies():
    As = rhee_won(-5.0, 100.0)
    assert no_common_quadratic_by_eigenvalues(As[0], As[1])
    assert scs_quadratic_margin(As) < -0.1
    ts = tsf.TSModel.from_matrices(As, np.zeros((2, 1)), memberships=h4, region=REGION2)
    assert not tsf.certify(ts, np.zeros((1, 2)), explain=False).verified
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.1)
    assert cert.verified
    own_recheck(ts, cert, grid=6)
    simulate_and_check(ts, cert, directions=3)


# --- one rule: fuzzy = quadratic = Hurwitz --------------------------------------------------------------
@pytest.mark.parametrize("K, hurwitz", [([[3.0, 1.0]], True), ([[-3.0, 0.0]], False)])
def test_one_rule_is_certified_iff_hurwitz(K, hurwitz):
    A, B = np.array([[0.0, 1.0], [2.0, -1.0]]), np.array([[0.0], [1.0]])
    # by hand: K = [3, 1] gives s^2 + 2 s + 1 (double root -1); K = [-3, 0] gives s^2 + s - 5 (a root > 0)
    assert (np.linalg.eigvals(A - B @ np.array(K)).real.max() < 0) == hurwitz
    ts = tsf.TSModel.from_matrices([A], B, memberships=lambda x: np.ones(x.shape[:-1] + (1,)), region=REGION2)
    cert = tsf.certify(ts, K, lyapunov="fuzzy", membership_rate=1.0)
    assert cert.verified == hurwitz
    if hurwitz:
        own_recheck(ts, cert)
        assert cert.bounds["fuzzy_lyapunov"]["sampled_max_rate"] == [0.0]


# --- synthesis -------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def three_state_design():
    return tsf.synthesize(three_state_model(), lyapunov="fuzzy", membership_rate=0.5)


def test_synthesis_where_quadratic_synthesis_is_impossible(three_state_design):
    ts = three_state_model()
    # independent: the (x1, x2) block is the THW pair, which has no common quadratic P (see above), and
    # X11 of X = P^-1 would be one (T_i X11 + X11 T_i^T is the upper-left block of He(G_ij X))
    assert no_common_quadratic_by_eigenvalues(A1_THW, A2_THW)
    assert not tsf.synthesize(ts, explain=False).verified
    design = three_state_design
    assert design.verified and design.gains is not None
    own_recheck(ts, design.certificate)
    simulate_and_check(ts, design.certificate, directions=3)
    again = tsf.certify(ts, design.gains, lyapunov="fuzzy", membership_rate=0.5)  # the analysis path
    assert again.verified
    own_recheck(ts, again)


def test_synthesis_max_rate():
    design = tsf.synthesize(three_state_model(), lyapunov="fuzzy", membership_rate="max")
    assert design.verified
    fl = design.certificate.bounds["fuzzy_lyapunov"]
    assert fl["phi_max"] >= 0.5  # 0.5 is feasible (the fixture's design)
    own_recheck(three_state_model(), design.certificate)


# --- refusals ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("phi, words", [(0.0, "> 0"), (-1.0, "> 0"), (float("nan"), "finite"),
                                        ([0.1, 0.2, 0.3], "2 rules"), (True, "boolean"), ("fast", "max"),
                                        (None, "needs membership_rate"), ([True, True], "numeric"),
                                        ({"phi": 1}, "premise structure")])
def test_bad_membership_rate_is_refused(phi, words):
    with pytest.raises(ParameterError, match=words):
        tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=phi)


def test_refused_models_and_options():
    poly = tsf.TSModel.from_matrices([A1_THW, A2_THW], np.zeros((2, 1)))
    with pytest.raises(ParameterError, match="polytope"):
        tsf.certify(poly, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)
    disc = tsf.TSModel.from_matrices([np.eye(2) * 0.5, np.eye(2) * 0.4], np.zeros((2, 1)), memberships=h2,
                                     region=REGION2, dt=0.1)
    with pytest.raises(ParameterError, match="discrete-time"):
        tsf.certify(disc, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)
    no_region = tsf.TSModel.from_matrices([A1_THW, A2_THW], np.zeros((2, 1)), memberships=h2)
    with pytest.raises(ParameterError, match="region"):
        tsf.certify(no_region, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)
    with pytest.raises(ParameterError, match="quadratic"):
        tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="sos", membership_rate=0.5)
    with pytest.raises(ParameterError, match="applies to lyapunov='fuzzy' only"):
        tsf.certify(thw_model(), np.zeros((1, 2)), membership_rate=0.5)
    with pytest.raises(ParameterError, match="decay_rate"):
        tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5, decay_rate=0.1)
    with pytest.raises(ParameterError, match="relaxation"):
        tsf.synthesize(thw_model(), "tanaka1998", lyapunov="fuzzy", membership_rate=0.5)


def test_quadratic_default_is_unchanged():
    ts = thw_model(B=[[1.0], [0.0]])
    a = tsf.certify(ts, [[1.0, 0.0]])
    b = tsf.certify(ts, [[1.0, 0.0]], lyapunov="quadratic")
    assert a.kind == b.kind == "quadratic-stability" and a.verified == b.verified


def test_certificate_file_round_trip(thw_certificate, tmp_path):
    import json

    path = thw_certificate.write_json(tmp_path / "certificate.json")  # validated against the schema
    doc = json.loads(path.read_text())
    assert doc["kind"] == "fuzzy-lyapunov" and doc["bounds"]["fuzzy_lyapunov"]["membership_rate"] == [0.5, 0.5]
    back = tsf.Certificate.from_json(str(path))
    assert back.verified and back.kind == "fuzzy-lyapunov"
    assert "a sample, not a proof" in back.scope
    md = back.to_markdown()
    assert "conditionally certified: assuming |dh_k/dt| <= phi_k on Omega_c (sampled at" in md
    assert "not proved" in md


# --- regressions of an adversarial read (/tmp/advF) -------------------------------------------------------
def test_claim_is_conditional_and_scope_assumes_continuity(thw_certificate):
    cert = thw_certificate
    n = cert.bounds["fuzzy_lyapunov"]["sample_points"]
    assert cert.reasons[0].startswith(f"conditionally certified: assuming |dh_k/dt| <= phi_k on Omega_c (sampled "
                                      f"at {n} points, not proved)")
    assert "continuous and piecewise C1" in cert.scope


def test_a_disturbance_is_refused():
    """With E w, |w| <= 5, the loop started at 0 is pushed away (simulated here), so 'tends to 0' is false."""
    E = np.array([[1.0], [0.0]])
    ts = tsf.TSModel.from_matrices([A1_THW, A2_THW], np.zeros((2, 1)), memberships=h2, region=REGION2, E=E,
                                   w_max=5.0)
    sol = solve_ivp(lambda t, x: ts.dynamics(x, np.zeros(1)) + E[:, 0] * 5.0, (0.0, 5.0), np.zeros(2), rtol=1e-9)
    assert np.linalg.norm(sol.y[:, -1]) > 0.1
    with pytest.raises(ParameterError, match="no disturbance form"):
        tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)


# two Hurwitz rules whose switching on the sectors cut by two lines through 0 is unstable (simulated below)
A1_SW = [[-0.5, 1.0], [-5.0, -0.5]]
A2_SW = [[-0.5, 5.0], [-1.0, -0.5]]


def cone_model(alpha_deg, beta_deg, width):
    """h_1 = (1 + s) / 2, s = sign-like (tanh(./width), or a jump for width 0) of the sides of the two lines."""
    na = np.array([-np.sin(np.deg2rad(alpha_deg)), np.cos(np.deg2rad(alpha_deg))])
    nb = np.array([-np.sin(np.deg2rad(beta_deg)), np.cos(np.deg2rad(beta_deg))])

    def h(x):
        x = np.asarray(x, dtype=float)
        r = np.linalg.norm(x, axis=-1)
        safe = np.where(r > 0, r, 1.0)
        sa, sb = (x @ na) / safe, (x @ nb) / safe
        s = np.sign(sa) * np.sign(sb) if width == 0 else np.tanh(sa / width) * np.tanh(sb / width)
        return np.stack([(1 + s) / 2, (1 - s) / 2], -1)

    return tsf.TSModel.from_matrices([A1_SW, A2_SW], np.zeros((2, 1)), memberships=h, region=REGION2)


@pytest.mark.parametrize("alpha, beta, width", [(15.25, 105.25, 0.0), (15.37, 105.11, 1e-4)])
def test_memberships_switching_between_the_sample_rays_are_not_certified(alpha, beta, width):
    ts = cone_model(alpha, beta, width)
    x0 = np.array([0.01, 0.0])
    sol = solve_ivp(lambda t, x: ts.dynamics(x, np.zeros(1)), (0.0, 8.0), x0, method="LSODA", rtol=1e-9,
                    atol=1e-14, max_step=1e-2)
    assert np.linalg.norm(sol.y[:, -1]) > 10 * np.linalg.norm(x0)  # the TS loop diverges (this file's own check)
    assert not tsf.certify(ts, np.zeros((1, 2))).verified
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.1)
    assert not cert.verified or cert.region_of_attraction["level"] < 1e-12
    if width == 0:
        assert "looks discontinuous" in cert.reasons[0]


def test_a_rate_that_is_exactly_zero_where_h_jumps_is_reported():
    """h_1 = 1 exactly on one sample ray of Omega_c and 0 elsewhere: every rate estimate is 0 but h varies."""
    from tsfuzzy.certificates.families.fuzzy_lyapunov.region import RAYS, _directions

    u = _directions(2, RAYS)[0][5]
    angle = np.arctan2(u[1], u[0])

    def ray(x):
        x = np.asarray(x, dtype=float)
        on = (np.abs(np.arctan2(x[..., 1], x[..., 0]) - angle) < 1e-12) & (np.linalg.norm(x, axis=-1) > 0)
        return np.stack([on * 1.0, 1.0 - on], -1)

    ts = tsf.TSModel.from_matrices([A1_THW, A2_THW], np.zeros((2, 1)), memberships=ray, region=REGION2)
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)
    assert any("exactly 0 although h_1 varies" in s for s in cert.reasons)


def test_memberships_outside_the_simplex_on_the_level_set_are_refused():
    """h = (2, -1) on a disk of radius 0.01 around (0, 0.03), inside Omega_c of the THW certificate."""
    pc, rho = np.array([0.0, 0.03]), 0.01

    def bump(x):
        h1 = 0.5 + 1.5 * np.exp(-(np.sum((np.asarray(x, dtype=float) - pc) ** 2, -1) / rho**2) ** 2)
        return np.stack([h1, 1 - h1], -1)

    assert np.allclose(bump(pc), [2.0, -1.0])
    ts = tsf.TSModel.from_matrices([A1_THW, A2_THW], np.zeros((2, 1)), memberships=bump, region=REGION2)
    with pytest.raises(ParameterError, match=r"not firing strengths on the certified level set: at x = \(x1 = "):
        tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)


@pytest.mark.parametrize("K, stable", [(2.0, True), (0.5, False)])
def test_one_state_one_rule(K, stable):
    """x' = x + u, u = -K x: certified iff 1 - K < 0."""
    one = tsf.TSModel.from_matrices([[[1.0]]], [[[1.0]]], memberships=lambda x: np.ones(np.shape(x)[:-1] + (1,)),
                                    region={"x1": (-1.0, 1.0)})
    cert = tsf.certify(one, [[K]], lyapunov="fuzzy", membership_rate=1.0)
    assert cert.verified == stable == (1.0 - K < 0)


def test_one_state_two_rules_is_sound():
    h = lambda x: np.stack([(1 + np.tanh(x[..., 0])) / 2, (1 - np.tanh(x[..., 0])) / 2], -1)  # noqa: E731
    ts = tsf.TSModel.from_matrices([[[0.5]], [[-1.0]]], [[[1.0]], [[1.0]]], memberships=h, region={"x1": (-2, 1)})
    cert = tsf.certify(ts, [[2.0]], lyapunov="fuzzy", membership_rate=0.5)
    assert cert.verified
    simulate_and_check(ts, cert, directions=2)


def test_a_quadratic_file_relabelled_fuzzy_fails_verify(tmp_path):
    import json
    import subprocess
    import sys

    ts = tsf.TSModel.from_matrices([A1_THW, np.array(A1_THW) - np.eye(2)], np.zeros((2, 1)), memberships=h2,
                                   region=REGION2)
    q = tsf.certify(ts, np.zeros((1, 2)))
    assert q.verified  # A1 and A1 - I share P (checked by the quadratic route)
    doc = json.loads(q.to_json())
    doc["kind"] = "fuzzy-lyapunov"
    path = tmp_path / "forged.json"
    path.write_text(json.dumps(doc))
    run = subprocess.run([sys.executable, "-m", "tsfuzzy", "verify", str(path)], capture_output=True, text=True)
    assert run.returncode == 1 and "does not match its evidence" in run.stdout + run.stderr


def test_every_rendering_says_the_certificate_is_conditional():
    """The rate bound is sampled, not proved: repr, Markdown title and verdict say "conditionally"."""
    cert = tsf.certify(thw_model(), np.zeros((2, 1, 2)), lyapunov="fuzzy", membership_rate=0.5)
    assert cert.verified and cert.conditional
    assert "conditionally certified" in repr(cert)
    md = cert.to_markdown()
    assert "CONDITIONALLY CERTIFIED" in md.splitlines()[0]
    assert "**Verdict: conditionally certified**" in md
    quadratic = tsf.certify(tsf.TSModel.from_matrices([A1_THW], np.zeros((2, 1))), np.zeros((1, 2)))
    assert quadratic.verified and not quadratic.conditional and "conditionally" not in quadratic.to_markdown()


# --- the rate term: vertices (default) or the slack R (issue 25, item 1) ------------------------------------
def test_the_slack_form_stays_available_and_sound():
    ts = thw_model()
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5, rate_term="slack")
    assert cert.verified and cert.bounds["fuzzy_lyapunov"]["rate_term"] == "slack"
    own_recheck(ts, cert)
    simulate_and_check(ts, cert, directions=3)


@pytest.mark.parametrize("synthesis", [False, True])
def test_the_vertex_form_certifies_at_least_what_the_slack_form_does(synthesis):
    """The slack bound sum_k phi_k (P_k + R) dominates sum_k v_k P_k at every vertex v, so the largest phi of
    the vertex form is never below the slack form's (on THW: about twice as large, 6.04 against 2.99)."""
    ts = three_state_model() if synthesis else thw_model()

    def phi_max(term):
        if synthesis:
            cert = tsf.synthesize(ts, lyapunov="fuzzy", membership_rate="max", rate_term=term).certificate
        else:
            cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate="max", rate_term=term)
        assert cert.verified
        return cert.bounds["fuzzy_lyapunov"]["phi_max"]

    slack, vertices = phi_max("slack"), phi_max("vertices")
    assert vertices >= slack * 1.5


def test_a_bad_rate_term_is_refused():
    with pytest.raises(ParameterError, match="rate_term"):
        tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5, rate_term="exact")
    with pytest.raises(ParameterError, match="no polynomial form"):
        tsf.certify(thw_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5, rate_term="slack",
                    lyapunov_degree=2)
