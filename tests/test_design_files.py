"""Design files through the command line: exit codes, reports, the schema, bad files."""

import json
import shutil
import subprocess
from pathlib import Path

import jsonschema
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
    if name == "lugre_tslqr_seed":
        assert "x - z" in report and "no quadratic certificate exists" in report
        assert "x - z" in capsys.readouterr().out
    else:
        assert doc["validation"]["passed"] is True


def test_lugre_certified_compares_the_seed_gains(tmp_path):
    main(["design", str(DESIGNS / "lugre_certified.toml"), "--out", str(tmp_path)])
    doc = json.loads((tmp_path / "certificate.json").read_text())
    assert doc["bounds"]["outputs"]["x"] < 1e-3
    comps = doc["comparisons"]
    assert len(comps) == 2 and all(not c["verified"] for c in comps.values())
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
