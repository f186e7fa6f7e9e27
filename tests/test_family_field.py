"""Certificate.family: every certificate names the family whose LMIs were solved, in memory and in its file.

One certificate of each family is built on a tiny model; which family it is
comes from how it was asked for (``hinf=``, ``cost=``, ``saturation=``, a
discretized model, ``lyapunov="fuzzy"``), and each is checked here to be a
certificate of that family by numbers computed outside the library: the
Lyapunov inequalities of the plain and the discretized rules in numpy (the
discrete rules from scipy's ``expm``), the largest |K x| on the saturated
loop's linear region, the L2 gain 1/2 of x' = -x + u + w under u = -x (by
hand), the LQR cost x0^T P x0 of scipy's ``solve_continuous_are``, and, for
the fuzzy Lyapunov function, a pair of rules with no common quadratic P
(A1 A2 has a negative real eigenvalue).

A version-2 file (no ``family``) still reads, its family taken from the
evidence's LMIs or a fuzzy-lyapunov kind, and ``tsfuzzy verify`` passes it;
a file whose ``family`` names another family fails verify; version 1 is
refused (exit 2).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_are

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.exceptions import CertificateFileError
from tsfuzzy.certificates.core.certificate_schema import SCHEMA_VERSION

FAMILIES = ("pdc", "saturated", "hinf", "cost", "discrete", "fuzzy-lyapunov")
RECHECKED = ("pdc", "saturated", "hinf", "cost", "discrete")  # a fuzzy Lyapunov file cannot be re-checked alone

A_PDC = [np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[0.0, 1.0], [-2.0, -1.0]])]
A_SAT, B_SAT = np.array([[0.6, -0.8], [0.8, 0.6]]), np.array([[2.0], [4.0]])  # anti-stable: |u| <= 1 bites
A_COST, B_COST = np.array([[0.0, 1.0], [2.0, -0.5]]), np.array([[0.0], [1.0]])
Q_COST, R_COST, X0_COST = np.diag([2.0, 1.0]), np.array([[0.5]]), np.array([1.0, -0.5])
A_THW = [np.array([[-5.0, -4.0], [-1.0, -2.0]]), np.array([[-2.0, -4.0], [20.0, -2.0]])]  # Tanaka, Hori, Wang 2003
T_DISCRETE = 0.01


def pdc_model():
    return tsf.TSModel.from_matrices(A_PDC, [[[0.0], [1.0]]],
                                     memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))


def _h_thw(x):
    s = np.sin(x[..., 0])
    return np.stack([(1 + s) / 2, (1 - s) / 2], -1)


@pytest.fixture(scope="module")
def certs():
    """{family: (model, certificate)}, each verified."""
    sat_ts = tsf.TSModel.from_matrices([A_SAT], [B_SAT])
    k_sat = B_SAT.T @ solve_continuous_are(A_SAT, B_SAT, np.eye(2), np.eye(1))
    hinf_ts = tsf.TSModel.from_matrices([[[-1.0]]], [[[1.0]]], E=[[1.0]], w_max=1.0)
    cost_ts = tsf.TSModel.from_matrices([A_COST], [B_COST])
    k_cost = np.linalg.solve(R_COST, B_COST.T @ solve_continuous_are(A_COST, B_COST, Q_COST, R_COST))
    disc_ts = tsf.discretize(pdc_model(), T_DISCRETE)
    fuzzy_ts = tsf.TSModel.from_matrices(A_THW, np.zeros((2, 1)), memberships=_h_thw,
                                         region={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)})
    out = {
        "pdc": (pdc_model(), tsf.certify(pdc_model(), np.zeros((2, 1, 2)))),
        "saturated": (sat_ts, tsf.certify(sat_ts, k_sat, saturation=1.0)),
        "hinf": (hinf_ts, tsf.certify(hinf_ts, [[1.0]], hinf=("x1", None))),
        "cost": (cost_ts, tsf.certify(cost_ts, k_cost, cost=(Q_COST, R_COST), x0=X0_COST)),
        "discrete": (disc_ts, tsf.certify(disc_ts, np.zeros((2, 1, 2)))),
        "fuzzy-lyapunov": (fuzzy_ts, tsf.certify(fuzzy_ts, np.zeros((1, 2)), lyapunov="fuzzy", membership_rate=0.5)),
    }
    for name, (_, cert) in out.items():
        assert cert.verified, (name, cert.reasons)
    return out


def write(tmp_path, doc, name="certificate.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return str(path)


def version_2(cert) -> dict:
    """The certificate's file as version 2 wrote it: the same document without ``family``."""
    doc = json.loads(cert.to_json())
    del doc["family"]
    doc["schema_version"] = 2
    return doc


