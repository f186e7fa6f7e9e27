"""Issue 20, items 3 and 4: errors that escaped or hung, and bad inputs that got raw errors or none.

Each case asserts the library's own exception and a key phrase of its sentence, or (for a solver crash) the
"solver error" certificate. The numbers checked against come from the inputs themselves (a region of 60 degrees
is 1.0472 rad, LuGre needs Fc <= Fs, exp(a T) of a positive eigenvalue a overflows past T = 709 / a), not from
the code's own output.
"""

import contextlib
import io
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.lmi.solvers import guarded_call

DESIGNS = Path(__file__).resolve().parents[1] / "designs"


class PanicException(BaseException):
    """What pyo3 raises for a Rust panic (pyo3_runtime.PanicException derives from BaseException)."""


def _two_rule_model():
    A = np.array([[[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [1.0, -1.0]]])
    B = np.array([[0.0], [1.0]])

    def h(x):
        x = np.asarray(x, dtype=float)
        w = np.clip((x[..., 0] + 1) / 2, 0, 1)
        return np.stack([w, 1 - w], axis=-1)

    ts = tsf.TSModel.from_matrices(A, [B, B], h, region={"x1": (-1, 1), "x2": (-1, 1)})
    return ts, np.array([[[1.0, 2.0]], [[3.0, 2.0]]])


def _three_rule_model(seed):
    """The issue's family: a random 2-state, 3-rule PDC model with triangular memberships on x1."""
    def h(x):
        s = np.clip(np.asarray(x, dtype=float)[..., 0], -1, 1)
        w0, w2 = np.clip(-s, 0, 1), np.clip(s, 0, 1)
        return np.stack([w0, 1 - w0 - w2, w2], axis=-1)

    rng = np.random.default_rng(seed)
    A, B = rng.normal(size=(3, 2, 2)), rng.normal(size=(3, 2, 1))
    ts = tsf.TSModel.from_matrices(A, B, h, region={"x1": (-1, 1), "x2": (-1, 1)})
    return ts, 3 * rng.normal(size=(3, 1, 2))


def run(tmp_path, text):
    """``tsfuzzy design`` in this process: (exit status, stderr, seconds)."""
    f = tmp_path / "bad.toml"
    f.write_text(text)
    o, e = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
        code = main(["design", str(f), "--out", str(tmp_path / "o")])
    return code, e.getvalue(), time.perf_counter() - t0


def _sub(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


# --- item 3: a solver panic -------------------------------------------------------------------------------------

def test_a_real_clarabel_panic_does_not_escape_certify():
    """Seed 0 of the issue's family made Clarabel 0.11 panic in a centering step (index out of bounds in its
    constructor); whatever the installed Clarabel does, certify returns a certificate and raises nothing."""
    ts, K = _three_rule_model(0)
    cert = tsf.certify(ts, K, saturation=1.72)
    assert isinstance(cert, tsf.Certificate)
    assert cert.status in ("certified", "not certified", "solver inaccurate", "solver error")


@pytest.mark.parametrize("options", [{}, {"backend": "cvxpy"}, {"decay_rate": "max"}, {"saturation": 1.72}],
                         ids=["direct", "cvxpy", "decay-max", "saturated"])
def test_a_solver_panic_is_a_solver_error_certificate(options, monkeypatch):
    import clarabel

    def panic(*args, **kwargs):
        raise PanicException("index out of bounds: the len is 91 but the index is 18446744073709551615")

    monkeypatch.setattr(clarabel, "DefaultSolver", panic)  # both the direct backend and cvxpy's call it
    ts, K = _two_rule_model()
    cert = tsf.certify(ts, K, **options)
    assert not cert.verified
    assert cert.status == "solver error"
    assert "PanicException" in cert.reasons[0] and "index out of bounds" in cert.reasons[0]


def test_a_synthesis_whose_solver_panics_is_a_solver_error(monkeypatch):
    import clarabel

    monkeypatch.setattr(clarabel, "DefaultSolver", lambda *a, **k: (_ for _ in ()).throw(PanicException("boom")))
    design = tsf.synthesize(_two_rule_model()[0])
    assert design.certificate.status == "solver error" and "crashed" in design.certificate.reasons[0]


@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit])
def test_interruptions_pass_through_the_solver_guard(exc, monkeypatch):
    import clarabel

    def stop(*args, **kwargs):
        raise exc()

    monkeypatch.setattr(clarabel, "DefaultSolver", stop)
    with pytest.raises(exc):
        tsf.certify(*_two_rule_model())


