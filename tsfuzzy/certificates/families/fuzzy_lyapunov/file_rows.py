"""The fuzzy-Lyapunov family's re-check from a certificate file: the LMIs, the level set, the rate bound.

The file's ``bounds.fuzzy_lyapunov`` holds V's matrices (the P_k of
V = x^T (sum_k h_k P_k) x with R, M, N; or the coefficients P_alpha and
exponents of a polynomial P(h), with M, N from a synthesis), the rates phi
and the level c; the rules and which fire together are the evidence's.
From these alone, in numpy:

1. every LMI, by the functions the certificate's own re-check uses
   (:func:`.lmis.recheck_fuzzy`, :func:`.polynomial.recheck_polynomial`,
   :func:`.polynomial_synthesis.recheck_finsler`), the rate vertices
   recomputed from phi; a stored hull must be the one the coefficients give;
2. the level set: each ellipsoid x^T P_b x <= c of the hull inside the
   region (so Omega_c = {V <= c} is), the stated region level that
   largest c, P = P_hi above every P_b, the extents sqrt(c (P_hi^-1)_ss) (a non-PDC law's
   V = x^T X(h)^-1 x: |x_s| <= sqrt(c max_k (X_k)_ss) in the region, P_hi >= X(h)^-1 as
   [[P_hi, I], [I, X_k]] > 0, X_hi >= X_k, the gains the law at the rules);
3. the rate bound |dh_k/dt| <= phi_k on Omega_c. When the file says
   "certified", it must hold a proof, and the memberships' structure
   (``premises``) with every scheduling variable a formula
   (:class:`~tsfuzzy.ts.expressions.StateExpression`): the proof is then
   run again from the file (:func:`.rate_proof.prove_rate`, the TS closed
   loop of the file's rules and gains, with the stated box count as its
   budget) and must prove the bound with that many boxes, the stated
   bound at least the recomputed one. A structure of Python callables
   cannot be read back: that proof is named as not covered (``tsfuzzy
   verify`` exits 2). A "conditionally certified" file states the rate
   bound as its premise, sampled (its status says so): the LMIs and the
   level set are re-checked, the premise is not.
"""

from __future__ import annotations

import itertools

import numpy as np

from ....exceptions import TsfuzzyError
from ....lmi import simplex_polynomial as sp
from ...core.certificate import Certificate
from ...core.file_data import BOUND_SLACK, CLAIM_SLACK, RecheckRow, Uncovered, agreement_row, bad, extent_rows, matrix, scaling_of
from ...core.verify import definiteness_margin, rounding_error
from .lmis import FuzzySolution, rate_vertices, recheck_fuzzy
from .non_pdc import InverseFuzzyMatrix, NonPDCSolution, recheck_non_pdc, upper_margin
from .polynomial import (MAX_CONDITIONS, PolynomialForm, PolynomialSolution, condition_count, exponents_of,
                         polya_terms, recheck_polynomial)
from .premise_rates import rate_points
from .region import box_level, reach_level

__all__ = ["fuzzy_file_rows"]

_KEY = "bounds/fuzzy_lyapunov"


def _vector(key: str, value, size: int) -> np.ndarray:
    v = matrix(key, value, (size,))
    if not np.all(v > 0):
        raise bad(key, f"{v.tolist()} must be > 0")
    return v


