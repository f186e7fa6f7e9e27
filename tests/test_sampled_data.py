"""Sampled-data certificates on the continuous model (issue 24, first part): numbers from elsewhere.

- x' = a x + b u(t_k), u = -k x(t_k), constant period T: stable exactly when
  |e^{aT} - (e^{aT} - 1) b k / a| < 1 (by hand; b k T < 2 for a = 0). The
  certified largest period (every sequence with gaps <= T) is below it.
- Two-state LTI loops: the exact limit for constant sampling from the eigenvalues of the sampled closed loop
  (computed here with scipy's expm), never exceeded by the certified aperiodic bound.
- The certificate's conditions rebuilt here from the stored matrices by a different expansion (the Jensen and
  Park terms written out by hand), and the TS loop simulated with the held law and random gaps up to T.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.exceptions import ParameterError

from .test_design_files import DESIGNS, assert_refused
from .test_uncertain_model import FACTORY_DESIGN

_PS = (DESIGNS / "pendulum_sampled.toml").read_text()


def _scalar_limit(a: float, b: float, k: float) -> float:
    """The exact constant-sampling limit of x' = a x - b k x(t_k), by bisection on the hand formula."""
    def stable(T):
        e = np.exp(a * T)
        return abs(e - (e - 1) * b * k / a) < 1 if a != 0 else abs(1 - b * k * T) < 1
    lo, hi = 1e-6, 1e-6
    while stable(hi):
        hi *= 2
    lo = hi / 2
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def _lti_limit(A, B, K) -> float:
    """The exact constant-sampling limit of x' = A x - B K x(t_k): the first T where the sampled loop's spectral
    radius reaches 1 (a fine sweep, then bisection)."""
    n, m = B.shape

    def rho(T):
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = A, B
        E = expm(M * T)
        return max(abs(np.linalg.eigvals(E[:n, :n] - E[:n, n:] @ K)))
    Ts = np.linspace(1e-4, 20.0, 4000)
    bad = next(T for T in Ts if rho(T) >= 1)
    lo, hi = bad - Ts[1] + Ts[0], bad
    for _ in range(50):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if rho(mid) < 1 else (lo, mid)
    return lo


@pytest.mark.parametrize("a, b, k", [(0.0, 1.0, 1.0), (1.0, 1.0, 3.0), (-0.5, 2.0, 1.0)])
def test_scalar_largest_period_is_below_the_exact_limit(a, b, k):
    ts = tsf.TSModel.from_matrices([[[a]]], [[[b]]])
    exact = _scalar_limit(a, b, k)
    found = tsf.max_sampling_period(ts, [[k]])
    assert found.success and found.certificate.verified and found.certificate.family == "sampled-data"
    assert 0.9 * exact < found.period < exact  # measured 0.99 (a = 0), 0.96, 0.97 of the exact limit
    # just past the exact limit the frozen loop is unstable: refused without a solve, and said so
    beyond = tsf.certify(ts, [[k]], sampling_period=1.01 * exact)
    assert not beyond.verified and "unstable" in beyond.reasons[0]


def test_the_classic_two_state_example():
    """x' = [[0, 1], [0, -0.1]] x + [0, 0.1]^T u, u = -[3.75, 11.5] x(t_k): exact constant limit 1.72."""
    A, B, K = np.array([[0.0, 1.0], [0.0, -0.1]]), np.array([[0.0], [0.1]]), np.array([[3.75, 11.5]])
    exact = _lti_limit(A, B, K)
    assert abs(exact - 1.729) < 0.01
    found = tsf.max_sampling_period(tsf.TSModel.from_matrices([A], [B]), K)
    assert 1.5 < found.period < exact  # measured 1.608 (0.866 without the sawtooth term of Fridman 2010)


@pytest.mark.parametrize("seed", range(6))
def test_random_loops_never_certified_beyond_the_constant_sampling_limit(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(2, 2))
    B = rng.normal(size=(2, 1))
    import control
    K = np.asarray(control.lqr(A, B, np.eye(2), np.eye(1))[0])
    found = tsf.max_sampling_period(tsf.TSModel.from_matrices([A], [B]), K, rtol=0.05)
    assert found.success
    assert found.period < _lti_limit(A, B, K)


