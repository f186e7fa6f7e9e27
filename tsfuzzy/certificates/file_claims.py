"""What a certificate file claims must be what its family's re-check proves, and its structure consistent.

A file that states a claim no re-check of its family reads (a saturation
block on a PDC file, a decay rate on an L2-gain file, a gain bound the LMIs
never saw) claims more than it proves: each such claim is a failing row.
So is a rule structure that contradicts itself (pairs with max_active 1,
evidence and model records that disagree) and a region that excludes the
equilibrium. Found by adversarial reads of the re-check from the file.

The file's own record of its re-check is a claim too (:func:`stated_margin_rows`):
each ``conditions`` entry states that its LMI holds with at least that margin,
so it must not exceed the margin recomputed here for the same label, and
``verified_margin`` must be the smallest of them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..exceptions import TsfuzzyError
from .core.certificate import Certificate
from .core.file_data import RecheckRow

__all__ = ["unproved_claims", "structure_rows", "stated_margin_rows", "MARGIN_SLACK"]

#: how far a stated margin may exceed the recomputed one: absolute, and relative (a file of an older
#: tsfuzzy may have been re-checked without the rounding term of the "P > 0" row, ~1e-13)
MARGIN_SLACK = (1e-12, 1e-9)

#: the claims each family of LMIs re-checks (a file that states any other claims more than it proves)
_PROVED: dict[str, frozenset] = {
    "pdc": frozenset({"decay_rate", "input_bound", "output_bound", "bounds:alpha", "bounds:outputs",
                      "bounds:extents", "region_of_attraction"}),
    "saturated": frozenset({"decay_rate", "saturation", "gain_bound", "bounds:alpha", "bounds:outputs",
                            "bounds:extents", "region_of_attraction"}),
    "hinf": frozenset({"bounds:l2_gain", "bounds:C", "bounds:D", "region_of_attraction"}),
    "cost": frozenset({"bounds:cost", "region_of_attraction"}),
    "discrete": frozenset({"decay_rate", "input_bound", "bounds:discrete"}),
    "parameter-dependent": frozenset({"decay_rate", "bounds:parameter_dependent"}),
    "norm-bounded": frozenset({"decay_rate", "bounds:norm_bounded", "region_of_attraction"}),
    "sampled-data": frozenset({"decay_rate", "input_bound", "bounds:sampled_data", "region_of_attraction"}),
    "observer-based": frozenset({"decay_rate", "input_bound", "bounds:observer", "region_of_attraction"}),
    "fuzzy-lyapunov": frozenset({"bounds:fuzzy_lyapunov", "region_of_attraction", "input_bound"}),
}


#: the families whose V is not x^T P x, with the kind their files state
_OWN_KIND = {"parameter-dependent": ("parameter-dependent", "V = x^T P(alpha) x"),
             "sampled-data": ("lyapunov-krasovskii", "V = x^T P x + T int int x'^T R x'"),
             "fuzzy-lyapunov": ("fuzzy-lyapunov", "V = x^T P(h(x)) x")}


def _claims(cert: Certificate) -> list[str]:
    """The claims a file states: its non-null claim fields (and each key of ``bounds``)."""
    out = [name for name in ("decay_rate", "input_bound", "output_bound", "region_of_attraction", "saturation",
                             "gain_bound") if getattr(cert, name) is not None]
    return out + [f"bounds:{k}" for k in (cert.bounds or {})]


def unproved_claims(cert: Certificate, family: str) -> list:
    """A failing row per claim the family's re-check does not prove (a tampered or foreign field)."""
    proved = _PROVED.get(family, frozenset())
    false = [f"the file claims {name.replace(':', ' ')}, which a {family!r} certificate does not prove (nothing "
             "re-checks it)" for name in _claims(cert) if name not in proved]
    if family in _OWN_KIND:  # a V that is not x^T P x: its own kind
        kind, what = _OWN_KIND[family]
        if cert.kind != kind:
            false.append(f"the file's kind {cert.kind!r} does not match its evidence (the {family} LMIs certify "
                         f"{what}: kind {kind!r})")
    elif cert.kind not in ("quadratic-stability", "invariant-ellipsoid"):  # every other family's V is x^T P x
        false.append(f"the file's kind {cert.kind!r} does not match its evidence (the {family!r} LMIs certify a "
                     "quadratic V = x^T P x: 'quadratic-stability' or 'invariant-ellipsoid')")
    if family != "sampled-data" and "under the sampled-data law" in (cert.scope or ""):
        false.append(f"the file's scope states a sampled-data law, which a {family!r} certificate does not prove "
                     "(its LMIs are of the continuous law)")
    if family != "observer-based" and "under the observer-based law" in (cert.scope or ""):
        false.append(f"the file's scope states an observer-based law, which a {family!r} certificate does not "
                     "prove (its LMIs are of state feedback)")
    if cert.status == "conditionally certified" and family != "fuzzy-lyapunov":
        false.append(f"the file says 'conditionally certified', but its {family!r} LMIs are unconditional (only a "
                     "fuzzy-lyapunov certificate rests on a sampled assumption)")
    if cert.kind == "invariant-ellipsoid" and cert.decay_rate is not None:
        false.append("the file claims a decay rate for an invariant-ellipsoid certificate (its rate is bounds/alpha)")
    return [RecheckRow.check(label, False) for label in false]


