"""The seed's position servo (eq. 5) and the friction mass of the classic experiments (physics only).

Their exact quasi-LPV forms (LuGre friction) are in :mod:`tsfuzzy.models.servo` (``tsf.quasi_lpv(plant)``).
"""

from __future__ import annotations

import numpy as np

from .._backend import NUMPY, SCALAR
from .._validation import check_parameter
from ..friction.lugre import LuGre
from ..friction import FRICTIONS
from ..friction.static import CoulombViscous, Stribeck
from .base import Plant
from .motor import DCMotor
from ..exceptions import ArgumentTypeError, ParameterError

__all__ = ["Servo", "FrictionMass"]

_FRICTIONS = (CoulombViscous, Stribeck, LuGre)


def _check_friction(friction, owner):
    if not isinstance(friction, _FRICTIONS):
        raise ArgumentTypeError(
            f"{owner}: friction must be CoulombViscous, Stribeck or LuGre, got {type(friction).__name__}"
        )
    return friction


class _FrictionPlant(Plant):
    """Shared part: x' = v, m v' = drive - F(v, z), z' = LuGre (if any).

    The right-hand side is written once, component by component
    (:meth:`_rates`), for numpy arrays (batches) and for plain floats
    (:meth:`scalar_dynamics`, one fast trajectory).
    """


    def __init__(self, friction, mass: float):
        self.friction = _check_friction(friction, type(self).__name__)
        self.mass = check_parameter("mass", mass, positive=True, owner=type(self).__name__)
        self.has_bristles = isinstance(friction, LuGre)

    def _drive(self, comps, u0):
        """The force pushing the load, from the state components and the first input."""
        raise NotImplementedError

    def _friction(self, comps, u0, xp):
        v = comps[1]
        if self.has_bristles:
            return self.friction.force(v, comps[-1], xp=xp)
        applied = self._drive(comps, u0) if self.friction.karnopp_velocity is not None else None
        return self.friction.force(v, applied=applied, xp=xp)

    def _extra_rates(self, comps, u0):
        return ()

    def _rates(self, comps, u0, xp):
        """(x', v', [i'], [z']) from the state components and the first input."""
        v = comps[1]
        F = self._friction(comps, u0, xp)
        rates = [v, (self._drive(comps, u0) - F) / self.mass, *self._extra_rates(comps, u0)]
        if self.has_bristles:
            rates.append(self.friction.internal_rate(v, comps[-1], xp=xp))
        return rates

    def dynamics(self, t, x, u):
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        comps = [x[..., k] for k in range(self.n_states)]
        rates = self._rates(comps, u[..., 0], NUMPY)
        return np.stack(np.broadcast_arrays(*rates), axis=-1)

    def scalar_dynamics(self):
        """A float-only ``f(t, x_list, u_list) -> list`` (None for parameter batches)."""
        if np.ndim(self.mass) or any(np.ndim(getattr(self.friction, a, 0.0)) for a in ("sigma0", "Fc", "Fs")):
            return None
        rates = self._rates
        return lambda t, x, u: rates(x, u[0], SCALAR)

    def friction_force(self, x, u=None):
        x = np.asarray(x, dtype=float)
        if u is None:
            u = np.zeros(x.shape[:-1] + (1,))
        comps = [x[..., k] for k in range(self.n_states)]
        return self._friction(comps, np.asarray(u, dtype=float)[..., 0], NUMPY)

    @property
    def state_scale(self):
        """Typical magnitude of each state, used for absolute tolerances."""
        scale = {"x": 1e-2, "v": 1e-2, "i": 1.0, "z": float(np.max(self.friction.Fs)) /
                 float(np.max(getattr(self.friction, "sigma0", 1.0)))}
        return np.array([scale[s] for s in self.state_names])


