"""Observer-based PDC: a TS observer estimates the state from y = C x, and the PDC law acts on the estimate."""

from __future__ import annotations

import numpy as np

from .._validation import check_finite_array, check_matrix
from ..exceptions import ParameterError, ShapeError
from .base import Controller, StateFeedback

__all__ = ["ObserverPDC"]


class ObserverPDC(StateFeedback):
    """u = -sum_k g_k K_k x_hat, with x_hat' = sum_j g_j (A_j x_hat + B_j u + L_j (y - C x_hat)).

    The controller reads the plant only through y = C (x - x_ref(r)) (the
    TS model's coordinates, as :class:`~tsfuzzy.PDC`); its own states are the
    estimate x_hat, integrated by :func:`tsfuzzy.simulate` with the plant's.
    The weights g: each rule i is a pair (m, e) of a measured and an estimated
    premise index (``premises``), and g_(m,e) = mu_m nu_e with mu the
    marginal of h over e at x_tilde = x_hat + C^+ (y - C x_hat) (the estimate
    with its measured components replaced by the measurement: mu(x_tilde) =
    mu(x) when mu depends on measured states only), and nu the marginal over
    m at the estimate clipped into the model's region (so that g stays in the
    simplex, as the certificate assumes of the estimated factors).

    Parameters
    ----------
    ts : TSModel
    gains : array_like
        (r, m, n) or (m, n) PDC gains.
    observer_gains : array_like
        (r, n, p) or (n, p) observer gains L_j.
    measured : array_like
        (p, n) output matrix C (or the certificate's record, ``cert.bounds["observer"]["C"]``).
    premises : {"measured", "estimated"} or dict
        Every rule measured, every rule estimated, or the certificate's record
        ``cert.bounds["observer"]["rule_premises"]`` ({"measured": [m_i], "estimated": [e_i]}): required,
        and it must be the certificate's (:meth:`from_design` takes it from there), since a law that computes
        its weights otherwise is not the one certified.
    initial_estimate : array_like, optional
        x_hat(0) (n,), in the model's coordinates; default 0 (the estimate starts at the equilibrium, so
        the initial error is the initial state).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    >>> law = tsf.ObserverPDC(ts, [[1.0, 2.0]], [[4.0], [4.0]], measured=[[1.0, 0.0]], premises="measured")
    >>> law.n_states, law.state_names
    (2, ('x1_hat', 'x2_hat'))
    """

    def __init__(self, ts, gains, observer_gains, *, measured, premises, initial_estimate=None):
        n, m, r = ts.n_states, ts.n_inputs, ts.n_rules
        K = check_finite_array("gains", gains)
        K = K[None] if K.ndim == 2 else K
        if K.ndim != 3 or K.shape[1:] != (m, n) or K.shape[0] not in (1, r):
            raise ShapeError(f"gains must have shape ({r}, {m}, {n}) or ({m}, {n}), found {np.shape(gains)}")
        C = check_matrix("measured (the output matrix C)", check_finite_array("measured", measured), (None, n))
        p = C.shape[0]
        L = check_finite_array("observer_gains", observer_gains)
        L = L[None] if L.ndim == 2 else L
        if L.ndim != 3 or L.shape[1:] != (n, p) or L.shape[0] not in (1, r):
            raise ShapeError(f"observer_gains must have shape ({r}, {n}, {p}) or ({n}, {p}), found "
                             f"{np.shape(observer_gains)}")
        if isinstance(premises, dict):
            mu, nu = (np.asarray(premises.get(k, ()), dtype=int) for k in ("measured", "estimated"))
        elif premises in ("measured", "estimated"):
            mu, nu = (np.arange(r), np.zeros(r, int)) if premises == "measured" else (np.zeros(r, int), np.arange(r))
        else:
            raise ParameterError(f"premises must be 'measured', 'estimated' or a rule_premises record, got "
                                 f"{premises!r}")
        if mu.shape != (r,) or nu.shape != (r,):
            raise ParameterError(f"premises: one (measured, estimated) index pair per rule ({r}) needed")
        pairs = set(zip(mu.tolist(), nu.tolist()))
        if min(mu.min(), nu.min()) < 0 or len(pairs) != r or (mu.max() + 1) * (nu.max() + 1) != r:
            raise ParameterError(f"premises: the rules' (measured, estimated) indices must be every pair of "
                                 f"{mu.max() + 1} x {nu.max() + 1} indices >= 0 once, got {sorted(pairs)}")
        self._mu = np.eye(int(mu.max()) + 1)[mu]  # (r, rm): rule i -> its measured index
        self._nu = np.eye(int(nu.max()) + 1)[nu]
        if r > 1 and not ts.has_memberships:
            raise ParameterError("an observer-based law needs the model's memberships; this model has none")
        x0 = np.zeros(n) if initial_estimate is None else check_matrix("initial_estimate",
                                                                       check_finite_array("initial_estimate",
                                                                                          initial_estimate), (n,))
        self.ts, self.C, self.premises, self.x_hat0 = ts, C, premises, x0
        self.gains = np.broadcast_to(K, (r, m, n)).copy()
        self.observer_gains = np.broadcast_to(L, (r, n, p)).copy()
        self.K = self.gains[0]
        self.n_states = n
        self.state_names = tuple(f"{s}_hat" for s in ts.state_names)
        self._Cpinv = np.linalg.pinv(C)
        box = ts.region or {}
        names = list(ts.state_names)
        self._lo = np.array([box.get(s, (-np.inf, np.inf))[0] for s in names])
        self._hi = np.array([box.get(s, (-np.inf, np.inf))[1] for s in names])

    @classmethod
    def from_design(cls, design, *, initial_estimate=None) -> "ObserverPDC":
        """The law of an observer-based :class:`~tsfuzzy.Design` (``synthesize(ts, measured=...)``)."""
        rec = (design.certificate.bounds or {}).get("observer")
        if design.gains is None or design.observer_gains is None or not isinstance(rec, dict):
            raise ParameterError("from_design needs a certified observer-based design (synthesize(ts, measured=...) "
                                 "that came out verified)")
        return cls(design.ts, design.gains, design.observer_gains, measured=rec["C"], premises=rec["rule_premises"],
                   initial_estimate=initial_estimate)

    def bind(self, plant):
        if tuple(plant.state_names) != tuple(self.ts.state_names):
            raise ShapeError(f"the TS model's states {self.ts.state_names} are not the plant's {plant.state_names}")
        return Controller.bind(self, plant)

    def initial_state(self, x0, ref0) -> np.ndarray:
        return np.broadcast_to(self.x_hat0, np.shape(x0)[:-1] + (self.n_states,)).copy()

    def _weights(self, x_hat, y):
        if self.ts.n_rules == 1:
            return np.ones(x_hat.shape[:-1] + (1,))
        if self._nu.shape[1] == 1 or self._mu.shape[1] == 1:  # every rule measured, or every rule estimated:
            point = (x_hat + np.einsum("np,...p->...n", self._Cpinv, y - np.einsum("pn,...n->...p", self.C, x_hat))
                     if self._nu.shape[1] == 1 else np.clip(x_hat, self._lo, self._hi))
            return self.ts.memberships(point)  # one evaluation: mu nu is h at that point
        tilde = x_hat + np.einsum("np,...p->...n", self._Cpinv, y - np.einsum("pn,...n->...p", self.C, x_hat))
        mu = np.einsum("...i,im->...m", self.ts.memberships(tilde), self._mu)
        nu = np.einsum("...i,ie->...e", self.ts.memberships(np.clip(x_hat, self._lo, self._hi)), self._nu)
        return np.einsum("...m,im,...e,ie->...i", mu, self._mu, nu, self._nu)

    def _law(self, t, x, xc, ref):
        y = np.einsum("pn,...n->...p", self.C, self.error(x, ref[0]))
        g = self._weights(xc, y)
        u = -np.einsum("...j,jmn,...n->...m", g, self.gains, xc)
        return y, g, u

    def output(self, t, x, xc, ref):
        return self._law(t, x, xc, ref)[2]

    def derivative(self, t, x, xc, ref):
        y, g, u = self._law(t, x, xc, ref)
        innov = y - np.einsum("pn,...n->...p", self.C, xc)
        rate = (np.einsum("jnk,...k->...jn", self.ts.As, xc) + np.einsum("jnm,...m->...jn", self.ts.Bs, u)
                + np.einsum("jnp,...p->...jn", self.observer_gains, innov))
        return np.einsum("...j,...jn->...n", g, rate)
