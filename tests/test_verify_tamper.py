"""Issue 20 item 2: every claim of every shipped design's certificate.json, made false one at a time, fails verify.

Each shipped design (designs/*.toml) is run once (module fixture) with its
validation simulations stubbed out: they are a record of the file, not a
claim re-checked, and they take most of a design's time (48 s of RK4 for
stribeck_certified); the certificate, its comparisons and its final-error
certificate are the design's own. lugre_saturated_robust.toml is
lugre_saturated.toml plus a [robustness] grid, whose map goes to robust.json,
not to certificate.json: its file is lugre_saturated's (asserted below).

Then every numeric leaf of each file is classified by its path (a claim, or
one of the fields the re-check reads as a record, premise or evidence, which
must agree with :data:`tsfuzzy.certificates.report_fields.FIELD_ROLES`), and
each claim is moved in the direction that makes it false by a factor no
rounding explains (a bound made 100 times tighter, a rate 10 times faster,
an extent twice as far or half as far, a final bound of 1e-6 m): ``tsfuzzy
verify`` must exit 1 with a failing condition. The stated margins of
``conditions`` (up to 74 per file) are each raised one at a time against the
recomputed conditions (the function verify runs, :func:`stated_margin_rows`),
and the first and last of each certificate through the whole of verify.
"""

import copy
import dataclasses
import json
import re
from pathlib import Path

import pytest

import tsfuzzy.design.pipeline as pipeline
from tsfuzzy.certificates import Certificate
from tsfuzzy.certificates.certificate_file import recheck_certificate, recheck_file
from tsfuzzy.certificates.file_claims import stated_margin_rows
from tsfuzzy.certificates.report_fields import FIELD_ROLES, SUB_RECORDS
from tsfuzzy.cli.main import main
from tsfuzzy.cli.verify import exit_status
from tsfuzzy.design.spec import load_design
from tsfuzzy.reports.design_report import design_certificate_json

#: one worker for the whole module (pytest -n 2 --dist loadgroup): its fixture runs every shipped design once
pytestmark = pytest.mark.xdist_group("shipped-certificates")

DESIGNS = Path(__file__).resolve().parents[1] / "designs"


def _no_validation(spec, plant, ts, controller, cert, **_):
    return None, [], [], {}  # the validation record stays empty: no run, not judged


@pytest.fixture(scope="module")
def files():
    """{design name: the certificate.json text of the shipped design}."""
    real, pipeline.run_validation = pipeline.run_validation, _no_validation
    out = {}
    try:
        specs = {p.stem: load_design(p) for p in sorted(DESIGNS.glob("*.toml"))}
        robust = specs.pop("lugre_saturated_robust")
        same = dataclasses.replace(robust, name="lugre_saturated", path=specs["lugre_saturated"].path,
                                   description=specs["lugre_saturated"].description, robustness=None)
        assert robust.robustness is not None and same == specs["lugre_saturated"]
        for name, spec in specs.items():
            out[name] = design_certificate_json(pipeline.run_design(spec))
    finally:
        pipeline.run_validation = real
    out["lugre_saturated_robust"] = out["lugre_saturated"]  # (the same certificate.json: see the module notes)
    return out


def code_of(text: str):
    result = recheck_file(text)
    return exit_status(result), result


# --- which leaves are claims, and how each is made false ------------------------------------------------
def _times(f):
    return lambda v: v * f


