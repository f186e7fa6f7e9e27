"""The rate bound proved for local models' triangular memberships (issue 25, item 5: the library's own models).

Expected results come from outside the code under test: the triangles written here by hand (1 at their point,
0 at the neighbours, clipped at the ends) and their rates |dh_j/dt| = |slope of the cell| |x1'| (one premise),
x1' the first row of the TS loop by hand, on a dense sample of the certified level set V <= c (V from the
certificate's P_k): the proved bound must hold every such rate, also where a narrow cell makes the memberships
steep (the certified set then shrinks to where the steep cell's rate is within phi).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.certificates import recheck_file
from tsfuzzy.cli.verify import exit_status
from tsfuzzy.models.literature import THW2003_A1, THW2003_A2
from tsfuzzy.ts.grid_premises import GridPremises

A1, A2 = np.array(THW2003_A1, dtype=float), np.array(THW2003_A2, dtype=float)


def lpv():
    return tsf.QuasiLPV((A1 + A2) / 2, np.zeros((2, 1)), ((A1 - A2) / 2,), (np.zeros((2, 1)),),
                        (tsf.SchedulingVariable("s", "sin(x1)", ("x1",)),), ("x1", "x2"), ("u",))


def triangles(z, g):
    """By hand: mu_c(z) of the triangles on the grid g, z clipped to [g_0, g_last]."""
    z = np.clip(z, g[0], g[-1])
    out = np.zeros((len(z), len(g)))
    for c in range(len(g)):
        if c > 0:
            on = (z >= g[c - 1]) & (z <= g[c])
            out[on, c] = (z[on] - g[c - 1]) / (g[c] - g[c - 1])
        if c < len(g) - 1:
            on = (z >= g[c]) & (z <= g[c + 1])
            out[on, c] = np.maximum(out[on, c], (g[c + 1] - z[on]) / (g[c + 1] - g[c]))
    return out


def slopes(z, g):
    """By hand: d mu_c / dz at z (inside a cell)."""
    out = np.zeros((len(z), len(g)))
    cell = np.clip(np.searchsorted(g, z, side="right") - 1, 0, len(g) - 2)
    inside = (z > g[0]) & (z < g[-1])
    s = 1.0 / (g[cell + 1] - g[cell])
    out[np.arange(len(z)), cell] = np.where(inside, -s, 0.0)
    out[np.arange(len(z)), cell + 1] = np.where(inside, s, 0.0)
    return out


def test_the_structure_is_the_local_models_memberships():
    g = [-1.0, -0.2, 0.5, 1.0]
    ts = tsf.local_model(lpv(), {"x1": g})
    assert isinstance(ts.premise_form, GridPremises)
    X = np.stack([np.linspace(-1.5, 1.5, 601), np.zeros(601)], -1)
    np.testing.assert_allclose(ts.memberships(X), triangles(X[:, 0], np.array(g)), atol=1e-12)


def _rates_hold(cert, ts, g, extra_x1=()):
    """The proved bound holds the true |dh_j/dt| on a dense sample of Omega_c (by hand)."""
    fl = cert.bounds["fuzzy_lyapunov"]
    P, c, bound = np.array(fl["P_k"]), fl["level"], np.array(fl["rate_proof"]["bound"])
    e = np.sqrt(c * np.max([np.diag(np.linalg.inv(Pk)) for Pk in P], axis=0))  # Omega_c's box (the P_k's ellipses)
    x1 = np.concatenate([np.linspace(-e[0], e[0], 801), np.asarray(extra_x1, dtype=float)])
    x2 = np.linspace(-e[1], e[1], 801)
    X = np.stack(np.meshgrid(x1, x2, indexing="ij"), -1).reshape(-1, 2)
    H = triangles(X[:, 0], g)
    V = np.einsum("na,nk,kab,nb->n", X, H, P, X)
    X, H = X[V <= c], H[V <= c]
    As = np.array(ts.As)
    x1dot = np.einsum("nk,kb,nb->n", H, As[:, 0, :], X)
    rates = np.abs(slopes(X[:, 0], g) * x1dot[:, None])
    assert len(X) > 200
    assert np.all(rates <= bound[None, :] * (1 + 1e-9)), (rates.max(axis=0), bound)
    return rates.max(axis=0)


@pytest.mark.parametrize("points", [[-1.0, 0.0, 1.0], [-1.0, -0.5, 0.0, 0.5, 1.0]])
def test_a_local_model_is_certified_with_its_rate_proved(points):
    ts = tsf.local_model(lpv(), {"x1": points})
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=3.0)
    assert cert.status == "certified" and not cert.conditional
    assert "local TS model" in " ".join(cert.reasons)  # a certificate of the TS model, not of the plant
    _rates_hold(cert, ts, np.array(points))
    doc = json.loads(cert.to_json())
    assert doc["bounds"]["fuzzy_lyapunov"]["premises"]["kind"] == "grid"
    assert exit_status(recheck_file(json.dumps(doc))) == 0
    bad = json.loads(json.dumps(doc))
    g = bad["bounds"]["fuzzy_lyapunov"]["premises"]["grids"][0]
    g[1] = g[0] + 1e-4  # a cell 10^4 times narrower: steep memberships the certified set does not keep within phi
    assert exit_status(recheck_file(json.dumps(bad))) == 1


def test_a_narrow_cell_shrinks_the_certified_set_to_its_rate():
    g = np.array([-1.0, 0.0, 0.001, 1.0])  # slope 1000 on [0, 0.001]: |dh/dt| about 4000 |x2| there
    ts = tsf.local_model(lpv(), {"x1": list(g)})
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=3.0)
    if cert.verified:
        assert cert.status == "certified"
        top = _rates_hold(cert, ts, g, extra_x1=np.linspace(0.0, 0.001, 201))
        assert top.max() <= 3.0
        assert cert.region_of_attraction["extents"]["x2"] < 0.05  # phi / 4000 ~ 1e-3 near x1 = 0