# --- each family names itself -------------------------------------------------------------------------
@pytest.mark.parametrize("name", FAMILIES)
def test_each_family_names_itself_and_keeps_the_name_through_its_file(certs, name, tmp_path):
    _, cert = certs[name]
    assert cert.family == name
    doc = json.loads(cert.to_json())
    assert doc["schema_version"] == SCHEMA_VERSION and doc["family"] == name
    assert tsf.Certificate.from_json(cert.to_json()).family == name
    assert tsf.Certificate.from_json(cert.write_json(tmp_path / "c.json")).family == name
    # the kind is a separate field: what V is, not which LMIs
    assert cert.kind == ("fuzzy-lyapunov" if name == "fuzzy-lyapunov" else "quadratic-stability")


def test_the_pdc_certificate_is_a_common_lyapunov_function(certs):
    """K = 0: A_i^T P + P A_i < 0 for each rule (the memberships are constant, so h_1 = h_2 = 1/2 as well)."""
    _, cert = certs["pdc"]
    P = np.asarray(cert.P)
    for A in A_PDC + [(A_PDC[0] + A_PDC[1]) / 2]:
        assert np.linalg.eigvalsh(A.T @ P + P @ A).max() < 0
    assert np.linalg.eigvalsh(P).min() > 0


def test_the_saturated_certificate_is_of_the_clipped_loop(certs):
    """On its linear region {x^T P x <= c} no input saturates: max |K x| = sqrt(c K P^-1 K^T) <= u_max = 1."""
    _, cert = certs["saturated"]
    sat = cert.saturation
    assert sat["u_max"] == [1.0]
    k, P = np.asarray(cert.gains)[0, 0], np.asarray(cert.P)
    largest = np.sqrt(sat["linear_level"] * float(k @ np.linalg.solve(P, k)))
    assert largest <= 1.0 * (1 + 1e-9)
    assert sat["level"] >= sat["linear_level"]  # the clipped loop's region holds the linear one
    assert np.linalg.eigvals(A_SAT).real.min() > 0  # anti-stable: no global certificate exists, a region does


def test_the_hinf_certificate_states_the_gain_by_hand(certs):
    """x' = -x + u + w, u = -x, z = x: the transfer 1 / (s + 2), L2 gain 1/2."""
    _, cert = certs["hinf"]
    assert cert.bounds["l2_gain"] >= 0.5
    assert cert.bounds["l2_gain"] == pytest.approx(0.5, rel=1e-4)


def test_the_cost_certificate_bounds_the_lqr_cost(certs):
    """One rule: the guaranteed-cost LMIs are the Riccati inequality, so the bound is x0^T P_are x0."""
    _, cert = certs["cost"]
    expected = float(X0_COST @ solve_continuous_are(A_COST, B_COST, Q_COST, R_COST) @ X0_COST)
    assert cert.bounds["cost"]["bound"] >= expected * (1 - 1e-9)
    assert cert.bounds["cost"]["bound"] == pytest.approx(expected, rel=1e-4)


def test_the_discrete_certificate_is_of_the_sampled_rules(certs):
    """K = 0: x(k+1) = expm(A_i T) x(k), and G^T P G - P < 0 for each rule (and their average, h = 1/2)."""
    _, cert = certs["discrete"]
    P = np.asarray(cert.P)
    Gs = [expm(A * T_DISCRETE) for A in A_PDC]
    for G in Gs + [(Gs[0] + Gs[1]) / 2]:
        assert np.linalg.eigvalsh(G.T @ P @ G - P).max() < 0
    assert cert.bounds["discrete"]["sampling_time"] == T_DISCRETE


def test_the_fuzzy_certificate_is_for_rules_no_quadratic_v_covers(certs):
    """A common P for A1, A2 is one for A2^-1 too, so A1 + mu A2^-1 would be Hurwitz for every mu > 0; a negative
    real eigenvalue -mu of A1 A2 makes A1 + mu A2^-1 = (A1 A2 + mu I) A2^-1 singular: no common P exists."""
    _, cert = certs["fuzzy-lyapunov"]
    lam = np.linalg.eigvals(A_THW[0] @ A_THW[1])
    assert np.any((np.abs(lam.imag) < 1e-12) & (lam.real < 0))
    assert cert.conditional and cert.status == "conditionally certified"
    assert len(cert.bounds["fuzzy_lyapunov"]["P_k"]) == 2


