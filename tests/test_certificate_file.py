"""certificate.json: the schema, reading it back, and `tsfuzzy verify` re-checking it from the file alone (issue 11).

The references are computed here, not by the library: the LMIs of the
certificates (U_ii, U_ij + U_ji of Wang, Tanaka and Griffin 1996 for
quadratic stability; the S-procedure block of Boyd et al. 1994, sec. 6.1.3,
for the invariant ellipsoid; the largest |(K - G) x| on {x^T P x <= c} for
the saturated loop's region) are written out in numpy from the model the
test built, and a perturbed file must fail exactly where those
eigenvalues say an LMI fails.
"""

import dataclasses
import json
import subprocess
import sys

import jsonschema
import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

import tsfuzzy as tsf
from tsfuzzy.certificates import recheck_file
from tsfuzzy.cli.main import main
from tsfuzzy.exceptions import CertificateFileError


def two_rules():
    return tsf.TSModel.from_matrices([[[0.0, 1.0], [1.0, -1.0]], [[0.0, 1.0], [3.0, -0.5]]], [[[0.0], [1.0]]],
                                     memberships=lambda x: np.stack([np.full(x.shape[:-1], 0.3),
                                                                     np.full(x.shape[:-1], 0.7)], -1))


A_SAT = np.array([[0.6, -0.8], [0.8, 0.6]])  # anti-stable: a bounded region of attraction under |u| <= 1
B_SAT = np.array([[2.0], [4.0]])


@pytest.fixture(scope="module")
def certs():
    ts = two_rules()
    lqr = np.array([B.T @ solve_continuous_are(A, B, np.eye(2), np.eye(1)) for A, B in zip(ts.As, ts.Bs)])
    fd = tsf.friction_disturbance_model(tsf.Servo.seed("lugre"))
    sat_ts = tsf.TSModel.from_matrices([A_SAT], [B_SAT])
    k_sat = B_SAT.T @ solve_continuous_are(A_SAT, B_SAT, np.eye(2), np.eye(1))
    out = {
        "pdc": (ts, tsf.synthesize(ts, decay_rate=0.2).certificate),
        "pdc-tanaka": (ts, tsf.synthesize(ts, "tanaka1998", x0=[0.5, 0.0], input_bound=50.0).certificate),
        "certify-polya": (ts, tsf.certify(ts, lqr, "polya", degree=2)),
        "certify-liu-zhang": (ts, tsf.certify(ts, lqr, "liu-zhang2003")),
        "friction": (fd, tsf.synthesize(fd, output="x", input_bound=300.0).certificate),
        "saturated": (sat_ts, tsf.certify(sat_ts, k_sat, saturation=1.0)),
    }
    for name, (_, cert) in out.items():
        assert cert.verified, (name, cert.reasons)
    return out


