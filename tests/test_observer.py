"""Observer-based PDC (issue 23, first part): the joint loop of a TS observer and the PDC law on its estimate.

Numbers from elsewhere: the separation principle of one rule (eigenvalues by
numpy), an observer gain by pole placement by hand (and python-control's
``place``), the joint conditions rebuilt in the test from the plant and
observer equations in (x, x_hat) coordinates (not the library's (x, e) form),
and simulations of the loop with a wrong initial estimate.
"""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.exceptions import ParameterError, ShapeError
from tsfuzzy.interop import ts_plant

DOUBLE = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])  # x1' = x2, x2' = u
K_HAND = np.array([[1.0, 2.0]])  # s^2 + 2 s + 1: both poles at -1
L_HAND = np.array([[5.0], [6.0]])  # A - L C = [[-5, 1], [-6, 0]]: s^2 + 5 s + 6, poles -2 and -3


def _two_rules(seed: int):
    """A random 2-rule, 2-state model whose memberships depend on x1 (measured) only."""
    rng = np.random.default_rng(seed)
    A = np.array([[[0.0, 1.0], [1.0, -0.5]]] * 2)  # x1' = x2, an unstable mechanical pair
    A[1, 1] += 0.3 * rng.normal(size=2)  # the rules differ by a random 30 % or so
    A[0, 1] += 0.3 * rng.normal(size=2)
    B = np.array([[[0.0], [1.0]], [[0.0], [1.0 + 0.3 * rng.random()]]])

    def h(x):
        w = 0.5 * (1 + np.tanh(np.asarray(x)[..., 0]))
        return np.stack([w, 1 - w], -1)
    return tsf.TSModel.from_matrices(A, B, memberships=h, region={"x1": (-2.0, 2.0), "x2": (-3.0, 3.0)},
                                     exact=True)


def test_pole_placement_by_hand_is_python_controls():
    A, C = DOUBLE.rules[0].A, np.array([[1.0, 0.0]])
    assert np.allclose(control.place(A.T, C.T, [-2.0, -3.0]).T, L_HAND)
    assert np.allclose(np.sort(np.linalg.eigvals(A - L_HAND @ C)), [-3.0, -2.0])


def test_one_rule_separation_and_the_certified_rate():
    """One rule: the joint loop's eigenvalues are eig(A - BK) and eig(A - LC); the rate 0.9 certifies (the
    slowest pole is -1), 1.1 is refused by that eigenvalue, and an unstable observer is refused by its own."""
    from tsfuzzy.certificates.families.observer_based.joint import Premises, joint_loop
    A, B, C = DOUBLE.rules[0].A, DOUBLE.rules[0].B, np.array([[1.0, 0.0]])
    loop = joint_loop([A], [B], C, K_HAND[None], L_HAND[None], Premises.every_rule(1, "measured"))
    lam = np.sort_complex(np.linalg.eigvals(loop.closed(0, 0)))
    expected = np.sort_complex(np.concatenate([np.linalg.eigvals(A - B @ K_HAND), np.linalg.eigvals(A - L_HAND @ C)]))
    assert np.allclose(lam, expected, atol=1e-6)
    cert = tsf.certify(DOUBLE, K_HAND, measured=["x1"], observer_gains=L_HAND, decay_rate=0.9)
    assert cert.verified and cert.family == "observer-based" and cert.decay_rate == 0.9
    assert cert.state_names == ("x1", "x2", "e_x1", "e_x2")
    too_fast = tsf.certify(DOUBLE, K_HAND, measured=["x1"], observer_gains=L_HAND, decay_rate=1.1)
    assert not too_fast.verified and "eigenvalue" in too_fast.reasons[0]
    unstable = tsf.certify(DOUBLE, K_HAND, measured=["x1"], observer_gains=[[-1.0], [1.0]])
    assert not unstable.verified and "not Hurwitz" in unstable.reasons[0]


def _xhat_vertices(ts, C, K, L, premises):
    """The closed loop in (x, x_hat), written from the equations: x' = A_i x - B_i K_k x_hat,
    x_hat' = A_j x_hat - B_j K_k x_hat + L_j C (x - x_hat); weights h_i (plant), g_j, g_k (law)."""
    out = {}
    r = ts.n_rules
    for i in range(r):
        for j in range(r):
            if premises == "measured" and j != i:
                continue
            for k in range(r):
                Ai, Bi, Aj, Bj = ts.rules[i].A, ts.rules[i].B, ts.rules[j].A, ts.rules[j].B
                out[i, j, k] = np.block([[Ai, -Bi @ K[k]], [L[j] @ C, Aj - Bj @ K[k] - L[j] @ C]])
    return out