def _h(x):
    s = np.clip(x[..., 0], -1.0, 1.0)
    return np.stack([(1 + s) / 2, (1 - s) / 2], -1)


TS_A = [np.array([[0.0, 1.0], [1.0, -0.5]]), np.array([[0.0, 1.0], [-1.0, -0.2]])]
TS_B = [np.array([[0.0], [1.0]]), np.array([[0.0], [0.6]])]


def _phi_by_hand(A, Ad, P, P2, P3, R, S, T):
    """Phi of the input-delay functional, its Jensen/Park part expanded entry block by entry block (alpha = 0)."""
    n = A.shape[0]
    Z = np.zeros((n, n))
    b = [[Z] * 4 for _ in range(4)]
    b[0][0] = P2.T @ A + A.T @ P2 - R
    b[0][1] = P2.T @ Ad + R - S
    b[0][2] = S
    b[0][3] = P - P2.T + A.T @ P3
    b[1][1] = -2 * R + S + S.T
    b[1][2] = R - S
    b[1][3] = Ad.T @ P3
    b[2][2] = -R
    b[3][3] = T * T * R - P3 - P3.T
    for i in range(4):
        for j in range(i):
            b[i][j] = b[j][i].T
    return np.block(b)


def _held_run(A_of, B_of, K, h, x0, T, rng, t_final):
    """The TS plant integrated with the PDC law held between random sampling instants (gaps in (0.2 T, T])."""
    t, x, xs = 0.0, np.asarray(x0, dtype=float), [np.asarray(x0, dtype=float)]
    while t < t_final:
        gap = rng.uniform(0.2 * T, T)
        w = h(x)
        u = -sum(w[j] * K[j] @ x for j in range(len(K)))

        def f(_, z):
            hz = h(z)
            return sum(hz[i] * (A_of[i] @ z + B_of[i] @ u) for i in range(len(A_of)))
        x = solve_ivp(f, (0.0, gap), x, rtol=1e-10, atol=1e-12).y[:, -1]
        t += gap
        xs.append(x)
    return np.array(xs)


@pytest.mark.parametrize("alpha, certified", [(0.3, True), (1.4, False)])
def test_scalar_decay_rate_against_the_held_solution_by_hand(alpha, certified):
    """x' = -x(t_k): x(t) = x_k (1 - (t - t_k)) between samples (by hand), so per sample of T = 0.5 the state
    shrinks by 1/2, i.e. a rate of ln 2 / 0.5 = 1.386 at best: 1.4 is refused; 0.3 holds along held runs with
    random gaps."""
    ts = tsf.TSModel.from_matrices([[[0.0]]], [[[1.0]]])
    cert = tsf.certify(ts, [[1.0]], sampling_period=0.5, decay_rate=alpha)
    assert cert.verified is certified
    if not certified:
        assert "decays slower than the rate 1.4" in cert.reasons[0]
        return
    assert cert.decay_rate == alpha
    rng = np.random.default_rng(1)
    t, xk = 0.0, 1.0
    while t < 20.0:
        gap = rng.uniform(0.0, 0.5)
        s = np.linspace(0.0, gap, 50)
        x = xk * (1 - s)
        assert np.all(x ** 2 <= np.exp(-2 * alpha * (t + s)) * (1 + 1e-12))  # P is a scalar: it cancels
        t, xk = t + gap, xk * (1 - gap)


