"""L2-gain (H-infinity) certificates (tsfuzzy/certificates/families/hinf/hinf.py) against numbers computed elsewhere.

The expected numbers come from (a) hand calculations for scalar loops, (b) the
H-infinity norm of an LTI closed loop computed here by bisection on the
imaginary-axis eigenvalues of the Hamiltonian matrix (Boyd, Balakrishnan and
Kabamba 1989), a method that uses no LMI, and (c) the optimal state-feedback
H-infinity level of an LTI plant from the Riccati equation's stabilizing
solution (Doyle, Glover, Khargonekar and Francis 1989), by the same bisection.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import schur

import tsfuzzy as tsf
from tsfuzzy.exceptions import ParameterError, ShapeError

RELAXATIONS = [("wtg1996", 1), ("tanaka1998", 1), ("tuan2001", 1), ("liu-zhang2003", 1), ("polya", 2)]


# --- independent computations ---------------------------------------------------------------------
def _has_imaginary_eigenvalue(H: np.ndarray) -> bool:
    lam = np.linalg.eigvals(H)
    return bool(np.any(np.abs(lam.real) <= 1e-9 * np.maximum(1.0, np.abs(lam))))


def smallest_passing(ok, lo: float, hi: float, rtol: float) -> float:
    """The smallest gamma with ok(gamma) (ok monotone: False below it, True above), to ``rtol``, from [lo, hi]
    (hi doubled until ok(hi))."""
    while not ok(hi):
        hi *= 2
    while hi - lo > rtol * hi:
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def hinf_norm(A, E, Cz, rtol=1e-9) -> float:
    """||Cz (sI - A)^-1 E||_inf for Hurwitz A: gamma > norm iff [[A, E E^T / g^2], [-Cz^T Cz, -A^T]] has no
    eigenvalue on the imaginary axis; bisection on that."""
    A, E, Cz = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, E, Cz))
    assert np.linalg.eigvals(A).real.max() < 0

    def above(g):
        return not _has_imaginary_eigenvalue(np.block([[A, E @ E.T / g**2], [-Cz.T @ Cz, -A.T]]))

    # a lower bound from the frequency response (the bisection's start; also a sanity check)
    w = np.concatenate([[0.0], np.geomspace(1e-3, 1e3, 400)])
    n = A.shape[0]
    lo = max(np.linalg.norm(Cz @ np.linalg.solve(1j * wk * np.eye(n) - A, E), 2) for wk in w)
    return smallest_passing(above, lo, 2 * lo + 1e-12, rtol)


def riccati_optimal_gamma(A, B, E, C, rtol=1e-7) -> float:
    """Optimal state-feedback H-inf level for z = (C x, u): the smallest gamma with a stabilizing solution
    X >= 0 of A^T X + X A + X (E E^T / gamma^2 - B B^T) X + C^T C = 0 (from the Hamiltonian's stable subspace)."""
    n = A.shape[0]

    def ok(g):
        H = np.block([[A, E @ E.T / g**2 - B @ B.T], [-C.T @ C, -A.T]])
        if _has_imaginary_eigenvalue(H):
            return False
        T, Z, k = schur(H, sort="lhp")
        if k != n:
            return False
        X1, X2 = Z[:n, :n], Z[n:, :n]
        if np.linalg.cond(X1) > 1e12:
            return False
        X = X2 @ np.linalg.inv(X1)
        X = (X + X.T) / 2
        return bool(np.linalg.eigvalsh(X).min() >= -1e-9 * max(1.0, np.abs(X).max()))

    return smallest_passing(ok, 1e-6, 1.0, rtol)


# --- models -----------------------------------------------------------------------------------------
A_LTI = np.array([[0.0, 1.0], [-2.0, -0.4]])
B_LTI = np.array([[0.0], [1.0]])
E_LTI = np.array([[0.2], [1.0]])
K_LTI = np.array([[1.0, 0.8]])
C_LTI = np.array([[1.0, 0.0], [0.0, 0.0]])
D_LTI = np.array([[0.0], [0.3]])


def lti_model():
    return tsf.TSModel.from_matrices([A_LTI], [B_LTI], E=E_LTI, w_max=1.0)


def pendulum_with_disturbance():
    """The two-rule Tanaka-Wang pendulum model (rules at 0 and 88 degrees) with a disturbance E w.

    E is not in the span of B: with E = B (a force disturbance) the optimal level is only approached as the
    gains grow without bound (u cancels w), a singular problem that is no test of the numbers.
    """
    ts0 = tsf.pendulum_two_rule_model()
    E = np.array([[1.0], [-1.0]])
    return tsf.TSModel.from_matrices(list(ts0.As), list(ts0.Bs), memberships=ts0.memberships, E=E, w_max=1.0,
                                     state_names=ts0.state_names, input_names=ts0.input_names,
                                     region=ts0.region, pairs=ts0.pairs, max_active=ts0.max_active)


PEND_C = np.array([[1.0, 0.0], [0.0, 0.1], [0.0, 0.0]])  # z = (theta, 0.1 omega, u)
PEND_D = np.array([[0.0], [0.0], [1.0]])


@pytest.fixture(scope="module")
def pendulum():
    ts = pendulum_with_disturbance()
    return ts, tsf.rulewise_lqr(ts, np.eye(2), 1e-3 * np.eye(1)), tsf.synthesize(ts, hinf=(PEND_C, PEND_D))


# --- one rule: the H-infinity norm of the closed loop ----------------------------------------------
def test_scalar_loops_by_hand():
    # x' = -x + u + w, u = -x, z = x: 1 / (s + 2), norm 1/2
    ts = tsf.TSModel.from_matrices([[[-1.0]]], [[[1.0]]], E=[[1.0]], w_max=1.0)
    cert = tsf.certify(ts, [[1.0]], hinf=("x1", None))
    assert cert.verified and cert.kind == "quadratic-stability"
    assert cert.bounds["l2_gain"] == pytest.approx(0.5, rel=1e-4)
    assert cert.bounds["l2_gain"] >= 0.5  # certified: never below the true gain
    # synthesis, z = (x, u): gamma(K) = sqrt(1 + K^2) / (1 + K), smallest at K = 1: 1 / sqrt(2)
    design = tsf.synthesize(ts, hinf=([[1.0], [0.0]], [[0.0], [1.0]]))
    assert design.verified
    assert design.certificate.bounds["l2_gain"] == pytest.approx(2**-0.5, rel=1e-4)
    assert design.gains[0, 0, 0] == pytest.approx(1.0, rel=1e-2)


@pytest.mark.parametrize("relaxation,degree", RELAXATIONS)
def test_lti_gain_is_the_hinf_norm(relaxation, degree):
    ts = lti_model()
    cert = tsf.certify(ts, K_LTI, relaxation, degree=degree, hinf=(C_LTI, D_LTI))
    expected = hinf_norm(A_LTI - B_LTI @ K_LTI, E_LTI, C_LTI - D_LTI @ K_LTI)
    assert cert.verified, cert.reasons
    assert cert.bounds["l2_gain"] == pytest.approx(expected, rel=1e-4)
    assert cert.bounds["l2_gain"] >= expected * (1 - 1e-7)
    assert cert.verified_margin >= cert.tolerance


def test_lti_synthesis_reaches_the_riccati_optimum():
    A = np.array([[0.0, 1.0], [1.0, -0.5]])  # unstable
    B = np.array([[0.0], [1.0]])
    E = np.array([[0.5], [-1.0]])  # (E = B makes the optimum singular: approached only as ||K|| -> infinity)
    C = np.array([[1.0, 0.0], [0.0, 0.5]])
    ts = tsf.TSModel.from_matrices([A], [B], E=E, w_max=1.0)
    Cz = np.vstack([C, np.zeros((1, 2))])
    Dz = np.vstack([np.zeros((2, 1)), [[1.0]]])
    design = tsf.synthesize(ts, hinf=(Cz, Dz))
    assert design.verified, design.certificate.reasons
    gopt = riccati_optimal_gamma(A, B, E, C)
    gamma = design.certificate.bounds["l2_gain"]
    assert gamma == pytest.approx(gopt, rel=1e-3)
    assert gamma >= gopt * (1 - 1e-6)
    # the closed loop of the synthesized gain has (independently computed) norm <= the certified gamma
    K = design.gains[0]
    assert hinf_norm(A - B @ K, E, Cz - Dz @ K) <= gamma * (1 + 1e-7)


# --- several rules ------------------------------------------------------------------------------------
def _frozen_norms(ts, K, C, D, n_h=11):
    """The H-infinity norms of the frozen loops at h = (1 - s, s), s on a grid (vertices included)."""
    out = []
    for s in np.linspace(0.0, 1.0, n_h):
        h = np.array([1 - s, s])
        A = np.tensordot(h, ts.As, 1)
        B = np.tensordot(h, ts.Bs, 1)
        E = np.tensordot(h, ts.E_rules, 1)
        Kh = np.tensordot(h, K, 1) if K.shape[0] > 1 else K[0]
        out.append(hinf_norm(A - B @ Kh, E, C - D @ Kh))
    return np.array(out)


@pytest.mark.parametrize("relaxation,degree", RELAXATIONS)
def test_pendulum_gain_is_never_below_the_frozen_loops(pendulum, relaxation, degree):
    ts, lqr, _ = pendulum
    K = np.asarray(lqr)
    cert = tsf.certify(ts, K, relaxation, degree=degree, hinf=(PEND_C, PEND_D))
    assert cert.verified, cert.reasons
    frozen = _frozen_norms(ts, K, PEND_C, PEND_D)
    assert cert.bounds["l2_gain"] >= frozen.max() * (1 - 1e-7)
    assert cert.bounds["l2_gain"] <= frozen.max() * 1.01  # (measured: within 3e-5 of it for these gains)
    assert cert.verified_margin >= cert.tolerance


def test_pendulum_synthesis_is_recertified_with_its_gains(pendulum):
    ts, lqr, design = pendulum
    assert design.verified, design.certificate.reasons
    gs = design.certificate.bounds["l2_gain"]
    cert = tsf.certify(ts, design.gains, hinf=(PEND_C, PEND_D))
    assert cert.verified
    assert cert.bounds["l2_gain"] == pytest.approx(gs, rel=1e-3)
    assert gs >= _frozen_norms(ts, design.gains, PEND_C, PEND_D).max() * (1 - 1e-7)
    # the synthesis beats the rule-wise LQR gains on this criterion (independently computed frozen norms)
    assert gs < _frozen_norms(ts, np.asarray(lqr), PEND_C, PEND_D).max()


def test_certificate_file_and_display():
    ts = lti_model()
    cert = tsf.certify(ts, K_LTI, hinf=(C_LTI, D_LTI))
    doc = cert.to_json()  # validated against the strict schema
    back = tsf.Certificate.from_json(doc)
    assert back.bounds["l2_gain"] == pytest.approx(cert.bounds["l2_gain"])
    assert back.bounds["C"] == C_LTI.tolist() and back.bounds["D"] == D_LTI.tolist()
    assert "L2 gain" in cert.to_markdown() and "L2 gain" in cert._repr_html_()
    assert any("||z||_2 <=" in r for r in cert.reasons)


@pytest.mark.parametrize("relaxation,degree", RELAXATIONS)
def test_certificate_file_is_rechecked_from_its_contents(pendulum, relaxation, degree):
    import json
    from tsfuzzy.certificates import recheck_file

    ts, lqr, _ = pendulum
    cert = tsf.certify(ts, np.asarray(lqr), relaxation, degree=degree, hinf=(PEND_C, PEND_D))
    assert recheck_file(cert.to_json()).passed
    doc = json.loads(cert.to_json())
    # a claimed gamma below the frozen loops' norm cannot pass (the LMIs are rebuilt at the claimed gamma)
    doc["bounds"]["l2_gain"] = 0.99 * float(_frozen_norms(ts, np.asarray(lqr), PEND_C, PEND_D).max())
    assert not recheck_file(json.dumps(doc)).passed


def test_an_unstable_loop_is_not_certified():
    ts = lti_model()
    cert = tsf.certify(ts, [[-5.0, 0.0]], hinf=(C_LTI, D_LTI))  # A - B K has eigenvalues with Re > 0
    assert not cert.verified and cert.bounds is None


# --- bad inputs -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("hinf,error", [
    (np.ones((1, 3)), ParameterError),              # not a pair
    ((np.ones((1, 3)), None), ShapeError),          # C has 3 columns, the model 2 states
    ((np.ones((2, 2)), np.ones((1, 1))), ShapeError),  # D has 1 row, C 2
    ((np.ones((1, 2)), np.ones((1, 2))), ShapeError),  # D has 2 columns, the model 1 input
    (([[np.nan, 0.0]], None), ShapeError),
    (([[1.0, 0.0]], [[np.inf]]), ShapeError),
    (("speed", None), ShapeError),                  # not a state name
])
def test_bad_performance_outputs_are_refused(hinf, error):
    with pytest.raises(error):
        tsf.certify(lti_model(), K_LTI, hinf=hinf)


