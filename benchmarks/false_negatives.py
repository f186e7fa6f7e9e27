"""False "not certified" of ``tsf.synthesize`` on robustly feasible random syntheses (issue 10, item 5).

Run:  python benchmarks/false_negatives.py [--feasible 200] [--n MAX_DRAWN] [--seed 0] [--threshold 0.05]
      [--norm-threshold 1e-3] [--verbose]

Each random system has 2-4 rules, 2-6 states and one or two inputs; it is
either a polytope (no memberships: one common gain) or has simple
memberships (softmax of x_1: every pair of rules fires together, so PDC
gains K_j). An independent formulation written here (cvxpy + Clarabel, SCS
when Clarabel fails; nothing of tsfuzzy's formulation, scaling or re-check)
solves the wtg1996 synthesis in the user's coordinates::

    maximize t  s.t.  I <= X <= 1e4 I,
                      U_ii <= -t I,  U_ij + U_ji <= -2 t I  (i < j),
    U_ij = A_i X + X A_i^T - B_i M_j - M_j^T B_i^T

(polytope: U_i = A_i X + X A_i^T - B_i M - M^T B_i^T <= -t I). A system is
*robustly feasible* when t > ``--threshold`` (0.05); systems are drawn
until ``--feasible`` (200) are. The margin is also
printed normalized by the sizes, t / (lambda_max(X) max_i ||A_i||_2), which
no rescaling of X or of the rules changes. For each robustly feasible system
``tsf.synthesize(ts)`` runs with its default options; a "not certified" among
them is a false negative, listed with its reasons.

Measured (``python benchmarks/false_negatives.py``: seed 0, systems drawn
until 200 are robustly feasible, 280 drawn; ``--verbose`` prints each):

* before the centering steps of tsfuzzy/certificates/families/pdc/search.py (the first
  200 draws, 145 robustly feasible): 137 certified, 8 false negatives (5.5%:
  7 "numerically marginal", re-check margins 1e-10 to 8.6e-10 or negative,
  1 "solver inaccurate"); with them, 144 certified, 1 false negative;
* with the centering steps, on the 200 robustly feasible: 198 certified, 2
  false negatives, both polytopes (one common gain) and "numerically
  marginal": system 119 (4 rules, 2 states, t = 13, normalized 4.5e-4,
  re-check margin 2.5e-10) and system 213 (2 rules, 2 states, t = 1.6,
  normalized 2.1e-5, re-check margin -8.9e-14);
* with the re-check's congruence by P^-1 (the synthesis coordinates,
  tsfuzzy/certificates/core/congruence.py, tried after the centering steps):
  200 of 200 certified, 0 false negatives, median 0.03 s per synthesis;
  ``--seed 1``: 280 drawn, 200 of 200 certified, 0 false negatives, median
  0.02 s.

The second definition, a normalized margin above ``--norm-threshold``
(1e-3): 120 of the 200 (seed 0; 126 with seed 1), 0 false negatives before
the congruence and after. Both former false negatives are below it, and they are certified
now with gains no engineer would build: ||K|| = 4.4e3 and 1.3e5 for rules of
scale 3 and 7 (the smallest-gain LMI of the same conditions, minimize mu
with X >= I and K X K^T <= mu I, ends at ||K|| = 2.5e3 and 2.2e4: smaller
gains were not found, though that is no proof there are none); the analysis matrices
G^T P + P G have eigenvalues from -1e-3 to -2e7, which is why the diagonal
congruences saw a margin of 1e-10. The certificate is true (the re-check
proves it); the caveats of the certificate speak about the gains where they
exceed 1e4 times the rules' scale (system 213).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import tsfuzzy as tsf

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests._independent_synthesis import independent_margin  # noqa: E402  (the formulation, written once)

warnings.filterwarnings("ignore")

THRESHOLD = 0.05
#: the normalized margin t / (lambda_max(X) max ||A_i||) above which a system is called well-posed
NORM_THRESHOLD = 1e-3


def softmax_memberships(r: int):
    """h_j(x) = exp(c_j x_1) / sum_k exp(c_k x_1), c_j = j - (r - 1) / 2: every pair fires together."""
    c = np.arange(r) - (r - 1) / 2.0

    def h(x):
        z = np.asarray(x, dtype=float)[..., :1] * c
        z = z - z.max(axis=-1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=-1, keepdims=True)

    return h


def make_system(rng: np.random.Generator) -> dict:
    """One random system: rules A_i = A0 + s dA_i, B_i = B0 + s dB_i, a polytope or softmax memberships.

    Half of the systems take the spread s from {0.2, 0.5, 1}; the other half
    are near the boundary of feasibility: s is bisected (10 steps on [0, 8])
    until the independent margin is about a target drawn log-uniformly in
    [0.05, 1000] (a margin of 0.36, the issue's reproducer, is 3.6e-5 of
    X's bound 1e4).
    """
    r = int(rng.integers(2, 5))
    n = int(rng.integers(2, 7))
    m = int(rng.integers(1, 3))
    polytope = bool(rng.integers(2))
    common_B = bool(rng.integers(2))
    A0, B0 = rng.normal(size=(n, n)), rng.normal(size=(n, m))
    dA = rng.normal(size=(r, n, n))
    dB = np.zeros((r, n, m)) if common_B else rng.normal(size=(r, n, m))
    near = bool(rng.integers(2))
    target = float(np.exp(rng.uniform(np.log(THRESHOLD), np.log(1e3))))
    spread = float(rng.choice([0.2, 0.5, 1.0]))

    def rules(s):
        return A0[None] + s * dA, B0[None] + s * dB

    if near:
        lo, hi = 0.0, 8.0
        for _ in range(10):
            mid = (lo + hi) / 2
            if independent_margin(*rules(mid), polytope)[0] > target:
                lo = mid
            else:
                hi = mid
        spread = lo
    As, Bs = rules(spread)
    return {"As": As, "Bs": Bs, "polytope": polytope, "r": r, "n": n, "m": m, "spread": spread, "near": near}


def ts_model(system: dict) -> tsf.TSModel:
    h = None if system["polytope"] else softmax_memberships(system["r"])
    return tsf.TSModel.from_matrices(list(system["As"]), list(system["Bs"]), memberships=h)


def run(n_feasible: int = 200, seed: int = 0, threshold: float = THRESHOLD, verbose: bool = False,
        max_systems: int | None = None) -> dict:
    """Draw systems until ``n_feasible`` are robustly feasible (or ``max_systems`` are drawn); synthesize those.

    Returns the counts of the table, the false negatives (index, system,
    margin, normalized margin, status, reasons), every robustly feasible
    system's normalized margin and verdict, and the times.
    """
    rng = np.random.default_rng(seed)
    k, feasible, certified, false, times, verdicts = 0, 0, 0, [], [], []
    while feasible < n_feasible and (max_systems is None or k < max_systems):
        system = make_system(rng)
        k += 1
        t, t_norm = independent_margin(system["As"], system["Bs"], system["polytope"])
        if not t > threshold:
            continue
        feasible += 1
        start = time.perf_counter()
        design = tsf.synthesize(ts_model(system))
        times.append(time.perf_counter() - start)
        cert = design.certificate
        verdicts.append((t_norm, bool(cert.verified)))
        if cert.verified:
            certified += 1
        else:
            false.append((k - 1, system, t, t_norm, cert.status, cert.reasons))
        if verbose:
            print(f"{k - 1:4d}  r={system['r']} n={system['n']} m={system['m']} "
                  f"{'polytope' if system['polytope'] else 'PDC':8s}  t={t:9.4g}  t_norm={t_norm:9.3g}  "
                  f"{'certified' if cert.verified else cert.status}  {times[-1]:.2f} s", flush=True)
    return {"systems": k, "feasible": feasible, "certified": certified, "false": false, "verdicts": verdicts,
            "median_s": statistics.median(times) if times else float("nan")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--feasible", type=int, default=200, help="robustly feasible systems to synthesize (200)")
    ap.add_argument("--n", type=int, default=None, help="at most this many systems drawn (default: no limit)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threshold", type=float, default=THRESHOLD)
    ap.add_argument("--norm-threshold", type=float, default=NORM_THRESHOLD,
                    help="the second definition: normalized margin above this (default %(default)g)")
    ap.add_argument("--verbose", action="store_true")
    args = ap.parse_args(argv)
    res = run(args.feasible, args.seed, args.threshold, args.verbose, max_systems=args.n)
    nf = len(res["false"])
    rate = nf / res["feasible"] if res["feasible"] else 0.0
    norm = [ok for tn, ok in res["verdicts"] if tn > args.norm_threshold]
    nf2 = sum(1 for ok in norm if not ok)
    rate2 = nf2 / len(norm) if norm else 0.0
    print(f"| systems drawn | robustly feasible (t > {args.threshold:g}) | certified by tsfuzzy | false negatives "
          f"| of them with normalized t > {args.norm_threshold:g}: false negatives | median seconds |")
    print("|---|---|---|---|---|---|")
    print(f"| {res['systems']} | {res['feasible']} | {res['certified']} | {nf} ({rate:.1%}) | "
          f"{nf2} of {len(norm)} ({rate2:.1%}) | {res['median_s']:.2f} |")
    for k, system, t, t_norm, status, reasons in res["false"]:
        kind = "polytope" if system["polytope"] else "PDC"
        print(f"\nsystem {k} (r={system['r']}, n={system['n']}, m={system['m']}, {kind}): independent t = {t:.4g} "
              f"(normalized {t_norm:.3g}); tsfuzzy: {status}")
        for reason in reasons:
            print(f"  - {reason}")
    return 0 if nf == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
