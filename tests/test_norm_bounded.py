"""Norm-bounded uncertainty A_i + H F(t) E, ||F(t)|| <= 1 (issue 22, item 1): numbers from elsewhere.

- x' = (a + h F e) x + b u, u = -k x: stable for every |F| <= 1 exactly when a + |h e| - b k < 0 (by hand;
  the S-procedure is lossless for one block), with decay rate b k - a - |h e|.
- Two-rule PDC models: the certified P checked at 1000 random (h, F) with ||F|| <= 1 by
  He(P G(h, F)) < 0, G the closed loop (numpy, not the LMIs' Schur form).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.exceptions import ParameterError, ShapeError

SCALAR = tsf.TSModel.from_matrices([[[1.0]]], [[[2.0]]])
NB = ([[0.5]], [[1.0]])  # |h e| = 0.5: stabilizing iff k > (1 + 0.5) / 2 = 0.75


@pytest.mark.parametrize("k, stable", [(0.76, True), (0.9, True), (0.74, False), (0.5, False)])
def test_scalar_loop_on_the_hand_computed_interval(k, stable):
    cert = tsf.certify(SCALAR, [[k]], norm_bounded=NB)
    assert cert.verified is stable
    if stable:
        assert cert.family == "norm-bounded" and "||F(t)|| <= 1" in cert.scope


@pytest.mark.parametrize("rate, certified", [(0.45, True), (0.55, False)])
def test_scalar_decay_rate_is_the_hand_computed_one(rate, certified):
    """k = 1: 1 + 0.5 - 2 = -0.5."""
    assert tsf.certify(SCALAR, [[1.0]], norm_bounded=NB, decay_rate=rate).verified is certified


def _h(x):
    s = np.sin(x[..., 0])
    return np.stack([(1 + s) / 2, (1 - s) / 2], -1)


@pytest.mark.parametrize("seed", range(3))
def test_synthesized_pdc_gains_hold_for_sampled_memberships_and_uncertainties(seed):
    rng = np.random.default_rng(seed)
    As = [np.array([[0.0, 1.0], list(rng.normal(size=2))]) for _ in range(2)]
    B = np.array([[0.0], [1.0]])
    H, E = 0.3 * rng.normal(size=(2, 2)), rng.normal(size=(1, 2))
    ts = tsf.TSModel.from_matrices(As, [B], memberships=_h)
    design = tsf.synthesize(ts, norm_bounded=(H, E), decay_rate=0.1)
    assert design.verified, design.certificate.reasons
    P, K = np.asarray(design.certificate.P), np.asarray(design.gains)
    for _ in range(1000):
        w = rng.uniform()
        hh = [w, 1 - w]
        F = rng.normal(size=(2, 1))
        F /= max(1.0, np.linalg.norm(F, 2)) if rng.uniform() < 0.5 else np.linalg.norm(F, 2)  # inside and on
        G = sum(hh[i] * hh[j] * (As[i] + H @ F @ E - B @ K[j]) for i in range(2) for j in range(2))
        assert np.linalg.eigvalsh(P @ G + G.T @ P + 0.2 * P).max() < 0


def test_the_file_is_rechecked_and_a_larger_uncertainty_fails(tmp_path, capsys):
    cert = tsf.certify(SCALAR, [[1.0]], norm_bounded=NB, decay_rate=0.4)
    path = tmp_path / "c.json"
    cert.write_json(path)
    assert main(["verify", str(path)]) == 0
    doc = json.loads(path.read_text())
    doc["bounds"]["norm_bounded"]["H"] = [[5.0]]  # ten times the uncertainty the certificate was for
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 1
    capsys.readouterr()


def test_what_the_family_refuses():
    with pytest.raises(ParameterError, match="saturation"):
        tsf.certify(SCALAR, [[1.0]], norm_bounded=NB, saturation=1.0)
    with pytest.raises(ShapeError, match="H must have shape"):
        tsf.certify(SCALAR, [[1.0]], norm_bounded=([[0.5, 0.1], [0.0, 1.0]], [[1.0]]))
    with pytest.raises(ParameterError, match="no uncertainty"):
        tsf.certify(SCALAR, [[1.0]], norm_bounded=([[0.0]], [[1.0]]))
    with pytest.raises(ParameterError, match="pair"):
        tsf.certify(SCALAR, [[1.0]], norm_bounded=[[0.5]])
    disturbed = tsf.TSModel.from_matrices([[[-1.0]]], [[[1.0]]], E=[[1.0]], w_max=1.0)
    with pytest.raises(ParameterError, match="disturbance"):
        tsf.certify(disturbed, [[1.0]], norm_bounded=NB)
