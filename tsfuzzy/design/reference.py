"""The design-file reference, rendered from the tables the loader itself uses.

:func:`design_file_reference` turns :data:`tsfuzzy.design.spec.ALLOWED` (the
keys each table accepts), :data:`tsfuzzy.design.spec.CHOICES` (the allowed
string values), the defaults of the spec dataclasses and the relaxation
registry into Markdown. The documentation site renders its "Design-file
reference" page with it at build time (``docs/_ext/tsfuzzy_docs.py``), so the
page lists exactly the keys :func:`tsfuzzy.design.spec.load_design` accepts;
``tests/test_docs.py`` checks that every allowed key has a description here
and that no description names a key the loader does not accept.
"""

from __future__ import annotations

import dataclasses

from ..lmi.relaxations import RELAXATIONS
from .robustness import RobustnessSpec
from .measurement import MeasurementSpec
from .uncertainty import PARAMETER_NAMES, UncertaintySpec
from .spec import (_MODEL_KEYS, _PLANT_MODELS, ALLOWED, CHOICES, CertificateSpec, GainsSpec, ModelSpec, PlantSpec,
                   ReferenceSpec, ValidationSpec)
from .toolbox_keys import LYAPUNOV, RATE_TERMS

__all__ = ["DESCRIPTIONS", "TABLES", "design_file_reference", "undocumented_keys", "stale_descriptions"]

#: what each table is for, in the order the reference lists them ("" is the file's top level)
TABLES: dict[str, str] = {
    "": "The top level of the file: its name and the tables below.",
    "plant": "The nonlinear plant: a built-in one (the seed's servo, Tanaka and Wang's inverted pendulum) or a "
             "Python function of your own.",
    "model": "The Takagi-Sugeno model built from the plant, and the region where it is exact.",
    "gains": "How the PDC gains are found: rule-wise LQR, LMI synthesis (with the certificate), or a "
             "guaranteed-cost synthesis; the requirements a synthesis must meet.",
    "certificate": "The certificate of rule-wise LQR gains (a synthesis certifies its own gains with the "
                   "settings of [gains]); the comparisons drawn in the report.",
    "reference": "The setpoints of the validation runs (servo).",
    "validation": "The simulations of the true nonlinear plant under the designed law, judged against what "
                  "the certificate claims.",
    "robustness": "The design's gains certified again at every point of a grid of plant parameters.",
    "uncertainty": "Plant parameters known to an interval: one certificate for every parameter in the box, "
                   "validated at its corners and inside. A servo's friction-bounds model takes mass and friction "
                   "fields (its rules become the box's vertices); a plant.factory takes its keyword arguments, "
                   "each with its nominal value in plant.parameters (its models at the corners are joined by "
                   "tsf.uncertain_model: premises for the law, corners for nobody).",
    "measurement": "What the controller measures: the gains act on a TS observer's estimate, synthesized with "
                   "it and certified on the joint loop of the plant state and the estimation error; the "
                   "validation starts the observer at the equilibrium (so e(0) = x(0)).",
}

