"""Guaranteed-cost PDC (tsfuzzy/certificates/families/cost/cost.py) against numbers from elsewhere.

* One rule: the guaranteed-cost LMIs are exactly the Riccati inequality, so
  the smallest certified bound is the LQR cost x0^T P_are x0 (trace(P_are),
  lambda_max(P_are)) from scipy's ``solve_continuous_are``, and the gain is
  the LQR gain R^-1 B^T P_are.
* Several rules: the true TS closed loop is integrated independently (scipy
  Radau, rtol 1e-10) with J = int x^T Q x + u^T R u dt as an extra state, and
  the simulated J never exceeds the certified bound.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are

import tsfuzzy as tsf
from tsfuzzy.certificates.families.cost.cost import certify_cost, synthesize_cost
from tsfuzzy.exceptions import ArgumentTypeError, ParameterError, ShapeError

A_LTI = np.array([[0.0, 1.0], [2.0, -0.5]])  # unstable (eigenvalues 1.19, -1.69)
B_LTI = np.array([[0.0], [1.0]])
Q_LTI = np.diag([2.0, 1.0])
R_LTI = np.array([[0.5]])
X0 = np.array([1.0, -0.5])


@pytest.fixture(scope="module")
def lti():
    P = solve_continuous_are(A_LTI, B_LTI, Q_LTI, R_LTI)
    K = np.linalg.solve(R_LTI, B_LTI.T @ P)
    return tsf.TSModel.from_matrices([A_LTI], [B_LTI]), P, K


@pytest.mark.parametrize("objective", ["x0", "trace", "worst"])
def test_one_rule_synthesis_is_the_lqr(lti, objective):
    ts, P, K = lti
    x0 = X0 if objective == "x0" else None
    design = synthesize_cost(ts, cost=(Q_LTI, R_LTI), x0=x0, objective=objective)
    assert design.verified
    cost = design.certificate.bounds["cost"]
    expected = {"x0": float(X0 @ P @ X0), "trace": float(np.trace(P)),
                "worst": float(np.linalg.eigvalsh(P).max())}[objective]
    assert cost["objective"] == objective
    # a certificate is true: never below the optimal cost; and the optimum is found
    assert cost["bound"] >= expected * (1 - 1e-9)
    assert cost["bound"] == pytest.approx(expected, rel=1e-4)
    assert np.linalg.norm(design.gains[0] - K) <= 1e-3 * np.linalg.norm(K)
    assert design.certificate.kind == "quadratic-stability"


def test_one_rule_analysis_of_the_lqr_gain(lti):
    ts, P, K = lti
    cert = tsf.certify(ts, K, cost=(Q_LTI, R_LTI), x0=X0)  # through the public entry
    assert cert.verified
    assert cert.bounds["cost"]["bound"] == pytest.approx(float(X0 @ P @ X0), rel=1e-4)
    assert cert.bounds["cost"]["bound"] >= float(X0 @ P @ X0) * (1 - 1e-9)
    # a worse gain has a larger cost: its Lyapunov-equation cost, computed independently
    K2 = 1.5 * K
    Acl = A_LTI - B_LTI @ K2
    from scipy.linalg import solve_continuous_lyapunov
    P2 = solve_continuous_lyapunov(Acl.T, -(Q_LTI + K2.T @ R_LTI @ K2))
    cert2 = certify_cost(ts, K2, cost=(Q_LTI, R_LTI), x0=X0)
    assert cert2.verified
    assert cert2.bounds["cost"]["bound"] == pytest.approx(float(X0 @ P2 @ X0), rel=1e-4)
    assert tsf.Certificate.from_json(cert.to_json()).bounds["cost"]["bound"] == cert.bounds["cost"]["bound"]


def _simulated_cost(As, Bs, K, h, Q, R, x0, T):
    """J over [0, T] of the TS closed loop u = -sum_j h_j K_j x, integrated with Radau; (J, x(T))."""
    def f(_, z):
        x = z[:-1]
        w = h(x)
        u = -np.einsum("j,jmn,n->m", w, K, x)
        dx = np.einsum("i,inm,m->n", w, As, x) + np.einsum("i,inm,m->n", w, Bs, u)
        return np.concatenate([dx, [x @ Q @ x + u @ R @ u]])

    sol = solve_ivp(f, (0.0, T), np.concatenate([x0, [0.0]]), method="Radau", rtol=1e-10, atol=1e-12)
    assert sol.success
    return float(sol.y[-1, -1]), sol.y[:-1, -1]


def _two_rules():
    As = np.array([[[0.0, 1.0], [1.0, -1.0]], [[0.0, 1.0], [-1.0, 0.5]]])
    Bs = np.array([[[0.0], [1.0]], [[0.0], [0.5]]])

    def h(x):  # my own memberships: h1 = 1 / (1 + x1^2), h2 = 1 - h1
        x = np.asarray(x, dtype=float)
        h1 = 1.0 / (1.0 + x[..., 0] ** 2)
        return np.stack([h1, 1.0 - h1], -1)

    return As, Bs, h


def test_two_rules_simulated_cost_below_the_bound():
    As, Bs, h = _two_rules()
    ts = tsf.TSModel.from_matrices(As, Bs, memberships=h)
    Q, R, x0 = np.eye(2), np.array([[1.0]]), np.array([1.5, -1.0])
    design = tsf.synthesize(ts, cost=(Q, R), x0=x0)
    assert design.verified
    bound = design.certificate.bounds["cost"]["bound"]
    J, xT = _simulated_cost(As, Bs, np.asarray(design.gains), h, Q, R, x0, 200.0)
    assert np.linalg.norm(xT) < 1e-6  # converged: the tail of J is negligible
    assert 0 < J <= bound
    # the rule-wise LQR gains: certified (then their simulated J is below their bound) or honestly not
    K_lqr = np.asarray(tsf.rulewise_lqr(ts, Q, R))
    cert = certify_cost(ts, K_lqr, cost=(Q, R), x0=x0)
    J_lqr, xT = _simulated_cost(As, Bs, K_lqr, h, Q, R, x0, 200.0)
    assert np.linalg.norm(xT) < 1e-6
    if cert.verified:
        assert J_lqr <= cert.bounds["cost"]["bound"]
    else:
        assert cert.reasons and "cost" not in (cert.bounds or {})


@pytest.mark.parametrize("relaxation", ["tanaka1998", "tuan2001", "liu-zhang2003", "polya"])
def test_every_relaxation_bounds_the_simulated_cost(relaxation):
    As, Bs, h = _two_rules()
    ts = tsf.TSModel.from_matrices(As, Bs, memberships=h)
    Q, R, x0 = np.eye(2), np.array([[1.0]]), np.array([1.5, -1.0])
    design = synthesize_cost(ts, cost=(Q, R), x0=x0, relaxation=relaxation)
    assert design.verified and design.certificate.relaxation == relaxation
    J, xT = _simulated_cost(As, Bs, np.asarray(design.gains), h, Q, R, x0, 200.0)
    assert np.linalg.norm(xT) < 1e-6
    assert 0 < J <= design.certificate.bounds["cost"]["bound"]


def test_pendulum_rulewise_lqr_and_guaranteed_cost():
    ts = tsf.pendulum_two_rule_model()
    Q, R, x0 = np.eye(2), np.array([[0.1]]), np.array([0.5, 0.0])
    K_lqr = np.asarray(tsf.rulewise_lqr(ts, Q, R))
    design = synthesize_cost(ts, cost=(Q, R), x0=x0)
    cert = certify_cost(ts, K_lqr, cost=(Q, R), x0=x0)
    for K, c in ((np.asarray(design.gains), design.certificate), (K_lqr, cert)):
        J, xT = _simulated_cost(ts.As, ts.Bs, K, ts.memberships, Q, R, x0, 30.0)
        assert np.linalg.norm(xT) < 1e-6
        if c.verified:
            assert J <= c.bounds["cost"]["bound"]
            assert any("TS model" in r for r in c.reasons)  # a local model: the bound is the model's
        else:
            assert c is cert and c.reasons  # an honest "not certified" for the rule-wise LQR gains
    assert design.verified


def test_polytope_gets_one_common_gain_and_bounds_every_vertex():
    As, Bs, _ = _two_rules()
    ts = tsf.TSModel.from_matrices(As, Bs)  # no memberships: a polytope
    Q, R = np.eye(2), np.array([[1.0]])
    design = synthesize_cost(ts, cost=(Q, R), objective="worst")
    assert design.verified and design.gains.shape == (1, 1, 2)
    lam = design.certificate.bounds["cost"]["bound"]
    K = design.gains[0]
    from scipy.linalg import solve_continuous_lyapunov
    for A, B in zip(As, Bs):  # each frozen vertex loop's own cost matrix is below the common bound
        Pv = solve_continuous_lyapunov((A - B @ K).T, -(Q + K.T @ R @ K))
        assert np.linalg.eigvalsh(Pv).max() <= lam * (1 + 1e-9)


@pytest.mark.parametrize("cost, error", [
    ((-np.eye(2), np.eye(1)), ParameterError),                       # Q not PSD
    ((np.array([[1.0, 2.0], [2.0, 1.0]]), np.eye(1)), ParameterError),  # Q indefinite
    ((np.eye(3), np.eye(1)), ShapeError),                            # Q wrong shape
    ((np.eye(2), np.zeros((1, 1))), ParameterError),                 # R not PD
    ((np.eye(2), -np.eye(1)), ParameterError),
    ((np.eye(2), np.eye(2)), ShapeError),                            # R wrong shape
    ((np.array([[np.nan, 0.0], [0.0, 1.0]]), np.eye(1)), ShapeError),  # NaN
    ((np.array([[1.0, 1.0], [0.0, 1.0]]), np.eye(1)), ParameterError),  # not symmetric
    (np.eye(2), ArgumentTypeError),                                  # not a pair
    ("Q", ArgumentTypeError),
])
def test_bad_cost_raises(lti, cost, error):
    ts, _, K = lti
    with pytest.raises(error):
        synthesize_cost(ts, cost=cost, x0=X0)
    with pytest.raises(error):
        tsf.certify(ts, K, cost=cost)


def test_bad_options_raise(lti):
    ts, _, K = lti
    cost = (Q_LTI, R_LTI)
    with pytest.raises(ParameterError):
        synthesize_cost(ts, cost=cost, objective="best")
    with pytest.raises(ParameterError):
        synthesize_cost(ts, cost=cost, objective="x0")  # no x0
    with pytest.raises(ParameterError):
        synthesize_cost(ts, cost=cost, x0=X0, objective="trace")  # x0 unused
    with pytest.raises(ShapeError):
        synthesize_cost(ts, cost=cost, x0=[1.0, np.nan])
    with pytest.raises(ParameterError):
        tsf.synthesize(ts, cost=cost, x0=X0, decay_rate=0.5)  # refused by name, not ignored
    with pytest.raises(ParameterError):
        tsf.certify(ts, K, cost=cost, saturation=1.0)
    with pytest.raises(ParameterError):
        tsf.certify(ts, K, x0=X0)  # x0 in certify applies with cost only


def test_a_gain_that_does_not_stabilize_is_not_certified(lti):
    ts, _, K = lti
    cert = certify_cost(ts, np.zeros_like(K), cost=(Q_LTI, R_LTI), x0=X0)  # A_LTI has eigenvalue 1.19
    assert not cert.verified and cert.bounds is None
    assert any("real part >= 0" in r for r in cert.reasons)


# --- x0's size, a failed first solve, the file (issue 10 follow-ups) -------------------------------------------
@pytest.mark.parametrize("scale", [1e-90, 1e-30, 1e30, 1e90])
def test_bound_scales_as_x0_squared(lti, scale):
    """J <= x0^T P x0 is homogeneous of degree 2: for c x0 the bound is c^2 x0^T P_are x0 (scipy's Riccati P)."""
    ts, P, _ = lti
    d = synthesize_cost(ts, cost=(Q_LTI, R_LTI), x0=scale * X0)
    assert d.verified
    expected = scale ** 2 * float(X0 @ P @ X0)
    assert expected <= d.certificate.bounds["cost"]["bound"] <= expected * (1 + 1e-4)


@pytest.mark.parametrize("x0", [[1e200, 0.0], [1e-200, 0.0], [1e101, 1.0]])
def test_x0_whose_bound_is_no_float_is_refused_by_name(lti, x0):
    ts, _, K = lti
    for call in (lambda: tsf.synthesize(ts, cost=(Q_LTI, R_LTI), x0=x0),
                 lambda: tsf.certify(ts, K, cost=(Q_LTI, R_LTI), x0=x0)):
        with pytest.raises(ParameterError, match="x0 = "):
            call()


def test_a_failed_first_solve_still_gives_a_tight_bound(lti, monkeypatch):
    """Step 1 (min of the bound) forced to fail in every scaling: the bound comes from centering solves whose cap
    is lowered until infeasible, within a few % of the LQR cost x0^T P_are x0 (before: the free point, 8e4 x)."""
    from tsfuzzy.certificates.families.cost import build as cost_build
    from tsfuzzy.lmi.solvers import SolveOutcome

    real = cost_build.solve

    def failing(problem, solver="CLARABEL", **kw):
        if any(v.name() == "t" for v in problem.variables()):  # the centering problem: max t
            return real(problem, solver, **kw)
        return SolveOutcome("error", solver, "solver_error", 0.0, "forced for the test")

    monkeypatch.setattr(cost_build, "solve", failing)
    ts, P, K = lti
    lqr = float(X0 @ P @ X0)
    for cert in (synthesize_cost(ts, cost=(Q_LTI, R_LTI), x0=X0).certificate,
                 certify_cost(ts, K, cost=(Q_LTI, R_LTI), x0=X0)):
        assert cert.verified
        assert lqr <= cert.bounds["cost"]["bound"] <= 1.1 * lqr
        assert any("minimization of the bound failed" in r for r in cert.reasons)


def test_certificate_file_is_rechecked_from_its_contents(lti, tmp_path):
    """`tsfuzzy verify` rebuilds the analysis LMIs from the file: 0 as written, 1 with a bound below
    x0^T P_are x0 (no P can prove less than the LQR cost)."""
    import json

    from tsfuzzy.cli.main import main

    ts, P, _ = lti
    cert = synthesize_cost(ts, cost=(Q_LTI, R_LTI), x0=X0).certificate
    doc = json.loads(cert.to_json())
    path = tmp_path / "c.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path), "--quiet"]) == 0
    doc["bounds"]["cost"]["bound"] = 0.99 * float(X0 @ P @ X0)
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path), "--quiet"]) == 1


