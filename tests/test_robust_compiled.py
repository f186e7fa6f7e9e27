"""The robust map's saturated LMIs compiled once per process, and the shipped 20 x 20 robust design file.

The compiled problems (tsfuzzy/certificates/families/saturated/compiled.py) pose the
LMIs of families/saturated/build.py (its parametric form) with the model's numbers as parameters; they
are compared with the problems built per point (a second formulation of the
same LMIs), and what they certify is checked by hand here: the output bound
is sqrt(c P^-1 c^T) of the certified P.
"""

import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.certificates.families.saturated import saturation as sat
from tsfuzzy.certificates.families.saturated.build import build
from tsfuzzy.certificates.families.saturated.compiled import compiled_builds
from tsfuzzy.design import load_design, run_design
from tsfuzzy.exceptions import DesignFileError

DESIGNS = Path(__file__).resolve().parents[1] / "designs"
SERVO = tsf.Servo.seed("lugre")
OPTIONS = dict(setpoint_rate=0.045, velocity_bound="auto")


@pytest.fixture(scope="module")
def gains():
    """The gain of designs/lugre_saturated.toml (the saturated-loop synthesis on the nominal servo)."""
    design = tsf.synthesize(tsf.friction_disturbance_model(SERVO, **OPTIONS), output="x", saturation=100.0)
    assert design.certificate.verified
    return np.asarray(design.gains)


def _model(mass, fs):
    return tsf.friction_disturbance_model(tsf.Servo(tsf.LuGre.seed(Fs=fs), SERVO.motor, mass=mass), **OPTIONS)


def _problem(ts, K):
    prob, *_ = sat._saturated_problem(ts, K, saturation=100.0, gain_bound=None, relaxation="wtg1996", degree=1,
                                      decay_rate=None, output="x", shape=None, x0=None, alphas=None,
                                      solver="CLARABEL", tolerance=1e-9, scale=True)
    return prob


def test_one_compiled_problem_per_structure_its_numbers_set_per_point(gains):
    """Two servos' problems: the same cvxpy problem inside compiled_builds, each with its own numbers."""
    p1, p2 = _problem(_model(1.0, 15.0), gains), _problem(_model(20.0, 40.0), gains)
    assert build(p1, True)["problem"] is not build(p1, True)["problem"]  # outside: built per call, as before
    with compiled_builds():
        b1 = build(p1, True)
        acl1 = b1["problem"].parameters()
        values1 = {id(p): np.array(p.value, copy=True) for p in acl1}
        b2 = build(p2, True)
        assert b2["problem"] is b1["problem"]
        assert build(p1, False)["problem"] is not b1["problem"]  # step 1 is another structure
        changed = [p for p in acl1 if not np.array_equal(values1[id(p)], p.value)]
        assert changed  # the second servo's numbers replaced the first's
    # the closed-loop parameter is A~ - B~ K~ of the point, computed here from the model's own matrices
    d, s = p2["scaling"].state, p2["scaling"].input
    A = p2["A"][0] / d[:, None] * d[None, :]
    B = p2["B"][0] / d[:, None] * s[None, :]
    Kt = gains / s[:, None] * d[None, :]
    assert any(p.shape == A.shape and np.allclose(p.value, A - B @ Kt, rtol=1e-12, atol=0) for p in changed)


def test_compiled_certificate_is_the_per_point_certificate(gains):
    """The nominal servo: certified either way, the same bound; the bound is that of the certified P, by hand.
    (A point that is not certified, the 20 kg load, is compared in tests/test_sweep_executors.py.)"""
    ts = _model(1.0, 15.0)
    per_point = tsf.certify(ts, gains, output="x", saturation=100.0, explain=False)
    with compiled_builds():
        once = tsf.certify(ts, gains, output="x", saturation=100.0, explain=False)
    assert once.verified and per_point.verified
    assert once.bounds["outputs"]["x"] == pytest.approx(per_point.bounds["outputs"]["x"], rel=1e-6)
    P = np.asarray(once.P)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    assert once.bounds["outputs"]["x"] == pytest.approx(np.sqrt(np.linalg.inv(P)[0, 0]), rel=1e-5)
    assert 1.8e-3 < once.bounds["outputs"]["x"] < 2.50e-3  # below the synthesis's own 2.50 mm tube


