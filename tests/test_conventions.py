"""Issue 26, item 5: the rough edges a new user meets first.

A scheduling variable written with ``math``, a plant function written for one state (scipy style), the
simulation handed to python-control, a clean public namespace, the batch kernel's one-time compilation said
on screen. Numbers come from elsewhere: the matrix exponential of the closed loop (scipy), and python-control's
own simulation of the same loop.
"""

import io
import math
import time
import types
from contextlib import redirect_stderr

import numpy as np
import pytest
from scipy.linalg import expm

import tsfuzzy as tsf

A = np.array([[0.0, 1.0], [-2.0, -0.5]])
B = np.array([[0.0], [1.0]])
K = np.array([[1.0, 1.5]])


def scipy_style(t, x, u):  # one state of shape (n,), as scipy.integrate.solve_ivp's examples write it
    return np.array([x[1], -2.0 * x[0] - 0.5 * x[1] + u[0]])


def test_a_scheduling_variable_written_with_math_says_to_use_numpy():
    s = tsf.SchedulingVariable("s", lambda x: math.sin(x[..., 0]), ("q",))
    with pytest.raises(tsf.ParameterError, match=r"scheduling variable 's'.*math module.*np\.sin"):
        s.enclose({"q": (-1.0, 1.0)}, ("q", "w"))
    ok = tsf.SchedulingVariable("s", lambda x: np.sin(x[..., 0]), ("q",)).enclose({"q": (-1.0, 1.0)}, ("q", "w"))
    assert ok.lo <= -math.sin(1.0) and ok.hi >= math.sin(1.0)


@pytest.mark.parametrize("x0", [[0.3, 0.0], [[0.3, 0.0], [0.1, -0.2], [0.0, 0.5]]])
def test_a_plant_written_for_one_state_is_named_and_runs_with_vectorized_false(x0):
    plant = tsf.NonlinearPlant(scipy_style, ["q", "w"], ["u"])
    with pytest.raises(tsf.ShapeError, match="vectorized=False"):
        tsf.simulate(plant, tsf.StateFeedback(K), 2.0, x0=x0)
    plant = tsf.NonlinearPlant(scipy_style, ["q", "w"], ["u"], vectorized=False)
    sim = tsf.simulate(plant, tsf.StateFeedback(K), 2.0, x0=x0, n_points=21, rtol=1e-10,
                       atol=1e-12)
    X0 = np.atleast_2d(x0)
    exact = np.stack([[expm((A - B @ K) * t) @ x for t in sim.t] for x in X0])
    np.testing.assert_allclose(sim.x.reshape(exact.shape), exact, atol=1e-7)


def test_rows_mixed_up_by_a_one_state_function_are_caught_even_when_the_shape_fits():
    """With two members of two states, x[1] is a row: the shape is right, the numbers are not."""
    plant = tsf.NonlinearPlant(scipy_style, ["q", "w"], ["u"])
    with pytest.raises(tsf.ShapeError, match="rows differ"):
        tsf.simulate(plant, tsf.StateFeedback(K), 1.0, x0=[[0.3, 0.0], [0.1, -0.2]])


def test_simulation_to_response_agrees_with_python_control():
    control = pytest.importorskip("control")
    vec = lambda t, x, u: x @ A.T + u @ B.T  # noqa: E731
    plant = tsf.NonlinearPlant(vec, ["q", "w"], ["u"])
    x0 = np.array([0.3, -0.1])
    sim = tsf.simulate(plant, tsf.StateFeedback(K), 3.0, x0=x0, n_points=31, rtol=1e-10, atol=1e-12)
    resp = sim.to_response()
    assert isinstance(resp, control.TimeResponseData)
    assert resp.output_labels == ["q", "w", "u"] and resp.input_labels == ["u"]
    ref = control.input_output_response(tsf.to_iosystem(plant, tsf.StateFeedback(K)), sim.t, 0.0, X0=x0,
                                        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    np.testing.assert_allclose(resp.outputs, ref.outputs, atol=1e-7)
    np.testing.assert_allclose(resp.states, ref.states, atol=1e-7)
    batch = tsf.simulate(plant, tsf.StateFeedback(K), 1.0, x0=np.stack([x0, -x0]), n_points=11).to_response()
    assert batch.outputs.shape == (3, 2, 11) and batch.ntraces == 2
    with pytest.raises(tsf.UnknownNameError, match="names 2 inputs"):
        sim.to_response(input_names=["a", "b"])


def test_the_public_namespace_holds_the_library_only():
    stray = [n for n in dir(tsf) if not n.startswith("_") and n not in tsf.__all__
             and not isinstance(getattr(tsf, n), types.ModuleType)]
    assert stray == []


def test_the_kernel_compilation_is_announced_only_when_it_takes_long(monkeypatch):
    from tsfuzzy.simulation import batch

    class Dispatcher:
        signatures: list = []

        def __call__(self, delay):
            time.sleep(delay)
            return "done"

    kernel = types.SimpleNamespace(integrate_members=Dispatcher())
    monkeypatch.setattr(batch, "COMPILE_NOTICE_AFTER", 0.05)
    for delay, said in ((0.5, True), (0.0, False)):
        err = io.StringIO()
        with redirect_stderr(err), batch._compile_notice(kernel):
            kernel.integrate_members(delay)
        time.sleep(0.1)  # a timer cancelled in time never prints
        assert ("compiling the batch simulation kernel" in err.getvalue()) is said
