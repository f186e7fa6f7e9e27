"""A fuzzy Lyapunov certificate re-checked from its file: LMIs, level set and the rate bound (issue 25, item 5).

Expected results come from outside the code under test:

- the formulas of :mod:`tsfuzzy.ts.expressions` evaluated by hand (sin(pi/2) + 2^2/2 = 3), and their
  interval enclosures holding every sampled value of the box;
- the Tanaka-Hori-Wang memberships h_1 = (1 + sin(a x1)) / 2 have dh_1/dt = a cos(a x1) x1' / 2, x1' the
  first row of the TS loop, evaluated by hand on a grid of the certified level set: a file whose
  formula is changed so that this rate exceeds phi on the set must fail ``tsfuzzy verify``, and the
  bound the re-run proof keeps must hold the hand-computed rate of the file as written;
- each form (vertex and slack rate terms, polynomial P(h) analysis, PDC and polynomial synthesis) passes
  the re-check as written and fails it with one matrix entry changed (the LMIs are the file's).
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.certificates import recheck_file
from tsfuzzy.cli.verify import exit_status
from tsfuzzy.exceptions import ParameterError
from tsfuzzy.models.literature import THW2003_A1, THW2003_A2, thw2003_model
from tsfuzzy.ts.derivatives import gradient_enclosure
from tsfuzzy.ts.expressions import StateExpression
from tsfuzzy.ts.lpv import QuasiLPV, SchedulingVariable

A1, A2 = np.array(THW2003_A1, dtype=float), np.array(THW2003_A2, dtype=float)
REGION = {"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)}


def verify(doc) -> tuple[int, object]:
    res = recheck_file(doc if isinstance(doc, str) else json.dumps(doc))
    return exit_status(res), res


# --- formulas ------------------------------------------------------------------------------------------
def test_a_formula_is_evaluated_as_written():
    f = StateExpression("sin(x1) + x2**2 / 2 - 3 * cos(pi * x2)", ("x1", "x2"))
    assert float(f(np.array([np.pi / 2, 2.0]))) == pytest.approx(1.0 + 2.0 - 3.0)
    X = np.random.default_rng(0).uniform(-2, 2, (50, 2))
    np.testing.assert_allclose(f(X), np.sin(X[:, 0]) + X[:, 1] ** 2 / 2 - 3 * np.cos(np.pi * X[:, 1]), rtol=1e-15)
    assert f.depends_on == ("x1", "x2") and StateExpression("tanh(q)", ("p", "q")).depends_on == ("q",)


def test_a_formula_runs_on_intervals():
    f = StateExpression("exp(-x1) * sin(x2) + sqrt(1 + x1**2)", ("x1", "x2"))
    lo, hi = np.array([0.1, -0.4]), np.array([0.7, 0.9])
    value, grad = gradient_enclosure(f, lo, hi)
    X = lo + (hi - lo) * np.random.default_rng(1).uniform(size=(2000, 2))
    v = f(X)
    assert value.lo <= v.min() and v.max() <= value.hi
    d1 = -np.exp(-X[:, 0]) * np.sin(X[:, 1]) + X[:, 0] / np.sqrt(1 + X[:, 0] ** 2)  # by hand
    d2 = np.exp(-X[:, 0]) * np.cos(X[:, 1])
    assert grad[0].lo <= d1.min() and d1.max() <= grad[0].hi and grad[1].lo <= d2.min() and d2.max() <= grad[1].hi


@pytest.mark.parametrize("text", ["__import__('os').system('true')", "x1.real", "x3", "sin(x1, x2)",
                                  "x1 if x2 else 0", "lambda: 1", "x1[0]", "sin(x=1)", "x1 < 2", "(x1, x2)",
                                  "", "open('f')", "x1" + " + x1" * 1000])
def test_anything_outside_the_grammar_is_refused(text):
    with pytest.raises(ParameterError):
        StateExpression(text, ("x1", "x2"))


def test_a_scheduling_formula_reading_an_unlisted_state_is_refused():
    with pytest.raises(ParameterError, match="depends_on"):
        QuasiLPV(np.zeros((2, 2)), np.zeros((2, 1)), (np.eye(2),), (np.zeros((2, 1)),),
                 (SchedulingVariable("s", "sin(x2)", ("x1",)),), ("x1", "x2"), ("u",))
    with pytest.raises(ParameterError, match="bind it"):
        SchedulingVariable("s", "sin(x1)", ("x1",)).values(np.zeros((1, 2)))


# --- the file re-checked ----------------------------------------------------------------------------------
def _grid_rate(doc, a: float = 1.0) -> float:
    """max |dh_1/dt| of h_1 = (1 + sin(a x1)) / 2 along the file's TS loop (zero gains: B = 0) on the grid
    points of the region inside Omega_c (V from the file's P_k), by hand."""
    fl = doc["bounds"]["fuzzy_lyapunov"]
    P, c = np.array(fl["P_k"]), fl["level"]
    g = np.linspace(-1.0, 1.0, 401)
    X = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    h1 = (1 + np.sin(X[:, 0])) / 2  # V uses the memberships the certificate was made with
    V = np.einsum("nk,kab,na,nb->n", np.stack([h1, 1 - h1], -1), P, X, X)
    X = X[V <= c]
    h1 = (1 + np.sin(a * X[:, 0])) / 2
    x1dot = (h1[:, None] * (X @ A1.T) + (1 - h1)[:, None] * (X @ A2.T))[:, 0]
    return float(np.max(np.abs(a * np.cos(a * X[:, 0]) * x1dot / 2)))


def test_the_proved_rate_bound_is_proved_again_from_the_file():
    cert = tsf.certify(thw2003_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=4.0)
    assert cert.status == "certified"
    doc = json.loads(cert.to_json())
    assert doc["bounds"]["fuzzy_lyapunov"]["premises"]["expressions"] == ["sin(x1)"]
    code, res = verify(doc)
    assert code == 0, res.message
    assert any("proved again" in r.label and r.passed for r in res.rows)
    assert max(doc["bounds"]["fuzzy_lyapunov"]["rate_proof"]["bound"]) >= _grid_rate(doc)
    for a in (3.0, 5.0):  # faster memberships in the file: the hand-computed rate exceeds phi on the set
        assert _grid_rate(doc, a) > 4.0
        bad = copy.deepcopy(doc)
        bad["bounds"]["fuzzy_lyapunov"]["premises"]["expressions"] = [f"sin({a:g} * x1)"]
        code, res = verify(bad)
        assert code == 1 and "rate bound proved again" in res.failing, res.message


def test_a_certified_file_without_its_proof_fails():
    doc = json.loads(tsf.certify(thw2003_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=1.0).to_json())
    del doc["bounds"]["fuzzy_lyapunov"]["rate_proof"]
    code, res = verify(doc)
    assert code == 1 and "holds the proof" in res.failing


def _forms():
    ts, act = thw2003_model(), thw2003_model(actuated=True)
    yield "vertices", tsf.certify(ts, np.zeros((2, 1, 2)), lyapunov="fuzzy", membership_rate=5.0)
    yield "slack", tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=2.0, rate_term="slack")
    yield "polynomial", tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=12.0, lyapunov_degree=3,
                                    relaxation="polya", degree=3)
    yield "synthesis", tsf.synthesize(act, lyapunov="fuzzy", membership_rate=2.5).certificate
    yield "polynomial synthesis", tsf.synthesize(act, lyapunov="fuzzy", membership_rate=10.0, lyapunov_degree=3,
                                                 relaxation="polya", degree=3).certificate


