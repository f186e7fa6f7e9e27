"""Certificates with a saturating actuator, a rate-limited setpoint and a gain bound (issue 9, items 2-4).

Independent checks written here, not through the library's own LMIs:

* the region of attraction of a saturated loop against the polytopic
  (convex hull) formulation of Hu, Lin and Chen (2002), written in cvxpy in
  this file. For one input it certifies the same ellipsoids as the
  generalized sector condition the library uses (Tarbouriech et al. 2011,
  sec. 3.5), so the largest extent along a direction must agree. No
  published number is reproduced: I could not confirm one for an example
  offline, so the independent formulation is the reference;
* the exact region of attraction of a scalar loop, solved by hand:
  x' = a x + b sat(u) with a, b > 0 and |u| <= u_max can be brought back to 0
  exactly from |x| < b u_max / a (beyond it x' > 0 whatever u), and any
  u = -k x with k b > a does so; the certified interval must lie inside it
  and, the sector condition being tight for one state, come within 1e-4 of it;
* the homogeneity of a saturated linear loop: u_max -> c u_max scales the
  region of attraction by exactly c, so certified extents / u_max must not
  depend on u_max over seven decades;
* the saturated closed loop integrated by scipy's Radau at tight tolerances,
  with np.clip in the right-hand side, from points on the certified
  boundary: every run stays in the certified set and meets the bound. The
  LuGre servo is written out here from the seed's Table 1 values.
"""

from dataclasses import replace

import cvxpy as cp
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are

import tsfuzzy as tsf
from tsfuzzy.certificates.core.caveats import caveats
from tsfuzzy.certificates.families.saturated.saturation import certify_saturated, synthesize_saturated
from tsfuzzy.exceptions import ParameterError
from tsfuzzy.models.friction_bounds import SetpointRamp

# an anti-stable plant (eigenvalues 0.6 +- 0.8i): its region of attraction under |u| <= 1 is bounded
A = np.array([[0.6, -0.8], [0.8, 0.6]])
B = np.array([[2.0], [4.0]])
U0 = 1.0


def plant():
    return tsf.TSModel.from_matrices([A], [B])


def lqr_gain():
    return B.T @ solve_continuous_are(A, B, np.eye(2), np.eye(1))


def hu_lin_chen_extent(K, d, u0):
    """Largest beta with beta d in a certified ellipsoid: sat(-K x) in co{-K x, -H x} while |H x| <= u0.

    Hu, Lin, Chen, Systems & Control Letters 45 (2002), Theorem 1 (Z = H X):
    He((A - B K) X) < 0, He(A X - B Z) < 0, [[X, Z^T], [Z, u0^2]] >= 0, min gamma with
    [[gamma, d^T], [d, X]] >= 0; beta = gamma^-1/2.
    """
    X = cp.Variable((2, 2), symmetric=True)
    Z = cp.Variable((1, 2))
    g = cp.Variable()
    Acl = A - B @ K
    cons = [Acl @ X + X @ Acl.T << 0, A @ X - B @ Z + (A @ X - B @ Z).T << 0,
            cp.bmat([[X, Z.T], [Z, np.array([[u0**2]])]]) >> 0,
            cp.bmat([[cp.reshape(g, (1, 1), order="C"), d[None, :]], [d[:, None], X]]) >> 0]
    cp.Problem(cp.Minimize(g), cons).solve(solver="CLARABEL")
    return 1.0 / np.sqrt(g.value)


def test_region_of_attraction_matches_the_polytopic_formulation():
    K = lqr_gain()
    d = np.array([1.0, 0.0])
    cert = certify_saturated(plant(), K, saturation=U0, shape=d)
    assert cert.verified and cert.saturation is not None
    beta = np.sqrt(cert.region_of_attraction["level"] / (d @ cert.P @ d))
    ref = hu_lin_chen_extent(K, d, U0)
    # the centering step may give up a relative 1e-4 of the objective (gamma), so the extent by ~5e-5
    assert beta == pytest.approx(ref, rel=1e-3)
    # the linear region is smaller than the region of attraction: the input does saturate inside it
    assert cert.saturation["linear_level"] < cert.saturation["level"]


