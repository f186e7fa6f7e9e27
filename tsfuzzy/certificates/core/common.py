"""What every certificate entry shares: the model's facts, the gains' shape, the fixed fields.

:func:`tsfuzzy.certify`, :func:`tsfuzzy.synthesize`, the saturated-actuator
certificates (:mod:`tsfuzzy.certificates.families.saturated.saturation`) and feasibility maps
(:mod:`tsfuzzy.certificates.sweep`) build their certificates from these
pieces, so a scope, a refusal or a shape error reads the same in each.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._stability import is_stable_eigenvalue
from ..._validation import check_degree, check_finite_array
from ...exceptions import ParameterError, ShapeError
from ...lmi.relaxations import get_relaxation
from ...lmi.solvers import check_solver
from ...ts.uncertainty import VARIATION
from .arguments import check_model
from .certificate import Certificate
from .problem import Setup

__all__ = ["Design", "start_level", "output_vector", "setup_for", "check_gains", "scope_of", "region_of_attraction",
           "necessary_conditions", "model_info", "membership_scope", "base_fields", "refusal_certificate",
           "refusal"]


@dataclass(frozen=True, eq=False)
class Design:
    """Synthesized gains and their certificate: what :func:`tsfuzzy.synthesize` returns.

    Attributes
    ----------
    gains : ndarray of shape (r, m, n), or None
        The PDC gains (u = -sum_j h_j K_j x); None when no certificate came out.
    certificate : Certificate
        The certificate, re-checked in numpy (``certificate.verified``).
    ts : TSModel
        The model the gains were synthesized for.
    observer_gains : ndarray of shape (r, n, p), or None
        The TS observer gains L_j of an observer-based design (``synthesize(ts, measured=...)``); None otherwise.
    law : NonPDC or None
        The controller of a non-PDC design (``synthesize(ts, lyapunov="fuzzy", law="non-pdc")``: u =
        -F(h) X(h)^-1 x, :class:`tsfuzzy.NonPDC`; ``gains`` is then None); None otherwise.
    verified : bool
        ``certificate.verified``.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-1, -1]], [[0, 1], [-2, -1]]], [[[0], [1]]],
    ...                                memberships=lambda x: np.stack([np.ones(x.shape[:-1]) / 2] * 2, -1))
    >>> design = tsf.synthesize(ts)
    >>> design.verified, design.certificate.verified
    (True, True)
    """

    gains: np.ndarray | None
    certificate: Certificate
    ts: object
    observer_gains: np.ndarray | None = None
    law: Any = None

    @property
    def verified(self) -> bool:
        return self.certificate.verified

    def _gains_text(self) -> str:
        if self.law is not None:
            return f"non-PDC law F(h) X(h)^-1 ({len(self.law.X)} rules)"
        if self.gains is None:
            return "no gains"
        return "gains " + "x".join(str(s) for s in np.shape(self.gains))

    def __repr__(self) -> str:
        cert = repr(self.certificate)
        inner = cert[len("Certificate("):-1] if cert.startswith("Certificate(") else cert
        return f"Design({inner}; {self._gains_text()})"

    def _repr_html_(self) -> str:
        g = self._gains_text() + (" (rules x inputs x states)" if self.gains is not None else "")
        return (f"<div class='tsfuzzy-design'>{self.certificate._repr_html_()}"
                f"<p style='margin:0.2em 0'>Design: {html.escape(g)}</p></div>")


def output_vector(ts, output):
    n = ts.n_states
    if output is None:
        output = ts.state_names[0]
    if isinstance(output, str):
        if output not in ts.state_names:
            raise ShapeError(f"output {output!r} is not a state; states are {ts.state_names}")
        c = np.zeros(n)
        c[ts.state_names.index(output)] = 1.0
        return output, c
    c = check_finite_array("output", output).reshape(-1)
    if c.shape != (n,):
        raise ShapeError(f"output must be a state name or a vector of shape ({n},), found {c.shape}")
    return "c x", c


def setup_for(ts, K, relaxation, degree):
    """The LMI problem's data for ``ts`` (whose memberships the entry has just checked: :func:`check_model`)."""
    rel = get_relaxation(relaxation)
    degree = check_degree(degree)
    common = not ts.has_memberships or (K is not None and K.shape[0] == 1)
    pairs = ts.pairs if ts.has_memberships else tuple((i, j) for i in range(ts.n_rules) for j in range(i + 1, ts.n_rules))
    E = W = None
    if ts.E is not None:
        E = ts.E_rules
        q = E.shape[2]
        W = np.sqrt(q) * np.asarray(ts.w_max, dtype=float)
        if np.any(W <= 0):
            raise ShapeError("w_max must be > 0 for an invariant-ellipsoid certificate")
    tied = getattr(ts, "premise_of", None) if K is None and not common else None  # a synthesis ties its gains
    return Setup(ts.As, ts.Bs, K, common, pairs, ts.max_active if ts.has_memberships else ts.n_rules, rel,
                 int(degree), E, W, tied)


