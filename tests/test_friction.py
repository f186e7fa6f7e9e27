"""Friction models against hand calculations and an independent integration."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tsfuzzy as tsf


@pytest.mark.parametrize(
    "factory, name",
    [
        (lambda: tsf.Stribeck(Fc=10, Fs=5, vs=1e-3, sigma2=4), "Fs"),
        (lambda: tsf.Stribeck(Fc=10, Fs=15, vs=0.0, sigma2=4), "vs"),
        (lambda: tsf.Stribeck(Fc=-1, Fs=15, vs=1e-3, sigma2=4), "Fc"),
        (lambda: tsf.LuGre(sigma0=float("nan"), sigma1=1, sigma2=1, Fc=1, Fs=2, vs=1e-3), "sigma0"),
        (lambda: tsf.LuGre.seed(sigma1=-1.0), "sigma1"),
        (lambda: tsf.CoulombViscous(Fc=1, sigma2=-4), "sigma2"),
        (lambda: tsf.DCMotor.seed(La=0.0), "La"),
    ],
)
def test_bad_parameters_name_the_parameter(factory, name):
    with pytest.raises(tsf.ParameterError, match=name):
        factory()
    with pytest.raises(ValueError):  # a ParameterError is a ValueError
        factory()


def test_seed_values_are_table_1():
    f = tsf.LuGre.seed()
    assert (f.sigma0, f.sigma1, f.sigma2, f.Fc, f.Fs, f.vs, f.delta) == (1e4, 100, 4, 10, 15, 1e-3, 2)
    m = tsf.DCMotor.seed()
    assert m.a == pytest.approx(1.25 / 0.0281) and m.b == pytest.approx(4.58 / 0.0281)
    assert m.c == pytest.approx(1 / 0.0281)


def test_stribeck_curve_by_hand():
    f = tsf.Stribeck.seed()
    vs = 1e-3
    # at v = vs: g = Fc + (Fs - Fc) / e, force = g + sigma2 vs
    assert f.force(vs) == pytest.approx(10 + 5 / math.e + 4 * vs)
    assert f.force(-2 * vs) == pytest.approx(-(10 + 5 * math.exp(-4)) - 8 * vs)
    assert f.force(0.0) == 0.0  # documented choice sgn(0) = 0


def test_karnopp_band_balances_the_applied_force():
    f = tsf.Stribeck.seed(karnopp_velocity=1e-6)
    assert f.force(0.0, applied=5.0) == pytest.approx(5.0)
    assert f.force(0.0, applied=-40.0) == pytest.approx(-15.0)  # break-away force Fs
    assert f.force(0.1, applied=5.0) == pytest.approx(10 + 0.4)
    with pytest.raises(tsf.ParameterError, match="applied"):
        f.force(0.0)


def test_karnopp_mass_sticks_below_breakaway_and_slips_above():
    plant = tsf.FrictionMass(tsf.Stribeck.seed(karnopp_velocity=1e-5), 1.0)
    hold = tsf.simulate(plant, lambda t, x, r: np.full(x.shape[:-1] + (1,), 14.0), 1.0, method="rk4", step=1e-3)
    assert np.max(np.abs(hold.state("x"))) == 0.0
    slip = tsf.simulate(plant, lambda t, x, r: np.full(x.shape[:-1] + (1,), 16.0), 1.0, method="rk4", step=1e-3)
    # above Fs it breaks away and then slides against Fc + sigma2 v < 16 N
    assert slip.state("x")[-1] > 0.5


@pytest.mark.parametrize("v", [-0.05, -2e-3, 5e-4, 1e-3, 0.02, 0.3])
def test_lugre_steady_state_is_the_stribeck_curve(v):
    """Integrate dz/dt = v - sigma0 |v| z / g(v) here, independently, at constant v."""
    s0, s2, Fc, Fs, vs = 1e5, 0.4, 1.0, 1.5, 1e-3
    g = Fc + (Fs - Fc) * math.exp(-((abs(v) / vs) ** 2))
    sol = solve_ivp(lambda t, z: v - s0 * abs(v) * z / g, (0, 50 * g / (s0 * abs(v))), [0.0],
                    method="Radau", rtol=1e-11, atol=1e-15)
    z = sol.y[0, -1]
    f = tsf.LuGre.canudas1995()
    assert f.force(v, z) == pytest.approx(g * math.copysign(1, v) + s2 * v, rel=1e-6)
    assert f.steady_state_force(v) == pytest.approx(g * math.copysign(1, v) + s2 * v, rel=1e-12)


def test_bristle_force_stays_within_fs(rng):
    """|sigma0 z| <= Fs is invariant (Canudas de Wit et al. 1995, property 1)."""
    f = tsf.LuGre.seed()
    z = rng.uniform(-1, 1, 200) * f.Fs / f.sigma0
    dt = 1e-6
    for _ in range(3000):
        v = rng.normal(0, 0.5, z.shape)
        z = z + dt * f.internal_rate(v, z)
        assert np.max(np.abs(f.sigma0 * z)) <= f.Fs * (1 + 1e-9)
