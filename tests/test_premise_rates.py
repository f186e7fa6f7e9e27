"""Rate bounds per premise of product memberships (issue 25, item 3): membership_rate={"s1": phi, "s2": phi}.

Expected results come from outside the code under test:

- a four-rule product model: the Tanaka-Hori-Wang pair A1, A2 as the two ends of premise 1 (w1 =
  (1 + sin x1) / 2) and a second premise w2 = (1 + sin x2) / 2 adding D2; by hand here, the memberships
  h = ((1 - w1)(1 - w2), (1 - w1) w2, w1 (1 - w2), w1 w2) in the order of the model's premise vertices, their
  rates by the product rule, and V' = x^T (He(P(h) A(h)) + sum_j (dh_j/dt) P_j) x evaluated on a dense grid of
  (w1, w2) at the corners of the premise-rate box: every eigenvalue negative for the certified P_k;
- a bound per premise phi implies |dh_j/dt| <= 2 phi per rule, and the conditions per rule at 2 phi fail
  where the conditions per premise hold (they check rates no premise makes);
- the plant simulated (tight Radau) from the certified ellipsoid's boundary: V from the file's P_k
  nonincreasing, each premise's rate |dw_k/dt| = |cos(x_k) x_k'| / 2 (by hand) within phi.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.certificates import recheck_file
from tsfuzzy.cli.verify import exit_status
from tsfuzzy.exceptions import CertificateFileError, ParameterError
from tsfuzzy.models.literature import THW2003_A1, THW2003_A2

A1, A2 = np.array(THW2003_A1, dtype=float), np.array(THW2003_A2, dtype=float)
A0, D1 = (A1 + A2) / 2, (A1 - A2) / 2
D2 = np.array([[0.0, 0.5], [-1.0, 0.0]])
REGION = {"x1": (-np.pi / 2, np.pi / 2), "x2": (-np.pi / 2, np.pi / 2)}
PHI = 5.0


def product_model():
    lpv = tsf.QuasiLPV(A0, np.zeros((2, 1)), (D1, D2), (np.zeros((2, 1)),) * 2,
                       (tsf.SchedulingVariable("s1", "sin(x1)", ("x1",)),
                        tsf.SchedulingVariable("s2", "sin(x2)", ("x2",))), ("x1", "x2"), ("u",))
    return tsf.sector_model(lpv, REGION)


@pytest.fixture(scope="module")
def cert():
    return tsf.certify(product_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate={"s1": PHI, "s2": PHI})


def _by_hand(w1, w2, v1, v2, bits):
    """h_j and dh_j/dt of the product memberships for weights (w1, w2) and their rates (v1, v2)."""
    w, v = (w1, w2), (v1, v2)
    h, hd = [], []
    for b in bits:
        f = [w[k] if b[k] else 1 - w[k] for k in range(2)]
        d = [v[k] if b[k] else -v[k] for k in range(2)]
        h.append(f[0] * f[1])
        hd.append(d[0] * f[1] + f[0] * d[1])
    return np.array(h), np.array(hd)


def test_the_certificate_holds_on_a_grid_of_memberships_and_premise_rates(cert):
    ts = product_model()
    assert cert.status == "certified" and cert.bounds["fuzzy_lyapunov"]["rate_of"] == "premises"
    bits = np.array(ts.premise_form.vertices)
    # the rules by hand: A0 + (2 w1 - 1) D1 + (2 w2 - 1) D2 at the vertices
    As = [A0 + (2 * b[0] - 1) * D1 + (2 * b[1] - 1) * D2 for b in bits]
    np.testing.assert_allclose(np.array(ts.As), As, atol=1e-12)
    P = np.array(cert.bounds["fuzzy_lyapunov"]["P_k"])
    worst = -np.inf
    g = np.linspace(0.0, 1.0, 61)
    for w1 in g:
        for w2 in g:
            for v1 in (-PHI, PHI):
                for v2 in (-PHI, PHI):
                    h, hd = _by_hand(w1, w2, v1, v2, bits)
                    Ph, Ah = np.einsum("j,jab->ab", h, P), np.einsum("j,jab->ab", h, np.array(As))
                    M = Ph @ Ah + Ah.T @ Ph + np.einsum("j,jab->ab", hd, P)
                    worst = max(worst, float(np.linalg.eigvalsh(M).max()))
    assert worst < 0


def test_per_premise_certifies_what_the_implied_per_rule_bound_cannot(cert):
    ts = product_model()
    per_rule = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=2 * PHI, lyapunov_degree=1)
    assert cert.verified and not per_rule.verified


def test_runs_of_the_plant_keep_v_decreasing_and_each_premise_rate_within_phi(cert):
    ts = product_model()
    fl = cert.bounds["fuzzy_lyapunov"]
    P, c, Pin = np.array(fl["P_k"]), fl["level"], np.asarray(cert.P)
    bits = np.array(ts.premise_form.vertices)
    As = np.array(ts.As)
    plant = tsf.NonlinearPlant(lambda t, x, u: np.einsum("...j,jab,...b->...a", ts.memberships(x), As, x),
                               ("x1", "x2"), ("u",))
    w, V = np.linalg.eigh(Pin)
    for k in range(4):
        d = V @ np.array([np.cos(1.3 * k), np.sin(1.3 * k)])
        x0 = d * np.sqrt(c / (d @ Pin @ d)) * (1 - 1e-9)
        x = tsf.simulate(plant, None, 4.0, x0=x0, method="radau", rtol=1e-10, n_points=2001).x
        w1, w2 = (1 + np.sin(x[:, 0])) / 2, (1 + np.sin(x[:, 1])) / 2
        H = np.stack([_by_hand(a, b, 0.0, 0.0, bits)[0] for a, b in zip(w1, w2)])
        Vt = np.einsum("ta,tk,kab,tb->t", x, H, P, x)
        assert Vt[0] <= c * (1 + 1e-9) and np.all(np.diff(Vt) <= 1e-10 * c)
        xd = np.einsum("tj,jab,tb->ta", H, As, x)
        assert np.abs(np.cos(x[:, 0]) * xd[:, 0] / 2).max() <= PHI
        assert np.abs(np.cos(x[:, 1]) * xd[:, 1] / 2).max() <= PHI


def test_the_file_is_re_checked_with_its_premise_rates(cert):
    doc = json.loads(cert.to_json())
    assert exit_status(recheck_file(json.dumps(doc))) == 0
    bad = json.loads(json.dumps(doc))
    bad["bounds"]["fuzzy_lyapunov"]["membership_rate"] = [3 * PHI, 3 * PHI]  # rates the LMIs did not check
    assert exit_status(recheck_file(json.dumps(bad))) == 1
    bad = json.loads(json.dumps(doc))
    del bad["bounds"]["fuzzy_lyapunov"]["rate_of"]  # two bounds read per rule for four rules: malformed
    with pytest.raises(CertificateFileError, match="membership_rate"):  # (tsfuzzy verify: exit 2)
        recheck_file(json.dumps(bad))


def test_synthesis_pdc_and_non_pdc_take_premise_rates():
    lpv = tsf.QuasiLPV(A0, np.array([[0.0], [1.0]]), (D1, D2), (np.zeros((2, 1)),) * 2,
                       (tsf.SchedulingVariable("s1", "sin(x1)", ("x1",)),
                        tsf.SchedulingVariable("s2", "sin(x2)", ("x2",))), ("x1", "x2"), ("u",))
    ts = tsf.sector_model(lpv, REGION)
    for law in ("pdc", "non-pdc"):
        d = tsf.synthesize(ts, lyapunov="fuzzy", membership_rate={"s1": PHI, "s2": PHI}, law=law)
        assert d.verified, (law, d.certificate.reasons[0])
        assert exit_status(recheck_file(d.certificate.to_json())) == 0


def test_what_is_refused():
    ts = product_model()
    with pytest.raises(ParameterError, match="each premise"):
        tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate={"s1": 1.0})
    with pytest.raises(ParameterError, match="> 0"):
        tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate={"s1": 1.0, "s2": -1.0})
    with pytest.raises(ParameterError, match="slack"):
        tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate={"s1": 1.0, "s2": 1.0},
                    rate_term="slack")
    plain = tsf.TSModel.from_matrices([A1, A2], np.zeros((2, 1)), memberships=lambda x: np.stack(
        [(1 + np.sin(x[..., 0])) / 2, (1 - np.sin(x[..., 0])) / 2], -1), region=REGION)
    with pytest.raises(ParameterError, match="premise structure"):
        tsf.certify(plain, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate={"s": 1.0})


def test_a_design_file_takes_a_table_of_premise_rates(tmp_path):
    """[gains] membership_rate = {"sin(x1)" = 2.5} on the THW design: one premise, so the same bound as per rule
    (|dh_1/dt| = |dw/dt|): certified, judged along the runs on the premise's rate."""
    from pathlib import Path

    from tsfuzzy.design.pipeline import run_design
    from tsfuzzy.design.spec import load_design

    text = (Path(__file__).resolve().parents[1] / "designs" / "thw2003_fuzzy_lyapunov.toml").read_text()
    assert "membership_rate = 2.5" in text
    path = tmp_path / "premise.toml"
    path.write_text(text.replace("membership_rate = 2.5", 'membership_rate = {"sin(x1)" = 2.5}'))
    result = run_design(load_design(path))
    cert = result.certificate
    assert cert.status == "certified" and cert.bounds["fuzzy_lyapunov"]["rate_of"] == "premises"
    assert cert.bounds["fuzzy_lyapunov"]["membership_rate"] == [2.5]
    assert result.validation_summary["verdict"] == "agrees"
