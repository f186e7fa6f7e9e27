"""executor= on simulate batches, the design's validation step and a design file's [robustness] sweep.

Every executor's result is compared with serial: ProcessPoolExecutor(2), and a
Dask LocalCluster(n_workers=2, threads_per_worker=1) when dask is installed.
The robust map's verdicts are checked against tsf.certify run on each point's
servo here, and the batch against members run one by one.
"""

import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.cli.main import main
from tsfuzzy.design import load_design, run_design
from tsfuzzy.exceptions import DesignFileError, ParameterError

try:
    from dask.distributed import Client, LocalCluster
except ImportError:  # the optional extra
    Client = LocalCluster = None

FIELDS = ("x", "u", "friction", "reference", "controller_states", "u_commanded")
PID = tsf.PID(2000.0, 0.5, 0.05)
SERVO = tsf.Servo.seed("lugre")

DESIGN = """name = "robust_small"
[plant]
type = "servo"
friction = "lugre"
[model]
type = "friction-bounds"
[gains]
method = "synthesis"
input_bound = 300.0
[certificate]
output = "x"
[validation]
setpoints = [0.01, 0.02]
initial_states = [[0.0, 0.0, 0.0, 0.0], [-0.01, 0.0, 0.0, 0.0], [0.005, 0.0, 0.0, 0.0]]
t_final = 0.5
n_points = 501
"""
GRID = '[robustness]\ngrid = {mass = [0.5, 20.0, 3], Fs = [10.0, 40.0, 3]}\n'



def _same(a, b):
    assert np.array_equal(a.t, b.t)
    for f in FIELDS:
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


# --- simulate(executor=...) ----------------------------------------------------------------------------------------
def test_rk4_batch_on_processes_equals_the_serial_batch(processes):
    """rk4 treats the members independently: the chunks' concatenation is the one-call batch, bit for bit."""
    refs = np.linspace(0.002, 0.02, 7)
    X0 = np.zeros((7, 4))
    X0[:, 0] = np.linspace(-0.01, 0.01, 7)
    kw = dict(x0=X0, reference=refs, method="rk4", step=2e-4, n_points=101)
    serial = tsf.simulate(SERVO, PID, 0.2, **kw)
    par = tsf.simulate(SERVO, PID, 0.2, executor=processes, **kw)
    assert par.x.shape == (7, 101, 4)
    _same(par, serial)
    # and each member is the trajectory of that member run alone (a batch of two equal members, rk4)
    alone = tsf.simulate(SERVO, PID, 0.2, x0=np.stack([X0[3]] * 2), reference=np.full(2, refs[3]), method="rk4",
                         step=2e-4, n_points=101)
    np.testing.assert_allclose(par.x[3], alone.x[0], rtol=0, atol=1e-12)


def test_plant_parameter_batch_is_split_by_member(processes):
    masses = np.array([0.5, 1.0, 2.0, 4.0, 8.0])
    batch = tsf.Servo(tsf.LuGre.seed(), SERVO.motor, mass=masses)
    kw = dict(reference=0.01, method="rk4", step=2e-4, n_points=51)
    par = tsf.simulate(batch, PID, 0.1, executor=processes, **kw)
    _same(par, tsf.simulate(batch, PID, 0.1, **kw))
    one = tsf.simulate(tsf.Servo(tsf.LuGre.seed(), SERVO.motor, mass=np.array([4.0, 4.0])), PID, 0.1, **kw)
    np.testing.assert_allclose(par.x[3], one.x[0], rtol=0, atol=1e-12)
    fs = tsf.Servo(replace(tsf.LuGre.seed(), Fs=np.array([12.0, 15.0, 20.0, 30.0])), SERVO.motor)
    _same(tsf.simulate(fs, PID, 0.1, executor=processes, **kw), tsf.simulate(fs, PID, 0.1, **kw))


