"""What the observer measures (y = C x), its gains' shapes, and whether the law's premises are measured."""

from __future__ import annotations

from itertools import product

import numpy as np

from ...._validation import check_finite_array, check_matrix
from ....exceptions import ParameterError, ShapeError
from .joint import Premises

__all__ = ["check_measured", "check_observer_gains", "premise_states", "resolve_premises", "describe_outputs",
           "INDEPENDENCE_POINTS"]

#: the points at which the measured factors of the memberships are checked not to depend on the other states
INDEPENDENCE_POINTS = 4096


def check_measured(ts, measured) -> tuple[np.ndarray, str]:
    """(C, description): ``measured`` as state names or indices (C selects them) or a (p, n) matrix."""
    n = ts.n_states
    names = list(ts.state_names)
    if measured is None:
        raise ParameterError("measured= needs the measured outputs: state names (e.g. ['x']) or a (p, n) matrix C")
    items = [measured] if isinstance(measured, (str, int, np.integer)) else list(np.asarray(measured, dtype=object).ravel()) \
        if np.ndim(measured) <= 1 else None
    if items is not None and all(isinstance(v, (str, int, np.integer)) and not isinstance(v, bool) for v in items):
        idx = []
        for v in items:
            if isinstance(v, str):
                if v not in names:
                    raise ParameterError(f"measured: {v!r} is not a state of the model {names}")
                idx.append(names.index(v))
            else:
                if not 0 <= int(v) < n:
                    raise ParameterError(f"measured: index {v!r} is not a state index 0..{n - 1}")
                idx.append(int(v))
        if not idx or len(set(idx)) != len(idx):
            raise ParameterError(f"measured must name each measured state once, got {measured!r}")
        C = np.eye(n)[idx]
        return C, describe_outputs(C, names)
    C = check_finite_array("measured", measured)
    if C.ndim == 1:
        C = C[None]
    C = check_matrix("measured (the output matrix C)", C, (None, n))
    if C.shape[0] == 0 or np.linalg.matrix_rank(C) < C.shape[0]:
        raise ShapeError(f"measured: C must have full row rank (independent outputs), got rank "
                         f"{np.linalg.matrix_rank(C)} for {C.shape[0]} rows")
    return C, describe_outputs(C, names)


def describe_outputs(C: np.ndarray, state_names) -> str:
    """y as the scope states it: the states C selects, "(theta)", or "C x with C = [...]" (in full)."""
    C = np.asarray(C, dtype=float)
    if all(np.count_nonzero(row) == 1 and row[np.flatnonzero(row)[0]] == 1.0 for row in C):
        return "(" + ", ".join(state_names[int(np.flatnonzero(row)[0])] for row in C) + ")"
    return "C x with C = " + repr(C.tolist())


def check_observer_gains(ts, observer_gains, p: int) -> np.ndarray:
    """(r, n, p) observer gains: one per rule, or one (n, p) common gain repeated."""
    if observer_gains is None:
        raise ShapeError("certify with measured= needs observer_gains (r, n, p) or (n, p); to design them too, "
                         "use synthesize(ts, measured=...)")
    L = check_finite_array("observer_gains", observer_gains)
    n, r = ts.n_states, ts.n_rules
    if L.ndim == 2:
        L = L[None]
    if L.ndim != 3 or L.shape[1:] != (n, p) or L.shape[0] not in (1, r):
        raise ShapeError(f"observer_gains must have shape ({r}, {n}, {p}) or ({n}, {p}), found "
                         f"{np.shape(observer_gains)}")
    return np.repeat(L, r, axis=0) if L.shape[0] == 1 else L


def _factors(ts):
    """[(states, bits)] of a sector model: each scheduling variable's states and each rule's vertex bit."""
    lpv = getattr(ts, "lpv", None)
    if ts.kind != "sector" or lpv is None or ts.n_rules != 2 ** len(lpv.scheduling):
        return None
    p = len(lpv.scheduling)
    bits = list(product((0, 1), repeat=p))  # the rule order of tsfuzzy.sector_model
    return [(tuple(sv.depends_on), tuple(b[f] for b in bits)) for f, sv in enumerate(lpv.scheduling)]


def premise_states(ts) -> tuple[str, ...] | None:
    """The states the memberships depend on, when the model records them; None when it does not.

    A sector model: the ``depends_on`` of its scheduling variables. A local model: its premise states
    (the states its region bounds). A one-rule model: none.
    """
    if ts.n_rules == 1:
        return ()
    factors = _factors(ts)
    if factors is not None:
        return tuple(sorted({s for states, _ in factors for s in states}))
    if ts.kind == "local" and ts.region:
        return tuple(ts.region)
    return None