@pytest.mark.parametrize("premises", ["measured", "estimated"])
@pytest.mark.parametrize("seed", [0, 1])
def test_the_joint_certificate_holds_in_the_other_coordinates(seed, premises):
    """The certificate's P, moved to (x, x_hat) by T = [[I, 0], [I, -I]], satisfies every double-sum
    condition written there from the equations (numpy eigenvalues; Wang-Tanaka-Griffin pairs)."""
    ts = _two_rules(seed)
    design = tsf.synthesize(ts, measured=["x1"], premises=premises, decay_rate=0.2)
    assert design.verified, design.certificate.reasons
    cert = design.certificate
    assert cert.bounds["observer"]["premises"] == premises
    n = 2
    T = np.block([[np.eye(n), np.zeros((n, n))], [np.eye(n), -np.eye(n)]])  # (x, e) = T (x, x_hat)
    P = T.T @ cert.P @ T
    C = np.array([[1.0, 0.0]])
    G = _xhat_vertices(ts, C, design.gains, design.observer_gains, premises)
    he = lambda M: M.T @ P + P @ M + 0.4 * P  # noqa: E731  (2 alpha P, alpha = 0.2)
    worst = []
    if premises == "measured":  # sum_i sum_k h_i h_k G(i, i, k)
        worst += [np.linalg.eigvalsh(he(G[i, i, i])).max() for i in range(2)]
        worst.append(np.linalg.eigvalsh(he(G[0, 0, 1]) + he(G[1, 1, 0])).max())
    else:  # sum_i h_i sum_j sum_k g_j g_k G(i, j, k)
        for i in range(2):
            worst += [np.linalg.eigvalsh(he(G[i, j, j])).max() for j in range(2)]
            worst.append(np.linalg.eigvalsh(he(G[i, 0, 1]) + he(G[i, 1, 0])).max())
    assert max(worst) < 0
    # and the file is re-checked by tsfuzzy verify
    doc = json.loads(cert.to_json())
    assert doc["family"] == "observer-based"


def test_the_file_is_rechecked_and_tampering_fails(tmp_path):
    cert = tsf.certify(DOUBLE, K_HAND, measured=["x1"], observer_gains=L_HAND, decay_rate=0.5)
    path = tmp_path / "observer.json"
    cert.write_json(path)
    assert main(["verify", str(path)]) == 0
    doc = json.loads(cert.to_json())
    for key, value in (("observer_gains", [[[-1.0], [1.0]]]), ("premises", "estimated"), ("gains", [[[0.0, 0.0]]])):
        bad = json.loads(json.dumps(doc))
        bad["bounds"]["observer"][key] = value
        path.write_text(json.dumps(bad))
        assert main(["verify", str(path)]) != 0, key
    # a state-feedback certificate whose scope claims the observer-based law
    plain = json.loads(tsf.certify(DOUBLE, K_HAND).to_json())
    plain["scope"] += "; " + cert.scope.split("; ")[-1]
    path.write_text(json.dumps(plain))
    assert main(["verify", str(path)]) == 1


def test_partly_measured_premises_when_the_memberships_need_an_unmeasured_state():
    """The pendulum's exact sector model schedules on omega too (its second scheduling variable): with theta
    alone measured, the factors of theta's variables are measured and omega's estimated; 'measured' is refused
    by name, and 'estimated' treats every factor as unknown."""
    ts, _ = tsf.pendulum_sector_model(np.deg2rad(30), 1.0)
    with pytest.raises(ParameterError, match="omega"):
        tsf.certify(ts, np.zeros((8, 1, 2)), measured=["theta"], observer_gains=np.zeros((2, 1)),
                    premises="measured")
    cert = tsf.certify(ts, np.zeros((8, 1, 2)), measured=["theta"], observer_gains=np.zeros((2, 1)))
    assert not cert.verified and "premises partly measured" in cert.scope
    cert = tsf.certify(ts, np.zeros((8, 1, 2)), measured=["theta"], observer_gains=np.zeros((2, 1)),
                       premises="estimated")
    assert not cert.verified and "(premises estimated" in cert.scope
    two = tsf.pendulum_two_rule_model()  # premise theta only
    cert = tsf.certify(two, np.zeros((2, 1, 2)), measured=["theta"], observer_gains=np.zeros((2, 1)))
    assert not cert.verified and "premises measured" in cert.scope  # (zero gains: an unstable vertex)