def test_lsoda_batch_each_member_equals_its_chunk_run_serially(processes):
    """A step-sharing integrator: every member is its chunk's (10 members: 5 chunks of 2, cut from N alone)."""
    refs = np.linspace(0.001, 0.03, 10)
    par = tsf.simulate(SERVO, PID, 0.3, reference=refs, n_points=301, executor=processes)
    for a in range(0, 10, 2):
        chunk = tsf.simulate(SERVO, PID, 0.3, reference=refs[a:a + 2], n_points=301)
        for f in FIELDS:
            assert np.array_equal(getattr(par, f)[a:a + 2], getattr(chunk, f)), (a, f)
    # the accuracy class of the one-call batch (same tolerances): positions agree to ~rtol
    whole = tsf.simulate(SERVO, PID, 0.3, reference=refs, n_points=301)
    np.testing.assert_allclose(par.x[..., 0], whole.x[..., 0], rtol=0, atol=1e-5)


def test_single_trajectory_and_bad_executor():
    sim = tsf.simulate(SERVO, PID, 0.1, reference=0.01, n_points=11)
    assert sim.x.shape == (11, 4)
    with ProcessPoolExecutor(1) as ex:
        one = tsf.simulate(SERVO, PID, 0.1, reference=0.01, n_points=11, executor=ex)
    _same(one, sim)
    with pytest.raises(ParameterError, match="executor must be None"):
        tsf.simulate(SERVO, PID, 0.1, reference=np.array([0.01, 0.02]), executor="processes")


def test_simulate_batch_on_dask_equals_processes(dask_client, processes):
    refs = np.linspace(0.002, 0.02, 6)
    kw = dict(reference=refs, n_points=201)
    _same(tsf.simulate(SERVO, PID, 0.2, executor=dask_client, **kw),
          tsf.simulate(SERVO, PID, 0.2, executor=processes, **kw))
    kw = dict(reference=refs, method="rk4", step=2e-4, n_points=51)
    _same(tsf.simulate(SERVO, PID, 0.1, executor=dask_client, **kw), tsf.simulate(SERVO, PID, 0.1, **kw))


# --- the validation step -----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_spec(tmp_path_factory):
    f = tmp_path_factory.mktemp("design") / "small.toml"
    f.write_text(DESIGN)
    return load_design(f)


def _rows_equal(a, b):
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys()
        for k in ra:
            assert ra[k] == rb[k] or (ra[k] != ra[k] and rb[k] != rb[k]), k


def test_validation_on_processes_equals_serial(small_spec, processes):
    serial = run_design(small_spec)
    par = run_design(small_spec, executor=processes)
    assert serial.validation_summary["verdict"] == "agrees" and len(serial.validation) == 6
    _rows_equal(par.validation, serial.validation)
    for a, b in zip(par.runs, serial.runs):
        _same(a, b)


def test_validation_on_dask_equals_serial(small_spec, dask_client):
    _rows_equal(run_design(small_spec, executor=dask_client).validation, run_design(small_spec).validation)


RAMPS = """name = "ramps"
[plant]
type = "servo"
friction = "lugre"
[model]
type = "friction-bounds"
setpoint_rate = 0.045
velocity_bound = "auto"
[gains]
method = "synthesis"
saturation = 100.0
[certificate]
output = "x"
[reference]
rate = 0.045
[validation]
setpoints = [0.001, 0.005]
t_final = 0.3
n_points = 301
"""


def test_validation_of_ramps_run_one_by_one_on_processes(tmp_path, processes):
    f = tmp_path / "ramps.toml"
    f.write_text(RAMPS)
    spec = load_design(f)
    serial, par = run_design(spec), run_design(spec, executor=processes)
    assert serial.simulation is None and par.simulation is None  # one simulation per ramp
    assert len(serial.validation) >= 3
    _rows_equal(par.validation, serial.validation)


# --- [robustness] in a design file -------------------------------------------------------------------------------
def _write(tmp_path, extra, name="d.toml"):
    f = tmp_path / name
    f.write_text(DESIGN + extra)
    return f