def test_every_form_is_re_checked_from_its_file():
    for name, cert in _forms():
        assert cert.status == "certified", name
        doc = json.loads(cert.to_json())
        code, res = verify(doc)
        assert code == 0, (name, res.message)
        fl = doc["bounds"]["fuzzy_lyapunov"]
        # the LMIs are the file's: the largest entry of a V matrix (or a multiplier) scaled fails them
        for key in ("P_k", "M"):
            if key not in fl:
                continue
            bad = copy.deepcopy(doc)
            X = np.array(bad["bounds"]["fuzzy_lyapunov"][key])
            X[np.unravel_index(np.argmax(np.abs(X)), X.shape)] *= -3.0
            bad["bounds"]["fuzzy_lyapunov"][key] = X.tolist()
            code, res = verify(bad)
            assert code == 1, (name, key, res.message)
        bad = copy.deepcopy(doc)  # a larger rate than the LMIs were built for
        bad["bounds"]["fuzzy_lyapunov"]["membership_rate"] = [3 * v for v in fl["membership_rate"]]
        assert verify(bad)[0] == 1, name


def test_python_callables_leave_the_proof_not_covered_and_formulas_cover_it(tmp_path):
    A0, Ad = (A1 + A2) / 2, (A1 - A2) / 2
    codes = {}
    for label, func in (("callable", lambda x: np.sin(x[..., 0])), ("formula", "sin(x1)")):
        lpv = QuasiLPV(A0, np.zeros((2, 1)), (Ad,), (np.zeros((2, 1)),), (SchedulingVariable("s", func, ("x1",)),),
                       ("x1", "x2"), ("u",))
        cert = tsf.certify(tsf.sector_model(lpv, REGION), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=3.0)
        assert cert.status == "certified"
        path = tmp_path / f"{label}.json"
        cert.write_json(path)
        run = subprocess.run([sys.executable, "-m", "tsfuzzy", "verify", str(path)], capture_output=True, text=True)
        codes[label] = run.returncode
        if label == "callable":
            assert "NOT COVERED" in run.stdout and "Python callables" in run.stdout
    assert codes == {"callable": 2, "formula": 0}


