"""The seed's claims (Figures 2-11) as measured numbers on our simulation."""

import numpy as np
import pytest

from tsfuzzy.reports.paper import PAPER_GAINS, run_paper, write_paper_figures


@pytest.fixture(scope="module")
def results():
    return run_paper()


def test_pid_lugre_overshoots_and_the_prefilter_removes_the_jump(results):
    m = results["pid_lugre"][2]
    pre = results["pid_lugre_prefilter"][2]
    assert m["overshoot_percent"] > 10.0
    assert pre["overshoot_percent"] < 0.5


def test_pid_lugre_creeps_instead_of_hunting(results):
    """Disagreement with the seed (README): with the standard LuGre form the seed's servo does not hunt.

    After the slip back at about 1.3 s the position stays on one side of the setpoint and
    creeps towards it: no sign change of the error and a shrinking error.
    """
    _, sim, _ = results["pid_lugre"]
    xd = PAPER_GAINS["setpoint_m"]
    late = sim.t > 2.0
    e = sim.state("x")[late] - xd
    assert np.all(np.diff(np.sign(e)) == 0)
    assert abs(e[-1]) < abs(e[0])


def test_smc_removes_the_steady_state_error(results):
    assert results["smc_lugre_sign"][2]["late_max_error_m"] < 1e-6
    assert results["smc_lugre_tanh"][2]["late_max_error_m"] < 1e-6
    # static Stribeck friction: its slope is left to the switching term; the error stays below 2 mm
    assert results["smc_stribeck_sign"][2]["late_max_error_m"] < 2e-3
    assert results["smc_stribeck_tanh"][2]["late_max_error_m"] < 2e-3


def test_tanh_chatters_less_than_sign_on_lugre(results):
    sign = results["smc_lugre_sign"][2]["late_total_variation_u_V"]
    tanh = results["smc_lugre_tanh"][2]["late_total_variation_u_V"]
    assert tanh < 0.01 * sign


def test_figures_are_written(results, tmp_path):
    files = write_paper_figures(results, tmp_path)
    pngs = [f for f in files if f.suffix == ".png"]
    assert len(pngs) == len(results)
    assert all(f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in pngs)
    assert "| PID + LuGre |" in (tmp_path / "paper.md").read_text()