def _rhs_linear(K, u0):
    def rhs(t, x):
        u = np.clip(-K[0] @ x, -u0, u0)
        return A @ x + B[:, 0] * u
    return rhs


def test_boundary_trajectories_stay_in_the_region_of_attraction():
    alpha = 0.1
    design = synthesize_saturated(plant(), saturation=U0, decay_rate=alpha)
    cert = design.certificate
    assert cert.verified and cert.decay_rate == alpha
    K, P, c = design.gains[0], cert.P, cert.region_of_attraction["level"]
    w, V = np.linalg.eigh(P)
    for ang in np.linspace(0, np.pi, 7, endpoint=False):
        y = np.array([np.cos(ang), np.sin(ang)])
        x0 = y * np.sqrt(c / (y @ P @ y)) * (1 - 1e-9)  # on the boundary x^T P x = c
        sol = solve_ivp(_rhs_linear(K, U0), (0, 15.0), x0, method="Radau", rtol=1e-10, atol=1e-12,
                        dense_output=True)
        assert sol.success
        tt = np.linspace(0, 15.0, 3001)
        xs = sol.sol(tt).T
        levels = np.einsum("ti,ij,tj->t", xs, P, xs)
        assert levels.max() <= c * (1 + 1e-6)
        # V' <= -2 alpha V on the region of attraction: V(t) <= V(0) exp(-2 alpha t)
        assert np.all(levels <= c * np.exp(-2 * alpha * tt) * (1 + 1e-6))


def test_gain_bound_is_met_and_rechecked():
    design = synthesize_saturated(plant(), saturation=U0, gain_bound=0.5)
    cert = design.certificate
    assert cert.verified
    assert np.linalg.norm(design.gains[0], 2) <= 0.5
    assert cert.gain_bound["achieved"] <= cert.gain_bound["requested"] == 0.5
    assert any(lab.startswith("||K_j||_2") for lab, _ in cert.conditions)
    # analysis: a given gain above the bound is not certified
    K = lqr_gain()
    cert2 = certify_saturated(plant(), K, saturation=U0, gain_bound=0.5 * np.linalg.norm(K, 2))
    assert not cert2.verified and any("gain bound is exceeded" in r for r in cert2.reasons)


# --- the LuGre servo, written out here (seed Table 1) ---------------------------------------------
S0, S1, S2, FC, FS, VS, MASS = 1e4, 100.0, 4.0, 10.0, 15.0, 1e-3, 1.0
RA, LA, KE, KM = 4.58, 0.0281, 1.25, 1.25


def lugre_rhs(K, u_max, ramp):
    def rhs(t, y):
        x, v, i, z = y
        r, dr = ramp(t)
        u = float(np.clip(-K @ np.array([x - r, v, i]), -u_max, u_max))
        g = FC + (FS - FC) * np.exp(-(v / VS) ** 2)
        dz = v - S0 * abs(v) * z / g
        F = S0 * z + S1 * dz + S2 * v
        return [v, (KM * i - F) / MASS, (-KE * v - RA * i + u) / LA, dz]
    return rhs


def ramp_fn(final, rate):
    T = abs(final) / rate
    return lambda t: (np.sign(final) * rate * min(t, T), np.sign(final) * rate if t < T else 0.0), T


@pytest.fixture(scope="module")
def servo_design():
    rho = 0.02
    ts = tsf.friction_disturbance_model(tsf.Servo.seed("lugre"), setpoint_rate=rho, velocity_bound="auto")
    design = synthesize_saturated(ts, saturation=100.0, output="x")
    return ts, rho, design


def test_servo_at_100_volts_is_certified(servo_design):
    ts, rho, design = servo_design
    cert = design.certificate
    assert cert.verified, cert.reasons
    assert cert.saturation["u_max"] == [100.0]
    assert cert.bounds["outputs"]["x"] < 5e-3
    # the ellipsoid stays in the band |v| <= vbar on which the model is the plant
    assert cert.region_of_attraction["extents"]["v"] <= ts.region["v"][1] * (1 + 1e-9)


