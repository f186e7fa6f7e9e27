"""TS models: rules (A_j, B_j), normalized memberships, and the per-rule diagnosis."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Callable, Sequence

import numpy as np

from .._validation import check_matrix
from ..exceptions import ShapeError

__all__ = ["Rule", "TSModel", "RuleDiagnosis", "UncontrollableMode"]


@dataclass(frozen=True, eq=False)
class Rule:
    """IF premise THEN x' = A x + B u (+ E w)."""

    A: np.ndarray
    B: np.ndarray
    label: str = ""


@dataclass(frozen=True)
class UncontrollableMode:
    """An eigenvalue lambda of A with w^T A = lambda w^T and w^T B = 0 (PBH)."""

    eigenvalue: complex
    left_vector: tuple[float, ...]
    combination: str

    def __str__(self):
        lam = self.eigenvalue
        lam_s = f"{lam.real:.3g}" if abs(lam.imag) < 1e-12 else f"{lam:.3g}"
        return f"lambda = {lam_s} along {self.combination}"


@dataclass(frozen=True)
class RuleDiagnosis:
    """Eigenvalues and stabilizability of one rule."""

    index: int
    label: str
    eigenvalues: tuple[complex, ...]
    uncontrollable: tuple[UncontrollableMode, ...]
    stabilizable: bool

    def summary(self) -> str:
        eig = ", ".join(f"{e.real:.3g}" + (f"{e.imag:+.3g}j" if abs(e.imag) > 1e-12 else "") for e in self.eigenvalues)
        s = f"rule {self.index + 1} ({self.label}): eigenvalues [{eig}]; "
        if not self.uncontrollable:
            return s + "controllable"
        modes = "; ".join(str(m) for m in self.uncontrollable)
        return s + ("stabilizable" if self.stabilizable else "NOT stabilizable") + f" (uncontrollable: {modes})"


def _combination(w, names, tol=1e-6) -> str:
    w = np.real_if_close(w)
    w = np.real(w) if np.all(np.abs(np.imag(w)) < 1e-9) else w
    k = int(np.argmax(np.abs(w)))
    w = w / w[k]
    first = next(c for c in w if abs(c) >= tol)
    if np.real(first) < 0:
        w = -w
    terms = []
    for c, name in zip(w, names):
        if abs(c) < tol:
            continue
        c = complex(c)
        if abs(c.imag) < 1e-9:
            c = c.real
            mag = abs(c)
            sign = "-" if c < 0 else "+"
            coef = "" if abs(mag - 1) < 1e-9 else f"{mag:.4g} "
            terms.append(f"{sign} {coef}{name}")
        else:
            terms.append(f"+ ({c:.3g}) {name}")
    s = " ".join(terms)
    return s[2:] if s.startswith("+ ") else "-" + s[2:]


def pbh_uncontrollable(A, B, names, rtol=1e-9) -> list[UncontrollableMode]:
    """Uncontrollable modes by the PBH test: rank [A - lambda I, B] < n, with the left null vector."""
    from ..lmi.scaling import balance

    n = A.shape[0]
    sc = balance(A[None], B[None])  # a diagonal similarity keeps (un)controllability, and tames 1e-3 vs 1e4
    d = sc.state
    A = A / d[:, None] * d[None, :]
    B = B / d[:, None] * sc.input[None, :]
    scale = max(np.linalg.norm(A), np.linalg.norm(B), 1.0)
    modes = []
    eigs = np.linalg.eigvals(A)
    seen = []
    for lam in eigs:
        if any(abs(lam - s) < 1e-9 * scale for s in seen):
            continue
        seen.append(lam)
        M = np.hstack([A - lam * np.eye(n), B])
        U, S, Vh = np.linalg.svd(M)
        if S[-1] < rtol * scale * n:
            w = U[:, -1].conj() / d  # back to the user's coordinates: w_user = D^-1 w_scaled
            modes.append(UncontrollableMode(complex(lam), tuple(np.real(w)), _combination(w, names)))
    return modes


