"""The rate bound of a fuzzy Lyapunov certificate proved by interval arithmetic (issue 25, item 5).

Expected results come from outside the code under test:

- On the Tanaka-Hori-Wang model, h_1 = (1 + sin x1) / 2, so dh_1/dt = cos(x1) x1' / 2 with
  x1' = (A(h) x)_1 along the (autonomous) loop: this file evaluates that formula by hand on a
  dense grid of the certified level set; a proved bound below the grid's max would be false.
- A membership with a narrow bump that the sample of the certified set misses (a bump of width
  1e-5 in theta, rate above twice phi on its flank, by hand): without its structure the
  certificate is only conditional and misses it; with the structure the proof refutes the rate
  bound there, so no certificate holds at a level whose set contains the bump.
- The gradient enclosure of :mod:`tsfuzzy.ts.derivatives` holds central differences of each
  function at random points of its box.
"""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.models.literature import thw2003_model
from tsfuzzy.ts.derivatives import gradient_enclosure
from tsfuzzy.exceptions import NotEnclosableError, ParameterError

A1 = np.array([[-5.0, -4.0], [-1.0, -2.0]])
A2 = np.array([[-2.0, -4.0], [20.0, -2.0]])


def _level_grid(cert, ts, points: int = 401):
    """The grid points of the box [-1, 1]^2 inside Omega_c = {V <= c} (V from the certificate's P_k)."""
    fl = cert.bounds["fuzzy_lyapunov"]
    P, c = np.array(fl["P_k"]), fl["level"]
    g = np.linspace(-1.0, 1.0, points)
    X = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    V = np.einsum("nk,kab,na,nb->n", ts.memberships(X), P, X, X)
    return X[V <= c]


@pytest.mark.parametrize("phi", [0.5, 2.0])
def test_thw_rate_is_proved_and_the_proved_bound_holds_the_true_rate(phi):
    ts = thw2003_model()
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=phi)
    assert cert.verified and cert.status == "certified" and not cert.conditional
    proof = cert.bounds["fuzzy_lyapunov"]["rate_proof"]
    assert proof["status"] == "proved" and all(b <= phi for b in proof["bound"])
    X = _level_grid(cert, ts)
    assert len(X) > 100
    h1 = (1 + np.sin(X[:, 0])) / 2
    x1dot = (h1[:, None] * (X @ A1.T) + (1 - h1)[:, None] * (X @ A2.T))[:, 0]
    true_rate = np.abs(np.cos(X[:, 0]) * x1dot / 2)
    assert true_rate.max() <= proof["bound"][0] * (1 + 1e-12) <= phi
    assert "proved" in cert.scope and "a sample, not a proof" not in cert.scope
    assert repr(cert).startswith("Certificate(certified (|dh/dt| <= phi proved)")


def test_a_model_without_its_structure_stays_conditional():
    ts = tsf.TSModel.from_matrices([A1, A2], np.zeros((2, 1)),
                                   memberships=lambda x: np.stack([(1 + np.sin(x[..., 0])) / 2,
                                                                   (1 - np.sin(x[..., 0])) / 2], -1),
                                   region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)})
    cert = tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=2.0)
    assert cert.verified and cert.conditional and cert.status == "conditionally certified"
    assert "rate_proof" not in cert.bounds["fuzzy_lyapunov"]


# --- a bump the sample misses -------------------------------------------------------------------------
BUMP_AT, BUMP_WIDTH, BUMP_HEIGHT = np.array([0.02, 0.03]), 1e-4, 1e-2
LO, HI = -1.1, 1.1


def _theta(x):
    r2 = ((x[..., 0] - BUMP_AT[0]) ** 2 + (x[..., 1] - BUMP_AT[1]) ** 2) / BUMP_WIDTH ** 2
    return np.sin(x[..., 0]) + BUMP_HEIGHT * np.exp(-r2)


def _bump_model(with_structure: bool):
    form = tsf.AffinePremises(("bumpy",), (_theta,), ((LO, HI),), ((1,), (0,)))
    return tsf.TSModel.from_matrices([A1, A2], np.zeros((2, 1)), memberships=form.memberships,
                                     region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)},
                                     premise_form=form if with_structure else None)


def test_a_narrow_bump_is_missed_by_the_sample_and_refuted_by_the_proof():
    """A bump of width 1e-4 around (0.02, 0.03): on its flank |grad theta| ~ 0.86 * 1e-2 / 1e-4 = 86."""
    phi = 2.0
    sampled = tsf.certify(_bump_model(False), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=phi)
    assert sampled.verified and sampled.conditional  # the sample did not see the bump
    fs = sampled.bounds["fuzzy_lyapunov"]
    P, c_sampled = np.array(fs["P_k"]), fs["level"]
    # by hand: a point of the bump's flank inside the sampled certificate's set, where |dh_1/dt| > phi
    h0 = (_theta(BUMP_AT) - LO) / (HI - LO)
    flow = h0 * A1 @ BUMP_AT + (1 - h0) * A2 @ BUMP_AT
    d = flow / np.linalg.norm(flow) * BUMP_WIDTH / np.sqrt(2)  # where the bump is steepest along the flow
    worst = 0.0
    for sign in (1.0, -1.0):
        x = BUMP_AT + sign * d
        th = _theta(x)
        grad = np.array([np.cos(x[0]), 0.0]) - 2 * (th - np.sin(x[0])) * (x - BUMP_AT) / BUMP_WIDTH ** 2
        h1 = (th - LO) / (HI - LO)
        xdot = h1 * A1 @ x + (1 - h1) * A2 @ x
        assert h1 * x @ P[0] @ x + (1 - h1) * x @ P[1] @ x <= c_sampled  # inside the sampled certificate's set
        worst = max(worst, abs(grad @ xdot) / (HI - LO))
    assert worst > phi
    proved = tsf.certify(_bump_model(True), np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=phi)
    if proved.verified:  # only on a level set that keeps clear of the bump
        fl = proved.bounds["fuzzy_lyapunov"]
        P2 = np.array(fl["P_k"])
        x = BUMP_AT
        assert min(x @ Pk @ x for Pk in P2) > fl["level"]
        assert any("refuted" in r for r in proved.reasons)
    else:
        assert "refuted" in proved.reasons[0] and "x1 = " in proved.reasons[0]


