"""Trade-off of the robust servo design: box size against setpoint rate, tube, gain norm and margin.

For each setpoint rate, the largest scaling of the box mass 0.5-2 kg x Fs 10-20 N about the seed's servo
(1 kg, 15 N) on which the saturated-loop synthesis (100 V clip, exact velocity-band model, one quadratic
Lyapunov function) certifies, by :func:`tsfuzzy.largest_box`; then the fixed gain of that box certified
again on a grid over it (:func:`tsfuzzy.robust_certification`, a consistency check: every point must pass).

    python benchmarks/robust_box.py [rates ...] [--grid N]
"""

from __future__ import annotations

import sys
import time

import numpy as np

import tsfuzzy as tsf


def main(argv: list[str]) -> None:
    grid_n = 5
    if "--grid" in argv:
        k = argv.index("--grid")
        grid_n = int(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    rates = [float(a) for a in argv] or [0.01, 0.02, 0.03]
    servo = tsf.Servo.seed("lugre")
    box = tsf.ParameterBox.of({"mass": (0.5, 2.0), "Fs": (10.0, 20.0)}, {"mass": 1.0, "Fs": 15.0})
    print("| rate (m/s) | scale | box proved | tube |x - r| (mm) | ||K|| (V/m) | verified margin | box search (s) "
          f"| grid {grid_n}x{grid_n} certified | grid (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for rate in rates:
        t0 = time.perf_counter()
        found = tsf.largest_box(lambda b: tsf.friction_disturbance_model(servo, setpoint_rate=rate,
                                                                         velocity_bound="auto", uncertainty=b),
                                box, saturation=100.0, output="x")
        t_box = time.perf_counter() - t0
        if not found.success:
            print(f"| {rate:g} | none | - | - | - | - | {t_box:.0f} | - | - |")
            continue
        cert, K = found.certificate, np.asarray(found.gains)
        tube = 1e3 * float(cert.bounds["outputs"]["x"])
        grid = {n: np.linspace(*found.box.interval(n), grid_n) for n in found.box.names}
        t0 = time.perf_counter()
        rmap = tsf.robust_certification(servo, K, grid, saturation=100.0, setpoint_rate=rate, velocity_bound="auto",
                                        explain=False)
        t_grid = time.perf_counter() - t0
        print(f"| {rate:g} | {found.scale:.3f} | {found.box.describe()} | {tube:.2f} | {np.linalg.norm(K):.3g} | "
              f"{cert.verified_margin:.2g} | {t_box:.0f} | {int(rmap.verified.sum())}/{rmap.verified.size} | "
              f"{t_grid:.0f} |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
