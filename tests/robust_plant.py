"""A plant with one uncertain parameter, written as a user would: ``factory = "robust_plant:build"`` (issue 22)."""

import numpy as np
import tsfuzzy as tsf

S1 = float(np.sin(1.0))


def h(x):
    x1 = np.asarray(x, dtype=float)[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.where(np.abs(x1) < 1e-8, 1.0, np.sin(x1) / np.where(x1 == 0, 1.0, x1))
    w = np.clip((q - S1) / (1.0 - S1), 0.0, 1.0)
    return np.stack([w, 1.0 - w], -1)


def build(a=1.0):
    """x1' = x2, x2' = a sin(x1) - x2 + u: exact on |x1| <= 1 with sin x1 = (h1 + h2 sin 1) x1."""
    A = [np.array([[0.0, 1.0], [a, -1.0]]), np.array([[0.0, 1.0], [a * S1, -1.0]])]
    ts = tsf.TSModel.from_matrices(A, [np.array([[0.0], [1.0]])], memberships=h, exact=True,
                                   region={"x1": (-1.0, 1.0), "x2": (-2.0, 2.0)}, state_names=["x1", "x2"])

    def dynamics(t, x, u):
        x = np.asarray(x, dtype=float)
        return np.stack([x[..., 1], a * np.sin(x[..., 0]) - x[..., 1] + np.asarray(u, dtype=float)[..., 0]], -1)

    return tsf.NonlinearPlant(dynamics, ("x1", "x2"), ("u",)), ts