#: (pattern on the path inside one certificate, tamper, what the false claim says)
CLAIMS = [
    (r"tolerance", None, "a pass mark above the stated smallest margin (1e-3, the schema's largest)"),
    (r"verified_margin", lambda v: 2 * v + 1e-6, "a larger smallest margin"),
    (r"decay_rate", lambda v: 10 * v + 1.0, "a faster decay"),
    (r"region_of_attraction/level", _times(2.0), "a region of attraction twice as large in V"),
    (r"(region_of_attraction|bounds)/extents/\w+", _times(2.0), "a set reaching twice as far"),
    (r"bounds/alpha", _times(10.0), "a faster rate"),
    (r"bounds/outputs/\w+", _times(0.01), "a bound 100 times tighter"),
    (r"bounds/l2_gain", _times(0.01), "an L2 gain 100 times smaller"),
    (r"bounds/cost/bound", _times(0.01), "a cost bound 100 times smaller"),
    (r"bounds/discrete/sigma", _times(0.5), "a faster contraction per step"),
    (r"bounds/discrete/sampling_time", _times(2.0), "another sampling time"),
    (r"bounds/sampled_data/sampling_period", _times(2.0), "a sampling period twice as long"),
    (r"bounds/observer/(observer_gains|gains)/0/0/0", lambda v: 3 * v + 1.0, "another gain than the evidence's"),
    (r"bounds/observer/C/0/0", _times(2.0), "another output than the evidence's"),
    (r"model/info/discretized/sampling_time", _times(2.0), "another sampling time"),
    (r"(input|output|gain)_bound/requested", _times(0.01), "a bound 100 times tighter"),
    (r"(input|output|gain)_bound/achieved", _times(0.5), "half the max the gains reach"),
    (r"saturation/level", _times(2.0), "a saturated region of attraction twice as large"),
    (r"saturation/linear_level", _times(2.0), "a linear region twice as large"),
    (r"saturation/u_max/\d+", _times(0.1), "a tenth of the actuator's limit"),
    (r"evidence/phi", _times(10.0), "bounds holding from a ball 10 times wider"),
    (r"model/rules", lambda v: v + 1, "a model of another number of rules"),
    (r"model/uncertainty/\w+/lower", lambda v: v - 1.0 - abs(v), "a wider parameter box than the vertices cover"),
    (r"model/uncertainty/\w+/upper", lambda v: v + 1.0 + abs(v), "a wider parameter box than the vertices cover"),
    (r"model/max_active", lambda v: v + 1, "another rule structure than the evidence's"),
    (r"bounds/fuzzy_lyapunov/(level|region_level|mu|phi_max)", _times(2.0), "a larger set or rate"),
    (r"bounds/fuzzy_lyapunov/membership_rate/\d+", _times(0.5), "a smaller rate"),
    (r"bounds/fuzzy_lyapunov/rate_proof/bound/\d+", _times(0.5), "a smaller proved rate"),
    (r"bounds/fuzzy_lyapunov/rate_proof/boxes", _times(10), "more boxes proved"),
]
#: the design run's own claims (top level of the file only)
RUN_CLAIMS = [
    (r"final/bound", lambda v: 1e-6, "the final bound made 1e-6 m (issue 20)"),
    (r"final/alpha", _times(10.0), "a faster rate"),
    (r"final/level", _times(2.0), "a larger level"),
    (r"final/reach", _times(0.5), "half the reach"),
    (r"final/P/0/0", _times(2.0), "another P"),
    (r"verdict/exit_status", lambda v: 1 - v, "the other exit status"),
]
#: numeric leaves that are not claims re-checked, with their role in FIELD_ROLES (or the claim whose data they are)
NOT_CLAIMS = [
    (r"schema_version", "record"), (r"solver/seconds", "record"), (r"margin", "record"),
    (r"relaxation/degree", "evidence"), (r"(P|gains)/[\d/]+", "evidence"), (r"scaling/\w+/\d+", "evidence"),
    (r"evidence/.*", "evidence"), (r"region/\w+/\d", "premise"), (r"model/(pairs|disturbance)/.*", "premise"),
    (r"model/info/.*", "premise"), (r"model/uncertainty/\w+/nominal", "premise"), (r"saturation/(T|auxiliary_gains)/[\d/]+", "claim data"),
    (r"bounds/(C|D)/[\d/]+", "claim data"), (r"bounds/fuzzy_lyapunov/(P_k|R|M|N)/[\d/]+", "claim data"),
    (r"bounds/fuzzy_lyapunov/(sampled_max_rate/\d+|sample_points)", "record"),
    (r"bounds/fuzzy_lyapunov/(X_k|F_j|X_hi)/[\d/]+", "claim data"), (r"bounds/fuzzy_lyapunov/polya_degree", "evidence"),
    (r"bounds/fuzzy_lyapunov/premises/(bounds|vertices)/[\d/]+", "evidence"),  # the memberships, as the rules are
    (r"bounds/cost/(Q|R|x0)/[\d/]+", "claim data"),
    (r"bounds/sampled_data/(P2|P3|R|S|U|N)/[\d/]+", "claim data"),
    (r"bounds/observer/(C|gains|observer_gains|plant_A|plant_B|rule_premises)/[\w/]+", "claim data"),
    (r"conditions/\d+/margin", "claim: tampered by test_every_stated_margin_is_checked"),
    (r"final/P/[\d/]+", "claim: one entry tampered (final/P/0/0)"),
]


def leaves(x, path=()):
    if isinstance(x, dict):
        for k, v in x.items():
            yield from leaves(v, path + (k,))
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from leaves(v, path + (str(i),))
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield path


def certificates_in(doc):
    """(prefix, certificate dict) of every certificate a file holds: itself, final's, each comparison."""
    yield (), doc
    if isinstance(doc.get("final"), dict) and "certificate" in doc["final"]:
        yield ("final", "certificate"), doc["final"]["certificate"]
    for label, c in (doc.get("comparisons") or {}).items():
        yield ("comparisons", label), c


