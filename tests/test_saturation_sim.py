"""Actuator saturation in simulate (every path) and the refusal of degenerate time arguments.

The reference for every path is an independent integration written here:
scipy's Radau at tight tolerances on the servo's equations (seed eq. 5 with
Coulomb-viscous friction at Fc = 0, so the right-hand side is smooth apart
from the clip) and on the inverted pendulum's, with np.clip in the RHS.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tsfuzzy as tsf
from tsfuzzy.exceptions import ParameterError

RA, LA, KE, KM, MASS, SIGMA2 = 4.58, 0.0281, 1.25, 1.25, 1.0, 4.0
K = np.array([[2000.0, 60.0, 2.0]])  # u = -K (x - [r, 0, 0]): 20 V at a 1 cm step
U_MAX = 5.0


def servo():
    return tsf.Servo(tsf.CoulombViscous(0.0, SIGMA2), tsf.DCMotor.seed(), mass=MASS)


def servo_reference(x0, r, t_eval, u_max):
    """The servo written out here: x' = v, m v' = Km i - sigma2 v, i' = (-Ke v - Ra i + u) / La."""
    def rhs(t, y):
        x, v, i = y
        u = np.clip(-K[0] @ np.array([x - r, v, i]), -u_max, u_max)
        return [v, (KM * i - SIGMA2 * v) / MASS, (-KE * v - RA * i + u) / LA]

    sol = solve_ivp(rhs, (0.0, t_eval[-1]), x0, method="Radau", t_eval=t_eval, rtol=1e-11, atol=1e-14,
                    max_step=1e-3)
    assert sol.success
    return sol.y.T


def saturated_time_reference(x, r, t, u_max):
    """Time with |u_cmd| > u_max from the reference states, by the trapezoid rule on the same grid."""
    cmd = -(x - np.array([r, 0.0, 0.0])) @ K[0]
    return float(np.trapezoid((np.abs(cmd) > u_max).astype(float), t)) if hasattr(np, "trapezoid") else \
        float(np.trapz((np.abs(cmd) > u_max).astype(float), t))


CASES = [("lsoda", dict(rtol=1e-10), True, 2e-8), ("lsoda", dict(rtol=1e-10), False, 2e-8),
         ("radau", dict(rtol=1e-10), False, 2e-8), ("rk4", dict(step=1e-4), True, 1e-7),
         ("rk4", dict(step=1e-4), False, 1e-7)]


@pytest.mark.parametrize("method, opts, fast, tol", CASES)
def test_one_trajectory_is_clipped_on_every_path(method, opts, fast, tol):
    t_final, r = 0.4, 0.01
    sim = tsf.simulate(servo(), tsf.StateFeedback(K), t_final, reference=r, method=method, n_points=401,
                       u_max=U_MAX, fast=fast, **opts)
    ref = servo_reference([0.0, 0.0, 0.0], r, sim.t, U_MAX)
    np.testing.assert_allclose(sim.x, ref, atol=tol * 10, rtol=0)
    assert abs(sim.x[-1, 0] - ref[-1, 0]) < tol
    # u as applied is the clipped command; the command itself is reported too
    assert np.max(np.abs(sim.u)) <= U_MAX
    np.testing.assert_array_equal(sim.u, np.clip(sim.u_commanded, -U_MAX, U_MAX))
    assert sim.u_commanded[0, 0] == pytest.approx(20.0) and sim.u[0, 0] == U_MAX
    np.testing.assert_array_equal(sim.u_max, [U_MAX])
    ts_ref = saturated_time_reference(ref, r, sim.t, U_MAX)
    assert 0.0 < ts_ref < t_final
    assert sim.saturated_time[0] == pytest.approx(ts_ref, abs=2 * (sim.t[1] - sim.t[0]))
    assert sim.saturated_fraction[0] == pytest.approx(sim.saturated_time[0] / t_final)


def test_without_a_limit_nothing_is_clipped():
    sim = tsf.simulate(servo(), tsf.StateFeedback(K), 0.2, reference=0.01, n_points=201, rtol=1e-10)
    ref = servo_reference([0.0, 0.0, 0.0], 0.01, sim.t, np.inf)
    np.testing.assert_allclose(sim.x, ref, atol=2e-7)
    assert sim.u_max is None and not sim.saturated.any() and sim.saturated_time[0] == 0.0
    assert sim.u[0, 0] == pytest.approx(20.0)


@pytest.mark.parametrize("method, opts", [("lsoda", dict(rtol=1e-10)), ("radau", dict(rtol=1e-10)),
                                          ("rk4", dict(step=1e-4))])