def test_lqr_bound_does_not_depend_on_the_state_units():
    """One rule, 3 states, in the units x = diag(10^(k (i - 1))) x~, k = -4..4, with the same cost written in
    those units (Q~ = D Q D): the bound is the LQR cost x0^T P_are x0 (scipy, original units) to 1e-3 in every
    units. Measured before the cost's own units were a candidate scaling: 1.31 x at k = -4, 3.05 x at k = 4."""
    rng = np.random.default_rng(5)
    A, B, x0 = rng.normal(size=(3, 3)), rng.normal(size=(3, 1)), rng.normal(size=3)
    lqr = float(x0 @ solve_continuous_are(A, B, np.eye(3), np.eye(1)) @ x0)
    for k in range(-4, 5):
        d = 10.0 ** (k * (np.arange(3) - 1))
        ts = tsf.TSModel.from_matrices([(A / d[:, None] * d[None, :], B / d[:, None])])
        cert = synthesize_cost(ts, cost=(np.diag(d ** 2), np.eye(1)), x0=x0 / d).certificate
        assert cert.verified, (k, cert.reasons)
        assert lqr * (1 - 1e-9) <= cert.bounds["cost"]["bound"] <= lqr * (1 + 1e-3), k


def test_x0_zero_is_refused_without_an_objective(lti):
    ts, _, _ = lti
    with pytest.raises(ParameterError, match="x0 = 0"):
        synthesize_cost(ts, cost=(Q_LTI, R_LTI), x0=[0.0, 0.0])
