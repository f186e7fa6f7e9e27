"""LMI certificates against independent facts: eigenvalues, closed forms, a second solver."""

import json

import control
import jsonschema
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.models.pendulum import pendulum_two_rule_model
from tsfuzzy.plants.pendulum import inverted_pendulum

HALF = lambda x: np.stack([np.full(np.shape(x)[:-1], 0.5)] * 2, axis=-1)
A1 = np.array([[2.0, -10.0], [1.0, 0.0]])
B1 = np.array([[1.0], [0.0]])


def family(a, b):
    """The two-rule pair of public reproductions of Tanaka and Wang's examples."""
    return tsf.TSModel.from_matrices([A1, [[a, -10.0], [1.0, 0.0]]], [B1, [[b], [0.0]]], memberships=HALF)


def placed_gains(ts):
    return np.array([control.place(r.A, r.B, [-2.0, -3.0]) for r in ts.rules])


def test_single_rule_certificate_matches_eigenvalues(rng):
    for _ in range(8):
        A = rng.normal(size=(3, 3))
        B = rng.normal(size=(3, 1))
        K = rng.normal(size=(1, 3))
        ts = tsf.TSModel.from_matrices([A], [B], memberships=lambda x: np.ones(np.shape(x)[:-1] + (1,)))
        hurwitz = np.max(np.linalg.eigvals(A - B @ K).real) < 0
        assert tsf.certify(ts, K[None]).verified == hurwitz


def test_maximal_decay_rate_of_one_rule_is_its_spectral_abscissa():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])  # eigenvalues -1, -2
    ts = tsf.TSModel.from_matrices([A], [np.zeros((2, 1))], memberships=lambda x: np.ones(np.shape(x)[:-1] + (1,)))
    cert = tsf.certify(ts, np.zeros((1, 1, 2)), decay_rate="max")
    assert cert.verified
    assert cert.decay_rate == pytest.approx(1.0, rel=5e-3)  # V' <= -2 alpha V, alpha -> 1


def test_relaxations_nest_and_agree_with_a_second_solver():
    """On the (a, b) family with pole-placed gains the basic condition is the most conservative."""
    counts = {}
    for rel in tsf.RELAXATIONS:
        verdicts = []
        for a in np.linspace(-10, 30, 5):
            for b in (0.2, 0.9, 2.0):
                ts = family(a, b)
                K = placed_gains(ts)
                deg = {"degree": 2} if rel == "polya" else {}
                c = tsf.certify(ts, K, rel, **deg)
                second = tsf.certify(ts, K, rel, solver="SCS", **deg)
                if abs(c.margin or 0) > 1e-4:  # away from the boundary both solvers must agree
                    assert c.verified == second.verified, (rel, a, b)
                verdicts.append(c.verified)
        counts[rel] = np.array(verdicts)
    base = counts["wtg1996"]
    for rel, v in counts.items():
        assert np.all(v[base]), f"{rel} lost a point the basic condition certifies"
    assert counts["tanaka1998"].sum() > base.sum()  # the relaxations really differ on this family


def test_seed_servo_has_no_quadratic_certificate_and_says_why():
    servo = tsf.Servo.seed("lugre")
    for ts in (tsf.sector_model(tsf.quasi_lpv(servo), {"v": (-0.5, 0.5)}),
               tsf.local_model(tsf.quasi_lpv(servo), {"v": [-0.5, 0.0, 0.5]})):
        gains = tsf.rulewise_lqr(ts, np.eye(4), [[1e-3]], allow_unstabilizing=True)
        cert = tsf.certify(ts, gains)
        assert not cert.verified and cert.status == "not certified"
        assert any("x - z" in r and "no quadratic certificate" in r for r in cert.reasons)
        design = tsf.synthesize(ts)
        assert design.gains is None and not design.certificate.verified


def test_invariant_ellipsoid_by_hand():
    """x' = -a x + w, |w| <= W: the smallest invariant interval is |x| <= W / a."""
    a, W = 3.0, 0.6
    ts = tsf.TSModel.from_matrices([[[-a]]], [[[1.0]]], E=[[1.0]], w_max=W)
    cert = tsf.certify(ts, np.zeros((1, 1)))
    assert cert.verified and cert.kind == "invariant-ellipsoid"
    assert cert.bounds["outputs"]["x1"] == pytest.approx(W / a, rel=2e-2)
    assert cert.bounds["outputs"]["x1"] >= W / a * (1 - 1e-6)  # never below the true bound