#: one sentence or two per key: what it does and when it applies
DESCRIPTIONS: dict[tuple[str, str], str] = {
    ("", "name"): "The design's name, which names the output folder (out/ and the name; default: the file's stem).",
    ("", "description"): "Free text, shown at the top of the report.",
    ("", "plant"): "The [plant] table.",
    ("", "model"): "The [model] table (required).",
    ("", "gains"): "The [gains] table (required).",
    ("", "certificate"): "The [certificate] table.",
    ("", "validation"): "The [validation] table.",
    ("", "reference"): "The [reference] table.",
    ("", "robustness"): "The [robustness] table: when present, the design's gains are certified over a grid.",
    ("plant", "type"): "Which plant. Left out with a factory given, it is \"factory\".",
    ("plant", "friction"): "The servo's friction law.",
    ("plant", "friction_params"): "\"seed\" (the seed paper's Table 1) or a table overriding some of its "
                                  "fields, e.g. {Fs = 20.0}. Servo only.",
    ("plant", "motor"): "\"seed\" or a table overriding the seed's motor parameters. Servo only.",
    ("plant", "mass"): "The moving mass (kg). Servo only.",
    ("plant", "factory"): "\"package.module:function\": a plant written in Python, looked up next to the "
                          "design file first. It returns a Plant with a quasi_lpv() method, a (Plant, QuasiLPV) "
                          "pair or a (Plant, TSModel) pair. A design file with a factory is code: running it "
                          "imports and calls that function, unsandboxed, so run only files you would run as "
                          "Python scripts.",
    ("plant", "parameters"): "The factory's keyword arguments, as a table. With plant.factory only.",
    ("model", "type"): "How the TS model is built: sector (exact on a region), local (linearizations at "
                       "points), friction-bounds (the servo with its friction as a bounded disturbance: the "
                       "invariant-ellipsoid certificate), the pendulum's two models, or the model a factory "
                       "returned. Each plant type takes only some of them.",
    ("model", "region"): "{state = [lo, hi], ...}: the box on which a sector model is exact (required for "
                         "\"sector\").",
    ("model", "points"): "{state = [values]}: the operating points of a local model (required for \"local\").",
    ("model", "membership"): "The membership functions between the points of a local model.",
    ("model", "theta_max_deg"): "The pendulum-sector model's angle range (degrees).",
    ("model", "omega_max"): "The pendulum-sector model's angular-rate range (rad/s).",
    ("model", "setpoint_rate"): "friction-bounds: the setpoint's rate |r'| <= rho (m/s) taken as a further "
                                "disturbance, so that the certified tube holds during a move of any length.",
    ("model", "velocity_bound"): "friction-bounds, LuGre only: \"auto\" (2 Fc / sigma1) or a speed (m/s); the "
                                 "model is exact on |v| below it, and the certificate keeps its set inside that "
                                 "band.",
    ("model", "dt"): "T (s): the model is discretized with a zero-order hold per rule and a digital "
                                "PDC is synthesized (method = \"synthesis\", relaxation wtg1996 or tanaka1998).",
    ("gains", "method"): "rulewise-lqr (an LQR gain per rule, certified afterwards by [certificate]), synthesis "
                         "(gains and certificate from one set of LMIs) or guaranteed-cost (a certified bound on "
                         "the LQ cost).",
    ("gains", "Q"): "The state weight: a list (the diagonal) or a matrix (list of rows). Rule-wise LQR and "
                    "guaranteed cost.",
    ("gains", "R"): "The input weight, as Q. Rule-wise LQR and guaranteed cost.",
    ("gains", "relaxation"): "The PDC relaxation of the synthesis LMIs.",
    ("gains", "degree"): "The Polya degree d (relaxation = \"polya\" only).",
    ("gains", "decay_rate"): "A decay rate alpha >= 0 to certify (V' <= -2 alpha V), or \"max\" for the largest "
                             "one. Not for friction-bounds models, which search their own rate.",
    ("gains", "input_bound"): "mu: |u| <= mu certified on the ellipsoid through x0 (or of radius phi). Not with "
                              "saturation.",
    ("gains", "x0"): "An initial state (a list, one value per state, inside the model's region): the input "
                     "bound's ellipsoid passes through it; the guaranteed cost is minimized for it.",
    ("gains", "phi"): "The radius of the ball of initial states ||x0|| <= phi used by the input bound, instead "
                      "of x0.",
    ("gains", "saturation"): "u_max: the actuator clips at +-u_max and the saturated loop is certified "
                             "(generalized sector condition); the validation's actuator clips there too.",
    ("gains", "gain_bound"): "kappa: ||K_j||_2 <= kappa for every rule's gain (saturated synthesis).",
    ("gains", "sampling_period"): "T (s): the gains run as a digital law on the continuous model (state and "
                                  "premises sampled at most T apart, the input held); synthesized and certified "
                                  "for every such sampling (input-delay approach), the validation runs the held "
                                  "law on the continuous plant and judges it. Synthesis on a model without a "
                                  "disturbance, no other requirement.",
    ("gains", "scale"): "Balance states and inputs before solving the LMIs (false solves them in the file's "
                        "units).",
    ("gains", "objective"): "What the guaranteed-cost synthesis minimizes: the bound from x0, the trace of P, or "
                            "the worst case over the region.",
    ("gains", "hinf"): "{C = \"state\" or [[...]], D = [[...]]}: synthesize the gains that minimize the certified "
                       "L2 gain from the model's disturbance to z = C x + D u (D defaults to 0; friction-bounds "
                       "models).",
    ("gains", "lyapunov"): "\"fuzzy\": a membership-dependent Lyapunov function where |dh_k/dt| <= membership_rate "
                           "(proved for structured memberships, sampled otherwise; synthesis with relaxation "
                           "wtg1996, or polya with lyapunov_degree).",
    ("gains", "lyapunov_degree"): "g: P(h) a homogeneous polynomial of degree g in the memberships (lyapunov = "
                                  "\"fuzzy\"; relaxation = \"polya\" with degree = d for Pólya's test).",
    ("gains", "rate_term"): "How the fuzzy conditions take the rate term: \"vertices\" (exact), \"slack\" (the "
                            "published bound), \"auto\" (vertices up to 16 of them).",
    ("gains", "law"): "\"pdc\" (the default) or \"non-pdc\": the law u = -F(h) X(h)^-1 x with V = x^T X(h)^-1 x "
                      "(lyapunov = \"fuzzy\"; its synthesis is convex; input_bound = mu keeps every |u_s| <= mu on "
                      "the certified set; relaxation = \"polya\" with degree = d for Pólya's test).",
    ("gains", "membership_rate"): "phi: the assumed bound |dh_k/dt| <= phi_k (a number, one per rule, or "
                                  "\"max\"), with lyapunov = \"fuzzy\".",
    ("reference", "rate"): "rho (m/s): the validation's setpoints ramp from 0 at this rate, at most "
                           "model.setpoint_rate (the rate the certificate covers).",
    ("certificate", "relaxation"): "The PDC relaxation used to certify rule-wise LQR gains. A synthesis may only "
                                   "repeat the value of [gains].",
    ("certificate", "degree"): "The Polya degree (relaxation = \"polya\" only).",
    ("certificate", "decay_rate"): "A decay rate to certify, or \"max\" (rule-wise LQR gains).",
    ("certificate", "output"): "friction-bounds: the state whose final value the invariant ellipsoid bounds.",
    ("certificate", "compare"): "Controllers the report compares against: \"pid\", \"rulewise-lqr\" "
                                "(friction-bounds).",
    ("certificate", "lyapunov"): "\"fuzzy\" certifies rule-wise LQR gains with a fuzzy Lyapunov function.",
    ("certificate", "membership_rate"): "phi, as in [gains], for the fuzzy Lyapunov certificate.",
    ("certificate", "lyapunov_degree"): "g, as in [gains], for the fuzzy Lyapunov certificate of rule-wise LQR gains.",
    ("certificate", "rate_term"): "As in [gains], for the fuzzy Lyapunov certificate.",
    ("validation", "setpoints"): "Servo: the position setpoints (m), one run each.",
    ("validation", "initial_states"): "A list of initial states (each a list, one value per state); left out, the "
                                      "runs start on the boundary of the certified set.",
    ("validation", "t_final"): "The length of each run (s).",
    ("validation", "method"): "The integrator: lsoda, radau (adaptive) or rk4 (fixed step: validation.step).",
    ("validation", "step"): "The rk4 step (s), 1e-4 when left out; refused for an adaptive method.",
    ("validation", "n_points"): "The number of output points of each run.",
    ("validation", "u_max"): "The actuator limit of the simulations (a number, or one per input); default "
                             "gains.saturation. A lower limit leaves the runs \"not covered\".",
    ("robustness", "grid"): "{parameter = [start, stop, count]}: \"mass\" or a field of the friction law, "
                            "numpy.linspace(start, stop, count) along each (servo with a friction-bounds model).",
    ("robustness", "executor"): "Where the grid's certificates are solved.",
    ("robustness", "workers"): "The number of worker processes (processes or dask).",
    ("", "uncertainty"): "The [uncertainty] table: when present, the certificate holds over a box of parameters.",
    ("uncertainty", "search"): "\"given\": certify the box as written; \"largest\": the largest scaling of it "
                               "about the servo's own values that certifies (bisection, each step the synthesis).",
    ("uncertainty", "interior"): "Validation runs at this many random parameters inside the box, besides its "
                                 "corners.",
    ("uncertainty", "seed"): "The seed of those random parameters.",
    **{("uncertainty", name): f"[lower, upper] of {'the load mass (kg)' if name == 'mass' else name + ' (friction)'}; "
                              "the model refuses a parameter it has no vertex form for, naming those it has."
       for name in PARAMETER_NAMES},
    ("", "measurement"): "The [measurement] table: when present, an observer-based (output-feedback) design.",
    ("measurement", "outputs"): "The measured states (y = C x selects them); the observer estimates the others.",
    ("measurement", "premises"): "\"auto\": memberships computed from the measured states where the model shows "
                                 "they depend on those only (each factor of a sector model on its own), estimated "
                                 "otherwise; \"estimated\": every membership from the estimate (h(x) and h(x_hat) "
                                 "treated as unrelated).",
}