def test_the_guard_reports_a_crash_and_passes_ordinary_errors():
    def crash():
        raise PanicException("assertion failed")

    assert guarded_call(lambda: 3) == (3, None)
    result, why = guarded_call(crash)
    assert result is None and "PanicException: assertion failed" in why
    with pytest.raises(ZeroDivisionError):  # a bug is not a solver failure
        guarded_call(lambda: 1 / 0)


# --- item 3: design files checked whole before any solve ---------------------------------------------------------

GC = (DESIGNS / "pendulum_guaranteed_cost.toml").read_text()
ROBUST = (DESIGNS / "lugre_saturated_robust.toml").read_text()


def test_guaranteed_cost_x0_outside_the_region_is_refused_before_the_solve(tmp_path):
    """theta_max_deg = 60: the region is |theta| <= pi/3 = 1.0472 rad; x0 = 1.5 rad lies outside (this ran more
    than 15 minutes: rule-wise LQR's simulation from there is stiff for lsoda)."""
    code, err, seconds = run(tmp_path, _sub(GC, "x0 = [0.1, 0.0]", "x0 = [1.5, 0.0]"))
    assert code == 2, err
    assert "bad.toml: gains.x0 = [1.5, 0.0] lies outside the model's region" in err
    assert "theta = 1.5 is not in [-1.0472, 1.0472]" in err
    assert "certificate:" not in err  # refused before the synthesis
    assert seconds < 60


def test_synthesis_x0_outside_the_region_is_refused_before_the_solve(tmp_path):
    """pendulum_pdc's input bound on an ellipsoid through x0: theta = 1.5 rad lies outside |theta| <= 60 deg."""
    text = (DESIGNS / "pendulum_pdc.toml").read_text()
    code, err, _ = run(tmp_path, _sub(text, "phi = 0.4", "x0 = [1.5, 0.0]"))
    assert code == 2, err
    assert "gains.x0 = [1.5, 0.0] lies outside the model's region" in err and "certificate:" not in err


def test_n_points_beyond_memory_is_refused_by_name(tmp_path):
    code, err, seconds = run(tmp_path, _sub(GC, "n_points = 2001", "n_points = 1000000000"))
    assert code == 2 and seconds < 30, err
    assert "validation.n_points = 1000000000" in err and "memory" in err and "model:" not in err


def test_simulate_refuses_output_arrays_that_do_not_fit():
    with pytest.raises(tsf.ParameterError, match=r"n_points = 1000000000 output points .* memory"):
        tsf.simulate(tsf.Servo.seed("lugre"), tsf.PID(2000.0, 0.5, 0.05), 1.0, reference=0.01,
                     n_points=1_000_000_000)


def test_a_robust_grid_point_with_fc_above_fs_is_refused_up_front(tmp_path):
    """LuGre needs Fc <= Fs; the grid Fc in {5, 10, 15, 20} x Fs in {10, 20, 30, 40} holds (15, 10)."""
    text = _sub(ROBUST, "grid = {mass = [0.5, 20.0, 20], Fs = [10.0, 40.0, 20]}",
                "grid = {Fc = [5.0, 20.0, 4], Fs = [10.0, 40.0, 4]}")
    code, err, seconds = run(tmp_path, _sub(text, 'executor = "dask"', 'executor = "processes"'))
    assert code == 2 and seconds < 30, err
    assert "robustness.grid has a point the lugre servo refuses: the grid point (Fc = 15, Fs = 10) gives no servo" in err
    assert "model:" not in err and "Traceback" not in err