def test_batch_is_clipped_member_by_member(method, opts):
    refs = np.array([0.001, 0.01, -0.02])  # the 1 mm step never saturates (2 V < 5 V)
    sim = tsf.simulate(servo(), tsf.StateFeedback(K), 0.3, reference=refs, method=method, n_points=301,
                       u_max=[U_MAX], **opts)
    assert sim.u.shape == (3, 301, 1) and sim.saturated_time.shape == (3, 1)
    for k, r in enumerate(refs):
        ref = servo_reference([0.0, 0.0, 0.0], r, sim.t, U_MAX)
        np.testing.assert_allclose(sim.x[k], ref, rtol=1e-5, atol=1e-6)
        assert sim.saturated_time[k, 0] == pytest.approx(saturated_time_reference(ref, r, sim.t, U_MAX),
                                                         abs=2e-3)
    assert sim.saturated_time[0, 0] == 0.0 and sim.saturated_time[1, 0] > 0 and sim.saturated_time[2, 0] > 0
    np.testing.assert_array_equal(sim.peak_input[:, 0], np.minimum(np.abs(sim.u_commanded).max(axis=1)[:, 0],
                                                                    U_MAX))


def test_pendulum_on_the_numpy_path_is_clipped():
    """A NonlinearPlant (no float formulas): the inverted pendulum of Wang, Tanaka and Griffin."""
    g, m, M, l = 9.8, 2.0, 8.0, 0.5
    a = 1.0 / (m + M)
    Kp = np.array([[-300.0, -60.0]])  # u = -K x; F enters with a minus sign
    f_max = 40.0

    def rhs(t, y):
        x1, x2 = y
        F = min(max(-(Kp[0] @ y), -f_max), f_max)
        den = 4 * l / 3 - a * m * l * math.cos(x1) ** 2
        return [x2, (g * math.sin(x1) - a * m * l * x2 ** 2 * math.sin(2 * x1) / 2 - a * math.cos(x1) * F) / den]

    x0 = [0.5, 0.0]
    for method, opts in (("lsoda", dict(rtol=1e-10)), ("radau", dict(rtol=1e-10)), ("rk4", dict(step=1e-3))):
        sim = tsf.simulate(tsf.inverted_pendulum(), tsf.StateFeedback(Kp), 3.0, x0=x0,
                           method=method, n_points=301, u_max=f_max, **opts)
        ref = solve_ivp(rhs, (0, 3.0), x0, method="Radau", t_eval=sim.t, rtol=1e-11, atol=1e-13, max_step=1e-2)
        np.testing.assert_allclose(sim.x, ref.y.T, atol=1e-6)
        assert np.max(np.abs(sim.u)) <= f_max and sim.saturated_time[0] > 0.05


@pytest.mark.parametrize("u_max", [0.0, -1.0, float("nan"), float("inf"), True, "5", [1.0, 2.0], [[1.0]], [0.0]])
def test_bad_u_max_is_refused_naming_it(u_max):
    with pytest.raises(ParameterError, match=r"u_max must be a positive finite number or 1 of them") as e:
        tsf.simulate(servo(), tsf.StateFeedback(K), 0.1, u_max=u_max)
    assert repr(u_max) in str(e.value)


@pytest.mark.parametrize("kwargs, match", [
    (dict(method="rk4", step=2.0), r"step = 2 s is longer than t_final = 1 s"),
    (dict(method="rk4", step=0.0), r"step must be a positive finite step"),
    (dict(method="rk4", step=-1e-3), r"step must be a positive finite step .* got -0.001"),
    (dict(method="rk4", step=float("nan")), r"got nan"),
    (dict(method="rk4", step=True), r"got True"),
    (dict(method="rk4"), r"needs a positive step, got step=None"),
    (dict(method="rk4", step=1e-7), r"rk4 steps, more than max_steps"),
    (dict(method="lsoda", step=1e-3), r"step=0.001 applies to method='rk4' only"),
    (dict(method="radau", step=1e-3), r"applies to method='rk4' only"),
    (dict(n_points=1), r"n_points must be an integer >= 2"),
    (dict(n_points=10.5), r"n_points"),
    (dict(rtol=-1.0), r"rtol must be a positive"),
])
def test_degenerate_steps_are_refused(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        tsf.simulate(servo(), None, 1.0, **kwargs)


@pytest.mark.parametrize("t_final", [0.0, -1.0, float("nan"), float("inf"), 1e9, "2", True])
def test_degenerate_t_final_is_refused(t_final):
    with pytest.raises(ParameterError, match="t_final") as e:
        tsf.simulate(servo(), None, t_final)
    assert repr(t_final) in str(e.value) or "1e+09" in str(e.value)


def test_rk4_with_dt_equal_to_t_final_divides_evenly():
    """dt = t_final is still accepted (one step, as asked); the issue's dt > t_final is not."""
    sim = tsf.simulate(servo(), None, 0.5, x0=[0.0, 1.0, 0.0], method="rk4", step=0.5, n_points=2)
    assert sim.t.tolist() == [0.0, 0.5]
