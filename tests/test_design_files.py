"""Design files through the command line: exit codes, reports, the schema, bad files."""

import json
import re
import shutil
import subprocess
from pathlib import Path

import jsonschema
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.cli.main import main

DESIGNS = Path(__file__).resolve().parents[1] / "designs"


@pytest.mark.parametrize("name, code", [("lugre_certified", 0), ("lugre_tslqr_seed", 1),
                                        ("stribeck_certified", 0), ("pendulum_pdc", 0)])
def test_design_runs_end_to_end(name, code, tmp_path, capsys):
    assert main(["design", str(DESIGNS / f"{name}.toml"), "--out", str(tmp_path)]) == code
    for f in ("report.md", "report.html", "certificate.json", "validation.png"):
        assert (tmp_path / f).stat().st_size > 0
    doc = json.loads((tmp_path / "certificate.json").read_text())
    jsonschema.validate(doc, tsf.CERTIFICATE_SCHEMA)
    assert doc["verified"] is (code == 0)
    report = (tmp_path / "report.md").read_text()
    out = capsys.readouterr().out
    verdict = [ln for ln in out.splitlines() if "verdict: " in ln]
    assert len(verdict) == 1 and doc["verdict"]["line"] in verdict[0] and doc["verdict"]["exit_status"] == code
    # the command line's verdict line and exit status, in the report's table (not body text)
    assert f"| exit status | {code} (" in report and doc["verdict"]["line"].replace("|", "\\|") in report
    if name == "lugre_tslqr_seed":
        assert "x - z" in report and "no quadratic certificate exists" in report
        assert "x - z" in out and "validation: 4 runs shown, not judged (no certificate)" in verdict[0]
        assert doc["validation"]["verdict"] == "not judged" and doc["validation"]["passed"] is False
    else:
        assert doc["validation"]["passed"] is True and doc["validation"]["verdict"] == "agrees"
        assert doc["validation"]["contradicts"] == 0
        assert verdict[0].startswith("[tsfuzzy] verdict: certified; validation agrees: ")
        assert re.search(r"peak \|u\| [0-9.e+]+ (V \(limit 300 V|N \(limit 1000 N), certified input bound", verdict[0])
        _check_runs_against_the_certificate(doc)


def _floor3(x):
    """Three significant digits rounded down (what the set reaches is never overstated), written by hand."""
    from decimal import ROUND_FLOOR, Decimal

    d = Decimal(float(x))
    return f"{float(d.quantize(Decimal(1).scaleb(d.adjusted() - 2), rounding=ROUND_FLOOR)):#.3g}".rstrip(".")


def _set_clause(doc, units):
    """The verdict line's "certified set" clause, recomputed from the JSON: max |x_i| on x^T P x <= c is
    sqrt(c (P^-1)_ii) (Lagrange), against the half-width of the model's region; extents and shares rounded
    down, the region's half-width to nearest."""
    c = doc["region_of_attraction"]["level"]
    Q = np.linalg.inv(np.array(doc["P"]))
    parts = []
    for i, name in enumerate(doc["state_names"]):
        e, half = np.sqrt(c * Q[i, i]), max(abs(v) for v in doc["region"][name])
        u = units[name]
        parts.append(f"|{name}| <= {_floor3(e)} {u} ({_floor3(100 * e / half)} % of the model's {half:#.3g} {u})")
    return "certified set: " + ", ".join(parts)


def _check_runs_against_the_certificate(doc):
    """Recompute each run's V(x0) and coverage from the JSON's P alone."""
    P = np.array(doc["P"])
    names = doc["state_names"]
    for run in doc["validation"]["runs"]:
        x0 = np.array(run["x0"])[: len(names)]
        if "setpoint" in run:
            x0[0] -= run["setpoint"]
        V0 = float(x0 @ P @ x0)
        assert run["V0"] == pytest.approx(V0, rel=1e-9, abs=1e-12)
        if doc["region_of_attraction"]:
            assert (run["verdict"] == "agrees") == (V0 <= doc["region_of_attraction"]["level"])
        else:
            assert run["verdict"] == "agrees"
        if run["source"] == "on the ellipsoid":
            assert V0 == pytest.approx(0.999, rel=1e-9)
        assert run["max_V_over_envelope"] <= 1 + 1e-3