def _polynomial(rec: dict, r: int, n: int, pairs, max_active: int, K, phi, bits=None) -> tuple[PolynomialSolution,
                                                                                                 list]:
    """The polynomial P(h) of the file, its solution record, and the row that its stored hull is its own."""
    try:
        form = PolynomialForm(int(rec["lyapunov_degree"]), int(rec["polya_degree"]))
    except (TsfuzzyError, TypeError, ValueError) as exc:
        raise bad(f"{_KEY}/lyapunov_degree", str(exc)) from None
    try:
        exps = np.asarray(rec["exponents"], dtype=int)
    except (OverflowError, TypeError, ValueError):
        raise bad(f"{_KEY}/exponents", "is not an array of small integers") from None
    # every monomial of degree g that does not vanish on the memberships, once: a monomial left out would drop
    # its (zero) coefficient from the hull, which then no longer holds P(h)
    want = exponents_of(r, form, pairs, max_active)
    if exps.ndim != 2 or sorted(map(tuple, exps.tolist())) != sorted(want):
        raise bad(f"{_KEY}/exponents", f"must be the {len(want)} monomials of degree {form.degree} in {r} rules that "
                                       "can be nonzero (each once)")
    vertices = rate_points(phi, bits)
    if condition_count(r, form, 1 if K.shape[0] == 1 else 2, len(vertices)) > MAX_CONDITIONS:
        raise bad(f"{_KEY}/lyapunov_degree", f"with Pólya degree {form.polya} gives more than {MAX_CONDITIONS} "
                                             "coefficient LMIs (the most tsfuzzy builds)")
    C = matrix(f"{_KEY}/P_k", rec["P_k"], (exps.shape[0], n, n))
    C = (C + np.swapaxes(C, 1, 2)) / 2
    P = {tuple(int(x) for x in a): X for a, X in zip(exps, C)}
    hull = sp.hull(polya_terms(P, form, pairs, max_active))
    stored = np.asarray(rec["hull"], dtype=float)
    same = stored.shape == hull.shape and bool(np.allclose(stored, hull, rtol=1e-12, atol=0.0))
    M = N = mu = None
    if "M" in rec:
        M, N = matrix(f"{_KEY}/M", rec["M"], (n, n)), matrix(f"{_KEY}/N", rec["N"], (n, n))
        mu = float(rec["mu"])
    fm = sp.FuzzyMatrix(C, exps, hull)
    return (PolynomialSolution(fm, K, phi, None, form, M=M, N=N, mu=mu),
            [RecheckRow.check("the stored hull of P(h) is the one its coefficients give", same)])


def _evidence(cert: Certificate):
    if cert.evidence is None:
        raise bad("evidence", "is null")
    return cert.evidence


def _multiplier_row(M, N, mu) -> list:
    """A synthesis states N = mu M (its line search's mu): the stored N must be that."""
    if mu is None:
        return []
    if not (np.isfinite(mu) and mu > 0):
        raise bad(f"{_KEY}/mu", f"{mu!r} must be a number > 0")
    gap = float(np.max(np.abs(N - mu * M))) / max(float(np.max(np.abs(mu * M))), 1e-300)
    return [RecheckRow(f"N = mu M with the stated mu = {mu:.9g}", 1e-12 - gap, 0.0)]


def _non_pdc(cert: Certificate, data, rec: dict, phi, prob: dict, d) -> tuple[NonPDCSolution, list]:
    """The non-PDC law of the file (X_k, F_j, X_hi), its LMI rows, and the rows that its stored gains are the
    law at the rules (F_j X_j^-1) and X_hi is above every X_k."""
    r, n, m = prob["r"], prob["n"], prob["m"]
    X = matrix(f"{_KEY}/X_k", rec["X_k"], (r, n, n))
    X = (X + np.swapaxes(X, 1, 2)) / 2
    F = np.asarray(rec["F_j"], dtype=float)
    F = matrix(f"{_KEY}/F_j", rec["F_j"], (F.shape[0] if F.ndim == 3 and F.shape[0] in (1, r) else r, m, n))
    X_hi = matrix(f"{_KEY}/X_hi", rec["X_hi"], (n, n))
    polya = rec["polya_degree"]
    if isinstance(polya, bool) or not isinstance(polya, int) or not 0 <= polya <= 30 or \
            len(rate_points(phi, prob.get("premise_bits"))) * sp.term_count(2 + polya, r) > MAX_CONDITIONS:
        raise bad(f"{_KEY}/polya_degree", f"{polya!r} must be an integer in 0..30 whose conditions number at most "
                                          f"{MAX_CONDITIONS} (the most tsfuzzy builds)")
    mu = None if cert.input_bound is None else float(cert.input_bound["requested"])
    if mu is not None and not (np.isfinite(mu) and mu > 0):
        raise bad("input_bound/requested", f"{mu!r} must be a number > 0")
    try:
        sol = NonPDCSolution(X, F, phi, None, int(rec["polya_degree"]), (X_hi + X_hi.T) / 2, mu)
        gains = sol.K
    except np.linalg.LinAlgError:
        raise bad(f"{_KEY}/X_k", "holds a singular X_k") from None
    _, _, lmis = recheck_non_pdc(prob, sol, cert.tolerance, d)
    same = data.K.shape == gains.shape and bool(np.allclose(data.K, gains, rtol=1e-9, atol=0.0))
    rows = [RecheckRow.check("the stated gains are the law at the rules, F_j X_j^-1", same)]
    if mu is not None and cert.input_bound is not None:  # (2) holds on V <= 1: the level must be within it
        c = float(rec["level"])
        reach = sol.input_reach(c)
        rows += [RecheckRow(f"the input bound's level c = {c:.6g} <= 1 (where (2) bounds |u|)", 1.0 - c, 0.0),
                 RecheckRow(f"input bound max |u_s| <= {mu:g} on Omega_c", 1.0 - reach / (mu * (1 + BOUND_SLACK)),
                            0.0),
                 agreement_row("input bound: achieved max |u_s| on Omega_c", cert.input_bound["achieved"], reach)]
    return sol, rows + [RecheckRow(str(label), margin, cert.tolerance) for label, margin in lmis]


