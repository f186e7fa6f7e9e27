"""Robust certificates over a box of plant parameters (issue 22): numbers from elsewhere.

- a scalar loop x' = (a + delta) x + b u, |delta| <= d, u = -k x: robustly stable exactly when
  a + d - b k < 0 (by hand), with decay rate b k - a - d;
- the servo's vertex model: the matrices of the servo at random parameters inside the box are a convex
  combination of the vertices' (a nonnegative least-squares fit, scipy), and its friction bound is the box's;
- a certified common P: A(alpha)^T P + P A(alpha) < 0 and A(alpha) Hurwitz at 1000 sampled weights (numpy);
- the robust servo design: every frozen loop inside the box Hurwitz, the file re-checked by ``tsfuzzy verify``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import lsq_linear

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.exceptions import ArgumentTypeError, DesignFileError, ParameterError

A, B, D = 1.0, 2.0, 0.5  # x' = (a + delta) x + b u, |delta| <= d: robustly stabilizing iff k > (a + d) / b = 0.75


def _hull_residual(columns, target) -> float:
    """|columns w - target| for the best w >= 0 (scipy's bounded least squares; its nnls stops at its
    iteration limit on these rank-deficient columns with scipy 1.12)."""
    fit = lsq_linear(columns, target, bounds=(0.0, np.inf), method="bvls", tol=1e-14)
    return float(np.linalg.norm(columns @ fit.x - target))


def scalar_model(d: float = D):
    box = tsf.ParameterBox.of({"delta": (-d, d)}, {"delta": 0.0})
    return tsf.TSModel.from_matrices([[[A + v]] for v in sorted(set(box.interval("delta")))], [[[B]]],
                                     uncertainty=box)


# --- the box itself -------------------------------------------------------------------------------------
def test_a_box_scales_about_its_nominal_point_and_lists_its_corners():
    box = tsf.ParameterBox.of({"mass": (0.5, 2.0), "Fs": (10.0, 20.0)}, {"mass": 1.0, "Fs": 15.0})
    assert box.corners() == [{"mass": 0.5, "Fs": 10.0}, {"mass": 0.5, "Fs": 20.0},
                             {"mass": 2.0, "Fs": 10.0}, {"mass": 2.0, "Fs": 20.0}]
    half = box.scaled(0.5)
    assert (half.interval("mass"), half.interval("Fs")) == ((0.75, 1.5), (12.5, 17.5))
    assert box.scaled(0.0).corners() == [{"mass": 1.0, "Fs": 15.0}]
    assert all(box.contains(p) for p in box.sample(50, seed=3))
    assert tsf.ParameterBox.from_dict(box.to_dict()) == box


@pytest.mark.parametrize("uncertainty, match", [
    ({"mass": (2.0, 0.5)}, "empty interval"),
    ({"mass": (0.5, float("nan"))}, "finite"),
    ({"mass": 1.0}, "must be an interval"),
    ({"load": (0.5, 2.0)}, "unknown parameter 'load'"),
    ({}, "at least one parameter"),
])
def test_a_bad_box_is_refused_by_name(uncertainty, match):
    with pytest.raises(ParameterError, match=match):
        tsf.ParameterBox.of(uncertainty, {"mass": 1.0})


# --- a scalar loop, by hand -----------------------------------------------------------------------------
@pytest.mark.parametrize("k, stable", [(0.76, True), (0.80, True), (0.74, False), (0.70, False)])
def test_scalar_loop_certified_exactly_on_the_hand_computed_gain_interval(k, stable):
    cert = tsf.certify(scalar_model(), [[k]])
    assert cert.verified is stable, cert.reasons
    if stable:
        assert "robust over the box delta in [-0.5, 0.5]" in cert.scope
        assert "varying arbitrarily in time" in cert.scope


@pytest.mark.parametrize("rate, certified", [(0.45, True), (0.55, False)])
def test_scalar_loop_decay_rate_is_the_hand_computed_one(rate, certified):
    """k = 1: a + delta - b k <= 1 + 0.5 - 2 = -0.5, so the robust decay rate is exactly 0.5."""
    assert tsf.certify(scalar_model(), [[1.0]], decay_rate=rate).verified is certified


def test_a_synthesized_robust_gain_is_in_the_hand_computed_interval():
    design = tsf.synthesize(scalar_model())
    assert design.verified
    assert float(np.asarray(design.gains).ravel()[0]) > (A + D) / B


def test_largest_box_of_a_fixed_gain_is_below_and_near_the_exact_limit():
    """k = 1 holds for delta < b k - a = 1: of the requested box |delta| <= 2, the scale 0.5 exactly."""
    box = tsf.ParameterBox.of({"delta": (-2.0, 2.0)}, {"delta": 0.0})
    found = tsf.largest_box(lambda b: tsf.TSModel.from_matrices(
        [[[A + v]] for v in sorted(set(b.interval("delta")))], [[[B]]], uncertainty=b), box, [[1.0]],
        resolution=0.01)
    assert found.success and found.certificate.verified
    assert 0.5 - 0.01 <= found.scale < 0.5
    assert found.box.interval("delta")[1] < 1.0
    assert all(v for s, v, _ in found.steps if s <= found.scale)
    assert "0.49" in found.message


# --- a polytope certified by one P: checked at 1000 sampled weights -----------------------------------------
def test_a_common_p_holds_at_every_sampled_weight_of_a_random_polytope():
    rng = np.random.default_rng(7)
    checked = 0
    for trial in range(20):
        base = rng.normal(size=(2, 2)) - 2.0 * np.eye(2)
        As = [base + 0.4 * rng.normal(size=(2, 2)) for _ in range(2)]
        box = tsf.ParameterBox.of({"p": (0.0, 1.0)}, {"p": 0.5})
        ts = tsf.TSModel.from_matrices(As, [[[0.0], [1.0]]], uncertainty=box)
        cert = tsf.certify(ts, np.zeros((1, 2)))
        if not cert.verified:
            continue
        checked += 1
        P = np.asarray(cert.P)
        for w in rng.uniform(size=1000):
            Aw = w * As[0] + (1 - w) * As[1]
            assert np.linalg.eigvalsh(Aw.T @ P + P @ Aw).max() < 0
            assert np.linalg.eigvals(Aw).real.max() < 0
    assert checked >= 5


# --- the servo's vertices cover the box -----------------------------------------------------------------
def test_the_servo_vertices_hold_the_matrices_of_every_parameter_in_the_box():
    servo = tsf.Servo.seed("lugre")
    box = {"mass": (0.5, 2.0), "sigma2": (2.0, 6.0), "Fs": (10.0, 20.0), "vs": (5e-4, 2e-3)}
    ts = tsf.friction_disturbance_model(servo, setpoint_rate=0.02, velocity_bound="auto", uncertainty=box)
    assert ts.n_rules == 4 and ts.uncertainty.describe().startswith("mass in [0.5, 2]")
    assert float(ts.w_max[0]) == 20.0  # the friction bound at Fs's upper end
    columns = np.stack([np.concatenate([r.A.ravel(), E.ravel(), [1.0]]) for r, E in zip(ts.rules, ts.E_rules)], 1)
    for point in ts.uncertainty.sample(200, seed=2):
        one = tsf.friction_disturbance_model(servo.with_parameters(**point), setpoint_rate=0.02,
                                             velocity_bound="auto")
        target = np.concatenate([one.rules[0].A.ravel(), one.E_rules[0].ravel(), [1.0]])
        assert _hull_residual(columns, target) < 1e-9 * np.linalg.norm(target), point
        assert np.all(one.w_max <= ts.w_max + 1e-12) and one.region == ts.region


@pytest.mark.parametrize("uncertainty, match", [
    ({"Fc": (8.0, 12.0)}, "velocity band"),
    ({"sigma0": (5e3, 2e4)}, "constant sigma0 only"),  # a drifting sigma0 multiplies the bristle force at rest
    ({"mass": (2.0, 3.0)}, "not about this servo"),  # the box must hold the servo it speaks of
    ({"Fs": (5.0, 20.0)}, "narrow the box"),  # Fs = 5 < Fc = 10 is no LuGre law
    ({"mass": (-1.0, 2.0)}, "narrow the box"),
])
def test_servo_parameters_without_a_vertex_form_are_refused(uncertainty, match):
    with pytest.raises(ParameterError, match=match):
        tsf.friction_disturbance_model(tsf.Servo.seed("lugre"), velocity_bound="auto", uncertainty=uncertainty)


@pytest.mark.parametrize("law, box", [("stribeck", {"mass": (0.5, 2.0), "Fs": (10.0, 20.0), "Fc": (8.0, 10.0)}),
                                      ("coulomb", {"mass": (0.5, 2.0), "Fc": (5.0, 12.0)})])
def test_static_friction_servos_take_a_box(law, box):
    """Their karnopp_velocity is None by default (this crashed); the bound's parameter at its upper end."""
    fr = tsf.Stribeck.seed() if law == "stribeck" else tsf.CoulombViscous.seed()
    servo = tsf.Servo(fr, tsf.DCMotor.seed())
    ts = tsf.friction_disturbance_model(servo, setpoint_rate=0.02, uncertainty=box)
    assert ts.n_rules == 2 and float(ts.w_max[0]) == (20.0 if law == "stribeck" else 12.0)
    columns = np.stack([np.concatenate([r.A.ravel(), E.ravel(), [1.0]]) for r, E in zip(ts.rules, ts.E_rules)], 1)
    for point in ts.uncertainty.sample(50, seed=4):
        one = tsf.friction_disturbance_model(servo.with_parameters(**point), setpoint_rate=0.02)
        target = np.concatenate([one.rules[0].A.ravel(), one.E_rules[0].ravel(), [1.0]])
        assert _hull_residual(columns, target) < 1e-9 * np.linalg.norm(target)
        assert np.all(one.w_max <= ts.w_max + 1e-12)


