"""Speed of certify / synthesize against a naive cvxpy formulation and Clarabel's own time.

Run:  python benchmarks/lmi_speed.py [--quick]

For r rules and n states: random rules A_i = A0 + perturbation, B_i, rule-wise
LQR gains; "tsfuzzy" is certify() end to end (diagnosis, scaling, cvxpy
build and compile, Clarabel, numpy re-check); "naive" is the plain wtg1996
LMI written directly in cvxpy and solved once (rebuilt from scratch, no
margin, no re-check); "Clarabel" is the solver's own solve time inside
tsfuzzy's run. Then the 41 x 41 (a, b) feasibility map, compiled once.
"""

from __future__ import annotations

import sys
import time
import warnings

import control
import cvxpy as cp
import numpy as np

import tsfuzzy as tsf
from tsfuzzy.certificates.sweep import feasibility_map

warnings.filterwarnings("ignore")


def random_model(r, n, seed=0, spread=1.0):
    """r rules A0 + perturbation, B + perturbation (``spread`` scales the perturbations), rule-wise LQR gains."""
    rng = np.random.default_rng(seed)
    A0 = rng.normal(size=(n, n))
    B = rng.normal(size=(n, 1))
    As = [A0 + spread * 0.1 * rng.normal(size=(n, n)) for _ in range(r)]
    Bs = [B + spread * 0.05 * rng.normal(size=(n, 1)) for _ in range(r)]
    w = lambda x: np.full(np.shape(x)[:-1] + (r,), 1.0 / r)
    ts = tsf.TSModel.from_matrices(As, Bs, memberships=w)
    K = np.array([control.lqr(a, b, np.eye(n), np.eye(1))[0] for a, b in zip(As, Bs)])
    return ts, K


def naive_certify(ts, K):
    n = ts.n_states
    P = cp.Variable((n, n), symmetric=True)
    cons = [P >> np.eye(n)]
    G = [[ts.rules[i].A - ts.rules[i].B @ K[j] for j in range(ts.n_rules)] for i in range(ts.n_rules)]
    He = lambda M: M.T @ P + P @ M
    for i in range(ts.n_rules):
        cons.append(He(G[i][i]) << -1e-6 * np.eye(n))
        for j in range(i + 1, ts.n_rules):
            cons.append(He(G[i][j] + G[j][i]) << 0)
    prob = cp.Problem(cp.Minimize(0), cons)
    prob.solve(solver="CLARABEL")
    return prob


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main(quick=False):
    sizes = [(r, n) for r in (2, 4, 8, 16, 32) for n in (2, 4, 8)]
    if quick:
        sizes = [(2, 2), (4, 4), (8, 4)]
    print("cvxpy backend: certify end to end, Clarabel's own time in it, ratio; a naive cvxpy wtg1996; synthesize |"
          " direct backend: certify, Clarabel's own time, ratio; synthesize, ratio | verdicts")
    print(f"{'r':>3s} {'n':>3s} {'certify s':>10s} {'Clarabel s':>10s} {'ratio':>6s} {'naive s':>9s} "
          f"{'synthesize s':>12s} {'direct s':>10s} {'Clarabel s':>10s} {'ratio':>6s} {'dir syn s':>10s} "
          f"{'ratio':>6s} {'cvxpy':>6s} {'direct':>6s}")
    import tsfuzzy.certificates.families.pdc.formulation as formulation

    own = []
    cvx_solve, dir_solve = formulation.solve, formulation.solve_direct

    def spy_cvx(problem, solver="CLARABEL", **kw):
        out = cvx_solve(problem, solver, **kw)
        own.append(out.solver_seconds or 0.0)
        return out

    def spy_dir(*a, **kw):
        values, out = dir_solve(*a, **kw)
        own.append(out.solver_seconds or 0.0)
        return values, out

    formulation.solve, formulation.solve_direct = spy_cvx, spy_dir

    def run(fn):
        own.clear()
        t, out = timed(fn)
        return t, sum(own), out

    for r, n in sizes:
        ts, K = random_model(r, n)
        t_cert, c_cert, cert = run(lambda: tsf.certify(ts, K))
        t_naive, _ = timed(lambda: naive_certify(ts, K))
        t_syn, _, _ = run(lambda: tsf.synthesize(ts))
        t_dir, c_dir, cert_d = run(lambda: tsf.certify(ts, K, backend="direct"))
        t_dsyn, c_dsyn, _ = run(lambda: tsf.synthesize(ts, backend="direct"))
        print(f"{r:3d} {n:3d} {t_cert:10.3f} {c_cert:10.4f} {t_cert / max(c_cert, 1e-9):6.1f} "
              f"{t_naive:9.3f} {t_syn:12.3f} {t_dir:10.4f} {c_dir:10.4f} {t_dir / max(c_dir, 1e-9):6.2f} "
              f"{t_dsyn:10.4f} {t_dsyn / max(c_dsyn, 1e-9):6.2f} {str(cert.verified):>6s} {str(cert_d.verified):>6s}")
    formulation.solve, formulation.solve_direct = cvx_solve, dir_solve

    A1 = np.array([[2.0, -10.0], [1.0, 0.0]])
    B1 = np.array([[1.0], [0.0]])
    half = lambda x: np.full(np.shape(x)[:-1] + (2,), 0.5)
    family = lambda a, b: tsf.TSModel.from_matrices([A1, [[a, -10.0], [1.0, 0.0]]], [B1, [[b], [0.0]]],
                                                    memberships=half)
    gains = lambda ts: np.array([control.place(rule.A, rule.B, [-2.0, -3.0]) for rule in ts.rules])
    k = 11 if quick else 41
    xs, ys = np.linspace(-10, 30, k), np.linspace(0.2, 3, k)
    print(f"\nfeasibility map {k} x {k} (analysis of pole-placed gains, then synthesis):")
    for rel in ("wtg1996", "tanaka1998", "polya"):
        m = feasibility_map(family, xs, ys, rel, gains=gains, degree=2 if rel == "polya" else 1)
        print(f"  {rel:12s} analysis  {m.seconds:6.2f} s  {m.seconds_per_point * 1e3:5.2f} ms/point  "
              f"certified {int(m.verified.sum())}")
    m = feasibility_map(family, xs, ys, "wtg1996")
    print(f"  {'wtg1996':12s} synthesis {m.seconds:6.2f} s  {m.seconds_per_point * 1e3:5.2f} ms/point  "
          f"certified {int(m.verified.sum())}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
