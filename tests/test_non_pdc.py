"""The non-PDC law u = -F(h) X(h)^-1 x with V = x^T X(h)^-1 x (issue 25, item 4).

Expected results come from outside the code under test:

- one rule: the law is u = -F X^-1 x, and the certificate is true iff A - B F X^-1 is Hurwitz (its
  eigenvalues by numpy); the LMI He(A X - B F) < 0 with X > 0 is Lyapunov's equation for P = X^-1;
- a matrix worked by hand: (0.5 F_1 + 0.5 F_2)(0.5 X_1 + 0.5 X_2)^-1 for F = (1, 0), (2, 0) and X = I, 2I
  is (1.5, 0) / 1.5 = (1, 0);
- the Tanaka-Hori-Wang actuated pair (where no quadratic PDC design exists): the plant simulated with the
  law by a tight-tolerance Radau run from the boundary of the certified region, V = x^T X(h)^-1 x computed
  here from the certificate's X_k, must decrease, and h_1 = (1 + sin x1) / 2 must change no faster than phi
  (its rate cos(x1) x1' / 2 by hand, along the run);
- the largest phi certified: non-PDC >= the PDC synthesis with the rate term at its vertices (5.91, the
  published slack form 2.97), each phi re-checked from its file.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.certificates import recheck_file
from tsfuzzy.cli.verify import exit_status
from tsfuzzy.exceptions import ParameterError, ShapeError
from tsfuzzy.models.literature import thw2003_model, thw2003_plant


@pytest.fixture(scope="module")
def design():
    return tsf.synthesize(thw2003_model(actuated=True), lyapunov="fuzzy", membership_rate=2.5, law="non-pdc")


def test_the_law_between_the_rules_by_hand():
    ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
                                   memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
    law = tsf.NonPDC(ts, [[[1.0, 0.0]], [[2.0, 0.0]]], [np.eye(2), 2 * np.eye(2)])
    np.testing.assert_allclose(law.gain_at(np.zeros(2)), [[1.0, 0.0]], rtol=1e-15)
    with pytest.raises(ShapeError, match="positive definite"):
        tsf.NonPDC(ts, [[[1.0, 0.0]]], [np.eye(2), -np.eye(2)])


@pytest.mark.parametrize("a", [-1.0, 0.5, 3.0])
def test_one_rule_is_lyapunov_for_the_closed_loop(a):
    """x' = A x + B u with one rule: the certified law makes A - B F X^-1 Hurwitz (numpy's eigenvalues)."""
    A = np.array([[0.0, 1.0], [a, -0.2]])
    one = tsf.TSModel.from_matrices([A], [[[0.0], [1.0]]], memberships=lambda x: np.ones(x.shape[:-1] + (1,)),
                                    region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)})
    d = tsf.synthesize(one, lyapunov="fuzzy", membership_rate=1.0, law="non-pdc")
    assert d.verified and d.gains is None and isinstance(d.law, tsf.NonPDC)
    K = d.law.gain_at(np.zeros(2))
    assert np.linalg.eigvals(A - np.array([[0.0], [1.0]]) @ K).real.max() < 0
    np.testing.assert_allclose(d.certificate.gains[0], K, rtol=1e-12)


def test_the_loop_on_the_plant_decreases_v_within_the_rate_bound(design):
    cert = design.certificate
    assert cert.status == "certified" and cert.bounds["fuzzy_lyapunov"]["law"] == "non-pdc"
    fl = cert.bounds["fuzzy_lyapunov"]
    X, c, phi = np.array(fl["X_k"]), fl["level"], fl["membership_rate"][0]
    P = np.asarray(cert.P)  # the inner ellipsoid x^T P x <= c reported as the region of attraction
    plant, ts = thw2003_plant()
    w, V = np.linalg.eigh(P)
    for k in range(3):  # points on the boundary of the inner ellipsoid, in and around the eigen-directions
        u = V @ np.array([np.cos(k), np.sin(k), np.cos(2 * k)])
        x0 = u * np.sqrt(c / (u @ P @ u)) * (1 - 1e-9)
        sim = tsf.simulate(plant, design.law, 5.0, x0=x0, method="radau", rtol=1e-10, n_points=2001)
        x = sim.x
        h1 = (1 + np.sin(x[:, 0])) / 2
        H = np.stack([h1, 1 - h1], -1)
        Vt = np.einsum("na,nab,nb->n", x, np.linalg.inv(np.einsum("nk,kab->nab", H, X)), x)
        assert Vt[0] <= c * (1 + 1e-9)
        assert np.all(np.diff(Vt) <= 1e-12 * c), np.diff(Vt).max()
        assert Vt[-1] < 1e-3 * Vt[0]
        x1dot = h1 * (-5 * x[:, 0] - 4 * x[:, 1]) + (1 - h1) * (-2 * x[:, 0] - 4 * x[:, 1])  # A1, A2 by hand
        rate = np.abs(np.cos(x[:, 0]) * x1dot / 2)
        assert rate.max() <= phi


def test_it_certifies_more_than_the_pdc_synthesis_and_its_file_verifies(design):
    ts = thw2003_model(actuated=True)
    best = tsf.synthesize(ts, lyapunov="fuzzy", membership_rate="max", law="non-pdc")
    pdc = tsf.synthesize(ts, lyapunov="fuzzy", membership_rate="max")
    phi_np = best.certificate.bounds["fuzzy_lyapunov"]["phi_max"]
    phi_pdc = pdc.certificate.bounds["fuzzy_lyapunov"]["phi_max"]
    assert phi_np >= phi_pdc > 5.5 and phi_np > 6.5
    assert not tsf.synthesize(ts, lyapunov="fuzzy", membership_rate=1.05 * phi_np, law="non-pdc").verified
    for d in (design, best):
        code = exit_status(recheck_file(d.certificate.to_json()))
        assert code == 0


def test_the_file_is_the_law(design):
    doc = json.loads(design.certificate.to_json())
    for key, how in (("X_k", lambda X: (np.array(X) * np.array([1.0, -1.0])[:, None, None]).tolist()),
                     ("F_j", lambda F: (np.array(F) * 0.0).tolist()),
                     ("X_hi", lambda X: (np.array(X) * 0.5).tolist())):
        bad = copy.deepcopy(doc)
        bad["bounds"]["fuzzy_lyapunov"][key] = how(bad["bounds"]["fuzzy_lyapunov"][key])
        res = recheck_file(json.dumps(bad))
        assert exit_status(res) == 1, (key, res.message)
    bad = copy.deepcopy(doc)  # gains that are not the law at the rules
    bad["gains"][0][0][0] += 1.0
    assert exit_status(recheck_file(json.dumps(bad))) == 1


def test_what_it_refuses():
    ts = thw2003_model(actuated=True)
    with pytest.raises(ParameterError, match="certify takes PDC gains"):
        tsf.certify(ts, np.zeros((2, 1, 3)), lyapunov="fuzzy", membership_rate=1.0, law="non-pdc")
    with pytest.raises(ParameterError, match="lyapunov_degree"):
        tsf.synthesize(ts, lyapunov="fuzzy", membership_rate=1.0, law="non-pdc", lyapunov_degree=2,
                       relaxation="polya", degree=2)
    with pytest.raises(ParameterError, match="law"):
        tsf.synthesize(ts, lyapunov="fuzzy", membership_rate=1.0, law="nonpdc")
    with pytest.raises(ParameterError, match="law"):
        tsf.synthesize(ts, law="non-pdc")  # a quadratic V: the option belongs to lyapunov="fuzzy"


def test_an_input_bound_is_imposed_and_met_on_the_plant():
    """input_bound=2: the clip never acts in the certified set, by a tight simulation of the plant from the
    boundary of the reported region; the free design's law reaches far beyond it on its own set."""
    ts = thw2003_model(actuated=True)
    d = tsf.synthesize(ts, lyapunov="fuzzy", membership_rate=2.5, law="non-pdc", input_bound=2.0)
    cert = d.certificate
    assert cert.status == "certified" and cert.input_bound["requested"] == 2.0
    assert cert.input_bound["achieved"] <= 2.0 and cert.bounds["fuzzy_lyapunov"]["level"] <= 1.0
    P, c = np.asarray(cert.P), cert.region_of_attraction["level"]
    plant, _ = thw2003_plant()
    w, V = np.linalg.eigh(P)
    peak = 0.0
    for k in range(3):
        u = V @ np.array([np.cos(k), np.sin(k), np.cos(2 * k)])
        x0 = u * np.sqrt(c / (u @ P @ u)) * (1 - 1e-9)
        sim = tsf.simulate(plant, d.law, 5.0, x0=x0, method="radau", rtol=1e-9)
        peak = max(peak, float(np.abs(sim.u).max()))
    assert 0.1 < peak <= 2.0
    doc = json.loads(cert.to_json())
    assert exit_status(recheck_file(json.dumps(doc))) == 0
    bad = copy.deepcopy(doc)
    bad["input_bound"]["requested"] = 0.5 * doc["input_bound"]["achieved"]  # a bound the law does not keep
    assert exit_status(recheck_file(json.dumps(bad))) == 1
    free = tsf.synthesize(ts, lyapunov="fuzzy", membership_rate=2.5, law="non-pdc").certificate
    assert free.input_bound is None
    with pytest.raises(ParameterError, match="non-PDC"):
        tsf.synthesize(ts, lyapunov="fuzzy", membership_rate=2.5, input_bound=2.0)


