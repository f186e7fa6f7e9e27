"""Reproduction of the seed paper's Figures 2-11 on the seed's servo, with measured numbers.

The seed gives no controller gains; the ones used here are stated in
:data:`PAPER_GAINS` and in the written summary. Static (Stribeck) friction
is simulated with the seed's fixed-step RK4 (its jump at v = 0 stalls the
adaptive stiff methods); LuGre with LSODA, except the switching laws, which
use RK4 too so that chattering is resolved at the step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..controllers.pid import PID
from ..controllers.sliding_mode import SlidingMode
from ..plants.servo import Servo
from ..seed import PAPER_GAINS
from ..simulation.simulate import simulate

__all__ = ["PAPER_GAINS", "PaperRun", "paper_runs", "run_paper", "response_metrics", "write_paper_figures"]


@dataclass(frozen=True)
class PaperRun:
    """One scenario of the seed: friction model, controller, and the seed's figure numbers."""

    key: str
    title: str
    friction: str
    controller: str
    figures: tuple[int, ...]
    options: dict = field(default_factory=dict)


def paper_runs() -> tuple[PaperRun, ...]:
    """The scenarios of Figures 2-11, plus the prefilter and tanh variants the text discusses."""
    return (
        PaperRun("pid_stribeck", "PID + Stribeck", "stribeck", "pid", (2,)),
        PaperRun("pid_lugre", "PID + LuGre", "lugre", "pid", (3, 4, 5)),
        PaperRun("pid_lugre_prefilter", "PID + LuGre, setpoint prefilter", "lugre", "pid_prefilter", ()),
        PaperRun("smc_stribeck_sign", "SMC (sign) + Stribeck", "stribeck", "smc", (6, 7, 8), {"switching": "sign"}),
        PaperRun("smc_stribeck_tanh", "SMC (tanh) + Stribeck", "stribeck", "smc", (), {"switching": "tanh"}),
        PaperRun("smc_lugre_sign", "SMC (sign) + LuGre", "lugre", "smc", (9, 10, 11), {"switching": "sign"}),
        PaperRun("smc_lugre_tanh", "SMC (tanh) + LuGre", "lugre", "smc", (), {"switching": "tanh"}),
    )


def _controller(run: PaperRun):
    g = PAPER_GAINS
    if run.controller == "pid":
        return PID(**g["pid"])
    if run.controller == "pid_prefilter":
        return PID(**g["pid"], **g["pid_prefilter"])
    return SlidingMode(**g["smc"], width=g["tanh_width"], **run.options)


def simulate_run(run: PaperRun):
    """Simulate one scenario on the seed's servo (Table 1, m = 1 kg)."""
    g = PAPER_GAINS
    plant = Servo.seed(run.friction)
    smc = run.controller == "smc"
    t_final = g["t_final_smc"] if smc else g["t_final_pid"]
    fixed = smc or run.friction == "stribeck"
    opts = dict(method="rk4", step=g["rk4_dt"]) if fixed else dict(method="lsoda", rtol=1e-7)
    return simulate(plant, _controller(run), t_final, reference=g["setpoint_m"], n_points=4001, **opts)


def response_metrics(sim, setpoint: float, late_fraction: float = 0.25) -> dict:
    """Numbers that turn the seed's claims into measurements.

    overshoot (% of the setpoint), final |error| (m), late peak-to-peak of the
    position and late total variation of u (the last ``late_fraction`` of the
    run), and the largest |u|.
    """
    x, u, t = sim.state("x"), sim.u[..., 0], sim.t
    late = t >= t[-1] * (1 - late_fraction)
    return {
        "overshoot_percent": float(max(0.0, (x.max() - setpoint) / setpoint * 100)),
        "final_error_m": float(abs(x[-1] - setpoint)),
        "late_peak_to_peak_m": float(np.ptp(x[late])),
        "late_max_error_m": float(np.max(np.abs(x[late] - setpoint))),
        "late_total_variation_u_V": float(np.sum(np.abs(np.diff(u[late])))),
        "max_abs_u_V": float(np.max(np.abs(u))),
    }


def run_paper(runs=None) -> dict:
    """Simulate every scenario; return ``{key: (run, simulation, metrics)}``."""
    out = {}
    for run in runs or paper_runs():
        sim = simulate_run(run)
        out[run.key] = (run, sim, response_metrics(sim, PAPER_GAINS["setpoint_m"]))
    return out


def write_paper_figures(results: dict, out_dir) -> list[Path]:
    """One PNG per scenario (position, friction force, control signal) and ``paper.md``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    for key, (run, sim, _) in results.items():
        fig, ax = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
        ax[0].plot(sim.t, sim.reference, color="tab:blue", label="setpoint")
        ax[0].plot(sim.t, sim.state("x"), color="tab:red", label="position")
        ax[0].set_ylabel("x [m]")
        ax[0].legend(loc="lower right")
        ax[1].plot(sim.t, sim.friction, color="tab:green")
        ax[1].set_ylabel("friction [N]")
        ax[2].plot(sim.t, sim.u[:, 0], color="tab:purple")
        ax[2].set_ylabel("u [V]")
        ax[2].set_xlabel("t [s]")
        figs = ", ".join(str(f) for f in run.figures)
        fig.suptitle(run.title + (f" (seed Fig. {figs})" if figs else ""))
        fig.tight_layout()
        path = out_dir / f"{key}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        files.append(path)
    lines = ["# The seed's Figures 2-11, reproduced", "",
             "Gains (the seed gives none): " + ", ".join(f"{k} = {v}" for k, v in PAPER_GAINS.items()), "",
             "| scenario | seed figures | overshoot % | final error m | late p2p m | late TV(u) V | max abs u V |",
             "|---|---|---|---|---|---|---|"]
    for key, (run, _, m) in results.items():
        lines.append(f"| {run.title} | {', '.join(map(str, run.figures)) or '-'} | {m['overshoot_percent']:.2f} | "
                     f"{m['final_error_m']:.2e} | {m['late_peak_to_peak_m']:.2e} | "
                     f"{m['late_total_variation_u_V']:.3g} | {m['max_abs_u_V']:.1f} |")
    lines.append("")
    for key, _ in results.items():
        lines.append(f"![{key}]({key}.png)")
    md = out_dir / "paper.md"
    md.write_text("\n".join(lines) + "\n")
    files.append(md)
    return files
