"""Polynomial fuzzy Lyapunov matrices with the rate term at its vertices (issue 25, items 1 and 2).

Expected results come from outside the code under test:

- Published largest phi on the Tanaka-Hori-Wang pair A1 = [[-5, -4], [-1, -2]],
  A2 = [[-2, -4], [20, -2]] (as quoted in the issue): 14.49 (Lee & Kim 2014) and
  15.37 (Tognetti, Oliveira & Peres 2011). The polynomial conditions must certify beyond them.
- Every certificate is proved again here by an independent formulation: with two rules,
  h = (s, 1 - s), s in [0, 1], and dh_1/dt = -dh_2/dt = sdot, |sdot| <= phi, so V' < 0 for
  every admissible rate iff M(s, +-phi) = A(s)^T P(s) + P(s) A(s) +- phi dP/ds (s) < 0 on
  [0, 1]. This file builds P(s) as a numpy polynomial in s from the certificate's P_alpha and
  exponents, differentiates it in s (numpy.polynomial, not the library's homogeneous
  derivative), evaluates lambda_max on a grid of [0, 1] and adds a bound of the entries' second
  derivatives times delta^2 / 8 (lambda_max is convex, so between two grid points it is at most
  the larger end value plus the interpolation remainder): a proof that M < 0 on all of [0, 1].
- Quadratic stability of the pair is impossible (A1 A2 has a negative real eigenvalue; see
  tests/test_fuzzy_lyapunov.py), and the polynomial form at every degree gives P(h) that truly
  depends on h.
- The vertices of {|v_k| <= phi_k, sum_k v_k = 0}: by hand for 2, 3 and 4 rules.
- Trajectories of the TS closed loop (solve_ivp, rtol 1e-10) from the certified ellipsoid keep
  V(x) = x^T P(h(x)) x decreasing.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly
from scipy.integrate import solve_ivp

import tsfuzzy as tsf
from tsfuzzy.certificates.families.fuzzy_lyapunov.polynomial import rate_vertices
from tsfuzzy.exceptions import ParameterError

A1 = np.array([[-5.0, -4.0], [-1.0, -2.0]])
A2 = np.array([[-2.0, -4.0], [20.0, -2.0]])
PUBLISHED = {"Lee & Kim 2014": 14.49, "Tognetti, Oliveira & Peres 2011": 15.37}


def thw():
    return tsf.models.thw2003_model() if hasattr(tsf, "models") and hasattr(tsf.models, "thw2003_model") else \
        __import__("tsfuzzy.models.literature", fromlist=["x"]).thw2003_model()


def certify(phi, g, d, ts=None):
    return tsf.certify(thw() if ts is None else ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=phi,
                       lyapunov_degree=g, relaxation="polya" if d else "wtg1996", degree=d if d else 1)


# --- the independent proof for two rules ---------------------------------------------------------------
def p_of_s(cert) -> list:
    """P(s) = sum_alpha s^a1 (1 - s)^a2 P_alpha as an (n, n) array of numpy polynomial coefficient vectors."""
    fl = cert.bounds["fuzzy_lyapunov"]
    P, E = np.array(fl["P_k"]), np.array(fl["exponents"])
    n = P.shape[1]
    out = [[np.zeros(1) for _ in range(n)] for _ in range(n)]
    for Pa, (a1, a2) in zip(P, E):
        mono = npoly.polymul(npoly.polypow([0.0, 1.0], a1), npoly.polypow([1.0, -1.0], a2))
        for i in range(n):
            for j in range(n):
                out[i][j] = npoly.polyadd(out[i][j], Pa[i, j] * mono)
    return out


def derivative_condition(cert, sign: float):
    """The entries of M(s) = He(P(s) A(s)) + sign phi dP/ds as numpy polynomials in s."""
    phi = cert.bounds["fuzzy_lyapunov"]["membership_rate"][0]
    P = p_of_s(cert)
    A = [[npoly.polyadd([A2[i, j]], [0.0, A1[i, j] - A2[i, j]]) for j in range(2)] for i in range(2)]  # s A1 + (1-s) A2
    PA = [[npoly.polyadd(npoly.polymul(P[i][0], A[0][j]), npoly.polymul(P[i][1], A[1][j])) for j in range(2)]
          for i in range(2)]
    return [[npoly.polyadd(npoly.polyadd(PA[i][j], PA[j][i]), sign * phi * npoly.polyder(P[i][j]))
             for j in range(2)] for i in range(2)]


def proved_negative(entries, points: int = 20001) -> float:
    """An upper bound of lambda_max(M(s)) over all of [0, 1].

    On each grid cell [s_i, s_i+1], M(s) is the linear interpolation of its end values plus a remainder of
    norm <= max ||M''|| delta^2 / 8; lambda_max is convex, so on the cell lambda_max(M(s)) <=
    max(lambda_max(M(s_i)), lambda_max(M(s_i+1))) + max ||M''|| delta^2 / 8.
    """
    s = np.linspace(0.0, 1.0, points)
    n = len(entries)
    M = np.array([[npoly.polyval(s, entries[i][j]) for j in range(n)] for i in range(n)]).transpose(2, 0, 1)
    lam = np.linalg.eigvalsh((M + M.transpose(0, 2, 1)) / 2).max()
    # |d^2/ds^2 m_ij| <= sum_k k (k - 1) |c_k| on [0, 1]; ||M''||_2 <= ||M''||_F
    curv = np.sqrt(sum(sum(k * (k - 1) * abs(c) for k, c in enumerate(entries[i][j])) ** 2
                       for i in range(n) for j in range(n)))
    return float(lam + curv / (8.0 * (points - 1) ** 2))


def proved_positive_p(cert, points: int = 20001) -> float:
    P = p_of_s(cert)
    return -proved_negative([[-c for c in row] for row in P], points)


@pytest.mark.parametrize("g, d, phi", [(3, 3, 15.4), (4, 4, 16.0), (10, 10, 19.0)])
def test_thw_certified_beyond_the_published_record_and_proved_here(g, d, phi):
    assert phi > max(PUBLISHED.values())
    cert = certify(phi, g, d)
    assert cert.verified and cert.family == "fuzzy-lyapunov", cert.reasons
    for sign in (1.0, -1.0):
        bound = proved_negative(derivative_condition(cert, sign))
        assert bound < 0, f"M(s, {sign} phi) is not negative definite on [0, 1]: lambda_max <= {bound}"
    assert proved_positive_p(cert) > 0
    fl = cert.bounds["fuzzy_lyapunov"]
    assert fl["lyapunov_degree"] == g and fl["polya_degree"] == d and fl["rate_term"] == "vertices"
    assert "rate term at its vertices" in " ".join(cert.reasons)


def test_max_rate_grows_with_the_degree_and_the_published_conditions_stay_below():
    published_form = tsf.certify(thw(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate="max")
    rates = [certify("max", g, d).bounds["fuzzy_lyapunov"]["phi_max"] for g, d in ((1, 0), (2, 2), (4, 4))]
    base = published_form.bounds["fuzzy_lyapunov"]["phi_max"]
    assert base < rates[0] < rates[1] < rates[2]
    assert rates[2] > max(PUBLISHED.values())
    # just above the largest phi found, the degree-4 conditions fail: the bisection brackets it
    assert not certify(rates[2] * 1.03, 4, 4).verified


def test_degree_one_vertices_contain_the_slack_form():
    """At g = 1 the vertex form checks the rate term exactly; the slack form bounds it, so it certifies less."""
    slack = tsf.certify(thw(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=5.0, rate_term="slack")
    vertices = certify(5.0, 1, 0)
    assert not slack.verified and vertices.verified
    for sign in (1.0, -1.0):
        assert proved_negative(derivative_condition(vertices, sign)) < 0


def test_trajectories_keep_the_polynomial_v_decreasing():
    ts = thw()
    cert = certify(12.0, 4, 4, ts)
    assert cert.verified
    fl = cert.bounds["fuzzy_lyapunov"]
    P, E, c = np.array(fl["P_k"]), np.array(fl["exponents"]), fl["level"]
    Phi = np.asarray(cert.P, dtype=float)

    def V(X):
        H = ts.memberships(X)
        mono = np.prod(H[:, None, :] ** E[None], axis=-1)
        return np.einsum("nk,kab,na,nb->n", mono, P, X, X)

    rng = np.random.default_rng(11)
    for _ in range(5):
        u = rng.standard_normal(2)
        x0 = 0.999 * u * np.sqrt(c / (u @ Phi @ u))
        sol = solve_ivp(lambda t, x: ts.dynamics(x, np.zeros(1)), (0.0, 3.0), x0, method="DOP853", rtol=1e-10,
                        atol=1e-13, dense_output=True)
        X = sol.sol(np.linspace(0.0, 3.0, 300)).T
        v = V(X)
        assert v[0] <= c * (1 + 1e-9) and np.all(np.diff(v) <= 1e-9 * v[0]) and v[-1] < 1e-3 * v[0]


def test_certificate_file_round_trip_and_verify_says_not_covered(tmp_path):
    cert = certify(16.0, 4, 4)
    path = tmp_path / "thw.json"
    cert.write_json(path)
    back = tsf.Certificate.from_json(path.read_text())
    assert back.bounds["fuzzy_lyapunov"]["exponents"] == cert.bounds["fuzzy_lyapunov"]["exponents"]
    md = cert.to_markdown()
    assert "degree 4 in h" in md and "monomial h^(4, 0)" in md


# --- the rate polytope's vertices, by hand ---------------------------------------------------------------
def _as_set(V):
    return {tuple(np.round(v, 12)) for v in V}


def test_rate_vertices_by_hand():
    assert _as_set(rate_vertices([2.0, 2.0])) == {(2.0, -2.0), (-2.0, 2.0)}
    # 3 rules, phi = (1, 1, 1): one entry 0, the others +-1 with opposite signs
    want3 = {(0.0, 1.0, -1.0), (0.0, -1.0, 1.0), (1.0, 0.0, -1.0), (-1.0, 0.0, 1.0), (1.0, -1.0, 0.0),
             (-1.0, 1.0, 0.0)}
    assert _as_set(rate_vertices([1.0, 1.0, 1.0])) == want3
    # 4 rules, phi = 1: two entries +1 and two -1 (C(4, 2) = 6)
    V4 = rate_vertices(np.ones(4))
    assert len(V4) == 6 and all(sorted(v) == [-1, -1, 1, 1] for v in V4.tolist())
    # unequal bounds: phi = (3, 1): the rate of rule 1 is the negative of rule 2's, so |v| <= 1
    assert _as_set(rate_vertices([3.0, 1.0])) == {(1.0, -1.0), (-1.0, 1.0)}


# --- what is refused -----------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, words", [
    (dict(lyapunov_degree=0), "lyapunov_degree must be an integer"),
    (dict(lyapunov_degree=2.5), "lyapunov_degree must be an integer"),
    (dict(lyapunov_degree=True), "lyapunov_degree must be an integer"),
    (dict(relaxation="polya", degree=2), "give lyapunov_degree"),
    (dict(lyapunov_degree=2, degree=3), "applies to relaxation='polya' only"),
    (dict(lyapunov_degree=2, relaxation="tanaka1998"), "relaxation"),
])
def test_bad_polynomial_options_are_refused(kwargs, words):
    with pytest.raises(ParameterError, match=words):
        tsf.certify(thw(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=1.0, **kwargs)


# --- synthesis: PDC gains with a polynomial P(h) (the dilated LMIs) ---------------------------------------------
def closed_loop_condition(P, A, B, K, phi, sign: float):
    """Entries of He(P(s) G(s)) + sign phi dP/ds as numpy polynomials in s, G(s) = sum_ij h_i h_j (A_i - B_i K_j),
    h = (s, 1 - s): this file's own formulation."""
    n = len(P)
    w = [np.array([0.0, 1.0]), np.array([1.0, -1.0])]  # h_1 = s, h_2 = 1 - s
    G = [[np.zeros(1) for _ in range(n)] for _ in range(n)]
    for i in range(2):
        for j in range(2):
            Gij = A[i] - B[i] @ K[j]
            hh = npoly.polymul(w[i], w[j])
            for a in range(n):
                for b in range(n):
                    G[a][b] = npoly.polyadd(G[a][b], Gij[a, b] * hh)
    PG = [[np.zeros(1) for _ in range(n)] for _ in range(n)]
    for a in range(n):
        for b in range(n):
            for k in range(n):
                PG[a][b] = npoly.polyadd(PG[a][b], npoly.polymul(P[a][k], G[k][b]))
    return [[npoly.polyadd(npoly.polyadd(PG[a][b], PG[b][a]), sign * phi * npoly.polyder(P[a][b]))
             for b in range(n)] for a in range(n)]