def _lmi_rows(cert: Certificate, data, rec: dict, phi, bits=None) -> tuple[tuple, list]:
    """((the file's P(h): a FuzzyMatrix, or an InverseFuzzyMatrix for a non-PDC law; the law: the PDC gains
    or the non-PDC law), the LMI rows and the rows of the file's own consistency)."""
    ev = _evidence(cert)
    r, n, m = data.A.shape[0], data.n, data.B.shape[2]
    prob = dict(A=data.A, B=data.B, K=data.K, n=n, m=m, r=r, pairs=tuple(ev.pairs), max_active=int(ev.max_active),
                premise_bits=bits)
    d = scaling_of(cert, n, m).state
    if rec.get("law") == "non-pdc":
        law, rows = _non_pdc(cert, data, rec, phi, prob, d)
        return (law.P, law.law), rows
    if cert.input_bound is not None:
        raise bad("input_bound", "a PDC fuzzy Lyapunov certificate states no input bound (only law='non-pdc' "
                                 "imposes one)")
    if "exponents" in rec:
        poly, rows = _polynomial(rec, r, n, prob["pairs"], prob["max_active"], data.K, phi, bits)
        if poly.M is not None and poly.N is not None:
            from .polynomial_synthesis import recheck_finsler

            _, _, lmis = recheck_finsler(prob, poly, cert.tolerance, d)
            rows += _multiplier_row(poly.M, poly.N, poly.mu)
        else:
            _, _, lmis = recheck_polynomial(prob, poly, cert.tolerance, d)
        fm = poly.P
    else:
        Pk = matrix(f"{_KEY}/P_k", rec["P_k"], (r, n, n))
        Pk = (Pk + np.swapaxes(Pk, 1, 2)) / 2
        R = matrix(f"{_KEY}/R", rec["R"], (n, n))
        M, N = matrix(f"{_KEY}/M", rec["M"], (n, n)), matrix(f"{_KEY}/N", rec["N"], (n, n))
        mu = None if rec.get("mu") is None else float(rec["mu"])
        sol = FuzzySolution(P=Pk, R=(R + R.T) / 2, M=M, N=N, K=data.K, phi=phi, mu=mu, t=None,
                            vertices=rate_vertices(phi) if rec.get("rate_term", "slack") == "vertices" else None)
        _, _, lmis = recheck_fuzzy(prob, sol, cert.tolerance, d)
        rows, fm = _multiplier_row(M, N, mu), sp.FuzzyMatrix.linear(Pk)
    return (fm, data.K), rows + [RecheckRow(str(label), margin, cert.tolerance) for label, margin in lmis]


