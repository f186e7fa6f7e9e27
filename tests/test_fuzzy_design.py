"""Fuzzy-Lyapunov design files (issue 10, item 3): designs/thw2003_fuzzy_lyapunov.toml, its keys, its judge.

Independent facts used here:

- the pair A1, A2 of Tanaka, Hori & Wang (2003) has no common quadratic P: A1 A2 has a negative real
  eigenvalue (a common P would also serve A2^-1, so A1 + mu A2^-1 would be Hurwitz for every mu > 0, yet it
  is singular at mu = -lambda); the quadratic comparisons in the report must therefore fail;
- the plant's vector field is written here from the paper's matrices, and dh_1/dt = cos(x1) x1' / 2
  exactly, so the rate assumption is checked along the runs with the true derivative, not the judge's
  finite differences; V = x^T (h1 P1 + h2 P2) x is rebuilt from the JSON's P_k.
"""

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.design.fuzzy_claim import FuzzyClaim, judge_fuzzy
from tsfuzzy.design.spec import load_design
from tsfuzzy.models.literature import THW2003_A1, THW2003_A2, thw2003_model, thw2003_plant

DESIGN = Path(__file__).resolve().parents[1] / "designs" / "thw2003_fuzzy_lyapunov.toml"
A1, A2 = np.array(THW2003_A1), np.array(THW2003_A2)


def _rules3():
    As = []
    for T in (A1, A2):
        A = np.zeros((3, 3))
        A[:2, :2], A[2, 0], A[2, 2] = T, 1.0, 1.0
        As.append(A)
    return As


def h_by_hand(x):
    s = np.sin(x[..., 0])
    return np.stack([(1 + s) / 2, (1 - s) / 2], -1)


@pytest.fixture(scope="module")
def design_run(tmp_path_factory):
    import tsfuzzy.design.pipeline as pipeline

    out = tmp_path_factory.mktemp("thw")
    seen = {}
    real = pipeline.run_design

    def keep(spec, progress=None, **kw):
        seen["result"] = real(spec, progress=progress, **kw)
        return seen["result"]

    pipeline.run_design = keep
    try:
        code = main(["design", str(DESIGN), "--out", str(out)])
    finally:
        pipeline.run_design = real
    return code, json.loads((out / "certificate.json").read_text()), (out / "report.md").read_text(), seen["result"]


def test_the_pair_has_no_common_quadratic_p():
    lam = np.linalg.eigvals(A1 @ A2)
    assert np.any((np.abs(lam.imag) < 1e-12) & (lam.real < 0))
    assert sorted(np.round(lam.real, 1)) == [-52.4, -9.6]


def test_design_file_is_certified_with_the_rate_proved_and_quadratic_is_not(design_run):
    """The literature model records its memberships' structure, so the rate bound is proved (issue 25, item 5)."""
    code, doc, report, _ = design_run
    assert code == 0
    jsonschema.validate(doc, tsf.CERTIFICATE_SCHEMA)
    assert doc["kind"] == "fuzzy-lyapunov" and doc["verified"] is True and doc["status"] == "certified"
    assert doc["verdict"]["line"].startswith("certified (|dh_k/dt| <= phi_k proved)")
    proof = doc["bounds"]["fuzzy_lyapunov"]["rate_proof"]
    assert proof["status"] == "proved" and all(b <= 2.5 for b in proof["bound"])
    assert "Certificate: **certified**" in report and "proved on the certified set" in report
    # no common quadratic P exists for the (x1, x2) block, so neither quadratic comparison can succeed
    assert set(doc["comparisons"]) == {"these gains, quadratic V (wtg1996)", "quadratic PDC synthesis (wtg1996)"}
    assert all(c["verified"] is False for c in doc["comparisons"].values())
    assert doc["validation"]["verdict"] == "agrees" and doc["validation"]["contradicts"] == 0
    assert doc["bounds"]["fuzzy_lyapunov"]["membership_rate"] == [2.5, 2.5]