def resolve_premises(ts, C: np.ndarray, premises) -> tuple[Premises, str]:
    """(Premises, a scope note): a membership factor counts as measured only when the model records that it
    depends on measured states alone (or the user says so), **and** a check confirms it: the factor's values at
    :data:`INDEPENDENCE_POINTS` points do not change when every other state is replaced by other values
    (random, over the region and three times beyond it, and NaN). A factor that fails is refused by name; the
    check is a sample, not a proof, and the scope says so.

    A sector model whose scheduling variables split into measured and unmeasured ones gets the split:
    the factors of the measured ones computed from y, the others estimated.
    """
    if premises not in (None, "measured", "estimated"):
        raise ParameterError(f"premises must be None, 'measured' or 'estimated', got {premises!r}")
    r = ts.n_rules
    pairs = tuple(tuple(q) for q in ts.pairs) if ts.has_memberships else None
    if premises == "estimated" or r == 1:
        return Premises.every_rule(r, "measured" if r == 1 else "estimated", pairs), ""
    names = {ts.state_names[int(np.flatnonzero(row)[0])] for row in C if np.count_nonzero(row) == 1}
    known = premise_states(ts)
    candidate, what = None, ""
    if known is not None:
        unmeasured = sorted(set(known) - names)
        if not unmeasured:
            candidate = Premises.every_rule(r, "measured", pairs)
            what = f"the memberships depend on {list(known)} only, all measured (the model's record of its premise states"
        elif premises == "measured":
            raise ParameterError(f"premises='measured': the memberships depend on {unmeasured}, which are not "
                                 f"measured ({sorted(names)} are): leave premises=None (estimated premises) or "
                                 "measure them")
        else:
            factors = _factors(ts)
            split = [set(states) <= names for states, _ in factors] if factors is not None else []
            if any(split):
                candidate, what = _split(ts, factors, split, pairs)
    elif premises == "measured":
        candidate = Premises.every_rule(r, "measured", pairs)
        what = (f"the memberships depend on the measured states {sorted(names)} only: your statement "
                "(premises='measured'")
    if candidate is None:
        return Premises.every_rule(r, "estimated", pairs), ""
    moved = _depends_on_unmeasured(ts, candidate, names)
    if moved:
        raise ParameterError(f"the measured part of the memberships changes with the unmeasured states ({moved}): "
                             "the model's record of what its memberships depend on (a scheduling variable's "
                             "depends_on, a local model's premise states) or premises='measured' is wrong; fix it, "
                             "or use premises='estimated'")
    return candidate, (what + f"; checked at {INDEPENDENCE_POINTS} points with the other states varied, not "
                              "proved)")


def _depends_on_unmeasured(ts, premises: Premises, measured_names) -> str:
    """"" when the measured factors are the same at sampled points whatever the unmeasured states are (the
    marginals of h over the estimated index; for a split sector model, its measured scheduling variables, of
    which those factors are functions); else where they differ."""
    n, N = ts.n_states, INDEPENDENCE_POINTS
    rng = np.random.default_rng(0)
    region = ts.region or {}
    lo = np.array([region.get(s, (-1.0, 1.0))[0] for s in ts.state_names])
    hi = np.array([region.get(s, (-1.0, 1.0))[1] for s in ts.state_names])
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    wide = np.where(np.arange(N)[:, None] < N // 2, 1.0, 3.0)  # half inside the box, half three times wider
    X = mid + half * wide * rng.uniform(-1, 1, (N, n))
    others = [k for k, s in enumerate(ts.state_names) if s not in measured_names]
    onehot = np.eye(max(premises.measured) + 1)[list(premises.measured)]
    factors = _factors(ts) if max(premises.estimated) > 0 else None
    if factors is not None:  # a split sector model: its measured scheduling variables themselves (mu is theirs)
        scheduling = [sv for sv, (states, _) in zip(ts.lpv.scheduling, factors) if set(states) <= set(measured_names)]

    def mu(points):
        with np.errstate(all="ignore"):
            if factors is not None:
                return np.stack([np.broadcast_to(np.asarray(sv.values(points), dtype=float), points.shape[:-1])
                                 for sv in scheduling], -1)
            return np.asarray(ts.memberships(points), dtype=float) @ onehot
    base = mu(X)
    for label, value in (("random values", lambda: mid + half * wide * rng.uniform(-1, 1, (N, n))),
                         ("NaN", lambda: np.full((N, n), np.nan))):
        Y = X.copy()
        Y[:, others] = value()[:, others]
        try:
            moved = mu(Y)
        except (ValueError, FloatingPointError, ParameterError):
            if label == "NaN":
                continue  # memberships that refuse NaN: the random values alone decide
            raise
        bad = ~np.all(np.isclose(moved, base, rtol=1e-12, atol=1e-12), axis=-1)
        if np.any(bad):
            k = int(np.argmax(bad))
            return (f"at x = {np.array2string(X[k], precision=4)} with the unmeasured states set to {label}, mu = "
                    f"{np.array2string(base[k], precision=4)} becomes {np.array2string(moved[k], precision=4)}")
    return ""


def _split(ts, factors, split, pairs) -> tuple[Premises, str]:
    """The rules' (measured, estimated) indices from the sector model's vertex bits."""
    r = ts.n_rules
    meas = [f for f, ok in enumerate(split) if ok]
    est = [f for f, ok in enumerate(split) if not ok]

    def index(fs, i):
        return sum(factors[f][1][i] << k for k, f in enumerate(fs))
    pr = Premises(tuple(index(meas, i) for i in range(r)), tuple(index(est, i) for i in range(r)), pairs)
    names = [ts.lpv.scheduling[f].name for f in meas]
    others = [ts.lpv.scheduling[f].name for f in est]
    return pr, (f"the memberships of the scheduling variables {names} depend on measured states only and are "
                f"computed from y; those of {others} are estimated (the model's record of its premise states")