@pytest.mark.parametrize("name, tube_max", [("lugre_saturated", 3e-3), ("stribeck_saturated", 2e-2)])
def test_saturated_design_keeps_every_run_in_the_tube(name, tube_max, tmp_path, capsys, monkeypatch):
    """Issue 9 item 5: a 100 V amplifier, setpoints ramping at the certified rate; every run inside the tube.

    The tube is recomputed here from the simulations and the JSON alone: r(t) = sign(r) min(rate t, |r|),
    e = x - r(t), V = e^T P e with the JSON's P, |u| against the 100 V the certificate was synthesized for.
    """
    import tsfuzzy.design.pipeline as pipeline

    seen = {}
    real = pipeline.run_design

    def keep(spec, progress=None):
        seen["result"] = real(spec, progress=progress)
        return seen["result"]

    monkeypatch.setattr(pipeline, "run_design", keep)
    assert main(["design", str(DESIGNS / f"{name}.toml"), "--out", str(tmp_path)]) == 0
    verdict = [ln for ln in capsys.readouterr().out.splitlines() if "verdict: " in ln]
    doc = json.loads((tmp_path / "certificate.json").read_text())
    jsonschema.validate(doc, tsf.CERTIFICATE_SCHEMA)
    runs = doc["validation"]["runs"]
    assert len(verdict) == 1 and verdict[0] == "[tsfuzzy] verdict: " + doc["verdict"]["line"]
    assert verdict[0].startswith(f"[tsfuzzy] verdict: certified; validation agrees: {len(runs)} of {len(runs)} runs "
                                 "within the certificate; peak |u| 100 V (limit 100 V, gains.saturation")
    assert doc["verified"] is True and doc["saturation"]["u_max"] == [100.0]
    tube = doc["bounds"]["outputs"]["x"]
    assert 0 < tube < tube_max
    P, level = np.array(doc["P"]), doc["saturation"]["level"]
    sims = seen["result"].runs
    assert len(sims) == len(runs) and all(s is not None for s in sims)
    from_rest = sorted(r["setpoint"] for r in runs if r["source"] == "at rest at 0")
    assert from_rest == [0.001, 0.01, 0.1]
    assert any(r["source"] == "on the region-of-attraction boundary" for r in runs)
    inside = 0
    for run, sim in zip(runs, sims):
        rate, final = run["rate"], run["setpoint"]
        assert rate == 0.045 and sim.t[-1] > abs(final) / rate
        r = np.sign(final) * np.minimum(rate * sim.t, abs(final))
        e = np.column_stack([sim.state("x") - r, sim.state("v"), sim.state("i")])
        V = np.einsum("ti,ij,tj->t", e, P, e)
        assert V[0] == pytest.approx(run["V0"], rel=1e-9, abs=1e-12) and V[0] <= level
        assert run["verdict"] == "agrees"
        env = 1.0 + (V[0] - 1.0) * np.exp(-doc["bounds"]["alpha"] * sim.t)
        assert np.all(V <= env * (1 + 1e-3) + 1e-9)  # the ellipsoid's envelope, from anywhere in the region
        if V[0] <= 1.0:  # inside the invariant ellipsoid: the tube holds at every time, during and after the move
            assert np.max(V) <= 1 + 1e-3
            assert np.max(np.abs(e[:, 0])) <= tube * (1 + 1e-3)
            assert run["tube"] == tube
            inside += 1
        assert np.max(np.abs(sim.u)) <= 100.0 + 1e-9 and run["peak_u"] == pytest.approx(np.max(np.abs(sim.u)))
        assert run["max_abs_error"] == pytest.approx(np.max(np.abs(e[:, 0])), rel=1e-6)
    assert max(r["peak_u"] for r in runs) == pytest.approx(100.0)  # the boundary runs do saturate
    assert inside >= 3  # at least the three moves from rest are judged against the tube


def test_pendulum_saturated_draws_its_region_of_attraction(tmp_path, capsys):
    """Issue 9 item 6: |F| <= 100 N certified; runs from the region of attraction's boundary, the force clipped."""
    assert main(["design", str(DESIGNS / "pendulum_saturated.toml"), "--out", str(tmp_path)]) == 0
    verdict = [ln for ln in capsys.readouterr().out.splitlines() if "verdict: " in ln]
    doc = json.loads((tmp_path / "certificate.json").read_text())
    jsonschema.validate(doc, tsf.CERTIFICATE_SCHEMA)
    runs = doc["validation"]["runs"]
    assert verdict == [f"[tsfuzzy] verdict: certified; validation agrees: {len(runs)} of {len(runs)} runs within the "
                       "certificate; peak |u| 100 N (limit 100 N, gains.saturation (the certified actuator limit)); "
                       + _set_clause(doc, {"theta": "rad", "omega": "rad/s"})]
    assert doc["saturation"]["u_max"] == [100.0] and doc["saturation"]["linear_level"] < doc["saturation"]["level"]
    assert (tmp_path / "phase_plane.png").read_bytes()[:4] == b"\x89PNG"
    assert "![phase_plane.png](phase_plane.png)" in (tmp_path / "report.md").read_text()
    level = doc["region_of_attraction"]["level"]
    P = np.array(doc["P"])
    for run in runs:
        x0 = np.array(run["x0"])
        assert run["source"] == "on the region-of-attraction boundary"
        assert x0 @ P @ x0 == pytest.approx(0.999 * level, rel=1e-9)
        assert run["peak_u"] <= 100.0 + 1e-9
    assert sum(r["saturated_fraction"] > 0 for r in runs) >= 1
    _check_runs_against_the_certificate(doc)


LUGRE_SAT = (DESIGNS / "lugre_saturated.toml").read_text()
LUGRE_SAT_HEAD = LUGRE_SAT[: LUGRE_SAT.index("[validation]")]


def test_an_actuator_below_the_certified_saturation_is_not_covered(tmp_path, capsys):
    f = tmp_path / "low.toml"
    f.write_text(LUGRE_SAT_HEAD + "[validation]\nsetpoints = [0.001]\ninitial_states = [[0.0, 0.0, 0.0, 0.0]]\n"
                                  "t_final = 0.2\nu_max = 20.0\n")
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 0
    run0 = json.loads((tmp_path / "o" / "certificate.json").read_text())["validation"]["runs"][0]
    assert run0["verdict"] == "not covered" and "below the certified saturation" in run0["detail"]
    assert "limit 20 V, validation.u_max" in capsys.readouterr().out