def test_ts_certificate_by_an_independent_expansion_and_by_simulation():
    ts = tsf.TSModel.from_matrices(TS_A, TS_B, memberships=_h)
    K = np.array([[[2.0, 2.0]], [[2.0, 3.0]]])
    found = tsf.max_sampling_period(ts, K, rtol=0.05)
    assert found.success, found.message
    cert = found.certificate
    T = cert.bounds["sampled_data"]["sampling_period"]
    assert T == found.period and "t_(k+1) - t_k <=" in cert.scope
    P = np.asarray(cert.P)
    P2, P3, R, S, U, N = (np.asarray(cert.bounds["sampled_data"][k]) for k in ("P2", "P3", "R", "S", "U", "N"))
    assert np.linalg.eigvalsh(P).min() > 0
    assert np.linalg.eigvalsh(np.block([[R, S], [S.T, R]])).min() > 0
    assert np.linalg.eigvalsh(U).min() > 0
    NG = np.zeros((8, 8))  # N (x - x_tau)^T, its symmetric part doubled: the free-weighting term
    NG[:, 0:2] += N
    NG[:, 2:4] -= N
    for i in range(2):
        for p in range(2):  # every (rule now, gain at the last sample), at tau = 0 and tau = T
            M = _phi_by_hand(TS_A[i], -TS_B[i] @ K[p], P, P2, P3, R, S, T) + NG + NG.T
            at0 = M.copy()
            at0[6:, 6:] += T * U
            assert np.linalg.eigvalsh((at0 + at0.T) / 2).max() < 0
            atT = M + T * N @ np.linalg.solve(U, N.T)  # tau N U^-1 N^T at tau = T (alpha = 0: weight 1)
            assert np.linalg.eigvalsh((atT + atT.T) / 2).max() < 0
    rng = np.random.default_rng(3)
    for x0 in ([0.6, 0.0], [-0.4, 0.8], [0.1, -0.9]):
        xs = _held_run(TS_A, TS_B, K, _h, x0, T, rng, 60.0)
        assert np.linalg.norm(xs[-1]) < 1e-3 * np.linalg.norm(x0)


def test_synthesis_for_an_unstable_plant_and_its_simulation():
    ts = tsf.TSModel.from_matrices(TS_A, TS_B, memberships=_h)
    design = tsf.synthesize(ts, sampling_period=0.3)
    assert design.verified, design.certificate.reasons
    K = np.asarray(design.gains)
    for i in range(2):  # each rule's own loop sampled every T: Schur (an exact discretization, here)
        n, m = 2, 1
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = TS_A[i], TS_B[i]
        E = expm(M * 0.3)
        assert max(abs(np.linalg.eigvals(E[:n, :n] - E[:n, n:] @ K[i]))) < 1
    xs = _held_run(TS_A, TS_B, K, _h, [0.5, -0.5], 0.3, np.random.default_rng(0), 60.0)
    assert np.linalg.norm(xs[-1]) < 1e-3


def test_the_file_is_rechecked_and_a_longer_period_fails(tmp_path, capsys):
    ts = tsf.TSModel.from_matrices([[[0.0]]], [[[1.0]]])
    cert = tsf.certify(ts, [[1.0]], sampling_period=0.9)
    assert cert.verified
    path = tmp_path / "c.json"
    cert.write_json(path)
    assert main(["verify", str(path)]) == 0
    doc = json.loads(path.read_text())
    longer = json.loads(json.dumps(doc))
    longer["bounds"]["sampled_data"]["sampling_period"] = 1.8  # twice the period proved
    longer["scope"] = longer["scope"].replace("<= 0.9 s", "<= 1.8 s")
    path.write_text(json.dumps(longer))
    assert main(["verify", str(path)]) == 1
    claims = json.loads(json.dumps(doc))
    claims["scope"] = claims["scope"].replace("<= 0.9 s", "<= 1.8 s")  # the scope claims more than the LMIs
    path.write_text(json.dumps(claims))
    assert main(["verify", str(path)]) == 1
    capsys.readouterr()


def test_a_scope_that_claims_more_than_the_lmis_fails(tmp_path, capsys):
    """A second period appended to a sampled-data scope, or a sampled-data clause appended to a continuous PDC
    certificate's scope: both claim a law the file's LMIs do not prove, and verify fails."""
    ts = tsf.TSModel.from_matrices([[[0.0]]], [[[1.0]]])
    path = tmp_path / "c.json"
    sampled = tsf.certify(ts, [[1.0]], sampling_period=0.5)
    doc = json.loads(sampled.to_json())
    doc["scope"] += "; and t_(k+1) - t_k <= 5 s"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 1
    continuous = json.loads(tsf.certify(ts, [[1.0]]).to_json())
    continuous["scope"] += "; " + sampled.scope[sampled.scope.index("under the sampled-data law"):]
    path.write_text(json.dumps(continuous))
    assert main(["verify", str(path)]) == 1
    capsys.readouterr()