def _match(rules, rel):
    return [r for r in rules if re.fullmatch(r[0], rel)]


def tampers(doc):
    """(path, new value, why) of every claim of ``doc``; fails on a numeric leaf that is neither a claim nor listed."""
    out = []
    for prefix, cert in certificates_in(doc):
        for path in leaves(cert):
            if prefix == () and (path[:2] == ("final", "certificate") or path[0] == "comparisons"):
                continue  # the nested certificates' leaves are theirs
            rel = "/".join(path)
            if prefix == () and path[0] in ("final", "verdict", "validation", "design"):
                if path[0] == "validation":
                    continue  # the validation record (runs stubbed here; FIELD_ROLES says record)
                rule = _match(RUN_CLAIMS, rel) or _match(NOT_CLAIMS, rel)
            else:
                rule = _match(CLAIMS, rel) or _match(NOT_CLAIMS, rel)
            assert len(rule) >= 1, f"{'/'.join(prefix + path)}: a numeric field this test does not classify"
            pat, how, *_ = rule[0]
            if not callable(how):
                if pat == "tolerance" and cert.get("verified"):
                    out.append((prefix + path, "tolerance", "a pass mark above the smallest LMI margin"))
                continue
            if not cert.get("verified") and prefix + path != ("verdict", "exit_status"):
                continue  # a certificate that says "not certified" claims none of its numbers
            value = _get(doc, prefix + path)
            out.append((prefix + path, how(value), rule[0][2]))
        if cert.get("verified") is False:  # the false direction of a verdict: claiming what it lacks
            out.append((prefix + ("verified",), True, "a certificate it does not hold"))
    for path in FLAGS:
        try:
            value = _get(doc, path)
        except KeyError:
            continue
        out.append((path, not value, "the other verdict"))
    return out


#: the run's yes/no claims, each flipped
FLAGS = [("verdict", "certified"), ("verdict", "conditional"), ("final", "verified"), ("final", "applies_after_move")]


def _get(doc, path):
    for k in path:
        doc = doc[int(k)] if isinstance(doc, list) else doc[k]
    return doc


def _set(doc, path, value):
    for k in path[:-1]:
        doc = doc[int(k)] if isinstance(doc, list) else doc[k]
    k = path[-1]
    doc[int(k) if isinstance(doc, list) else k] = value


def test_not_claims_are_what_field_roles_says():
    for pat, role in NOT_CLAIMS:
        root = pat.split("/")[0].strip("()").split("|")
        for name in root:
            if name in FIELD_ROLES and role in ("record", "premise", "evidence"):
                if FIELD_ROLES[name][0] == "claim" and "/" in pat:  # a field inside a claim's record
                    if role == "record":  # named as such by verify (SUB_RECORDS)
                        assert any(re.fullmatch(pat, "/".join(p)) or re.fullmatch(pat, "/".join(p) + "/0")
                                   for p in SUB_RECORDS), pat
                    continue
                assert FIELD_ROLES[name][0] == role, (pat, FIELD_ROLES[name])
    from tsfuzzy.certificates.core.certificate_schema import CERTIFICATE_FIELDS, REPORT_FIELDS

    assert set(FIELD_ROLES) == set(CERTIFICATE_FIELDS) | set(REPORT_FIELDS)


def test_shipped_files_verify(files):
    expected = {"lugre_tslqr_seed": 1}
    for name, text in files.items():
        code, result = code_of(text)
        assert code == expected.get(name, 0), (name, result.message)
    assert set(files) == {p.stem for p in DESIGNS.glob("*.toml")}


@pytest.mark.parametrize("name", sorted(p.stem for p in DESIGNS.glob("*.toml") if p.stem != "lugre_saturated_robust"))
def test_every_claim_made_false_fails(files, name):
    doc = json.loads(files[name])
    cases = tampers(doc)
    assert cases or not doc["verified"]
    for path, value, why in cases:
        bad = copy.deepcopy(doc)
        if value == "tolerance":
            smallest = _get(doc, path[:-1] + ("verified_margin",))
            if smallest >= 1e-3:  # the schema's largest tolerance is below every margin: no false value exists
                continue
            value = 1e-3  # (the LMIs may pass it by another congruence; the stated smallest margin may not)
        _set(bad, path, value)
        code, result = code_of(json.dumps(bad))
        want = 1
        if path[-1] == "verified" and value is True and _get(doc, path[:-1]).get("evidence") is None \
                and _get(doc, path[:-1]).get("P") is not None:
            want = 2  # a solved point without the evidence to re-check it: cannot be re-checked (never 0)
        assert code == want, (name, "/".join(path), why, result.message)
        if want == 1:
            assert result.failing is not None
    tampered = {p[0] for p, *_ in cases}
    assert "final" in tampered or "final" not in doc