_SAT = LUGRE_SAT_HEAD + "[validation]\nsetpoints = [0.001]\nt_final = 0.5\n"


@pytest.mark.parametrize("text, match", [
    (_SAT.replace("[reference]\nrate = 0.045", "[reference]\nrate = 0.05"),
     "reference.rate = 0.05 m/s is larger than model.setpoint_rate = 0.045 m/s"),
    (_SAT.replace("setpoint_rate = 0.045\n", ""), "reference.rate needs model.setpoint_rate"),
    (_SAT.replace('friction = "lugre"', 'friction = "stribeck"'), "model.velocity_bound applies to plant.friction"),
    (_SAT.replace('velocity_bound = "auto"', 'velocity_bound = "fast"'), "model.velocity_bound must be \"auto\""),
    (_SAT.replace('velocity_bound = "auto"', "velocity_bound = true"), "model.velocity_bound must be a number"),
    (_SAT.replace("saturation = 100.0", "saturation = true"), "gains.saturation must be a number"),
    (_SAT.replace("saturation = 100.0", "saturation = -100.0"), "gains.saturation must be > 0"),
    (_SAT.replace("saturation = 100.0", "saturation = inf"), "gains.saturation must be a finite number"),
    (_SAT.replace("saturation = 100.0", "saturation = 100.0\ngain_bound = 0"), "gains.gain_bound must be > 0"),
    (_SAT.replace("saturation = 100.0", "saturation = 100.0\ninput_bound = 300.0"),
     "gains.input_bound does not apply with gains.saturation"),
    (_SAT.replace("saturation = 100.0", "saturation = 100.0\nscale = 1"), "gains.scale must be true or false"),
    (_SAT.replace("saturation = 100.0", "phi = 0.1"), "gains.phi does not apply with model.velocity_bound"),
    (_SAT.replace("setpoint_rate = 0.045", "setpoint_rate = nan"), "model.setpoint_rate must be a finite number"),
    (_SAT.replace("[reference]\nrate = 0.045", "[reference]\nrate = 0.045\nshape = 1"), "unknown key 'shape' in [reference]"),
    (_SAT.replace("t_final = 0.5", "t_final = 0.01"), "validation.t_final = 0.01 s ends before the largest move"),
    ("[plant]\ntype = 'pendulum'\n[model]\ntype = 'pendulum-sector'\n[gains]\nmethod = 'synthesis'\n"
     "[reference]\nrate = 0.01\n", "reference.rate does not apply to plant.type = 'pendulum'"),
    ("[model]\ntype = 'sector'\nregion = {v = [-1, 1]}\nsetpoint_rate = 0.01\n[gains]\nmethod = 'synthesis'\n",
     "model.setpoint_rate does not apply to model.type = 'sector'"),
    ("[model]\ntype = 'local'\npoints = {v = [-1, 0, 1]}\n[gains]\nmethod = 'rulewise-lqr'\nQ = [1, 1, 1, 1]\n"
     "R = [1]\nsaturation = 10.0\n", "gains.saturation does not apply to gains.method = 'rulewise-lqr'"),
])
def test_bad_saturation_keys_are_refused(text, match, tmp_path, capsys):
    assert_refused(text, match, tmp_path, capsys)


def assert_refused(text, match, tmp_path, capsys):
    """The design file ``text`` exits 2 with one message naming the file and ``match``."""
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 2
    out = capsys.readouterr()
    msg = " ".join((out.out + out.err).split())
    assert "bad.toml" in msg and " ".join(match.split()) in msg, msg


def test_lugre_certified_compares_the_seed_gains(tmp_path):
    main(["design", str(DESIGNS / "lugre_certified.toml"), "--out", str(tmp_path)])
    doc = json.loads((tmp_path / "certificate.json").read_text())
    assert doc["bounds"]["outputs"]["x"] < 1e-3
    comps = doc["comparisons"]
    assert len(comps) == 2 and all(not c["verified"] for c in comps.values())
    # the seed's eq. (16)-(17) has no solution at v = 0 (uncontrollable mode 0 along x - z, found by hand from
    # the rule's A and B): the comparison says so, it is no input error
    seed = comps["seed TS-LQR (rule-wise LQR, Q = I, R = 1e-3)"]
    assert seed["status"] == "not certified"
    assert seed["reasons"][0] == "rule 3 (v=0) has no LQR gain (uncontrollable mode lambda = 0 along x - z)"
    assert all(r["within"] for r in doc["validation"]["runs"])


@pytest.mark.parametrize("text, match", [
    ("[model]\ntype = 'sector'\nregion = {v = [-1, 1]}\n[gains]\nmethod = 'synthesis'\nbogus = 1\n", "bogus"),
    ("[model]\ntype = 'magic'\n[gains]\nmethod = 'synthesis'\n", "model.type must be one of"),
    ("[model]\ntype = 'friction-bounds'\n[gains]\nmethod = 'synthesis'\ninput_bound = 'high'\n",
     "gains.input_bound must be a number"),
    ("[model]\ntype = 'local'\n[gains]\nmethod = 'synthesis'\n", "points"),
    ("[plant]\nfriction_params = {sigma0 = 1e4, bogus = 1}\n[model]\ntype = 'friction-bounds'\n"
     "[gains]\nmethod = 'synthesis'\n", "unknown key 'bogus' in plant.friction_params"),
    ("[plant]\nfriction_params = {Fs = 5.0}\n[model]\ntype = 'friction-bounds'\n[gains]\nmethod = 'synthesis'\n",
     "Fs = 5.0 must be >= the Coulomb force"),
])
def test_bad_design_file_names_file_and_key(text, match, tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 2
    out = capsys.readouterr()
    msg = out.out + out.err
    assert "bad.toml" in msg and match in msg


def test_help_and_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and tsf.__version__ in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["design", "--help"])
    assert "Exit 0 certified" in capsys.readouterr().out


