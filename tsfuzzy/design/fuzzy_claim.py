"""What a fuzzy-Lyapunov certificate claims about a validation run, and the judge of a run against it.

A fuzzy-Lyapunov certificate (``cert.bounds["fuzzy_lyapunov"]``,
:mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov`) says: assuming |dh_k/dt| <= phi_k
on Omega_c = {x : V(x) <= c}, V(x) = x^T (sum_k h_k(x) P_k) x decreases along
every trajectory in Omega_c, and every trajectory that starts in the
ellipsoid {x^T P_hi x <= c} (inside Omega_c) stays in Omega_c and tends to 0.
A validation run that starts in that ellipsoid is judged on both halves:

* V(x(t)) is nonincreasing: V(t_k) <= min_{j < k} V(t_j) (1 + rel) + abs V(x0),
  with the validation's slacks (the integrator's error); the quadratic
  envelope x^T P_hi x is *not* a Lyapunov function here and is not judged;
* the assumption itself, |dh_k/dt| <= phi_k (1 + rel), by two estimates
  along the run, the larger of which is reported:

  - the mean rate over each output interval,
    |h_k(x(t_{j+1})) - h_k(x(t_j))| / (t_{j+1} - t_j): never above the
    largest rate in it (mean-value theorem), so a violation it finds is a real
    one, and it sees a jump of h between two output points; but on a coarse
    output grid (``validation.n_points``) it averages a fast swing away;
  - the rate at each output point, (dh_k/dx) x' with x' the TS closed loop
    x' = sum_i h_i (A_i x - B_i sum_j h_j K_j x) (the certificate's gains)
    and dh_k/dx by central differences of step 1e-6 of Omega_c's extent:
    the plant's own rate there when the model is exact and the actuator does
    not clip (the only runs judged), whatever the output grid.

  A run that breaks the bound contradicts the certificate's premise, which
  tsfuzzy checked on a sample of Omega_c only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..certificates.families.fuzzy_lyapunov.laws import NonPDCLaw
from ..certificates.families.fuzzy_lyapunov.non_pdc import InverseFuzzyMatrix
from ..certificates.families.fuzzy_lyapunov.region import level_extent, lyapunov_values, membership_rates
from ..certificates.core.results import FuzzyLyapunov, result_of

__all__ = ["FuzzyClaim", "fuzzy_claim", "judge_fuzzy", "non_pdc", "non_pdc_law"]


def non_pdc(cert: Any) -> bool:
    """Is ``cert`` of the non-PDC law u = -F(h) X(h)^-1 x (``law="non-pdc"``)?"""
    return cert.family == "fuzzy-lyapunov" and (cert.bounds or {}).get("fuzzy_lyapunov", {}).get("law") == "non-pdc"


def non_pdc_law(cert: Any, ts: Any):
    """The :class:`~tsfuzzy.NonPDC` controller a non-PDC certificate is of (its F_j and X_k)."""
    from ..controllers.non_pdc import NonPDC

    fl = cert.bounds["fuzzy_lyapunov"]
    return NonPDC(ts, fl["F_j"], fl["X_k"])


@dataclass(frozen=True, eq=False)
class FuzzyClaim:
    """The fuzzy Lyapunov function of a certificate: V(x) = x^T (sum_k h_k(x) P_k) x and phi_k.

    Attributes
    ----------
    ts : TSModel
        The model certified (its memberships and rules, on the certificate's coordinates).
    P_k : FuzzyMatrix
        P(h): the P_k, one per rule, or a polynomial P(h) and its hull
        (:class:`~tsfuzzy.certificates.families.fuzzy_lyapunov.region.FuzzyMatrix`).
    phi : ndarray
        (r,): the assumed bounds on |dh_k/dt|.
    level : float
        c: Omega_c = {V <= c}.
    gains : ndarray, NonPDCLaw or None
        The law, for the rate along the TS closed loop: the certificate's PDC gains (rules or 1, m, n), or
        its non-PDC law; None: the rate is judged by the mean rates alone.
    """

    ts: Any
    P_k: Any
    phi: np.ndarray
    level: float
    gains: np.ndarray | None = None
    of: Any = None  # the functions whose rates phi bounds: the memberships (None), or the premise weights

    @property
    def rated(self):
        """x -> the quantities phi bounds the rates of (the memberships, or the premise weights)."""
        return self.ts.memberships if self.of is None else self.of

    def V(self, e: np.ndarray) -> np.ndarray:
        """V(e) along a run, e of shape (T, n)."""
        return lyapunov_values(self.ts, self.P_k, e)

    def rates_at(self, e: np.ndarray) -> np.ndarray | None:
        """|dh_k/dt| (T, r) at the states ``e`` (T, n) along the TS closed loop, or None without gains.

        The certificate's own tiny-step estimate
        (:func:`~tsfuzzy.certificates.families.fuzzy_lyapunov.region.membership_rates`).
        """
        if self.gains is None:
            return None
        e = np.asarray(e, dtype=float)
        return membership_rates(self.ts, self.gains, e, level_extent(self.P_k, self.level), of=self.of)[0]


def fuzzy_claim(ts: Any, cert: Any) -> tuple[FuzzyClaim, str]:
    """The :class:`FuzzyClaim` of a fuzzy-Lyapunov ``cert`` of ``ts``, and the sentence the report states."""
    fl = result_of(cert)
    if not isinstance(fl, FuzzyLyapunov):
        raise TypeError(f"fuzzy_claim needs a fuzzy-Lyapunov certificate with its result, got family {cert.family!r}")
    K = None if cert.gains is None else np.asarray(cert.gains, dtype=float)
    if fl.F_j is not None and fl.X_hi is not None:  # the non-PDC law and V = x^T X(h)^-1 x
        F = fl.F_j if fl.F_j.shape[0] == fl.P_k.shape[0] else np.repeat(fl.F_j, fl.P_k.shape[0], axis=0)
        law: Any = NonPDCLaw(F, fl.P_k)
        V_of: Any = InverseFuzzyMatrix(fl.P_k, fl.X_hi)
    else:
        law = None if K is None else (K[None] if K.ndim == 2 else K)
        V_of = fl.lyapunov_matrix
    per_premise = (cert.bounds or {}).get("fuzzy_lyapunov", {}).get("rate_of") == "premises"
    fc = FuzzyClaim(ts, V_of, fl.membership_rate, fl.level, law, ts.premise_form.weights if per_premise else None)
    phi = ", ".join(f"{p:.4g}" for p in fc.phi)
    V = "x^T (sum_k h_k(x) X_k)^-1 x" if fl.F_j is not None else "x^T (sum_k h_k(x) P_k) x"
    text = (f"V(x) = {V} nonincreasing along every run that starts in the ellipsoid "
            f"x^T P x <= {fc.level:.4g} (the region of attraction reported), and the certificate's "
            + (f"rate bound |dh_k/dt| <= phi_k = ({phi}) along it (proved on Omega_c = {{V <= {fc.level:.4g}}})"
               if fl.proved_rate is not None else
               f"assumption |dh_k/dt| <= phi_k = ({phi}) along it (conditional: the certificate sampled it on "
               f"Omega_c = {{V <= {fc.level:.4g}}}, it did not prove it)"))
    if per_premise:
        text = text.replace("|dh_k/dt|", "|dw_k/dt| (each premise's weight)")
    return fc, text


def _worst_rate(fc: FuzzyClaim, t: np.ndarray, e: np.ndarray) -> tuple[float, str] | None:
    """(the largest |dh_k/dt| / phi_k along the run, where and how), by both estimates of the module notes."""
    found = []
    if len(t) > 1:
        dt = np.diff(np.asarray(t, dtype=float))
        mean = np.abs(np.diff(fc.rated(e), axis=0)) / np.maximum(dt, 1e-300)[:, None]
        found.append((mean, "mean rate over the output interval from", t[:-1]))
    point = fc.rates_at(e)
    if point is not None:
        found.append((point, "rate along the TS closed loop at", t))
    best = None
    for rates, how, times in found:
        ratio = rates / fc.phi
        j, rule = (int(i) for i in np.unravel_index(int(np.argmax(ratio)), ratio.shape))
        if best is None or ratio[j, rule] > best[0]:
            best = (float(ratio[j, rule]), f"|dh_{rule + 1}/dt| reaches {rates[j, rule]:.4g} > phi_{rule + 1} = "
                                           f"{fc.phi[rule]:.4g} ({how} t = {times[j]:.4g} s)")
    return best


def judge_fuzzy(fc: FuzzyClaim, t: np.ndarray, e: np.ndarray, rel: float, abs_: float) -> tuple[str, str, dict]:
    """(verdict, detail, numbers) of one covered run with coordinates ``e`` (T, n) at times ``t`` (see module)."""
    V = fc.V(e)
    nums: dict[str, float] = {"V0": float(V[0]), "V_final": float(V[-1])}
    prior_min = np.minimum.accumulate(V)[:-1]
    allowed = prior_min * (1 + rel) + abs_ * V[0]
    floor = np.maximum(prior_min, abs_ * max(float(V[0]), 1e-300))  # below abs_ V(x0): the integrator's noise
    nums["max_V_over_prior_min"] = float(np.max(V[1:] / floor)) if len(V) > 1 else 1.0
    if np.any(V[1:] > allowed):
        k = int(np.argmax(V[1:] > allowed)) + 1
        return "contradicts", (f"the fuzzy Lyapunov function V = {V[k]:.6g} at t = {t[k]:.4g} s exceeds its "
                               f"earlier value {prior_min[k - 1]:.6g}: V does not decrease"), nums
    worst = _worst_rate(fc, t, e)
    if worst is not None:
        nums["max_rate_over_phi"] = worst[0]
        if worst[0] > 1 + rel:
            return "contradicts", (f"the certificate's assumption fails along this run: {worst[1]} (the "
                                   "certificate sampled the rate bound on Omega_c, it did not prove it)"), nums
    return "agrees", "", nums
