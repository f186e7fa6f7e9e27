"""The classic LuGre experiments of Canudas de Wit et al. (1995) / Olsson and Astrom.

Parameters: sigma0 = 1e5, sigma1 = sqrt(1e5), sigma2 = 0.4, Fc = 1, Fs = 1.5,
vs = 1e-3, m = 1. The reference is the same physics written here and
integrated with Radau at a tight tolerance.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tsfuzzy as tsf

S0, S1, S2, FC, FS, VS = 1e5, math.sqrt(1e5), 0.4, 1.0, 1.5, 1e-3


def lugre_mass(t, y, force):
    x, v, z = y
    g = FC + (FS - FC) * math.exp(-((v / VS) ** 2))
    dz = v - S0 * abs(v) * z / g
    F = S0 * z + S1 * dz + S2 * v
    return [v, force(t, x, v) - F, dz]


def radau(force, t_eval, y0=(0.0, 0.0, 0.0)):
    with np.errstate(over="ignore"):  # scipy's finite-difference Jacobian factor may overflow harmlessly
        sol = _radau(force, t_eval, y0)
    assert sol.success
    return sol.y


def _radau(force, t_eval, y0):
    return solve_ivp(lugre_mass, (0, t_eval[-1]), list(y0), args=(force,), method="Radau",
                     t_eval=t_eval, rtol=1e-10, atol=[1e-12, 1e-12, 1e-15])


PLANT = tsf.FrictionMass(tsf.LuGre.canudas1995(), 1.0)


def ramp_and_hold(peak, t_ramp=5.0):
    return lambda t, x: peak * np.minimum(np.asarray(t) / t_ramp, 1.0)


def test_presliding_below_fs_gives_small_elastic_displacement():
    force = ramp_and_hold(0.95 * FS)
    sim = tsf.simulate(PLANT, lambda t, x, r: (force(t, x) + 0 * x[..., 0])[..., None], 10.0, rtol=1e-9,
                       n_points=201)
    ref = radau(lambda t, x, v: force(t, x), sim.t)
    x = sim.state("x")
    # no break-away: displacement of the order of the bristle deflection F / sigma0 = 1.4e-5 m
    assert np.max(np.abs(x)) < 5 * 0.95 * FS / S0
    assert abs(sim.state("v")[-1]) < 1e-7
    np.testing.assert_allclose(x, ref[0], atol=1e-8)


def test_above_fs_the_mass_breaks_away():
    force = ramp_and_hold(1.05 * FS)
    sim = tsf.simulate(PLANT, lambda t, x, r: (force(t, x) + 0 * x[..., 0])[..., None], 10.0, rtol=1e-9,
                       n_points=201)
    ref = radau(lambda t, x, v: force(t, x), sim.t)
    assert sim.state("x")[-1] > 1.0  # sliding against Fc + sigma2 v < 1.575 N: the mass runs away
    np.testing.assert_allclose(sim.state("x"), ref[0], rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("v0", [2e-3, 1e-2, 0.1])
def test_steady_sliding_force_is_the_stribeck_curve(v0):
    """A stiff spring and damper pulled at constant velocity: at steady state the spring force is the friction."""
    k, c = 1e4, 200.0
    pull = lambda t, x, r: (k * (v0 * t - x[..., 0]) + c * (v0 - x[..., 1]))[..., None]
    sim = tsf.simulate(PLANT, pull, 3.0, rtol=1e-9, n_points=301)
    expected = FC + (FS - FC) * math.exp(-((v0 / VS) ** 2)) + S2 * v0
    assert sim.state("v")[-1] == pytest.approx(v0, rel=1e-4)
    assert sim.friction[-1] == pytest.approx(expected, rel=1e-4)


def slip_starts(t, v, threshold=1e-2):
    above = v > threshold
    return t[1:][above[1:] & ~above[:-1]]


def test_stick_slip_times_and_period_match_the_reference():
    k, vp = 2.0, 0.1
    sim = tsf.simulate(PLANT, lambda t, x, r: (k * (vp * t - x[..., 0]))[..., None], 40.0, rtol=1e-8,
                       n_points=40001)
    ref = radau(lambda t, x, v: k * (vp * t - x), sim.t)
    mine, theirs = slip_starts(sim.t, sim.state("v")), slip_starts(sim.t, ref[1])
    assert len(mine) >= 4 and len(mine) == len(theirs)
    np.testing.assert_allclose(mine, theirs, atol=5e-3)
    period = np.diff(mine)[1:]
    assert np.ptp(period) < 0.01 * period.mean()  # periodic slips
    np.testing.assert_allclose(period.mean(), np.diff(theirs)[1:].mean(), rtol=1e-3)


def test_pid_hunting_limit_cycle():
    """Olsson-Astrom: u = Kp e + Ki int e - Kv v, Kp = 3, Ki = 4, Kv = 6, x_d = 1: hunting, no settling."""
    Kp, Ki, Kv, xd = 3.0, 4.0, 6.0, 1.0
    pid = tsf.PID(Kp, Kp / Ki, Kv / Kp, N=1e3)
    sim = tsf.simulate(PLANT, pid, 200.0, reference=xd, rtol=1e-8, n_points=20001)

    def f(t, y):
        x, v, z, I = y
        e = xd - x
        return lugre_mass(t, y[:3], lambda *_: Kp * e + I - Kv * v) + [Ki * e]

    sol = solve_ivp(f, (0, 200), [0, 0, 0, 0], method="Radau", t_eval=sim.t, rtol=1e-10,
                    atol=[1e-12, 1e-12, 1e-15, 1e-12])
    late = sim.t > 100
    x, xr = sim.state("x")[late], sol.y[0][late]
    assert np.ptp(x) > 0.05  # a sustained oscillation around the setpoint
    assert x.min() < xd < x.max()
    assert np.ptp(x) == pytest.approx(np.ptp(xr), rel=0.02)
    early = (sim.t > 50) & (sim.t < 100)
    assert np.ptp(sim.state("x")[early]) == pytest.approx(np.ptp(x), rel=0.05)  # not decaying