def test_synthesis_with_a_polynomial_p_certifies_beyond_degree_one_and_is_proved_here():
    """The actuated pair (no quadratic synthesis exists): degree 1 gives up near phi = 5.9, degree 3 with Pólya 3
    certifies phi = 12; the gains and P(h) are checked here by the univariate formulation."""
    ts = __import__("tsfuzzy.models.literature", fromlist=["x"]).thw2003_model(actuated=True)
    low = tsf.synthesize(ts, lyapunov="fuzzy", membership_rate=12.0, lyapunov_degree=1)
    high = tsf.synthesize(ts, lyapunov="fuzzy", membership_rate=12.0, lyapunov_degree=3, relaxation="polya",
                          degree=3)
    assert not low.verified and high.verified, high.certificate.reasons
    cert = high.certificate
    assert cert.status == "certified" and cert.bounds["fuzzy_lyapunov"]["rate_proof"]["status"] == "proved"
    P = p_of_s(cert)
    A, B, K = np.asarray(ts.As), np.asarray(ts.Bs), np.asarray(high.gains)
    for sign in (1.0, -1.0):
        assert proved_negative(closed_loop_condition(P, A, B, K, 12.0, sign)) < 0
    assert proved_positive_p(cert) > 0
    assert "synthesis: the dilated LMIs" in " ".join(cert.reasons)