def test_every_run_keeps_v_decreasing_and_the_rate_within_phi(design_run):
    """Along each simulated run: V from the JSON's P_k nonincreasing, and the exact |dh/dt| <= phi."""
    _, doc, _, result = design_run
    fl = doc["bounds"]["fuzzy_lyapunov"]
    Pk, phi, level = np.array(fl["P_k"]), np.array(fl["membership_rate"]), fl["level"]
    P_hi = np.array(doc["P"])
    K = np.array(doc["gains"])  # (r, m, n)
    As, B = _rules3(), np.array([[0.0], [0.0], [1.0]])
    assert len(result.runs) == len(doc["validation"]["runs"]) >= 8
    for sim, row in zip(result.runs, doc["validation"]["runs"]):
        x = sim.x
        assert row["x0"] == pytest.approx(list(x[0]))
        assert x[0] @ P_hi @ x[0] <= level * (1 + 1e-9)  # covered: starts in the reported ellipsoid
        h = h_by_hand(x)
        V = np.einsum("tk,kij,ti,tj->t", h, Pk, x, x)
        assert V[0] <= level * (1 + 1e-9)
        assert np.all(np.diff(V) <= 1e-3 * V[:-1] + 1e-9 * V[0])
        u = -np.einsum("tk,kmn,tn->tm", h, K, x)
        xdot = np.einsum("tk,kij,tj->ti", h, np.array(As), x) + u @ B.T
        rate = np.abs(np.cos(x[:, 0]) * xdot[:, 0] / 2)  # |dh_1/dt| = |dh_2/dt|
        assert rate.max() <= phi[0]
        # the judge's mean rates never exceed the true rate in their interval (1e-3: between the grid points)
        assert row["max_rate_over_phi"] <= rate.max() / phi[0] * (1 + 1e-3)
        # ... and never below the true rate at the output points (the judge also evaluates it there)
        assert row["max_rate_over_phi"] >= rate.max() / phi[0] * (1 - 1e-6)
        assert np.linalg.norm(x[-1]) < 1e-6 * np.linalg.norm(x[0])


def _pushed_model():
    """Two rules x' = (u, 0) with the memberships of THW: under u = -6 x1, x' = (-3, 0) at x = (0.5, 0)."""
    return tsf.TSModel.from_matrices([np.zeros((2, 2))] * 2, [[1.0], [0.0]], memberships=h_by_hand)


def _claim(phi, gains=None):
    return FuzzyClaim(_pushed_model(), np.stack([np.eye(2), np.eye(2)]), np.array([phi, phi]), 1.0, gains)


def test_judge_finds_a_rate_above_phi():
    """x1 = 0.5 - 3 t: |dh_1/dt| = 1.5 cos(x1) >= 1.5 cos(0.5) = 1.316 everywhere, V = |x|^2 decreasing."""
    t = np.linspace(0.0, 0.15, 301)
    e = np.stack([0.5 - 3 * t, np.zeros_like(t)], -1)
    verdict, detail, nums = judge_fuzzy(_claim(1.0), t, e, 1e-3, 1e-9)
    assert verdict == "contradicts" and "assumption fails" in detail
    assert nums["max_rate_over_phi"] == pytest.approx(1.5 * np.cos(0.05), rel=2e-3)  # largest where x1 is least
    assert judge_fuzzy(_claim(1.6), t, e, 1e-3, 1e-9)[0] == "agrees"


def test_judge_sees_the_rate_at_the_output_points_on_a_coarse_grid():
    """Two output points with the same x1 (mean rate 0) while x' = (-3, 0) there: |dh_1/dt| = 1.5 cos(0.5)."""
    t = np.array([0.0, 1.0])
    e = np.array([[0.5, 0.0], [0.5, 0.0]])  # V = |x|^2 constant: the V check passes

    def claim(phi):
        return _claim(phi, np.array([[[6.0, 0.0]], [[6.0, 0.0]]]))

    verdict, detail, nums = judge_fuzzy(claim(1.0), t, e, 1e-3, 1e-9)
    assert verdict == "contradicts" and "rate along the TS closed loop at t = 0 s" in detail
    assert nums["max_rate_over_phi"] == pytest.approx(1.5 * np.cos(0.5), rel=1e-8)
    verdict, _, nums = judge_fuzzy(claim(1.4), t, e, 1e-3, 1e-9)
    assert verdict == "agrees" and nums["max_rate_over_phi"] == pytest.approx(1.5 * np.cos(0.5) / 1.4, rel=1e-8)
    # without the closed loop only the mean rate over the interval is seen: 0 here
    assert judge_fuzzy(_claim(1.0), t, e, 1e-3, 1e-9)[2]["max_rate_over_phi"] == 0.0


def test_design_judge_on_a_coarse_output_grid(design_run):
    """The design's claim, judged on 3 output points of a run: the rate is the exact one at those points."""
    from tsfuzzy.design.fuzzy_claim import fuzzy_claim

    _, doc, _, result = design_run
    fc, _ = fuzzy_claim(result.ts, result.certificate)
    K = np.array(doc["gains"])
    As, B = _rules3(), np.array([[0.0], [0.0], [1.0]])
    sim = max(result.runs, key=lambda s: np.ptp(s.x[:, 0]))
    pick = np.linspace(0, len(sim.t) - 1, 3).astype(int)
    t, x = sim.t[pick], sim.x[pick]
    h = h_by_hand(x)
    xdot = np.einsum("tk,kij,tj->ti", h, np.array(As), x) - np.einsum("tk,kmn,tn->tm", h, K, x) @ B.T
    exact = np.abs(np.cos(x[:, 0]) * xdot[:, 0] / 2).max() / doc["bounds"]["fuzzy_lyapunov"]["membership_rate"][0]
    verdict, _, nums = judge_fuzzy(fc, t, x, 1e-3, 1e-9)
    assert verdict == "agrees" and nums["max_rate_over_phi"] == pytest.approx(exact, rel=1e-6)


