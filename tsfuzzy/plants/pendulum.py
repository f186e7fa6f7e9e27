"""The inverted pendulum on a cart of Tanaka and Wang, the classic PDC benchmark (physics only).

Its TS models (two local rules, the exact sector model) are in :mod:`tsfuzzy.models.pendulum`.
"""

from __future__ import annotations

import numpy as np

from .base import NonlinearPlant

__all__ = ["inverted_pendulum", "G", "M_POLE", "M_CART", "L", "A_CONST"]

#: Tanaka and Wang's values: gravity (m/s^2), pole mass, cart mass (kg), half pole length (m).
G, M_POLE, M_CART, L = 9.8, 2.0, 8.0, 0.5
A_CONST = 1.0 / (M_POLE + M_CART)


def inverted_pendulum(g: float = G, m: float = M_POLE, M: float = M_CART, l: float = L) -> NonlinearPlant:
    """x1 angle from upright (rad), x2 angular velocity; u the force on the cart (N)::

        x2' = (g sin x1 - a m l x2^2 sin(2 x1) / 2 - a cos(x1) u) / (4 l / 3 - a m l cos^2 x1),  a = 1/(m + M)

    (Wang, Tanaka, Griffin 1996; g = 9.8, m = 2, M = 8, l = 0.5).

    Parameters
    ----------
    g : float
        Gravity (m/s^2).
    m : float
        The pole's mass (kg).
    M : float
        The cart's mass (kg).
    l : float
        Half the pole's length (m).

    Returns
    -------
    NonlinearPlant
        States ``("theta", "omega")``, input ``("F",)``.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> plant = tsf.inverted_pendulum()
    >>> plant.state_names, plant.input_names
    (('theta', 'omega'), ('F',))
    >>> plant.dynamics(0.0, np.array([0.1, 0.0]), np.array([0.0])).round(4)
    array([0.    , 1.7235])
    """
    a = 1.0 / (m + M)

    def f(t, x, u):
        x1, x2 = x[..., 0], x[..., 1]
        den = 4 * l / 3 - a * m * l * np.cos(x1) ** 2
        dx2 = (g * np.sin(x1) - a * m * l * x2**2 * np.sin(2 * x1) / 2 - a * np.cos(x1) * u[..., 0]) / den
        return np.stack(np.broadcast_arrays(x2, dx2), axis=-1)

    return NonlinearPlant(f, ("theta", "omega"), ("F",), position_state="theta")