def test_tied_gains_of_an_uncertain_model():
    """Premises for the law, parameter vertices for nobody: one gain per premise, synthesized for the sampled loop
    and checked, for every vertex, on each frozen (rule, gain) pair's exact sampled loop."""
    B = np.array([[0.0], [1.0]])

    def build(p):
        A = [np.array([[p["a"], 1.0], [-1.0 + 2 * p["a"], -1.0]]), np.array([[p["a"] - 1.0, 1.0], [2.0, -0.5]])]
        return tsf.TSModel.from_matrices(A, [B], memberships=_h)

    ts = tsf.uncertain_model(build, tsf.ParameterBox.of({"a": (0.0, 1.0)}, {"a": 0.5}))
    design = tsf.synthesize(ts, sampling_period=0.1)
    assert design.verified, design.certificate.reasons
    K = np.asarray(design.gains)
    premise_of = list(ts.premise_of)
    assert all(np.array_equal(K[j], K[premise_of.index(premise_of[j])]) for j in range(ts.n_rules))  # tied
    law = tsf.pdc_iosystem(ts, K[[premise_of.index(p) for p in sorted(set(premise_of))]], dt=0.1)
    assert law.dt == 0.1
    for A, Bi, Kj in zip(ts.As, ts.Bs, K):
        M = np.zeros((3, 3))
        M[:2, :2], M[:2, 2:] = A, Bi
        E = expm(M * 0.1)
        assert max(abs(np.linalg.eigvals(E[:2, :2] - E[:2, 2:] @ Kj))) < 1


def test_what_the_family_refuses():
    ts = tsf.TSModel.from_matrices([[[0.0]]], [[[1.0]]])
    with pytest.raises(ParameterError, match="saturation"):
        tsf.certify(ts, [[1.0]], sampling_period=0.5, saturation=1.0)
    with pytest.raises(ParameterError, match='decay_rate="max" has no form with sampling_period'):
        tsf.certify(ts, [[1.0]], sampling_period=0.5, decay_rate="max")
    with pytest.raises(ParameterError, match="sampling_period"):
        tsf.certify(ts, [[1.0]], sampling_period=-0.5)
    with pytest.raises(ParameterError, match="sampling_period"):
        tsf.certify(ts, [[1.0]], sampling_period=float("nan"))
    disturbed = tsf.TSModel.from_matrices([[[-1.0]]], [[[1.0]]], E=[[1.0]], w_max=1.0)
    with pytest.raises(ParameterError, match="disturbance"):
        tsf.certify(disturbed, [[1.0]], sampling_period=0.5)
    digital = tsf.discretize(ts, 0.1)
    with pytest.raises(ParameterError, match="discrete-time"):
        tsf.certify(digital, [[1.0]], sampling_period=0.5)