def test_html_report_renders_in_a_headless_browser(tmp_path):
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("chromium is not installed (CI installs it: .ci/run)")
    main(["design", str(DESIGNS / "lugre_certified.toml"), "--out", str(tmp_path)])
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}"]
    url = (tmp_path / "report.html").as_uri()
    n_png = len(list(tmp_path.glob("*.png")))
    assert n_png >= 1
    dom = subprocess.run([browser, *flags, "--virtual-time-budget=5000", "--dump-dom", url],
                         capture_output=True, text=True, timeout=120).stdout
    assert f'data-images-total="{n_png}"' in dom and f'data-images-loaded="{n_png}"' in dom
    shot = tmp_path / "shot.png"
    subprocess.run([browser, *flags, f"--screenshot={shot}", "--window-size=1100,1600", url],
                   capture_output=True, timeout=120)
    assert shot.read_bytes()[:4] == b"\x89PNG" and shot.stat().st_size > 20_000


def test_failed_lqr_is_reported_not_certified(tmp_path):
    """Q = diag(1e4, 1, 1e-2, 1) makes python-control fail on the zero-velocity rule: no gain, no certificate."""
    text = (DESIGNS / "lugre_tslqr_seed.toml").read_text().replace("Q = [1.0, 1.0, 1.0, 1.0]", "Q = [1e4, 1.0, 1e-2, 1.0]")
    f = tmp_path / "failing.toml"
    f.write_text(text)
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 1
    doc = json.loads((tmp_path / "o" / "certificate.json").read_text())
    assert doc["verified"] is False and "no gain" in doc["reasons"][0]