def test_model_without_disturbance_is_refused():
    ts = tsf.TSModel.from_matrices([A_LTI], [B_LTI])
    with pytest.raises(ParameterError, match="E=E, w_max"):
        tsf.certify(ts, K_LTI, hinf=(C_LTI, D_LTI))
    with pytest.raises(ParameterError, match="no E"):
        tsf.synthesize(ts, hinf=(C_LTI, D_LTI))


@pytest.mark.parametrize("extra", [{"saturation": 10.0}, {"gain_bound": 5.0}, {"shape": [1.0, 0.0]},
                                   {"input_bound": 3.0}, {"backend": "direct"}])
def test_hinf_with_other_requirements_is_refused(extra):
    with pytest.raises(ParameterError, match="hinf"):
        tsf.certify(lti_model(), K_LTI, hinf=(C_LTI, D_LTI), **extra)
    with pytest.raises(ParameterError, match="hinf"):
        tsf.synthesize(lti_model(), hinf=(C_LTI, D_LTI), **extra)


def test_nan_gains_are_refused():
    with pytest.raises(ShapeError):
        tsf.certify(lti_model(), [[np.nan, 1.0]], hinf=(C_LTI, D_LTI))


def test_polytope_gets_a_common_gain_bounding_every_vertex():
    # no memberships: the rules are polytope vertices, one common gain; gamma bounds each vertex's norm
    As = [np.array([[0.0, 1.0], [-1.0, -0.5]]), np.array([[0.0, 1.0], [1.0, -0.2]])]
    B, E = np.array([[0.0], [1.0]]), np.array([[0.3], [1.0]])
    ts = tsf.TSModel.from_matrices(As, [B, B], E=E, w_max=1.0)
    C, D = np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    design = tsf.synthesize(ts, hinf=(C, D))
    assert design.verified and design.gains.shape == (1, 1, 2)
    K = design.gains[0]
    gamma = design.certificate.bounds["l2_gain"]
    assert gamma >= max(hinf_norm(A - B @ K, E, C - D @ K) for A in As) * (1 - 1e-7)


