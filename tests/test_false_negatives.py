"""No false "not certified" from ``synthesize`` on robustly feasible syntheses (issue 10, item 5).

The reference is an independent formulation written here (cvxpy + Clarabel,
SCS when Clarabel fails), in the user's coordinates, nothing of tsfuzzy's
formulation, scaling or re-check: the wtg1996 synthesis

    maximize t  s.t.  I <= X <= 1e4 I,  U_ii <= -t I,  U_ij + U_ji <= -2 t I  (i < j)

with U_ij = A_i X + X A_i^T - B_i M_j - M_j^T B_i^T (a polytope: one common
M). A margin t > 0.05 is "robustly feasible" (the issue's threshold). A
certificate that comes out is checked once more here, in numpy, from its P
and gains alone (eigenvalues of G_ij^T P + P G_ij).
"""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf

from ._independent_synthesis import independent_margin as _independent_margin

THRESHOLD = 0.05

# The reproducer, reconstructed: a random 2-rule, 3-state system (one common B) whose independent
# margin is about 0.49 (normalized by X's bound and ||A||: 1.4e-5). Before the centering steps of
# tsfuzzy/certificates/families/pdc/search.py, synthesize said "numerically marginal": its own t = 5.1e-5, gains of 1e3-1e4
# and a re-check margin of 5.6e-10 < 1e-9.
REPRO_A = [[[-0.43160498204884945, 0.013362733014741668, -1.0497829487120873],
            [1.0500635086430354, 0.18774363709058622, 2.543844606125312],
            [-1.014551153751291, 2.005384074042445, -1.4037553338025837]],
           [[1.4582256254438803, -0.45667080350383216, -1.3946795491184762],
            [1.6220512024250557, 0.7678109915960122, 1.730787394481724],
            [1.1118250866408748, 0.18941160175566918, 1.0290988122294835]]]
REPRO_B = [[0.13992650733160236], [-0.5179644810772858], [-1.5321812758278313]]


def _softmax(r):
    c = np.arange(r) - (r - 1) / 2.0

    def h(x):
        z = np.asarray(x, dtype=float)[..., :1] * c
        e = np.exp(z - z.max(axis=-1, keepdims=True))
        return e / e.sum(axis=-1, keepdims=True)

    return h


def independent_margin(As, Bs, polytope):
    """The largest t of the formulation above (-inf if no solver answers)."""
    return _independent_margin(As, Bs, polytope)[0]


def assert_true_certificate(As, Bs, design, polytope):
    """P > 0 and every wtg1996 condition of the closed loop < 0, by numpy eigenvalues."""
    P, K = np.asarray(design.certificate.P), np.asarray(design.gains, dtype=float)
    K = K[None] if K.ndim == 2 else K
    assert np.linalg.eigvalsh(P).min() > 0
    r = len(As)

    def N(i, j):
        G = np.asarray(As[i]) - np.asarray(Bs[i]) @ K[0 if polytope else j]
        return G.T @ P + P @ G

    for i in range(r):
        assert np.linalg.eigvalsh(N(i, i)).max() < 0
        for j in range(i + 1, r):
            if not polytope:
                assert np.linalg.eigvalsh(N(i, j) + N(j, i)).max() < 0


def test_reproducer_is_robustly_feasible_and_certified():
    As, Bs = np.array(REPRO_A), np.array([REPRO_B, REPRO_B])
    t = independent_margin(As, Bs, polytope=False)
    assert 0.3 < t < 1.0  # the independent formulation's margin (measured 0.49)
    ts = tsf.TSModel.from_matrices(list(As), list(Bs), memberships=_softmax(2))
    design = tsf.synthesize(ts)
    assert design.certificate.verified, design.certificate.reasons
    assert_true_certificate(As, Bs, design, polytope=False)
    # the margin-maximizing point (largest gain entry 8.6e3) passes only the re-check's congruence by P^-1;
    # the centering step's point (1.1e3) passes the diagonal ones and is preferred (measured both ways)
    assert np.abs(np.asarray(design.gains)).max() < 3e3


def _near_boundary_system(rng):
    """A 2-4 rule, 2-5 state system whose independent margin is bisected (on the rules' spread) to ~target."""
    r, n, m = int(rng.integers(2, 5)), int(rng.integers(2, 6)), int(rng.integers(1, 3))
    polytope = bool(rng.integers(2))
    A0, B0, dA = rng.normal(size=(n, n)), rng.normal(size=(n, m)), rng.normal(size=(r, n, n))
    target = float(np.exp(rng.uniform(np.log(0.1), np.log(100.0))))
    lo, hi = 0.0, 8.0
    for _ in range(8):
        mid = (lo + hi) / 2
        if independent_margin(A0[None] + mid * dA, np.repeat(B0[None], r, 0), polytope) > target:
            lo = mid
        else:
            hi = mid
    return A0[None] + lo * dA, np.repeat(B0[None], r, 0), polytope


@pytest.mark.parametrize("seed", [11])
def test_no_false_negative_on_a_sample(seed):
    """20 random systems near the boundary of feasibility: every robustly feasible one is certified.

    Seed 11 holds two systems (a 3-rule and a 4-rule polytope, margins 17.9 and 5.8) that synthesize
    left "numerically marginal" before the centering steps.
    """
    rng = np.random.default_rng(seed)
    feasible, false = 0, []
    for k in range(20):
        As, Bs, polytope = _near_boundary_system(rng)
        t = independent_margin(As, Bs, polytope)
        if not t > THRESHOLD:
            continue
        feasible += 1
        ts = tsf.TSModel.from_matrices(list(As), list(Bs), memberships=None if polytope else _softmax(len(As)))
        design = tsf.synthesize(ts)
        if not design.certificate.verified:
            false.append((k, t, design.certificate.reasons))
            continue
        assert_true_certificate(As, Bs, design, polytope)
    assert feasible >= 10  # the sample tests something
    assert not false, false


