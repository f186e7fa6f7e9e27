"""The friction servo as an exact polytopic model with a bounded disturbance.

No linear or PDC state feedback makes a setpoint of the LuGre servo
asymptotically stable: at v = 0 the load can only move by deflecting the
bristles, and the closed loop has a line of equilibria (stiction). What can
be certified is where the position ends up. Derivation, for the LuGre servo
with F = sigma0 z + sigma1 z' + sigma2 v and z' = v - theta z,
theta = sigma0 |v| / g(v)::

    m v' = Km i - sigma0 z - (sigma1 + sigma2) v + sigma1 theta z
         = Km i - (sigma1 + sigma2) v + delta(t) v - w(t),

    w     = sigma0 z                                     (the bristle force)
    delta = sigma1 (sigma0 z / g(v)) sgn(v)              (so that sigma1 theta z = delta v)

Bounds: |sigma0 z(t)| <= Fs for all t when it holds at t = 0 (the set is
invariant because g <= Fs; Canudas de Wit et al. 1995), hence |w| <= Fs and,
with g >= Fc, |delta| <= sigma1 Fs / Fc. With the position error e = x - r
the states (e, v, i) obey, exactly, for some delta(t) in
[-delta_max, delta_max] and |w(t)| <= Fs::

    e' = v,  v' = (Km i - (sigma1 + sigma2 - delta) v - w) / m,  i' = -a v - b i + c u.

The two rules are the vertices delta = -delta_max and +delta_max with
unknown weights (a polytope, common gain) and E = [0, -1/m, 0]^T,
w_max = Fs. For Stribeck (or Coulomb) friction, F = g(v) sgn(v) + sigma2 v,
the same form holds with delta = 0 (one rule) and w = g(v) sgn(v), |w| <= Fs.
An invariant-ellipsoid certificate of this model bounds the final position
error of the true plant, stiction included.

A moving setpoint (``setpoint_rate`` rho): with r' = rho s(t), |s(t)| <= 1,
e = x - r obeys e' = v - r', one more bounded disturbance with column
E2 = [-1, 0, 0]^T and bound rho. A certificate of that model bounds
|x(t) - r(t)| during a move of any length and at rest: from rest at the
setpoint (e = v = i = z = 0, inside the invariant ellipsoid) the error never
leaves it. :class:`SetpointRamp` is that setpoint (|r'| <= rho exactly).

A less conservative exact model on a velocity band (``velocity_bound``
vbar). The polytope above lets delta reach +sigma1 Fs / Fc, a negative
damping sigma1 + sigma2 - delta_max (-46 N s/m for the seed) that no clipped
amplifier can fight. But w and delta are one signal: sigma1 theta z =
phi w with phi = sigma1 |v| / g(v) in [0, sigma1 vbar / Fc] for |v| <= vbar, so::

    m v' = Km i - (sigma1 + sigma2) v - w~,   w~ = (1 - phi) w,
    |w~| <= Fs max(1, sigma1 vbar / Fc - 1)

exactly, with the full damping sigma1 + sigma2 and one rule. The model is the
plant on |v| <= vbar (its ``region``), so a certificate of it must keep its
ellipsoid inside that band (:mod:`tsfuzzy.certificates.families.saturated.saturation` does; the
default vbar = 2 Fc / sigma1 is the largest with |w~| <= Fs).
"""

from __future__ import annotations

import itertools
from dataclasses import fields
from typing import Any, Mapping

import numpy as np

from .._validation import check_real
from ..exceptions import ArgumentTypeError, ParameterError
from ..friction.lugre import LuGre
from ..friction.static import CoulombViscous, Stribeck
from ..plants.servo import Servo
from ..simulation.reference import Reference
from ..ts.model import Rule, TSModel
from ..ts.origin import ModelOrigin
from ..ts.uncertainty import ParameterBox

__all__ = ["friction_disturbance_model", "uncertain_vertices", "plant_record", "model_from_record", "friction_bounds", "closed_loop_model", "pid_state_space", "SetpointRamp",
           "FRICTION_BOUNDS_SCOPE"]

#: What a certificate of the bounded-friction model (or of its closed loop) is about.
FRICTION_BOUNDS_SCOPE = ("the true plant (LuGre/Stribeck friction as a bounded disturbance and uncertainty, exact), "
                         "for trajectories that start with |sigma0 z| <= Fs")