def test_judge_finds_v_increasing():
    t = np.linspace(0.0, 1.0, 101)
    e = np.stack([np.zeros_like(t), 0.1 + 0.01 * t], -1)  # h constant (x1 = 0), V = x2^2 grows 21%
    verdict, detail, _ = judge_fuzzy(_claim(1.0), t, e, 1e-3, 1e-9)
    assert verdict == "contradicts" and "does not decrease" in detail


def test_rulewise_lqr_certified_with_a_fuzzy_v(tmp_path):
    text = DESIGN.read_text().replace('method = "synthesis"\nlyapunov = "fuzzy"\nmembership_rate = 2.5',
                                      'method = "rulewise-lqr"\nQ = [1.0, 1.0, 1.0]\nR = [1.0]\n\n[certificate]\n'
                                      'lyapunov = "fuzzy"\nmembership_rate = 1.0')
    text = text.replace("n_points = 4001", "n_points = 801").replace("t_final = 8.0", "t_final = 4.0")
    assert 'method = "rulewise-lqr"' in text
    path = tmp_path / "lqr.toml"
    path.write_text(text)
    assert main(["design", str(path), "--out", str(tmp_path / "out")]) == 0
    doc = json.loads((tmp_path / "out" / "certificate.json").read_text())
    assert doc["kind"] == "fuzzy-lyapunov" and doc["validation"]["verdict"] == "agrees"
    assert list(doc["comparisons"]) == ["these gains, quadratic V (wtg1996)"]
    # the gains are rule-wise LQR's: each rule's Riccati gain, computed here with python-control
    import control

    ts = thw2003_model(actuated=True)
    for j, rule in enumerate(ts.rules):
        Kj, _, _ = control.lqr(rule.A, rule.B, np.eye(3), np.eye(1))
        assert np.allclose(doc["gains"][j], Kj, rtol=1e-6, atol=1e-9)


def test_a_polynomial_p_in_a_design_file_certifies_a_larger_rate(tmp_path):
    """[gains] lyapunov_degree = 3 with Pólya 3: phi = 8 certifies (beyond the degree-1 synthesis, about 5.9), the
    rate bound proved, and every run keeps the polynomial V decreasing."""
    text = DESIGN.read_text().replace('membership_rate = 2.5', 'membership_rate = 8.0\nlyapunov_degree = 3\n'
                                      'relaxation = "polya"\ndegree = 3')
    text = text.replace("n_points = 4001", "n_points = 801").replace("t_final = 8.0", "t_final = 4.0")
    path = tmp_path / "poly.toml"
    path.write_text(text)
    assert main(["design", str(path), "--out", str(tmp_path / "out")]) == 0
    doc = json.loads((tmp_path / "out" / "certificate.json").read_text())
    fl = doc["bounds"]["fuzzy_lyapunov"]
    assert doc["status"] == "certified" and fl["lyapunov_degree"] == 3 and fl["polya_degree"] == 3
    assert fl["rate_proof"]["status"] == "proved" and doc["validation"]["verdict"] == "agrees"
    assert doc["validation"]["contradicts"] == 0


@pytest.mark.parametrize("edit, words", [
    (('membership_rate = 2.5', 'membership_rate = 0.0'), "membership_rate must be a number > 0"),
    (('membership_rate = 2.5', 'membership_rate = "fast"'), "membership_rate must be a number > 0"),
    (('membership_rate = 2.5', 'membership_rate = [true, 1.0]'), "membership_rate must be a number > 0"),
    (('membership_rate = 2.5', 'membership_rate = 2.5\ndecay_rate = 0.1'), "gains.decay_rate does not apply"),
    (('membership_rate = 2.5', 'membership_rate = 2.5\nrelaxation = "tanaka1998"'), "no fuzzy-Lyapunov form"),
    (('lyapunov = "fuzzy"\nmembership_rate = 2.5', 'lyapunov = "fuzzy"'), "membership_rate is required"),
    (('lyapunov = "fuzzy"\nmembership_rate = 2.5', 'membership_rate = 2.5'), "applies to lyapunov = 'fuzzy'"),
    (('lyapunov = "fuzzy"', 'lyapunov = "sos"'), "gains.lyapunov must be one of"),
    (('[validation]', '[certificate]\nmembership_rate = 1.0\n\n[validation]'), "does not apply to a synthesis"),
    (('[model]\ntype = "factory"', '[model]\ntype = "factory"\ndt = 0.01'),
     "model.dt does not apply with lyapunov = 'fuzzy'"),
    (('membership_rate = 2.5', 'membership_rate = 2.5\nlyapunov_degree = 0'), "gains.lyapunov_degree"),
    (('membership_rate = 2.5', 'membership_rate = 2.5\nrate_term = "exact"'), "rate_term must be one of"),
    (('membership_rate = 2.5', 'membership_rate = 2.5\nlyapunov_degree = 2\nrate_term = "slack"'),
     "no polynomial form"),
    (('membership_rate = 2.5', 'membership_rate = 2.5\ndegree = 3'), "gains.degree does not apply"),
    (('lyapunov = "fuzzy"\nmembership_rate = 2.5', 'rate_term = "vertices"'), "applies to lyapunov = 'fuzzy' only"),
    (('[validation]', '[certificate]\nlyapunov_degree = 2\n\n[validation]'), "does not apply to a synthesis"),
])
def test_bad_fuzzy_keys_are_refused_by_name(edit, words, tmp_path):
    text = DESIGN.read_text()
    assert edit[0] in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(tsf.DesignFileError, match=words.replace("(", r"\(").replace(")", r"\)")):
        load_design(path)