def write(tmp_path, doc, name="certificate.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return str(path)


def same(a, b):
    """Equal as values: arrays entrywise, tuples and lists alike, NaN equal to NaN, dataclasses field by field."""
    if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and bool(np.array_equal(np.asarray(a, float), np.asarray(b, float),
                                                                  equal_nan=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return set(a) == set(b) and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return True
    return a == b


# --- round trip and schema ----------------------------------------------------------------------
@pytest.mark.parametrize("name", ["pdc", "pdc-tanaka", "certify-polya", "friction", "saturated"])
def test_round_trip_gives_back_every_field(certs, name, tmp_path):
    ts, cert = certs[name]
    path = cert.write_json(tmp_path / "c.json")
    back = tsf.Certificate.from_json(path)
    for f in dataclasses.fields(cert):
        assert same(getattr(back, f.name), getattr(cert, f.name)), f.name
    assert isinstance(back.P, np.ndarray) and isinstance(back.evidence.A, np.ndarray)
    # the file holds the model itself: the rules, the names and units
    assert np.array_equal(back.evidence.A, ts.As) and np.array_equal(back.evidence.B, ts.Bs)
    assert back.evidence.input_names == ts.input_names and back.tsfuzzy_version == tsf.__version__
    assert tsf.Certificate.from_json(cert.to_json()).to_dict() == json.loads(cert.to_json())


def test_friction_file_holds_the_disturbance_and_units(certs):
    fd, cert = certs["friction"]
    doc = json.loads(cert.to_json())
    assert np.array_equal(doc["evidence"]["rules"]["E"], fd.E_rules)
    assert doc["evidence"]["rules"]["w_max"] == [15.0]
    assert doc["evidence"]["state_units"] == ["m", "m/s", "A"] and doc["evidence"]["input_units"] == ["V"]


def test_schema_is_strict_and_matches_the_fields(certs, tmp_path):
    jsonschema.Draft202012Validator.check_schema(tsf.CERTIFICATE_SCHEMA)
    validator = jsonschema.Draft202012Validator(tsf.CERTIFICATE_SCHEMA)

    def objects(schema, where):
        if isinstance(schema, dict):
            if "properties" in schema:
                yield where, schema
            for k, v in schema.items():
                yield from objects(v, f"{where}/{k}")
        elif isinstance(schema, list):
            for i, v in enumerate(schema):
                yield from objects(v, f"{where}/{i}")

    for where, obj in objects(tsf.CERTIFICATE_SCHEMA, ""):
        assert obj.get("additionalProperties") is False, where
    _, cert = certs["saturated"]
    doc = json.loads(cert.to_json())
    assert list(doc) == tsf.CERTIFICATE_SCHEMA["required"]
    assert set(doc["evidence"]) == set(tsf.CERTIFICATE_SCHEMA["properties"]["evidence"]["anyOf"][0]["required"])
    validator.validate(doc)
    for spot in (doc, doc["relaxation"], doc["evidence"], doc["evidence"]["rules"], doc["saturation"]):
        spot["surprise"] = 1
        with pytest.raises(jsonschema.ValidationError):
            validator.validate(doc)
        with pytest.raises(CertificateFileError, match="surprise"):
            tsf.Certificate.from_json(json.dumps(doc))
        del spot["surprise"]


# --- tsfuzzy verify ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["pdc", "pdc-tanaka", "certify-polya", "certify-liu-zhang", "friction",
                                  "saturated"])
def test_verify_passes_every_kind(certs, name, tmp_path, capsys):
    _, cert = certs[name]
    path = cert.write_json(tmp_path / "certificate.json")
    assert main(["verify", str(path)]) == 0
    out = capsys.readouterr().out
    assert "verified" in out and "FAIL" not in out


def test_verify_by_subprocess(certs, tmp_path):
    path = certs["friction"][1].write_json(tmp_path / "certificate.json")
    run = subprocess.run([sys.executable, "-m", "tsfuzzy.cli.main", "verify", str(path)], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "verified" in run.stdout


def closed_loop_lmis(As, Bs, K, P, pairs, alpha, E=None, W=None):
    """{label: largest eigenvalue} of the wtg1996 conditions, written out here (must all be < 0), and P > 0."""
    P = (P + P.T) / 2
    r = len(As)

    def U(i, j):
        G = As[i] - Bs[i] @ K[0 if K.shape[0] == 1 else j]
        if E is None:
            return G.T @ P + P @ G + 2 * alpha * P
        PE = P @ E[i]
        return np.block([[G.T @ P + P @ G + alpha * P, PE], [PE.T, -alpha * np.diag(1.0 / W**2)]])

    lam = {"P > 0": -np.linalg.eigvalsh(P).min()}
    lam.update({f"U_{i + 1}{i + 1}": np.linalg.eigvalsh(U(i, i)).max() for i in range(r)})
    lam.update({f"U_{i + 1}{j + 1} + U_{j + 1}{i + 1}": np.linalg.eigvalsh(U(i, j) + U(j, i)).max()
                for i, j in pairs})
    return lam


def _lmi_data(certs, name):
    """(ts, cert, its JSON document, E, W, alpha, rule pairs) for the independent LMIs of :func:`closed_loop_lmis`."""
    ts, cert = certs[name]
    doc = json.loads(cert.to_json())
    E = W = None
    alpha = cert.decay_rate
    if ts.E is not None:
        E, W, alpha = ts.E_rules, np.sqrt(ts.E_rules.shape[2]) * np.asarray(ts.w_max, float), cert.bounds["alpha"]
    pairs = [(i, j) for i in range(ts.n_rules) for j in range(i + 1, ts.n_rules)]
    return ts, cert, doc, E, W, alpha, pairs


def failing_rows(out):
    return {line.split(")  ", 1)[1] for line in out.splitlines() if line.strip().startswith("FAIL")}


@pytest.mark.parametrize("name, matrix", [("pdc", "gains"), ("pdc", "P"), ("pdc", "A"), ("friction", "gains"),
                                          ("friction", "P"), ("friction", "A")])
def test_a_perturbed_entry_that_breaks_an_lmi_fails_verify(certs, name, matrix, tmp_path, capsys):
    ts, cert, doc, E, W, alpha, pairs = _lmi_data(certs, name)
    assert max(closed_loop_lmis(ts.As, ts.Bs, cert.gains, cert.P, pairs, alpha, E, W).values()) < 0
    arrays = {"gains": np.array(doc["gains"]), "P": np.array(doc["P"]), "A": np.array(doc["evidence"]["rules"]["A"])}
    target = arrays[matrix]
    k = np.unravel_index(np.argmax(np.abs(target)), target.shape)  # the largest entry
    for factor in (1.5, 3.0, 10.0, -1.0, -10.0, 100.0):
        arrays[matrix] = target.copy()
        arrays[matrix][k] *= factor
        lam = closed_loop_lmis(arrays["A"], ts.Bs, arrays["gains"], arrays["P"], pairs, alpha, E, W)
        broken = {lab for lab, v in lam.items() if v > 0}
        if broken:
            break
    assert broken, "no factor breaks an LMI"
    doc["gains"], doc["P"], doc["evidence"]["rules"]["A"] = (arrays[m].tolist() for m in ("gains", "P", "A"))
    # the stored verdict and margins claim success: verify must not read them
    doc["verified"], doc["verified_margin"] = True, 1.0
    doc["conditions"] = [dict(c, margin=1.0) for c in doc["conditions"]]
    path = write(tmp_path, doc)
    assert main(["verify", path]) == 1
    out = capsys.readouterr().out
    assert "FAILED: " in out
    assert failing_rows(out) & broken, (failing_rows(out), broken)
    assert not recheck_file(path).passed


@pytest.mark.parametrize("name", ["pdc", "friction"])
def test_every_single_entry_change_that_breaks_an_lmi_is_caught(certs, name):
    """Each entry of K, P and every A_i, scaled in turn: whenever the LMIs written here fail, the re-check fails."""
    ts, cert, doc, E, W, alpha, pairs = _lmi_data(certs, name)
    base = {"gains": np.array(doc["gains"]), "P": np.array(doc["P"]), "A": np.array(doc["evidence"]["rules"]["A"])}
    broken_total = 0
    for matrix, target in base.items():
        for k in np.ndindex(target.shape):
            for factor in (0.0, -1.0, 10.0):
                arrays = {m: v.copy() for m, v in base.items()}
                arrays[matrix][k] = target[k] * factor if target[k] != 0 else factor
                lam = closed_loop_lmis(arrays["A"], ts.Bs, arrays["gains"], arrays["P"], pairs, alpha, E, W)
                spoilt = dict(doc, gains=arrays["gains"].tolist(), P=arrays["P"].tolist(),
                              evidence=dict(doc["evidence"], rules=dict(doc["evidence"]["rules"],
                                                                        A=arrays["A"].tolist())))
                result = recheck_file(json.dumps(spoilt))
                if max(lam.values()) > 0:
                    broken_total += 1
                    assert not result.passed, (matrix, k, factor, lam)
    assert broken_total >= 5


def test_saturated_region_broken_by_a_gain_entry(certs, tmp_path, capsys):
    ts, cert = certs["saturated"]
    doc = json.loads(cert.to_json())
    P, c, G, u0 = cert.P, cert.saturation["level"], np.array(cert.saturation["auxiliary_gains"]), 1.0
    K = np.array(doc["gains"])
    K[0, 0, 1] *= 3.0
    k = K[0, 0] - G[0, 0]
    # the largest |(K - G) x| on {x^T P x <= c}, sqrt(c k P^-1 k^T), now exceeds u_max: the region LMI fails
    assert np.sqrt(c * k @ np.linalg.solve(P, k)) > u0
    doc["gains"] = K.tolist()
    assert main(["verify", write(tmp_path, doc)]) == 1
    assert "E(P, c) in |((K_1 - G_1) x)_1| <= u_max" in failing_rows(capsys.readouterr().out)


def test_a_stated_bound_smaller_than_p_allows_fails(certs, tmp_path, capsys):
    _, cert = certs["friction"]
    doc = json.loads(cert.to_json())
    c = np.array([1.0, 0.0, 0.0])
    true_bound = np.sqrt(c @ np.linalg.solve(cert.P, c))  # max |x| on {x^T P x <= 1}
    doc["bounds"]["outputs"]["x"] = 0.9 * true_bound
    assert main(["verify", write(tmp_path, doc)]) == 1
    assert any("final bound |x|" in r for r in failing_rows(capsys.readouterr().out))


# --- malformed files -----------------------------------------------------------------------------
@pytest.mark.parametrize("spoil, key", [
    (lambda d: d.pop("P"), "'P' is a required property"),
    (lambda d: d["evidence"]["rules"].update(A=[[[0.0, 1.0], [1.0]]]), "evidence/rules/A"),
    (lambda d: d.update(gains=[[[1.0, 2.0, 3.0]]]), "gains"),
    (lambda d: d.update(tolerance=0.5), "tolerance"),
    (lambda d: d["evidence"]["slacks"].update(Y=[[1.0]]), "evidence/slacks"),
    (lambda d: d.update(schema_version=1), "schema_version"),
])
def test_malformed_file_exits_2_naming_the_key(certs, spoil, key, tmp_path, capsys):
    doc = json.loads(certs["pdc-tanaka"][1].to_json())
    spoil(doc)
    assert main(["verify", write(tmp_path, doc)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]


def test_unreadable_and_not_json_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["verify", str(bad)]) == 2
    assert main(["verify", str(tmp_path / "missing.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "not JSON" in err[0] and "cannot be read" in err[1]


def test_without_evidence_verify_says_it_cannot_and_exits_2(certs, tmp_path, capsys):
    cert = dataclasses.replace(certs["pdc"][1], evidence=None)  # e.g. a file of another tool's making
    assert main(["verify", str(cert.write_json(tmp_path / "c.json"))]) == 2
    assert "cannot re-check a quadratic-stability certificate from its file yet" in capsys.readouterr().err


def test_a_refusal_has_nothing_to_verify(tmp_path, capsys):
    ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [0.0]]])  # uncontrollable, unstable
    cert = tsf.certify(ts, np.zeros((1, 2)))
    assert not cert.verified
    assert main(["verify", str(cert.write_json(tmp_path / "c.json"))]) == 1
    assert "nothing to re-check" in capsys.readouterr().out


# --- a file may claim only what its family's re-check proves (adversarial reads of issue 11) -------------------
def _tampered(doc, change):
    doc = json.loads(json.dumps(doc))
    change(doc)
    return doc


TAMPERS = {
    # a saturation block on a PDC file: nothing re-checks the clipped loop there
    "pdc": [lambda d: d.update(saturation={"u_max": [1e-3], "level": 1e6, "linear_level": 1e-6,
                                           "auxiliary_gains": d["gains"], "T": [1.0], "notes": []}),
            lambda d: d.update(gain_bound={"requested": 1e-6, "achieved": 1e-6}),
            lambda d: d.update(region={"x1": [5.0, 10.0]}),  # a region that excludes the equilibrium
            lambda d: d["evidence"].update(max_active=1)],   # contradicts its own pairs
    "friction": [lambda d: d.update(decay_rate=1000.0)],     # an ellipsoid's rate is bounds/alpha
    "saturated": [lambda d: d.update(input_bound={"requested": 1e-9, "achieved": 1e-9}),
                  lambda d: d.update(output_bound={"output": "x1", "requested": 1e-9, "achieved": 1e-9})],
}


@pytest.mark.parametrize("name, k", [(n, k) for n, fs in TAMPERS.items() for k in range(len(fs))])
def test_a_claim_the_family_does_not_prove_fails_verify(certs, name, k, tmp_path, capsys):
    _, cert = certs[name]
    doc = json.loads(cert.to_json())
    assert main(["verify", write(tmp_path, doc, "ok.json")]) == 0
    bad = _tampered(doc, TAMPERS[name][k])
    try:
        path = write(tmp_path, bad)
        code = main(["verify", path])
    except Exception as exc:  # pragma: no cover - the CLI must not raise
        pytest.fail(f"verify raised {exc!r}")
    assert code in (1, 2), capsys.readouterr()  # never 0: the file claims more than it proves


def test_hinf_file_claims_are_all_checked(tmp_path):
    """A tampered decay rate or region of attraction on an L2-gain file (helper adv1's reproducer) fails."""
    A1, A2, B = [[0, 1], [-1, -1]], [[0, 1], [-2, -0.5]], [[0], [1]]
    memb = lambda x: np.stack([0.5 + 0.5 * np.tanh(x[..., 0]), 0.5 - 0.5 * np.tanh(x[..., 0])], -1)  # noqa: E731
    ts = tsf.TSModel.from_matrices([A1, A2], [B, B], memb, E=[[0], [1.0]], w_max=1.0, exact=True,
                                   region={"x1": (-1, 1), "x2": (-2, 2)})
    cert = tsf.certify(ts, np.ones((2, 1, 2)), hinf=("x1", None))
    assert cert.verified
    doc = json.loads(cert.to_json())
    assert main(["verify", write(tmp_path, doc, "ok.json")]) == 0
    roa = doc["region_of_attraction"]
    for change in (lambda d: d.update(decay_rate=100.0),
                   lambda d: d.update(region_of_attraction={"level": 100 * roa["level"],
                                                            "extents": {"x1": 10.0, "x2": 20.0}})):
        assert main(["verify", write(tmp_path, _tampered(doc, change))]) in (1, 2)


# --- guaranteed-cost and discrete-time files (issue 10): every LMI rebuilt from the file ------------------------
def _frozen(ts, h):
    """The frozen loop's rule data at memberships h (two rules)."""
    return sum(w * A for w, A in zip(h, ts.As)), sum(w * B for w, B in zip(h, ts.Bs))


def _cost_broken(ts, doc):
    """Some frozen h where V' + x^T Q x + u^T R u < 0 fails for the file's P and gains: the matrix
    He(P (A_h - B_h K_h)) + Q + K_h^T R K_h (the test's own, by the Schur complement) has an eigenvalue >= 0."""
    P, K = np.array(doc["P"]), np.array(doc["gains"])
    Q, R = np.array(doc["bounds"]["cost"]["Q"]), np.array(doc["bounds"]["cost"]["R"])
    for a in np.linspace(0, 1, 21):
        A, B = _frozen(ts, (a, 1 - a))
        Kh = a * K[0] + (1 - a) * K[-1]
        M = P @ (A - B @ Kh)
        if np.linalg.eigvalsh(M + M.T + Q + Kh.T @ R @ Kh).max() >= 0:
            return True
    return False


def _discrete_broken(ts, doc):
    """Some frozen h where sigma^2 P - G_h^T P G_h > 0 fails (sigma = exp(-decay_rate T), the test's own)."""
    P, K = np.array(doc["P"]), np.array(doc["gains"])
    sigma = np.exp(-doc["decay_rate"] * 0.1)
    for a in np.linspace(0, 1, 21):
        A, B = _frozen(ts, (a, 1 - a))
        G = A - B @ (a * K[0] + (1 - a) * K[-1])
        if np.linalg.eigvalsh(sigma ** 2 * P - G.T @ P @ G).min() <= 0:
            return True
    return False


@pytest.fixture(scope="module")
def cost_and_discrete():
    ts = two_rules()
    cost = tsf.synthesize(ts, cost=(np.eye(2), 0.5 * np.eye(1)), x0=[1.0, 0.0]).certificate
    td = tsf.discretize(ts, 0.1)
    disc = tsf.synthesize(td, "tanaka1998", decay_rate=0.5).certificate
    assert cost.verified and disc.verified
    return {"cost": (ts, cost), "discrete": (td, disc)}


@pytest.mark.parametrize("name", ["cost", "discrete"])
def test_cost_and_discrete_files_verify(cost_and_discrete, name, tmp_path, capsys):
    ts, cert = cost_and_discrete[name]
    doc = json.loads(cert.to_json())
    assert doc["evidence"]["lmis"] == name
    assert main(["verify", write(tmp_path, doc)]) == 0
    out = capsys.readouterr().out
    assert "verified" in out and "FAIL" not in out
    if name == "cost":  # the stated bound is x0^T P x0 for the file's P (to rounding)
        x0 = np.array(doc["bounds"]["cost"]["x0"])
        stated = doc["bounds"]["cost"]["bound"]
        assert abs(stated - x0 @ np.array(doc["P"]) @ x0) < 1e-9 * stated
    else:
        assert abs(doc["bounds"]["discrete"]["sigma"] - np.exp(-0.5 * 0.1)) < 1e-12


def _scale_gains(d, c):
    d["gains"] = (c * np.array(d["gains"])).tolist()


def _scale_p(d, c):
    d["P"] = (c * np.array(d["P"])).tolist()


COST_TAMPERS = {
    "gain x 4": lambda d: _scale_gains(d, 4.0),
    "gain x 0.2": lambda d: _scale_gains(d, 0.2),
    "P x 0.5": lambda d: _scale_p(d, 0.5),
}
DISCRETE_TAMPERS = {
    "gain x 3": lambda d: _scale_gains(d, 3.0),
    "gain x 0": lambda d: _scale_gains(d, 0.0),
    "P = I": lambda d: d.update(P=np.eye(2).tolist()),
}


@pytest.mark.parametrize("name, change", [("cost", k) for k in COST_TAMPERS] + [("discrete", k) for k in
                                                                                  DISCRETE_TAMPERS])
def test_a_tampered_gain_or_p_fails_where_the_lmis_say(cost_and_discrete, name, change, tmp_path, capsys):
    ts, cert = cost_and_discrete[name]
    bad = _tampered(json.loads(cert.to_json()), (COST_TAMPERS if name == "cost" else DISCRETE_TAMPERS)[change])
    # the test's own frozen-loop check says the tampered point breaks the certificate's inequality
    assert (_cost_broken if name == "cost" else _discrete_broken)(ts, bad)
    assert main(["verify", write(tmp_path, bad)]) == 1
    assert "FAILED" in capsys.readouterr().out


def test_a_tampered_cost_bound_fails(cost_and_discrete, tmp_path, capsys):
    _, cert = cost_and_discrete["cost"]
    doc = json.loads(cert.to_json())
    x0 = np.array(doc["bounds"]["cost"]["x0"])
    v = float(x0 @ np.array(doc["P"]) @ x0)  # what P proves from x0
    for change in (lambda d: d["bounds"]["cost"].update(bound=0.9 * v),
                   lambda d: d["bounds"]["cost"].update(x0=(2 * x0).tolist()),  # x0 no longer the evidence's
                   lambda d: d["bounds"]["cost"].update(R=(-np.eye(1)).tolist())):  # -R block of U_ij breaks
        assert main(["verify", write(tmp_path, _tampered(doc, change))]) == 1
    capsys.readouterr()


def test_a_tampered_sampling_time_or_decay_rate_fails(cost_and_discrete, tmp_path, capsys):
    """T = 0.05 s with sigma = exp(-0.5 * 0.1) means a rate -ln(sigma) / T = 1.0 1/s, not the stated 0.5."""
    _, cert = cost_and_discrete["discrete"]
    doc = json.loads(cert.to_json())
    for change in (lambda d: d["bounds"]["discrete"].update(sampling_time=0.05),
                   lambda d: d.update(decay_rate=0.6),
                   lambda d: d.update(scope=d["scope"].replace("T = 0.1 s", "T = 0.05 s")),
                   lambda d: d["model"]["info"]["discretized"].update(sampling_time=0.2)):
        assert main(["verify", write(tmp_path, _tampered(doc, change))]) == 1
        assert "FAILED" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["cost", "discrete"])
def test_cost_and_discrete_claims_not_proved_fail(cost_and_discrete, name, tmp_path, capsys):
    _, cert = cost_and_discrete[name]
    doc = json.loads(cert.to_json())
    for change in (lambda d: d.update(gain_bound={"requested": 1e-6, "achieved": 1e-6}),
                   lambda d: d.update(output_bound={"output": "x1", "requested": 1e-9, "achieved": 1e-9}),
                   lambda d: d.update(decay_rate=1000.0) if name == "cost" else d.update(
                       region_of_attraction={"level": 1e6, "extents": {"x1": 1e3}})):
        assert main(["verify", write(tmp_path, _tampered(doc, change))]) in (1, 2)
    capsys.readouterr()


def test_a_tampered_discrete_input_bound_or_sigma_fails(tmp_path, capsys):
    """The input bound below max_j sqrt(level K_j P^-1 K_j^T) (the test's own largest |K_j x| on x^T P x <= level)
    and a sigma below a rule's closed-loop spectral radius (no V contracts faster) both fail verify."""
    td = tsf.discretize(two_rules(), 0.1)
    cert = tsf.synthesize(td, input_bound=30.0, x0=[0.5, 0.0]).certificate
    assert cert.verified
    doc = json.loads(cert.to_json())
    assert main(["verify", write(tmp_path, doc, "ok.json")]) == 0
    P, K, x0 = np.array(doc["P"]), np.array(doc["gains"]), np.array([0.5, 0.0])
    level = x0 @ P @ x0
    largest = max(np.sqrt(level * (Kj @ np.linalg.solve(P, Kj.T)).max()) for Kj in K)
    assert largest <= 30.0
    rho = max(np.abs(np.linalg.eigvals(A - B @ Kj)).max() for A, B, Kj in zip(td.As, td.Bs, K))
    for change in (lambda d: d["input_bound"].update(requested=0.9 * largest),
                   lambda d: d["bounds"]["discrete"].update(sigma=0.9 * rho)):
        assert main(["verify", write(tmp_path, _tampered(doc, change))]) == 1
        assert "FAILED" in capsys.readouterr().out


# --- issue 20: every stated number, and the rounding bound of every definiteness row ---------------------
def test_p_row_carries_a_rounding_bound_at_the_smallest_tolerance(certs, tmp_path):
    """P = [[1, a], [a, 1]], a = 1 - 2^-52: its smallest eigenvalue is eps exactly, positive, so a test without
    a rounding term passes it at tolerance 1e-300; forming and equilibrating P may change entries by ~eps,
    which can make it indefinite, so the "P > 0" row must not pass: eps - 32 (2 + 10) eps ||P||_F < 0."""
    eps = np.finfo(float).eps
    a = 1.0 - eps
    P = np.array([[1.0, a], [a, 1.0]])
    assert np.linalg.eigvalsh(P).min() > 0  # (about eps: numpy agrees that it is positive)
    assert eps - 32 * 12 * eps * np.sqrt(2 + 2 * a * a) < 0  # the hand-computed margin with the bound
    doc = json.loads(certs["pdc"][1].to_json())
    doc["P"], doc["tolerance"] = P.tolist(), 1e-300
    row = next(r for r in recheck_file(json.dumps(doc)).rows if r.label == "P > 0")
    assert not row.passed and row.margin < 0


def test_stated_extents_and_achieved_values_must_agree_both_ways(certs, tmp_path, capsys):
    """An extent is what the set reaches: sqrt(c (P^-1)_kk), computed here; 1% more or less fails, as does an
    achieved max |u| = sqrt(c) max ||K_j P^-1/2|| (computed here) moved by 1%."""
    ts, cert = certs["friction"]
    doc = json.loads(cert.to_json())
    Pinv = np.linalg.inv(np.array(doc["P"]))
    for k, name in enumerate(doc["state_names"]):
        assert doc["bounds"]["extents"][name] == pytest.approx(np.sqrt(Pinv[k, k]), rel=1e-12)
        for factor in (1.01, 0.99):
            bad = json.loads(cert.to_json())
            bad["bounds"]["extents"][name] *= factor
            assert main(["verify", write(tmp_path, bad)]) == 1
            assert f"extent |{name}|" in capsys.readouterr().out
    K = np.array(doc["gains"])
    level = 1.0 if doc["evidence"]["x0"] is None and doc["evidence"]["phi"] is None else None
    if level is not None:
        reach = max(np.sqrt(np.linalg.eigvalsh(Kj @ Pinv @ Kj.T).max()) for Kj in K)
        assert doc["input_bound"]["achieved"] == pytest.approx(reach, rel=1e-9)
    for factor in (1.01, 0.99):
        bad = json.loads(cert.to_json())
        bad["input_bound"]["achieved"] *= factor
        assert main(["verify", write(tmp_path, bad)]) == 1
        assert "input bound: achieved" in capsys.readouterr().out


def test_stated_margins_are_claims(certs):
    doc = json.loads(certs["pdc"][1].to_json())
    assert recheck_file(json.dumps(doc)).passed
    bad = json.loads(json.dumps(doc))
    bad["conditions"][1]["margin"] *= 2
    assert not recheck_file(json.dumps(bad)).passed
    bad = json.loads(json.dumps(doc))
    bad["verified_margin"] *= 2
    assert not recheck_file(json.dumps(bad)).passed
    bad = json.loads(json.dumps(doc))
    bad["conditions"].append({"lmi": "U_99", "margin": 1.0})  # a condition no re-check has: not covered, exit 2
    result = recheck_file(json.dumps(bad))
    assert not result.supported and "U_99" in result.message


def test_an_unconditional_file_saying_conditionally_certified_fails(certs):
    doc = json.loads(certs["pdc"][1].to_json())
    doc["status"] = "conditionally certified"  # valid in the schema (a fuzzy-Lyapunov certificate's status)
    result = recheck_file(json.dumps(doc))
    assert not result.passed and "conditionally certified" in result.failing
