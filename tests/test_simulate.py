"""The shared simulator against an independent tight-tolerance integration."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tsfuzzy as tsf

from .test_plants import servo_eq5


def reference_pid_servo(kp, Ti, Td, N, xd, t_eval):
    """PID (derivative on the filtered measurement) + eq. (5), written here, Radau at rtol 1e-11."""

    def f(t, y):
        x, I, yf = y[:4], y[4], y[5]
        e = xd - x[0]
        u = kp * e + I - kp * N * (x[0] - yf)
        return np.concatenate([servo_eq5(x, u), [kp / Ti * e, N * (x[0] - yf) / Td]])

    sol = solve_ivp(f, (0, t_eval[-1]), np.zeros(6), method="Radau", t_eval=t_eval, rtol=1e-11, atol=1e-14)
    return sol.y[:4].T


@pytest.mark.parametrize("method, opts, tol", [("lsoda", dict(rtol=1e-8), 1e-7),
                                               ("radau", dict(rtol=1e-8), 1e-7),
                                               ("rk4", dict(step=2e-4), 1e-6)])
def test_methods_match_independent_reference(method, opts, tol):
    t_final, xd = 1.0, 0.05
    sim = tsf.simulate(tsf.Servo.seed("lugre"), tsf.PID(1000.0, 0.3, 0.02), t_final, reference=xd,
                       method=method, n_points=101, **opts)
    ref = reference_pid_servo(1000.0, 0.3, 0.02, 10.0, xd, sim.t)
    assert np.max(np.abs(sim.state("x") - ref[:, 0])) < tol
    # recorded friction is the LuGre force on the trajectory
    f = tsf.LuGre.seed()
    np.testing.assert_allclose(sim.friction, f.force(ref[:, 1], ref[:, 3]), atol=1e-3 * f.Fs + 50 * tol * 1e4)


def test_batch_of_initial_states_equals_single_runs(rng):
    plant = tsf.Servo.seed("lugre")
    X0 = np.zeros((4, 4))
    X0[:, 0] = rng.uniform(-0.05, 0.05, 4)
    batch = tsf.simulate(plant, tsf.PID(1000.0, 0.3, 0.02), 0.5, x0=X0, reference=0.02, rtol=1e-9, n_points=51)
    assert batch.x.shape == (4, 51, 4) and batch.u.shape == (4, 51, 1) and batch.friction.shape == (4, 51)
    for k in range(4):
        one = tsf.simulate(plant, tsf.PID(1000.0, 0.3, 0.02), 0.5, x0=X0[k], reference=0.02, rtol=1e-9, n_points=51)
        np.testing.assert_allclose(batch.x[k], one.x, atol=1e-6 * 0.05)


def test_batch_of_setpoints_and_of_parameters():
    plant = tsf.Servo.seed("lugre")
    sims = tsf.simulate(plant, tsf.PID(1000.0, 0.3, 0.02), 0.3, reference=np.array([0.01, 0.02, 0.05]), n_points=31)
    assert sims.state("x").shape == (3, 31)
    one = tsf.simulate(plant, tsf.PID(1000.0, 0.3, 0.02), 0.3, reference=0.02, n_points=31)
    np.testing.assert_allclose(sims.state("x")[1], one.state("x"), atol=1e-7)
    # a batch of plants: the mass as an array of parameters
    masses = np.array([0.5, 1.0, 2.0])
    batch = tsf.simulate(tsf.Servo(tsf.LuGre.seed(), tsf.DCMotor.seed(), mass=masses), tsf.PID(1000.0, 0.3, 0.02),
                         0.3, reference=0.02, n_points=31, rtol=1e-9)
    heavy = tsf.simulate(tsf.Servo(tsf.LuGre.seed(), tsf.DCMotor.seed(), mass=2.0), tsf.PID(1000.0, 0.3, 0.02),
                         0.3, reference=0.02, n_points=31, rtol=1e-9)
    np.testing.assert_allclose(batch.state("x")[2], heavy.state("x"), atol=1e-7)


def test_divergence_names_time_and_state():
    plant = tsf.FrictionMass(tsf.CoulombViscous(0.0, 0.0), 1.0)
    unstable = tsf.StateFeedback([[-1.0, 0.0]])  # u = +x: x grows like cosh
    with pytest.raises(tsf.SimulationError, match=r"t = .* state 'x'"):
        tsf.simulate(plant, unstable, 100.0, x0=[1.0, 0.0], max_abs=1e6)


def test_bad_arguments_are_quoted():
    plant = tsf.Servo.seed()
    with pytest.raises(ValueError, match="'euler'"):
        tsf.simulate(plant, None, 1.0, method="euler")
    with pytest.raises(ValueError, match="step"):
        tsf.simulate(plant, None, 1.0, method="rk4")
    with pytest.raises(ValueError, match="t_final"):
        tsf.simulate(plant, None, -1.0)


@pytest.mark.parametrize("friction", ["lugre", "stribeck"])
def test_float_fast_path_equals_the_vector_path(friction):
    """One trajectory with lsoda uses the float formulas; they must be the numpy ones."""
    plant = tsf.Servo(tsf.Stribeck.seed(karnopp_velocity=1e-4) if friction == "stribeck" else tsf.LuGre.seed(),
                      tsf.DCMotor.seed())
    x = plant.equilibrium(0.0)
    x[1] = 0.05
    u = [12.0]
    f = plant.scalar_dynamics()
    np.testing.assert_allclose(f(0.0, list(x), u), plant.dynamics(0.0, x, u), rtol=1e-14)
    pid = tsf.PID(1000.0, 0.3, 0.02, u_max=150.0, setpoint_rate=0.5).bind(plant)
    xc = [0.3, 0.001, 0.002, 0.0]
    ref = (0.01, 0.0, 0.0, 0.0)
    u_s, r_s = pid.scalar_law()(0.0, list(x), xc, ref)
    np.testing.assert_allclose(u_s, pid.output(0.0, x, np.array(xc), ref), rtol=1e-14)
    np.testing.assert_allclose(r_s, pid.derivative(0.0, x, np.array(xc), ref), rtol=1e-14)
    if friction == "lugre":
        a = tsf.simulate(plant, tsf.PID(1000.0, 0.3, 0.02), 0.5, reference=0.02, rtol=1e-9, n_points=51)
        b = tsf.simulate(plant, tsf.PID(1000.0, 0.3, 0.02), 0.5, reference=0.02, rtol=1e-9, n_points=51, fast=False)
        np.testing.assert_allclose(a.x, b.x, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("friction, switching", [("lugre", "sign"), ("lugre", "tanh"), ("stribeck", "sat")])
def test_float_path_of_sliding_mode_and_rk4_equal_the_vector_path(friction, switching):
    plant = tsf.Servo.seed(friction)
    smc = tsf.SlidingMode(20.0, 20.0, 5.0, switching=switching, width=0.05, u_max=200.0).bind(plant)
    x = plant.equilibrium(0.0)
    x[1], x[2] = 0.03, 2.0
    ref = (0.01, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(smc.scalar_law()(0.0, list(x), [], ref)[0], smc.output(0.0, x, np.zeros(0), ref),
                               rtol=1e-13)
    if friction == "stribeck":
        return  # sgn's jump amplifies one-ulp differences of exp between numpy and libm: laws compared above
    kw = dict(reference=0.01, method="rk4", step=2e-4, n_points=51)
    a = tsf.simulate(plant, tsf.SlidingMode(20.0, 20.0, 5.0, switching=switching), 0.2, **kw)
    b = tsf.simulate(plant, tsf.SlidingMode(20.0, 20.0, 5.0, switching=switching), 0.2, fast=False, **kw)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-9, atol=1e-12)