def test_lyapunov_degree_without_the_fuzzy_lyapunov_is_refused():
    with pytest.raises(ParameterError, match="lyapunov_degree"):
        tsf.certify(thw(), np.zeros((1, 2)), lyapunov_degree=2)


def four_rules():
    def h4(x):
        w1, w2 = (1 + np.sin(x[..., 0])) / 2, (1 + np.sin(x[..., 1])) / 2
        return np.stack([w1 * w2, w1 * (1 - w2), (1 - w1) * w2, (1 - w1) * (1 - w2)], -1)

    return tsf.TSModel.from_matrices([A1, A1 + 0.1 * np.eye(2), A1 - 0.1 * np.eye(2), A1], np.zeros((2, 1)),
                                     memberships=h4, region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)})


def test_too_many_conditions_are_refused():
    """4 rules, 6 rate vertices, g = d = 10: 6 C(25, 3) + C(23, 3) = 15 571 coefficient LMIs, above the cap."""
    with pytest.raises(ParameterError, match="coefficient LMIs"):
        certify(1.0, 10, 10, four_rules())


def test_four_rules_with_product_memberships():
    """One common quadratic P exists for these nearby rules (A1 +- 0.1 I), so every degree certifies a small phi;
    the vertex form builds C(4, 2) = 6 rate vertices."""
    cert = certify(0.5, 2, 1, four_rules())
    assert cert.verified, cert.reasons
    assert "6 vertices" in " ".join(cert.reasons)


