"""Discrete-time TS models, their certificates and the sampled (digital) PDC (issue 10, item 4).

Expected numbers come from elsewhere: scipy.signal.cont2discrete for the
zero-order hold, np.linalg.eigvals for spectral radii, the exact discrete
recursion x(k+1) = (Ad - Bd K) x(k) for the sampled simulation, and
eigvalsh of the inequalities P - G^T P G > 0 rebuilt in the tests.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.signal import cont2discrete

import tsfuzzy as tsf
from tsfuzzy.interop import ts_plant

T = 0.1
A_UP = np.array([[0.0, 1.0], [2.0, -1.0]])
A_DOWN = np.array([[0.0, 1.0], [-1.0, 0.5]])
B1 = np.array([[0.0], [1.0]])
B2 = np.array([[0.0], [0.6]])


def _h(x):
    """Firing strengths of two rules: h1 = 1 / (1 + x1^2), h2 = 1 - h1 (on every real x)."""
    h1 = 1.0 / (1.0 + np.asarray(x)[..., 0] ** 2)
    return np.stack([h1, 1.0 - h1], -1)


def _one_rule(A=A_UP, B=B1):
    return tsf.discretize(tsf.TSModel.from_matrices([(A, B)]), T)


def _two_rules():
    return tsf.discretize(tsf.TSModel.from_matrices([(A_UP, B1), (A_DOWN, B2)], memberships=_h), T)


def _rho(M):
    return float(np.abs(np.linalg.eigvals(M)).max())


# --- the model and discretize ---------------------------------------------------------------------------
def test_discretize_equals_cont2discrete_zoh():
    E = np.array([[0.3], [1.0]])
    ts = tsf.TSModel.from_matrices([(A_UP, B1), (A_DOWN, B2)], memberships=_h, E=E, w_max=0.5)
    d = tsf.discretize(ts, T)
    assert d.dt == T and ts.dt is None and not d.exact
    for rule, (A, B) in zip(d.rules, ((A_UP, B1), (A_DOWN, B2))):
        Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), T, method="zoh")
        np.testing.assert_allclose(rule.A, Ad, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(rule.B, Bd, rtol=1e-12, atol=1e-14)
    for j, A in enumerate((A_UP, A_DOWN)):  # the disturbance input, discretized with each rule's A
        _, Ed, *_ = cont2discrete((A, E, np.eye(2), np.zeros((2, 1))), T, method="zoh")
        np.testing.assert_allclose(d.E_rules[j], Ed, rtol=1e-12, atol=1e-14)
    x = np.array([[0.3, -1.0], [2.0, 0.5]])
    np.testing.assert_allclose(d.memberships(x), _h(x))  # memberships kept
    assert "dt=0.1" in repr(d)


def test_discretize_refuses_what_it_cannot_do():
    d = _one_rule()
    with pytest.raises(tsf.ParameterError, match="already discrete-time"):
        tsf.discretize(d, T)
    with pytest.raises(tsf.ParameterError, match="dt"):
        tsf.discretize(tsf.TSModel.from_matrices([(A_UP, B1)]), -1.0)
    with pytest.raises(tsf.ParameterError, match="dt"):
        tsf.TSModel.from_matrices([(A_UP, B1)], dt=0.0)
    # the names of tsfuzzy 0.1 are refused with the new one (python-control's dt)
    with pytest.raises(tsf.ArgumentTypeError, match="it is dt= now"):
        tsf.discretize(tsf.TSModel.from_matrices([(A_UP, B1)]), T=0.1)
    with pytest.raises(tsf.ArgumentTypeError, match="it is dt= now"):
        tsf.TSModel.from_matrices([(A_UP, B1)], sampling_time=0.1)
    with pytest.raises(AttributeError, match="TSModel.dt"):
        d.sampling_time  # noqa: B018


# --- continuous-only entries refuse a discrete model -----------------------------------------------------
def test_continuous_only_paths_refuse_a_discrete_model():
    d = _two_rules()
    K = np.array([[[5.0, 2.0]], [[5.0, 2.0]]])
    from tsfuzzy.certificates.core.arguments import check_model

    with pytest.raises(tsf.ParameterError, match="discrete-time"):
        check_model(d)
    with pytest.raises(tsf.ParameterError, match="discrete-time"):
        tsf.rulewise_lqr(d, np.eye(2), np.eye(1))
    with pytest.raises(tsf.ParameterError, match="discrete-time"):
        ts_plant(d)
    with pytest.raises(tsf.ParameterError, match="discrete-time"):
        tsf.feasibility_map(lambda x, y: d, [0.0], [0.0], gains=lambda ts: K)
    with pytest.raises(tsf.ParameterError, match="saturation"):
        tsf.certify(d, K, saturation=10.0)
    with pytest.raises(tsf.ParameterError, match="saturation"):
        tsf.synthesize(d, saturation=10.0)
    with pytest.raises(tsf.ParameterError, match="not implemented for discrete-time"):
        tsf.synthesize(d, relaxation="polya", degree=2)
    with pytest.raises(tsf.ParameterError, match="disturbance"):
        tsf.synthesize(tsf.discretize(tsf.TSModel.from_matrices([(A_UP, B1)], E=B1, w_max=1.0), T))


# --- certificates ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("K", [[[5.0, 2.0]], [[30.0, 8.0]], [[1.0, 0.0]], [[2.5, 3.0]], [[60.0, 30.0]]])
def test_one_rule_certificate_agrees_with_spectral_radius(K):
    d = _one_rule()
    K = np.array(K)
    rho = _rho(d.rules[0].A - d.rules[0].B @ K)
    assert abs(rho - 1.0) > 1e-3  # no marginal case among these gains
    cert = tsf.certify(d, K)
    assert cert.verified == (rho < 1.0)
    if cert.verified:  # the numpy re-check, independently: P > 0 and P - G^T P G > 0
        G = d.rules[0].A - d.rules[0].B @ K
        assert np.linalg.eigvalsh(cert.P).min() > 0
        assert np.linalg.eigvalsh(cert.P - G.T @ cert.P @ G).min() > 0
        assert "discrete-time" in cert.reasons[0] and "discrete-time" in cert.scope and "0.1 s" in cert.scope
        json.loads(cert.to_json())  # schema-valid
        from tsfuzzy.certificates import recheck_file  # the discrete-time LMIs rebuilt from the file alone

        again = recheck_file(cert.to_json())
        assert again.passed and again.lmis == "discrete"


def test_fastest_certified_decay_is_the_spectral_radius_for_one_rule():
    d = _one_rule()
    K = np.array([[5.0, 2.0]])
    rho = _rho(d.rules[0].A - d.rules[0].B @ K)
    cert = tsf.certify(d, K, decay_rate="max")
    sigma = np.exp(-cert.decay_rate * T)
    assert cert.verified
    assert sigma >= rho  # no quadratic V contracts faster than the spectral radius
    assert sigma - rho < 1e-4
    # a decay rate faster than the spectral radius allows is refused by the necessary condition
    too_fast = -np.log(rho * 0.99) / T
    assert not tsf.certify(d, K, decay_rate=too_fast).verified


@pytest.mark.parametrize("relaxation", ["wtg1996", "tanaka1998"])
def test_two_rule_synthesis_stabilizes_every_frozen_loop(relaxation):
    d = _two_rules()
    assert max(_rho(r.A) for r in d.rules) > 1  # rule 1 is open-loop unstable
    design = tsf.synthesize(d, relaxation=relaxation)
    assert design.verified
    K, P = design.gains, design.certificate.P
    As, Bs = d.As, d.Bs
    G = [[As[i] - Bs[i] @ K[j] for j in range(2)] for i in range(2)]
    assert np.linalg.eigvalsh(P).min() > 0
    for i in range(2):  # P - G_ii^T P G_ii > 0
        assert np.linalg.eigvalsh(P - G[i][i].T @ P @ G[i][i]).min() > 0
    if relaxation == "wtg1996":  # the pair condition of Tanaka & Wang, with H = (G_12 + G_21) / 2
        H = (G[0][1] + G[1][0]) / 2
        assert np.linalg.eigvalsh(P - H.T @ P @ H).min() > 0
    for h1 in np.linspace(0.0, 1.0, 21):  # every frozen closed loop sum h_i h_j G_ij
        h = (h1, 1.0 - h1)
        Gh = sum(h[i] * h[j] * G[i][j] for i in range(2) for j in range(2))
        assert _rho(Gh) < 1.0
        assert np.linalg.eigvalsh(P - Gh.T @ P @ Gh).min() > 0
    # the TS recursion itself, with memberships evaluated at each sample: V decreases at every step
    x = np.array([1.5, -0.5])
    for _ in range(200):
        hx = _h(x)
        u = -sum(hx[j] * K[j] @ x for j in range(2))
        x_next = sum(hx[i] * (As[i] @ x + Bs[i] @ u) for i in range(2))
        assert x_next @ P @ x_next < x @ P @ x
        x = x_next
    assert np.linalg.norm(x) < 1e-3


def test_input_bound_holds_along_the_recursion():
    d = _two_rules()
    x0 = np.array([1.0, 0.0])
    mu = 8.0
    design = tsf.synthesize(d, input_bound=mu, x0=x0)
    assert design.verified
    K = design.gains
    assert design.certificate.input_bound["achieved"] <= mu
    x, peak = x0.copy(), 0.0
    for _ in range(200):
        hx = _h(x)
        u = -sum(hx[j] * K[j] @ x for j in range(2))
        peak = max(peak, float(np.abs(u).max()))
        x = sum(hx[i] * (d.As[i] @ x + d.Bs[i] @ u) for i in range(2))
    assert peak <= mu


# --- the sampled simulation ---------------------------------------------------------------------------------
@pytest.mark.parametrize("method, options", [("lsoda", dict(rtol=1e-11, atol=1e-13)), ("rk4", dict(step=1e-3))])
def test_sampled_simulation_matches_the_discrete_recursion(method, options):
    ts = tsf.TSModel.from_matrices([(A_UP, B1)])
    K = np.array([[5.0, 2.0]])
    Ad, Bd, *_ = cont2discrete((A_UP, B1, np.eye(2), np.zeros((2, 1))), T, method="zoh")
    sim = tsf.simulate(ts_plant(ts), tsf.StateFeedback(K), 2.0, x0=[0.5, 0.0], dt=T, method=method,
                       n_points=41, **options)
    x = np.array([0.5, 0.0])
    for k in range(21):
        i = int(np.argmin(np.abs(sim.t - k * T)))
        assert abs(sim.t[i] - k * T) < 1e-12
        np.testing.assert_allclose(sim.x[i], x, rtol=0, atol=1e-8)
        np.testing.assert_allclose(sim.u[i], -K @ x, rtol=0, atol=1e-8)  # the law evaluated at the sample
        inside = (sim.t > k * T + 1e-12) & (sim.t < (k + 1) * T - 1e-12)
        np.testing.assert_allclose(sim.u[inside], np.broadcast_to(-K @ x, (int(inside.sum()), 1)), atol=1e-8)
        x = (Ad - Bd @ K) @ x


def test_sampled_simulation_refuses_a_dynamic_controller():
    ts = tsf.TSModel.from_matrices([(A_UP, B1)])
    with pytest.raises(tsf.ParameterError, match="dt=0.01 .a digital law. applies to static state feedback"):
        tsf.simulate(tsf.Servo.seed("lugre"), tsf.PID(2000.0, 0.5, 0.05), 0.1, dt=0.01)
    with pytest.raises(tsf.ParameterError, match="dt must be a positive finite sampling period"):
        tsf.simulate(ts_plant(ts), tsf.StateFeedback(np.array([[5.0, 2.0]])), 0.1, dt=-0.01)
    with pytest.raises(tsf.ArgumentTypeError, match="it is dt= now"):
        tsf.simulate(ts_plant(ts), tsf.StateFeedback(np.array([[5.0, 2.0]])), 0.1, sample_time=0.01)
    with pytest.raises(tsf.ParameterError, match="needs its step as step="):  # the rk4 call of tsfuzzy 0.1
        tsf.simulate(ts_plant(ts), tsf.StateFeedback(np.array([[5.0, 2.0]])), 0.1, method="rk4", dt=1e-3)
    d = _one_rule()  # a PDC designed on a discrete model is run as a digital controller, not continuously
    with pytest.raises(tsf.ParameterError, match="dt=0.1"):
        tsf.simulate(ts_plant(ts), tsf.PDC(d, np.array([[5.0, 2.0]])), 0.1)


def _independent_margin(As, Bs, K, pairs):
    """An independent formulation, linear in P (no Schur complement): the largest t with
    P - G_ii^T P G_ii >= t I, P - H_ij^T P H_ij >= t I, I <= P <= 1e3 I (cvxpy + SCS)."""
    import cvxpy as cp

    n = As.shape[1]
    P, t = cp.Variable((n, n), symmetric=True), cp.Variable()
    cons = [P >> np.eye(n), P << 1e3 * np.eye(n)]
    Gs = [As[i] - Bs[i] @ K[i] for i in range(len(As))]
    Hs = [(As[i] - Bs[i] @ K[j] + As[j] - Bs[j] @ K[i]) / 2 for i, j in pairs]
    for G in Gs + Hs:
        L = P - G.T @ P @ G
        cons.append((L + L.T) / 2 >> t * np.eye(n))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SCS's "may be inaccurate": only the sign of t is used, away from 0
        cp.Problem(cp.Maximize(t), cons).solve(solver="SCS", eps=1e-8)
    return float(t.value)


def test_two_rule_analysis_agrees_with_an_independent_formulation():
    """20 random 2-rule models (rule 2 a perturbation of rule 1) under perturbed discrete LQR gains:
    certify's verdict equals the sign of the independent margin (8 certified, 12 not, for this seed)."""
    from scipy.linalg import solve_discrete_are

    rng = np.random.default_rng(3)
    verdicts = []
    for trial in range(20):
        A0, B0 = rng.normal(scale=1.5, size=(2, 2)), rng.normal(size=(2, 1))
        s = rng.uniform(0.1, 1.5)
        d = tsf.discretize(tsf.TSModel.from_matrices([(A0, B0), (A0 + s * rng.normal(size=(2, 2)),
                                                                 B0 + s * rng.normal(size=(2, 1)))],
                                                     memberships=_h), 0.2)
        K = []
        for A, B in zip(d.As, d.Bs):
            X = solve_discrete_are(A, B, np.eye(2), np.eye(1))
            K.append(np.linalg.solve(np.eye(1) + B.T @ X @ B, B.T @ X @ A) * rng.uniform(0.5, 1.5))
        K = np.array(K)
        t = _independent_margin(d.As, d.Bs, K, [(0, 1)])
        if abs(t) < 1e-2:  # too close to call for either solver
            continue
        cert = tsf.certify(d, K)
        assert cert.verified == (t > 0), (trial, t, cert.reasons)
        verdicts.append(cert.verified)
    assert sum(verdicts) >= 5 and len(verdicts) - sum(verdicts) >= 5


