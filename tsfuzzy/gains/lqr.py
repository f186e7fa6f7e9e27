"""Rule-wise LQR gains (seed eq. 16-17), checked rule by rule."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._stability import is_stable_eigenvalue
from .._validation import check_matrix
from ..exceptions import NotStabilizableError, ParameterError
from ..ts.model import TSModel

__all__ = ["Gains", "rulewise_lqr", "controllable_part_lqr", "check_weights"]


class Gains(np.ndarray):
    """Rule gains K_j (u = -sum_j h_j K_j x): an ndarray of shape (r, m, n) with the per-rule check.

    Attributes
    ----------
    closed_loop_eigenvalues : tuple of ndarray
        Eigenvalues of A_j - B_j K_j per rule.
    stabilizing : tuple of bool
        Whether every eigenvalue of rule j's closed loop has real part < -tol.
    reasons : tuple of str
        Why a rule's gain is not stabilizing ("" when it is).
    method : str
    no_lqr : tuple of bool
        Rules that have no LQR gain (no stabilizing Riccati solution): their gain is a stand-in
        (:func:`controllable_part_lqr`) or NaN, never the seed's eq. (16)-(17).
    """

    closed_loop_eigenvalues: tuple[np.ndarray, ...]
    stabilizing: tuple[bool, ...]
    reasons: tuple[str, ...]
    method: str
    no_lqr: tuple[bool, ...]

    def __new__(cls, K, closed_loop_eigenvalues=(), stabilizing=(), reasons=(), method="rule-wise LQR", no_lqr=()):
        obj = np.asarray(K, dtype=float).view(cls)
        obj.closed_loop_eigenvalues = tuple(closed_loop_eigenvalues)
        obj.stabilizing = tuple(stabilizing)
        obj.reasons = tuple(reasons)
        obj.method = method
        obj.no_lqr = tuple(bool(b) for b in no_lqr)
        return obj

    def __array_finalize__(self, obj):
        for name, default in (("closed_loop_eigenvalues", ()), ("stabilizing", ()), ("reasons", ()),
                              ("method", ""), ("no_lqr", ())):
            setattr(self, name, getattr(obj, name, default))

    def __getitem__(self, key):
        """A slice is a plain ndarray: the per-rule metadata describes the whole set of gains only."""
        return np.asarray(self)[key]

    def __array_wrap__(self, array, context=None, return_scalar=False):
        """Arithmetic on gains gives plain arrays (2 * K is not a checked LQR gain)."""
        out = np.asarray(array)
        return out[()] if return_scalar else out

    def rule(self, j: int) -> "Gains":
        """Rule j's gain (1, m, n) with its own check."""
        r = self.shape[0]
        if not (isinstance(j, (int, np.integer)) and -r <= j < r):
            raise ParameterError(f"rule index must be an integer in [0, {r - 1}], got {j!r}")
        pick = lambda seq: (seq[j],) if len(seq) == r else ()  # noqa: E731
        return Gains(np.asarray(self)[j][None], pick(self.closed_loop_eigenvalues), pick(self.stabilizing),
                     pick(self.reasons), self.method, pick(self.no_lqr))

    @property
    def K(self) -> np.ndarray:
        """The gains as a plain ndarray."""
        return np.asarray(self)

    @property
    def all_stabilizing(self) -> bool:
        return all(self.stabilizing)