class Servo(_FrictionPlant):
    """DC-motor position servo with friction: seed eq. (5), generalized with the load's mass.

    States ``("x", "v", "i", "z")`` with LuGre friction, ``("x", "v", "i")``
    otherwise; one input u in volts::

        x' = v
        m v' = Km i - F(v, z)
        i' = -a v - b i + c u
        z' = v - sigma0 |v| z / g(v)        (LuGre only)

    The seed's eq. (5) is the case m = 1 with its typo in z' (see
    :class:`~tsfuzzy.LuGre`).

    Parameters
    ----------
    friction : CoulombViscous, Stribeck or LuGre
    motor : DCMotor
    mass : float
        Load mass in kg (default 1, as in the seed).
    """

    def __init__(self, friction, motor: DCMotor, mass: float = 1.0):
        super().__init__(friction, mass)
        if not isinstance(motor, DCMotor):
            raise ArgumentTypeError(f"Servo: motor must be a DCMotor, got {type(motor).__name__}")
        self.motor = motor
        self.state_names = ("x", "v", "i", "z") if self.has_bristles else ("x", "v", "i")
        self.input_names = ("u",)

    @classmethod
    def seed(cls, friction: str = "lugre", mass: float = 1.0) -> "Servo":
        """The seed's servo with Table 1 values; ``friction`` is "lugre" or "stribeck"."""
        try:
            fr = FRICTIONS[friction.lower()].seed()  # type: ignore[attr-defined]
        except KeyError:
            raise ParameterError(f"friction must be one of {sorted(FRICTIONS)}, got {friction!r}") from None
        return cls(fr, DCMotor.seed(), mass=mass)

    def with_parameters(self, **values: float) -> "Servo":
        """This servo with some parameters replaced: ``mass`` or fields of its friction law.

        Examples
        --------
        >>> import tsfuzzy as tsf
        >>> s = tsf.Servo.seed("lugre").with_parameters(mass=2.0, Fs=20.0)
        >>> s.mass, s.friction.Fs
        (2.0, 20.0)

        Raises
        ------
        ParameterError
            A value the servo or its friction law refuses (a mass <= 0, Fs < Fc, an unknown name).
        """
        from dataclasses import fields, replace

        known = {f.name for f in fields(self.friction)}
        unknown = sorted(set(values) - known - {"mass"})
        if unknown:
            raise ParameterError(f"unknown servo parameter {unknown[0]!r}; known: {['mass', *sorted(known)]}")
        friction = {k: float(v) for k, v in values.items() if k != "mass"}
        try:
            fr = replace(self.friction, **friction) if friction else self.friction
            return Servo(fr, self.motor, mass=float(values.get("mass", self.mass)))
        except ValueError as exc:
            at = ", ".join(f"{k} = {v:g}" for k, v in values.items())
            raise ParameterError(f"the parameters ({at}) give no servo: {' '.join(str(exc).split())}") from None

    def _drive(self, comps, u0):
        return self.motor.Km * comps[2]

    def _extra_rates(self, comps, u0):
        mo = self.motor
        return (-mo.a * comps[1] - mo.b * comps[2] + mo.c * u0,)

    def jacobian(self, x, u):
        """Analytic (A, B) = (df/dx, df/du); sgn's jump at v = 0 (and a Karnopp band) is left out."""
        x = np.asarray(x, dtype=float)
        n = self.n_states
        shape = np.broadcast_shapes(x.shape[:-1], np.shape(u)[:-1])
        A = np.zeros(shape + (n, n))
        B = np.zeros(shape + (n, 1))
        v = x[..., 1]
        m, mo, fr = self.mass, self.motor, self.friction
        A[..., 0, 1] = 1.0
        A[..., 2, 1] = -mo.a
        A[..., 2, 2] = -mo.b
        B[..., 2, 0] = mo.c
        A[..., 1, 2] = mo.Km / m
        if self.has_bristles:
            z = x[..., 3]
            theta, slope = fr.theta_and_slope(v)
            dzdv = 1.0 - slope * z
            dzdz = -theta
            A[..., 3, 1] = dzdv
            A[..., 3, 3] = dzdz
            A[..., 1, 1] = -(fr.sigma1 * dzdv + fr.sigma2) / m
            A[..., 1, 3] = -(fr.sigma0 + fr.sigma1 * dzdz) / m
        else:
            A[..., 1, 1] = -fr.force_slope(v) / m
        return A, B


class FrictionMass(_FrictionPlant):
    """A mass pushed by a force input u (N) against friction.

    States ``("x", "v", "z")`` with LuGre friction, ``("x", "v")`` otherwise:
    x' = v, m v' = u - F(v, z), z' as in LuGre. The set-up of the classic
    LuGre experiments (Canudas de Wit et al. 1995).

    Parameters
    ----------
    friction : CoulombViscous, Stribeck or LuGre
        The friction law F; a :class:`~tsfuzzy.LuGre` law adds its bristle state z.
    mass : float
        The moving mass m in kg (> 0).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> tsf.FrictionMass(tsf.LuGre.seed(), mass=2.0).state_names
    ('x', 'v', 'z')
    >>> tsf.FrictionMass(tsf.CoulombViscous(Fc=1.0, sigma2=0.5)).state_names
    ('x', 'v')
    """

    def __init__(self, friction, mass: float = 1.0):
        super().__init__(friction, mass)
        self.state_names = ("x", "v", "z") if self.has_bristles else ("x", "v")
        self.input_names = ("F",)

    def _drive(self, comps, u0):
        return u0