def test_servo_tube_during_a_ramp_from_rest(servo_design):
    ts, rho, design = servo_design
    K, P, bound = design.gains[0, 0], design.certificate.P, design.certificate.bounds["outputs"]["x"]
    for move in (0.001, 0.01):
        ramp, T = ramp_fn(move, rho)
        rhs = lugre_rhs(K, 100.0, ramp)
        y0 = np.zeros(4)
        chunks = []
        for t0, t1 in ((0.0, T), (T, T + 0.3)):  # the ramp's kink at T is a segment boundary
            sol = solve_ivp(rhs, (t0, t1), y0, method="Radau", rtol=1e-8, atol=[1e-10, 1e-9, 1e-7, 1e-12],
                            dense_output=True)
            assert sol.success
            tt = np.linspace(t0, t1, 400)
            chunks.append((tt, sol.sol(tt).T))
            y0 = sol.y[:, -1]
        for tt, ys in chunks:
            r = np.array([ramp(t)[0] for t in tt])
            e = np.column_stack([ys[:, 0] - r, ys[:, 1], ys[:, 2]])
            assert np.all(np.abs(e[:, 0]) <= bound)
            assert np.all(np.einsum("ti,ij,tj->t", e, P, e) <= 1 + 1e-6)
            assert np.all(np.abs(ys[:, 1]) <= ts.region["v"][1])


def test_servo_boundary_points_stay_in_the_invariant_ellipsoid(servo_design):
    ts, rho, design = servo_design
    K, P = design.gains[0, 0], design.certificate.P
    hold = lambda t: (0.0, 0.0)  # noqa: E731 - a setpoint at rest (|r'| = 0 <= rho)
    rng = np.random.default_rng(3)
    clipped = 0
    for _ in range(3):
        y = rng.normal(size=3)
        e0 = y / np.sqrt(y @ P @ y) * (1 - 1e-9)
        sol = solve_ivp(lugre_rhs(K, 100.0, hold), (0, 0.3), np.r_[e0, 0.0], method="Radau", rtol=1e-8,
                        atol=[1e-10, 1e-9, 1e-7, 1e-12], dense_output=True)
        assert sol.success
        ys = sol.sol(np.linspace(0, 0.3, 600)).T
        levels = np.einsum("ti,ij,tj->t", ys[:, :3], P, ys[:, :3])
        assert levels.max() <= 1 + 1e-6
        clipped += int(np.any(np.abs(ys[:, :3] @ K) > 100.0))
    assert clipped  # the boundary lies outside the linear region: the clip is exercised


def test_setpoint_rate_model_and_ramp():
    ts = tsf.friction_disturbance_model(tsf.Servo.seed("lugre"), setpoint_rate=0.05)
    np.testing.assert_array_equal(ts.E, [[0.0, -1.0], [-1.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(ts.w_max, [15.0, 0.05])
    ramp = SetpointRamp(0.01, 0.05)
    t = np.linspace(-0.1, 0.5, 601)
    r, dr, _, _ = ramp.evaluate(t)
    assert np.all(np.abs(np.diff(r) / np.diff(t)) <= 0.05 * (1 + 1e-12))
    assert r[-1] == 0.01 and np.max(np.abs(dr)) == 0.05 and ramp.duration == pytest.approx(0.2)


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), float("inf"), "100", True, [1.0, 2.0]])
def test_bad_saturation_is_refused_naming_it(bad):
    with pytest.raises(ParameterError, match="saturation"):
        certify_saturated(plant(), lqr_gain(), saturation=bad)


def test_saturation_on_an_input_that_does_not_exist():
    cl = tsf.TSModel.from_matrices([A - B @ lqr_gain()], [np.zeros((2, 1))])
    with pytest.raises(ParameterError, match="do not exist"):
        certify_saturated(cl, np.zeros((1, 2)), saturation=1.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), "x"])
def test_bad_gain_bound_and_rate(bad):
    with pytest.raises(ParameterError, match="gain_bound"):
        synthesize_saturated(plant(), saturation=1.0, gain_bound=bad)
    with pytest.raises(ParameterError, match="setpoint_rate"):
        tsf.friction_disturbance_model(tsf.Servo.seed("lugre"), setpoint_rate=bad)