def check_gains(ts, gains):
    if gains is None:
        raise ShapeError("certify needs gains (r, m, n) or (m, n); to find gains use synthesize(ts)")
    K = check_finite_array("gains", gains)
    if K.ndim == 2:
        K = K[None]
    counts = (1, ts.n_rules) + (() if getattr(ts, "premise_of", None) is None else (max(ts.premise_of) + 1,))
    if K.ndim != 3 or K.shape[1:] != (ts.n_inputs, ts.n_states) or K.shape[0] not in counts:
        raise ShapeError(f"gains must have shape ({ts.n_rules}, {ts.n_inputs}, {ts.n_states}) or "
                         f"({ts.n_inputs}, {ts.n_states}), found {np.shape(gains)}")
    premise_of = getattr(ts, "premise_of", None)
    if premise_of is not None:  # one gain per premise, the same at every parameter vertex
        n_premises = max(premise_of) + 1
        if K.shape[0] == n_premises and n_premises != ts.n_rules:
            return K[list(premise_of)]
        if K.shape[0] == ts.n_rules:
            for i in range(n_premises):
                group = K[[j for j, p in enumerate(premise_of) if p == i]]
                if not np.array_equal(group, np.broadcast_to(group[0], group.shape)):
                    raise ParameterError(f"gains: the rules of premise {i + 1} at different parameter vertices have "
                                         "different gains; the law would need the unknown parameters: give one gain "
                                         f"per premise ({n_premises}, {ts.n_inputs}, {ts.n_states})")
    if K.shape[0] > 1 and not ts.has_memberships:
        raise ShapeError("this TS model is a polytope without memberships: give one common gain (m, n)")
    return K


def scope_of(ts):
    """What a certificate of ``ts`` is about: the scope its builder recorded (``ts.origin``), else by exactness."""
    origin = getattr(ts, "origin", None)
    if origin is not None:
        scope = origin.scope
    elif ts.exact:
        scope = "the plant, as represented exactly by the given rules"
    else:
        scope = "the TS model as given (rules, memberships and any disturbance bound)"
    return scope + uncertainty_scope(ts)


def uncertainty_scope(ts) -> str:
    """The scope's clause naming the parameter box the rules' vertices cover ("" for a model without one)."""
    box = getattr(ts, "uncertainty", None)
    if box is None:
        return ""
    if "plant" in ts.info:  # a builder's record: the vertices proved to cover the box, rebuilt by verify
        how = ""
    elif "cover" in ts.info:
        how = f" ({ts.info['cover']})"
    else:
        how = " (the rules given as its vertices: your statement, not checked)"
    law = ("; the law schedules on the premises only (one gain per premise at every vertex)"
           if getattr(ts, "premise_of", None) is not None else "")
    return f"; robust over the box {box.describe()}{how}: {VARIATION}{law}"


def start_level(x0, phi, P) -> float | None:
    """The level of V = x^T P x that holds the initial states: x0^T P x0, or phi^2 lambda_max(P) for the ball
    ||x0|| <= phi (the largest V on it); None when neither is given."""
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        return float(x0 @ P @ x0)
    if phi is not None:
        return float(phi) ** 2 * float(np.linalg.eigvalsh(P).max())
    return None


def region_of_attraction(ts, P):
    if not (ts.exact and ts.region):
        return None, []
    Pinv = np.linalg.inv(P)
    notes, levels = [], []
    for name, (lo, hi) in ts.region.items():
        k = ts.state_names.index(name)
        if not lo < 0 < hi:
            notes.append(f"the region's {name} in [{lo:g}, {hi:g}] does not contain the equilibrium 0")
            return {"level": 0.0, "extents": {}}, notes
        levels.append(min(-lo, hi) ** 2 / Pinv[k, k])
    c = float(min(levels))
    ext = {name: float(np.sqrt(c * Pinv[k, k])) for k, name in enumerate(ts.state_names)}
    return {"level": c, "extents": ext}, notes


