"""The largest membership rate phi certified on the Tanaka-Hori-Wang pair, by the form of the conditions.

A1 = [[-5, -4], [-1, -2]], A2 = [[-2, -4], [20, -2]], h1 = (1 + sin x1) / 2, the autonomous loop (no
common quadratic P exists). For each form: phi_max by bisection on log phi to 1 % (membership_rate="max"),
the number of LMIs of one solve, and the wall time of the certified call with phi = phi_max / 1.02 against
its solver time. The published values quoted in the issue (Lee & Kim 2014: 14.49; Tognetti, Oliveira &
Peres 2011: 15.37) are printed beside. Then the synthesis of PDC gains on the actuated pair (the pair
driving an unstable third state; no quadratic synthesis exists): phi_max per form, with the wall time of
the whole "max" search. Last, rate bounds per premise on a four-rule product model (the pair as the two
ends of premise 1, w1 = (1 + sin x1) / 2, and a second premise w2 = (1 + sin x2) / 2 adding
D2 = [[0, 0.5], [-1, 0]]): the largest phi of the analysis LMIs (bisection to 1 %, the level set and the
rate proof not run) per premise, against per rule, whose bound covers premise rates phi / 2 only
(|dh_j/dt| <= 2 phi for two premises).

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

    print()
    premise_rates()


def _product_model():
    from tsfuzzy.models.literature import THW2003_A1, THW2003_A2

    A1, A2 = np.array(THW2003_A1, dtype=float), np.array(THW2003_A2, dtype=float)
    lpv = tsf.QuasiLPV((A1 + A2) / 2, np.zeros((2, 1)), ((A1 - A2) / 2, np.array([[0.0, 0.5], [-1.0, 0.0]])),
                       (np.zeros((2, 1)),) * 2, (tsf.SchedulingVariable("s1", "sin(x1)", ("x1",)),
                                                 tsf.SchedulingVariable("s2", "sin(x2)", ("x2",))),
                       ("x1", "x2"), ("u",))
    return tsf.sector_model(lpv, {"x1": (-np.pi / 2, np.pi / 2), "x2": (-np.pi / 2, np.pi / 2)})


def premise_rates() -> None:
    from tsfuzzy.certificates.core.arguments import check_arguments
    from tsfuzzy.certificates.core.common import setup_for
    from tsfuzzy.certificates.families.fuzzy_lyapunov import fuzzy_lyapunov as fz
    from tsfuzzy.certificates.families.fuzzy_lyapunov.polynomial import PolynomialForm, search_polynomial

    ts = _product_model()
    K = np.zeros((1, 1, 2))
    setup = setup_for(ts, K, "wtg1996", 1)
    args = check_arguments(ts, synthesis=False, solver="CLARABEL", tolerance=1e-9, scale=True)
    bits = np.array(ts.premise_form.vertices)

    def holds(phi: float, per_premise: bool, form) -> bool:
        prob = dict(fz._problem(ts, K, setup, args), premise_bits=bits if per_premise else None)
        rates = np.full(bits.shape[1] if per_premise else ts.n_rules, phi)
        return search_polynomial(prob, rates, 1e-9, form)["found"] is not None

    def largest(per_premise: bool, form) -> float:
        lo, hi = 1e-3, 1e3
        if not holds(lo, per_premise, form):
            return 0.0
        while hi / lo > 1.01:
            mid = float(np.sqrt(lo * hi))
            lo, hi = (mid, hi) if holds(mid, per_premise, form) else (lo, mid)
        return lo

    print("rate bounds per premise on the four-rule product model: the largest phi of the LMIs")
    print(f"{'P(h)':24s} {'per rule':>9s} {'covers premise':>15s} {'per premise':>12s} {'s':>6s}")
    for g, d in ((1, 0), (2, 2), (3, 3)):
        t0 = time.perf_counter()
        rule, premise = largest(False, PolynomialForm(g, d)), largest(True, PolynomialForm(g, d))
        print(f"{f'degree {g}, Polya {d}':24s} {rule:9.3f} {rule / 2:15.3f} {premise:12.3f} "
              f"{time.perf_counter() - t0:6.1f}")


if __name__ == "__main__":
    main()