def test_bad_input_is_refused_by_name():
    with pytest.raises(ParameterError, match="'y' is not a state"):
        tsf.certify(DOUBLE, K_HAND, measured=["y"], observer_gains=L_HAND)
    with pytest.raises(ShapeError, match="observer_gains"):
        tsf.certify(DOUBLE, K_HAND, measured=["x1"], observer_gains=np.ones((3, 1)))
    with pytest.raises(ShapeError, match="observer_gains"):
        tsf.certify(DOUBLE, K_HAND, measured=["x1"])
    with pytest.raises(ShapeError, match="full row rank"):
        tsf.certify(DOUBLE, K_HAND, measured=[[1.0, 0.0], [2.0, 0.0]], observer_gains=np.ones((2, 2)))
    with pytest.raises(ParameterError, match="designs the observer gains"):
        tsf.synthesize(DOUBLE, measured=["x1"], observer_gains=L_HAND)
    with pytest.raises(ParameterError, match="input_bound"):
        tsf.certify(DOUBLE, K_HAND, measured=["x1"], observer_gains=L_HAND, input_bound=1.0)
    with pytest.raises(ParameterError, match="premises"):
        tsf.certify(DOUBLE, K_HAND, measured=["x1"], observer_gains=L_HAND, premises="some")


@pytest.mark.parametrize("premises", ["measured", "estimated"])
def test_simulated_joint_loop_meets_the_certified_decay(premises):
    """The TS model as the plant, the observer started wrong: V(z(t)) <= e^(-2 alpha t) V(z(0)) along the run
    (a tight-tolerance integration), and the estimation error goes to zero."""
    ts = _two_rules(0)
    design = tsf.synthesize(ts, measured=["x1"], premises=premises, decay_rate=0.2)
    assert design.verified
    P = design.certificate.P
    x0 = np.array([0.4, -0.3])
    law = tsf.ObserverPDC.from_design(design, initial_estimate=[-0.2, 0.3])
    sim = tsf.simulate(ts_plant(ts), law, 15.0, x0=x0, rtol=1e-10, method="radau", n_points=301)
    z = np.hstack([sim.x, sim.x - sim.controller_states])
    V = np.einsum("ti,ij,tj->t", z, P, z)
    assert np.all(V <= np.exp(-0.4 * sim.t) * V[0] * (1 + 1e-6) + 1e-12)
    assert np.linalg.norm(z[-1]) < 1e-2 * np.linalg.norm(z[0])
    assert sim.controller_states.shape == sim.x.shape  # the estimate is the controller's state