def test_a_conditional_file_states_its_premise():
    h = lambda x: np.stack([(1 + np.sin(x[..., 0])) / 2, (1 - np.sin(x[..., 0])) / 2], -1)  # noqa: E731
    ts = tsf.TSModel.from_matrices([A1, A2], np.zeros((2, 1)), memberships=h, region=REGION)
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=3.0)
    assert cert.status == "conditionally certified"
    code, res = verify(cert.to_json())
    assert code == 0 and any("premise" in n for n in res.not_claims)
    doc = json.loads(cert.to_json())
    doc["status"] = "certified"  # claiming the rate bound proved, with no proof in the file
    assert verify(doc)[0] == 1


# --- found by an adversarial review of the re-check ----------------------------------------------------------
def test_a_file_whose_rule_structure_drops_pairs_its_memberships_fire_fails():
    """pairs [] and max_active 1 would leave only the Q_kkk conditions; the memberships of the file's premises
    (sin x1: both rules fire everywhere) fire the pair, so the file claims more than its LMIs show."""
    doc = json.loads(tsf.certify(thw2003_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=2.0).to_json())
    bad = copy.deepcopy(doc)
    for where in (bad["evidence"], bad["model"]):
        where["pairs"], where["max_active"] = [], 1
    bad["conditions"] = [c for c in bad["conditions"] if "+" not in c["lmi"]]
    code, res = verify(bad)
    assert code == 1 and "rule structure" in res.failing, res.message


def test_a_polynomial_file_must_hold_every_monomial():
    from tsfuzzy.exceptions import CertificateFileError

    cert = tsf.certify(thw2003_model(), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=2.0, lyapunov_degree=2,
                       relaxation="polya", degree=0)
    doc = json.loads(cert.to_json())
    assert verify(doc)[0] == 0
    fl = doc["bounds"]["fuzzy_lyapunov"]
    keep = [k for k, e in enumerate(fl["exponents"]) if e != [1, 1]]  # h1 h2 left out: the hull no longer holds P(h)
    fl["exponents"] = [fl["exponents"][k] for k in keep]
    fl["P_k"] = [fl["P_k"][k] for k in keep]
    with pytest.raises(CertificateFileError, match="monomials"):
        recheck_file(json.dumps(doc))


@pytest.mark.parametrize("text", ["-" * 1990 + "x1", "1" * 400 + " * x1"])
def test_a_formula_that_would_overflow_or_recurse_is_refused(text):
    with pytest.raises(ParameterError):
        StateExpression(text, ("x1", "x2"))