@pytest.fixture(scope="module")
def robust_result(tmp_path_factory):
    """The small design with a 3 x 3 [robustness] grid on 2 processes, run once."""
    spec = load_design(_write(tmp_path_factory.mktemp("robust"), GRID + 'executor = "processes"\nworkers = 2\n'))
    return run_design(spec)


def test_robustness_map_processes_equals_serial_and_certify(robust_result, tmp_path):
    """The design file's 3 x 3 map on 2 processes: equal to the serial sweep, its verdicts those of tsf.certify."""
    from tsfuzzy.reports.design_report import write_design_report

    result = robust_result
    par = result.robustness
    K = np.asarray(result.gains)
    masses, forces = [0.5, 10.25, 20.0], [10.0, 25.0, 40.0]  # np.linspace(0.5, 20, 3), np.linspace(10, 40, 3)
    serial = tsf.robust_certification(result.plant, K, {"mass": masses, "Fs": forces}, output="x")
    assert par.parameters == ("mass", "Fs") and par.verified.shape == (3, 3)
    assert np.array_equal(par.verified, serial.verified)
    assert np.array_equal(par.bounds, serial.bounds, equal_nan=True)
    assert np.array_equal(par.margins, serial.margins, equal_nan=True)
    for i, j in ((0, 0), (1, 1), (2, 2), (0, 2)):
        servo = tsf.Servo(replace(tsf.LuGre.seed(), Fs=forces[j]), tsf.DCMotor.seed(), mass=masses[i])
        cert = tsf.certify(tsf.friction_disturbance_model(servo), K, output="x")
        assert par.verified[i, j] == cert.verified, (i, j)
        if cert.verified:
            assert par.bounds[i, j] == pytest.approx(cert.bounds["outputs"]["x"], rel=1e-6)
    assert 0 < par.fraction < 1  # Fs = 40 N is beyond what these gains hold (the seed's Fs is 15 N)

    out = tmp_path / "out"
    write_design_report(result, out)
    doc = json.loads((out / "robust.json").read_text())
    assert doc["parameters"] == ["mass", "Fs"] and doc["executor"] == "processes" and doc["workers"] == 2
    verified = np.array(doc["verified"])
    assert np.array_equal(verified, serial.verified) and doc["certified"] == int(verified.sum())
    assert doc["points"] == 9 and doc["fraction_certified"] == pytest.approx(verified.mean())
    bounds = np.array([[np.nan if b is None else b for b in row] for row in doc["bounds"]])
    assert np.array_equal(np.isfinite(bounds), verified)
    worst = doc["worst"]
    assert worst["verified"] is False and not verified[tuple(worst["index"])]
    report = (out / "report.md").read_text()
    assert "## Robustness over a grid of plant parameters" in report
    assert f"Certified: **{int(verified.sum())} of 9** points" in report
    assert "robustness.png" in report and (out / "robustness.png").stat().st_size > 0


def test_robustness_map_on_dask_equals_processes(robust_result, dask_client):
    from tsfuzzy.design.robustness import run_robustness

    r = robust_result
    rmap, _ = run_robustness(r.spec, r.plant, r.certificate, r.gains, executor=dask_client)
    assert np.array_equal(rmap.verified, r.robustness.verified)
    assert np.array_equal(rmap.bounds, r.robustness.bounds, equal_nan=True)
    assert np.array_equal(rmap.margins, r.robustness.margins, equal_nan=True)


def test_progress_bars_on_stderr_with_the_flag(tmp_path, capsys):
    f = _write(tmp_path, '[robustness]\ngrid = {mass = [1.0, 2.0, 2]}\n')
    out = tmp_path / "out"
    assert main(["design", str(f), "--out", str(out)]) == 0
    assert "%|" not in capsys.readouterr().err  # stderr is not a terminal here and --progress was not given
    assert main(["design", str(f), "--out", str(out), "--progress"]) == 0
    captured = capsys.readouterr()
    assert "robustness: 100%" in captured.err and "validation: 100%" in captured.err
    assert "%|" not in captured.out
    for name in ("report.md", "report.html", "certificate.json", "robust.json"):
        assert "%|" not in (out / name).read_text()