def test_an_uncertain_model_refuses_discretization_and_memberships():
    with pytest.raises(ParameterError, match="not a vertex of the sampled box"):
        tsf.discretize(scalar_model(), 0.01)
    box = tsf.ParameterBox.of({"p": (0.0, 1.0)}, {"p": 0.5})
    with pytest.raises(ParameterError, match="memberships"):
        tsf.TSModel.from_matrices([[[-1.0]], [[-2.0]]], [[[1.0]]], memberships=lambda x: np.stack(
            [np.ones(x.shape[:-1]) / 2] * 2, -1), uncertainty=box)
    with pytest.raises(ArgumentTypeError, match="ParameterBox"):
        tsf.TSModel.from_matrices([[[-1.0]]], [[[1.0]]], uncertainty={"p": (0, 1)})


# --- the certificate file ---------------------------------------------------------------------------------
def test_the_box_travels_in_the_certificate_file_and_verify_rechecks_it(tmp_path, capsys):
    cert = tsf.certify(scalar_model(), [[1.0]])
    doc = json.loads(cert.to_json())
    assert doc["model"]["uncertainty"] == {"delta": {"lower": -0.5, "upper": 0.5, "nominal": 0.0}}
    path = tmp_path / "c.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 0
    lost = dict(doc, model={k: v for k, v in doc["model"].items() if k != "uncertainty"})
    lost["model"]["uncertainty"] = None
    path.write_text(json.dumps(lost))  # the box dropped while the scope still claims it
    assert main(["verify", str(path)]) == 1
    plain = json.loads(tsf.certify(tsf.TSModel.from_matrices([[[A]]], [[[B]]]), [[1.0]]).to_json())
    older = dict(plain, schema_version=3, model={k: v for k, v in plain["model"].items() if k != "uncertainty"})
    path.write_text(json.dumps(older))  # a version-3 file (no box) reads as a model without one
    assert main(["verify", str(path)]) == 0
    assert tsf.Certificate.from_json(json.dumps(older)).model["uncertainty"] is None
    capsys.readouterr()


