"""What the observer measures (y = C x), its gains' shapes, and whether the law's premises are measured."""

from __future__ import annotations

from itertools import product

import numpy as np

from ...._validation import check_finite_array, check_matrix
from ....exceptions import ParameterError, ShapeError
from .joint import Premises

__all__ = ["check_measured", "check_observer_gains", "premise_states", "resolve_premises"]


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
        return C, "(" + ", ".join(names[k] for k in idx) + ")"
    C = check_finite_array("measured", measured)
    if C.ndim == 1:
        C = C[None]
    C = check_matrix("measured (the output matrix C)", C, (None, n))
    if C.shape[0] == 0 or np.linalg.matrix_rank(C) < C.shape[0]:
        raise ShapeError(f"measured: C must have full row rank (independent outputs), got rank "
                         f"{np.linalg.matrix_rank(C)} for {C.shape[0]} rows")
    return C, "C x with C = " + np.array2string(C, precision=6, separator=", ").replace("\n", "")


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
    """(Premises, a scope note): a membership is measured only where it is known (or stated) to be.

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
    if known is not None:
        unmeasured = sorted(set(known) - names)
        if not unmeasured:
            return Premises.every_rule(r, "measured", pairs), (
                f"the memberships depend on {list(known)} only, all measured (the model's record of its premise "
                "states)")
        if premises == "measured":
            raise ParameterError(f"premises='measured': the memberships depend on {unmeasured}, which are not "
                                 f"measured ({sorted(names)} are): leave premises=None (estimated premises) or "
                                 "measure them")
        factors = _factors(ts)
        if factors is not None:
            split = [set(states) <= names for states, _ in factors]
            if any(split):
                return _split(ts, factors, split, pairs)
        return Premises.every_rule(r, "estimated", pairs), ""
    if premises == "measured":
        return Premises.every_rule(r, "measured", pairs), (
            f"the memberships depend on the measured states {sorted(names)} only: your statement "
            "(premises='measured'), not checked: the model does not record its premise states")
    return Premises.every_rule(r, "estimated", pairs), ""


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
                f"computed from y; those of {others} are estimated (the model's record of its premise states)")