def friction_bounds(friction: Any) -> dict[str, float]:
    """{"w_max": ..., "delta_max": ...} of the module's derivation for this friction model."""
    if isinstance(friction, LuGre):
        return {"w_max": float(friction.Fs), "delta_max": float(friction.sigma1 * friction.Fs / friction.Fc)}
    if isinstance(friction, Stribeck):
        return {"w_max": float(friction.Fs), "delta_max": 0.0}
    if isinstance(friction, CoulombViscous):
        return {"w_max": float(friction.Fc), "delta_max": 0.0}
    raise ArgumentTypeError(f"no friction bounds for {type(friction).__name__}")


def friction_disturbance_model(servo: Servo, *, setpoint_rate: float | None = None,
                               velocity_bound: float | str | None = None,
                               uncertainty: Mapping[str, Any] | ParameterBox | None = None) -> TSModel:
    """The exact polytopic model of the servo in (e, v, i) with the friction as a bounded input.

    Rules: the vertices of delta (two for LuGre, one for static friction); no
    memberships (the gain is common); ``E`` and ``w_max`` from the bounds.
    Holds for trajectories that start with |sigma0 z(0)| <= Fs (e.g. at rest
    with z = 0). See the module notes for the derivation.

    Parameters
    ----------
    servo : Servo
    setpoint_rate : float, optional
        rho > 0 (m/s): the setpoint moves with |r'| <= rho, entering as a
        second disturbance (column [-1, 0, 0]^T, bound rho); e = x - r(t).
    velocity_bound : float or "auto", optional
        LuGre only: the exact one-rule model on |v| <= vbar (module notes),
        with ``region = {"v": (-vbar, vbar)}``; "auto" is vbar = 2 Fc / sigma1.
    uncertainty : mapping or ParameterBox, optional
        Plant parameters known to an interval, ``{"mass": (0.5, 2.0), "Fs":
        (10.0, 20.0)}``: the rules become the vertices of the box (see
        :func:`uncertain_vertices` for which parameters and why the vertices
        cover it), ``ts.uncertainty`` the :class:`~tsfuzzy.ParameterBox`.

    Returns
    -------
    TSModel
        ``kind="friction-bounds"``, states (x - r, v, i), exact, with ``origin`` saying that its
        certificate is one for the true servo.

    Raises
    ------
    ParameterError
        ``setpoint_rate`` not a positive finite number, or given with a plant that is not a Servo.
    ArgumentTypeError
        ``servo`` is not a Servo.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = friction_disturbance_model(tsf.Servo.seed("lugre"))
    >>> ts.n_rules, ts.state_names, float(ts.w_max[0])
    (2, ('x', 'v', 'i'), 15.0)
    >>> robust = friction_disturbance_model(tsf.Servo.seed("lugre"), velocity_bound="auto",
    ...                                     uncertainty={"mass": (0.5, 2.0), "Fs": (10.0, 20.0)})
    >>> robust.n_rules, float(robust.w_max[0]), robust.uncertainty.describe()
    (2, 20.0, 'mass in [0.5, 2], Fs in [10, 20]')
    """
    if uncertainty is not None:
        return uncertain_vertices(servo, uncertainty, setpoint_rate=setpoint_rate, velocity_bound=velocity_bound)
    if setpoint_rate is not None and not isinstance(servo, Servo):
        raise ParameterError(f"setpoint_rate={setpoint_rate!r} applies to a Servo (its position setpoint), got "
                             f"{type(servo).__name__}")
    if not isinstance(servo, Servo):
        raise ArgumentTypeError(f"friction_disturbance_model needs a Servo, got {type(servo).__name__}")
    rate = None
    if setpoint_rate is not None:
        try:
            rate = check_real("setpoint_rate", setpoint_rate, minimum=0.0, strict_minimum=True)
        except ParameterError:
            raise ParameterError(f"setpoint_rate={setpoint_rate!r} must be a positive finite number (the largest "
                                 "|dr/dt| of the setpoint, m/s); leave it None for a fixed setpoint") from None
    fr, mo, m = servo.friction, servo.motor, float(servo.mass)
    b = friction_bounds(fr)
    damping = float(fr.sigma2) + (float(fr.sigma1) if isinstance(fr, LuGre) else 0.0)
    deltas = (-b["delta_max"], b["delta_max"]) if b["delta_max"] > 0 else (0.0,)
    region = None
    vbar = _velocity_band(fr, velocity_bound)
    if vbar is not None:
        phi_max = float(fr.sigma1) * vbar / float(fr.Fc)
        b = {"w_max": float(fr.Fs) * max(1.0, phi_max - 1.0), "delta_max": 0.0}
        deltas = (0.0,)
        region = {"v": (-vbar, vbar)}
    B = np.array([[0], [0], [mo.c]], dtype=float)
    rules = [Rule(np.array([[0, 1, 0], [0, -(damping - d) / m, mo.Km / m], [0, -mo.a, -mo.b]], dtype=float), B,
                  f"delta={d:g}") for d in deltas]
    E = np.array([[0], [-1.0 / m], [0]])
    w_max: Any = b["w_max"]
    if rate is not None:
        E = np.array([[0.0, -1.0], [-1.0 / m, 0.0], [0.0, 0.0]])
        w_max = np.array([b["w_max"], rate])
    return TSModel(rules, state_names=("x", "v", "i"), input_names=("u",), kind="friction-bounds", exact=True,
                   region=region, E=E, w_max=w_max, info=_model_info(b, vbar, rate),
                   origin=ModelOrigin("friction_disturbance_model", "plant", FRICTION_BOUNDS_SCOPE))


