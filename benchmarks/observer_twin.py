"""Output feedback against its state-feedback twin on the pendulum's exact sector model (|theta| <= 60 deg,
|omega| <= 2 rad/s), both synthesized with decay rate 0.5 1/s.

For each design: the largest starting angle at rest certified (for the observer-based ones with the
estimate started at zero, so that e(0) = x(0): the joint set z^T P z <= c along z0 = (x0, x0)), the gain
norms, the peak |u| of the true plant started there, and the synthesis time.

    python benchmarks/observer_twin.py
"""

from __future__ import annotations

import time

import numpy as np

import tsfuzzy as tsf


def largest_start(P: np.ndarray, level: float, joint: bool) -> float:
    """The largest |theta0| at rest (omega0 = 0) in the certified set."""
    d = np.array([1.0, 0.0, 1.0, 0.0]) if joint else np.array([1.0, 0.0])
    return float(np.sqrt(level / (d @ P @ d)))


def main() -> None:
    ts, plant = tsf.pendulum_sector_model(np.radians(60.0), 2.0)
    rows = []
    cases = [("state feedback (theta, omega)", {}), ("observer, theta measured", {"measured": ["theta"]}),
             ("observer, theta measured, premises estimated", {"measured": ["theta"], "premises": "estimated"}),
             ("observer, both measured", {"measured": ["theta", "omega"]})]
    for label, opts in cases:
        t0 = time.perf_counter()
        design = tsf.synthesize(ts, decay_rate=0.5, **opts)
        seconds = time.perf_counter() - t0
        cert = design.certificate
        if not design.verified:
            rows.append((label, "not certified", "-", "-", "-", f"{seconds:.1f}"))
            continue
        joint = bool(opts)
        theta0 = 0.999 * largest_start(cert.P, cert.region_of_attraction["level"], joint)
        law = tsf.ObserverPDC.from_design(design) if joint else tsf.PDC(ts, design.gains)
        sim = tsf.simulate(plant, law, 8.0, x0=[theta0, 0.0], n_points=2001)
        K = max(np.linalg.norm(k, 2) for k in design.gains)
        L = max(np.linalg.norm(l_, 2) for l_ in design.observer_gains) if joint else float("nan")
        rows.append((label, f"{theta0:.3f} rad ({np.degrees(theta0):.1f} deg)", f"{K:.1f}",
                     "-" if not joint else f"{L:.1f}", f"{np.abs(sim.u).max():.1f} N", f"{seconds:.1f}"))
    print("| design | largest certified start at rest | max ||K_j|| | max ||L_j|| | peak |u| from there | "
          "synthesis (s) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
