"""Quadratic against parameter-dependent Lyapunov functions: the largest box each certifies.

The polytope A(p) = (1 - p) A1 + p A2, p in [0, s], for pairs of Hurwitz matrices with no common quadratic
Lyapunov function over the whole segment (Shorten & Narendra's criterion, as in
tests/test_parameter_dependent.py): :func:`tsfuzzy.largest_box` of the box p in [0, 1] about p = 0, with one
P (quadratic, which also covers p varying in time) and with P(alpha) of Pólya degree 0, 1 and 2 (constant p
only). Prints a Markdown table.

    python benchmarks/pdlf_box.py
"""

from __future__ import annotations

import time

import numpy as np

import tsfuzzy as tsf

PAIRS = {
    "pair 1": ([[-1.431, -1.827], [-0.033, -0.252]], [[-0.433, -2.297], [2.601, -2.965]]),
    "pair 2": ([[0.565, -3.734], [2.19, -0.662]], [[-5.178, 2.123], [3.354, -1.752]]),
    "pair 3": ([[-4.757, -2.507], [-0.42, -1.164]], [[1.239, -0.96], [3.772, -1.253]]),
}


def main() -> None:
    box = tsf.ParameterBox.of({"p": (0.0, 1.0)}, {"p": 0.0})
    print("| pair | quadratic (one P) | P(alpha), degree 0 | degree 1 | degree 2 | time (s) |")
    print("|---|---|---|---|---|---|")
    for name, (A1, A2) in PAIRS.items():
        A1, A2 = np.array(A1), np.array(A2)

        def model_of(b):
            lo, hi = b.interval("p")
            ends = sorted({lo, hi})
            return tsf.TSModel.from_matrices([(1 - p) * A1 + p * A2 for p in ends], [[[0.0], [1.0]]], uncertainty=b)

        t0 = time.perf_counter()
        cells = [tsf.largest_box(model_of, box, np.zeros((1, 2)), resolution=0.01).scale]
        for d in (0, 1, 2):
            cells.append(tsf.largest_box(model_of, box, np.zeros((1, 2)), resolution=0.01,
                                         lyapunov="parameter-dependent", degree=d).scale)
        text = ["none" if c is None else f"{c:.3f}" for c in cells]
        print(f"| {name} | " + " | ".join(text) + f" | {time.perf_counter() - t0:.1f} |", flush=True)


if __name__ == "__main__":
    main()
