"""Infeasibility explained (issue 11): which requirement binds, and what relaxing it gives.

Every expected number is a hand calculation on a plant small enough to solve
on paper; the suggestions are checked by calling the entry again with them.
"""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.certificates.families.pdc.diagnosis import MAX_SOLVES, explanations
from tsfuzzy.exceptions import ParameterError


def _one(x):
    return np.ones(np.shape(x)[:-1] + (1,))


def _scalar(a, b):
    """x' = a x + b u, one rule."""
    return tsf.TSModel.from_matrices([[[a]]], [[[b]]], memberships=_one)


def _by_requirement(cert):
    return {e.requirement: e for e in explanations(cert)}


def test_a_too_tight_input_bound_is_named_and_its_suggestion_certifies():
    # x' = a x + b u, u = -K x: stable iff K > a / b. On the ellipsoid through x0 (an interval |x| <= |x0|
    # at best) |u| = K |x0|, so a certificate needs mu > a |x0| / b = 1 * 1.5 / 2 = 0.75 (by hand).
    a, b, x0 = 1.0, 2.0, 1.5
    need = a * x0 / b
    ts = _scalar(a, b)
    design = tsf.synthesize(ts, input_bound=0.3, x0=[x0])
    cert = design.certificate
    assert not cert.verified and design.gains is None  # the explanation never certifies
    assert any("input bound" in r and "binds" in r for r in cert.reasons[1:])
    e = _by_requirement(cert)["input_bound"]
    assert e.feasible_without and e.margin_without > 0
    assert e.requested == 0.3
    assert need < e.suggested < 1.5 * need  # feasible, and not far above the hand optimum
    assert e.infeasible_at is not None and 0.3 <= e.infeasible_at <= need * (1 + 1e-6)
    again = tsf.synthesize(ts, input_bound=e.suggested, x0=[x0])
    assert again.verified, again.certificate.reasons
    assert again.certificate.input_bound["achieved"] <= e.suggested * (1 + 1e-6)
    assert e.solves <= MAX_SOLVES + 1


def test_an_unreachable_decay_rate_is_named_and_the_largest_feasible_one_is_below_the_hand_limit():
    # x1' = -x1 is not controllable: no gain moves it, so V' <= -2 alpha V needs alpha < 1 (by hand);
    # x2' = x2 + b_i u is controllable in both rules.
    def h(x):
        s = (1 + np.tanh(x[..., 1])) / 2
        return np.stack([s, 1 - s], -1)
    A = [[-1.0, 0.0], [0.0, 1.0]]
    ts = tsf.TSModel.from_matrices([A, A], [[[0.0], [1.0]], [[0.0], [2.0]]], memberships=h)
    design = tsf.synthesize(ts, decay_rate=1.5)
    assert not design.verified
    e = _by_requirement(design.certificate)["decay_rate"]
    assert e.feasible_without
    assert "decay rate" in e.sentence and "binds" in e.sentence
    assert 0.5 < e.suggested < 1.0
    again = tsf.synthesize(ts, decay_rate=e.suggested)
    assert again.verified, again.certificate.reasons
    # an independent look at the certified loop: each rule with its own gain decays at least that fast
    for Ai, Bi, Ki in zip(ts.As, ts.Bs, again.gains):
        assert np.linalg.eigvals(Ai - Bi @ Ki).real.max() <= -e.suggested + 1e-6


def test_an_unstabilizable_model_says_the_optional_requirements_are_not_the_cause():
    # x' = x + b(h) u with b = +1 in rule 1 and -1 in rule 2: at x = 0 both fire 1/2, so b = 0 there and
    # x' = x cannot be stabilized by any law (by hand), although each rule alone is controllable.
    def h(x):
        s = (1 + np.tanh(x[..., 0])) / 2
        return np.stack([s, 1 - s], -1)
    ts = tsf.TSModel.from_matrices([[[1.0]], [[1.0]]], [[[1.0]], [[-1.0]]], memberships=h)
    weights = h(np.zeros((1, 1)))[0]
    assert abs(weights @ np.array([1.0, -1.0])) < 1e-12  # B(h(0)) = 0
    design = tsf.synthesize(ts, decay_rate=0.5, input_bound=10.0, x0=[1.0])
    cert = design.certificate
    assert not cert.verified
    found = _by_requirement(cert)
    assert not found["input_bound"].feasible_without and not found["decay_rate"].feasible_without
    summary = found["optional requirements"]
    assert not summary.feasible_without
    assert "not the cause" in summary.sentence and "polya" in summary.sentence
    assert all(e.suggested is None for e in found.values())


def test_without_optional_requirements_the_reason_says_none_was_asked():
    def h(x):
        s = (1 + np.tanh(x[..., 0])) / 2
        return np.stack([s, 1 - s], -1)
    ts = tsf.TSModel.from_matrices([[[1.0]], [[1.0]]], [[[1.0]], [[-1.0]]], memberships=h)
    cert = tsf.synthesize(ts).certificate
    (e,) = explanations(cert)
    assert e.requirement == "optional requirements" and "none is the cause" in e.sentence
    assert e.solves == 0  # nothing to re-solve: the failed call was already without them


def test_an_output_bound_below_the_initial_state_is_named():
    # |x(t)| <= lam from x0 on an ellipsoid through x0 needs lam >= |x0| = 1 (by hand)
    ts = _scalar(1.0, 1.0)
    design = tsf.synthesize(ts, x0=[1.0], output_bound=("x1", 0.5))
    e = _by_requirement(design.certificate)["output_bound"]
    assert e.feasible_without and 1.0 <= e.suggested < 1.5
    assert tsf.synthesize(ts, x0=[1.0], output_bound=("x1", e.suggested)).verified