def test_outside_the_robust_map_nothing_changes(gains):
    """Synthesis and plain certify build per call: compiled_builds is only entered by robust_certification."""
    ts = _model(1.0, 15.0)
    prob = _problem(ts, gains)
    synth = dict(prob, K=None)
    with compiled_builds():
        assert build(synth, True)["problem"] is not build(synth, True)["problem"]  # synthesis: never compiled here


def test_robust_design_file_is_the_recommended_design_with_a_20_by_20_map():
    """designs/lugre_saturated_robust.toml: every table of lugre_saturated.toml unchanged, plus [robustness]."""
    robust = tomllib.loads((DESIGNS / "lugre_saturated_robust.toml").read_text())
    base = tomllib.loads((DESIGNS / "lugre_saturated.toml").read_text())
    assert {k: v for k, v in robust.items() if k not in ("name", "description", "robustness")} == \
        {k: v for k, v in base.items() if k not in ("name", "description")}
    assert robust["robustness"] == {"grid": {"mass": [0.5, 20.0, 20], "Fs": [10.0, 40.0, 20]}, "executor": "dask",
                                    "workers": 2}


def test_robust_design_file_runs_its_map(gains, monkeypatch):
    """The file through the pipeline, its grid cut to 2 x 2 and run serially (the 20 x 20 on Dask is timed by
    hand: benchmarks/sweep_speed.py --robust): each point's verdict is certify's on that point's servo."""
    try:
        spec = load_design(DESIGNS / "lugre_saturated_robust.toml")
    except DesignFileError as exc:  # the optional extra is absent: refused by name
        assert "robustness.executor" in str(exc) and "tsfuzzy[distributed]" in str(exc)
        pytest.skip("dask.distributed is not installed (pip install 'tsfuzzy[distributed]')")
    assert spec.robustness.executor == "dask" and [n for *_, n in spec.robustness.grid] == [20, 20]
    small = replace(spec, robustness=replace(spec.robustness, grid=(("mass", 1.0, 20.0, 2), ("Fs", 15.0, 15.0, 1)),
                                             executor="serial"),
                    validation=replace(spec.validation, setpoints=(0.001,), t_final=0.5, n_points=501))
    result = run_design(small)
    assert result.certificate.verified and np.allclose(result.gains, gains, rtol=1e-6, atol=0)
    rmap = result.robustness
    assert rmap.parameters == ("mass", "Fs") and rmap.verified.shape == (2, 1)
    assert rmap.saturation.tolist() == [100.0]  # the saturated loop's certificate at every point, as designed
    # the nominal servo keeps its certificate (its tube below the synthesis's 2.50 mm); a 20 kg load does not
    # (the point-by-point comparison with certify is in tests/test_sweep_executors.py)
    assert rmap.verified[:, 0].tolist() == [True, False]
    assert 1.8e-3 < rmap.bounds[0, 0] <= result.certificate.bounds["outputs"]["x"] * (1 + 1e-6)


def test_robust_design_file_without_dask_is_refused_by_name(monkeypatch):
    """Without the optional extra the file is refused at load, naming the key and the extra to install."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "distributed" else real(name, *a))
    with pytest.raises(DesignFileError, match=r"robustness\.executor = 'dask' needs dask\.distributed.*"
                                              r"tsfuzzy\[distributed\]"):
        load_design(DESIGNS / "lugre_saturated_robust.toml")


def test_saturated_map_on_two_processes_is_the_serial_map_bit_for_bit(gains):
    """One point per task on 2 processes: each worker compiles at whichever point it gets first, and every
    value (verdict, bound, margin) is still the serial map's, a failing point's margin included."""
    from concurrent.futures import ProcessPoolExecutor

    grid = {"mass": [1.0, 0.5, 20.0], "Fs": [10.0]}
    options = dict(saturation=100.0, explain=False, **OPTIONS)
    serial = tsf.robust_certification(SERVO, gains, grid, **options)
    with ProcessPoolExecutor(2) as pool:
        par = tsf.robust_certification(SERVO, gains, {"mass": grid["mass"][::-1], "Fs": grid["Fs"]}, executor=pool,
                                       chunksize=1, **options)
    assert serial.verified[:, 0].tolist() == [True, True, False]
    assert np.array_equal(par.verified[::-1], serial.verified)
    assert np.array_equal(par.bounds[::-1], serial.bounds, equal_nan=True)
    assert np.array_equal(par.margins[::-1], serial.margins, equal_nan=True)
