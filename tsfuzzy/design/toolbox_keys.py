"""Design-file keys of the LMI toolbox (issue 10): guaranteed cost, L2 gain, fuzzy Lyapunov, ``model.dt``.

:func:`check_toolbox_keys` is called by :func:`tsfuzzy.design.spec.check_applicability`;
it refuses, by name, every key these designs would not use:

* ``method = "guaranteed-cost"`` (a certified bound J <= x0^T P x0 on
  J = int (x^T Q x + u^T R u) dt, :func:`tsfuzzy.synthesize` with ``cost=(Q, R)``)
  takes ``Q``, ``R`` (required), ``x0`` (required unless ``objective`` is
  ``"trace"`` or ``"worst"``), ``objective``, ``relaxation``, ``degree`` and
  ``scale``; not a decay rate, bounds or saturation (no such combined LMIs),
  not a disturbance model (``friction-bounds``) and not a discrete-time model;
* ``gains.hinf = {C = ..., D = ...}`` (``method = "synthesis"``): the gains
  minimizing the certified L2 gain from the model's disturbance w (its E) to
  z = C x + D u (:func:`tsfuzzy.synthesize` with ``hinf=(C, D)``); C a state
  name or a matrix (rows of numbers), D a matrix (default 0); a model with E
  (``friction-bounds``), no decay rate, bounds, x0, saturation, moving setpoint
  or sampling; the validation runs are shown, not judged (the L2 gain is a
  statement from x(0) = 0 over all disturbances, not an envelope of a run);
* ``model.dt = T`` (s): the TS model is discretized with a
  zero-order hold per rule (:func:`tsfuzzy.discretize`), the gains are
  synthesized on it (``method = "synthesis"``; relaxation ``"wtg1996"`` or
  ``"tanaka1998"``), and the validation runs the sampled law on the continuous
  plant (``simulate(..., dt=T)``); not with a disturbance model,
  rule-wise LQR (continuous-time Riccati gains), or a saturating actuator;
* ``gains.sampling_period = T`` (s, ``method = "synthesis"``): gains for the
  held law on the *continuous* model, with the state and the premises
  sampled at instants at most T apart (:func:`tsfuzzy.synthesize` with
  ``sampling_period=T``, the input-delay approach); the validation runs
  ``simulate(..., dt=T)`` on the continuous plant and judges each run. Not
  with ``model.dt`` (that discretizes the model instead), a disturbance
  model (``friction-bounds``), bounds, x0, saturation, an L2
  gain, a fuzzy Lyapunov function or parameter uncertainty;
* ``lyapunov = "fuzzy"`` with ``membership_rate = phi`` (a number > 0, one
  per rule, or ``"max"``): a fuzzy (membership-dependent) Lyapunov function
  V = x^T (sum_k h_k P_k) x where |dh_k/dt| <= phi_k (proved by interval
  arithmetic when the model records its memberships' structure, as sector
  and factory literature models do; sampled, and the verdict conditional,
  otherwise; the rate term at its vertices)
  (:mod:`tsfuzzy.certificates.families.fuzzy_lyapunov.fuzzy_lyapunov`). In ``[gains]`` with
  ``method = "synthesis"`` (relaxation ``"wtg1996"``; no decay rate, bounds,
  x0, saturation or L2 gain: the fuzzy LMIs are not combined with them), or
  in ``[certificate]`` to certify rule-wise LQR gains that way; a synthesis's
  ``[certificate]`` may repeat the gains' values, not change them. The model
  must have memberships and a region (``sector``, ``pendulum-sector``, or a
  factory's model), in continuous time, without a disturbance (not
  ``friction-bounds``, not ``model.dt``). The validation judges
  V(x(t)) = x^T (sum_k h_k(x) P_k) x nonincreasing along every run that starts
  in the reported ellipsoid, and the assumed rate bound along it.
  ``lyapunov_degree = g`` (1..30) takes P(h) a polynomial of degree g in the
  memberships (with ``relaxation = "polya"`` and ``degree = d``, Pólya's test
  of degree d); ``rate_term = "auto" | "vertices" | "slack"`` how the rate
  term enters (:func:`tsfuzzy.certify`).
"""

from __future__ import annotations

from typing import Any

from ..certificates.families.fuzzy_lyapunov.lmis import RATE_TERMS  # the values certify takes

__all__ = ["check_toolbox_keys", "parse_hinf", "parse_lyapunov", "parse_fuzzy_form", "RATE_TERMS", "COST_KEYS", "OBJECTIVES", "DISCRETE_RELAXATIONS",
           "LYAPUNOV"]

