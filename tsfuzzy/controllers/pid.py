"""PID position control with the seed's sign corrected (seed eq. 6)."""

from __future__ import annotations

import numpy as np

from .._backend import NUMPY, SCALAR
from .._validation import check_parameter
from .base import Controller
from ..exceptions import ParameterError

__all__ = ["PID"]


class PID(Controller):
    """PID with derivative on the filtered measurement, anti-windup and setpoint shaping.

    ::

        e  = r_s - y                      (r_s: the shaped setpoint, y: the measured position)
        u  = sat( kp e + I - kp Td N (y - y_f) )
        I' = (kp / Ti) e + (u - u_unsat) / Tt        (back-calculation, only with u_max)
        y_f' = N (y - y_f) / Td                      (first-order derivative filter)

    **Difference from the seed.** The seed's eq. (6) writes e = x1 - x_d with
    u = kp(e + ...), which for kp > 0 pushes the position away from the
    setpoint (positive feedback). Here e = x_d - x. The derivative acts on the
    filtered measurement instead of on e, so that a setpoint step gives no
    derivative kick.

    **The seed's "compensator of the set value".** ``setpoint_rate`` (m/s)
    makes the setpoint a ramp of that slope (a rate limiter with a 1 ms
    smoothing), ``setpoint_filter`` (s) passes it through a first-order
    prefilter of that time constant; both start at the initial position.

    Parameters
    ----------
    kp : float
        Proportional gain (V/m for the servo).
    Ti : float
        Integral time in s (``inf`` for none).
    Td : float
        Derivative time in s (0 for none).
    N : float
        Derivative filter: the filter time constant is Td / N.
    u_max : float, optional
        Output limit |u| <= u_max, with back-calculation anti-windup.
    Tt : float, optional
        Anti-windup tracking time (default sqrt(Ti Td), or Ti without Td).
    measure : str
        The plant state fed back (default the plant's position).
    setpoint_filter : float, optional
        Time constant (s) of a first-order prefilter on the setpoint.
    setpoint_rate : float, optional
        Slope (m/s) of the ramp the setpoint is turned into.
    """

    def __init__(self, kp: float, Ti: float = np.inf, Td: float = 0.0, *, N: float = 10.0,
                 u_max: float | None = None, Tt: float | None = None,
                 setpoint_filter: float | None = None, setpoint_rate: float | None = None,
                 measure: str | None = None):
        own = "PID"
        self.kp = check_parameter("kp", kp, owner=own)
        Ti = float(Ti)
        if not Ti > 0:
            raise ParameterError(f"PID: Ti must be > 0 (inf for no integral action), got {Ti!r}")
        self.Ti = Ti
        self.Td = check_parameter("Td", Td, nonnegative=True, owner=own)
        self.N = check_parameter("N", N, positive=True, owner=own)
        self.u_max = None if u_max is None else check_parameter("u_max", u_max, positive=True, owner=own)
        tt: float | np.ndarray | None = Tt
        if tt is None:
            tt = np.sqrt(Ti * self.Td) if (self.Td > 0 and np.isfinite(Ti)) else (Ti if np.isfinite(Ti) else 1.0)
        self.Tt = check_parameter("Tt", tt, positive=True, owner=own)
        self.setpoint_filter = (None if setpoint_filter is None else
                                check_parameter("setpoint_filter", setpoint_filter, positive=True, owner=own))
        self.setpoint_rate = (None if setpoint_rate is None else
                              check_parameter("setpoint_rate", setpoint_rate, positive=True, owner=own))
        self.measure = measure
        self.n_states = 4
        self.state_names = ("integral", "y_filtered", "r_ramp", "r_filtered")

    def bind(self, plant):
        bound = super().bind(plant)
        bound._iy = plant.index(self.measure or plant.position_state)
        return bound

    def initial_state(self, x0, ref0):
        y0 = np.asarray(x0, dtype=float)[..., self._iy]
        r0 = np.broadcast_to(np.asarray(ref0[0], dtype=float), y0.shape)
        start = y0 if (self.setpoint_rate or self.setpoint_filter) else r0
        return np.stack([np.zeros_like(y0), y0, start, start], axis=-1)

    def _law(self, y, xc, r, xp):
        """(u, [I', yf', r_ramp', r_filtered']) from the measurement, controller states and setpoint."""
        I, yf, rr, rf = xc
        r_ramp = rr if self.setpoint_rate else r
        r_s = rf if self.setpoint_filter else r_ramp
        e = r_s - y
        D = -self.kp * self.N * (y - yf) if self.Td > 0 else 0.0 * y
        v = self.kp * e + I + D
        u = v if self.u_max is None else xp.clip(v, -self.u_max, self.u_max)
        dI = self.kp / self.Ti * e + (u - v) / self.Tt
        dyf = self.N * (y - yf) / self.Td if self.Td > 0 else 0.0 * y
        if self.setpoint_rate:
            rate, tau = self.setpoint_rate, 1e-3  # a rate limiter with a 1 ms smoothing
            dramp = rate * xp.clip((r - rr) / (rate * tau), -1.0, 1.0)
        else:
            dramp = 0.0 * y
        dfilt = (r_ramp - rf) / self.setpoint_filter if self.setpoint_filter else 0.0 * y
        return u, (dI, dyf, dramp, dfilt)

    def _vector_law(self, x, xc, ref):
        y = np.asarray(x)[..., self._iy]
        return self._law(y, [xc[..., k] for k in range(4)], np.asarray(ref[0], dtype=float), NUMPY)

    def output(self, t, x, xc, ref):
        return self._vector_law(x, xc, ref)[0][..., None]

    def derivative(self, t, x, xc, ref):
        rates = self._vector_law(x, xc, ref)[1]
        return np.stack(np.broadcast_arrays(*rates), axis=-1)

    def scalar_law(self):
        """Float-only ``f(t, x, xc, ref) -> ([u], [xc rates])`` for one fast trajectory."""
        iy, law = self._iy, self._law

        def f(t, x, xc, ref):
            u, rates = law(x[iy], xc, ref[0], SCALAR)
            return [u], list(rates)

        return f