#: Parameters that enter no matrix and no bound of the model (any value is covered, also varying in time), per
#: friction law. LuGre's sigma0 is not one: |sigma0 z| <= Fs is invariant for a constant sigma0 only (at rest z
#: stays, and a growing sigma0 multiplies the bristle force), so a box over it would not cover a drifting one.
_UNUSED = {LuGre: ("vs", "delta"), Stribeck: ("Fc", "vs", "delta"), CoulombViscous: ()}
#: The parameter whose upper end bounds the friction disturbance (monotone), per friction law.
_BOUND = {LuGre: "Fs", Stribeck: "Fs", CoulombViscous: "Fc"}


def uncertain_vertices(servo: Servo, uncertainty: Mapping[str, Any] | ParameterBox, *, setpoint_rate: float | None = None,
                       velocity_bound: float | str | None = None) -> TSModel:
    """The friction-bounds model whose rules are the vertices of a box of servo parameters.

    Which parameters, and why the vertices cover the box (the model is
    ``e' = v - r'``, ``v' = (Km i - (sigma1 + sigma2 - delta) v - w) / m``,
    ``i' = -a v - b i + c u``, with ``|w| <= w_max``):

    - ``mass``: A and E are affine in 1/m, and the interval of 1/m has the
      box's ends as its ends;
    - ``sigma2`` (the viscous coefficient): A is affine in it, and in
      ``delta`` and 1/m with the others held, so the matrices are multi-affine
      and the corners' convex hull holds every point's matrices;
    - ``Fs`` (``Fc`` for Coulomb friction): it enters only the disturbance
      bounds ``w_max`` and ``delta_max``, both increasing in it, so the
      model at the interval's upper end holds every smaller value (the
      disturbance sets are nested); the lower end is checked to give a
      friction law (Fs >= Fc);
    - parameters that enter nothing (LuGre's ``vs``, ``delta``; Stribeck's
      ``Fc``, ``vs``, ``delta``): any value is covered, also drifting (the
      bounds hold for any g(v) <= Fs).

    ``Fc`` and ``sigma1`` of LuGre friction set the velocity band and the
    shape of the bristle bound (not monotone in them), and ``sigma0`` enters
    the bristle bound's invariance (true for a constant sigma0 only): they
    are refused. The box must hold the servo's own values as its nominal
    point (the plant record, which ``tsfuzzy verify`` rebuilds the vertices
    from, is this servo).
    The rules are the product of the delta vertices and the corners of the
    (mass, sigma2) box, each with its own E; the certificate of one gain and
    one P at every vertex holds for the parameters constant or varying in
    the box.

    Raises
    ------
    ParameterError
        An unknown or refused parameter, an empty interval, a box whose
        nominal is not the servo's own value, or a corner that gives no
        friction law.
    """
    if not isinstance(servo, Servo):
        raise ArgumentTypeError(f"friction_disturbance_model needs a Servo, got {type(servo).__name__}")
    fr = servo.friction
    law = type(fr)
    nominal = {"mass": float(servo.mass), **{f.name: float(getattr(fr, f.name)) for f in fields(fr)
                                             if isinstance(getattr(fr, f.name), (int, float))}}
    box = uncertainty if isinstance(uncertainty, ParameterBox) else ParameterBox.of(uncertainty, nominal)
    for name, lo, hi, nom in zip(box.names, box.lower, box.upper, box.nominal):
        own = nominal.get(name)
        if own is not None and not (lo <= own <= hi and nom == own):
            raise ParameterError(f"uncertainty[{name!r}] = ({lo:g}, {hi:g}) (nominal {nom:g}) is not about this "
                                 f"servo's {name} = {own:g}: the box must hold the servo's own value as its nominal "
                                 "(the certificate and its plant record speak of this servo); build the servo with "
                                 "a value inside the box (Servo.with_parameters)")
    allowed = ("mass", "sigma2", _BOUND[law]) + _UNUSED[law]
    for name in box.names:
        if name not in allowed:
            why = ("it sets the velocity band and the bristle bound's shape, which are not monotone in it"
                   if name in ("Fc", "sigma1") else
                   "the bristle bound |sigma0 z| <= Fs holds for a constant sigma0 only, and a box covers "
                   "parameters that drift" if name == "sigma0" else "the model has no vertex form for it")
            raise ParameterError(f"uncertainty[{name!r}]: {why}; give it as a number (the servo's own) or use "
                                 f"one of {list(allowed)} for {law.__name__} friction")
    for corner in box.corners():  # every corner must be a servo (Fs >= Fc, sigma2 >= 0, mass > 0)
        try:
            servo.with_parameters(**corner)
        except ParameterError as exc:
            raise ParameterError(f"uncertainty: {exc}; narrow the box") from None
    bound = _BOUND[law]
    worst = {bound: box.interval(bound)[1]} if bound in box.names else {}
    shaped = [n for n in ("mass", "sigma2") if n in box.names]
    axes = [sorted(set(box.interval(n))) for n in shaped]
    corners = [dict(zip(shaped, point)) for point in itertools.product(*axes)]
    models = [friction_disturbance_model(servo.with_parameters(**worst, **at), setpoint_rate=setpoint_rate,
                                         velocity_bound=velocity_bound) for at in corners]
    first = models[0]
    rules, Es = [], []
    for at, ts in zip(corners, models):
        if not np.array_equal(ts.w_max, first.w_max) or ts.region != first.region:
            raise RuntimeError("internal: the vertices of an uncertainty box differ in their bounds")
        tag = ", ".join(f"{k}={v:g}" for k, v in at.items())
        for j, rule in enumerate(ts.rules):
            rules.append(Rule(rule.A, rule.B, f"{rule.label}, {tag}" if tag else rule.label))
            Es.append(np.asarray(ts.E_rules)[j])  # every friction-bounds model has a disturbance input
    info = dict(first.info, uncertainty=box.describe(),
                plant=plant_record(servo, setpoint_rate=setpoint_rate, velocity_bound=velocity_bound),
                vertices=f"the delta vertices times the corners of ({', '.join(shaped) or 'none'}); "
                         f"{bound} at its upper end {box.interval(bound)[1] if worst else getattr(fr, bound):g} "
                         "bounds the friction for every smaller value")
    return TSModel(rules, state_names=first.state_names, input_names=first.input_names, kind="friction-bounds",
                   exact=True, region=first.region, E=np.array(Es), w_max=first.w_max, info=info,
                   origin=first.origin, uncertainty=box)