def structure_rows(cert: Certificate, data: Any) -> list:
    """The rule structure must be consistent: pairs of distinct rules, 1 <= max_active <= r, pairs only if
    two rules may fire together, and the same structure as the model record; the region must hold 0."""
    ev = cert.evidence
    if ev is None:
        return []
    r = data.A.shape[0]
    pairs = {tuple(sorted((int(i), int(j)))) for i, j in ev.pairs}
    ok = all(0 <= i < j < r for i, j in pairs) and 1 <= ev.max_active <= r and not (pairs and ev.max_active < 2)
    rows = [RecheckRow.check(f"rule structure: pairs {sorted(pairs)} of {r} rules with max_active {ev.max_active}",
                             ok)]
    model = cert.model or {}
    rows.append(RecheckRow.check(f"the model record's {model.get('rules')} rules and states {model.get('states')} "
                                 f"are the evidence's {r} rules and states {list(cert.state_names)}",
                                 model.get("rules") == r and list(model.get("states", [])) == list(cert.state_names)))
    dist = model.get("disturbance")
    if isinstance(dist, dict) and data.w_max is not None:
        same = np.array_equal(np.asarray(dist["w_max"], dtype=float).ravel(), np.asarray(data.w_max).ravel())
        rows.append(RecheckRow.check("the model record's w_max is the evidence's", same))
    if model.get("pairs") is not None or "max_active" in model:
        same = model.get("max_active") == ev.max_active and (
            model.get("pairs") is None or {tuple(sorted(p)) for p in model["pairs"]} == pairs)
        rows.append(RecheckRow.check("rule structure: evidence and model record agree", same))
    for name, (lo, hi) in (cert.region or {}).items():
        rows.append(RecheckRow.check(f"region {name} in [{lo:g}, {hi:g}] contains the equilibrium 0", lo < 0 < hi))
    if cert.family == "saturated" and cert.region:  # its LMIs keep the ellipsoid in a box: it must lie in the region
        names = list(cert.state_names)
        box = {int(k): float(b) for k, b in ev.box}
        for name, (lo, hi) in cert.region.items():
            k = names.index(name) if name in names else -1
            held = k in box and box[k] <= min(-lo, hi) * (1 + 1e-12)
            rows.append(RecheckRow.check(f"the ellipsoid's box holds the region's {name} bound", held))
    return rows


def stated_margin_rows(cert: Certificate, rows: list) -> tuple[list, list]:
    """The file's ``conditions`` and ``verified_margin`` against the recomputed ``rows``; (rows, unmatched).

    A stated margin m of condition L claims L holds with margin >= m: it fails when m exceeds the margin
    recomputed for L by more than :data:`MARGIN_SLACK` (a smaller stated margin is a weaker, true claim).
    ``verified_margin`` must be the smallest stated margin of the LMIs (the rows whose pass mark is the
    tolerance), and, in a verified file, at least its tolerance. ``unmatched`` names each stated condition
    no recomputed row has the label of (the re-check does not cover it: ``tsfuzzy verify`` exits 2).
    """
    recomputed = {r.label: r for r in rows}
    out, unmatched = [], []
    absolute, relative = MARGIN_SLACK
    for label, stated in cert.conditions:
        if label not in recomputed:
            unmatched.append(f"conditions: {label!r} (no condition of the re-check has this label)")
            continue
        exact = recomputed[label].margin
        out.append(RecheckRow(f"stated margin {stated:.6g} of {label} <= its recomputed margin {exact:.6g}",
                              exact + absolute + relative * abs(exact) - float(stated), 0.0))
    if cert.verified_margin is not None:
        if not cert.conditions:
            unmatched.append("verified_margin (the file states no conditions it is the smallest margin of)")
        else:  # the LMIs' margins (a row with its own pass mark, as sum beta <= alpha, is not one)
            lmis = [float(m) for lab, m in cert.conditions
                    if lab in recomputed and recomputed[lab].threshold == cert.tolerance] or [
                float(m) for _, m in cert.conditions]
            smallest = min(lmis)
            out.append(RecheckRow.check(f"verified_margin {cert.verified_margin:.6g} is the smallest stated LMI "
                                        f"margin {smallest:.6g}", float(cert.verified_margin) == smallest))
        if cert.verified:  # a verified file's own smallest margin passes its own pass mark
            out.append(RecheckRow(f"verified_margin {cert.verified_margin:.6g} >= the file's tolerance "
                                  f"{cert.tolerance:g}", float(cert.verified_margin) - float(cert.tolerance), 0.0))
    return out, unmatched