def test_the_shipped_design_thw2003_non_pdc_runs_judged_within_its_bound():
    """designs/thw2003_non_pdc.toml: certified, every validation run starts in the reported ellipsoid, keeps
    V = x^T X(h)^-1 x (from the file's X_k, here) nonincreasing and |u| <= input_bound (the clip never acts)."""
    from pathlib import Path

    from tsfuzzy.design.pipeline import run_design
    from tsfuzzy.design.spec import load_design
    from tsfuzzy.reports.design_report import design_certificate_json

    result = run_design(load_design(Path(__file__).resolve().parents[1] / "designs" / "thw2003_non_pdc.toml"))
    doc = json.loads(design_certificate_json(result))
    assert doc["status"] == "certified" and doc["validation"]["verdict"] == "agrees"
    assert doc["validation"]["contradicts"] == 0 and doc["input_bound"]["requested"] == 2.0
    assert exit_status(recheck_file(json.dumps(doc))) == 0
    fl = doc["bounds"]["fuzzy_lyapunov"]
    X, c, P = np.array(fl["X_k"]), fl["level"], np.array(doc["P"])
    assert len(result.runs) >= 8
    for sim in result.runs:
        x = sim.x
        assert x[0] @ P @ x[0] <= c * (1 + 1e-9)
        h1 = (1 + np.sin(x[:, 0])) / 2
        Xh = h1[:, None, None] * X[0] + (1 - h1)[:, None, None] * X[1]
        V = np.einsum("ta,tab,tb->t", x, np.linalg.inv(Xh), x)
        assert np.all(np.diff(V) <= 1e-3 * V[:-1] + 1e-9 * V[0])
        assert np.abs(sim.u).max() <= 2.0


@pytest.mark.parametrize("edit, words", [
    (('law = "non-pdc"', 'law = "nonpdc"'), "must be one of"),
    (('lyapunov = "fuzzy"\n', ''), "applies to lyapunov = 'fuzzy' only"),
    (('law = "non-pdc"\n', ''), "input_bound"),  # the PDC fuzzy conditions impose no input bound
    (('input_bound = 2.0', 'lyapunov_degree = 2'), "does not apply with law = 'non-pdc'"),
])
def test_bad_non_pdc_keys_are_refused_by_name(edit, words, tmp_path):
    from pathlib import Path

    from tsfuzzy.design.spec import load_design
    from tsfuzzy.exceptions import DesignFileError

    text = (Path(__file__).resolve().parents[1] / "designs" / "thw2003_non_pdc.toml").read_text()
    assert edit[0] in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(*edit))
    with pytest.raises(DesignFileError, match=words):
        load_design(path)