def test_the_issue_cases_through_the_command_line(files, tmp_path, capsys):
    doc = json.loads(files["pendulum_saturated"])
    roa = doc["region_of_attraction"]["extents"]
    name = "theta" if "theta" in roa else next(iter(roa))
    bad = copy.deepcopy(doc)
    bad["region_of_attraction"]["extents"][name] = roa[name] * 80 / 37
    path = tmp_path / "c.json"
    path.write_text(json.dumps(bad))
    assert main(["verify", str(path)]) == 1
    assert f"extent |{name}|" in capsys.readouterr().out
    doc = json.loads(files["lugre_saturated"])
    bad = copy.deepcopy(doc)
    bad["final"]["bound"] = 1e-6
    path.write_text(json.dumps(bad))
    assert main(["verify", str(path)]) == 1
    assert "final/bound" in capsys.readouterr().out
    old = copy.deepcopy(doc)  # a final block as files before this layout wrote it: cannot be re-checked, never 0
    del old["final"]["certificate"]
    path.write_text(json.dumps(old))
    assert main(["verify", str(path)]) == 2
    assert "final: holds no certificate" in capsys.readouterr().err
    cost = json.loads(files["pendulum_guaranteed_cost"])
    label, comp = next(iter(cost["comparisons"].items()))
    comp["bounds"]["cost"]["bound"] /= 100
    path.write_text(json.dumps(cost))
    assert main(["verify", str(path)]) == 1
    assert f"comparisons/{label}: stated bound" in capsys.readouterr().out


def test_every_stated_margin_is_checked(files):
    """Each stated margin of every certificate, raised one at a time, fails the stated-margin rows."""
    count = 0
    for name, text in files.items():
        doc = json.loads(text)
        for prefix, c in certificates_in(doc):
            cert = Certificate.from_dict({k: v for k, v in c.items() if k in FIELD_ROLES and k not in (
                "design", "validation", "verdict", "comparisons", "final")})
            if not cert.verified or not cert.conditions or cert.evidence is None:
                continue
            rows = list(recheck_certificate(cert).rows)
            rows = [r for r in rows if not r.label.startswith("stated margin") and "verified_margin" not in r.label]
            for i, (label, m) in enumerate(cert.conditions):
                raised = list(cert.conditions)
                raised[i] = (label, m + max(abs(m), 1e-6))
                got, unmatched = stated_margin_rows(dataclasses.replace(cert, conditions=tuple(raised)), rows)
                assert not unmatched and any(not r.passed for r in got), (name, prefix, label)
                count += 1
            for i in (0, len(cert.conditions) - 1):  # and through the whole of verify
                bad = copy.deepcopy(doc)
                target = _get(bad, prefix) if prefix else bad
                target["conditions"][i]["margin"] += max(abs(target["conditions"][i]["margin"]), 1e-6)
                code, result = code_of(json.dumps(bad))
                assert code == 1, (name, prefix, i)
    assert count > 200


def test_a_fuzzy_certificate_is_conditional_unless_its_rate_is_proved(files):
    """Issue 20 item 5 and issue 25 item 5: the fuzzy-Lyapunov design's model records its memberships'
    structure, so its rate bound is proved and the file says "certified"; the same file without the proof
    reads as conditional whatever its status says; no other design's file is conditional."""
    doc = json.loads(files["thw2003_fuzzy_lyapunov"])
    assert doc["kind"] == "fuzzy-lyapunov" and doc["verified"] is True
    assert doc["status"] == "certified" and doc["bounds"]["fuzzy_lyapunov"]["rate_proof"]["status"] == "proved"
    assert doc["verdict"]["certificate"] == "certified" and doc["verdict"]["conditional"] is False
    fields = {k: v for k, v in doc.items() if k in FIELD_ROLES and k not in (
        "design", "validation", "verdict", "comparisons", "final")}
    assert not Certificate.from_dict(fields).conditional
    fl = {k: v for k, v in fields["bounds"]["fuzzy_lyapunov"].items() if k != "rate_proof"}
    assert Certificate.from_dict(dict(fields, bounds={"fuzzy_lyapunov": fl})).conditional
    for name, text in files.items():
        other = json.loads(text)
        if name != "thw2003_fuzzy_lyapunov":
            assert other["status"] != "conditionally certified" and other["verdict"]["conditional"] is False