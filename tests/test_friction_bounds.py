"""The bounded-friction model of the LuGre servo: every bound attacked on simulated trajectories."""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.models.friction_bounds import friction_disturbance_model


def trajectories():
    """Simulated LuGre servo runs that work the friction hard: PID steps, a chirp, random voltages."""
    plant = tsf.Servo.seed("lugre")
    runs = [tsf.simulate(plant, tsf.PID(1000.0, 0.3, 0.02), 2.0, reference=np.array([0.001, 0.05, -0.1]),
                         n_points=4001)]
    chirp = lambda t, x, r: (80 * np.sin(2 * np.pi * (0.5 + 5 * t) * t) + 0 * x[..., 0])[..., None]
    runs.append(tsf.simulate(plant, chirp, 2.0, n_points=8001, rtol=1e-8))
    rng = np.random.default_rng(7)
    levels = rng.uniform(-150, 150, 40)
    steps = lambda t, x, r: (levels[np.minimum((np.asarray(t) / 0.05).astype(int), 39)] + 0 * x[..., 0])[..., None]
    runs.append(tsf.simulate(plant, steps, 2.0, n_points=8001, method="rk4", step=5e-5))
    return plant, runs


@pytest.fixture(scope="module")
def runs():
    return trajectories()


def test_bristle_force_and_uncertainty_stay_in_their_bounds(runs):
    plant, sims = runs
    fr = plant.friction
    for sim in sims:
        v, z = sim.state("v"), sim.state("z")
        assert np.max(np.abs(fr.sigma0 * z)) <= fr.Fs * (1 + 1e-9)
        delta_v = fr.sigma1 * fr.theta(v) * z  # the term written as delta * v
        assert np.all(np.abs(delta_v) <= fr.sigma1 * fr.Fs / fr.Fc * np.abs(v) * (1 + 1e-9) + 1e-12)
        assert np.max(np.abs(v)) > 0.05  # the runs do leave the stiction region


def test_the_model_with_the_actual_w_and_delta_is_the_plant(runs):
    plant, sims = runs
    fr = plant.friction
    ts = friction_disturbance_model(plant)
    dmax = ts.info["delta_max"]
    for sim in sims[:1]:
        X = sim.x.reshape(-1, 4)
        U = sim.u.reshape(-1, 1)
        v, z = X[:, 1], X[:, 3]
        w = fr.sigma0 * z
        delta = np.where(v != 0, fr.sigma1 * fr.sigma0 * z * np.sign(v) / fr.g(v), 0.0)
        lam = (delta + dmax) / (2 * dmax)  # weights of the two vertices
        assert np.all((lam >= -1e-12) & (lam <= 1 + 1e-12))
        A = (1 - lam)[:, None, None] * ts.rules[0].A + lam[:, None, None] * ts.rules[1].A
        xe = X[:, :3]
        model = np.einsum("kij,kj->ki", A, xe) + U @ ts.rules[0].B.T + w[:, None] * ts.E.T
        np.testing.assert_allclose(model, plant.dynamics(0, X, U)[:, :3], rtol=1e-9, atol=1e-6)


def test_certified_bound_holds_on_the_true_plant():
    plant = tsf.Servo.seed("lugre")
    design = tsf.synthesize(friction_disturbance_model(plant), output="x", input_bound=300.0)
    cert = design.certificate
    assert cert.verified
    bound = cert.bounds["outputs"]["x"]
    assert 1e-5 < bound < 2e-3  # the orientation: about 0.5 mm
    K = np.hstack([design.gains[0], np.zeros((1, 1))])
    sp = np.geomspace(1e-3, 0.1, 6)
    sim = tsf.simulate(plant, tsf.StateFeedback(K), 1.5, reference=sp, n_points=301)
    assert np.all(np.abs(sim.state("x")[:, -1] - sp) <= bound)


def test_input_bound_along_the_whole_trajectory_from_x0():
    """With x0 given, |u| <= 300 V holds on the invariant set {V <= L} through x0: checked on the true plant."""
    plant = tsf.Servo.seed("lugre")
    step = 2e-3
    design = tsf.synthesize(friction_disturbance_model(plant), output="x", input_bound=300.0, x0=[-step, 0.0, 0.0],
                            backend="direct")
    cert = design.certificate
    assert cert.verified and cert.input_bound["achieved"] <= 300.0 * (1 + 1e-6)
    K = np.hstack([design.gains[0], np.zeros((1, 1))])
    sim = tsf.simulate(plant, tsf.StateFeedback(K), 3.0, reference=np.array([step, -step, step / 2]), n_points=3001)
    assert np.max(np.abs(sim.u)) <= 300.0
    assert np.all(np.abs(sim.state("x")[:, -1] - sim.reference[:, -1]) <= cert.bounds["outputs"]["x"])
