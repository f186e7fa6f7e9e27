"""A Van der Pol oscillator written as a user would (issue 26 item 4): ``factory = "vdp_plant:build"``.

x1' = x2, x2' = -x1 + mu (1 - x1^2) x2 + u; its quasi-LPV form has theta = x1^2, so that
A(theta) = [[0, 1], [-1, mu (1 - theta)]] and B = [0, 1]^T.
"""

import numpy as np

import tsfuzzy as tsf


def build(mu=1.0):
    """The plant and its quasi-LPV form (theta = x1^2 in [0, max x1^2] on the region)."""
    def f(t, x, u):
        return np.stack([x[..., 1], -x[..., 0] + mu * (1.0 - x[..., 0] ** 2) * x[..., 1] + u[..., 0]], -1)

    def bounds(region):
        lo, hi = region["x1"]
        return (0.0 if lo <= 0.0 <= hi else min(lo * lo, hi * hi)), max(lo * lo, hi * hi)

    theta = tsf.SchedulingVariable("theta", lambda x: np.asarray(x)[..., 0] ** 2, ("x1",), bounds=bounds,
                                   method="analytic", how="x1^2 is monotone in |x1|")
    A0 = np.array([[0.0, 1.0], [-1.0, mu]])
    A1 = np.array([[0.0, 0.0], [0.0, -mu]])
    lpv = tsf.QuasiLPV(A0, np.array([[0.0], [1.0]]), (A1,), (np.zeros((2, 1)),), (theta,), ("x1", "x2"), ("u",))
    return tsf.NonlinearPlant(f, ("x1", "x2"), ("u",)), lpv
