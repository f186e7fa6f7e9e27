"""Quasi-LPV form x' = A(theta(x)) x + B(theta(x)) u (+ E w), A and B affine in theta."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .._validation import check_matrix
from ..exceptions import NotEnclosableError, ParameterError, RegionError, ShapeError

__all__ = ["SchedulingVariable", "ThetaBounds", "QuasiLPV", "check_region"]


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


_METHODS = ("auto", "interval", "analytic", "sampled")


@dataclass(frozen=True)
class ThetaBounds:
    """The range of a scheduling variable over a box, and how it was obtained.

    Attributes
    ----------
    lo, hi : float
        The bounds used by the sector model.
    method : str
        ``"interval"`` (interval arithmetic: guaranteed), ``"analytic"`` (the
        user's ``bounds`` function: guaranteed by the user's argument) or
        ``"sampled"`` (sampled range + Lipschitz pad: an estimate).
    guaranteed : bool
        True for ``"interval"`` and ``"analytic"``.
    how : str
        One sentence saying why the bounds hold, or why they are only an estimate.
    sampled_lo, sampled_hi : float
        The range over the sample grid (inside [lo, hi] when guaranteed).
    overestimate : float
        ((hi - lo) - (sampled_hi - sampled_lo)) / (sampled_hi - sampled_lo).
    subdivisions : int
        Bisections of the box made by the interval enclosure (0 otherwise).
    seconds : float
    fallback_reason : str
        Why the interval enclosure was not used ("" when it was, or not tried).
    """

    lo: float
    hi: float
    method: str
    guaranteed: bool
    how: str
    sampled_lo: float
    sampled_hi: float
    overestimate: float
    subdivisions: int = 0
    seconds: float = 0.0
    fallback_reason: str = ""

    def as_info(self) -> dict:
        """A JSON-friendly dict for ``ts.info["theta_bounds"]``."""
        d = {"lo": self.lo, "hi": self.hi, "method": self.method, "guaranteed": self.guaranteed, "how": self.how,
             "sampled_lo": self.sampled_lo, "sampled_hi": self.sampled_hi, "overestimate": self.overestimate,
             "subdivisions": self.subdivisions}
        if self.fallback_reason:
            d["fallback_reason"] = self.fallback_reason
        return d


def _sampled(func, region, depends_on, state_names, samples):
    """Values of func on a grid of ``samples`` points per dependent state (the other states at 0)."""
    axes = [np.linspace(*region[s], samples) for s in depends_on]
    grid = np.meshgrid(*axes, indexing="ij")
    x = np.zeros(grid[0].shape + (len(state_names),)) if axes else np.zeros((1, len(state_names)))
    for s, g in zip(depends_on, grid):
        x[..., list(state_names).index(s)] = g
    with np.errstate(all="ignore"):
        vals = np.asarray(func(x), dtype=float)
    return vals, [(region[s][1] - region[s][0]) / (samples - 1) for s in depends_on]


def _over(lo, hi, slo, shi) -> float:
    span = shi - slo
    return float(((hi - lo) - span) / span) if span > 0 else (0.0 if hi == lo else float("inf"))


@dataclass(frozen=True, eq=False)
class SchedulingVariable:
    """A scheduling variable theta(x) and how its range over a box is bounded.

    Parameters
    ----------
    name : str
    func : callable or str
        ``func(x) -> theta``, vectorized over x of shape (..., n), or a
        formula in the states' names (``"sin(q) + 2"``:
        :class:`~tsfuzzy.ts.expressions.StateExpression`, compiled when a
        :class:`QuasiLPV` binds it to its states; a formula also goes into a
        certificate file, so that ``tsfuzzy verify`` can prove a fuzzy
        Lyapunov rate bound again from it). Written with
        numpy operations on ``x[..., k]`` (``np.sin``, ``np.cos``, ``np.exp``,
        ``np.tanh``, ``np.sqrt``, ``np.sinc``, ``+ - * / **``), the same
        function also runs on intervals and its range is then enclosed by
        interval arithmetic (:mod:`tsfuzzy.ts.intervals`).
    depends_on : tuple of str
        The states theta depends on (a region must bound each of them).
    bounds : callable, optional
        ``bounds(region) -> (lo, hi)`` guaranteed over the box by an analytic
        argument (say which in ``how``).
    lipschitz : float, optional
        A Lipschitz constant of theta in the infinity norm of the states it
        depends on: the sampled range widened by lipschitz * half the grid
        spacing. Used only when neither an interval enclosure nor analytic
        bounds are available, and then the bounds count as an estimate: the
        sector model is not marked exact.
    how : str
        One sentence saying why the analytic bounds hold (reported with the model).
    method : {"auto", "interval", "analytic", "sampled"}
        ``"auto"``: interval enclosure; if theta cannot be enclosed, the
        analytic ``bounds``; failing those, the Lipschitz-padded sample (an
        estimate). The others force one method.

    Examples
    --------
    >>> s = SchedulingVariable("s", lambda x: np.sin(x[..., 0]) + 2.0, ("q",))
    >>> b = s.enclose({"q": (0.0, 3.0)}, ("q",))
    >>> b.method, b.lo <= 2.0, b.hi >= 3.0
    ('interval', True, True)
    """

    name: str
    func: Callable | str
    depends_on: tuple[str, ...]
    bounds: Callable | None = None
    lipschitz: float | None = None
    how: str = ""
    method: str = "auto"

    def __post_init__(self):
        if self.method not in _METHODS:
            raise ParameterError(f"SchedulingVariable {self.name!r}: method must be one of {_METHODS}, got {self.method!r}")
        if self.method == "analytic" and self.bounds is None:
            raise ParameterError(f"SchedulingVariable {self.name!r}: method='analytic' needs bounds=")
        if self.method == "sampled" and self.lipschitz is None:
            raise ParameterError(f"SchedulingVariable {self.name!r}: method='sampled' needs lipschitz=")
        if self.lipschitz is not None and not (np.isfinite(self.lipschitz) and self.lipschitz >= 0):
            raise ParameterError(f"SchedulingVariable {self.name!r}: lipschitz must be finite and >= 0, "
                             f"got {self.lipschitz!r}")
        object.__setattr__(self, "depends_on", tuple(self.depends_on))

    def bound_to(self, state_names: Sequence[str]) -> "SchedulingVariable":
        """This variable with a formula ``func`` compiled over the states ``state_names``
        (:class:`~tsfuzzy.ts.expressions.StateExpression`); itself when ``func`` is a callable.

        Raises
        ------
        ParameterError
            The formula is not of the expression grammar, or reads a state not in ``depends_on``.
        """
        if not isinstance(self.func, str):
            return self
        from dataclasses import replace

        from .expressions import StateExpression

        expr = StateExpression(self.func, tuple(state_names))
        extra = sorted(set(expr.depends_on) - set(self.depends_on))
        if extra:
            raise ParameterError(f"scheduling variable {self.name!r}: the formula {self.func!r} reads {extra}, which "
                                 f"depends_on={list(self.depends_on)} does not list")
        return replace(self, func=expr)

    def values(self, x):
        """theta at ``x`` (states of shape (..., n), or intervals): ``func(x)``, with a sentence when it is not
        numpy code.

        Raises
        ------
        ParameterError
            ``func`` fails on an array of states the way Python's ``math`` functions (or ``float()``)
            do: tsfuzzy evaluates it on arrays and intervals, so it must use numpy (``np.sin``, ...).
        """
        if isinstance(self.func, str):
            raise ParameterError(f"scheduling variable {self.name!r} is the formula {self.func!r}: bind it to the "
                                 "model's states first (bound_to(state_names); a QuasiLPV does it)")
        try:
            return self.func(x)
        except TypeError as exc:
            text = str(exc)
            if not any(s in text for s in ("convert", "must be real number", "scalar")):
                raise
            raise ParameterError(
                f"scheduling variable {self.name!r} cannot be evaluated on an array of states ({text}): it looks "
                "written with Python's math module or float(); tsfuzzy evaluates it on arrays x of shape (..., n) "
                "and on intervals, so write it with numpy on x[..., k] (np.sin, np.cos, np.exp, np.tanh, ...)"
            ) from None

    def enclose(self, region: dict, state_names: Sequence[str], *, tightness: float = 0.01,
                samples: int = 201) -> ThetaBounds:
        """The range of theta over the box ``region``, with the method and why it holds.

        Parameters
        ----------
        region : dict
            ``{state: (lo, hi)}``, bounding every state in :attr:`depends_on`.
        state_names : sequence of str
        tightness : float
            Target overestimate of an interval enclosure against the sampled range (0.01 = 1 %).
        samples : int
            Grid points per dependent state for the sampled range.

        Returns
        -------
        ThetaBounds

        Raises
        ------
        RegionError
            If the region misses a state theta depends on.
        NotEnclosableError
            If no guaranteed or estimated bounds can be had: theta has no
            interval enclosure and neither ``bounds`` nor ``lipschitz`` is given.
        """
        from .enclosure import enclose as _enclose

        if isinstance(self.func, str):  # a formula: bound to these states
            return self.bound_to(state_names).enclose(region, state_names, tightness=tightness, samples=samples)
        missing = [s for s in self.depends_on if s not in region]
        if missing:
            raise RegionError(
                f"scheduling variable {self.name!r} depends on {missing}, which the region does not bound; "
                f"add them to the region"
            )
        self.check_depends_on(region, state_names)
        t0 = time.perf_counter()
        reason = ""
        if self.method in ("auto", "interval"):
            try:
                e = _enclose(self.values, region, state_names, self.depends_on, tightness=tightness,
                             samples=samples)
            except NotEnclosableError as exc:
                if self.method == "interval" or (self.bounds is None and self.lipschitz is None):
                    raise NotEnclosableError(
                        f"scheduling variable {self.name!r} has no interval enclosure: {exc} (bounds= is a function "
                        "of the region returning guaranteed (lo, hi); lipschitz= gives only an estimate, and the "
                        "sector model is then not exact)") from None
                reason = str(exc)
            else:
                how = (f"interval arithmetic with outward rounding (natural extension, arb balls for the elementary "
                       f"functions) over {e.subdivisions + 1} sub-box(es) after {e.subdivisions} bisection(s): "
                       f"guaranteed; {100 * e.overestimate:.2f} % wider than the sampled range")
                if not e.converged:
                    how += f" (the {100 * e.tightness:g} % target was not reached within the box budget)"
                return ThetaBounds(e.lo, e.hi, "interval", True, how, e.sampled_lo, e.sampled_hi, e.overestimate,
                                   e.subdivisions, e.seconds)
        vals, spacing = _sampled(self.values, region, self.depends_on, state_names, samples)
        finite = vals[np.isfinite(vals)]
        slo, shi = (float(np.min(finite)), float(np.max(finite))) if finite.size else (np.nan, np.nan)
        why = f"the interval enclosure failed ({reason}); " if reason else ""
        if self.bounds is not None and self.method in ("auto", "analytic"):
            lo, hi = (float(b) for b in self.bounds(region))
            slack = 1e-9 * max(abs(lo), abs(hi), 1e-300)
            if not lo <= hi or (finite.size and (slo < lo - slack or shi > hi + slack)):
                raise RegionError(
                    f"scheduling variable {self.name!r}: its analytic bounds ({lo:.6g}, {hi:.6g}) over the region do "
                    f"not contain its sampled range [{slo:.6g}, {shi:.6g}]; the bounds function is wrong")
            how = self.how or "analytic bounds given with the model"
            return ThetaBounds(lo, hi, "analytic", True, f"{why}analytic: {how}", slo, shi, _over(lo, hi, slo, shi),
                               0, time.perf_counter() - t0, reason)
        if finite.size != vals.size:
            raise RegionError(f"scheduling variable {self.name!r} is not finite at {vals.size - finite.size} "
                              "sampled points of the region, so its sampled range is no estimate; shrink the region")
        if self.lipschitz is None:
            raise ParameterError(f"scheduling variable {self.name!r}: a sampled range needs lipschitz=")
        pad = self.lipschitz * max(spacing, default=0.0) / 2
        lo, hi = slo - pad, shi + pad
        how = (f"{why}an estimate, not a proof: the range sampled on {samples} points per state, widened by "
               f"L h / 2 with L = {self.lipschitz:.4g} (a Lipschitz constant assumed by the user)")
        return ThetaBounds(lo, hi, "sampled", False, how, slo, shi, _over(lo, hi, slo, shi), 0,
                           time.perf_counter() - t0, reason)

    def check_depends_on(self, region: dict, state_names: Sequence[str], points: int = 1024) -> None:
        """Refuse a ``depends_on`` that misses a state theta reads: theta at random points of the region must not
        change when every other state does (a sample, not a proof: the enclosure bounds theta over the
        declared states only, so a dependence it misses would make a model called exact wrong).

        Raises
        ------
        ParameterError
            theta changed, naming the point and the states that moved.
        """
        names = list(state_names)
        others = [k for k, s in enumerate(names) if s not in self.depends_on]
        if not others:
            return
        rng = np.random.default_rng(0)
        lo = np.array([region.get(s, (-1.0, 1.0))[0] for s in names], dtype=float)
        hi = np.array([region.get(s, (-1.0, 1.0))[1] for s in names], dtype=float)
        X = lo + (hi - lo) * rng.uniform(size=(points, len(names)))
        Y = X.copy()
        mid, half = (lo + hi) / 2, (hi - lo) / 2
        Y[:, others] = (mid + 3.0 * half * rng.uniform(-1, 1, (points, len(names))))[:, others]
        with np.errstate(all="ignore"):
            a = np.broadcast_to(np.asarray(self.values(X), dtype=float), (points,))
            b = np.broadcast_to(np.asarray(self.values(Y), dtype=float), (points,))
        bad = ~((a == b) | (np.isnan(a) & np.isnan(b)))
        if np.any(bad):
            k = int(np.argmax(bad))
            raise ParameterError(
                f"scheduling variable {self.name!r} is declared to depend on {list(self.depends_on)} only, but its "
                f"value changes with {[names[j] for j in others]}: {a[k]:.6g} at x = {X[k].tolist()} and {b[k]:.6g} "
                f"at x = {Y[k].tolist()}; list every state it reads in depends_on")

    def range_over(self, region: dict, state_names: Sequence[str], samples: int = 201) -> tuple[float, float]:
        """(lo, hi) of theta over ``region`` (see :meth:`enclose` for how they were obtained)."""
        b = self.enclose(region, state_names, samples=samples)
        return b.lo, b.hi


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
        object.__setattr__(self, "state_names", tuple(self.state_names))
        object.__setattr__(self, "scheduling", tuple(sv.bound_to(self.state_names) for sv in self.scheduling))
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
        return np.stack([s.values(x) for s in self.scheduling], axis=-1) if self.scheduling else x[..., :0]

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