#: the ``[gains]`` keys a guaranteed-cost design uses
COST_KEYS = ("method", "Q", "R", "x0", "objective", "relaxation", "degree", "scale")
#: ``gains.objective``: what the guaranteed-cost synthesis minimizes
OBJECTIVES = ("x0", "trace", "worst")
#: the relaxations with a discrete-time form (:mod:`tsfuzzy.certificates.families.discrete.discrete`)
DISCRETE_RELAXATIONS = ("wtg1996", "tanaka1998")
#: ``lyapunov``: the Lyapunov functions a design file can ask for
LYAPUNOV = ("quadratic", "fuzzy")
#: the keys of ``[gains]`` a fuzzy-Lyapunov synthesis does not combine with its LMIs
_NOT_WITH_FUZZY = ("decay_rate", "input_bound", "x0", "phi", "saturation", "gain_bound", "hinf", "degree")


def check_toolbox_keys(spec: Any, m: Any, g: Any, c: Any, v: Any) -> None:
    """Refuse the keys a guaranteed-cost or sampled design would not use (see the module notes).

    Parameters
    ----------
    spec : DesignSpec
    m, g, c, v
        The readers of ``[model]``, ``[gains]``, ``[certificate]`` and ``[validation]``
        (``given(key)``, ``_err(key, what)``).

    Raises
    ------
    DesignFileError
        Naming the file and the key.
    """
    method = spec.gains.method
    _check_fuzzy(spec, m, g, c)
    _check_sampled(spec, m, g, c, v)
    if g.given("objective") and method != "guaranteed-cost":
        raise g._err("objective", f"applies to gains.method = 'guaranteed-cost' only, not to {method!r}")
    if method == "guaranteed-cost":
        _check_cost(spec, g, c)
    if spec.gains.hinf is not None:
        _check_hinf(spec, m, g, c)
    T = spec.model.dt
    if T is None:
        return
    if spec.model.type == "friction-bounds":
        raise m._err("dt", "does not apply to model.type = 'friction-bounds': invariant-ellipsoid "
                                      "certificates (a disturbance E w) have no discrete-time form here")
    if method != "synthesis":
        why = ("rule-wise LQR gains are continuous-time Riccati gains" if method == "rulewise-lqr"
               else "the guaranteed-cost LMIs are continuous-time")
        raise m._err("dt", f"applies to gains.method = 'synthesis' only ({why}); got "
                                      f"gains.method = {method!r}")
    if spec.gains.relaxation not in DISCRETE_RELAXATIONS:
        raise g._err("relaxation", f"= {spec.gains.relaxation!r} has no discrete-time form (model.dt "
                                   f"is set); choose one of {list(DISCRETE_RELAXATIONS)}")
    for key in ("saturation", "gain_bound"):
        if g.given(key):
            raise g._err(key, "does not apply with model.dt: the saturated loop's LMIs are "
                              "continuous-time")
    _one_period_at_least(spec, v, T, "model.dt")


def _one_period_at_least(spec: Any, v: Any, T: float, key: str) -> None:
    """The validation must last at least one sampling period (``key`` = T)."""
    if T > spec.validation.t_final:
        raise v._err("t_final", f"= {spec.validation.t_final:g} s is shorter than one sampling period "
                                f"({key} = {T:g} s)")


#: the keys of ``[gains]`` a sampled-data synthesis does not combine with its LMIs
_NOT_WITH_SAMPLED = ("relaxation", "degree", "x0", "phi", "saturation", "gain_bound",
                     "scale", "hinf", "lyapunov", "membership_rate")


def _check_sampled(spec: Any, m: Any, g: Any, c: Any, v: Any) -> None:
    """Refuse what a sampled-data design would not use (see the module notes)."""
    T = spec.gains.sampling_period
    if T is None:
        return
    if spec.gains.method != "synthesis":
        raise g._err("sampling_period", f"applies to gains.method = 'synthesis' only, not to "
                                        f"{spec.gains.method!r}")
    if m.given("dt"):
        raise m._err("dt", "does not apply with gains.sampling_period: model.dt discretizes the model (a "
                           "certificate of the discrete model), gains.sampling_period certifies the held law on the "
                           "continuous one; keep one")
    if spec.model.type == "friction-bounds":
        raise m._err("type", "= 'friction-bounds' has a disturbance E w, which the sampled-data certificate does "
                             "not cover yet (it states stability of the undisturbed loop)")
    if getattr(spec, "uncertainty", None) is not None:
        raise g._err("sampling_period", "does not apply with an [uncertainty] table yet (the box's design and "
                                        "validation are of the continuous law); certify the sampled law from Python "
                                        "with tsf.certify(ts, gains, sampling_period=T) on the uncertain model")
    refuse_beside(spec, g, c, "gains.sampling_period", _NOT_WITH_SAMPLED, "the sampled-data LMIs",
                  "the sampled-data certificate states stability and a decay rate only")
    _one_period_at_least(spec, v, T, "gains.sampling_period")


