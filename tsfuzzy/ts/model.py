"""TS models: rules (A_j, B_j), normalized memberships, and the per-rule diagnosis."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .._display import eig_text, section_html, table_html, unit_of, verdict_html
from .._stability import is_stable_eigenvalue
from .._validation import (check_finite_array, check_integer, check_matrix, check_names, check_real,
                           renamed_keywords)
from ..exceptions import ArgumentTypeError, ImmutableError, ParameterError, ShapeError, TsfuzzyError
from .lpv import check_region
from .memberships import MembershipCheck, check_memberships, check_rule_structure, membership_sample
from .controllability import RuleDiagnosis, UncontrollableMode, pbh_uncontrollable
from .origin import ModelOrigin
from .grid_premises import GridPremises
from .premises import AffinePremises
from .uncertainty import ParameterBox

__all__ = ["Rule", "TSModel", "RuleDiagnosis", "UncontrollableMode"]


@dataclass(frozen=True, eq=False)
class Rule:
    """IF premise THEN x' = A x + B u (+ E w).

    Attributes
    ----------
    A, B : ndarray
        (n, n) and (n, m).
    label : str
    state_names, input_names : tuple of str
        Empty for a rule on its own; a :class:`TSModel` gives each of its
        rules the model's names (so :meth:`to_statespace` labels the signals).
    """

    A: np.ndarray
    B: np.ndarray
    label: str = ""
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    dt: float | None = None  # a rule of a discrete-time model: x(k+1) = A x(k) + B u(k)

    @classmethod
    def from_statespace(cls, sys: Any, label: str = "") -> "Rule":
        """The rule x' = A x + B u of a continuous-time ``control.StateSpace``.

        Its C and D are ignored (tsfuzzy's laws feed back the whole state);
        its state and input labels are kept unless they are python-control's
        defaults (``x[0]``, ``u[0]``); ``label`` defaults to the system's name
        unless that is a default (``sys[3]``).

        Raises
        ------
        ArgumentTypeError
            ``sys`` is not a ``control.StateSpace``.
        ParameterError
            A discrete-time system.
        """
        from .statespace import is_statespace, statespace_parts

        if not is_statespace(sys):
            raise ArgumentTypeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
        A, B, states, inputs, name = statespace_parts(sys, "sys")
        return cls(A, B, label or name, states, inputs)

    def to_statespace(self) -> Any:
        """This rule as a ``control.StateSpace`` with C = I and D = 0 (the output is the whole state).

        States, inputs and outputs carry the rule's names (``x1``, ``u1``, ...
        for a rule outside a model), the system its label. Needs python-control.

        Examples
        --------
        >>> import numpy as np, tsfuzzy as tsf
        >>> ts = tsf.TSModel.from_matrices([[[0, 1], [-2, -3]]], [[[0], [1]]], state_names=["q", "w"])
        >>> sys = ts.rule(0).to_statespace()
        >>> sys.state_labels, sys.input_labels, sys.D.tolist()
        (['q', 'w'], ['u1'], [[0.0], [0.0]])
        """
        from .statespace import rule_to_statespace

        return rule_to_statespace(self)


def _names_of(rules, attr: str) -> tuple[str, ...] | None:
    """The state (or input) names the rules carry, None when none does; rules that disagree are refused."""
    named = [(j, tuple(getattr(rule, attr))) for j, rule in enumerate(rules) if getattr(rule, attr)]
    for j, names in named[1:]:
        if names != named[0][1]:
            raise ShapeError(f"rule {named[0][0] + 1} names its {attr.split('_')[0]}s {named[0][1]} but rule "
                             f"{j + 1} names them {names}; give {attr}=... to choose")
    return named[0][1] if named else None


class TSModel:
    """A Takagi-Sugeno model x' = sum_j h_j(x) (A_j x + B_j u) (+ E w).

    Built by :func:`~tsfuzzy.sector_model`, :func:`~tsfuzzy.local_model` or
    :meth:`from_matrices`. ``memberships`` is None when the rules are the
    vertices of an uncertainty polytope with unknown weights: then the gain
    must be common to the rules (no PDC).

    Attributes
    ----------
    rules : tuple of Rule
    state_names, input_names : tuple of str
    kind : {"sector", "local", "matrices"}
    exact : bool
        True when the blended model equals the plant on ``region``.
    region : dict or None
    pairs : tuple of (i, j)
        Rule pairs i < j that can fire together. Derived, not trusted: every
        pair by default; a value given (as :func:`~tsfuzzy.local_model` does
        by construction) is checked against a sample of the memberships and
        refused when two rules it omits fire together.
    max_active : int
        The largest number of rules firing at once (s of Tanaka et al. 1998),
        checked the same way.
    membership_check : MembershipCheck or None
        What the sample of the memberships showed (see
        :mod:`tsfuzzy.ts.memberships`); None for a polytope.
    E, w_max : disturbance input and its bound, or None.
    info : dict
        How the model was built (bounds of theta and how they are guaranteed, errors).
    origin : ModelOrigin or None
        The builder, and whether a certificate of the model covers the plant or the TS model only
        (set by the builders; None for rules given directly).
    uncertainty : ParameterBox or None
        The box of uncertain plant parameters whose every point the rules,
        as vertices with unknown weights, cover (set by builders that take
        ``uncertainty=``; see :mod:`tsfuzzy.ts.uncertainty`); certificates
        of the model name it in their scope.
    premise_of : tuple of int or None
        With memberships and a box (:func:`~tsfuzzy.uncertain_model`): rule
        (k, i), premise i at parameter vertex k, has premise i; its
        membership is h_i(x) alpha_k with alpha unknown, and every rule of
        one premise shares the PDC gain K_i, so the law schedules on h only.
    premise_form : AffinePremises, GridPremises or None
        The memberships as products of affine weights of scheduling
        variables (:mod:`tsfuzzy.ts.premises`; set by :func:`~tsfuzzy.sector_model`;
        a local model's triangles on its grid, :mod:`tsfuzzy.ts.grid_premises`,
        checked against the memberships on their sample, then used as the
        model's memberships): with it, a fuzzy Lyapunov certificate proves its
        rate bound instead of sampling it.
    dt : float or None
        None: a continuous-time model x' = sum_j h_j (A_j x + B_j u). T > 0 (seconds): a
        discrete-time model x(k+1) = sum_j h_j(x(k)) (A_j x(k) + B_j u(k)) sampled at period T
        (:func:`~tsfuzzy.discretize` builds one); continuous-only entries refuse it
        (:meth:`require_continuous`).
    """

    @renamed_keywords(sampling_time="dt")
    def __init__(self, rules: Sequence[Rule], *, state_names=None, input_names=None,
                 memberships: Callable | None = None, kind: str = "matrices", exact: bool = False,
                 region: dict | None = None, pairs=None, max_active: int | None = None,
                 E=None, w_max=None, info: dict | None = None, plant_lpv=None, normalize: bool = False,
                 origin: ModelOrigin | None = None, dt: float | None = None,
                 structure_source: str | None = None, uncertainty: ParameterBox | None = None,
                 premise_of: Sequence[int] | None = None, premise_form: AffinePremises | GridPremises | None = None):
        if isinstance(rules, (str, bytes)) or not hasattr(rules, "__len__") or not rules:
            raise ShapeError(f"a TS model needs a non-empty sequence of rules, got {rules!r}")
        for j, rule in enumerate(rules):
            if not isinstance(rule, Rule):
                raise ShapeError(f"rules[{j}] must be a Rule(A, B), got {type(rule).__name__}; "
                                 "TSModel.from_matrices builds them from matrices, (A, B) pairs or "
                                 "control.StateSpace (Rule.from_statespace converts one)")
        A1 = check_finite_array("A_1", rules[0].A)
        B1 = check_finite_array("B_1", rules[0].B)
        if A1.ndim != 2 or A1.shape[0] != A1.shape[1] or A1.shape[0] == 0:
            raise ShapeError(f"A_1 must be a square (n, n) matrix with n >= 1, found shape {A1.shape}")
        n = A1.shape[0]
        if B1.ndim != 2 or B1.shape[0] != n or B1.shape[1] == 0:
            raise ShapeError(f"B_1 must have shape ({n}, m) with m >= 1, found {B1.shape}")
        m = B1.shape[1]
        # names given win; else those the rules carry (from a control.StateSpace), which must agree
        self.state_names = check_names("state_names", state_names or _names_of(rules, "state_names")
                                       or [f"x{k + 1}" for k in range(n)], n)
        self.input_names = check_names("input_names", input_names or _names_of(rules, "input_names")
                                       or [f"u{k + 1}" for k in range(m)], m)
        T = None if dt is None else check_real("dt", dt, minimum=0.0, strict_minimum=True)
        self.rules = tuple(Rule(check_matrix(f"A_{j + 1}", r.A, (n, n)), check_matrix(f"B_{j + 1}", r.B, (n, m)),
                                r.label or f"rule {j + 1}", self.state_names, self.input_names, T)
                           for j, r in enumerate(rules))
        r = len(self.rules)
        if region is not None:
            region = check_region(region, self.state_names)
        if memberships is not None and not callable(memberships):
            raise ShapeError(f"memberships must be a callable h(x) -> (..., {r}) or None, got {memberships!r}")
        self._memberships = memberships
        self.kind = kind
        self.exact = exact
        self.region = region
        self.pairs = tuple(pairs) if pairs is not None else tuple(combinations(range(r), 2))
        # pairs / max_active given by the caller (not derived by a builder): a certificate states them as an
        # assumption (certificates/core/common.py); "derived" when the builder proved them (local_model)
        if structure_source not in (None, "given", "derived"):
            raise ParameterError(f"structure_source must be None, 'given' or 'derived', got {structure_source!r}")
        self.structure_given = (pairs is not None or max_active is not None) and structure_source != "derived"
        self.max_active = (check_integer("max_active", max_active, minimum=1, maximum=r)
                           if max_active is not None else r)
        self._checked = None
        if memberships is not None:
            check, self._memberships = check_memberships(memberships, r, self.state_names, region,
                                                         normalize=normalize)
            self.pairs = check_rule_structure(check, self.pairs, self.max_active, r)
            self._checked = (self._structure_key(), check)
        if (E is None) != (w_max is None):
            raise ShapeError("give both E and w_max (the disturbance input and its bound |w_k| <= w_max_k), or neither")
        if E is not None:
            E = check_finite_array("E", E)
            if E.ndim == 3:
                E = check_matrix("E", E, (r, n, None))  # one disturbance matrix per rule
            else:
                if E.size == 0 or E.size % n:
                    raise ShapeError(f"E must have shape ({n}, q), found {E.shape}")
                E = check_matrix("E", E.reshape(n, -1), (n, None))
            w = check_finite_array("w_max", w_max)
            if w.ndim > 1 or w.size not in (1, E.shape[-1]) or np.any(w < 0):
                raise ShapeError(f"w_max must be one bound >= 0 or one per disturbance ({E.shape[-1]}), got {w_max!r}")
            w_max = np.broadcast_to(w.reshape(-1), (E.shape[-1],)).copy()
        self.E, self.w_max = E, w_max
        self.E_rules = None if E is None else np.broadcast_to(E, (r, n, E.shape[-1])).copy()
        self.info: Mapping[str, Any] = dict(info or {})
        self.lpv = plant_lpv
        self.origin = origin  # the builder and what a certificate of the model covers (ts/origin.py)
        self.dt = T  # None: continuous time; T > 0: discrete
        if uncertainty is not None and not isinstance(uncertainty, ParameterBox):
            raise ArgumentTypeError(f"uncertainty must be a ParameterBox (the box the rules' vertices cover), got "
                                    f"{type(uncertainty).__name__}; model builders take uncertainty={{name: "
                                    "(lower, upper)}} and build it")
        if uncertainty is not None and memberships is not None and premise_of is None:
            raise ParameterError("an uncertainty box makes the rules vertices with unknown weights: a model with "
                                 "memberships carries one only with premise_of (each rule's premise: the law "
                                 "schedules on the premises, never on the parameters); tsf.uncertain_model builds it")
        if premise_of is not None:
            premise_of = tuple(check_integer(f"premise_of[{j}]", v, minimum=0, maximum=r - 1)
                               for j, v in enumerate(premise_of))
            if len(premise_of) != r or uncertainty is None or memberships is None:
                raise ParameterError(f"premise_of needs one premise index per rule ({r}), memberships and an "
                                     "uncertainty box")
        if premise_form is not None:  # a record of the memberships' structure, checked, not trusted
            h = self._memberships  # as checked (and normalized, when asked)
            if not isinstance(premise_form, (AffinePremises, GridPremises)) or h is None or premise_form.n_rules != r:
                raise ParameterError(f"premise_form must be an AffinePremises (or a GridPremises) with one vertex per "
                                     f"rule ({r}), on a model with memberships; got {premise_form!r}")
            premise_form.check_against(h, membership_sample(self.state_names, region)[0])
            # from here on the model's memberships ARE the structure: a proof about it is about the h the model,
            # its PDC law and its certificates evaluate (the callable agreed with it on the sample only)
            self._memberships = premise_form.memberships
        self.premise_form = premise_form  # h as products of affine weights of theta(x) (ts/premises.py) or None
        self.uncertainty = uncertainty  # the parameter box the rules' vertices cover (ts/uncertainty.py)
        self.premise_of = premise_of  # rule -> its premise: rules of one premise share the PDC gain
        self.info = MappingProxyType(self.info)  # read-only, like every other attribute from here on
        self._frozen = True

    #: attributes a model may still set on itself: the cache of its latest membership check
    _MUTABLE = frozenset({"_checked"})

    def __setattr__(self, name: str, value) -> None:
        if getattr(self, "_frozen", False) and name not in self._MUTABLE:
            raise ImmutableError(f"TSModel.{name} cannot be changed after construction: a certificate is about the "
                                 "model as built; build a new TSModel (e.g. TSModel(ts.rules, ..., "
                                 f"{name}=...)) instead")
        object.__setattr__(self, name, value)

    def __delattr__(self, name: str) -> None:
        raise ImmutableError(f"TSModel.{name} cannot be deleted: the model is immutable")

    # --- construction --------------------------------------------------------------------------
    @classmethod
    @renamed_keywords(sampling_time="dt")
    def from_matrices(cls, As, Bs=None, memberships: Callable | None = None, *, state_names=None,
                      input_names=None, labels=None, E=None, w_max=None, exact: bool = False,
                      region=None, pairs=None, max_active=None, normalize: bool = False,
                      dt: float | None = None, uncertainty: ParameterBox | None = None,
                      premise_form: AffinePremises | GridPremises | None = None) -> "TSModel":
        """Rules given directly: as matrices, as (A, B) pairs, or as ``control.StateSpace``.

        Parameters
        ----------
        As : sequence
            One entry per rule: an (n, n) matrix A_j (then ``Bs`` is needed),
            or, with ``Bs=None``, an ``(A_j, B_j)`` pair or a continuous-time
            ``control.StateSpace`` (its A and B; its C and D are ignored, since
            tsfuzzy's laws feed back the whole state). A single matrix or
            ``StateSpace`` is one rule.
        Bs : sequence of arrays, optional
            (n, m) per rule, or a single B used for every rule.
        memberships : callable, optional
            ``h(x) -> (..., r)`` normalized firing strengths. None: the rules are
            the vertices of a polytope with unknown weights (common gain only).
        state_names, input_names : sequence of str, optional
            Default: the labels of the ``StateSpace`` rules (unless they are
            python-control's ``x[0]``, ``u[0]``), else ``x1, ...`` and ``u1, ...``.
        labels : sequence of str, optional
            One per rule (default: a ``StateSpace``'s own name, else "rule j").
        E, w_max : optional
            A disturbance input E w with |w_k| <= w_max_k.
        region : dict, optional
            {state: (lo, hi)}: where the rules represent the plant (with
            ``exact=True``); the memberships are sampled on it and beyond.
        pairs, max_active : optional
            Which rule pairs fire together and how many rules at most: checked
            against the membership sample (default: every pair, every rule).
        normalize : bool
            Divide the memberships by their sum (otherwise memberships that do
            not sum to 1 are refused).
        dt : float, optional
            T > 0 s for discrete-time rules x(k+1) = A_j x(k) + B_j u(k); None (default): continuous time.
        uncertainty : ParameterBox, optional
            The box of plant parameters whose every point the rules (vertices,
            no memberships) cover: you state that the matrices are multi-affine
            in the parameters and the rules are the box's corners (see
            :mod:`tsfuzzy.ts.uncertainty`); certificates name the box.
        premise_form : AffinePremises, optional
            The memberships' structure, h_j = prod_k w_k(theta_k(x)) with
            affine weights (:class:`~tsfuzzy.AffinePremises`), checked against
            ``memberships`` on their sample and from then on the model's
            memberships (so a proof about it is about the h the model
            evaluates): a fuzzy Lyapunov certificate then proves its rate
            bound (interval arithmetic) instead of sampling it.

        Raises
        ------
        ShapeError
            Wrong sizes, NaN or inf in a matrix, no rules, a B given twice (in
            ``Bs`` and in a pair or ``StateSpace``) or not at all, rules that
            name their states differently, repeated state or input names.
        ArgumentTypeError
            An entry that is neither a matrix, a pair nor a ``StateSpace`` (a
            transfer function, a nonlinear system, ...), or a callable as ``Bs``.
        ParameterError
            Memberships that are negative, not finite, of the wrong shape or
            do not sum to 1 on the sample; pairs contradicted by it; a
            discrete-time ``StateSpace``.

        Examples
        --------
        >>> import numpy as np, tsfuzzy as tsf
        >>> A, B = np.array([[0.0, 1.0], [-2.0, -3.0]]), np.array([[0.0], [1.0]])
        >>> tsf.TSModel.from_matrices([(A, B), (A - np.eye(2), B)]).n_rules
        2
        """
        from .statespace import rules_from  # python-control is not imported unless the caller did

        rules = rules_from(As, Bs, labels, period=dt)
        return cls(rules, state_names=state_names, input_names=input_names, memberships=memberships,
                   kind="matrices", E=E, w_max=w_max, exact=exact, region=region, pairs=pairs,
                   max_active=max_active, normalize=normalize, dt=dt, uncertainty=uncertainty,
                   premise_form=premise_form)

    def rule(self, j: int) -> Rule:
        """Rule ``j`` (0-based; negative counts from the end), which knows the model's names.

        ``ts.rule(j).to_statespace()`` is that rule as a ``control.StateSpace``.

        Raises
        ------
        ParameterError
            ``j`` not an integer in [-r, r).
        """
        j = check_integer("j", j, minimum=-self.n_rules, maximum=self.n_rules - 1)
        return self.rules[j]

    # --- properties ----------------------------------------------------------------------------
    @property
    def n_rules(self) -> int:
        return len(self.rules)

    @property
    def n_states(self) -> int:
        return self.rules[0].A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.rules[0].B.shape[1]

    @property
    def has_memberships(self) -> bool:
        return self._memberships is not None

    def _structure_key(self):
        region = None if self.region is None else tuple(sorted((k, tuple(map(float, v)))
                                                               for k, v in self.region.items()))
        return region, tuple(self.pairs), self.max_active, len(self.rules)

    @property
    def membership_check(self) -> MembershipCheck | None:
        """The membership sample for the model as it is now (re-run if its region or pairs changed).

        Raises :class:`~tsfuzzy.ParameterError` when the memberships are not
        firing strengths on the sample, or contradict ``pairs``/``max_active``.
        """
        if self._memberships is None:
            return None
        key = self._structure_key()
        if self._checked is None or self._checked[0] != key:
            return self.recheck_memberships()
        return self._checked[1]

    def recheck_memberships(self) -> MembershipCheck | None:
        """Sample the memberships again, whatever was checked before, and return the new check.

        Every certificate entry calls this: memberships may depend on mutable
        objects (a parameter dict, an attribute), so a check made at
        construction proves nothing about them now.
        """
        if self._memberships is None:
            return None
        check, _ = check_memberships(self._memberships, self.n_rules, self.state_names, self.region)
        check_rule_structure(check, self.pairs, self.max_active, self.n_rules)  # the pairs are sorted already
        self._checked = (self._structure_key(), check)
        return check

    @property
    def As(self) -> np.ndarray:
        return np.array([r.A for r in self.rules])

    @property
    def Bs(self) -> np.ndarray:
        return np.array([r.B for r in self.rules])

    def memberships(self, x) -> np.ndarray:
        """Normalized firing strengths h(x), shape (..., r), summing to 1."""
        if self._memberships is None:
            raise ShapeError("this TS model's rules are polytope vertices with unknown weights: no memberships")
        h = np.asarray(self._memberships(np.asarray(x, dtype=float)), dtype=float)
        return h

    def blended(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(sum_j h_j A_j, sum_j h_j B_j) at x."""
        h = self.memberships(x)
        return np.einsum("...j,jab->...ab", h, self.As), np.einsum("...j,jab->...ab", h, self.Bs)

    def dynamics(self, x, u) -> np.ndarray:
        """The blended model sum_j h_j(x) (A_j x + B_j u)."""
        A, B = self.blended(x)
        return np.einsum("...ij,...j->...i", A, x) + np.einsum("...ij,...j->...i", B, np.asarray(u, dtype=float))

    @property
    def sampling_time(self):
        """Renamed: the sampling period is :attr:`dt` (python-control's name)."""
        raise AttributeError("TSModel.sampling_time is TSModel.dt now: the sampling period (None for a "
                             "continuous-time model), named as in python-control")

    @property
    def is_discrete(self) -> bool:
        """True for a discrete-time model (``dt`` set)."""
        return self.dt is not None

    def require_continuous(self, entry: str, instead: str = "") -> None:
        """Refuse a discrete-time model in a continuous-time-only ``entry``.

        Raises
        ------
        ParameterError
            When ``dt`` is set; the message names ``entry`` and what to call ``instead``.
        """
        if self.dt is not None:
            raise ParameterError(
                f"{entry} is for continuous-time TS models, but this model is discrete-time (dt="
                f"{self.dt:g} s): its LMIs would certify the wrong dynamics"
                + (f"; {instead}" if instead else "; build the continuous-time model instead"))

    # --- diagnosis -----------------------------------------------------------------------------
    def diagnose(self) -> tuple[RuleDiagnosis, ...]:
        """Per rule: eigenvalues, PBH stabilizability, uncontrollable modes named by state combination.

        A mode counts as not stabilizable when its eigenvalue has real part
        >= -1e-9 * ||A|| (a mode on the imaginary axis, like the LuGre servo's
        lambda = 0 along x - z at zero velocity, is not stabilizable). For a
        discrete-time model (``dt`` set) the test is |lambda| < 1 - 1e-9.
        """
        out = []
        for j, r in enumerate(self.rules):
            modes = pbh_uncontrollable(r.A, r.B, self.state_names)
            if self.dt is None:
                stab = all(is_stable_eigenvalue(m.eigenvalue, r.A) for m in modes)
            else:
                stab = all(abs(m.eigenvalue) < 1.0 - 1e-9 for m in modes)
            out.append(RuleDiagnosis(j, r.label, tuple(complex(e) for e in np.linalg.eigvals(r.A)),
                                     tuple(modes), stab))
        return tuple(out)

    def __repr__(self):
        return (f"TSModel(kind={self.kind!r}, rules={self.n_rules}, states={self.state_names}, "
                f"exact={self.exact}, region={self.region}"
                + ("" if self.dt is None else f", dt={self.dt:g}") + ")")

    def _repr_html_(self) -> str:
        why = self.info.get("exactness")
        exact = ("exact on the region" if self.exact else "not exact")
        if why:  # the construction's own words start with "exact" or "not exact"
            exact = str(why) if str(why).startswith(("exact", "not exact")) else f"{exact}: {why}"
        if self.region is None:
            region = "none given"
        else:
            region = ", ".join(f"{k} in [{lo:g}, {hi:g}]" + (f" {unit_of(k)}" if unit_of(k) else "")
                               for k, (lo, hi) in self.region.items())
        try:
            check = self.membership_check
            members = ("none: the rules are polytope vertices with unknown weights (one common gain)"
                       if check is None else check.describe())
        except TsfuzzyError as err:
            members = f"refused: {err}"
        rows = [("kind", self.kind), ("rules", str(self.n_rules)), ("max active", str(self.max_active)),
                ("states", ", ".join(f"{k} [{unit_of(k)}]" if unit_of(k) else k for k in self.state_names)),
                ("inputs", ", ".join(self.input_names)), ("exact", exact), ("region", region),
                ("memberships", members),
                ("time", "continuous" if self.dt is None else
                 f"discrete, sampling time {self.dt:g} s")]
        if self.E is not None:
            rows.append(("disturbance bound |w| <=", ", ".join(f"{w:g}" for w in np.asarray(self.w_max))))
        rules = [(r.label, eig_text(r.A)) for r in self.rules]
        verdict = f"TSModel: {self.n_rules} rules, {'exact' if self.exact else 'not exact'}"
        return section_html("tsmodel", verdict_html(self.exact, verdict), table_html(rows, ("item", "value")),
                            table_html(rules, ("rule", "eigenvalues of A_i")))