def test_pendulum_pdc_brings_it_up_from_80_degrees_and_confirms_the_estimate():
    ts = pendulum_two_rule_model()
    design = tsf.synthesize(ts, decay_rate=0.5, input_bound=5000.0, x0=[np.radians(85.0), 0.0])
    assert design.verified
    plant = inverted_pendulum()
    X0 = np.zeros((4, 2))
    X0[:, 0] = np.radians([20, 50, 80, 85])
    sim = tsf.simulate(plant, tsf.PDC(ts, design.gains), 10.0, x0=X0, n_points=501)
    assert np.max(np.abs(sim.state("theta")[:, -1])) < 1e-3
    assert np.max(np.abs(sim.u)) <= 5000.0 * 1.01  # the bound holds on the nonlinear plant too


def test_sector_model_region_of_attraction_is_confirmed_by_simulation():
    """Exact sector model of the pendulum (x2^2 term kept) and its ROA estimate."""
    from tsfuzzy.models.pendulum import pendulum_sector_model

    ts, plant = pendulum_sector_model(theta_max=np.radians(60), omega_max=2.0)
    design = tsf.synthesize(ts, decay_rate=0.1, input_bound=3000.0, phi=np.radians(40))
    cert = design.certificate
    assert cert.verified and cert.region_of_attraction["level"] > 0
    Pinv = np.linalg.inv(cert.P)
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    c = cert.region_of_attraction["level"]
    L = np.linalg.cholesky(Pinv * c)
    X0 = (L @ np.stack([np.cos(ang), np.sin(ang)])).T * 0.999  # on the boundary of the estimate
    sim = tsf.simulate(plant, tsf.PDC(ts, design.gains), 15.0, x0=X0, n_points=301)
    V = np.einsum("ntk,kl,ntl->nt", sim.x, cert.P, sim.x)
    assert np.all(V[:, -1] < 1e-3 * c)
    assert np.all(np.diff(V, axis=1) <= 1e-9 * c)  # V decreases along every trajectory


def test_certificate_json_follows_the_schema():
    ts = family(-2.0, 2.0)
    cert = tsf.certify(ts, placed_gains(ts), "tanaka1998")
    doc = json.loads(cert.to_json())
    jsonschema.validate(doc, tsf.CERTIFICATE_SCHEMA)
    assert doc["verified"] is True and doc["relaxation"]["name"] == "tanaka1998"
    assert "Certificate: CERTIFIED" in cert.to_markdown()
    assert "<table>" in cert.to_html()


def test_bad_input_is_named():
    ts = family(-2.0, 2.0)
    with pytest.raises(tsf.UnknownRelaxationError, match="'magic'"):
        tsf.certify(ts, placed_gains(ts), "magic")
    with pytest.raises(tsf.SolverNotInstalledError, match="nosuch"):
        tsf.certify(ts, placed_gains(ts), solver="nosuch")
    with pytest.raises(tsf.ShapeError, match=r"\(2, 1, 2\)"):
        tsf.certify(ts, np.zeros((3, 1, 2)))
    with pytest.raises(tsf.ShapeError, match="NaN"):
        tsf.certify(ts, np.full((2, 1, 2), np.nan))


def test_direct_backend_agrees_with_cvxpy_and_a_second_solver(rng):
    from tsfuzzy.certificates.sweep import feasibility_map

    for rel in ("wtg1996", "tanaka1998", "liu-zhang2003", "polya"):
        for a, b in ((-2.0, 2.0), (10.0, 0.2), (30.0, 0.9)):
            ts = family(a, b)
            K = placed_gains(ts)
            deg = {"degree": 2} if rel == "polya" else {}
            c1 = tsf.certify(ts, K, rel, **deg)
            c2 = tsf.certify(ts, K, rel, backend="direct", **deg)
            if abs(c1.margin or 0) > 1e-4:
                assert c1.verified == c2.verified, (rel, a, b)
            if c2.verified:
                assert c2.margin == pytest.approx(c1.margin, rel=1e-3, abs=1e-6)
    # the feasibility map, point by point, against SCS through cvxpy
    xs, ys = np.linspace(-10, 30, 5), np.linspace(0.2, 3, 4)
    fmap = feasibility_map(family, xs, ys, "wtg1996", gains=placed_gains)
    for i, a in enumerate(xs):
        for j, b in enumerate(ys):
            ts = family(a, b)
            scs = tsf.certify(ts, placed_gains(ts), solver="SCS")
            if abs(fmap.margins[i, j]) > 1e-3 or not np.isfinite(fmap.margins[i, j]):
                assert fmap.verified[i, j] == scs.verified, (a, b)
    assert fmap.verified.any() and not fmap.verified.all()


