"""Parameter-dependent Lyapunov functions over a box of constant parameters (issue 22): numbers from elsewhere.

- Two Hurwitz 2 x 2 matrices with no common quadratic Lyapunov function (Shorten & Narendra's criterion:
  A1 A2^-1 or A1 A2 has a negative real eigenvalue, computed here) whose every convex combination is Hurwitz
  (trace < 0 and det > 0 on a fine sweep, computed here): the quadratic certificate fails, P(alpha) certifies,
  and P(alpha) > 0 with He(P(alpha) A(alpha)) < 0 holds at 1000 sampled alpha (numpy, not the Pólya form).
- Pairs with a combination that is not Hurwitz are never certified, at any degree tried.
- Synthesis: x' = a x + u, a in [-1, 2], decay rate 0.5 needs k >= 2.5 (by hand); random three-vertex
  models: the Lyapunov inequality of X(alpha) (not the dilated form) and the frozen loops' eigenvalues at
  1000 sampled alpha.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.exceptions import ParameterError, ShapeError

BOX = tsf.ParameterBox.of({"p": (0.0, 1.0)}, {"p": 0.5})
B0 = np.array([[0.0], [1.0]])


def _combinations_hurwitz(A1, A2) -> bool:
    w = np.linspace(0.0, 1.0, 4001)[:, None, None]
    M = w * A1 + (1 - w) * A2
    tr = M[:, 0, 0] + M[:, 1, 1]
    det = M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0]
    return bool(np.all(tr < 0) and np.all(det > 0))


def _no_common_p(A1, A2) -> bool:
    """Shorten & Narendra (2003): two Hurwitz 2 x 2 matrices have a common quadratic Lyapunov function iff
    neither A1 A2 nor A1 A2^-1 has a negative real eigenvalue."""
    for M in (A1 @ A2, A1 @ np.linalg.inv(A2)):
        ev = np.linalg.eigvals(M)
        if np.any((np.abs(ev.imag) < 1e-12) & (ev.real < 0)):
            return True
    return False


def _pairs(seed, want, *, hurwitz_between: bool):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < want:
        A1, A2 = 2 * rng.normal(size=(2, 2)), 2 * rng.normal(size=(2, 2))
        if max(np.linalg.eigvals(A1).real.max(), np.linalg.eigvals(A2).real.max()) >= 0:
            continue
        if _combinations_hurwitz(A1, A2) == hurwitz_between and (not hurwitz_between or _no_common_p(A1, A2)):
            out.append((A1, A2))
    return out


def model(*As, B=B0, box=BOX):
    return tsf.TSModel.from_matrices(list(As), [B], uncertainty=box)


@pytest.mark.parametrize("A1, A2", _pairs(0, 3, hurwitz_between=True))
def test_no_common_p_but_a_parameter_dependent_one(A1, A2):
    ts = model(A1, A2)
    assert not tsf.certify(ts, np.zeros((1, 2))).verified  # no common P exists (Shorten & Narendra)
    cert = next(c for d in (0, 1, 2, 3) for c in [tsf.certify(ts, np.zeros((1, 2)), lyapunov="parameter-dependent",
                                                              degree=d)] if c.verified)
    assert cert.family == "parameter-dependent" and cert.kind == "parameter-dependent"
    assert "every constant parameter" in cert.scope and "varying" not in cert.scope.split("robust over")[1][:80]
    Ps = [np.asarray(P) for P in cert.bounds["parameter_dependent"]["matrices"]]
    for w in np.random.default_rng(1).uniform(size=1000):
        P, A = w * Ps[0] + (1 - w) * Ps[1], w * A1 + (1 - w) * A2
        assert np.linalg.eigvalsh(P).min() > 0
        assert np.linalg.eigvalsh(P @ A + A.T @ P).max() < 0


@pytest.mark.parametrize("A1, A2", _pairs(2, 3, hurwitz_between=False))
def test_a_polytope_with_an_unstable_member_is_never_certified(A1, A2):
    ts = model(A1, A2)
    for d in (0, 1, 2, 3):
        assert not tsf.certify(ts, np.zeros((1, 2)), lyapunov="parameter-dependent", degree=d).verified
    design = tsf.synthesize(ts, lyapunov="parameter-dependent")
    if design.verified:  # then its frozen loops must all be Hurwitz
        K = np.asarray(design.gains)[0]
        for w in np.linspace(0, 1, 201):
            assert np.linalg.eigvals(w * A1 + (1 - w) * A2 - B0 @ K).real.max() < 0


def test_scalar_synthesis_meets_the_hand_computed_gain():
    """x' = a x + u, a in [-1, 2], V' <= -2 (0.5) V for every constant a: a - k <= -0.5, so k >= 2.5."""
    box = tsf.ParameterBox.of({"a": (-1.0, 2.0)}, {"a": 0.0})
    ts = tsf.TSModel.from_matrices([[[-1.0]], [[2.0]]], [[[1.0]]], uncertainty=box)
    design = tsf.synthesize(ts, lyapunov="parameter-dependent", decay_rate=0.5)
    assert design.verified
    assert float(np.asarray(design.gains).ravel()[0]) >= 2.5
    assert not tsf.certify(ts, [[2.4]], lyapunov="parameter-dependent", decay_rate=0.5, degree=2).verified
    assert tsf.certify(ts, [[2.6]], lyapunov="parameter-dependent", decay_rate=0.5).verified


@pytest.mark.parametrize("seed", range(4))
def test_synthesized_gains_hold_at_1000_sampled_weights(seed):
    rng = np.random.default_rng(10 + seed)
    As = [np.array([[0.0, 1.0], list(2.0 * rng.normal(size=2))]) for _ in range(3)]  # robustly stabilizable
    Bs = [np.array([[0.0], [1.0 + 0.3 * k]]) for k in range(3)]
    box = tsf.ParameterBox.of({"p": (0.0, 1.0), "q": (0.0, 1.0)}, {"p": 0.5, "q": 0.5})
    ts = tsf.TSModel.from_matrices(As, Bs, uncertainty=box)
    lam = 0.2
    design = tsf.synthesize(ts, lyapunov="parameter-dependent", decay_rate=lam)
    assert design.verified, design.certificate.reasons
    K = np.asarray(design.gains)[0]
    Xs = [np.asarray(X) for X in design.certificate.bounds["parameter_dependent"]["matrices"]]
    for w in rng.dirichlet(np.ones(3), size=1000):
        A = sum(wk * (Ak - Bk @ K) for wk, Ak, Bk in zip(w, As, Bs))
        X = sum(wk * Xk for wk, Xk in zip(w, Xs))
        assert np.linalg.eigvalsh(X).min() > 0
        assert np.linalg.eigvalsh(A @ X + X @ A.T + 2 * lam * X).max() < 0
        assert np.linalg.eigvals(A).real.max() < -lam


def test_the_file_is_rechecked_and_a_tampered_one_fails(tmp_path, capsys):
    A1, A2 = _pairs(0, 1, hurwitz_between=True)[0]
    ts = model(A1, A2)
    cert = next(c for d in (0, 1, 2, 3) for c in [tsf.certify(ts, np.zeros((1, 2)), lyapunov="parameter-dependent",
                                                              degree=d)] if c.verified)
    path = tmp_path / "c.json"
    cert.write_json(path)
    assert main(["verify", str(path)]) == 0
    doc = json.loads(path.read_text())
    bad = json.loads(json.dumps(doc))
    bad["bounds"]["parameter_dependent"]["matrices"][0][0][0] *= -1.0  # P_1 no longer positive definite
    path.write_text(json.dumps(bad))
    assert main(["verify", str(path)]) == 1
    bad = json.loads(json.dumps(doc))
    bad["decay_rate"] = 5.0  # a faster decay than the conditions were checked with
    path.write_text(json.dumps(bad))
    assert main(["verify", str(path)]) == 1
    bad = json.loads(json.dumps(doc))
    bad["kind"] = "quadratic-stability"
    path.write_text(json.dumps(bad))
    assert main(["verify", str(path)]) == 1
    design = tsf.synthesize(ts, lyapunov="parameter-dependent", decay_rate=0.1)
    design.certificate.write_json(path)
    assert main(["verify", str(path)]) == 0
    capsys.readouterr()


def test_what_the_family_refuses():
    ts = model(np.array([[-1.0, 0.0], [0.0, -2.0]]), np.array([[-2.0, 0.0], [0.0, -1.0]]))
    plain = tsf.TSModel.from_matrices([np.array([[-1.0, 0.0], [0.0, -2.0]])], [B0])
    with pytest.raises(ParameterError, match="uncertainty"):
        tsf.certify(plain, np.zeros((1, 2)), lyapunov="parameter-dependent")
    with pytest.raises(ParameterError, match="saturation"):
        tsf.certify(ts, np.zeros((1, 2)), lyapunov="parameter-dependent", saturation=1.0)
    with pytest.raises(ShapeError, match="one common gain"):
        tsf.certify(ts, np.zeros((2, 1, 2)), lyapunov="parameter-dependent")
    with pytest.raises(ParameterError, match="lyapunov must be"):
        tsf.certify(ts, np.zeros((1, 2)), lyapunov="polynomial")
    disturbed = tsf.TSModel.from_matrices([np.eye(2) * -1, np.eye(2) * -2], [B0], E=[[1.0], [0.0]], w_max=1.0,
                                          uncertainty=BOX)
    with pytest.raises(ParameterError, match="disturbance"):
        tsf.certify(disturbed, np.zeros((1, 2)), lyapunov="parameter-dependent")