def box_rows(cert: Certificate, data: Any) -> list:
    """The parameter box a robust certificate states: its rules must be the box's vertices.

    With the plant record a builder left in ``model.info.plant``
    (:func:`tsfuzzy.models.friction_bounds.plant_record`), the vertices are
    rebuilt from the record and the stated box and must equal the evidence's
    rules (A, B, E, w_max, to 1e-12 relative): a box widened in the file, or
    a plant changed, fails. A box stated with rules given as matrices has no
    record: its scope says the user stated it (nothing to rebuild).
    """
    from ..models.friction_bounds import model_from_record
    from ..ts.uncertainty import ParameterBox

    model = cert.model or {}
    doc = model.get("uncertainty")
    scope = cert.scope or ""
    if doc is None:  # a scope that names a box the file does not hold claims what nothing here proves
        return [RecheckRow.check("the scope names no parameter box (the file holds none)", False)] \
            if "robust over the box" in scope else []
    try:
        box = ParameterBox.from_dict(doc)
    except TsfuzzyError as exc:
        return [RecheckRow.check(f"model/uncertainty is a parameter box ({exc})", False)]
    info = model.get("info") or {}
    record = info.get("plant")
    if record is not None:
        how = ""
    elif isinstance(info.get("cover"), str):
        how = f" ({info['cover']})"
    else:
        how = " (the rules given as its vertices: your statement, not checked)"
    rows = [RecheckRow.check(f"the scope names the file's box {box.describe()}"
                             + (", and that its cover is not proved" if how else ""),
                             f"robust over the box {box.describe()}{how}:" in scope)]
    premise_of = info.get("premise_of")
    if premise_of is not None:  # one gain per premise: the law must not use the parameters
        rows.append(_tied_row(data.K, premise_of))
    if record is None:
        return rows
    label = "the rules are the vertices of the stated box, rebuilt from the file's plant record"
    try:
        ts = model_from_record(record, ParameterBox.from_dict(doc))
    except TsfuzzyError as exc:
        return rows + [RecheckRow.check(f"{label} ({exc})", False)]
    rebuilt = [np.asarray(ts.As, dtype=float), np.asarray(ts.Bs, dtype=float),
               None if ts.E_rules is None else np.asarray(ts.E_rules, dtype=float),
               None if ts.w_max is None else np.asarray(ts.w_max, dtype=float)]
    stored = [data.A, data.B, data.E, data.w_max]
    same = all((a is None and b is None) or (a is not None and b is not None and a.shape == b.shape
                                              and np.allclose(a, b, rtol=1e-12, atol=0.0))
               for a, b in zip(rebuilt, stored))
    return rows + [RecheckRow.check(label, same)]


def _tied_row(K, premise_of) -> RecheckRow:
    """The rules of one premise share their gain at every parameter vertex (the law uses the premises only)."""
    label = "the gains of each premise are the same at every parameter vertex (the law needs no parameter)"
    try:
        groups: dict[int, list[int]] = {}
        for j, p in enumerate(premise_of):
            groups.setdefault(int(p), []).append(j)
        K = np.asarray(K, dtype=float)
        ok = K.shape[0] == len(premise_of) and all(np.array_equal(K[js], np.broadcast_to(K[js[0]], K[js].shape))
                                                   for js in groups.values())
    except (TypeError, ValueError, IndexError):
        ok = False
    return RecheckRow.check(label, ok)