def test_direct_backend_synthesis_and_ellipsoid():
    ts = pendulum_two_rule_model()
    d = tsf.synthesize(ts, decay_rate=0.5, input_bound=5000.0, x0=[np.radians(80.0), 0.0], backend="direct")
    assert d.verified and d.certificate.input_bound["achieved"] <= 5000.0 * (1 + 1e-6)
    a, W = 3.0, 0.6
    e = tsf.TSModel.from_matrices([[[-a]]], [[[1.0]]], E=[[1.0]], w_max=W)
    cert = tsf.certify(e, np.zeros((1, 1)), backend="direct")
    assert cert.verified and cert.bounds["outputs"]["x1"] == pytest.approx(W / a, rel=2e-2)
    with pytest.raises(ValueError, match="Clarabel only"):
        tsf.certify(e, np.zeros((1, 1)), backend="direct", solver="SCS")


def test_output_bound_holds_on_the_pendulum():
    """|theta(t)| <= 90 deg from 80 deg with |F| <= 8000 N (for the TS model), checked on the nonlinear pendulum."""
    ts = pendulum_two_rule_model()
    x0 = [np.radians(80.0), 0.0]
    lam = np.radians(90.0)
    d = tsf.synthesize(ts, decay_rate=0.2, input_bound=8000.0, x0=x0, output_bound=("theta", lam))
    assert d.verified and d.certificate.output_bound["achieved"] <= lam * (1 + 1e-6)
    sim = tsf.simulate(inverted_pendulum(), tsf.PDC(ts, d.gains), 8.0, x0=x0, n_points=801)
    assert np.max(np.abs(sim.state("theta"))) <= lam
    with pytest.raises(ValueError, match="x0 or phi"):
        tsf.synthesize(ts, output_bound=("theta", lam))


def test_feasibility_map_with_decay_rate_matches_certify():
    from tsfuzzy.certificates.sweep import feasibility_map

    xs, ys = np.array([-10.0, 0.0, 20.0]), np.array([0.5, 2.0])
    fmap = feasibility_map(family, xs, ys, "tanaka1998", gains=placed_gains, decay_rate=1.5)
    for i, a in enumerate(xs):
        for j, b in enumerate(ys):
            ts = family(a, b)
            c = tsf.certify(ts, placed_gains(ts), "tanaka1998", decay_rate=1.5)
            if abs(c.margin or 0) > 1e-4:
                assert fmap.verified[i, j] == c.verified
    # a decay rate of 1.5 is harder than plain stability: fewer points
    plain = feasibility_map(family, xs, ys, "tanaka1998", gains=placed_gains)
    assert fmap.verified.sum() <= plain.verified.sum()


def test_rounding_bounds_can_only_withhold_a_verdict():
    """A margin that the possible rounding could erase proves nothing; Weyl's bound applied by hand."""
    from tsfuzzy.certificates.core.verify import definiteness_margin

    N = np.diag([1e-10, 1.0])
    assert definiteness_margin(N) == pytest.approx(1.0)
    err = np.zeros((2, 2))
    err[0, 0] = 2e-10  # the (0, 0) entry may be off by more than its value: not provably positive
    assert definiteness_margin(N, error=err) < 0
    assert definiteness_margin(N, congruence=[1.0, 1.0], error=err) < 0
    # an off-diagonal error of 0.1 on an identity: Weyl gives lambda_min >= 1 - ||E||_F = 1 - 0.1 sqrt(2)
    E = np.array([[0.0, 0.1], [0.1, 0.0]])
    assert definiteness_margin(np.eye(2), error=E) == pytest.approx(1 - 0.1 * np.sqrt(2))