def test_one_rate_per_rule_is_checked_against_the_model(tmp_path, capsys):
    path = tmp_path / "three.toml"
    path.write_text(DESIGN.read_text().replace("membership_rate = 2.5", "membership_rate = [2.0, 2.0, 2.0]"))
    assert main(["design", str(path), "--out", str(tmp_path / "o")]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "gains.membership_rate = [2.0, 2.0, 2.0] needs one number per rule: the model has 2 rules" in err


def test_fuzzy_on_a_guaranteed_cost_or_friction_bounds_design_is_refused(tmp_path):
    root = DESIGN.parents[0]
    fuzzy_certificate = '[certificate]\nlyapunov = "fuzzy"\nmembership_rate = 1.0\n\n[validation]'
    cost = (root / "pendulum_guaranteed_cost.toml").read_text().replace("[validation]", fuzzy_certificate)
    (tmp_path / "cost.toml").write_text(cost)
    with pytest.raises(tsf.DesignFileError, match="guaranteed-cost"):
        load_design(tmp_path / "cost.toml")
    lugre = (root / "lugre_saturated.toml").read_text()
    assert '[certificate]\noutput = "x"' in lugre
    lugre = lugre.replace('[certificate]\noutput = "x"', '[certificate]', 1).replace(
        "[gains]", '[gains]\nlyapunov = "fuzzy"\nmembership_rate = 1.0', 1)
    (tmp_path / "fb.toml").write_text(lugre)
    with pytest.raises(tsf.DesignFileError, match="disturbance E w"):
        load_design(tmp_path / "fb.toml")


def test_literature_plant_is_its_ts_model():
    plant, ts = thw2003_plant()
    rng = np.random.default_rng(3)
    X, U = rng.uniform(-1, 1, (50, 3)), rng.uniform(-1, 1, (50, 1))
    h = h_by_hand(X)
    by_hand = np.einsum("tk,kij,tj->ti", h, np.array(_rules3()), X) + U @ np.array([[0.0, 0.0, 1.0]])
    assert np.allclose(plant.dynamics(0.0, X, U), by_hand, rtol=1e-13, atol=1e-14)
    assert ts.exact and ts.origin.covers_plant and ts.region == {s: (-1.0, 1.0) for s in ("x1", "x2", "x3")}
    with pytest.raises(tsf.ParameterError, match="half_width"):
        thw2003_model(half_width=0.0)


_INEXACT_FACTORY = '''
from tsfuzzy.models.literature import thw2003_plant
from tsfuzzy.ts.model import TSModel


def plant():
    p, ts = thw2003_plant()
    return p, TSModel(list(ts.rules), state_names=ts.state_names, input_names=ts.input_names,
                      memberships=ts.memberships, exact=False, region=ts.region)
'''


def test_a_model_that_is_not_exact_is_shown_not_judged(tmp_path):
    """A certificate of a model that is not exact covers no plant run (it crashed before: V with 0 coordinates)."""
    (tmp_path / "n4_inexact_thw.py").write_text(_INEXACT_FACTORY)
    text = DESIGN.read_text().replace("tsfuzzy.models.literature:thw2003_plant", "n4_inexact_thw:plant")
    text = text.replace("n_points = 4001", "n_points = 401").replace("t_final = 8.0", "t_final = 2.0")
    (tmp_path / "inexact.toml").write_text(text)
    code = main(["design", str(tmp_path / "inexact.toml"), "--out", str(tmp_path / "out")])
    assert code == 0
    doc = json.loads((tmp_path / "out" / "certificate.json").read_text())
    assert doc["validation"]["verdict"] == "no run covered"
    assert all(row["verdict"] == "not covered" for row in doc["validation"]["runs"])