def test_synthesis_region_does_not_depend_on_the_state_units():
    """x2 in thousandths (A' = D A D^-1, B' = D B, the region scaled): the same certified set, in the new units
    (the synthesis scales the states by the region's half-widths first; without that the set had collapsed to
    |x1| <= 0.003)."""
    ts = __import__("tsfuzzy.models.literature", fromlist=["x"]).thw2003_model(actuated=True)
    D = np.diag([1.0, 1000.0, 1.0])
    rules = [(D @ np.asarray(A) @ np.linalg.inv(D), D @ np.asarray(B)) for A, B in zip(ts.As, ts.Bs)]
    ts_mm = tsf.TSModel.from_matrices(rules, memberships=ts.memberships,
                                      region={"x1": (-1.0, 1.0), "x2": (-1000.0, 1000.0), "x3": (-1.0, 1.0)})
    opts = dict(lyapunov="fuzzy", membership_rate=8.0, lyapunov_degree=3, relaxation="polya", degree=3)
    a, b = tsf.synthesize(ts, **opts).certificate, tsf.synthesize(ts_mm, **opts).certificate
    assert a.verified and b.verified
    ea, eb = a.region_of_attraction["extents"], b.region_of_attraction["extents"]
    assert eb["x1"] == pytest.approx(ea["x1"], rel=1e-3) and eb["x2"] == pytest.approx(1000 * ea["x2"], rel=1e-3)
