"""The inverted pendulum on a cart of Tanaka and Wang, the classic PDC benchmark."""

from __future__ import annotations

import numpy as np

from .base import NonlinearPlant

__all__ = ["inverted_pendulum", "pendulum_two_rule_model"]

G, M_POLE, M_CART, L = 9.8, 2.0, 8.0, 0.5
A_CONST = 1.0 / (M_POLE + M_CART)


def inverted_pendulum(g=G, m=M_POLE, M=M_CART, l=L) -> NonlinearPlant:
    """x1 angle from upright (rad), x2 angular velocity; u the force on the cart (N)::

        x2' = (g sin x1 - a m l x2^2 sin(2 x1) / 2 - a cos(x1) u) / (4 l / 3 - a m l cos^2 x1),  a = 1/(m + M)

    (Wang, Tanaka, Griffin 1996; g = 9.8, m = 2, M = 8, l = 0.5).
    """
    a = 1.0 / (m + M)

    def f(t, x, u):
        x1, x2 = x[..., 0], x[..., 1]
        den = 4 * l / 3 - a * m * l * np.cos(x1) ** 2
        dx2 = (g * np.sin(x1) - a * m * l * x2**2 * np.sin(2 * x1) / 2 - a * np.cos(x1) * u[..., 0]) / den
        return np.stack(np.broadcast_arrays(x2, dx2), axis=-1)

    return NonlinearPlant(f, ("theta", "omega"), ("F",), position_state="theta")


def pendulum_two_rule_model(beta_deg: float = 88.0):
    """Tanaka and Wang's two rules: about 0, and about +-88 degrees (beta = cos 88 deg).

    Rule 1: A1 = [[0, 1], [g / (4l/3 - a m l), 0]], B1 = [[0], [-a / (4l/3 - a m l)]]
    Rule 2: A2 = [[0, 1], [2g / (pi (4l/3 - a m l beta^2)), 0]], B2 = [[0], [-a beta / (4l/3 - a m l beta^2)]]

    Memberships: h1 = 1 - |x1| / 88 deg (clipped), h2 = 1 - h1. A local model: the
    blend is not the pendulum, so its certificate holds for the model.
    """
    from ..ts.model import TSModel

    a, m, l, g = A_CONST, M_POLE, L, G
    beta = np.cos(np.radians(beta_deg))
    A1 = np.array([[0, 1], [g / (4 * l / 3 - a * m * l), 0]])
    B1 = np.array([[0], [-a / (4 * l / 3 - a * m * l)]])
    A2 = np.array([[0, 1], [2 * g / (np.pi * (4 * l / 3 - a * m * l * beta**2)), 0]])
    B2 = np.array([[0], [-a * beta / (4 * l / 3 - a * m * l * beta**2)]])
    edge = np.radians(beta_deg)

    def h(x):
        h1 = np.clip(1 - np.abs(np.asarray(x)[..., 0]) / edge, 0.0, 1.0)
        return np.stack([h1, 1 - h1], axis=-1)

    ts = TSModel.from_matrices([A1, A2], [B1, B2], memberships=h, state_names=("theta", "omega"),
                               input_names=("F",), labels=["theta about 0", f"theta about +-{beta_deg:g} deg"])
    ts.kind = "local"
    ts.region = {"theta": (-edge, edge)}
    return ts


def pendulum_sector_model(theta_max: float, omega_max: float, g=G, m=M_POLE, M=M_CART, l=L):
    """Exact sector model of the pendulum on |x1| <= theta_max, |x2| <= omega_max.

    x2' = theta1 x1 + theta2 x2 + theta3 u with
    theta1 = g sin(x1) / (x1 den), theta2 = -a m l x2 sin(2 x1) / (2 den), theta3 = -a cos(x1) / den,
    den = 4l/3 - a m l cos^2 x1. Bounds: the range of each theta_k sampled on a
    201-point grid per premise, widened by L h / 2 (L a Lipschitz constant, h the
    spacing). L is the largest gradient found on an 801 x 201 grid, doubled:
    safe for these smooth functions, but an estimate, not a proof (the servo's
    theta has analytic bounds instead); the model's info says so.
    Returns (ts, plant).
    """
    from ..ts.construct import sector_model
    from ..ts.lpv import QuasiLPV, SchedulingVariable

    a = 1.0 / (m + M)
    den = lambda x1: 4 * l / 3 - a * m * l * np.cos(x1) ** 2
    sinc = lambda x1: np.sinc(x1 / np.pi)
    th1 = lambda x: g * sinc(x[..., 0]) / den(x[..., 0])
    th2 = lambda x: -a * m * l * x[..., 1] * np.sin(2 * x[..., 0]) / (2 * den(x[..., 0]))
    th3 = lambda x: -a * np.cos(x[..., 0]) / den(x[..., 0])
    # Lipschitz constants: max |grad| on a grid of the region, doubled (the functions are smooth there)
    x1 = np.linspace(-theta_max, theta_max, 801)
    x2 = np.linspace(-omega_max, omega_max, 201)
    X = np.stack(np.meshgrid(x1, x2, indexing="ij"), -1)
    lips = []
    for f in (th1, th2, th3):
        F = f(X)
        g1, g2 = np.gradient(F, x1, x2)
        lips.append(2.0 * float(np.max(np.abs(g1) + np.abs(g2))))
    names = ("theta", "omega")
    HOW = "sampled range + Lipschitz pad; L = 2 x the largest sampled gradient (an estimate)"
    sched = (SchedulingVariable("theta1", th1, ("theta",), lipschitz=lips[0], how=HOW),
             SchedulingVariable("theta2", th2, ("theta", "omega"), lipschitz=lips[1], how=HOW),
             SchedulingVariable("theta3", th3, ("theta",), lipschitz=lips[2], how=HOW))
    A0 = np.array([[0.0, 1.0], [0.0, 0.0]])
    Z = np.zeros((2, 2))
    E1, E2 = Z.copy(), Z.copy()
    E1[1, 0] = 1.0
    E2[1, 1] = 1.0
    Bu = np.array([[0.0], [1.0]])
    lpv = QuasiLPV(A0, np.zeros((2, 1)), (E1, E2, Z), (np.zeros((2, 1)), np.zeros((2, 1)), Bu), sched, names,
                   ("F",), notes="exact on the region: x2' = theta1 x1 + theta2 x2 + theta3 u")
    ts = sector_model(lpv, {"theta": (-theta_max, theta_max), "omega": (-omega_max, omega_max)})
    return ts, inverted_pendulum(g, m, M, l)