def test_a_wrong_structure_is_refused():
    form = tsf.AffinePremises(("s",), (lambda x: np.sin(x[..., 0]),), ((-1.0, 1.0),), ((0,), (1,)))  # swapped
    with pytest.raises(ParameterError, match="premise structure recorded does not give"):
        tsf.TSModel.from_matrices([A1, A2], np.zeros((2, 1)),
                                  memberships=lambda x: np.stack([(1 + np.sin(x[..., 0])) / 2,
                                                                  (1 - np.sin(x[..., 0])) / 2], -1),
                                  region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)}, premise_form=form)


@pytest.mark.parametrize("bounds, vertices", [(((1.0, 1.0),), ((1,), (0,))), (((-1.0, 1.0),), ((2,), (0,))),
                                              (((-1.0, 1.0),), ((1,),)), (((-1.0, 1.0),), ((1,), (1,)))])
def test_bad_structures_are_refused(bounds, vertices):
    with pytest.raises(ParameterError):
        tsf.AffinePremises(("s",), (np.sin,), bounds, vertices)


# --- the gradient enclosure ------------------------------------------------------------------------------
FUNCTIONS = [
    lambda x: np.sin(x[..., 0]) * x[..., 1],
    lambda x: np.sinc(x[..., 0] / np.pi) / (2 + np.cos(x[..., 1])),
    lambda x: np.exp(-x[..., 0] ** 2) * np.tanh(3 * x[..., 1]),
    lambda x: np.sqrt(1 + x[..., 1] ** 2) - np.log(2 + x[..., 0]) + np.arctan(x[..., 0] * x[..., 1]),
    lambda x: 9.81 * np.sinc(x[..., 0] / np.pi) / (4 / 3 - 0.5 * np.cos(x[..., 0]) ** 2),
]


@pytest.mark.parametrize("k", range(len(FUNCTIONS)))
def test_gradient_enclosure_holds_central_differences(k):
    f = FUNCTIONS[k]
    lo, hi = np.array([-0.4, 0.3]), np.array([0.9, 1.6])
    value, grad = gradient_enclosure(f, lo, hi)
    X = np.random.default_rng(k).uniform(lo, hi, size=(5000, 2))
    F = f(X)
    assert value.lo <= F.min() and F.max() <= value.hi
    for s in range(2):
        E = np.zeros(2)
        E[s] = 1e-6
        d = (f(X + E) - f(X - E)) / 2e-6
        assert grad[s].lo - 1e-6 <= d.min() and d.max() <= grad[s].hi + 1e-6


def test_a_branch_has_no_interval_derivative():
    with pytest.raises(NotEnclosableError):
        gradient_enclosure(lambda x: abs(x[..., 0]), [-1.0, 0.0], [1.0, 1.0])


def test_the_recorded_structure_is_what_the_model_evaluates():
    """A callable that agrees with its recorded structure on the membership sample but not between (a bump of
    width 1e-9 off the sample): the model evaluates the structure, so the proof is about the h it uses."""
    form = tsf.AffinePremises(("sin(x1)",), (lambda x: np.sin(x[..., 0]),), ((-1.0, 1.0),), ((1,), (0,)))
    spot = 0.123456789

    def h(x):
        x = np.asarray(x, dtype=float)
        s = np.sin(x[..., 0]) + 0.5 * np.exp(-((x[..., 0] - spot) / 1e-9) ** 2)
        w = np.clip((s + 1) / 2, 0.0, 1.0)
        return np.stack([w, 1 - w], -1)

    ts = tsf.TSModel.from_matrices([A1, A2], np.zeros((2, 1)), memberships=h,
                                   region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)}, premise_form=form)
    x = np.array([[spot, 0.0]])
    assert abs(h(x)[0, 0] - form.memberships(x)[0, 0]) > 0.2  # the callable has the bump there
    assert np.allclose(ts.memberships(x), form.memberships(x))  # the model does not


def test_a_model_over_a_parameter_box_is_refused():
    """Its memberships stand in for unknown parameter weights, whose rates no membership_rate bounds."""
    def build(p):
        return tsf.TSModel.from_matrices([A1 + p["a"] * np.eye(2), A2], np.zeros((2, 1)),
                                         memberships=thw2003_model().memberships,
                                         region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)})

    ts = tsf.uncertain_model(build, tsf.ParameterBox.of({"a": (-0.3, 0.3)}, {"a": 0.0}))
    with pytest.raises(ParameterError, match="parameter box"):
        tsf.certify(ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=1.0)


def test_a_constant_power_of_the_state_is_differentiated():
    value, grad = gradient_enclosure(lambda x: 2.0 ** x[..., 0], [0.0, 0.0], [1.0, 1.0])
    assert value.lo <= 1.0 and value.hi >= 2.0
    assert grad[0].lo <= np.log(2.0) and grad[0].hi >= 2 * np.log(2.0)