def test_paper_command_writes_figures_and_summary(tmp_path, monkeypatch):
    import tsfuzzy.reports.paper as paper

    one = [r for r in paper.paper_runs() if r.key == "pid_lugre"]
    monkeypatch.setattr(paper, "paper_runs", lambda: tuple(one))
    assert main(["paper", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "pid_lugre.png").read_bytes()[:4] == b"\x89PNG"
    assert "| PID + LuGre |" in (tmp_path / "paper.md").read_text()


PENDULUM = (DESIGNS / "pendulum_pdc.toml").read_text()
PEND_HEAD = PENDULUM[: PENDULUM.index("[validation]")]


@pytest.mark.parametrize("case, text, n_runs", [
    ("no [validation]", PEND_HEAD, 8),
    ("one initial state", PEND_HEAD + "[validation]\ninitial_states = [[0.3, 0.0]]\n", 1),
    ("default t_final = 2 s", PENDULUM.replace("t_final = 10.0\n", ""), 5),
])
def test_pendulum_validation_tells_the_truth(case, text, n_runs, tmp_path, capsys):
    """The three broken cases of issue 9: each now runs, and is judged against the certificate's envelope."""
    f = tmp_path / "p.toml"
    f.write_text(text)
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert f"verdict: certified; validation agrees: {n_runs} of {n_runs} runs within the certificate" in out
    doc = json.loads((tmp_path / "o" / "certificate.json").read_text())
    _check_runs_against_the_certificate(doc)
    if case == "default t_final = 2 s":
        # the final norms are about 1e-3 (the old fixed threshold); the envelope V0 exp(-2 alpha t) holds
        alpha = doc["decay_rate"]
        for run in doc["validation"]["runs"]:
            assert run["V_final"] <= run["V0"] * np.exp(-2 * alpha * 2.0) * (1 + 1e-3)


# --- a user's plant through [plant] factory --------------------------------------------------------------------------
_USER_PLANT = '''
import numpy as np
import tsfuzzy as tsf

def _f(k, k3, c):
    return lambda t, x, u: np.stack([x[..., 1], -k * x[..., 0] - k3 * x[..., 0] ** 3 - c * x[..., 1] + u[..., 0]], -1)

def _lpv(k, k3, c):
    """x'' = -(k + k3 theta) x - c x' + u, theta = x^2 in [0, max x^2] on the region."""
    def bounds(region):
        lo, hi = region["q"]
        return (0.0 if lo <= 0.0 <= hi else min(lo * lo, hi * hi)), max(lo * lo, hi * hi)
    theta = tsf.SchedulingVariable("theta", lambda x: np.asarray(x)[..., 0] ** 2, ("q",), bounds=bounds,
                                   method="analytic", how="x^2 is monotone in |x|")
    A0 = np.array([[0.0, 1.0], [-k, -c]])
    A1 = np.array([[0.0, 0.0], [-k3, 0.0]])
    return tsf.QuasiLPV(A0, np.array([[0.0], [1.0]]), (A1,), (np.zeros((2, 1)),), (theta,), ("q", "w"), ("u",))

class Spring(tsf.NonlinearPlant):
    def __init__(self, k, k3, c):
        super().__init__(_f(k, k3, c), ("q", "w"), ("u",))
        self._form = _lpv(k, k3, c)
    def quasi_lpv(self):
        return self._form

def pair(k=1.0, k3=2.0, c=0.1):
    return tsf.NonlinearPlant(_f(k, k3, c), ("q", "w"), ("u",)), _lpv(k, k3, c)

def plant_only(k=1.0, k3=2.0, c=0.1):
    return Spring(k, k3, c)

def with_model(k=1.0, k3=2.0, c=0.1):
    plant = Spring(k, k3, c)
    return plant, tsf.sector_model(plant.quasi_lpv(), {"q": (-1.0, 1.0), "w": (-2.0, 2.0)})

def not_a_plant():
    return 42

def broken():
    raise RuntimeError("the user's bug")

NOT_CALLABLE = 3
'''

_USER_DESIGN = '''
[plant]
factory = "{factory}"
{extra}
[model]
type = "{model}"
{region}
[gains]
method = "synthesis"
decay_rate = 0.2

[validation]
initial_states = [[0.5, 0.0], [-0.3, 0.4]]
t_final = 3.0
'''


def _user_design(tmp_path, factory, model="sector", extra="[plant.parameters]\nk = 1.0\nk3 = 2.0\nc = 0.1\n"):
    (tmp_path / "user_spring.py").write_text(_USER_PLANT)
    region = 'region = {q = [-1.0, 1.0], w = [-2.0, 2.0]}' if model == "sector" else ""
    f = tmp_path / "spring.toml"
    f.write_text(_USER_DESIGN.format(factory=factory, extra=extra, model=model, region=region))
    return f


@pytest.mark.parametrize("factory, model", [("user_spring:pair", "sector"), ("user_spring:plant_only", "sector"),
                                            ("user_spring:with_model", "factory")])
def test_a_users_plant_runs_through_a_factory(factory, model, tmp_path, capsys):
    """The cubic spring q'' = -k q - k3 q^3 - c q' + u: certified, and its vertices checked here from the JSON.

    The two sector vertices are written here by hand (theta = q^2 in [0, 1] on |q| <= 1): A = [[0, 1],
    [-(k + k3 theta), -c]], B = [0, 1]^T. A PDC certificate with decay rate alpha implies, for each vertex
    with its own gain, (A_i - B K_i)^T P + P (A_i - B K_i) + 2 alpha P < 0: checked with numpy's eigenvalues.
    """
    f = _user_design(tmp_path, factory, model)
    code = main(["design", str(f), "--out", str(tmp_path / "o")])
    out = capsys.readouterr()
    assert code == 0, out.out + out.err
    doc = json.loads((tmp_path / "o" / "certificate.json").read_text())
    assert doc["verified"] is True and doc["validation"]["verdict"] == "agrees"
    assert doc["scope"].startswith("the plant, on the region where the sector model is exact")
    P, K = np.array(doc["P"]), np.array(doc["gains"])
    B = np.array([[0.0], [1.0]])
    labels = [r for r in doc["model"]["labels"]]
    assert labels == ["theta=min", "theta=max"]
    for Ki, theta in zip(K, (0.0, 1.0)):
        A = np.array([[0.0, 1.0], [-(1.0 + 2.0 * theta), -0.1]])
        Acl = A - B @ Ki
        assert np.linalg.eigvalsh(Acl.T @ P + P @ Acl + 2 * 0.2 * P).max() < 0
    assert np.linalg.eigvalsh(P).min() > 0


@pytest.mark.parametrize("factory, extra, match", [
    ("user_spring", "", "plant.factory must be a string \"package.module:function\""),
    ("user_spring:pair:x", "", "plant.factory must be a string"),
    ("no_such_module_zz:make", "", "cannot import 'no_such_module_zz'"),
    ("user_spring:missing", "", "has no attribute 'missing'"),
    ("user_spring:NOT_CALLABLE", "", "is a int, not a function"),
    ("user_spring:not_a_plant", "", "returned int; it must return a tsfuzzy.Plant"),
    ("user_spring:broken", "", "raised RuntimeError: the user's bug"),
    ("user_spring:pair", "[plant.parameters]\nstiffness = 3.0\n", "plant.parameters = {'stiffness': 3.0} do not fit"),
    ("user_spring:pair", "type = 'servo'\n", "plant.factory names a user's plant: it does not apply to plant.type"),
    ("user_spring:pair", "mass = 2.0\n", "plant.mass does not apply to plant.type = 'factory'"),
])
def test_bad_factories_exit_2_naming_the_key(factory, extra, match, tmp_path, capsys):
    f = _user_design(tmp_path, factory, extra=extra)
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 2
    out = capsys.readouterr()
    msg = " ".join((out.out + out.err).split())
    assert "spring.toml" in msg and match in msg, msg


def test_factory_model_type_needs_a_model_from_the_factory(tmp_path, capsys):
    f = _user_design(tmp_path, "user_spring:pair", model="factory")
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "model.type = 'factory' needs plant.factory to return a (plant, TSModel) pair" in capsys.readouterr().err
    g = tmp_path / "g.toml"
    g.write_text("[plant]\ntype = 'factory'\n[model]\ntype = 'sector'\nregion = {q = [-1, 1]}\n"
                 "[gains]\nmethod = 'synthesis'\n")
    assert main(["design", str(g), "--out", str(tmp_path / "o")]) == 2
    assert "plant.factory is required for plant.type = 'factory'" in capsys.readouterr().err
    h = tmp_path / "h.toml"
    h.write_text("[plant]\ntype = 'servo'\n[model]\ntype = 'factory'\n[gains]\nmethod = 'synthesis'\n")
    assert main(["design", str(h), "--out", str(tmp_path / "o")]) == 2
    assert "model.type = 'factory' does not apply to plant.type = 'servo'" in capsys.readouterr().err


def test_the_pipeline_prints_and_writes_nothing(tmp_path, capsys, monkeypatch):
    """run_design returns a result; the report and the printing are the command line's (tsfuzzy.cli.design)."""
    from tsfuzzy.design import load_design, run_design

    monkeypatch.chdir(tmp_path)
    spec = load_design(_user_design(tmp_path, "user_spring:pair"))
    before = set(tmp_path.rglob("*"))
    result = run_design(spec)
    written = {f for f in set(tmp_path.rglob("*")) - before if "__pycache__" not in f.parts}
    assert capsys.readouterr().out == "" and not written
    assert result.exit_status == 0 and result.certificate.verified


# --- issue 10: guaranteed cost and the digital PDC in design files ---------------------------------------------------
def _pendulum_rhs(u_of_x):
    """Tanaka and Wang's pendulum written here (g = 9.8, m = 2, M = 8, l = 0.5), with a running-cost state."""
    g, m, M, l = 9.8, 2.0, 8.0, 0.5
    a = 1.0 / (m + M)

    def rhs(t, y, Q, R):
        th, om = y[0], y[1]
        u = float(u_of_x(y[:2]))
        dom = (g * np.sin(th) - a * m * l * om ** 2 * np.sin(2 * th) / 2 - a * np.cos(th) * u) / \
            (4 * l / 3 - a * m * l * np.cos(th) ** 2)
        return [om, dom, y[:2] @ Q @ y[:2] + R * u * u]
    return rhs


def test_guaranteed_cost_design_bounds_the_simulated_cost(tmp_path, capsys):
    """Issue 10 item 1: the simulated J of the true loop, integrated here with scipy, never exceeds x0^T P x0.

    J = int_0^10 (theta^2 + omega^2 + 0.1 F^2) dt is integrated by solve_ivp (DOP853, rtol 1e-10) on the
    pendulum's equations written in this test, with F = -sum_j h_j(x) K_j x from the JSON's gains (rule-wise
    LQR: control.lqr per rule, computed here). The bound is recomputed from the JSON's P.
    """
    import control
    from scipy.integrate import solve_ivp

    assert main(["design", str(DESIGNS / "pendulum_guaranteed_cost.toml"), "--out", str(tmp_path)]) == 0
    verdict = [ln for ln in capsys.readouterr().out.splitlines() if "verdict: " in ln]
    doc = json.loads((tmp_path / "certificate.json").read_text())
    jsonschema.validate(doc, tsf.CERTIFICATE_SCHEMA)
    assert verdict == ["[tsfuzzy] verdict: " + doc["verdict"]["line"]]
    assert verdict[0].startswith("[tsfuzzy] verdict: certified; validation agrees: 3 of 3 runs within the certificate")
    x0, Q, R = np.array([0.1, 0.0]), np.eye(2), 0.1
    bound = doc["bounds"]["cost"]["bound"]
    assert bound == pytest.approx(x0 @ np.array(doc["P"]) @ x0, rel=1e-9)
    lqr_doc = doc["comparisons"]["rule-wise LQR (guaranteed cost)"]
    rows = {r["gains"]: r for r in doc["validation"]["cost_comparison"]["rows"]}
    assert set(rows) == {"rule-wise LQR", "guaranteed-cost PDC"}
    ts, _ = tsf.pendulum_sector_model(np.radians(60.0), 2.0)
    K_lqr = np.array([control.lqr(A, B, Q, [[R]])[0] for A, B in zip(ts.As, ts.Bs)])
    assert np.allclose(np.array(lqr_doc["gains"]), K_lqr, rtol=1e-6, atol=1e-9)
    for label, K, P in (("guaranteed-cost PDC", np.array(doc["gains"]), np.array(doc["P"])),
                        ("rule-wise LQR", K_lqr, np.array(lqr_doc["P"]) if lqr_doc["verified"] else None)):
        def u_of_x(x, K=K):
            h = ts.memberships(np.asarray(x, dtype=float))
            return -float(np.einsum("j,jmn,n->m", h, K, x)[0])
        sol = solve_ivp(_pendulum_rhs(u_of_x), (0.0, 10.0), [*x0, 0.0], args=(Q, R), method="DOP853",
                        rtol=1e-10, atol=1e-12)
        J = float(sol.y[2, -1])
        row = rows[label]
        assert row["simulated_J"] == pytest.approx(J, rel=1e-3)
        if P is not None:
            assert row["bound"] == pytest.approx(x0 @ P @ x0, rel=1e-9)
            assert J <= x0 @ P @ x0 and row["x0_in_region_of_attraction"] is True
    for run in doc["validation"]["runs"]:
        assert run["verdict"] == "agrees" and run["J"] <= run["cost_bound"] == pytest.approx(run["V0"])
    report = (tmp_path / "report.md").read_text()
    assert "## Guaranteed cost against rule-wise LQR" in report and "| rule-wise LQR | certified |" in report


def test_digital_design_runs_the_sampled_law_on_the_continuous_plant(tmp_path, capsys):
    """Issue 10 item 4: each frozen discrete loop Ad_i - Bd_i K_i has spectral radius below sigma = exp(-alpha T).

    Ad_i, Bd_i are computed here with scipy's expm of [[A_i, B_i], [0, 0]] T from the continuous rules; the
    gains are the JSON's. The runs are the continuous plant under the held law: shown, not judged.
    """
    from scipy.linalg import expm

    assert main(["design", str(DESIGNS / "pendulum_digital.toml"), "--out", str(tmp_path)]) == 0
    verdict = [ln for ln in capsys.readouterr().out.splitlines() if "verdict: " in ln]
    doc = json.loads((tmp_path / "certificate.json").read_text())
    jsonschema.validate(doc, tsf.CERTIFICATE_SCHEMA)
    assert verdict == ["[tsfuzzy] verdict: " + doc["verdict"]["line"]]
    assert verdict[0].startswith("[tsfuzzy] verdict: certified; validation: 3 runs of the continuous plant under the "
                                 "sampled law (T = 0.05 s) shown, not judged")
    assert "discretized TS model" in doc["scope"]
    T, sigma = 0.05, np.exp(-0.5 * 0.05)
    ts, _ = tsf.pendulum_sector_model(np.radians(60.0), 2.0)
    K = np.array(doc["gains"])
    P = np.array(doc["P"])
    for A, B, Ki in zip(ts.As, ts.Bs, K):
        E = expm(np.block([[A, B], [np.zeros((1, 3))]]) * T)
        G = E[:2, :2] - E[:2, 2:] @ Ki
        assert np.max(np.abs(np.linalg.eigvals(G))) < sigma * (1 + 1e-9)
        assert np.linalg.eigvalsh(sigma ** 2 * P - G.T @ P @ G).min() > 0  # the rule's own Lyapunov decrease
    assert doc["validation"]["sample_time"] == T
    for run in doc["validation"]["runs"]:
        assert run["verdict"] == "not covered" and run["final_norm"] < 1e-3
        assert run["max_V_over_envelope_at_samples"] < 1.0


_GC = (DESIGNS / "pendulum_guaranteed_cost.toml").read_text()
_DIG = (DESIGNS / "pendulum_digital.toml").read_text()


@pytest.mark.parametrize("text, match", [
    (_GC.replace("x0 = [0.1, 0.0]\n", ""), "gains.x0 is required for gains.method = 'guaranteed-cost'"),
    (_GC.replace("Q = [1.0, 1.0]\n", ""), "gains.Q and gains.R are required for a guaranteed-cost design"),
    (_GC.replace("R = [0.1]", "R = [0.1]\ndecay_rate = 0.1"), "gains.decay_rate does not apply to gains.method = "
                                                              "'guaranteed-cost'"),
    (_GC.replace("R = [0.1]", "R = [0.1]\nobjective = 'trace'"), "gains.x0 does not apply with gains.objective = "
                                                                 "'trace'"),
    (_GC.replace("R = [0.1]", "R = [0.1]\nobjective = 'best'"), "gains.objective must be one of"),
    (_GC.replace("x0 = [0.1, 0.0]", "x0 = [0.0, 0.0]"), "gains.x0 = [0.0, 0.0] has cost 0"),
    (_GC.replace("x0 = [0.1, 0.0]", "x0 = [0.1, 0.0, 0.0]"), "gains.x0 = [0.1, 0.0, 0.0] needs 2 entries"),
    (_GC.replace("R = [0.1]", "R = [-0.1]"), "cost R must be positive definite"),
    (_GC.replace("omega_max = 2.0", "omega_max = 2.0\ndt = 0.05"),
     "model.dt applies to gains.method = 'synthesis' only"),
    (_DIG.replace('relaxation = "wtg1996"', 'relaxation = "tanaka1998"\nobjective = "x0"'),
     "gains.objective applies to gains.method = 'guaranteed-cost' only"),
    (_DIG.replace("dt = 0.05", "dt = 0"), "model.dt must be > 0"),
    (_DIG.replace("dt = 0.05", "dt = 'fast'"), "model.dt must be a number"),
    (_DIG.replace("dt = 0.05", "dt = 10.0"),
     "validation.t_final = 6 s is shorter than one sampling period"),
    (_DIG.replace('relaxation = "wtg1996"', 'relaxation = "tuan2001"'),
     "gains.relaxation = 'tuan2001' has no discrete-time form"),
    (_DIG.replace("decay_rate = 0.5", "decay_rate = 0.5\nsaturation = 100.0"),
     "gains.saturation does not apply with model.dt"),
    ("[model]\ntype = 'friction-bounds'\ndt = 0.01\n[gains]\nmethod = 'synthesis'\n",
     "model.dt does not apply to model.type = 'friction-bounds'"),
    ("[model]\ntype = 'friction-bounds'\n[gains]\nmethod = 'guaranteed-cost'\nQ = [1, 1, 1]\nR = [1]\n"
     "x0 = [0.001, 0, 0]\n", "gains.method = 'guaranteed-cost' does not apply to model.type = 'friction-bounds'"),
])
def test_bad_cost_and_sampling_keys_are_refused(text, match, tmp_path, capsys):
    assert_refused(text, match, tmp_path, capsys)


_HINF = (DESIGNS / "lugre_certified.toml").read_text().replace("input_bound = 300.0", 'hinf = {C = "x"}').replace(
    'output = "x"\n', "").replace("setpoints = [0.001, 0.003, 0.01, 0.03, 0.1]", "setpoints = [0.001, 0.01]")


def test_hinf_design_is_never_below_the_frozen_loops_norm(tmp_path, capsys):
    """Issue 10 item 2: designs/lugre_hinf.toml, gains.hinf on the bounded-friction model (w: the bristle force, E).

    Each frozen loop (A_i - B_i K, E_i, z = (C - D K) x with the file's C and D) has an H-infinity norm, bounded
    below here by a frequency sweep of the largest singular value of (C - D K)(j w I - A_cl)^-1 E_i (numpy); the
    certified gamma can never be below it. The u weight keeps the gains buildable: peak |u| < 100 V in the runs.
    """
    from tsfuzzy.design import MODELS, PLANTS, load_design

    f = DESIGNS / "lugre_hinf.toml"
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 0
    verdict = [ln for ln in capsys.readouterr().out.splitlines() if "verdict: " in ln]
    assert verdict[0].startswith("[tsfuzzy] verdict: certified; validation: 4 runs shown, not judged (an L2-gain")
    doc = json.loads((tmp_path / "o" / "certificate.json").read_text())
    jsonschema.validate(doc, tsf.CERTIFICATE_SCHEMA)
    gamma, K = doc["bounds"]["l2_gain"], np.array(doc["gains"]).reshape(1, 3)
    spec = load_design(f)
    ts = MODELS[spec.model.type].build(spec, PLANTS[spec.plant.type].build(spec))
    C, D = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]), np.array([[0.0], [0.001]])
    Es = ts.E if np.ndim(ts.E) == 3 else [ts.E] * ts.n_rules
    peaks = []
    for A, B, E in zip(ts.As, ts.Bs, Es):
        Acl = A - B @ K
        assert np.linalg.eigvals(Acl).real.max() < 0
        w = np.logspace(-3, 7, 3001)
        G = [np.linalg.norm((C - D @ K) @ np.linalg.solve(1j * wk * np.eye(3) - Acl, E), 2) for wk in w]
        peaks.append(max(G))
    assert gamma >= max(peaks) * (1 - 1e-6)
    assert all(r["verdict"] == "not covered" for r in doc["validation"]["runs"])
    assert max(r["peak_u"] for r in doc["validation"]["runs"]) < 100.0