def plant_record(servo: Servo, *, setpoint_rate: float | None = None,
                 velocity_bound: float | str | None = None) -> dict[str, Any]:
    """The servo and model options a robust model was built from, as JSON: what ``tsfuzzy verify`` rebuilds
    the box's vertices from (:func:`model_from_record`)."""
    fr = servo.friction
    return {"builder": "friction_disturbance_model", "law": type(fr).__name__, "mass": float(servo.mass),
            "friction": {f.name: getattr(fr, f.name) for f in fields(fr)},
            "motor": {f.name: float(getattr(servo.motor, f.name)) for f in fields(servo.motor)},
            "setpoint_rate": setpoint_rate, "velocity_bound": velocity_bound}


def model_from_record(record: Mapping[str, Any], box: ParameterBox) -> TSModel:
    """The model of :func:`plant_record`'s servo over ``box``, rebuilt (ParameterError if the record is not one)."""
    from ..friction import FRICTIONS
    from ..plants.motor import DCMotor

    try:
        law = {cls.__name__: cls for cls in FRICTIONS.values()}[record["law"]]
        servo = Servo(law(**record["friction"]), DCMotor(**record["motor"]), mass=float(record["mass"]))
        return friction_disturbance_model(servo, setpoint_rate=record["setpoint_rate"],
                                          velocity_bound=record["velocity_bound"], uncertainty=box)
    except (KeyError, TypeError, ValueError) as exc:
        raise ParameterError(f"the model's plant record gives no servo model: {type(exc).__name__}: {exc}") from None


