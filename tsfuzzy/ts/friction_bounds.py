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
"""

from __future__ import annotations

import numpy as np

from ..friction.lugre import LuGre
from ..friction.static import CoulombViscous, Stribeck
from .model import TSModel

__all__ = ["friction_disturbance_model", "friction_bounds", "closed_loop_model", "pid_state_space"]


def friction_bounds(friction) -> dict:
    """{"w_max": ..., "delta_max": ...} of the module's derivation for this friction model."""
    if isinstance(friction, LuGre):
        return {"w_max": float(friction.Fs), "delta_max": float(friction.sigma1 * friction.Fs / friction.Fc)}
    if isinstance(friction, Stribeck):
        return {"w_max": float(friction.Fs), "delta_max": 0.0}
    if isinstance(friction, CoulombViscous):
        return {"w_max": float(friction.Fc), "delta_max": 0.0}
    raise TypeError(f"no friction bounds for {type(friction).__name__}")


def friction_disturbance_model(servo) -> TSModel:
    """The exact polytopic model of the servo in (e, v, i) with the friction as a bounded input.

    Rules: the vertices of delta (two for LuGre, one for static friction); no
    memberships (the gain is common); ``E`` and ``w_max`` from the bounds.
    Holds for trajectories that start with |sigma0 z(0)| <= Fs (e.g. at rest
    with z = 0). See the module notes for the derivation.
    """
    from ..plants.servo import Servo

    if not isinstance(servo, Servo):
        raise TypeError(f"friction_disturbance_model needs a Servo, got {type(servo).__name__}")
    fr, mo, m = servo.friction, servo.motor, float(servo.mass)
    b = friction_bounds(fr)
    damping = float(fr.sigma2) + (float(fr.sigma1) if isinstance(fr, LuGre) else 0.0)
    deltas = (-b["delta_max"], b["delta_max"]) if b["delta_max"] > 0 else (0.0,)
    As, labels = [], []
    for d in deltas:
        As.append(np.array([[0, 1, 0], [0, -(damping - d) / m, mo.Km / m], [0, -mo.a, -mo.b]], dtype=float))
        labels.append(f"delta={d:g}")
    B = np.array([[0], [0], [mo.c]], dtype=float)
    E = np.array([[0], [-1.0 / m], [0]])
    ts = TSModel.from_matrices(As, [B], None, state_names=("x", "v", "i"), input_names=("u",), labels=labels,
                               E=E, w_max=b["w_max"], exact=True)
    ts.kind = "friction-bounds"
    ts.info.update({"w_max": b["w_max"], "delta_max": b["delta_max"],
                    "derivation": "tsfuzzy.ts.friction_bounds: w = sigma0 z (|w| <= Fs), "
                                  "delta = sigma1 sigma0 z sgn(v) / g(v) (|delta| <= sigma1 Fs / Fc)",
                    "valid_for": "trajectories starting with |sigma0 z(0)| <= Fs; states (x - r, v, i)"})
    return ts


def pid_state_space(pid):
    """(Ac, Bc, Cc, Dc) of tsfuzzy.PID in error coordinates (no limit, no setpoint shaping).

    Controller states (I, yf - r); input e~ = x - r; u = Cc xc + Dc e~.
    """
    if pid.u_max is not None or pid.setpoint_filter or pid.setpoint_rate:
        raise ValueError("only an unsaturated PID without setpoint shaping is linear")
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


def closed_loop_model(ts: TSModel, *, gains=None, pid=None, sigma0: float | None = None) -> TSModel:
    """The autonomous closed loop of a friction-bounds model, as a polytope, for :func:`certify`.

    ``gains``: (m, 3) on (e, v, i), or (m, 4) / (r, m, 4) on (x, v, i, z) as
    rule-wise LQR gives for the LuGre servo. A gain on z feeds back
    w = sigma0 z: it moves into the disturbance matrix (E - B k_z / sigma0).
    Several gains (a PDC blend with unknown memberships) make every pair
    (delta vertex, gain) a vertex. ``pid``: a linear :class:`~tsfuzzy.PID`
    on the position, adding its two states. Certify the result with a zero
    gain: ``certify(cl, np.zeros((1, cl.n_states)))``.
    """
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
                    raise ValueError("gains on z need sigma0 to turn k_z z into k_z w / sigma0")
                kz = Kj[:, 3:]
                Kj = Kj[:, :3]
            for A, lab in zip(As, (r.label for r in ts.rules)):
                rules.append(A - B @ Kj)
                Es.append(E if kz is None else E - B @ kz / sigma0)
                labels.append(f"{lab}, gain {j + 1}")
        names = ts.state_names
    n = rules[0].shape[0]
    Es = np.array(Es)
    cl = TSModel.from_matrices(rules, [np.zeros((n, 1))], None, state_names=names, labels=labels,
                               E=Es, w_max=ts.w_max, exact=ts.exact)
    cl.kind = "friction-bounds closed loop"
    cl.info.update(ts.info)
    return cl
