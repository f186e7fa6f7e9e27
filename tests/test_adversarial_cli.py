"""Red-team tests of the ``tsfuzzy design`` command: broken, odd and hostile inputs.

Every bad input must exit 2 with ONE line on stderr that names the file and
the key (or argument); valid-but-unusual inputs get the right 0/1 status; an
internal error exits 3 with one line and the traceback in OUT/error.log; and
nothing unstable is ever reported as agreeing with a certificate.
"""

import contextlib
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tsfuzzy.cli.main import main

DESIGNS = Path(__file__).resolve().parents[1] / "designs"
PENDULUM = (DESIGNS / "pendulum_pdc.toml").read_text()
STRIBECK = (DESIGNS / "stribeck_certified.toml").read_text()
LUGRE = (DESIGNS / "lugre_certified.toml").read_text()
TSLQR = (DESIGNS / "lugre_tslqr_seed.toml").read_text()
PEND_HEAD = PENDULUM[:PENDULUM.index("[validation]")]


def _sub(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


def run(tmp_path, text, name="bad.toml", out="o"):
    """The command in this process (fast): (exit status, stdout, stderr)."""
    f = tmp_path / name
    f.write_text(text)
    o, e = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
        code = main(["design", str(f), "--out", str(tmp_path / out)])
    return code, o.getvalue(), e.getvalue()


def run_cli(argv):
    """The real command in a subprocess: (exit status, stdout, stderr)."""
    p = subprocess.run([sys.executable, "-m", "tsfuzzy.cli.main", *argv], capture_output=True, text=True,
                       timeout=600)
    return p.returncode, p.stdout, p.stderr


def one_line(err):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


BAD = [
    ("toml syntax", 'name = "x"\n[model\ntype = 1\n', r"bad\.toml: not valid TOML: .*line 2"),
    ("unknown key", _sub(PENDULUM, "phi = 0.4", "phi = 0.4\nfoo = 3"), r"unknown key 'foo' in \[gains\]"),
    ("unknown table", PENDULUM + "\n[extra]\nx = 1\n", r"unknown key 'extra' in the top level"),
    ("string for a number", _sub(PENDULUM, "input_bound = 1000.0", 'input_bound = "1000"'),
     r"gains\.input_bound must be a number, got '1000'"),
    ("bool for a number", _sub(PENDULUM, "input_bound = 1000.0", "input_bound = true"),
     r"gains\.input_bound must be a number, got True"),
    ("bool in a list", _sub(TSLQR, "Q = [1.0, 1.0, 1.0, 1.0]", "Q = [1.0, true, 1.0, 1.0]"),
     r"gains\.Q must hold numbers, got True"),
    ("bool for t_final", _sub(PENDULUM, "t_final = 10.0", "t_final = true"), r"validation\.t_final must be a number"),
    ("float degree", _sub(TSLQR, 'relaxation = "wtg1996"', 'relaxation = "polya"\ndegree = 1.5'),
     r"certificate\.degree must be an integer, got 1\.5"),
    ("huge t_final", _sub(PENDULUM, "t_final = 10.0", "t_final = 1e9"),
     r"validation\.t_final = 1e\+09 s is longer than"),
    ("inf t_final", _sub(PENDULUM, "t_final = 10.0", "t_final = inf"), r"validation\.t_final must be a finite"),
    ("negative step", _sub(STRIBECK, "step = 1e-4", "step = -1e-4"), r"validation\.step must be > 0, got -0\.0001"),
    ("step > t_final", _sub(STRIBECK, "step = 1e-4", "step = 2.0"), r"validation\.step = 2 s is longer than"),
    ("step for lsoda", _sub(PENDULUM, 'method = "lsoda"', 'method = "lsoda"\nstep = 0.01'),
     r"validation\.step applies to method = 'rk4' only"),
    ("the rk4 step by its old name", _sub(STRIBECK, "step = 1e-4", "dt = 1e-4"),
     r"validation\.dt is validation\.step \(the rk4 step; dt is the sampling period, model\.dt\) now"),
    ("the sampling period by its old name", _sub(PENDULUM, "[gains]", "sampling_time = 0.05\n\n[gains]"),
     r"model\.sampling_time is model\.dt \(the sampling period, named as in python-control\) now"),
    ("too many rk4 steps", _sub(_sub(STRIBECK, "step = 1e-4", "step = 1e-9"), "t_final = 1.0", "t_final = 10.0"),
     r"rk4 steps; at most"),
    ("polya degree -1 in gains", _sub(PENDULUM, 'relaxation = "wtg1996"\ndecay', 'relaxation = "polya"\ndegree = -1\ndecay'),
     r"gains\.degree must be an integer in \[0, 100\], got -1"),
    ("polya degree -1 in certificate", PEND_HEAD.replace('[certificate]\nrelaxation = "wtg1996"\n',
                                                          '[certificate]\nrelaxation = "polya"\ndegree = -1\n'),
     r"certificate\.degree must be an integer in \[0, 100\], got -1"),
    ("huge polya degree", _sub(PENDULUM, 'relaxation = "wtg1996"\ndecay', 'relaxation = "polya"\ndegree = 1000\ndecay'),
     r"gains\.degree must be an integer in \[0, 100\], got 1000"),
    ("one output point", _sub(PENDULUM, "n_points = 501", "n_points = 1"), r"validation\.n_points must be an integer >= 2"),
    ("NaN initial state", _sub(PENDULUM, "[[0.3, 0.0],", "[[nan, 0.0],"), r"validation\.initial_states must hold"),
    ("certificate relaxation of a synthesis", PEND_HEAD.replace('[certificate]\nrelaxation = "wtg1996"\n',
                                                                 '[certificate]\nrelaxation = "tuan2001"\n'),
     r"certificate\.relaxation = 'tuan2001' does not apply to a synthesis design"),
    ("certificate decay rate of a synthesis", PEND_HEAD.replace('[certificate]\nrelaxation = "wtg1996"\n',
                                                                 '[certificate]\ndecay_rate = 0.5\n'),
     r"certificate\.decay_rate = 0\.5 does not apply to a synthesis design"),
    ("degree without polya", _sub(PENDULUM, "phi = 0.4", "phi = 0.4\ndegree = 2"),
     r"gains\.degree applies to relaxation 'polya' only"),
    ("decay rate on a disturbance model", _sub(LUGRE, "input_bound = 300.0", "input_bound = 300.0\ndecay_rate = 0.5"),
     r"gains\.decay_rate does not apply to model\.type = 'friction-bounds'"),
    ("Q of a synthesis", _sub(PENDULUM, "phi = 0.4", "phi = 0.4\nQ = [1.0, 1.0]"),
     r"gains\.Q does not apply to gains\.method = 'synthesis'"),
    ("input bound of rule-wise LQR", _sub(TSLQR, "R = [1e-3]", "R = [1e-3]\ninput_bound = 10.0"),
     r"gains\.input_bound does not apply to gains\.method = 'rulewise-lqr'"),
    ("setpoints on the pendulum", _sub(PENDULUM, "t_final = 10.0", "t_final = 10.0\nsetpoints = [0.1]"),
     r"validation\.setpoints does not apply to the pendulum"),
    ("servo model on the pendulum", _sub(PENDULUM, 'type = "pendulum-sector"', 'type = "friction-bounds"'),
     r"model\.type = 'friction-bounds' does not apply to plant\.type = 'pendulum'"),
    ("short initial state", re.sub(r"initial_states = .*", "initial_states = [[0.3], [0.2]]", PENDULUM),
     r"validation\.initial_states\[0\] = \[0\.3\] needs 2 entries \(theta, omega\)"),
    ("ragged initial states", _sub(PENDULUM, "[0.3, 0.0],", "[0.3, 0.0, 1.0],"),
     r"validation\.initial_states rows must have equal lengths"),
    ("gains.x0 of the wrong length", _sub(PENDULUM, "phi = 0.4", "x0 = [0.1, 0.2, 0.3]"),
     r"gains\.x0 = \[0\.1, 0\.2, 0\.3\] needs 2 entries"),
    ("bad u_max", _sub(PENDULUM, "t_final = 10.0", "t_final = 10.0\nu_max = -5.0"), r"validation\.u_max must be > 0"),
    ("output on a stability design", PEND_HEAD.replace('[certificate]\nrelaxation = "wtg1996"\n',
                                                        '[certificate]\noutput = "theta"\n'),
     r"certificate\.output applies to model\.type = 'friction-bounds' only"),
]


@pytest.mark.parametrize("label, text, match", BAD, ids=[b[0] for b in BAD])
def test_bad_design_file_exits_2_with_one_line_naming_it(label, text, match, tmp_path):
    code, out, err = run(tmp_path, text)
    line = one_line(err)
    assert code == 2, (out, err)
    assert line.startswith("tsfuzzy: error: ") and "bad.toml" in line
    assert re.search(match, line), line
    assert "certified" not in out and not (tmp_path / "o" / "report.md").exists()


def test_missing_file_and_nonexistent_design_name(tmp_path):
    code, _, err = run_cli(["design", str(tmp_path / "nope.toml")])
    assert code == 2 and re.search(r"nope\.toml: no such design file", one_line(err))
    code, _, err = run_cli(["design", "no_such_design"])  # a name, not a file, and no shipped design's
    assert code == 2 and "no_such_design: no such design file, and not the name of a shipped design" in one_line(err)
    assert "lugre_certified" in one_line(err)  # the shipped names are listed
    code, _, err = run_cli(["design", str(tmp_path)])
    assert code == 2 and "is a directory" in one_line(err)


def test_unwritable_output_directory(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    code, out, err = run_cli(["design", str(DESIGNS / "pendulum_pdc.toml"), "--out", str(blocker / "sub")])
    assert code == 2 and re.search(r"cannot write the output directory .*a_file/sub", one_line(err))
    assert "model:" not in out  # refused before any work


def test_usage_errors_are_one_line():
    for argv in (["design"], ["bogus"], ["design", "x.toml", "--nope"]):
        code, _, err = run_cli(argv)
        assert code == 2 and one_line(err).startswith("tsfuzzy: error: ")


def test_the_real_command_exits_2_with_one_line(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(_sub(PENDULUM, "t_final = 10.0", "t_final = true"))
    code, out, err = run_cli(["design", str(f), "--out", str(tmp_path / "o")])
    assert code == 2 and "validation.t_final must be a number, got True" in one_line(err) and out == ""


def test_binary_file_is_bad_input(tmp_path):
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00name")
    code, _, err = run_cli(["design", str(f)])
    assert code == 2 and "bin.toml" in one_line(err)


def _json(tmp_path, out="o"):
    return json.loads((tmp_path / out / "certificate.json").read_text())


def test_zero_initial_states_take_the_region_of_attraction_boundary(tmp_path):
    code, out, err = run(tmp_path, _sub(PENDULUM, "initial_states = [[0.3, 0.0], [-0.2, 0.3], [0.25, -0.25], "
                                        "[0.0, 0.4], [0.28, 0.28]]", "initial_states = []"))
    assert code == 0, err
    doc = _json(tmp_path)
    P, level = np.array(doc["P"]), doc["region_of_attraction"]["level"]
    runs = doc["validation"]["runs"]
    assert len(runs) == 8 and all(r["source"] == "on the region-of-attraction boundary" for r in runs)
    for r in runs:
        x0 = np.array(r["x0"])
        assert x0 @ P @ x0 == pytest.approx(0.999 * level, rel=1e-9)
        assert r["verdict"] == "agrees"
    assert "validation agrees: 8 of 8 runs" in out


def test_one_initial_state(tmp_path):
    code, out, _ = run(tmp_path, PEND_HEAD + "[validation]\ninitial_states = [[0.3, 0.0]]\n")
    assert code == 0
    runs = _json(tmp_path)["validation"]["runs"]
    assert len(runs) == 1 and runs[0]["x0"] == [0.3, 0.0] and runs[0]["verdict"] == "agrees"


def test_many_initial_states_some_outside_the_region_of_attraction(tmp_path):
    """A run from 80 degrees is outside the certificate: reported as not covered, never as agreeing."""
    text = PEND_HEAD + "[validation]\ninitial_states = [[0.3, 0.0], [1.4, 0.0], [0.0, 0.2]]\nt_final = 5.0\n"
    code, out, _ = run(tmp_path, text)
    doc = _json(tmp_path)
    runs = doc["validation"]["runs"]
    assert [r["verdict"] for r in runs] == ["agrees", "not covered", "agrees"]
    assert "outside the region-of-attraction estimate" in runs[1]["detail"]
    assert code == 0 and "2 of 3 runs within the certificate, 1 not covered" in out


def test_saturating_actuator_is_not_covered(tmp_path):
    text = PEND_HEAD + "[validation]\ninitial_states = [[0.3, 0.0]]\nu_max = 20.0\n"
    code, out, _ = run(tmp_path, text)
    run0 = _json(tmp_path)["validation"]["runs"][0]
    assert run0["peak_u"] == pytest.approx(20.0) and run0["saturated_fraction"] > 0
    assert run0["verdict"] == "not covered" and "saturated" in run0["detail"]
    assert "limit 20 N, validation.u_max" in out


def test_local_model_certificate_covers_no_plant_run(tmp_path):
    text = _sub(_sub(PEND_HEAD, 'type = "pendulum-sector"\ntheta_max_deg = 60.0\nomega_max = 2.0',
                     'type = "pendulum-local"'), "decay_rate = 0.1\n", "")
    code, out, err = run(tmp_path, text + "[validation]\ninitial_states = [[0.3, 0.0]]\n")
    doc = _json(tmp_path)
    if doc["verified"]:
        assert code == 0 and doc["validation"]["verdict"] == "no run covered"
        assert "none of the 1 runs starts where the certificate applies" in out
    else:
        assert code == 1
    assert doc["validation"]["runs"][0]["verdict"] != "agrees"


def test_internal_error_exits_3_with_a_log(tmp_path, monkeypatch, capsys):
    import tsfuzzy.design.pipeline as pipeline

    def boom(*a, **k):
        raise RuntimeError("simulated bug\nsecond line")

    monkeypatch.setattr(pipeline, "run_validation", boom)
    f = tmp_path / "p.toml"
    f.write_text(PEND_HEAD + "[validation]\ninitial_states = [[0.3, 0.0]]\n")
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 3
    line = one_line(capsys.readouterr().err)
    assert "internal error: RuntimeError: simulated bug second line" in line and "error.log" in line
    assert "Traceback" in (tmp_path / "o" / "error.log").read_text()


def test_a_contradicting_run_exits_1_and_is_named(tmp_path, monkeypatch, capsys):
    """Claim a decay rate 20 times the certified one: the runs must contradict it, and exit 1 says so."""
    import dataclasses

    import tsfuzzy.design.validation as validation

    real = validation.claim_of
    monkeypatch.setattr(validation, "claim_of",
                        lambda *a: dataclasses.replace(real(*a), alpha=20 * real(*a).alpha))
    f = tmp_path / "p.toml"
    f.write_text(PEND_HEAD + "[validation]\ninitial_states = [[0.3, 0.0], [0.0, 0.2]]\n")
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 1
    out = capsys.readouterr().out
    assert "verdict: certified; validation CONTRADICTS the certificate in run(s) 1 of 2: V = " in out
    doc = _json(tmp_path)
    assert doc["verified"] is True and doc["validation"]["verdict"] == "contradicts"
    assert doc["verdict"] == {"certificate": "certified", "certified": True, "conditional": False,
                              "validation": "contradicts",
                              "line": doc["verdict"]["line"], "exit_status": 1}
    assert "exceeds the certified envelope" in doc["validation"]["runs"][0]["detail"]
