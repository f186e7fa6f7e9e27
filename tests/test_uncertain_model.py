"""Premise memberships for the law, parameter vertices for nobody (issue 22, item 1): tsf.uncertain_model.

Numbers from elsewhere: a two-premise model whose matrices are affine in a parameter a in [0, 1]; the
synthesized gains are checked, independently of every relaxation, by He(P G) < 0 for the closed loop
G = sum_ij h_i h_j (A_i(a) - B K_j) at 1000 random (a, h), with h the premises' memberships (a law that
uses h only), and by the tie K_(corner, premise) equal at every corner.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.exceptions import ParameterError

B = np.array([[0.0], [1.0]])


def h(x):
    t = np.tanh(x[..., 0])
    return np.stack([(1 + t) / 2, (1 - t) / 2], -1)


def A_of(a):
    return [np.array([[a, 1.0], [-1.0 + 2 * a, -1.0]]), np.array([[a - 1.0, 1.0], [2.0, -0.5 - a]])]


def build(p):
    return tsf.TSModel.from_matrices(A_of(p["a"]), [B], memberships=h)


BOX = tsf.ParameterBox.of({"a": (0.0, 1.0)}, {"a": 0.5})


def test_the_model_keeps_premises_and_vertices_apart():
    ts = tsf.uncertain_model(build, BOX)
    assert ts.n_rules == 4 and ts.premise_of == (0, 1, 0, 1)
    assert ts.uncertainty == BOX
    x = np.random.default_rng(0).normal(size=(50, 2))
    assert np.allclose(ts.memberships(x).sum(-1), 1.0)


def test_synthesized_gains_are_tied_and_hold_at_every_parameter_and_membership():
    ts = tsf.uncertain_model(build, BOX)
    design = tsf.synthesize(ts, decay_rate=0.1)
    assert design.verified, design.certificate.reasons
    K = np.asarray(design.gains)
    assert np.array_equal(K[0], K[2]) and np.array_equal(K[1], K[3])
    cert = design.certificate
    assert "law schedules on the premises only" in cert.scope and "sampled parameters" in cert.scope
    P = np.asarray(cert.P)
    rng = np.random.default_rng(1)
    for _ in range(1000):
        a, w = rng.uniform(), rng.uniform()
        hh = np.array([w, 1 - w])
        As = A_of(a)
        G = sum(hh[i] * hh[j] * (As[i] - B @ K[j]) for i in range(2) for j in range(2))
        assert np.linalg.eigvalsh(P @ G + G.T @ P + 2 * 0.1 * P).max() < 0


def test_certify_takes_one_gain_per_premise_and_refuses_gains_that_use_the_parameter():
    ts = tsf.uncertain_model(build, BOX)
    K = np.asarray(tsf.synthesize(ts).gains)
    per_premise = K[:2]
    assert tsf.certify(ts, per_premise).verified
    cheat = K.copy()
    cheat[2] = 1.5 * cheat[2]  # premise 1 at corner 2 with another gain: a law that knows the corner
    with pytest.raises(ParameterError, match="different gains"):
        tsf.certify(ts, cheat)


def test_a_parameter_the_corners_do_not_cover_is_refused():
    """4 a (1 - a) is 0 at both corners and 1 at a = 1/2: no convex combination of the corners reaches it."""
    def bump(p):
        return tsf.TSModel.from_matrices([np.array([[4 * p["a"] * (1 - p["a"]), 1.0], [0.0, -1.0]])] * 2, [B],
                                         memberships=h)

    with pytest.raises(ParameterError, match="not a convex combination"):
        tsf.uncertain_model(bump, BOX)
    # a^2 is not affine but stays between its corner values: covered, and accepted
    assert tsf.uncertain_model(lambda p: tsf.TSModel.from_matrices(
        [np.array([[p["a"] ** 2 - 2.0, 1.0], [0.0, -1.0]])] * 2, [B], memberships=h), BOX).n_rules == 4


def test_memberships_that_depend_on_the_parameter_are_refused():
    def moving(p):
        return tsf.TSModel.from_matrices(A_of(0.5), [B], memberships=lambda x: h(x + p["a"]))

    with pytest.raises(ParameterError, match="depends on the parameters"):
        tsf.uncertain_model(moving, BOX)


def test_families_that_do_not_tie_gains_refuse_the_synthesis():
    ts = tsf.uncertain_model(build, BOX)
    with pytest.raises(ParameterError, match="its own gain"):
        tsf.synthesize(ts, saturation=10.0)


def test_the_file_rechecks_the_tie(tmp_path, capsys):
    ts = tsf.uncertain_model(build, BOX)
    cert = tsf.synthesize(ts).certificate
    path = tmp_path / "c.json"
    cert.write_json(path)
    assert main(["verify", str(path)]) == 0
    doc = json.loads(path.read_text())
    doc["gains"][2][0][0] *= 1.01  # a corner's own gain
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 1
    assert "the gains of each premise are the same" in capsys.readouterr().out


# --- a factory plant's [uncertainty] in a design file -------------------------------------------------------------
FACTORY_DESIGN = """name = "robust_factory"
[plant]
factory = "robust_plant:build"
parameters = {a = 1.0}
[model]
type = "factory"
[gains]
method = "synthesis"
decay_rate = 0.2
[uncertainty]
a = [0.5, 1.5]
interior = 2
[validation]
t_final = 4.0
"""


def test_a_factory_plant_is_certified_over_its_box_and_run_at_its_corners(tmp_path, capsys):
    """tests/robust_plant.py: x2' = a sin(x1) - x2 + u, a in [0.5, 1.5]; the corners' models joined, one gain
    per premise; checked at 500 random (a, x1) by He(P G) < 0 with the premises' memberships (numpy)."""
    import importlib.util
    import shutil
    from pathlib import Path

    source = Path(__file__).with_name("robust_plant.py")
    spec = importlib.util.spec_from_file_location("robust_plant_here", source)
    robust_plant = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(robust_plant)
    shutil.copy(source, tmp_path / "robust_plant.py")
    (tmp_path / "robust.toml").write_text(FACTORY_DESIGN)
    out = tmp_path / "o"
    assert main(["design", str(tmp_path / "robust.toml"), "--out", str(out)]) == 0
    assert "certified for every parameter in a in [0.5, 1.5]" in capsys.readouterr().out
    doc = json.loads((out / "certificate.json").read_text())
    runs = doc["validation"]["runs"]
    assert {r["parameters"]["a"] for r in runs} >= {0.5, 1.5} and all(r["verdict"] == "agrees" for r in runs)
    K, P = np.asarray(doc["gains"]), np.asarray(doc["P"])
    assert K.shape[0] == 4 and np.array_equal(K[0], K[2]) and np.array_equal(K[1], K[3])
    rng = np.random.default_rng(3)
    Bf = np.array([[0.0], [1.0]])
    for _ in range(500):
        a, x1 = rng.uniform(0.5, 1.5), rng.uniform(-1.0, 1.0)
        _, ts = robust_plant.build(a)
        hh = robust_plant.h(np.array([x1, 0.0]))
        G = sum(hh[i] * hh[j] * (ts.rules[i].A - Bf @ K[j]) for i in range(2) for j in range(2))
        assert np.linalg.eigvalsh(P @ G + G.T @ P).max() < 0
    assert main(["verify", str(out / "certificate.json")]) == 0
    bad = FACTORY_DESIGN.replace("parameters = {a = 1.0}", "parameters = {a = 2.0}")
    (tmp_path / "robust.toml").write_text(bad)
    assert main(["design", str(tmp_path / "robust.toml"), "--out", str(out)]) == 2
    assert "needs the factory's nominal value" in capsys.readouterr().err