def test_rate_with_a_plant_that_is_not_a_servo():
    with pytest.raises(ParameterError, match="setpoint_rate"):
        tsf.friction_disturbance_model(tsf.DCMotor.seed(), setpoint_rate=0.01)


def test_caveats_flag_barely_passing_and_extreme_gains():
    cert = certify_saturated(plant(), lqr_gain(), saturation=U0)
    assert cert.verified and not [r for r in cert.reasons if r.startswith("caveat")]
    fake = replace(cert, verified_margin=2e-9, gains=np.array([[[1e9, 1e9]]]))
    notes = caveats(plant(), fake)
    assert any("within 10x its tolerance" in n for n in notes)
    assert any("closed-loop eigenvalue" in n for n in notes)
    assert any("||K||" in n for n in notes)


def test_certificate_json_reports_the_saturation():
    cert = certify_saturated(plant(), lqr_gain(), saturation=U0)
    d = cert.to_dict()
    assert d["saturation"]["u_max"] == [1.0] and "saturated loop" in d["saturation"]["meaning"]
    assert set(tsf.CERTIFICATE_SCHEMA["properties"]) >= set(d) - {"state_names"}
    assert "saturation" in cert.to_markdown()
    jsonschema = pytest.importorskip("jsonschema")
    import json
    jsonschema.validate(json.loads(cert.to_json()), tsf.CERTIFICATE_SCHEMA)


def test_public_entries_route_saturation_and_refuse_what_does_not_apply(servo_design):
    cert = tsf.certify(plant(), lqr_gain(), saturation=U0)
    assert cert.verified and cert.saturation is not None
    design = tsf.synthesize(plant(), saturation=U0, gain_bound=0.8)
    assert design.verified and np.linalg.norm(design.gains[0], 2) <= 0.8
    with pytest.raises(ParameterError, match="input_bound"):
        tsf.synthesize(plant(), saturation=U0, input_bound=1.0)
    # the designed servo gains, certified again through the public entry (analysis form, gains given)
    ts, rho, design = servo_design
    cert = tsf.certify(ts, design.gains[0], saturation=100.0)
    # (its own alpha grid and centering step: the bound may differ by the centering slack, sqrt(1.1))
    assert cert.verified and cert.bounds["outputs"]["x"] <= 1.1 * design.certificate.bounds["outputs"]["x"]
    # the velocity-band model is the plant only on |v| <= vbar: never certified by the path that ignores it
    assert tsf.certify(ts, design.gains[0]).region_of_attraction["extents"]["v"] <= ts.region["v"][1]


def _two_rule_model():
    A1, A2 = np.array([[0.0, 1.0], [1.0, 0.0]]), np.array([[0.0, 1.0], [3.0, -0.5]])
    Bm = np.array([[0.0], [1.0]])

    def h(x):
        h1 = np.clip((2.0 - x[..., 0]) / 4.0, 0.0, 1.0)
        return np.stack([h1, 1.0 - h1], axis=-1)

    ts = tsf.TSModel.from_matrices([A1, A2], [Bm], h, state_names=("x1", "x2"), exact=True,
                                   region={"x1": (-2.0, 2.0), "x2": (-3.0, 3.0)})
    return ts, (A1, A2, Bm, h)


@pytest.mark.parametrize("relaxation", ["wtg1996", "tanaka1998"])
def test_pdc_with_saturation_simulated_from_the_boundary(relaxation):
    ts, (A1, A2, Bm, h) = _two_rule_model()
    design = tsf.synthesize(ts, relaxation, saturation=2.0)
    cert = design.certificate
    assert cert.verified, cert.reasons
    K, P, c = design.gains, cert.P, cert.region_of_attraction["level"]
    assert K.shape == (2, 1, 2)
    # the region of attraction lies in the model's region
    assert cert.region_of_attraction["extents"]["x1"] <= 2.0 and cert.region_of_attraction["extents"]["x2"] <= 3.0

    def rhs(t, x):
        w = h(np.asarray(x))
        u = np.clip(-(w[0] * K[0, 0] + w[1] * K[1, 0]) @ x, -2.0, 2.0)
        return (w[0] * A1 + w[1] * A2) @ x + Bm[:, 0] * u

    for ang in np.linspace(0, np.pi, 6, endpoint=False):
        y = np.array([np.cos(ang), np.sin(ang)])
        x0 = y * np.sqrt(c / (y @ P @ y)) * (1 - 1e-9)
        sol = solve_ivp(rhs, (0, 10.0), x0, method="Radau", rtol=1e-10, atol=1e-12, dense_output=True)
        assert sol.success
        xs = sol.sol(np.linspace(0, 10.0, 2001)).T
        assert np.einsum("ti,ij,tj->t", xs, P, xs).max() <= c * (1 + 1e-6)
    # the PDC gains certified again through certify (analysis with given gains)
    assert tsf.certify(ts, K, relaxation, saturation=2.0).verified