# --- design files ---------------------------------------------------------------------------------------
BASE = """name = "robust"
[plant]
type = "servo"
friction = "lugre"
[model]
type = "friction-bounds"
setpoint_rate = 0.02
velocity_bound = "auto"
[gains]
method = "synthesis"
saturation = 100.0
[certificate]
output = "x"
[reference]
rate = 0.02
[validation]
setpoints = [0.001]
t_final = 1.0
n_points = 201
"""


@pytest.mark.parametrize("table, match", [
    ("[uncertainty]\nmass = [2.0, 0.5]\n", "uncertainty.mass = [2.0, 0.5] is an empty interval"),
    ("[uncertainty]\nmass = [0.5]\n", "uncertainty.mass must be [lower, upper]"),
    ("[uncertainty]\nsearch = \"largest\"\n", "must name at least one parameter"),
    ("[uncertainty]\nmass = [0.5, 2.0]\nsearch = \"widest\"\n", "uncertainty.search must be one of"),
    ("[uncertainty]\nload = [0.5, 2.0]\n", "unknown key 'load' in [uncertainty]"),
    ("[uncertainty]\nFc = [8.0, 12.0]\n", "velocity band"),
])
def test_bad_uncertainty_tables_are_refused_by_name(table, match, tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(BASE + table)
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 2
    out = capsys.readouterr()
    assert match in " ".join((out.out + out.err).split())


def test_uncertainty_applies_to_the_servo_model_only(tmp_path):
    from tsfuzzy.design.spec import load_design

    f = tmp_path / "p.toml"
    f.write_text('[plant]\ntype = "pendulum"\n[model]\ntype = "pendulum-sector"\n[gains]\nmethod = "synthesis"\n'
                 '[uncertainty]\nmass = [0.5, 2.0]\n')
    with pytest.raises(DesignFileError, match="applies to plant.type = 'servo'"):
        load_design(f)


def test_the_robust_design_certifies_a_box_and_every_corner_agrees(tmp_path, capsys):
    """designs/lugre_robust.toml: the largest box certified, named in the verdict, re-checked from its file,
    every frozen loop inside it Hurwitz, and every corner's runs judged."""
    from tsfuzzy.design.shipped import shipped_designs

    out = tmp_path / "o"
    assert main(["design", str(shipped_designs()["lugre_robust"]), "--out", str(out)]) == 0
    text = capsys.readouterr()
    doc = json.loads((out / "certificate.json").read_text())
    box = tsf.ParameterBox.from_dict(doc["model"]["uncertainty"])
    assert box.describe() in text.out
    lo, hi = box.interval("mass")
    assert lo < 1.0 < hi and box.interval("Fs")[1] > 15.0  # a real box around the seed's servo
    runs = doc["validation"]["runs"]
    assert all(r["verdict"] == "agrees" for r in runs)
    seen = {tuple(sorted(r["parameters"].items())) for r in runs}
    assert all(tuple(sorted(c.items())) in seen for c in box.corners())
    assert float(doc["bounds"]["outputs"]["x"]) <= 5e-3
    K = np.asarray(doc["gains"], dtype=float).reshape(1, 3)
    servo = tsf.Servo.seed("lugre")
    for point in box.sample(300, seed=5):  # necessary condition, independent of the LMIs: frozen loops Hurwitz
        ts = tsf.friction_disturbance_model(servo.with_parameters(**point), velocity_bound="auto")
        assert np.linalg.eigvals(ts.rules[0].A - ts.rules[0].B @ K).real.max() < 0
    assert main(["verify", str(out / "certificate.json")]) == 0
    grid = json.loads((out / "robust.json").read_text())  # its [robustness] grid lies inside the box proved
    # a box widened in the file is caught however the rest is made to agree (the review's tampers)
    wide = {"mass": {"lower": 0.1, "upper": 50.0, "nominal": 1.0}, "Fs": {"lower": 10.0, "upper": 1000.0,
                                                                      "nominal": 15.0}}
    old, new = box.describe(), tsf.ParameterBox.from_dict(wide).describe()
    for drop_record in (False, True):
        bad = json.loads(json.dumps(doc))
        for c in (bad, bad["final"]["certificate"]):
            c["model"]["uncertainty"] = wide
            c["scope"] = c["scope"].replace(old, new)
            if drop_record:
                del c["model"]["info"]["plant"]
        bad["verdict"]["line"] = bad["verdict"]["line"].replace(old, new)
        (out / "bad.json").write_text(json.dumps(bad))
        assert main(["verify", str(out / "bad.json")]) == 1
    bad = json.loads(json.dumps(doc))
    bad["verdict"]["line"] = bad["verdict"]["line"].replace(old, new)  # the verdict alone claims a wider box
    (out / "bad.json").write_text(json.dumps(bad))
    assert main(["verify", str(out / "bad.json")]) == 1
    assert grid["parameters"] == ["mass", "Fs"]
    assert all(box.contains({"mass": m, "Fs": f}) for m in grid["values"][0] for f in grid["values"][1])
    assert all(all(row) for row in grid["verified"])
    capsys.readouterr()