def test_the_law_reads_only_the_measured_output():
    """Changing the unmeasured state of the plant changes nothing the controller computes at that instant."""
    ts = _two_rules(1)
    design = tsf.synthesize(ts, measured=["x1"], decay_rate=0.2)
    law = tsf.ObserverPDC.from_design(design).bind(ts_plant(ts))
    xc = np.array([0.1, -0.2])
    ref = (0.0, 0.0, 0.0, 0.0)
    a = law.output(0.0, np.array([0.3, 0.5]), xc, ref), law.derivative(0.0, np.array([0.3, 0.5]), xc, ref)
    b = law.output(0.0, np.array([0.3, -2.0]), xc, ref), law.derivative(0.0, np.array([0.3, -2.0]), xc, ref)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_the_pendulum_measured_by_its_angle_is_judged_on_the_true_plant(tmp_path, capsys):
    """designs/pendulum_output_feedback.toml: theta measured, the rate estimated; every run of the true
    pendulum (the observer started at 0) judged and agreeing; the file verifies. Independently: the true
    plant with the law, from the joint set's edge along a direction not among the validation's, keeps
    z^T P z under the certified envelope, and the law's rate estimate converges to the true rate."""
    from .test_design_files import DESIGNS
    assert main(["design", str(DESIGNS / "pendulum_output_feedback.toml"), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    doc = json.loads((tmp_path / "certificate.json").read_text())
    assert doc["verified"] and doc["family"] == "observer-based"
    rec = doc["bounds"]["observer"]
    assert rec["premises"] == "partly measured" and rec["C"] == [[1.0, 0.0]]
    val = doc["validation"]
    assert val["verdict"] == "agrees" and val["contradicts"] == 0 and val["not_covered"] == 0 and val["runs"]
    assert "verdict: certified; validation agrees" in out
    assert main(["verify", str(tmp_path / "certificate.json")]) == 0
    capsys.readouterr()
    ts, plant = tsf.pendulum_sector_model(np.radians(60.0), 2.0)
    P, c = np.array(doc["P"]), doc["region_of_attraction"]["level"]
    law = tsf.ObserverPDC(ts, rec["gains"], rec["observer_gains"], measured=rec["C"], premises=rec["rule_premises"])
    d = np.array([0.6, -0.8])
    M = np.vstack([np.eye(2), np.eye(2)])
    x0 = d * np.sqrt(0.999 * c / (d @ M.T @ P @ M @ d))  # z0 = (x0, x0) on the boundary: x_hat(0) = 0
    sim = tsf.simulate(plant, law, 6.0, x0=x0, rtol=1e-9, n_points=301)
    z = np.hstack([sim.x, sim.x - sim.controller_states])
    V = np.einsum("ti,ij,tj->t", z, P, z)
    assert np.all(V <= V[0] * np.exp(-1.0 * sim.t) * (1 + 1e-6) + 1e-12)
    assert abs(sim.controller_states[-1, 1] - sim.x[-1, 1]) < 1e-3 * abs(x0).max()


def test_the_design_file_refuses_what_it_would_not_use(tmp_path, capsys):
    from .test_design_files import DESIGNS, assert_refused
    text = (DESIGNS / "pendulum_output_feedback.toml").read_text()
    assert_refused(text.replace('outputs = ["theta"]', 'outputs = ["angle"]'),
                   "measurement.outputs = ['angle']: ['angle'] are not states", tmp_path, capsys)
    assert_refused(text.replace("decay_rate = 0.5", "decay_rate = 0.5\nsaturation = 100.0"),
                   "gains.saturation does not apply with [measurement]", tmp_path, capsys)
    assert_refused(text.replace('outputs = ["theta"]', 'outputs = ["theta"]\nresolution = 1e-6'), "resolution",
                   tmp_path, capsys)


def test_the_law_exported_to_python_control():
    """One rule: the StateSpace law closed with the plant by python-control has the eigenvalues
    eig(A - BK) and eig(A - LC) (separation, numpy); several rules: the NonlinearIOSystem's rate and output are
    the simulated controller's at random points."""
    design = tsf.synthesize(DOUBLE, measured=["x1"], decay_rate=0.5)
    law = tsf.observer_iosystem(design)
    A, B = DOUBLE.rules[0].A, DOUBLE.rules[0].B
    C = np.array([[1.0, 0.0]])
    plant = control.ss(A, B, C, 0, inputs=["u1"], outputs=["y[0]"], states=["x1", "x2"], name="plant")
    loop = control.feedback(plant, law, sign=1)  # u = law(y): the law's output carries its own minus sign
    K, L = design.gains[0], design.observer_gains[0]
    expected = np.concatenate([np.linalg.eigvals(A - B @ K), np.linalg.eigvals(A - L @ C)])
    assert np.allclose(np.sort_complex(np.linalg.eigvals(loop.A)), np.sort_complex(expected), atol=1e-8)
    ts = _two_rules(2)
    design = tsf.synthesize(ts, measured=["x1"], decay_rate=0.2)
    io = tsf.observer_iosystem(design)
    sim_law = tsf.ObserverPDC.from_design(design).bind(ts_plant(ts))
    rng = np.random.default_rng(3)
    for _ in range(5):
        x, x_hat = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        y = np.array([x[0]])
        ref = (0.0, 0.0, 0.0, 0.0)
        assert np.allclose(io.dynamics(0.0, x_hat, y), sim_law.derivative(0.0, x, x_hat, ref))
        assert np.allclose(io.output(0.0, x_hat, y), sim_law.output(0.0, x, x_hat, ref))


def test_a_wrong_record_of_the_premise_states_is_refused():
    """Found by an adversarial review: a scheduling variable declared to depend on x1 that also reads x2 was
    certified 'measured', and a run of the true plant left the certified set. Now sector_model refuses the
    declaration (theta changes with x2 at a sampled point), and a hand-made 'local' model whose region names x1
    while its memberships read x2 is refused by the observer family's own check of the measured factors;
    premises='estimated' still runs."""
    from tsfuzzy.ts.model import Rule
    sv = tsf.SchedulingVariable("th", lambda x: x[..., 0] * np.cos(3.0 * x[..., 1]), ("x1",))
    lpv = tsf.QuasiLPV(np.array([[0.0, 1.0], [1.0, -0.5]]), np.array([[0.0], [1.0]]),
                       (np.array([[0.0, 0.0], [1.0, 0.0]]),), (np.zeros((2, 1)),), (sv,), ("x1", "x2"), ("u",))
    with pytest.raises(ParameterError, match="declared to depend on"):
        tsf.sector_model(lpv, {"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)})
    A = np.array([[[0.0, 1.0], [1.0, -0.5]], [[0.0, 1.0], [2.0, -0.3]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.2]]])

    def h(x):
        w = 0.5 * (1 + np.tanh(np.asarray(x)[..., 1]))  # reads x2
        return np.stack([w, 1 - w], -1)
    ts = tsf.TSModel([Rule(a, b) for a, b in zip(A, B)], memberships=h, kind="local", region={"x1": (-2.0, 2.0)})
    with pytest.raises(ParameterError, match="changes with the unmeasured states"):
        tsf.synthesize(ts, measured=["x1"], decay_rate=0.1)
    cert = tsf.certify(ts, np.ones((2, 1, 2)), measured=["x1"], observer_gains=np.ones((2, 1)), premises="estimated")
    assert "(premises estimated" in cert.scope


def test_the_stated_outputs_must_be_those_of_C(tmp_path):
    """A file certified with both states measured, its outputs text and scope edited to claim x1 alone: the
    re-check derives y from C and fails."""
    cert = tsf.certify(DOUBLE, K_HAND, measured=["x1", "x2"], observer_gains=np.eye(2) * 3.0)
    assert cert.verified
    doc = json.loads(cert.to_json())
    doc["bounds"]["observer"]["outputs"] = "(x1)"
    doc["scope"] = doc["scope"].replace("y = (x1, x2)", "y = (x1)")
    path = tmp_path / "outputs.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 1


def test_an_input_bound_shrinks_the_certified_set_to_where_it_holds(tmp_path):
    """input_bound=mu: the certified set becomes the largest level set on which every gain keeps |u| <= mu;
    runs of the TS plant from its boundary (the observer started wrong) keep the applied |u| <= mu, and a file
    claiming a tighter bound fails verify."""
    ts = _two_rules(0)
    design = tsf.synthesize(ts, measured=["x1"], decay_rate=0.2)
    rec = design.certificate.bounds["observer"]
    cert = tsf.certify(ts, rec["gains"], measured=["x1"], observer_gains=rec["observer_gains"], decay_rate=0.2,
                       input_bound=1.0)
    assert cert.verified and cert.input_bound["requested"] == 1.0
    level = cert.region_of_attraction["level"]
    assert level < design.certificate.region_of_attraction["level"]
    law = tsf.ObserverPDC.from_design(design)
    L = np.linalg.cholesky(cert.P)
    rng = np.random.default_rng(5)
    for _ in range(4):
        d = rng.normal(size=4)
        z0 = np.linalg.solve(L.T, d / np.linalg.norm(d)) * np.sqrt(0.999 * level)  # on the set's boundary
        x0, x_hat0 = z0[:2], z0[:2] - z0[2:]
        run = tsf.simulate(ts_plant(ts), tsf.ObserverPDC.from_design(design, initial_estimate=x_hat0), 10.0,
                           x0=x0, rtol=1e-10, n_points=501)
        assert np.abs(run.u).max() <= 1.0 + 1e-6
    assert law.n_states == 2
    doc = json.loads(cert.to_json())
    doc["input_bound"]["requested"] = 0.5
    path = tmp_path / "bound.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 1