def test_polytope_synthesis_with_decay_rate_gives_one_gain_for_every_vertex():
    ts = tsf.TSModel.from_matrices([(A_UP, B1), (A_DOWN, B2)])  # no memberships: unknown weights
    d = tsf.discretize(ts, T)
    alpha = 1.0
    design = tsf.synthesize(d, decay_rate=alpha)
    assert design.verified and design.gains.shape == (1, 1, 2)
    sigma, P, K = np.exp(-alpha * T), design.certificate.P, design.gains[0]
    for A, B in zip(d.As, d.Bs):  # sigma^2 P - G^T P G > 0 at each vertex, so on the whole polytope
        G = A - B @ K
        assert np.linalg.eigvalsh(sigma ** 2 * P - G.T @ P @ G).min() > 0
        assert _rho(G) < sigma
    assert abs(design.certificate.decay_rate - alpha) < 1e-12


def _independent_synthesis_margin(As, Bs, pairs):
    """An independent synthesis formulation (cvxpy + Clarabel, the test's own): the largest t <= 1 with
    [[X, G^T], [G, X]] >= t I for G = A_i X - B_i M_i and the pair terms, I <= X <= 1e4 I."""
    import cvxpy as cp

    n, m = As.shape[1], Bs.shape[2]
    X, t = cp.Variable((n, n), symmetric=True), cp.Variable()
    Ms = [cp.Variable((m, n)) for _ in As]
    Gs = [As[i] @ X - Bs[i] @ Ms[i] for i in range(len(As))]
    Gs += [(As[i] @ X - Bs[i] @ Ms[j] + As[j] @ X - Bs[j] @ Ms[i]) / 2 for i, j in pairs]
    cons = [X >> np.eye(n), X << 1e4 * np.eye(n), t <= 1]
    for G in Gs:
        L = cp.bmat([[X, G.T], [G, X]])
        cons.append((L + L.T) / 2 >> t * np.eye(2 * n))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cp.Problem(cp.Maximize(t), cons).solve(solver="CLARABEL")
    return float(t.value)