def test_stribeck_servo_with_a_setpoint_rate_falls_back_to_no_scaling():
    """The balancing's factors made every solved P indefinite here; the search now also tries no scaling."""
    ts = tsf.friction_disturbance_model(tsf.Servo.seed("stribeck"), setpoint_rate=0.005)
    design = tsf.synthesize(ts, saturation=300.0, output="x")
    cert = design.certificate
    assert design.verified and cert.scaling["method"] == "identity"
    P = np.asarray(cert.P)
    assert np.linalg.eigvalsh(P).min() > 0  # independent: the ellipsoid is one
    c = np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(cert.bounds["outputs"]["x"], np.sqrt(c @ np.linalg.solve(P, c)), rtol=1e-6)


@pytest.mark.parametrize("a, b, u_max", [(1.0, 1.0, 1.0), (2.0, 0.5, 3.0), (0.1, 1.0, 0.01)])
def test_scalar_region_of_attraction_against_the_exact_interval(a, b, u_max):
    """|x| < b u_max / a is the exact region of attraction (solved by hand, see the module notes)."""
    ts = tsf.TSModel.from_matrices([np.array([[a]])], [np.array([[b]])])
    exact = b * u_max / a
    design = tsf.synthesize(ts, saturation=u_max)
    assert design.certificate.verified
    ext = design.certificate.region_of_attraction["extents"]["x1"]
    assert ext < exact  # a certificate never claims more than the truth
    assert ext > exact * (1 - 1e-4)
    for k in (1.5 * a / b, 10 * a / b):  # any stabilizing gain has the same exact region
        cert = tsf.certify(ts, np.array([[k]]), saturation=u_max)
        assert cert.verified
        assert exact * (1 - 1e-4) < cert.region_of_attraction["extents"]["x1"] < exact


@pytest.mark.parametrize("shape", [None, np.array([1.0, 0.0]), np.eye(2)], ids=["volume", "direction", "ball"])
def test_certified_region_scales_with_the_limit(shape):
    """sat(u, c u_max) = c sat(u / c, u_max): the region of attraction scales by c, whatever the units."""
    ratios = []
    for u_max in (1e-3, 0.1, 1.0, 100.0, 1e4):
        cert = tsf.synthesize(plant(), saturation=u_max, shape=shape).certificate
        assert cert.verified, (u_max, cert.reasons)
        ratios.append([v / u_max for v in cert.region_of_attraction["extents"].values()])
    ratios = np.array(ratios)
    np.testing.assert_allclose(ratios, np.tile(ratios[2], (len(ratios), 1)), rtol=1e-3)


def test_an_inaccurate_trial_scaling_gives_no_nan_factors():
    """Regression: x' = x + x u (B = +1 and -1 blended; uncontrollable at x = 0) made the extents trial return a
    diagonal <= 0, the scaling NaN and the next solve raise; it is an honest "not certified" now."""
    def h(x):
        s = np.clip(x[..., 0], -1.0, 1.0)
        return np.stack([(1 + s) / 2, (1 - s) / 2], -1)

    ts = tsf.TSModel.from_matrices([np.array([[1.0]])] * 2, [np.array([[1.0]]), np.array([[-1.0]])],
                                   memberships=h, region={"x1": (-1.0, 1.0)})
    cert = tsf.synthesize(ts, saturation=1.0, gain_bound=5.0).certificate
    assert not cert.verified and cert.status == "not certified"