def test_readers_take_the_family_from_the_field(certs):
    """What a reader shows follows ``family``, not the keys of ``bounds``."""
    _, hinf = certs["hinf"]
    row = "| L2 gain "  # the summary table's row of bounds["l2_gain"]
    assert row in hinf.to_markdown() and "L2 gain" in hinf._repr_html_()
    relabelled = dataclasses.replace(hinf, family="pdc")
    assert row not in relabelled.to_markdown() and "L2 gain" not in relabelled._repr_html_()
    _, pdc = certs["pdc"]
    assert not pdc.conditional and dataclasses.replace(pdc, family="fuzzy-lyapunov").conditional


# --- version 2 -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", FAMILIES)
def test_a_version_2_file_reads_with_its_family(certs, name, tmp_path):
    _, cert = certs[name]
    path = write(tmp_path, version_2(cert))
    back = tsf.Certificate.from_json(path)
    assert back.family == name
    # read back, it is the version-3 document: the family in its place after kind, nothing else changed
    assert back.to_dict() == json.loads(cert.to_json())
    assert list(back.to_dict())[:5] == ["schema_version", "tsfuzzy_version", "kind", "family", "verified"]


@pytest.mark.parametrize("name", RECHECKED)
def test_verify_passes_a_version_2_file(certs, name, tmp_path, capsys):
    _, cert = certs[name]
    assert main(["verify", write(tmp_path, version_2(cert))]) == 0
    out = capsys.readouterr().out
    assert "verified" in out and "FAIL" not in out


# --- a family that is not the file's --------------------------------------------------------------------
@pytest.mark.parametrize("name, other", [("pdc", "saturated"), ("saturated", "pdc"), ("pdc", "hinf"),
                                         ("hinf", "pdc"), ("cost", "pdc"), ("discrete", "pdc")])
def test_a_file_marked_with_another_family_fails_verify(certs, name, other, tmp_path, capsys):
    _, cert = certs[name]
    doc = json.loads(cert.to_json())
    assert main(["verify", write(tmp_path, doc, "ok.json")]) == 0
    capsys.readouterr()
    doc["family"] = other
    assert main(["verify", write(tmp_path, doc)]) == 1
    assert "FAILED" in capsys.readouterr().out


# --- version 1 -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("drop_family", [False, True])
def test_a_version_1_file_exits_2(certs, drop_family, tmp_path, capsys):
    _, cert = certs["pdc"]
    doc = json.loads(cert.to_json())
    doc["schema_version"] = 1
    if drop_family:
        del doc["family"]
    path = write(tmp_path, doc)
    assert main(["verify", path]) == 2
    assert "certificate file" in capsys.readouterr().err  # one line naming what breaks the schema
    with pytest.raises(CertificateFileError, match="schema_version" if not drop_family else "family|schema_version"):
        tsf.Certificate.from_json(path)


def test_each_family_result_is_a_typed_record(certs):
    """result_of dispatches on the family: the L2 gain 1/2 by hand, the LQR cost by scipy, sigma = e^(-alpha T)."""
    from tsfuzzy.certificates.core.results import FuzzyLyapunov, GuaranteedCost, L2Gain, SampledDecay, result_of

    l2 = result_of(certs["hinf"][1])
    assert isinstance(l2, L2Gain) and l2.gamma == pytest.approx(0.5, rel=1e-3)
    assert l2.C.shape == (1, 1) and l2.D.shape == (1, 1)
    cost = result_of(certs["cost"][1])
    P_are = solve_continuous_are(A_COST, B_COST, Q_COST, R_COST)
    assert isinstance(cost, GuaranteedCost) and cost.objective == "x0"
    assert float(X0_COST @ P_are @ X0_COST) <= cost.bound * (1 + 1e-9)  # a bound, never below the true cost
    assert np.array_equal(cost.Q, Q_COST) and np.array_equal(cost.x0, X0_COST)
    disc = result_of(certs["discrete"][1])
    assert isinstance(disc, SampledDecay) and disc.dt == T_DISCRETE and 0 < disc.sigma <= 1
    fuzzy = result_of(certs["fuzzy-lyapunov"][1])
    assert isinstance(fuzzy, FuzzyLyapunov) and fuzzy.P_k.shape == (2, 2, 2)
    assert np.all(fuzzy.membership_rate == 0.5) and fuzzy.level > 0
    assert result_of(certs["pdc"][1]) is None and result_of(certs["saturated"][1]) is None
    relabelled = dataclasses.replace(certs["hinf"][1], family="pdc")
    assert result_of(relabelled) is None  # the field decides, not the keys of bounds