def test_synthesis_verdict_does_not_depend_on_the_state_units():
    """Random 2-rule discrete models (spectral radius 1.2, one input) in the units x~ = diag(10^(k (i - c))) x,
    k = -3..3 (state ratios up to 1e6): synthesize's verdict is the independent formulation's in every units.
    Measured before the discrete path was scaled: 8 of 20 certified by the reference, 3 to 8 by synthesize
    depending on the units (scale=False still shows it)."""
    rng = np.random.default_rng(0)
    verdicts = []
    for trial in range(10):
        n = int(rng.integers(2, 4))
        A0 = rng.normal(size=(n, n))
        A0 *= 1.2 / _rho(A0)
        As, Bs = np.array([A0, A0 + 0.3 * rng.normal(size=(n, n))]), rng.normal(size=(2, n, 1))
        t = _independent_synthesis_margin(As, Bs, [(0, 1)])
        if abs(t) < 1e-2:  # too close to call
            continue
        for k in range(-3, 4):
            d = 10.0 ** (k * (np.arange(n) - (n - 1) / 2))  # x = D x~: A~ = D^-1 A D, B~ = D^-1 B
            At, Bt = As / d[None, :, None] * d[None, None, :], Bs / d[None, :, None]
            ts = tsf.TSModel.from_matrices(list(zip(At, Bt)), memberships=_h, dt=0.1)
            cert = tsf.synthesize(ts).certificate
            assert cert.verified == (t > 0), (trial, k, t, cert.status, cert.reasons[:1])
        verdicts.append(t > 0)
    assert sum(verdicts) >= 3 and len(verdicts) - sum(verdicts) >= 3, verdicts