@pytest.mark.parametrize("text, match", [
    (_HINF.replace('hinf = {C = "x"}', 'hinf = {D = [[1.0]]}'), "gains.hinf needs C"),
    (_HINF.replace('hinf = {C = "x"}', 'hinf = {C = "x", E = 1}'), "gains.hinf has unknown key 'E'"),
    (_HINF.replace('hinf = {C = "x"}', 'hinf = {C = [[1, "a", 0]]}'), "gains.hinf C must be a list of rows"),
    (_HINF.replace('hinf = {C = "x"}', 'hinf = "x"'), "gains.hinf must be a table"),
    (_HINF.replace('hinf = {C = "x"}', 'hinf = {C = "x"}\ninput_bound = 300.0'),
     "gains.input_bound does not apply with gains.hinf"),
    (PENDULUM.replace("phi = 0.4", 'phi = 0.4\nhinf = {C = "theta"}'), "gains.hinf needs a model with a disturbance"),
])
def test_bad_hinf_keys_are_refused(text, match, tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 2
    out = capsys.readouterr()
    msg = " ".join((out.out + out.err).split())
    assert "bad.toml" in msg and match in msg, msg


def test_every_shipped_design_file_is_run_by_a_test():
    """Each designs/*.toml is named by some test module (so each shipped design runs in the suite)."""
    here = Path(__file__).resolve().parent
    text = "\n".join(p.read_text() for p in here.glob("test_*.py"))
    missing = [p.name for p in sorted(DESIGNS.glob("*.toml")) if p.stem not in text]
    assert not missing, f"design files no test runs: {missing}"


def test_a_local_model_certificate_covers_no_plant_run(tmp_path, capsys):
    """A certified synthesis on the pendulum's two local rules holds for the TS model only: every run is
    "not covered" (this crashed with an internal error before: the claim had no state indices)."""
    text = PENDULUM.replace('type = "pendulum-sector"\ntheta_max_deg = 60.0\nomega_max = 2.0',
                            'type = "pendulum-local"').replace("input_bound = 1000.0\nphi = 0.4\n", "")
    assert 'type = "pendulum-local"' in text and "phi" not in text.split("[gains]")[1].split("[")[0]
    f = tmp_path / "local.toml"
    f.write_text(text)
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 0
    doc = json.loads((tmp_path / "o" / "certificate.json").read_text())
    assert doc["verified"] is True and doc["validation"]["verdict"] == "no run covered"
    assert all(r["verdict"] == "not covered" for r in doc["validation"]["runs"])