def refuse_beside(spec: Any, g: Any, c: Any, trigger: str, gains_keys, lmis: str, states: str) -> None:
    """Refuse the keys a family's design (selected by ``trigger``) does not combine with its LMIs: those of
    ``gains_keys`` in [gains], decay_rate = "max", and [certificate] output and lyapunov (``states``: what
    its certificate states instead)."""
    for key in gains_keys:
        if g.given(key):
            raise g._err(key, f"does not apply with {trigger}: {lmis} are not combined with other requirements yet")
    if spec.gains.decay_rate == "max":
        raise g._err("decay_rate", f"= \"max\" is not available with {trigger}: give a rate >= 0")
    for key in ("output", "lyapunov"):
        if c.given(key):
            raise c._err(key, f"does not apply with {trigger} ({states})")


def parse_hinf(g: Any) -> tuple | None:
    """``gains.hinf = {C = "x" | [[...]], D = [[...]]}`` as ``(C, D)`` (D None when left out), or None."""
    value = g.get("hinf", dict)
    if value is None:
        return None
    unknown = sorted(set(value) - {"C", "D"})
    if unknown:
        raise g._err("hinf", f"has unknown key {unknown[0]!r}; allowed: ['C', 'D'] (z = C x + D u)")
    if "C" not in value:
        raise g._err("hinf", "needs C (a state name or a matrix): the performance output z = C x + D u")

    def matrix(name, v):
        rows = v if isinstance(v, list) and v and all(isinstance(r, list) for r in v) else [v]
        ok = all(isinstance(r, list) and r and len(r) == len(rows[0]) and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and x == x and abs(x) != float("inf")
            for x in r) for r in rows)
        if not ok:
            raise g._err("hinf", f"{name} must be a list of rows of finite numbers (or a row), got {v!r}")
        return [[float(x) for x in r] for r in rows]

    C = value["C"] if isinstance(value["C"], str) else matrix("C", value["C"])
    D = matrix("D", value["D"]) if "D" in value else None
    return (C, D)


def _check_hinf(spec: Any, m: Any, g: Any, c: Any) -> None:
    if spec.gains.method != "synthesis":
        raise g._err("hinf", f"applies to gains.method = 'synthesis' only, not to {spec.gains.method!r}")
    if spec.model.type not in ("friction-bounds", "factory"):
        raise g._err("hinf", f"needs a model with a disturbance input E w (model.type = 'friction-bounds'); "
                             f"model.type = {spec.model.type!r} has none")
    for key in ("decay_rate", "input_bound", "x0", "phi", "saturation", "gain_bound"):
        if g.given(key):
            raise g._err(key, "does not apply with gains.hinf: the L2-gain LMIs are not combined with other "
                              "requirements")
    for key in ("setpoint_rate", "velocity_bound", "dt"):
        if m.given(key):
            raise m._err(key, "does not apply with gains.hinf (the L2-gain certificate is of the model without it)")
    if c.given("output"):
        raise c._err("output", "does not apply with gains.hinf: the performance output is gains.hinf.C")


