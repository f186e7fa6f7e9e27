"""Quasi-LPV form x' = A(theta(x)) x + B(theta(x)) u (+ E w), A and B affine in theta."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .._validation import check_matrix
from ..exceptions import RegionError, ShapeError

__all__ = ["SchedulingVariable", "QuasiLPV", "check_region"]


def check_region(region, state_names: Sequence[str]) -> dict[str, tuple[float, float]]:
    """Validate a box region ``{state: (lo, hi)}``: known states, finite, lo < hi."""
    if not isinstance(region, dict) or not region:
        raise RegionError(f"region must be a non-empty dict {{state: (lo, hi)}}, got {region!r}")
    out = {}
    for name, bounds in region.items():
        if name not in state_names:
            raise RegionError(f"region names state {name!r}; the states are {tuple(state_names)}")
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise RegionError(f"region[{name!r}] must be a pair (lo, hi), got {bounds!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise RegionError(f"region[{name!r}] = {bounds!r} must be finite")
        if not lo < hi:
            raise RegionError(f"region[{name!r}] = ({lo}, {hi}) is empty or inverted: need lo < hi")
        out[name] = (lo, hi)
    return out


@dataclass(frozen=True, eq=False)
class SchedulingVariable:
    """A scheduling variable theta(x) with guaranteed bounds over a box.

    Parameters
    ----------
    name : str
    func : callable
        ``func(x) -> theta``, vectorized over x of shape (..., n).
    depends_on : tuple of str
        The states theta depends on (a region must bound each of them).
    bounds : callable, optional
        ``bounds(region) -> (lo, hi)`` guaranteed over the box (analytic).
    lipschitz : float, optional
        A Lipschitz constant of theta in the infinity norm of the states it
        depends on; with it, bounds are a sampled range widened by
        lipschitz * half the grid spacing, which is guaranteed too.
    how : str
        One sentence saying why the bounds hold (reported with the model).
    """

    name: str
    func: Callable
    depends_on: tuple[str, ...]
    bounds: Callable | None = None
    lipschitz: float | None = None
    how: str = ""

    def range_over(self, region: dict, state_names: Sequence[str], samples: int = 201) -> tuple[float, float]:
        """Guaranteed (lo, hi) of theta over ``region``; says how in :attr:`how`."""
        missing = [s for s in self.depends_on if s not in region]
        if missing:
            raise RegionError(
                f"scheduling variable {self.name!r} depends on {missing}, which the region does not bound; "
                f"add them to the region"
            )
        if self.bounds is not None:
            lo, hi = self.bounds(region)
            return float(lo), float(hi)
        if self.lipschitz is None:
            raise RegionError(
                f"scheduling variable {self.name!r} has neither an analytic bounds function nor a Lipschitz "
                "constant, so its range over the region cannot be guaranteed; give bounds= or lipschitz="
            )
        axes = [np.linspace(*region[s], samples) for s in self.depends_on]
        grid = np.meshgrid(*axes, indexing="ij")
        x = np.zeros(grid[0].shape + (len(state_names),))
        for s, g in zip(self.depends_on, grid):
            x[..., list(state_names).index(s)] = g
        vals = self.func(x)
        pad = self.lipschitz * max((region[s][1] - region[s][0]) / (samples - 1) for s in self.depends_on) / 2
        return float(np.min(vals) - pad), float(np.max(vals) + pad)


@dataclass(frozen=True, eq=False)
class QuasiLPV:
    """x' = (A0 + sum_k theta_k A_k) x + (B0 + sum_k theta_k B_k) u  (+ E w, |w| <= w_max).

    Parameters
    ----------
    A0, B0 : array_like
        Shapes (n, n) and (n, m).
    A_terms, B_terms : sequence of arrays
        One (n, n) and one (n, m) per scheduling variable (zeros allowed).
    scheduling : sequence of SchedulingVariable
    state_names, input_names : sequence of str
    E : array_like, optional
        Disturbance matrix (n, q).
    w_max : float or array, optional
        Bound on |w| (per channel).
    notes : str
        What the form leaves out or assumes (reported).
    """

    A0: np.ndarray
    B0: np.ndarray
    A_terms: tuple
    B_terms: tuple
    scheduling: tuple
    state_names: tuple[str, ...]
    input_names: tuple[str, ...] = ("u",)
    E: np.ndarray | None = None
    w_max: np.ndarray | None = None
    notes: str = ""

    def __post_init__(self):
        n = len(self.state_names)
        A0 = check_matrix("A0", self.A0, (n, n))
        B0 = check_matrix("B0", self.B0, (n, None))
        m = B0.shape[1]
        if len(self.input_names) != m:
            raise ShapeError(f"B0 has {m} columns but input_names has {len(self.input_names)} names")
        p = len(self.scheduling)
        if len(self.A_terms) != p or len(self.B_terms) != p:
            raise ShapeError(f"need one A term and one B term per scheduling variable ({p}), "
                             f"got {len(self.A_terms)} and {len(self.B_terms)}")
        object.__setattr__(self, "A0", A0)
        object.__setattr__(self, "B0", B0)
        object.__setattr__(self, "A_terms", tuple(check_matrix(f"A_terms[{k}]", a, (n, n))
                                                  for k, a in enumerate(self.A_terms)))
        object.__setattr__(self, "B_terms", tuple(check_matrix(f"B_terms[{k}]", b, (n, m))
                                                  for k, b in enumerate(self.B_terms)))
        object.__setattr__(self, "scheduling", tuple(self.scheduling))
        object.__setattr__(self, "state_names", tuple(self.state_names))
        object.__setattr__(self, "input_names", tuple(self.input_names))
        if self.E is not None:
            E = check_matrix("E", np.asarray(self.E, dtype=float).reshape(n, -1), (n, None))
            object.__setattr__(self, "E", E)
            object.__setattr__(self, "w_max", np.broadcast_to(np.asarray(self.w_max, dtype=float), (E.shape[1],)))

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return self.B0.shape[1]

    def theta(self, x) -> np.ndarray:
        """Scheduling variables at x: shape (..., p)."""
        x = np.asarray(x, dtype=float)
        return np.stack([s.func(x) for s in self.scheduling], axis=-1) if self.scheduling else x[..., :0]

    def matrices(self, theta) -> tuple[np.ndarray, np.ndarray]:
        """(A(theta), B(theta)) for theta of shape (..., p)."""
        theta = np.asarray(theta, dtype=float)
        A = self.A0 + np.einsum("...k,kij->...ij", theta, np.array(self.A_terms).reshape(-1, *self.A0.shape))
        B = self.B0 + np.einsum("...k,kij->...ij", theta, np.array(self.B_terms).reshape(-1, *self.B0.shape))
        return A, B

    def dynamics(self, x, u) -> np.ndarray:
        """A(theta(x)) x + B(theta(x)) u (without the disturbance)."""
        A, B = self.matrices(self.theta(x))
        return np.einsum("...ij,...j->...i", A, x) + np.einsum("...ij,...j->...i", B, u)