#: the dataclass each table is read into (its field defaults are the keys' defaults)
_SPECS = {"plant": PlantSpec, "model": ModelSpec, "gains": GainsSpec, "certificate": CertificateSpec,
          "reference": ReferenceSpec, "validation": ValidationSpec, "robustness": RobustnessSpec,
          "uncertainty": UncertaintySpec, "measurement": MeasurementSpec}

#: defaults the loader takes from elsewhere than the dataclass
_DEFAULTS = {("certificate", "relaxation"): "that of [gains]", ("certificate", "degree"): "that of [gains]",
             ("certificate", "lyapunov"): "that of [gains]", ("certificate", "membership_rate"): "that of [gains]",
             ("certificate", "lyapunov_degree"): "that of [gains]", ("certificate", "rate_term"): "that of [gains]",
             ("model", "type"): "required", ("gains", "method"): "required", ("robustness", "grid"): "required",
             ("", "name"): "the file's stem", ("validation", "initial_states"): "the certified set's boundary",
             ("validation", "step"): "1e-4 (rk4)", ("measurement", "outputs"): "required",
             ("measurement", "premises"): "auto", ("validation", "u_max"): "gains.saturation"}

#: allowed values of keys that CHOICES does not list
_EXTRA_CHOICES = {("gains", "relaxation"): tuple(RELAXATIONS), ("certificate", "relaxation"): tuple(RELAXATIONS),
                  ("gains", "lyapunov"): LYAPUNOV, ("certificate", "lyapunov"): LYAPUNOV,
                  ("gains", "rate_term"): RATE_TERMS, ("certificate", "rate_term"): RATE_TERMS,
                  ("gains", "law"): ("pdc", "non-pdc"),
                  ("certificate", "compare"): ("pid", "rulewise-lqr")}