def _check_cost(spec: Any, g: Any, c: Any) -> None:
    gs = spec.gains
    for key in ("decay_rate", "input_bound", "phi", "saturation", "gain_bound"):
        if g.given(key):
            raise g._err(key, "does not apply to gains.method = 'guaranteed-cost' (the guaranteed-cost LMIs "
                              "bound J alone; no decay rate, input bound or saturation is combined with them)")
    if spec.model.type == "friction-bounds":
        raise g._err("method", "= 'guaranteed-cost' does not apply to model.type = 'friction-bounds': the "
                               "guaranteed cost bounds J for an undisturbed loop (the model has E w)")
    objective = gs.objective
    if objective in ("trace", "worst") and gs.x0 is not None:
        raise g._err("x0", f"does not apply with gains.objective = {objective!r} (a bound over a set of initial "
                           "states); leave x0 out or set objective = 'x0'")
    if objective in (None, "x0") and gs.x0 is None:
        raise g._err("x0", "is required for gains.method = 'guaranteed-cost' (the initial state whose bound "
                           "x0^T P x0 is minimized), unless gains.objective = 'trace' or 'worst'")
    if gs.x0 is not None and not any(gs.x0):
        raise g._err("x0", f"= {list(gs.x0)!r} has cost 0: give a nonzero initial state")
    for key, own in (("relaxation", gs.relaxation), ("degree", gs.degree), ("decay_rate", gs.decay_rate)):
        if c.given(key) and getattr(spec.certificate, key) != own:
            raise c._err(key, f"= {c.data[key]!r} does not apply to a guaranteed-cost design: its certificate is "
                              f"the synthesis's own (gains.{key} = {own!r}); set gains.{key} instead")


def parse_lyapunov(r: Any, default: tuple = ("quadratic", None)) -> tuple:
    """``(lyapunov, membership_rate)`` of a ``[gains]`` or ``[certificate]`` reader.

    ``membership_rate`` is a number > 0, a list of them (one per rule), a table of them (one per premise:
    ``{s1 = 2.0, s2 = 3.0}``, kept as a tuple of pairs) or ``"max"``; it is required with
    ``lyapunov = "fuzzy"`` and refused without it.
    """
    lyap = r.get("lyapunov", str, default[0])
    if lyap not in LYAPUNOV:
        raise r._err("lyapunov", f"must be one of {list(LYAPUNOV)}, got {lyap!r}")
    if not r.given("membership_rate"):
        if lyap == "fuzzy" and default[1] is None:
            raise r._err("membership_rate", "is required with lyapunov = 'fuzzy': a bound phi on |dh_k/dt| (a "
                                            "number > 0, one per rule, or \"max\" for the largest that certifies)")
        return lyap, default[1] if lyap == "fuzzy" else None
    if lyap != "fuzzy":
        raise r._err("membership_rate", "applies to lyapunov = 'fuzzy' only (a bound on the memberships' rates)")
    v = r.data["membership_rate"]
    if v == "max":
        return lyap, v
    if isinstance(v, dict):  # one bound per premise of the model's product memberships (premise_rates.py)
        if not v or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not 0 < x < float("inf")
                        for x in v.values()):
            raise r._err("membership_rate", f"as a table bounds each premise's rate: every value a number > 0, got "
                                            f"{v!r}")
        return lyap, tuple((str(k), float(x)) for k, x in v.items())
    items = v if isinstance(v, list) else [v]
    if not items or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not 0 < x < float("inf")
                        for x in items):
        raise r._err("membership_rate", f"must be a number > 0, a list of them (one per rule) or \"max\", got {v!r}")
    return lyap, (tuple(float(x) for x in items) if isinstance(v, list) else float(v))




def parse_fuzzy_form(r: Any, lyapunov: str, default: tuple = (None, "auto")) -> tuple:
    """``(lyapunov_degree, rate_term)`` of a ``[gains]`` or ``[certificate]`` reader (with ``lyapunov = "fuzzy"``
    only: refused otherwise)."""
    degree = r.get("lyapunov_degree", int, default[0], minimum=1, maximum=30)
    term = r.get("rate_term", str, default[1])
    if term not in RATE_TERMS:
        raise r._err("rate_term", f"must be one of {list(RATE_TERMS)}, got {term!r}")
    for key in ("lyapunov_degree", "rate_term"):
        if r.given(key) and lyapunov != "fuzzy":
            raise r._err(key, "applies to lyapunov = 'fuzzy' only (the form of the fuzzy Lyapunov conditions)")
    return degree, term


def parse_law(g: Any, lyapunov: str) -> str:
    """``[gains] law``: "pdc" (the default) or "non-pdc" (u = -F(h) X(h)^-1 x), with lyapunov = "fuzzy" only."""
    from ..certificates.families.fuzzy_lyapunov.non_pdc import LAWS

    law = g.get("law", str, "pdc")
    if law not in LAWS:
        raise g._err("law", f"must be one of {list(LAWS)}, got {law!r}")
    if g.given("law") and lyapunov != "fuzzy":
        raise g._err("law", "applies to lyapunov = 'fuzzy' only (the non-PDC law u = -F(h) X(h)^-1 x is certified "
                            "by V = x^T X(h)^-1 x)")
    return law