def _velocity_band(fr, velocity_bound) -> float | None:
    """vbar of ``velocity_bound`` (None, "auto" = 2 Fc / sigma1, or a positive speed); LuGre only."""
    if velocity_bound is None:
        return None
    if not isinstance(fr, LuGre):
        raise ParameterError(f"velocity_bound={velocity_bound!r} applies to LuGre friction (the sigma1 term); "
                             f"this servo has {type(fr).__name__}, whose model has no such term")
    if isinstance(velocity_bound, str) and velocity_bound == "auto":
        return 2.0 * float(fr.Fc) / float(fr.sigma1)
    try:
        return check_real("velocity_bound", velocity_bound, minimum=0.0, strict_minimum=True)
    except ParameterError:
        raise ParameterError(f"velocity_bound={velocity_bound!r} must be a positive finite speed (m/s) "
                             "or 'auto'") from None


def _model_info(b, vbar, rate) -> dict[str, Any]:
    """The model's ``info``: the bounds used, the derivation and what trajectories it holds for."""
    info: dict[str, Any] = {
        "w_max": b["w_max"], "delta_max": b["delta_max"],
        "derivation": "tsfuzzy.models.friction_bounds: w = sigma0 z (|w| <= Fs), "
                      "delta = sigma1 sigma0 z sgn(v) / g(v) (|delta| <= sigma1 Fs / Fc)",
        "valid_for": "trajectories starting with |sigma0 z(0)| <= Fs; states (x - r, v, i)"}
    if vbar is not None:
        info.update({"velocity_bound": vbar,
                     "derivation": "tsfuzzy.models.friction_bounds: w~ = (1 - phi) sigma0 z, phi = sigma1 |v| / g(v) "
                                   "in [0, sigma1 vbar / Fc] (exact on |v| <= vbar; the certificate must keep "
                                   "its ellipsoid in that band)",
                     "valid_for": "trajectories starting with |sigma0 z(0)| <= Fs that stay in |v| <= vbar; "
                                  "states (x - r, v, i)"})
    if rate is not None:
        info.update({"setpoint_rate": rate,
                     "setpoint": "|dr/dt| <= setpoint_rate: second disturbance column [-1, 0, 0]^T "
                                 "(e' = v - r'); see SetpointRamp"})
    return info


class SetpointRamp(Reference):
    """The rate-limited setpoint a ``setpoint_rate`` certificate covers: from ``initial`` to ``final`` at ``rate``.

    r(t) = initial + sign(final - initial) min(rate (t - start), |final - initial|) for t >= start,
    so |r'(t)| <= rate everywhere (r' jumps at the ends of the ramp; its
    higher derivatives are reported as zero).

    Parameters
    ----------
    final : float
        The setpoint at the end of the move (m).
    rate : float
        The ramp's speed |r'| (m/s, > 0): at most the model's
        ``setpoint_rate`` for the certificate to cover the move.
    initial : float
        The setpoint before the move.
    start : float
        When the move starts (s).

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ramp = tsf.SetpointRamp(0.01, 0.045)
    >>> round(ramp.duration, 4), ramp(np.array([0.0, 0.1, 1.0])).tolist()
    (0.2222, [0.0, 0.0045, 0.01])
    """

    def __init__(self, final: float, rate: float, *, initial: float = 0.0, start: float = 0.0):
        self.final = check_real("final", final)
        self.rate = check_real("rate", rate, minimum=0.0, strict_minimum=True)
        self.initial = check_real("initial", initial)
        self.start = check_real("start", start)

    @property
    def duration(self) -> float:
        """Length of the move, |final - initial| / rate."""
        return abs(self.final - self.initial) / self.rate

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        step = self.final - self.initial
        tau = np.clip(t - self.start, 0.0, self.duration)
        r = self.initial + np.sign(step) * self.rate * tau
        moving = (t >= self.start) & (t < self.start + self.duration)
        dr = np.where(moving, np.sign(step) * self.rate, 0.0)
        z = np.zeros_like(r)
        return r, dr + 0.0 * r, z, z

    def scalar(self):
        a, s, T, sg, rate = self.initial, self.start, self.duration, float(np.sign(self.final - self.initial)), self.rate

        def f(t):
            tau = min(max(t - s, 0.0), T)
            return (a + sg * rate * tau, sg * rate if s <= t < s + T else 0.0, 0.0, 0.0)

        return f