def necessary_conditions(ts, K, synthesis):
    """Necessary conditions: each rule's own closed loop (or pair) must be Hurwitz / stabilizable."""
    reasons = []
    diag = ts.diagnose()
    autonomous = all(not np.any(r.B) for r in ts.rules)
    for d in diag:
        if autonomous:
            worst = max(d.eigenvalues, key=lambda e: e.real)
            if not is_stable_eigenvalue(worst, ts.rules[d.index].A):
                reasons.append(f"vertex {d.index + 1} ({d.label}) of the closed loop is not Hurwitz (eigenvalue "
                               f"{worst:.3g}): no quadratic certificate exists for these gains")
        elif not d.stabilizable:
            modes = "; ".join(str(m) for m in d.uncontrollable)
            reasons.append(
                f"rule {d.index + 1} ({d.label}) has an uncontrollable mode that is not stable ({modes}): no gain "
                "moves it, so V' cannot be negative along it and no quadratic certificate exists for any gains")
    if not synthesis and not reasons:
        # every rule's closed loop in one batched eigvals call
        loops = np.linalg.eigvals(np.stack([rule.A - rule.B @ (K[0] if K.shape[0] == 1 else K[i])
                                            for i, rule in enumerate(ts.rules)]))
        for i, rule in enumerate(ts.rules):
            lam = loops[i]
            if not is_stable_eigenvalue(lam[np.argmax(lam.real)], rule.A):
                reasons.append(f"rule {i + 1} ({rule.label}) with its own gain has a closed-loop eigenvalue "
                               f"{lam[np.argmax(lam.real)]:.3g} with real part >= 0: U_ii < 0 is impossible")
    return reasons, tuple(d.summary() for d in diag)


def model_info(ts):
    return {"kind": ts.kind, "rules": ts.n_rules, "exact": bool(ts.exact), "states": list(ts.state_names),
            "labels": [r.label for r in ts.rules], "max_active": ts.max_active,
            "pairs": [list(p) for p in ts.pairs] if ts.has_memberships else None,
            "memberships": None if ts.membership_check is None else ts.membership_check.describe(),
            "disturbance": None if ts.E is None else {"E": np.asarray(ts.E).tolist(),
                                                      "w_max": np.asarray(ts.w_max).tolist()},
            "info": {k: v for k, v in ts.info.items() if isinstance(v, (int, float, str, dict, list))},
            "uncertainty": None if getattr(ts, "uncertainty", None) is None else ts.uncertainty.to_dict()}


def membership_scope(ts):
    check = ts.membership_check
    if check is None:
        return "; the rules are polytope vertices with unknown weights (one common gain)"
    out = "; " + check.describe()
    if getattr(ts, "structure_given", False):
        out += ("; the rule pairs and max_active given with the model are assumed, not proved: they were checked "
                "on that sample only, and a rule firing between its points would not be seen")
    return out


def base_fields(ts, setup, solver, tolerance, diagnosis, family: str = "pdc"):
    """The fields every certificate of ``family`` for ``ts`` shares (kind, relaxation, scope, model, ...)."""
    kind = "invariant-ellipsoid" if setup.ellipsoid else "quadratic-stability"
    return dict(kind=kind, family=family, relaxation=setup.relaxation.name,
                relaxation_reference=setup.relaxation.reference,
                degree=setup.degree, solver=solver, tolerance=tolerance, region=ts.region,
                scope=scope_of(ts) + membership_scope(ts),
                state_names=ts.state_names, model=model_info(ts), diagnosis=diagnosis)


def refusal_certificate(base, reasons, K, why_not_run):
    return Certificate(verified=False, status="not certified", reasons=tuple(reasons), solver_status=why_not_run,
                       solver_group="not run", solve_seconds=0.0, margin=None, verified_margin=None, P=None,
                       gains=None if K is None else K, decay_rate=None, **base)


def refusal(ts, reasons, relaxation: str = "wtg1996", *, degree: int = 1, solver: str = "CLARABEL",
            tolerance: float = 1e-9) -> Certificate:
    """A "not certified" certificate with the given reasons, for when no LMI can be posed (e.g. no gains)."""
    setup = setup_for(check_model(ts), None, relaxation, degree)
    diagnosis = tuple(d.summary() for d in ts.diagnose())
    return refusal_certificate(base_fields(ts, setup, check_solver(solver), tolerance, diagnosis), reasons, None,
                    "not run: nothing to check")