class TSModel:
    """A Takagi-Sugeno model x' = sum_j h_j(x) (A_j x + B_j u) (+ E w).

    Built by :func:`~tsfuzzy.sector_model`, :func:`~tsfuzzy.local_model` or
    :meth:`from_matrices`. ``memberships`` is None when the rules are the
    vertices of an uncertainty polytope with unknown weights: then the gain
    must be common to the rules (no PDC).

    Attributes
    ----------
    rules : tuple of Rule
    state_names, input_names : tuple of str
    kind : {"sector", "local", "matrices"}
    exact : bool
        True when the blended model equals the plant on ``region``.
    region : dict or None
    pairs : tuple of (i, j)
        Rule pairs i < j that can fire together.
    max_active : int
        The largest number of rules firing at once (s of Tanaka et al. 1998).
    E, w_max : disturbance input and its bound, or None.
    info : dict
        How the model was built (bounds of theta and how they are guaranteed, errors).
    """

    def __init__(self, rules: Sequence[Rule], *, state_names=None, input_names=None,
                 memberships: Callable | None = None, kind: str = "matrices", exact: bool = False,
                 region: dict | None = None, pairs=None, max_active: int | None = None,
                 E=None, w_max=None, info: dict | None = None, plant_lpv=None):
        if not rules:
            raise ShapeError("a TS model needs at least one rule")
        n = rules[0].A.shape[0]
        m = rules[0].B.shape[1]
        self.rules = tuple(Rule(check_matrix(f"A_{j + 1}", r.A, (n, n)), check_matrix(f"B_{j + 1}", r.B, (n, m)),
                                r.label or f"rule {j + 1}") for j, r in enumerate(rules))
        r = len(self.rules)
        self.state_names = tuple(state_names or [f"x{k + 1}" for k in range(n)])
        self.input_names = tuple(input_names or [f"u{k + 1}" for k in range(m)])
        if len(self.state_names) != n:
            raise ShapeError(f"state_names has {len(self.state_names)} names for {n} states")
        self._memberships = memberships
        self.kind = kind
        self.exact = exact
        self.region = region
        self.pairs = tuple(pairs) if pairs is not None else tuple(combinations(range(r), 2))
        self.max_active = int(max_active) if max_active is not None else r
        if E is not None:
            E = np.asarray(E, dtype=float)
            if E.ndim == 3:
                E = check_matrix("E", E, (r, n, None))  # one disturbance matrix per rule
            else:
                E = check_matrix("E", E.reshape(n, -1), (n, None))
            w_max = np.broadcast_to(np.asarray(w_max, dtype=float), (E.shape[-1],)).copy()
            if not np.all(np.isfinite(w_max)) or np.any(w_max < 0):
                raise ShapeError(f"w_max must be finite and >= 0, got {w_max}")
        self.E, self.w_max = E, w_max
        self.E_rules = None if E is None else np.broadcast_to(E, (r, n, E.shape[-1])).copy()
        self.info = dict(info or {})
        self.lpv = plant_lpv

    # --- construction --------------------------------------------------------------------------
    @classmethod
    def from_matrices(cls, As, Bs, memberships: Callable | None = None, *, state_names=None,
                      input_names=None, labels=None, E=None, w_max=None, exact: bool = False,
                      region=None) -> "TSModel":
        """Rules given directly.

        Parameters
        ----------
        As, Bs : sequence of arrays
            (n, n) and (n, m) per rule (a single B is used for every rule).
        memberships : callable, optional
            ``h(x) -> (..., r)`` normalized firing strengths. None: the rules are
            the vertices of a polytope with unknown weights (common gain only).
        E, w_max : optional
            A disturbance input E w with |w_k| <= w_max_k.
        """
        As = [np.asarray(a, dtype=float) for a in As]
        Bs = [np.asarray(b, dtype=float) for b in Bs]
        if len(Bs) == 1 and len(As) > 1:
            Bs = Bs * len(As)
        if len(As) != len(Bs):
            raise ShapeError(f"got {len(As)} A matrices and {len(Bs)} B matrices; give one B per rule or one for all")
        labels = labels or [f"rule {j + 1}" for j in range(len(As))]
        return cls([Rule(a, b, lab) for a, b, lab in zip(As, Bs, labels)], state_names=state_names,
                   input_names=input_names, memberships=memberships, kind="matrices", E=E, w_max=w_max,
                   exact=exact, region=region)

    # --- properties ----------------------------------------------------------------------------
    @property
    def n_rules(self) -> int:
        return len(self.rules)

    @property
    def n_states(self) -> int:
        return self.rules[0].A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.rules[0].B.shape[1]

    @property
    def has_memberships(self) -> bool:
        return self._memberships is not None

    @property
    def As(self) -> np.ndarray:
        return np.array([r.A for r in self.rules])

    @property
    def Bs(self) -> np.ndarray:
        return np.array([r.B for r in self.rules])

    def memberships(self, x) -> np.ndarray:
        """Normalized firing strengths h(x), shape (..., r), summing to 1."""
        if self._memberships is None:
            raise ShapeError("this TS model's rules are polytope vertices with unknown weights: no memberships")
        h = np.asarray(self._memberships(np.asarray(x, dtype=float)), dtype=float)
        return h

    def blended(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(sum_j h_j A_j, sum_j h_j B_j) at x."""
        h = self.memberships(x)
        return np.einsum("...j,jab->...ab", h, self.As), np.einsum("...j,jab->...ab", h, self.Bs)

    def dynamics(self, x, u) -> np.ndarray:
        """The blended model sum_j h_j(x) (A_j x + B_j u)."""
        A, B = self.blended(x)
        return np.einsum("...ij,...j->...i", A, x) + np.einsum("...ij,...j->...i", B, np.asarray(u, dtype=float))

    # --- diagnosis -----------------------------------------------------------------------------
    def diagnose(self) -> tuple[RuleDiagnosis, ...]:
        """Per rule: eigenvalues, PBH stabilizability, uncontrollable modes named by state combination.

        A mode counts as not stabilizable when its eigenvalue has real part
        >= -1e-9 * ||A|| (a mode on the imaginary axis, like the LuGre servo's
        lambda = 0 along x - z at zero velocity, is not stabilizable).
        """
        out = []
        for j, r in enumerate(self.rules):
            modes = pbh_uncontrollable(r.A, r.B, self.state_names)
            tol = 1e-9 * max(1.0, np.linalg.norm(r.A))
            stab = all(m.eigenvalue.real < -tol for m in modes)
            out.append(RuleDiagnosis(j, r.label, tuple(complex(e) for e in np.linalg.eigvals(r.A)),
                                     tuple(modes), stab))
        return tuple(out)

    def __repr__(self):
        return (f"TSModel(kind={self.kind!r}, rules={self.n_rules}, states={self.state_names}, "
                f"exact={self.exact}, region={self.region})")