def pid_state_space(pid: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(Ac, Bc, Cc, Dc) of tsfuzzy.PID in error coordinates (no limit, no setpoint shaping).

    Controller states (I, yf - r); input e~ = x - r; u = Cc xc + Dc e~.
    """
    if pid.u_max is not None or pid.setpoint_filter or pid.setpoint_rate:
        raise ParameterError("only an unsaturated PID without setpoint shaping is linear")
    kp, Ti, Td, N = pid.kp, pid.Ti, pid.Td, pid.N
    ki = 0.0 if not np.isfinite(Ti) else kp / Ti
    if Td > 0:
        Ac = np.array([[0.0, 0.0], [0.0, -N / Td]])
        Bc = np.array([[-ki], [N / Td]])
        Cc = np.array([[1.0, kp * N]])
        Dc = np.array([[-kp - kp * N]])
    else:
        Ac = np.zeros((2, 2))
        Bc = np.array([[-ki], [0.0]])
        Cc = np.array([[1.0, 0.0]])
        Dc = np.array([[-kp]])
    return Ac, Bc, Cc, Dc


def closed_loop_model(ts: TSModel, *, gains: Any = None, pid: Any = None, sigma0: float | None = None) -> TSModel:
    """The autonomous closed loop of a friction-bounds model, as a polytope, for :func:`certify`.

    ``gains``: (m, 3) on (e, v, i), or (m, 4) / (r, m, 4) on (x, v, i, z) as
    rule-wise LQR gives for the LuGre servo. A gain on z feeds back
    w = sigma0 z: it moves into the disturbance matrix (E - B k_z / sigma0).
    Several gains (a PDC blend with unknown memberships) make every pair
    (delta vertex, gain) a vertex. ``pid``: a linear :class:`~tsfuzzy.PID`
    on the position, adding its two states. Certify the result with a zero
    gain: ``certify(cl, np.zeros((1, cl.n_states)))``.

    Parameters
    ----------
    ts : TSModel
        A continuous-time friction-bounds model (:func:`tsfuzzy.friction_disturbance_model`).
    gains : array_like, optional
        The state-feedback gain(s) closing the loop, in one of the layouts above.
    pid : PID, optional
        A linear PID on the position instead of ``gains``.
    sigma0 : float, optional
        The bristle stiffness that turns a gain on z into one on w = sigma0 z
        (needed with a gain on z).

    Returns
    -------
    TSModel
        The closed loop as a polytope (no memberships) with its disturbance
        matrix, ready for :func:`tsfuzzy.certify` with a zero gain.
    """
    ts.require_continuous("closed_loop_model", "close the loop on the continuous-time model, then discretize it")
    As, B, E = ts.As, ts.Bs[0], ts.E
    rules, Es, labels = [], [], []
    if pid is not None:
        Ac, Bc, Cc, Dc = pid_state_space(pid)
        sel = np.array([[1.0, 0.0, 0.0]])
        for A, lab in zip(As, (r.label for r in ts.rules)):
            top = np.hstack([A + B @ Dc @ sel, B @ Cc])
            bottom = np.hstack([Bc @ sel, Ac])
            rules.append(np.vstack([top, bottom]))
            Es.append(np.vstack([E, np.zeros((2, E.shape[1]))]))
            labels.append(lab + ", PID")
        names = ts.state_names + ("pid.integral", "pid.y_filtered")
    else:
        K = np.asarray(gains, dtype=float)
        K = K[None] if K.ndim == 2 else K
        for j, Kj in enumerate(K):
            kz = None
            if Kj.shape[1] == 4:
                if sigma0 is None:
                    raise ParameterError("gains on z need sigma0 to turn k_z z into k_z w / sigma0")
                kz = Kj[:, 3:]
                Kj = Kj[:, :3]
            for A, lab in zip(As, (r.label for r in ts.rules)):
                rules.append(A - B @ Kj)
                Es.append(E if kz is None else E - B @ kz / sigma0)
                labels.append(f"{lab}, gain {j + 1}")
        names = ts.state_names
    n = rules[0].shape[0]
    origin = None if ts.origin is None else ModelOrigin("closed_loop_model", ts.origin.covers, ts.origin.scope,
                                                        ts.origin.note)
    return TSModel([Rule(A, np.zeros((n, 1)), lab) for A, lab in zip(rules, labels)], state_names=names,
                   kind="friction-bounds closed loop", E=np.array(Es), w_max=ts.w_max, exact=ts.exact,
                   info=dict(ts.info), origin=origin)
