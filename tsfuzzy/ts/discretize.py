"""Zero-order-hold discretization of a continuous-time TS model, rule by rule.

Each rule x' = A_j x + B_j u (+ E_j w) held constant over a period T becomes
x(k+1) = Ad_j x(k) + Bd_j u(k) (+ Ed_j w(k)), with

    expm([[A, B], [0, 0]] T) = [[Ad, Bd], [0, I]]

(the matrix exponential of the augmented matrix, e.g. Franklin, Powell &
Workman, "Digital Control of Dynamic Systems", 3rd ed., sec. 4.3.3). The
memberships are kept as functions of the sampled state x(k).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from .._validation import check_real, renamed_keywords
from ..exceptions import ArgumentTypeError, ParameterError
from .model import Rule, TSModel
from .origin import ModelOrigin

__all__ = ["discretize", "zoh"]


def zoh(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization (Ad, Bd) of x' = A x + B u at period T.

    Parameters
    ----------
    A, B : ndarray
        (n, n) and (n, m).
    T : float
        Sampling period in s.

    Returns
    -------
    Ad, Bd : ndarray
        exp(A T) and int_0^T exp(A s) ds B, from one exponential of the augmented matrix.

    Examples
    --------
    >>> Ad, Bd = zoh(np.array([[0.0]]), np.array([[1.0]]), 0.5)   # an integrator
    >>> float(Ad[0, 0]), float(Bd[0, 0])
    (1.0, 0.5)
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n], aug[:n, n:] = A, B
    phi = expm(aug * T)
    return phi[:n, :n], phi[:n, n:]


def _finite(pair: tuple[np.ndarray, np.ndarray], T: float, label: str) -> tuple[np.ndarray, np.ndarray]:
    """``pair`` when every entry is finite; else ParameterError: the period overflows the matrix exponential."""
    if all(np.all(np.isfinite(M)) for M in pair):
        return pair
    raise ParameterError(f"dt={T!r} s is too long for rule {label!r}: exp(A dt) overflows (its entries exceed the "
                         f"largest float, {np.finfo(float).max:.3g}), since an unstable or fast mode grows by "
                         "exp(lambda T) over one period; give a sampling period shorter than the model's time "
                         "constants")


@renamed_keywords(T="dt", sampling_time="dt")
def discretize(ts: TSModel, dt: float) -> TSModel:
    """The discrete-time TS model of ``ts`` sampled with a zero-order hold at period ``dt``.

    Every rule (A_j, B_j) becomes (Ad_j, Bd_j) by :func:`zoh`; a disturbance
    input E_j is discretized with the rule's A_j in the same way (w held over
    the period); the memberships, region, pairs and names are kept, and the
    model's ``dt`` is the sampling period. :func:`tsfuzzy.certify` and
    :func:`tsfuzzy.synthesize` then give discrete-time certificates
    (:mod:`tsfuzzy.certificates.families.discrete.discrete`).

    Parameters
    ----------
    ts : TSModel
        A continuous-time model (``dt`` None).
    dt : float
        Sampling period in s, > 0 (python-control's name; ``T=`` is refused with a message).

    Returns
    -------
    TSModel
        Not exact, whatever ``ts`` was: see the Notes.

    Raises
    ------
    ArgumentTypeError
        ``ts`` is not a TS model.
    ParameterError
        ``dt`` not a positive finite number, so long that a rule's exponential
        overflows, or ``ts`` already discrete-time.

    Notes
    -----
    Each rule's discretization is exact for that rule's linear system, but
    the blend sum_j h_j(x(k)) (Ad_j x(k) + Bd_j u(k)) is an approximation of
    the sampled nonlinear plant: it freezes the memberships at their value at
    the sample over the whole period (and blending the exponentials is not
    the exponential of the blend). A certificate of the discretized model
    therefore covers the discretized TS model, not the continuous plant; the
    sampled-data loop is validated by simulating the continuous plant under
    the sampled law (``tsf.simulate(..., dt=dt)``).

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    >>> d = tsf.discretize(ts, 0.1)
    >>> d.dt, np.round(d.rules[0].B.ravel(), 6).tolist()
    (0.1, [0.005, 0.1])
    """
    if not isinstance(ts, TSModel):
        raise ArgumentTypeError(f"discretize needs a TSModel, got {type(ts).__name__} (a control.StateSpace: "
                                "TSModel.from_matrices([sys]) first, or control.c2d)")
    if ts.dt is not None:
        raise ParameterError(f"this TS model is already discrete-time (dt={ts.dt:g} s); "
                             "discretize the continuous-time model")
    box = getattr(ts, "uncertainty", None)
    if box is not None:
        raise ParameterError(f"this model's rules are the vertices of the box {box.describe()}; the "
                             "zero-order hold of a vertex is not a vertex of the sampled box (e^(A T) is not "
                             "affine in A), so its discretization would not cover the box: certify the continuous "
                             "model")
    T = check_real("dt", dt, minimum=0.0, strict_minimum=True)
    rules, Es = [], []
    for j, rule in enumerate(ts.rules):
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused by name just below
            Ad, Bd = _finite(zoh(rule.A, rule.B, T), T, rule.label)
            if ts.E_rules is not None:
                Es.append(_finite(zoh(rule.A, ts.E_rules[j], T), T, rule.label)[1])
        rules.append(Rule(Ad, Bd, rule.label))
    E = None if ts.E is None else (np.array(Es) if np.ndim(ts.E) == 3 or len(Es) > 1 else Es[0])
    scope = (f"the discretized TS model only (zero-order hold at T = {T:g} s, memberships frozen over each "
             "period): not the continuous plant")
    origin = ModelOrigin("discretize", "model", scope,
                         "the certificate is of the discretized TS model; the continuous plant under the sampled "
                         "law is validated by simulation (simulate(..., dt=T)), not certified")
    info = dict(ts.info, discretized={"sampling_time": T, "method": "zero-order hold per rule",
                                      "from_kind": ts.kind})
    return TSModel(rules, state_names=ts.state_names, input_names=ts.input_names,
                   memberships=ts._memberships, kind=ts.kind, exact=False, region=ts.region,
                   pairs=ts.pairs if ts.has_memberships else None, max_active=ts.max_active,
                   structure_source="given" if ts.structure_given else "derived",
                   E=E, w_max=ts.w_max, info=info, origin=origin, dt=T)