def _check_fuzzy(spec: Any, m: Any, g: Any, c: Any) -> None:
    """Refuse what a fuzzy-Lyapunov design would not use (see the module notes)."""
    gs, cs = spec.gains, spec.certificate
    method = gs.method
    if gs.lyapunov == "fuzzy" and method != "synthesis":
        raise g._err("lyapunov", f"= 'fuzzy' applies to gains.method = 'synthesis' only (to certify "
                                 f"{method!r} gains with a fuzzy Lyapunov function, set it in [certificate])")
    fuzzy = "gains" if gs.lyapunov == "fuzzy" else "certificate" if cs.lyapunov == "fuzzy" else None
    if fuzzy is None:
        return
    if method == "guaranteed-cost":
        raise c._err("lyapunov", "= 'fuzzy' does not apply to gains.method = 'guaranteed-cost' (the cost bound "
                                 "is of a quadratic V)")
    if method == "synthesis" and (c.given("lyapunov") or c.given("membership_rate")) and (
            cs.lyapunov, cs.membership_rate) != (gs.lyapunov, gs.membership_rate):
        raise c._err("lyapunov", f"/ membership_rate = {(cs.lyapunov, cs.membership_rate)!r} does not apply to a "
                                 "synthesis design: its certificate is the synthesis's own (gains: "
                                 f"{(gs.lyapunov, gs.membership_rate)!r}); set them in [gains] instead")
    def resolved(spec_: Any, key: str) -> Any:  # with lyapunov_degree, "auto" is "vertices" (the only form)
        value = getattr(spec_, key)
        return "vertices" if key == "rate_term" and value == "auto" and spec_.lyapunov_degree is not None else value

    for key in ("lyapunov_degree", "rate_term"):
        if method == "synthesis" and c.given(key) and resolved(cs, key) != resolved(gs, key):
            raise c._err(key, f"= {getattr(cs, key)!r} does not apply to a synthesis design: its certificate is the "
                              f"synthesis's own (gains.{key} = {getattr(gs, key)!r}); set it in [gains] instead")
    if spec.model.type == "friction-bounds":
        raise m._err("type", "= 'friction-bounds' has a disturbance E w, which the fuzzy-Lyapunov certificate does "
                             "not cover (it states V' < 0 for w = 0); use lyapunov = 'quadratic'")
    if m.given("dt"):
        raise m._err("dt", "does not apply with lyapunov = 'fuzzy' (the fuzzy-Lyapunov LMIs are "
                                      "continuous-time)")
    r = g if fuzzy == "gains" else c
    relaxation = gs.relaxation if fuzzy == "gains" else cs.relaxation
    polynomial = (gs if fuzzy == "gains" else cs).lyapunov_degree is not None
    if relaxation != "wtg1996" and not ((polynomial or gs.law == "non-pdc") and relaxation == "polya"):
        raise r._err("relaxation", f"= {relaxation!r} has no fuzzy-Lyapunov form here; the fuzzy LMIs are imposed "
                                   "by their cubic coefficients (use 'wtg1996', the default), or with "
                                   "lyapunov_degree by Pólya's test ('polya' with degree = d)")
    if polynomial and (gs if fuzzy == "gains" else cs).rate_term == "slack":
        raise r._err("rate_term", "= 'slack' has no polynomial form: lyapunov_degree checks the rate term at its "
                                  "vertices; leave rate_term at 'auto'")
    if gs.law == "non-pdc" and polynomial:
        raise g._err("lyapunov_degree", "does not apply with law = 'non-pdc' (X(h) is of degree 1; relaxation = "
                                        "'polya' with degree = d raises the Pólya degree of its double sum)")
    if fuzzy == "gains":
        for key in _NOT_WITH_FUZZY:
            if key == "degree" and relaxation == "polya" and (polynomial or gs.law == "non-pdc"):
                continue
            if key == "input_bound" and gs.law == "non-pdc":
                continue  # imposed by the non-PDC synthesis (|u_s| <= mu on the certified set)
            if g.given(key):
                raise g._err(key, "does not apply with lyapunov = 'fuzzy': the fuzzy-Lyapunov LMIs are not "
                                  "combined with other requirements")
    for key in ("decay_rate", "degree", "output"):
        if key == "degree" and cs.lyapunov_degree is not None and cs.relaxation == "polya":
            continue
        if c.given(key):
            raise c._err(key, "does not apply with lyapunov = 'fuzzy' (the fuzzy-Lyapunov certificate states "
                              "V' < 0 only)")