def test_blend_of_stable_rules_that_is_unstable_is_never_certified():
    # each rule is Hurwitz, the blend at h = (1/2, 1/2) is [[-1, 5], [5, -1]] (eigenvalue 4): no finite L2 gain
    As = [np.array([[-1.0, 10.0], [0.0, -1.0]]), np.array([[-1.0, 0.0], [10.0, -1.0]])]
    B = np.array([[0.0], [1.0]])
    h = lambda x: np.stack([np.full(np.shape(x)[:-1], 0.5)] * 2, -1)
    ts = tsf.TSModel.from_matrices(As, [B, B], h, E=np.eye(2), w_max=1.0)
    for relaxation, degree in RELAXATIONS:
        cert = tsf.certify(ts, np.zeros((2, 1, 2)), relaxation, degree=degree, hinf=(np.eye(2), None))
        assert not cert.verified and cert.status == "not certified"


def test_per_rule_disturbance_matrices():
    # E given per rule (r, n, q): gamma bounds the frozen loops (A_h - B_h K, E_h, C - D K) for every h
    As = [np.array([[0.0, 1.0], [-2.0, -1.0]]), np.array([[0.0, 1.0], [-1.0, -0.3]])]
    B = np.array([[0.0], [1.0]])
    E = np.stack([np.array([[0.0], [1.0]]), np.array([[0.5], [0.5]])])
    h = lambda x: np.stack([np.full(np.shape(x)[:-1], 0.5)] * 2, -1)
    ts = tsf.TSModel.from_matrices(As, [B, B], h, E=E, w_max=1.0)
    K = np.array([[[1.0, 1.0]], [[0.5, 1.5]]])
    C, D = np.eye(2), None
    cert = tsf.certify(ts, K, hinf=(C, D))
    assert cert.verified
    frozen = _frozen_norms(ts, K, C, np.zeros((2, 1)))
    assert cert.bounds["l2_gain"] >= frozen.max() * (1 - 1e-7)