def test_saturated_design_map_certifies_the_saturated_loop():
    """robust_certification with saturation=: each point is certify(..., saturation=u_max) of that point's model."""
    # the design of designs/lugre_saturated.toml (a saturated-loop synthesis on the friction-bounds model)
    design = tsf.synthesize(tsf.friction_disturbance_model(SERVO, setpoint_rate=0.045, velocity_bound="auto"),
                            output="x", saturation=100.0)
    K = np.asarray(design.gains)
    grid = {"mass": [1.0, 20.0], "Fs": [15.0]}
    rmap = tsf.robust_certification(SERVO, K, grid, saturation=100.0, setpoint_rate=0.045,
                                    velocity_bound="auto", explain=False)
    assert rmap.saturation.tolist() == [100.0]
    for i, mass in enumerate(grid["mass"]):
        servo = tsf.Servo(tsf.LuGre.seed(), tsf.DCMotor.seed(), mass=mass)
        ts = tsf.friction_disturbance_model(servo, setpoint_rate=0.045, velocity_bound="auto")
        cert = tsf.certify(ts, K, output="x", saturation=100.0)
        assert rmap.verified[i, 0] == cert.verified
        if cert.verified:
            assert cert.saturation and rmap.bounds[i, 0] == pytest.approx(cert.bounds["outputs"]["x"], rel=1e-6)
    assert rmap.verified[0, 0]  # the nominal servo: the design's own certificate
    # the fixed gain re-certified finds its own smallest ellipsoid: at most the synthesis's bound, and close to it
    synthesized = design.certificate.bounds["outputs"]["x"]
    assert 0.9 * synthesized <= rmap.bounds[0, 0] <= synthesized * (1 + 1e-6)


@pytest.mark.parametrize("extra, match", [
    ('[robustness]\ngrid = {mass = [0.5, 5.0, 3]}\ncolor = "red"\n', "unknown key 'color' in \\[robustness\\]"),
    ('[robustness]\ngrid = {mass = [0.5, 5.0, 3]}\nworkers = 2\n', "robustness.workers does not apply"),
    ('[robustness]\ngrid = {inertia = [0.5, 5.0, 3]}\n', "unknown parameter 'inertia'"),
    ('[robustness]\ngrid = {mass = [0.5, 5.0]}\n', r"robustness.grid.mass must be \[start, stop, count\]"),
    ('[robustness]\ngrid = {mass = [0.5, 5.0, 2.5]}\n', "count an integer"),
    ('[robustness]\ngrid = {mass = [-1.0, 5.0, 3]}\n', "positive values"),
    ('[robustness]\ngrid = {}\n', "at least one parameter"),
    ('[robustness]\nexecutor = "processes"\n', "robustness.grid is required"),
    ('[robustness]\ngrid = {mass = [0.5, 5.0, 3]}\nexecutor = "cloud"\n', "must be one of"),
])
def test_bad_robustness_tables_are_refused_by_name(tmp_path, extra, match):
    with pytest.raises(DesignFileError, match=match):
        load_design(_write(tmp_path, extra))


def test_robustness_needs_a_friction_bounds_servo(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[plant]\ntype = "pendulum"\n[model]\ntype = "pendulum-local"\n[gains]\nmethod = "synthesis"\n'
                 '[validation]\ninitial_states = [[0.3, 0.0]]\n[robustness]\ngrid = {mass = [1.0, 2.0, 2]}\n')
    with pytest.raises(DesignFileError, match="applies to plant.type = 'servo' with model.type = 'friction-bounds'"):
        load_design(f)