def check_weights(Q, R, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Q symmetric PSD (n, n), R symmetric PD (m, m); a ParameterError says which fails."""
    Q = check_matrix("Q", np.atleast_2d(np.asarray(Q, dtype=float)), (n, n))
    R = check_matrix("R", np.atleast_2d(np.asarray(R, dtype=float)), (m, m))
    for name, M in (("Q", Q), ("R", R)):
        if not np.allclose(M, M.T, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(M).max())):
            raise ParameterError(f"{name} must be symmetric")
    lq = np.linalg.eigvalsh(Q).min()
    if lq < -1e-10 * max(1.0, np.abs(Q).max()):
        raise ParameterError(f"Q must be positive semidefinite; its smallest eigenvalue is {lq:.3g}")
    lr = np.linalg.eigvalsh(R).min()
    if lr <= 0:
        raise ParameterError(f"R must be positive definite; its smallest eigenvalue is {lr:.3g}")
    return Q, R


def rulewise_lqr(ts: TSModel, Q: ArrayLike, R: ArrayLike, *, allow_unstabilizing: bool = False) -> Gains:
    """One LQR gain per rule: K_j = R^-1 B_j^T P_j with P_j the Riccati solution of (A_j, B_j, Q, R).

    Seed eq. (16)-(17): J = int (x^T Q x + u^T R u) dt per rule, u = -sum_j h_j K_j x.
    Every rule's closed loop is checked: its eigenvalues must have real part
    < -1e-9 ||A_j||, and a rule whose PBH test finds a mode that is not
    stabilizable is named with the mode.

    A rule with an uncontrollable mode on the imaginary axis (the LuGre
    servo's rule at zero velocity: lambda = 0 along x - z) has no LQR gain:
    its Riccati equation has no stabilizing solution, and python-control
    raises (older releases returned a gain whose closed loop had an
    eigenvalue of about -3e-14, which depended on the solver's rounding).
    With ``allow_unstabilizing=True`` such a rule gets, deterministically,
    the LQR gain of its controllable part (:func:`controllable_part_lqr`),
    flagged as not stabilizing, with a reason that says so; a rule whose
    Riccati equation fails for any other cause gets NaN.

    Parameters
    ----------
    ts : TSModel
    Q, R : array_like
        State and input weights (Q >= 0, R > 0).
    allow_unstabilizing : bool
        False (default): raise :class:`~tsfuzzy.NotStabilizableError`. True: return the
        gains with ``stabilizing`` and ``reasons`` set for every rule.

    Returns
    -------
    Gains

    Notes
    -----
    A rule-wise LQR gives no stability guarantee for the blended closed loop;
    check it with :func:`tsfuzzy.certify`.
    """
    import control

    if not isinstance(ts, TSModel):
        raise ParameterError(f"rulewise_lqr needs a TSModel (its rules are the LQR problems), got {type(ts).__name__}")
    if not isinstance(allow_unstabilizing, (bool, np.bool_)):
        raise ParameterError(f"allow_unstabilizing must be True or False, got {allow_unstabilizing!r}")
    ts.require_continuous("rulewise_lqr (continuous-time Riccati equations)", "use tsf.synthesize(ts) for it")
    Q, R = check_weights(Q, R, ts.n_states, ts.n_inputs)
    diagnosis = ts.diagnose()
    Ks, eigs, ok, reasons, no_lqr = [], [], [], [], []
    for d, rule in zip(diagnosis, ts.rules):
        reason = ""
        stand_in = failed = False
        try:
            K, _, _ = control.lqr(rule.A, rule.B, Q, R)
            K = np.asarray(K, dtype=float)
        except Exception as exc:  # python-control raises when no stabilizing Riccati solution exists
            failed = True
            K = controllable_part_lqr(rule.A, rule.B, Q, R, d.uncontrollable)
            stand_in = K is not None
            if K is None:
                K = np.full((ts.n_inputs, ts.n_states), np.nan)
                reason = f"{d.label}: LQR failed: {' '.join(str(exc).split())}"
        lam = np.linalg.eigvals(rule.A - rule.B @ K) if np.all(np.isfinite(K)) else np.array([np.nan])
        stable = bool(all(is_stable_eigenvalue(e, rule.A) for e in lam))
        if not d.stabilizable:
            modes = "; ".join(str(m) for m in d.uncontrollable if not is_stable_eigenvalue(m.eigenvalue, rule.A))
            reason = f"{d.label}: not stabilizable, uncontrollable mode {modes}" + (
                f" (closed-loop eigenvalue {np.max(np.real(lam)):.2g} is not < 0)"
                if np.all(np.isfinite(lam)) and not stand_in else "")
            if stand_in:
                reason += ("; it has no LQR gain (no stabilizing Riccati solution): the gain given is the LQR of "
                           "its controllable part, which leaves that mode where it is")
        elif not stable and not reason:
            reason = f"{d.label}: closed-loop eigenvalue with real part {np.max(np.real(lam)):.3g} >= 0"
        Ks.append(K)
        eigs.append(lam)
        ok.append(stable and d.stabilizable)
        reasons.append(reason)
        no_lqr.append(failed)
    gains = Gains(np.array(Ks), tuple(eigs), tuple(ok), tuple(reasons), no_lqr=tuple(no_lqr))
    if not allow_unstabilizing and not gains.all_stabilizing:
        bad = [f"rule {j + 1} ({r})" for j, r in enumerate(reasons) if r]
        raise NotStabilizableError(
            "rule-wise LQR is not stabilizing for " + "; ".join(bad) +
            ". Pass allow_unstabilizing=True to get the gains flagged, or change the model "
            "(for the LuGre servo see tsfuzzy.friction_disturbance_model)."
        )
    return gains


def controllable_part_lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
                          modes: tuple) -> np.ndarray | None:
    """The LQR gain of (A, B)'s controllable part, for a pair whose uncontrollable ``modes`` are known.

    Each uncontrollable mode has a left vector w (w^T A = lambda w^T,
    w^T B = 0, :func:`~tsfuzzy.ts.controllability.pbh_uncontrollable`). With
    V_u an orthonormal basis of those vectors and V_c of their orthogonal
    complement (A-invariant, and it holds range(B)), x = V_c xi + V_u eta gives
    xi' = A_c xi + V_c^T A V_u eta + B_c u and eta' = V_u^T A V_u eta with
    A_c = V_c^T A V_c, B_c = V_c^T B. The gain is K = K_c V_c^T with K_c the
    LQR gain of (A_c, B_c, V_c^T Q V_c, R): the closed-loop eigenvalues are those
    of A_c - B_c K_c and the uncontrollable modes, unchanged.

    Returns None when the modes' vectors do not span an invariant complement
    (to rounding) or the controllable part's Riccati equation fails too.
    """
    import control
    from scipy.linalg import null_space, orth

    if not modes:
        return None
    W = np.array([m.left_vector for m in modes], dtype=float).T  # (n, k), real parts (a real mode's vector)
    if not np.all(np.isfinite(W)):
        return None
    Vu = orth(W)
    Vc = null_space(Vu.T)
    if Vc.shape[1] == 0:
        return None
    scale = max(float(np.linalg.norm(A)), float(np.linalg.norm(B)), 1.0)
    if np.linalg.norm(Vu.T @ A @ Vc) > 1e-8 * scale or np.linalg.norm(Vu.T @ B) > 1e-8 * scale:
        return None  # not the left vectors of an invariant, B-containing complement
    try:
        Kc, _, _ = control.lqr(Vc.T @ A @ Vc, Vc.T @ B, Vc.T @ Q @ Vc, R)
    except Exception:
        return None
    return np.asarray(Kc, dtype=float) @ Vc.T