def undocumented_keys() -> list[tuple[str, str]]:
    """The (table, key) pairs the loader accepts that have no description.

    Returns
    -------
    list of (str, str)
        Empty when :data:`DESCRIPTIONS` covers every key of
        :data:`tsfuzzy.design.spec.ALLOWED`.
    """
    return sorted((t, k) for t, keys in ALLOWED.items() for k in keys if (t, k) not in DESCRIPTIONS)


def stale_descriptions() -> list[tuple[str, str]]:
    """The described (table, key) pairs the loader does not accept (a key renamed or removed).

    Returns
    -------
    list of (str, str)
    """
    return sorted((t, k) for t, k in DESCRIPTIONS if k not in ALLOWED.get(t, ()))


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _default(table: str, key: str) -> str:
    if (table, key) in _DEFAULTS:
        return _DEFAULTS[(table, key)]
    spec = _SPECS.get(table)
    fields = {f.name: f for f in dataclasses.fields(spec)} if spec else {}
    f = fields.get(key)
    if f is None or f.default is dataclasses.MISSING:
        return ""
    value = f.default
    if value is None or value == ():
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple):
        return "[" + ", ".join(map(str, value)) + "]"
    return repr(value)


def design_file_reference(heading_level: int = 2) -> str:
    """Render every table and key a design file may hold as Markdown.

    Parameters
    ----------
    heading_level : int
        The Markdown heading level of each table's section (2 gives ``## [plant]``).

    Returns
    -------
    str
        One section per table of :data:`tsfuzzy.design.spec.ALLOWED`, each a
        table of its keys with their allowed values, defaults and meaning.

    Examples
    --------
    >>> from tsfuzzy.design.reference import design_file_reference
    >>> text = design_file_reference()
    >>> "`saturation`" in text and "## [gains]" in text
    True
    """
    hashes = "#" * heading_level
    order = list(TABLES) + sorted(set(ALLOWED) - set(TABLES))
    out = []
    for table in order:
        keys = ALLOWED.get(table)
        if keys is None:
            continue
        title = "top level" if table == "" else f"[{table}]"
        out += [f"{hashes} {title}", "", TABLES.get(table, ""), "",
                "| key | values | default | meaning |", "|---|---|---|---|"]
        # the spec dataclass's field order first (the order of the file's documentation), then the rest
        fields = ([f.name for f in dataclasses.fields(_SPECS[table])] if table in _SPECS
                  else ["name", "description", *TABLES])
        ordered = [k for k in fields if k in keys] + sorted(k for k in keys if k not in fields)
        for key in ordered:
            choices = CHOICES.get((table, key)) or _EXTRA_CHOICES.get((table, key))
            values = ", ".join(f'"{c}"' for c in choices) if choices else ""
            text = DESCRIPTIONS.get((table, key), "(not described yet)")
            out.append(f"| `{key}` | {_cell(values)} | {_cell(_default(table, key))} | {_cell(text)} |")
        out.append("")
    out += [f"{hashes} Which model goes with which plant", "",
            "The model types each `plant.type` takes, and the `[model]` keys each model type uses (any other "
            "`[model]` key of the list above, except `type` and the sampling period, is refused for it):", "",
            "| plant.type | model.type | [model] keys |", "|---|---|---|"]
    for plant, models in _PLANT_MODELS.items():
        for model in models:
            used = ", ".join(f"`{k}`" for k in sorted(_MODEL_KEYS.get(model, ()))) or "none"
            out.append(f"| `{plant}` | `{model}` | {used} |")
    out.append("")
    return "\n".join(out)