def _level_rows(cert: Certificate, data, rec: dict, fm) -> tuple[float, list]:
    """The level c and the rows of the level set (module notes, step 2)."""
    roa, region = cert.region_of_attraction, cert.region
    if not roa or not region:
        raise bad("region_of_attraction", "a fuzzy Lyapunov certificate states its level set in the model's region")
    c = float(rec["level"])
    if not (np.isfinite(c) and c > 0):
        raise bad(f"{_KEY}/level", f"{c!r} must be a number > 0")
    if isinstance(fm, InverseFuzzyMatrix):  # Omega_c reaches |x_s| <= sqrt(c max_k (X_k)_ss)
        largest = reach_level(fm.reach(), region, cert.state_names)
        if cert.input_bound is not None:  # and the input bound (2) holds on V <= 1
            largest = min(largest, 1.0)
        upper = RecheckRow("[[P_hi, I], [I, X_k]] > 0", upper_margin(data.P, fm.X), 0.0)
    else:
        largest = box_level(fm.hull, region, cert.state_names)
        upper = RecheckRow("P_hi - P_k > 0", min(definiteness_margin(data.P - Pb, None, rounding_error(
            np.abs(data.P) + np.abs(Pb))) for Pb in fm.hull), 0.0)
    rows = [RecheckRow.check(f"the region of attraction's level {roa['level']!r} is the level c = {c:.9g}",
                             float(roa["level"]) == c),
            RecheckRow(f"each ellipsoid x^T P_b x <= {c:.6g} of P(h)'s hull inside the region (so Omega_c is)",
                       (largest * (1 + CLAIM_SLACK) - c) / max(largest, 1e-300), 0.0),
            agreement_row("the region level (the largest c that fits the region)", rec["region_level"], largest),
            upper]
    if rec.get("phi_max") is not None:
        phi = np.asarray(rec["membership_rate"], dtype=float)
        rows.append(RecheckRow.check(f"phi_max = {rec['phi_max']!r} is the rate every LMI was built with",
                                     bool(np.all(phi == float(rec["phi_max"])))))
    return c, rows + extent_rows(cert, np.linalg.inv(data.P))


def _premise_model(cert: Certificate, data, record):
    """The TS model of the file's rules with the memberships of its premises record, or None when the record
    is absent or holds Python callables (no formula)."""
    if not isinstance(record, dict):
        return None
    if record.get("kind") != "grid" and any(t is None for t in record.get("expressions", [None])):
        return None
    from ....ts.grid_premises import GridPremises
    from ....ts.model import TSModel
    from ....ts.premises import AffinePremises

    try:
        form: GridPremises | AffinePremises
        if record.get("kind") == "grid":
            form = GridPremises.from_record(record, cert.state_names)
        else:
            form = AffinePremises.from_record(record, cert.state_names)
        return TSModel.from_matrices(list(data.A), list(data.B), form.memberships, state_names=cert.state_names,
                                     input_names=_evidence(cert).input_names, region=dict(cert.region or {}),
                                     premise_form=form)
    except (TsfuzzyError, KeyError, TypeError, ValueError, OverflowError) as exc:
        raise bad(f"{_KEY}/premises", f"is not a structure of the memberships ({exc})") from None


def _structure_row(cert: Certificate, ts) -> RecheckRow:
    """The rule structure the LMIs were built for (evidence pairs, max_active) holds every pair that can fire together
    on the premises' memberships: a grid's neighbours, every pair of affine-weight products (not taken from a
    sample, which a narrow overlap could slip between): fewer pairs would drop conditions."""
    ev = _evidence(cert)
    given = {tuple(sorted(map(int, p))) for p in ev.pairs}
    form, r = ts.premise_form, ts.n_rules
    if hasattr(form, "combos"):  # a grid: rules fire together iff their points are neighbours on every axis
        combos = form.combos
        fired = {(i, j) for i in range(r) for j in range(i + 1, r)
                 if all(abs(a - b) <= 1 for a, b in zip(combos[i], combos[j]))}
        most = min(r, 2 ** len(form.grids))
    else:  # products of affine weights: every pair may fire (a sample could miss a narrow overlap)
        fired, most = {(i, j) for i in range(r) for j in range(i + 1, r)}, r
    return RecheckRow.check(f"the LMIs' rule structure (pairs {sorted(given)}, max_active {ev.max_active}) holds every "
                            f"pair the premises' memberships can fire ({sorted(fired)}, at most {most} at once)",
                            fired <= given and most <= ev.max_active)