def test_the_sampled_pendulum_design_is_judged_on_the_continuous_plant(tmp_path, capsys):
    """designs/pendulum_sampled.toml: the held law at T = 0.05 s on the true pendulum, every covered run judged
    and agreeing; the file verifies; independently, each rule's own loop sampled every T is Schur (expm here),
    and the true plant under random gaps up to T (jitter) from the certified set's edge stays in x^T P x <= c."""
    assert main(["design", str(DESIGNS / "pendulum_sampled.toml"), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    doc = json.loads((tmp_path / "certificate.json").read_text())
    assert doc["verified"] and doc["family"] == "sampled-data" and doc["kind"] == "lyapunov-krasovskii"
    val = doc["validation"]
    assert val["verdict"] == "agrees" and val["contradicts"] == 0 and val["not_covered"] == 0
    assert "verdict: certified; validation agrees" in out
    jittered = [r for r in val["runs"] if "jittered sampling" in r["source"]]
    assert len(jittered) == len(val["runs"]) // 2 > 0 and all(r["verdict"] == "agrees" for r in jittered)
    assert main(["verify", str(tmp_path / "certificate.json")]) == 0
    capsys.readouterr()
    T = doc["bounds"]["sampled_data"]["sampling_period"]
    assert T == 0.05
    ts, plant = tsf.pendulum_sector_model(np.radians(60.0), 2.0)
    K, P = np.array(doc["gains"]), np.array(doc["P"])
    for A, B, Ki in zip(ts.As, ts.Bs, K):
        E = expm(np.block([[A, B], [np.zeros((1, 3))]]) * T)
        assert max(abs(np.linalg.eigvals(E[:2, :2] - E[:2, 2:] @ Ki))) < 1
    c = doc["region_of_attraction"]["level"]
    rng = np.random.default_rng(7)
    h = ts.memberships
    for angle in np.linspace(0, 2 * np.pi, 6, endpoint=False):
        d = np.array([np.cos(angle), np.sin(angle)])
        x = d * np.sqrt(c * (1 - 1e-6) / (d @ P @ d))  # on the certified set's boundary
        t, V0 = 0.0, x @ P @ x
        while t < 6.0:
            gap = rng.uniform(0.2 * T, T)
            u = -np.einsum("j,jmn,n->m", h(x), K, x)
            x = solve_ivp(lambda s, z: plant.dynamics(s, z, u), (0.0, gap), x, rtol=1e-10, atol=1e-12).y[:, -1]
            t += gap
            assert x @ P @ x <= V0 * np.exp(-2 * 0.5 * t) * (1 + 1e-6)  # the certified decay rate 0.5
        assert np.linalg.norm(x) < 1e-2


@pytest.mark.parametrize("text, match", [
    (_PS.replace("omega_max = 2.0", "omega_max = 2.0\ndt = 0.05"), "model.dt does not apply with gains.sampling_period"),
    (_PS.replace("decay_rate = 0.5", "decay_rate = 'max'"), "gains.decay_rate = \"max\" is not available with "
                                                           "gains.sampling_period"),
    (_PS.replace("sampling_period = 0.05", "sampling_period = -1.0"), "gains.sampling_period must be > 0"),
    (_PS.replace("sampling_period = 0.05", "sampling_period = 10.0"), "shorter than one sampling period"),
    (_PS.replace('method = "synthesis"', 'method = "rulewise-lqr"\nQ = [1, 1]\nR = [1]'),
     "gains.sampling_period applies to gains.method = 'synthesis' only"),
    (FACTORY_DESIGN.replace("decay_rate = 0.2", "decay_rate = 0.2\nsampling_period = 0.1"),
     "gains.sampling_period does not apply with an [uncertainty] table"),
    ("[model]\ntype = 'friction-bounds'\n[gains]\nmethod = 'synthesis'\nsampling_period = 0.01\n",
     "model.type = 'friction-bounds' has a disturbance E w, which the sampled-data certificate does not cover"),
])
def test_bad_sampled_design_keys_are_refused(text, match, tmp_path, capsys):
    assert_refused(text, match, tmp_path, capsys)


def test_the_certified_digital_law_exported_to_python_control():
    """The exported law at dt = T, closed with python-control's own ZOH discretization of the plant (c2d):
    its poles are inside the unit circle (the classic loop, certified at T = 0.8 s); the PDC export evaluates
    -sum_j h_j(x) K_j x (numpy, here) at random states."""
    import control

    A, B, K = np.array([[0.0, 1.0], [0.0, -0.1]]), np.array([[0.0], [0.1]]), np.array([[3.75, 11.5]])
    ts = tsf.TSModel.from_matrices([A], [B])
    cert = tsf.certify(ts, K, sampling_period=0.8)
    assert cert.verified
    law = tsf.pdc_iosystem(ts, K, dt=0.8)
    assert law.dt == 0.8 and np.allclose(law.D, -K)
    plant = control.c2d(control.ss(A, B, np.eye(2), 0), 0.8)
    closed = control.feedback(plant, control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), K, dt=0.8))
    assert max(abs(control.poles(closed))) < 1
    pdc = tsf.TSModel.from_matrices(TS_A, TS_B, memberships=_h)
    Ks = np.array([[[2.0, 2.0]], [[2.0, 3.0]]])
    sys = tsf.pdc_iosystem(pdc, Ks, dt=0.05)
    assert sys.isdtime() and sys.dt == 0.05 and sys.nstates == 0
    rng = np.random.default_rng(0)
    for x in rng.uniform(-1, 1, (5, 2)):
        w = _h(x)
        assert np.allclose(sys.output(0.0, [], x), -(w[0] * Ks[0] @ x + w[1] * Ks[1] @ x))
    with pytest.raises(ParameterError, match="not the period"):
        tsf.pdc_iosystem(tsf.discretize(ts, 0.1), K, dt=0.2)