def test_explain_says_stability_binds_when_no_quadratic_v_exists():
    """explain=True (the default) on a failed L2-gain certificate: the blend at h = (1/2, 1/2) has eigenvalue 4
    (by hand), so no quadratic V proves even stability and the reasons say stability binds; explain=False
    leaves that solve out; a certified result carries no such line."""
    As = [np.array([[-1.0, 10.0], [0.0, -1.0]]), np.array([[-1.0, 0.0], [10.0, -1.0]])]
    B = np.array([[0.0], [1.0]])
    h = lambda x: np.stack([np.full(np.shape(x)[:-1], 0.5)] * 2, -1)  # noqa: E731
    ts = tsf.TSModel.from_matrices(As, [B, B], h, E=np.eye(2), w_max=1.0)
    cert = tsf.certify(ts, np.zeros((2, 1, 2)), hinf=(np.eye(2), None))
    assert not cert.verified and any("stability itself binds" in r for r in cert.reasons), cert.reasons
    quiet = tsf.certify(ts, np.zeros((2, 1, 2)), hinf=(np.eye(2), None), explain=False)
    assert not quiet.verified and not any(r.startswith("explain:") for r in quiet.reasons)
    ok = tsf.certify(lti_model(), K_LTI, hinf=(C_LTI, D_LTI))
    assert ok.verified and not any(r.startswith("explain:") for r in ok.reasons)
    with pytest.raises(ParameterError, match="explain"):
        tsf.certify(lti_model(), K_LTI, hinf=(C_LTI, D_LTI), explain="yes")