def _rate_rows(cert: Certificate, data, rec: dict, fm, law, phi, c: float) -> list:
    """The rate bound (module notes, step 3), and the rule structure when the premises can be rebuilt."""
    proof = rec.get("rate_proof")
    record = rec.get("premises")
    ts = _premise_model(cert, data, record)
    head = [] if ts is None else [_structure_row(cert, ts)]
    if cert.status != "certified":
        return head + [RecheckRow.check("a conditional certificate states no rate proof", proof is None)]
    if not isinstance(proof, dict):
        return head + [RecheckRow.check("a 'certified' fuzzy Lyapunov file holds the proof of its rate bound", False)]
    stated = matrix(f"{_KEY}/rate_proof/bound", proof["bound"], phi.shape)
    boxes = int(proof["boxes"])
    rows = head + [RecheckRow(f"the stated proved rate bound {np.array2string(stated, precision=4)} <= phi",
                              float(np.min(1.0 - stated / phi)), 0.0)]
    what = f"{_KEY}/rate_proof: the bound |dh_k/dt| <= phi_k proved on Omega_c"
    if not isinstance(record, dict):
        return rows + [Uncovered(f"{what} (the file holds no structure of the memberships to prove it from)")]
    if ts is None:
        return rows + [Uncovered(f"{what} (the memberships' scheduling variables were Python callables, which a "
                                 "file does not hold; write them as formulas, StateExpression, to have it re-checked)")]
    from .rate_proof import MAX_BOXES, prove_rate

    again = prove_rate(ts, fm, law, phi, c, max_boxes=min(max(boxes, 1), MAX_BOXES),
                       per_premise=rec.get("rate_of") == "premises")
    rows.append(RecheckRow.check(f"the rate bound proved again from the file's premises ({again.status}: "
                                 f"{again.message})", again.status == "proved"))
    if again.status == "proved" and again.bound is not None:
        rows.append(RecheckRow.check(f"the stated box count {boxes} is the proof's {again.boxes}", again.boxes == boxes))
        rows.append(RecheckRow(f"the stated proved bound >= the recomputed {np.array2string(again.bound, precision=6)}",
                               float(np.min(stated - again.bound)), 0.0))
    return rows


def _premise_bits(rec: dict, r: int):
    """The rules' premise vertices (r, p) of a file whose rates are per premise (``rate_of``), else None."""
    if rec.get("rate_of") is None:
        return None
    premises = rec.get("premises")
    if not isinstance(premises, dict):
        raise bad(f"{_KEY}/rate_of", "rates per premise need the premises' structure (bounds/fuzzy_lyapunov/premises)")
    bits = np.asarray(premises["vertices"], dtype=int)
    p = bits.shape[1] if bits.ndim == 2 else -1
    if bits.shape[0] != r or p < 1 or sorted(map(tuple, bits.tolist())) != sorted(
            itertools.product((0, 1), repeat=p)):
        raise bad(f"{_KEY}/premises/vertices", f"must list every corner of {{0, 1}}^p once, one per rule ({r})")
    if "exponents" not in rec and rec.get("law") != "non-pdc":
        raise bad(f"{_KEY}/rate_of", "rates per premise are checked by the polynomial or non-PDC conditions")
    return bits


def fuzzy_file_rows(cert: Certificate, data) -> list:
    """Every condition of the module notes, rebuilt from the file (rows; an :class:`Uncovered` for a proof the
    file cannot redo)."""
    rec = (cert.bounds or {}).get("fuzzy_lyapunov")
    if not isinstance(rec, dict):
        raise bad(_KEY, "a fuzzy Lyapunov certificate states its matrices there")
    r = data.A.shape[0]
    if data.K.shape[0] not in (1, r):
        raise bad("gains", f"holds {data.K.shape[0]} gains for {r} rules")
    bits = _premise_bits(rec, r)
    phi = _vector(f"{_KEY}/membership_rate", rec["membership_rate"], r if bits is None else bits.shape[1])
    (fm, law), rows = _lmi_rows(cert, data, rec, phi, bits)
    c, level = _level_rows(cert, data, rec, fm)
    return rows + level + _rate_rows(cert, data, rec, fm, law, phi, c)
