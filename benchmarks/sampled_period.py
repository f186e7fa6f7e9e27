"""The longest certified sampling period against the exact limit of constant sampling.

For each loop: the exact limit T* under *constant* sampling (the first period at which the exactly
discretized closed loop e^{AT} - int_0^T e^{As} ds B K has spectral radius 1, found by a sweep and bisection),
and the longest period :func:`tsfuzzy.max_sampling_period` certifies for *every* sampling sequence with gaps
up to T (the input-delay approach; a sufficient condition, so it must stay below T*), with its time.

    python benchmarks/sampled_period.py
"""

from __future__ import annotations

import time

import numpy as np

import tsfuzzy as tsf
from tsfuzzy.certificates.families.sampled_data.sampled import held_spectral_radius


def exact_limit(A, B, K, t_max: float = 20.0) -> float:
    """The first T at which the exactly sampled loop's spectral radius reaches 1 (sweep, then bisection)."""
    Ts = np.linspace(1e-4, t_max, 4000)
    hi = next(T for T in Ts if held_spectral_radius(A, B, K, T) >= 1)
    lo = hi - (Ts[1] - Ts[0])
    for _ in range(50):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if held_spectral_radius(A, B, K, mid) < 1 else (lo, mid)
    return lo


def main() -> None:
    cases = [
        ("x' = u, u = -x(t_k)", [[0.0]], [[1.0]], [[1.0]]),
        ("x' = x + u, u = -3 x(t_k)", [[1.0]], [[1.0]], [[3.0]]),
        ("[[0, 1], [0, -0.1]], B = [0, 0.1], K = [3.75, 11.5]", [[0.0, 1.0], [0.0, -0.1]], [[0.0], [0.1]],
         [[3.75, 11.5]]),
        ("double integrator, K = [1, 1.5]", [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 1.5]]),
    ]
    print("| loop | exact limit, constant sampling (s) | certified, any gaps <= T (s) | ratio | time (s) |")
    print("|---|---|---|---|---|")
    for label, A, B, K in cases:
        A, B, K = (np.asarray(v, dtype=float) for v in (A, B, K))
        exact = exact_limit(A, B, K)
        t0 = time.perf_counter()
        found = tsf.max_sampling_period(tsf.TSModel.from_matrices([A], [B]), K)
        seconds = time.perf_counter() - t0
        print(f"| {label} | {exact:.4g} | {found.period:.4g} | {found.period / exact:.2f} | {seconds:.1f} |",
              flush=True)
    ts, _ = tsf.pendulum_sector_model(np.radians(60.0), 2.0)
    t0 = time.perf_counter()
    design = tsf.synthesize(ts, sampling_period=0.05, decay_rate=0.5)
    t_syn = time.perf_counter() - t0
    t0 = time.perf_counter()
    found = tsf.max_sampling_period(ts, design.gains, decay_rate=0.5)
    print(f"\nThe pendulum's 8-rule sector model: gains synthesized for T = 0.05 s with decay rate 0.5 in "
          f"{t_syn:.1f} s; the longest period they are certified for at that rate: {found.period:.4g} s "
          f"({time.perf_counter() - t0:.1f} s).")


if __name__ == "__main__":
    main()