def test_an_input_bound_on_the_sampled_loop_holds_along_held_runs(tmp_path):
    """input_bound=mu with sampling_period: the certified set shrinks to where every held gain keeps
    |u| <= mu (x(t_k)^T P x(t_k) <= V(t_k) <= V(0)); runs of the true plant from its boundary under the held law,
    sampled every T and with random gaps, keep |u| <= mu; a file claiming a tighter bound fails verify."""
    m, k, k3, c = 0.5, 2.0, 200.0, 0.1

    def f(t, x, u):
        q, w = x[..., 0], x[..., 1]
        return np.stack([w, (-k * q - k3 * q**3 - c * w + u[..., 0]) / m], axis=-1)
    plant = tsf.NonlinearPlant(f, ["q", "w"], ["F"])
    q2 = tsf.SchedulingVariable("q2", lambda x: x[..., 0] ** 2, ("q",))
    lpv = tsf.QuasiLPV(np.array([[0.0, 1.0], [-k / m, -c / m]]), np.array([[0.0], [1.0 / m]]),
                       (np.array([[0.0, 0.0], [-k3 / m, 0.0]]),), (np.zeros((2, 1)),), (q2,), ("q", "w"), ("F",))
    ts = tsf.sector_model(lpv, {"q": (-0.3, 0.3), "w": (-1.5, 1.5)})
    T, mu = 0.05, 2.0
    K = tsf.synthesize(ts, sampling_period=T, decay_rate=0.5).gains
    free = tsf.certify(ts, K, sampling_period=T)
    cert = tsf.certify(ts, K, sampling_period=T, input_bound=mu)
    assert free.verified and cert.verified and cert.input_bound["requested"] == mu
    level = cert.region_of_attraction["level"]
    assert level < free.region_of_attraction["level"]
    L = np.linalg.cholesky(cert.P)
    angles = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    X0 = np.sqrt(0.999 * level) * np.linalg.solve(L.T, np.vstack([np.cos(angles), np.sin(angles)])).T
    law = tsf.PDC(ts, K)
    for times in (None, np.cumsum(np.r_[0.0, np.random.default_rng(1).uniform(T / 2, T, 400)])):
        for x0 in X0:
            run = tsf.simulate(plant, law, 3.0, x0=x0, dt=T, sample_times=times, n_points=301)
            assert np.abs(run.u).max() <= mu * (1 + 1e-9)
    doc = json.loads(cert.to_json())
    doc["input_bound"]["requested"] = mu / 2
    path = tmp_path / "bound.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 1


def test_an_input_bound_that_states_nothing_is_refused(tmp_path):
    """A bound so small that its level underflows, or so large that squaring it overflows, is refused or
    harmless by name (found by a review); a file whose requested bound is made <= 0 is refused by verify."""
    ts = tsf.TSModel.from_matrices([[[0.0]]], [[[1.0]]], region={"x1": (-1.0, 1.0)}, exact=True)
    with pytest.raises(ParameterError, match="leaves no certified set"):
        tsf.certify(ts, [[1.0]], sampling_period=0.5, input_bound=1e-300)
    big = tsf.certify(ts, [[1.0]], sampling_period=0.5, input_bound=1e300)
    assert big.verified and big.input_bound["achieved"] <= 1e300
    doc = json.loads(big.to_json())
    for value in (-2.0, 0.0):
        doc["input_bound"]["requested"] = value
        path = tmp_path / "bound.json"
        path.write_text(json.dumps(doc))
        assert main(["verify", str(path)]) != 0
