"""The largest membership rate phi certified on the Tanaka-Hori-Wang pair, by the form of the conditions.

A1 = [[-5, -4], [-1, -2]], A2 = [[-2, -4], [20, -2]], h1 = (1 + sin x1) / 2, the autonomous loop (no
common quadratic P exists). For each form: phi_max by bisection on log phi to 1 % (membership_rate="max"),
the number of LMIs of one solve, and the wall time of the certified call with phi = phi_max / 1.02 against
its solver time. The published values quoted in the issue (Lee & Kim 2014: 14.49; Tognetti, Oliveira &
Peres 2011: 15.37) are printed beside. Then the synthesis of PDC gains on the actuated pair (the pair
driving an unstable third state; no quadratic synthesis exists): phi_max per form, with the wall time of
the whole "max" search.

    python benchmarks/fuzzy_lyapunov_record.py
"""

from __future__ import annotations

import time

import numpy as np

import tsfuzzy as tsf
from tsfuzzy.models.literature import thw2003_model

FORMS = [
    ("published conditions, slack R (Tanaka, Hori & Wang 2003; Mozelli et al. 2009)", dict(rate_term="slack")),
    ("published conditions, rate term at its vertices", dict(rate_term="vertices")),
    ("P(h) degree 1, vertices", dict(lyapunov_degree=1)),
    ("P(h) degree 2, Polya 2", dict(lyapunov_degree=2, relaxation="polya", degree=2)),
    ("P(h) degree 3, Polya 3", dict(lyapunov_degree=3, relaxation="polya", degree=3)),
    ("P(h) degree 4, Polya 4", dict(lyapunov_degree=4, relaxation="polya", degree=4)),
    ("P(h) degree 6, Polya 6", dict(lyapunov_degree=6, relaxation="polya", degree=6)),
    ("P(h) degree 10, Polya 10", dict(lyapunov_degree=10, relaxation="polya", degree=10)),
    ("P(h) degree 20, Polya 20", dict(lyapunov_degree=20, relaxation="polya", degree=20)),
]
SYNTHESIS = [
    ("published conditions, slack R", dict(rate_term="slack")),
    ("published conditions, rate term at its vertices", dict(rate_term="vertices")),
    ("P(h) degree 2, Polya 2 (dilated LMIs)", dict(lyapunov_degree=2, relaxation="polya", degree=2)),
    ("P(h) degree 3, Polya 3 (dilated LMIs)", dict(lyapunov_degree=3, relaxation="polya", degree=3)),
    ("P(h) degree 4, Polya 4 (dilated LMIs)", dict(lyapunov_degree=4, relaxation="polya", degree=4)),
]
NON_PDC = [
    ("non-PDC, X(h) of degree 1, Polya 0 (Y_ii, Y_ij + Y_ji)", {}),
    ("non-PDC, Polya 2", dict(relaxation="polya", degree=2)),
]
PUBLISHED = [("Lee & Kim 2014", 14.49), ("Tognetti, Oliveira & Peres 2011", 15.37)]


def main() -> None:
    ts = thw2003_model()
    K = np.zeros((1, 2))
    print(f"{'form':82s} {'phi_max':>8s} {'LMIs':>5s} {'call s':>7s} {'solver s':>8s} {'status':s}")
    for label, opts in FORMS:
        best = tsf.certify(ts, K, lyapunov="fuzzy", membership_rate="max", **opts)
        phi = best.bounds["fuzzy_lyapunov"]["phi_max"]
        t0 = time.perf_counter()
        cert = tsf.certify(ts, K, lyapunov="fuzzy", membership_rate=phi / 1.02, **opts)
        seconds = time.perf_counter() - t0
        print(f"{label:82s} {phi:8.3f} {len(cert.conditions):5d} {seconds:7.2f} {cert.solve_seconds:8.3f} "
              f"{cert.status}")
    for who, value in PUBLISHED:
        print(f"{'published: ' + who:82s} {value:8.2f}")
    print()
    print("synthesis of PDC gains on the actuated pair (thw2003_model(actuated=True)): the largest phi certified")
    plant = thw2003_model(actuated=True)
    for label, opts in SYNTHESIS:
        t0 = time.perf_counter()
        design = tsf.synthesize(plant, lyapunov="fuzzy", membership_rate="max", **opts)
        seconds = time.perf_counter() - t0
        cert = design.certificate
        phi = cert.bounds["fuzzy_lyapunov"]["phi_max"] if cert.verified else float("nan")
        print(f"{label:82s} {phi:8.3f} {'':5s} {seconds:7.1f} {cert.solve_seconds:8.2f} {cert.status}")
    print()
    print("the non-PDC law u = -F(h) X(h)^-1 x on the same pair (law='non-pdc'; convex, no multiplier search)")
    for label, opts in NON_PDC:
        t0 = time.perf_counter()
        design = tsf.synthesize(plant, lyapunov="fuzzy", membership_rate="max", law="non-pdc", **opts)
        seconds = time.perf_counter() - t0
        cert = design.certificate
        phi = cert.bounds["fuzzy_lyapunov"]["phi_max"] if cert.verified else float("nan")
        print(f"{label:82s} {phi:8.3f} {'':5s} {seconds:7.1f} {cert.solve_seconds:8.2f} {cert.status}")


if __name__ == "__main__":
    main()
