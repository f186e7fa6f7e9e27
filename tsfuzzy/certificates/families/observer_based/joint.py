"""The joint loop of an observer-based PDC law: the plant state x and the estimation error e = x - x_hat.

The plant x' = sum_i h_i(x) (A_i x + B_i u), y = C x, runs with the TS
observer and the PDC law on the estimate (Tanaka & Wang 2001, ch. 4;
Tanaka, Ikeda & Wang 1998)::

    x_hat' = sum_j g_j (A_j x_hat + B_j u + L_j (y - C x_hat)),
    u      = -sum_k g_k K_k x_hat,

where g are the weights the controller computes. Each rule i is a pair
(m, e) of a *measured* premise index m and an *estimated* one e, with
h_(m,e)(x) = mu_m(x) nu_e(x): mu depends on measured states only, so the
law computes it exactly from y, while nu needs the unmeasured states, so
the law uses nu at its estimate, nu_hat, which the certificate treats as an
unknown point of the simplex (never as equal to nu). Every rule measured
(one e) and every rule estimated (one m) are the two ends; a sector model
whose scheduling variables split into measured and unmeasured ones is in
between. Since the plant and the law share mu, the joint loop in
z = (x, e) is (expand e' = x' - x_hat' with u = -K_k (x - e))::

    z' = sum_m sum_m'' mu_m mu_m'' sum_e nu_e sum_e' sum_e'' nu_hat_e' nu_hat_e'' G((m, e, e'), (m'', e'')) z,
    G(v, k) = Abar_v - Bbar_v Kbar_k,   Kbar_k = [K_k, -K_k],
    Abar_(m,e,e') = [[A_me, 0], [A_me - A_me', A_me' - L_me' C]],  Bbar_(m,e,e') = [[B_me], [B_me - B_me']].

(With every rule measured the lower-left block vanishes: the error
dynamics sum_i h_i (A_i - L_i C) e do not see x.) Each joint vertex v is one
rule of a PDC model in z; its terms (:meth:`JointLoop.terms`) are the
conditions of :mod:`.lmis`.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations_with_replacement

import numpy as np

from ....exceptions import ParameterError

__all__ = ["JointLoop", "joint_loop", "error_names", "Premises"]


def error_names(state_names) -> tuple[str, ...]:
    """The names of the estimation errors e = x - x_hat: ``e_<state>``."""
    return tuple(f"e_{s}" for s in state_names)


@dataclass(frozen=True)
class Premises:
    """Which part of each rule's membership the law computes from the measurement.

    Attributes
    ----------
    measured, estimated : tuple of int
        Rule i is (measured[i], estimated[i]) = (m, e), with h_i = mu_m nu_e; the pairs are all distinct.
    pairs : tuple of (int, int) or None
        The rule pairs that can fire together (the model's), used when every rule is measured (the law's
        weights are then the plant's, at one point of the region); None: every pair. Estimated weights are
        any point of their simplex, so every pair of estimated indices is a condition.
    """

    measured: tuple
    estimated: tuple
    pairs: tuple | None = None

    def __post_init__(self):
        pairs = list(zip(self.measured, self.estimated))
        if len(set(pairs)) != len(pairs) or len(self.measured) != len(self.estimated) or not pairs:
            raise ParameterError(f"premises: the rules' (measured, estimated) indices {pairs} must be distinct")
        rm, re = max(self.measured) + 1, max(self.estimated) + 1
        if rm * re != len(pairs) or min(self.measured) < 0 or min(self.estimated) < 0:
            raise ParameterError(f"premises: {len(pairs)} rules are not every pair of {rm} measured and {re} "
                                 "estimated indices")

    @classmethod
    def every_rule(cls, r: int, kind: str, pairs=None) -> "Premises":
        """All rules measured (kind "measured") or all estimated ("estimated")."""
        rules, zero = tuple(range(r)), (0,) * r
        return cls(rules, zero, pairs) if kind == "measured" else cls(zero, rules, pairs)

    @property
    def kind(self) -> str:
        rm, re = max(self.measured) + 1, max(self.estimated) + 1
        return "measured" if re == 1 else "estimated" if rm == 1 else "partly measured"

    def rule(self, m: int, e: int) -> int:
        return list(zip(self.measured, self.estimated)).index((m, e))

    def _pairs_of(self, which: str) -> list[tuple[int, int]]:
        """Unordered index pairs (a <= b) of the measured or estimated index (a = b included)."""
        count = max(self.measured if which == "measured" else self.estimated) + 1
        every = list(combinations_with_replacement(range(count), 2))
        # the model's pairs hold for h at one point of the region: for the measured index when it is the whole
        # rule (the law's mu is the plant's); the estimated weights may be any point of the simplex, so every pair
        if which != "measured" or self.pairs is None or max(self.estimated) != 0:
            return every
        ok = {tuple(sorted(p)) for p in self.pairs}
        return [(a, b) for a, b in every if a == b or (a, b) in ok]

    def to_dict(self) -> dict:
        return {"measured": list(self.measured), "estimated": list(self.estimated),
                "pairs": None if self.pairs is None else [list(p) for p in self.pairs]}


@dataclass(frozen=True, eq=False)
class JointLoop:
    """The joint loop's vertices (m, e, e'), their matrices, and the gains the law may use.

    Attributes
    ----------
    premises : Premises
    index : tuple of (int, int)
        Joint vertex v = (plant rule i = (m, e), observer rule j = (m, e')).
    A, B : ndarray
        (V, 2n, 2n) and (V, 2n, m): Abar_v, Bbar_v.
    K : ndarray
        (V, m, 2n): the joint gain of each vertex's observer rule j (the evidence's gains).
    gains : ndarray
        (r, m, 2n): Kbar_k for every rule k.
    """

    premises: Premises
    index: tuple
    A: np.ndarray
    B: np.ndarray
    K: np.ndarray
    gains: np.ndarray

    def closed(self, v: int, k: int) -> np.ndarray:
        """Abar_v - Bbar_v Kbar_k."""
        return self.A[v] - self.B[v] @ self.gains[k]

    def terms(self) -> list[tuple[str, tuple]]:
        """The sums that must each be negative: [(label, ((v, k), ...))].

        For each plant estimated index e, each unordered pair {m, m''} of measured indices and each unordered
        pair {e', e''} of estimated ones: the sum of G((m, e, e'), (m'', e'')) over the distinct swaps
        m <-> m'' and e' <-> e''. The weights mu_m mu_m'' nu_e nu_hat_e' nu_hat_e'' are >= 0 and symmetric
        under both swaps, so these sums negative make the whole sum negative (Wang, Tanaka & Griffin 1996 in
        each of the two simplices; with every rule measured, only the model's pairs that can fire together).
        """
        pr = self.premises
        where = {ij: v for v, ij in enumerate(self.index)}
        re = max(pr.estimated) + 1
        out = []
        for e in range(re):
            for m1, m2 in pr._pairs_of("measured"):
                for e1, e2 in pr._pairs_of("estimated"):
                    members = []
                    for ma, mc in {(m1, m2), (m2, m1)}:
                        for eb, ed in {(e1, e2), (e2, e1)}:
                            v = where[pr.rule(ma, e), pr.rule(ma, eb)]
                            members.append((v, pr.rule(mc, ed)))
                    label = _label(pr.kind, e, (m1, m2), (e1, e2))
                    out.append((label, tuple(sorted(set(members)))))
        return out


def _label(kind: str, e: int, ms, es) -> str:
    def pair(p):
        return f"{p[0] + 1}" if p[0] == p[1] else f"({p[0] + 1}, {p[1] + 1})"
    if kind == "measured":
        return f"joint rule {pair(ms)}" if ms[0] == ms[1] else f"joint pair {pair(ms)}"
    if kind == "estimated":
        return f"plant rule {e + 1}, observer {'rule' if es[0] == es[1] else 'pair'} {pair(es)}"
    return f"measured {pair(ms)}, plant estimated {e + 1}, observer estimated {pair(es)}"


def joint_loop(As, Bs, C, K, L, premises: Premises) -> JointLoop:
    """The joint vertices of the plant rules (A_i, B_i), output matrix C, gains K_k and observer gains L_j.

    ``K`` has shape (r, m, n) and ``L`` (r, n, p), one per rule (a common gain repeated).
    """
    As, Bs = np.asarray(As, dtype=float), np.asarray(Bs, dtype=float)
    C, K, L = np.asarray(C, dtype=float), np.asarray(K, dtype=float), np.asarray(L, dtype=float)
    n = As.shape[1]
    Z = np.zeros((n, n))
    gains = np.array([np.hstack([Kk, -Kk]) for Kk in K])
    pr = premises
    index, A, B = [], [], []
    for i, (m, _) in enumerate(zip(pr.measured, pr.estimated)):
        for j in range(len(pr.measured)):
            if pr.measured[j] != m:
                continue
            A.append(np.block([[As[i], Z], [As[i] - As[j], As[j] - L[j] @ C]]))
            B.append(np.vstack([Bs[i], Bs[i] - Bs[j]]))
            index.append((i, j))
    return JointLoop(pr, tuple(index), np.array(A), np.array(B), gains[[j for _, j in index]], gains)