def test_two_requirements_each_binding_are_both_named():
    # mu > (a + alpha) |x0| / b (by hand: K > (a + alpha) / b): with a = b = x0 = 1, alpha = 1, mu = 1.5 the
    # pair is infeasible, while alpha = 1 alone (any mu) and mu = 1.5 alone (alpha = 0, mu > 1) are feasible
    ts = _scalar(1.0, 1.0)
    design = tsf.synthesize(ts, input_bound=1.5, x0=[1.0], decay_rate=1.0)
    assert not design.verified
    found = _by_requirement(design.certificate)
    assert found["input_bound"].feasible_without and found["decay_rate"].feasible_without
    mu = found["input_bound"].suggested
    assert 2.0 < mu < 3.0
    assert tsf.synthesize(ts, input_bound=mu, x0=[1.0], decay_rate=1.0).verified


def test_certify_names_a_decay_rate_the_given_gain_cannot_reach():
    # x' = x + u with u = -2 x: x' = -x decays at exactly 1 (by hand)
    ts = _scalar(1.0, 1.0)
    cert = tsf.certify(ts, [[2.0]], decay_rate=2.0)
    assert not cert.verified
    e = _by_requirement(cert)["decay_rate"]
    assert e.feasible_without and 0.5 < e.suggested < 1.0
    assert tsf.certify(ts, [[2.0]], decay_rate=e.suggested).verified


def test_explain_false_leaves_only_the_failure_and_explain_must_be_a_boolean():
    ts = _scalar(1.0, 2.0)
    cert = tsf.synthesize(ts, input_bound=0.3, x0=[1.5], explain=False).certificate
    assert not cert.verified and len(cert.reasons) == 1 and explanations(cert) == ()
    with pytest.raises(ParameterError, match="explain"):
        tsf.synthesize(ts, input_bound=0.3, x0=[1.5], explain=1)


def test_the_records_are_in_the_json_diagnosis():
    cert = tsf.synthesize(_scalar(1.0, 2.0), input_bound=0.3, x0=[1.5]).certificate
    doc = cert.to_dict()
    assert any(d.startswith("infeasibility, input_bound") for d in doc["diagnosis"])
    assert any("binds" in r for r in doc["reasons"])


def test_a_saturated_design_names_a_gain_bound_no_stabilizing_gain_meets():
    # x' = x + sat(-K x): near 0 the loop is x' = (1 - K) x, so every stabilizing gain has K > 1 (by hand);
    # ||K|| <= 0.5 cannot be met, and the suggested bound must be above 1 and certify
    ts = tsf.TSModel.from_matrices([[[1.0]]], [[[1.0]]], memberships=_one, region={"x1": (-1.0, 1.0)}, exact=True)
    design = tsf.synthesize(ts, saturation=1.0, gain_bound=0.5)
    assert not design.verified and design.gains is None
    e = _by_requirement(design.certificate)["gain_bound"]
    assert e.feasible_without and "gain bound" in e.sentence and "binds" in e.sentence
    assert e.suggested is not None and e.suggested > 1.0
    again = tsf.synthesize(ts, saturation=1.0, gain_bound=e.suggested)
    assert again.verified and again.certificate.gain_bound["achieved"] <= e.suggested


def test_an_invariant_ellipsoid_with_too_small_an_input_names_the_input_bound():
    # x' = x + u + w, |w| <= 1, u = -K x. An invariant interval |x| <= r needs x' <= 0 at x = r for w = 1:
    # (1 - K) r + 1 <= 0, so max |u| on it = K r >= r + 1 > 1 (by hand): |u| <= 0.5 is impossible.
    ts = tsf.TSModel.from_matrices([[[1.0]]], [[[1.0]]], memberships=_one, E=[[1.0]], w_max=[1.0])
    design = tsf.synthesize(ts, input_bound=0.5)
    assert not design.verified
    e = _by_requirement(design.certificate)["input_bound"]
    assert e.feasible_without and "binds" in e.sentence
    assert e.suggested is not None and e.suggested > 1.0
    again = tsf.synthesize(ts, input_bound=e.suggested)
    assert again.verified and again.certificate.input_bound["achieved"] <= e.suggested * (1 + 1e-6)
    assert e.solves <= MAX_SOLVES


def test_certify_of_a_saturated_loop_names_the_decay_rate():
    # x' = x + sat(-2 x): where the input does not clip, x' = -x decays at exactly 1 (by hand)
    ts = tsf.TSModel.from_matrices([[[1.0]]], [[[1.0]]], memberships=_one, region={"x1": (-1.0, 1.0)}, exact=True)
    cert = tsf.certify(ts, [[2.0]], saturation=1.0, decay_rate=3.0)
    assert not cert.verified
    e = _by_requirement(cert)["decay_rate"]
    assert e.feasible_without and 0.0 < e.suggested < 1.0 and e.infeasible_at <= 3.0
    assert tsf.certify(ts, [[2.0]], saturation=1.0, decay_rate=e.suggested).verified


def test_a_failing_re_solve_leaves_the_failed_certificate_intact(monkeypatch):
    import tsfuzzy.certificates.families.pdc.diagnosis as diagnosis

    class Broken:
        def __init__(self, *args, **kwargs):
            raise RuntimeError("solver crashed")
    monkeypatch.setattr(diagnosis, "_Session", Broken)
    cert = tsf.synthesize(_scalar(1.0, 2.0), input_bound=0.3, x0=[1.5]).certificate
    assert not cert.verified and cert.reasons[0].startswith("infeasible")
    assert "could not be computed" in cert.reasons[-1] and "solver crashed" in cert.reasons[-1]