# The two false negatives of ``python benchmarks/false_negatives.py`` (seed 0, 200 robustly feasible systems)
# before the re-check's congruence by P^-1 (tsfuzzy/certificates/core/congruence.py): systems 119 and 213 of the
# draw, both polytopes (one common gain), both "numerically marginal" (re-check margins 2.5e-10 and -8.9e-14).
SYSTEM_119 = (  # 4 rules, 2 states; independent margin 12.98 (normalized 4.5e-4)
    [[[1.273372427954415, 0.08307997431829839], [1.773611521557061, 1.1411478463251725]],
     [[1.286954320652593, -1.3487993096945634], [2.4986500099105298, 1.2651638350939711]],
     [[0.21105896689811546, -0.6549081747814937], [1.9444086147533008, -0.07424837458366418]],
     [[0.597154169300711, -0.9709435647542698], [1.0800176624040099, 1.2816705868134282]]],
    [[[-1.2260613978239343], [-1.061490158466885]], [[-0.6438986541986946], [-0.25338062109137693]],
     [[-0.277455799865332], [-0.2764719747508704]], [[-0.3399883649800914], [-1.6001215827457238]]],
    12.98)
SYSTEM_213 = (  # 2 rules, 2 states, one common B; independent margin 1.64 (normalized 2.1e-5)
    [[[-2.277870599990133, -7.170341010425136], [-3.3328759018886154, 2.9164243194862913]],
     [[1.5462804987303826, 3.8709149963371123], [-3.5031342818520783, -2.1677617327630356]]],
    [[[-0.10979145590548335], [1.7648264448056834]], [[-0.10979145590548335], [1.7648264448056834]]],
    1.642)


@pytest.mark.parametrize("system", [SYSTEM_119, SYSTEM_213], ids=["system119", "system213"])
def test_former_benchmark_false_negatives_are_certified(system):
    """Robustly feasible by the independent formulation, and now certified (and true by numpy eigenvalues).

    Both need extreme gains (||K|| ~ 4e3 and ~1e5: the smallest-gain LMI of the same conditions gives
    ||K|| <= 2.5e3 and 2.2e4), so their analysis matrices G^T P + P G are graded (eigenvalues -1e-3 and
    -2e7): the certificate is true, and the certificate's caveats speak about the gains where they are extreme.
    """
    As, Bs, measured = np.array(system[0]), np.array(system[1]), system[2]
    t = independent_margin(As, Bs, polytope=True)
    assert t == pytest.approx(measured, rel=0.05)
    assert t > THRESHOLD
    design = tsf.synthesize(tsf.TSModel.from_matrices(list(As), list(Bs)))
    assert design.certificate.verified, design.certificate.reasons
    assert_true_certificate(As, Bs, design, polytope=True)
    # the re-check from the certificate alone (what a file is re-verified with) agrees
    from tsfuzzy.certificates.certificate_file import recheck_certificate

    assert recheck_certificate(design.certificate).passed


def _rotated(d, angle):
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    return R @ np.diag(d) @ R.T


def test_congruence_by_p_inverse_proves_a_graded_condition():
    """N = -P C P with P = R diag(1, 1e6) R^T: T N T = -C exactly for T = P^-1, margin 0.5 by hand.

    C = [[2, 1], [1, 2]], equilibrated [[1, .5], [.5, 1]]: smallest eigenvalue 0.5. In N's own coordinates
    (its diagonal, or any diagonal congruence) the margin is ~1e-12: the diagonal re-check cannot prove it.
    """
    from tsfuzzy.certificates.core.congruence import synthesis_congruence_margins
    from tsfuzzy.certificates.core.verify import definiteness_margin

    P = _rotated([1.0, 1e6], 0.5)
    N = -P @ np.array([[2.0, 1.0], [1.0, 2.0]]) @ P
    assert definiteness_margin(-N) < 1e-9
    zero = np.zeros((2, 2))
    got = synthesis_congruence_margins([("N", N)], [zero], P)
    # less the bound on the rounding of T N T: ~4 eps |T| |N| |T| ~ 1e-3 here (entries of N ~ 1e12)
    assert 0.497 < got[0] < 0.5
    # a relaxation's block matrix: the congruence is applied per block (T kron I)
    block = np.block([[N, zero], [zero, N]])
    assert 0.497 < synthesis_congruence_margins([("N2", block)], [np.zeros((4, 4))], P)[0] < 0.5


def test_congruence_by_p_inverse_rejects_what_is_not_definite():
    """Soundness: an indefinite N (T N T = -C2, C2 with eigenvalues 2.01 and -0.01) and a large rounding bound.

    C2 = [[1, 1.01], [1.01, 1]] is its own equilibration: margin -0.01 by hand, less the rounding bound. With N = -I, P = I and an
    entrywise error bound E = 0.6 (all entries), F = 2 E (+ eps terms), ||F||_F = 2.4: margin 1 - 2.4 = -1.4.
    """
    from tsfuzzy.certificates.core.congruence import synthesis_congruence_margins

    P = _rotated([1.0, 1e6], 0.5)
    N = -P @ np.array([[1.0, 1.01], [1.01, 1.0]]) @ P
    assert synthesis_congruence_margins([("N", N)], [np.zeros((2, 2))], P)[0] < -0.01
    got = synthesis_congruence_margins([("N", -np.eye(2))], [np.full((2, 2), 0.6)], np.eye(2))
    assert got[0] == pytest.approx(-1.4, abs=1e-9)
    assert synthesis_congruence_margins([("N", -np.eye(3))], [np.zeros((3, 3))], np.eye(2))[0] == -np.inf