def test_a_robust_grid_of_too_many_points_is_refused(tmp_path):
    text = _sub(ROBUST, "grid = {mass = [0.5, 20.0, 20], Fs = [10.0, 40.0, 20]}",
                "grid = {mass = [0.5, 20.0, 200], Fs = [20.0, 40.0, 200], sigma2 = [1.0, 2.0, 2]}")
    code, err, _ = run(tmp_path, _sub(text, 'executor = "dask"', 'executor = "processes"'))
    assert code == 2 and "200 x 200 x 2 = 80000 points" in err, err


def test_a_huge_saturation_in_a_design_file_is_refused_by_name(tmp_path):
    text = (DESIGNS / "pendulum_saturated.toml").read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("saturation = "))
    code, err, _ = run(tmp_path, _sub(text, line, "saturation = 1e300"))
    assert code == 2 and "gains.saturation = 1e+300 is larger than" in err, err


# --- item 4: bad inputs ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("value, phrase", [(1e300, r"is larger than 1e\+100"), ([[100]], "is a nested list"),
                                            ([[100.0, 1.0]], "is a nested list")])
def test_bad_saturations_are_refused_with_a_sentence(value, phrase):
    ts, K = _two_rule_model()
    with pytest.raises(tsf.ParameterError, match=phrase):
        tsf.certify(ts, K, saturation=value)
    with pytest.raises(tsf.ParameterError, match=phrase):
        tsf.synthesize(ts, saturation=value)


@pytest.mark.parametrize("shape", [[0.0, 0.0], [1e-300, 0.0]])
def test_a_zero_shape_direction_is_refused(shape):
    ts, K = _two_rule_model()
    with pytest.raises(tsf.ParameterError, match="zero direction"):
        tsf.certify(ts, K, saturation=10.0, shape=shape)


def test_discretize_with_an_overflowing_period_says_the_period_is_too_long():
    """x' = x: exp(T) overflows the largest float (1.8e308) once T > 709.8."""
    ts = tsf.TSModel.from_matrices([[[1.0]]], [[[1.0]]])
    assert np.isfinite(tsf.discretize(ts, 700.0).rules[0].A).all()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning either: the refusal says it
        for T in (720.0, 1e6):
            with pytest.raises(tsf.ParameterError, match=r"is too long for rule 'rule 1': exp\(A dt\) overflows"):
                tsf.discretize(ts, T)


@pytest.mark.parametrize("make", [
    lambda: tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]], state_names=["x", "x"]),
    lambda: tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0, 0.0], [1.0, 1.0]]],
                                      input_names=["u", "u"]),
    lambda: tsf.NonlinearPlant(lambda t, x, u: x, ["x", "x"]),
    lambda: tsf.NonlinearPlant(lambda t, x, u: x, ["x", "v"], ["u", "u"]),
], ids=["ts-states", "ts-inputs", "plant-states", "plant-inputs"])
def test_repeated_names_are_refused(make):
    with pytest.raises(tsf.ShapeError, match="repeats"):
        make()


def test_a_bare_string_of_names_is_refused():
    with pytest.raises(tsf.ShapeError, match="must be a sequence of names"):
        tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]], state_names="xv")


def test_a_sample_time_longer_than_the_run_is_refused():
    plant = tsf.Servo.seed("stribeck")
    K = np.zeros((1, plant.n_states))
    with pytest.raises(tsf.ParameterError, match=r"dt=5\.0 s is longer than t_final=1 s"):
        tsf.simulate(plant, tsf.StateFeedback(K), 1.0, dt=5.0)


def test_robust_certification_refuses_a_grid_point_before_any_solve():
    servo = tsf.Servo.seed("lugre")  # Table 1: Fc = 10 N, Fs = 15 N
    K = np.zeros((1, servo.n_states))
    t0 = time.perf_counter()
    with pytest.raises(tsf.ParameterError, match=r"the grid point \(Fc = 20\) gives no servo"):
        tsf.robust_certification(servo, K, {"mass": [1.0, 2.0], "Fc": [5.0, 20.0]})
    with pytest.raises(tsf.ParameterError, match=r"grid\['mass'\] must hold masses > 0"):
        tsf.robust_certification(servo, K, {"mass": [0.0, 2.0]})
    assert time.perf_counter() - t0 < 5  # no certificate was computed
