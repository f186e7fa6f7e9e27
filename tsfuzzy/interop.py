"""python-control interop: rules from ``control.StateSpace``, rules back to it, the closed loop as an I/O system.

What goes in:

- a continuous-time ``control.StateSpace`` wherever rule matrices go
  (:meth:`tsfuzzy.TSModel.from_matrices`, :meth:`tsfuzzy.Rule.from_statespace`)
  and, as a one-rule LTI model, wherever a TS model goes
  (:func:`tsfuzzy.certify`, :func:`tsfuzzy.synthesize`, :func:`to_iosystem`).
  Only its A and B are used: tsfuzzy's laws feed back the whole state, so C
  and D play no part and are ignored. A discrete-time system is refused;
- gains from ``control.lqr`` as they are: ``K, S, E = control.lqr(A, B, Q, R)``
  gives u = -K x, the library's convention too, so ``K`` (or a list of one K
  per rule, for PDC) is passed where gains go.

What comes out:

- :meth:`tsfuzzy.Rule.to_statespace`: a rule as ``control.StateSpace`` with
  C = I, D = 0 and the model's state and input names;
- :func:`to_iosystem`: a plant (or TS model) in closed loop with a tsfuzzy
  controller as a ``control.NonlinearIOSystem``, which
  ``control.input_output_response`` simulates;
- :func:`pdc_iosystem`: the PDC law alone, from the measured state to u, as
  python-control's controller object: a static-gain ``StateSpace`` for one
  gain, a static ``NonlinearIOSystem`` otherwise, with ``dt = T`` for a
  digital law (a discrete model's period, or the period of a sampled-data
  certificate).

python-control is imported only inside the functions that build its objects
(``import tsfuzzy`` stays fast); a ``StateSpace`` is recognized without
importing it (none can exist unless the caller imported python-control).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import ArrayLike

from .exceptions import ArgumentTypeError, ParameterError, ShapeError

if TYPE_CHECKING:  # annotations only: no imports at run time
    import control

    from .controllers.base import Controller
    from .plants.base import Plant
    from .simulation.reference import Reference
    from .ts.model import TSModel

from .ts.statespace import as_ts_model, is_statespace, rule_to_statespace, rules_from, statespace_parts

__all__ = ["is_statespace", "statespace_parts", "rules_from", "rule_to_statespace", "as_ts_model", "ts_plant",
           "to_iosystem", "initial_state", "pdc_iosystem", "observer_iosystem"]

def ts_plant(ts: Any, *, position_state: str | None = None) -> Plant:
    """A TS model (or ``control.StateSpace``) as a plant for :func:`tsfuzzy.simulate`.

    Its dynamics are the blend x' = sum_j h_j(x) (A_j x + B_j u).

    Parameters
    ----------
    ts : TSModel or control.StateSpace
        With memberships, or a single rule (a polytope of several rules has
        no dynamics to simulate: its weights are unknown).
    position_state : str, optional
        The state a setpoint refers to (default: the first).

    Raises
    ------
    ArgumentTypeError
        ``ts`` is not a TS model, or is a polytope of several rules.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> from tsfuzzy.interop import ts_plant
    >>> p = ts_plant(tsf.TSModel.from_matrices([[[0.0, 1.0], [-2.0, -3.0]]], [[[0.0], [1.0]]]))
    >>> p.dynamics(0.0, np.array([1.0, 0.0]), np.array([0.5]))
    array([ 0. , -1.5])
    """
    from .plants.base import NonlinearPlant
    from .ts.model import TSModel

    model = as_ts_model(ts)
    if not isinstance(model, TSModel):
        raise ArgumentTypeError(f"ts must be a TSModel or a control.StateSpace, got {type(ts).__name__}")
    model.require_continuous("ts_plant (a continuous-time plant)", "simulate the continuous plant with dt=T")
    if model.n_rules == 1:
        A, B = model.rules[0].A, model.rules[0].B

        def f(t, x, u):
            return np.einsum("ij,...j->...i", A, x) + np.einsum("ij,...j->...i", B, u)
    elif model.has_memberships:
        def f(t, x, u):
            return model.dynamics(x, u)
    else:
        raise ArgumentTypeError(f"this TS model is a polytope of {model.n_rules} rules with unknown weights "
                                "(no memberships): it has no dynamics to simulate")
    return NonlinearPlant(f, model.state_names, model.input_names, position_state=position_state)


def _closed_loop_parts(plant: Any, controller: Any):
    """(plant, bound controller) as :func:`tsfuzzy.simulate` would use them."""
    from .controllers.base import Controller, Feedback
    from .plants.base import Plant
    from .ts.model import TSModel

    if isinstance(plant, TSModel) or is_statespace(plant):
        plant = ts_plant(plant)
    elif not isinstance(plant, Plant):
        raise ArgumentTypeError(f"plant must be a Plant, a TSModel or a control.StateSpace, "
                                f"got {type(plant).__name__}")
    m = plant.n_inputs
    if controller is None:
        controller = Feedback(lambda t, x, r: np.zeros(np.shape(x)[:-1] + (m,)))
    elif not isinstance(controller, Controller):
        if not callable(controller):
            raise ArgumentTypeError(f"controller must be a tsfuzzy Controller (PDC, StateFeedback, PID, ...), a "
                                    f"law u = f(t, x, r) or None, got {type(controller).__name__}")
        controller = Feedback(controller)
    designed_T = controller.dt
    if designed_T is not None:
        raise ParameterError(f"this controller was designed on a discrete-time model (dt={designed_T:g} "
                             "s): a continuous I/O system would run it as an analog law; simulate it as a digital "
                             f"controller with tsf.simulate(..., dt={designed_T:g})")
    return plant, controller.bind(plant)


def initial_state(plant: Any, controller: Any, x0: ArrayLike, reference: Any = 0.0) -> np.ndarray:
    """The initial state of :func:`to_iosystem`'s system: x0 followed by the controller's own initial state.

    Zeros follow x0 for a controller with states that start at zero; a
    static law (PDC, StateFeedback) adds none.
    """
    from .simulation.reference import as_reference

    plant, ctrl = _closed_loop_parts(plant, controller)
    x = plant.check_state(x0)
    if x.ndim != 1:
        raise ShapeError(f"x0 must be one state of shape ({plant.n_states},), found {x.shape}")
    ref0 = tuple(np.broadcast_to(a, (1,)) for a in as_reference(reference).evaluate(0.0))
    xc0 = np.reshape(ctrl.initial_state(x[None], ref0), (-1,))
    return np.concatenate([x, xc0])


def to_iosystem(plant: Plant | TSModel | Any, controller: Controller | Callable[..., Any] | None = None, *,
                reference: float | Callable[..., Any] | Reference = 0.0, u_max: ArrayLike | None = None,
                name: str = "closed_loop") -> control.NonlinearIOSystem:
    """The closed loop of ``plant`` and ``controller`` as a ``control.NonlinearIOSystem``.

    The same loop :func:`tsfuzzy.simulate` integrates: the controller's law
    (a PDC's u = -sum_j h_j(x) K_j (x - x_ref(r)), ...) on the plant, the
    setpoint r(t) evaluated inside, u clipped to ``u_max`` if given.

    Parameters
    ----------
    plant : Plant, TSModel or control.StateSpace
        A TS model (with memberships, or one rule) is simulated as its blend
        x' = sum_j h_j(x) (A_j x + B_j u) (:func:`ts_plant`).
    controller : Controller, callable or None
        As for :func:`tsfuzzy.simulate`, e.g. ``tsf.PDC(ts, gains)``.
    reference : float, callable or Reference
        The position setpoint r(t) (one, not a batch).
    u_max : float or array_like, optional
        Actuator limit: the plant receives clip(u, -u_max, u_max) + d.
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        States: the plant's, then the controller's (``controller.<name>``;
        start them from :func:`initial_state`). Inputs: ``d_<input>``, a
        disturbance added to each applied input (0 reproduces
        :func:`tsfuzzy.simulate`). Outputs: the plant's states, then the
        applied inputs.

    Raises
    ------
    ArgumentTypeError
        A plant or controller of the wrong kind.
    ParameterError
        A batch of setpoints, or a bad ``u_max``.

    Examples
    --------
    >>> import numpy as np, control, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([control.ss([[0, 1], [2, -1]], [[0], [1]], np.eye(2), 0)])
    >>> K, _, _ = control.lqr(ts.rules[0].A, ts.rules[0].B, np.eye(2), np.eye(1))
    >>> cl = tsf.to_iosystem(ts, tsf.PDC(ts, K))
    >>> resp = control.input_output_response(cl, np.linspace(0, 5, 51), X0=[0.1, 0.0])
    >>> bool(abs(resp.states[0, -1]) < 1e-2)
    True
    """
    import control

    from .simulation.checks import check_u_max
    from .simulation.reference import as_reference

    plant, ctrl = _closed_loop_parts(plant, controller)
    ref = as_reference(reference)
    if ref.size is not None:
        raise ParameterError(f"reference must be one setpoint for an I/O system, got a batch of {ref.size}")
    limit = check_u_max(u_max, plant.n_inputs, plant.input_names)
    n, nc, m = plant.n_states, ctrl.n_states, plant.n_inputs
    outputs = [*plant.state_names, *plant.input_names]
    if len(set(outputs)) != len(outputs):
        raise ShapeError(f"the plant's state and input names must differ to name the outputs, got {outputs}")

    def parts(t, y, d):
        y = np.asarray(y, dtype=float)
        x, xc = y[None, :n], y[None, n:]
        r = tuple(np.broadcast_to(np.asarray(a, dtype=float), (1,)) for a in ref.evaluate(t))
        u = np.reshape(ctrl.output(t, x, xc, r), (1, m))
        if limit is not None:
            u = np.clip(u, -limit, limit)
        return x, xc, r, u + np.reshape(np.asarray(d, dtype=float), (1, m))

    def update(t, y, d, params):
        x, xc, r, u = parts(t, y, d)
        dx = np.reshape(plant.dynamics(t, x, u), (n,))
        if not nc:
            return dx
        return np.concatenate([dx, np.reshape(ctrl.derivative(t, x, xc, r), (nc,))])

    def output(t, y, d, params):
        x, _, _, u = parts(t, y, d)
        return np.concatenate([x[0], u[0]])

    states = [*plant.state_names, *(f"controller.{s}" for s in ctrl.state_names)]
    return control.NonlinearIOSystem(update, output, inputs=[f"d_{s}" for s in plant.input_names],
                                     outputs=outputs, states=states, name=name)


def pdc_iosystem(ts: Any, gains: ArrayLike, *, dt: float | None = None, name: str = "pdc") -> Any:
    """The PDC law u = -sum_j h_j(x) K_j x as a python-control system from the state to the input.

    Parameters
    ----------
    ts : TSModel
        The model whose memberships the law uses (and whose state and input names it takes).
    gains : array_like
        (r, m, n) PDC gains or (m, n) one gain, as :func:`tsfuzzy.certify` takes them (for a model with
        premises and parameter vertices, one gain per premise too).
    dt : float, optional
        The sampling period of a digital law: the system is discrete-time with this ``dt`` (the law is
        evaluated at the samples and held; e.g. ``cert.bounds["sampled_data"]["sampling_period"]`` of a
        sampled-data certificate). Default: the model's own ``ts.dt`` (a model from
        :func:`tsfuzzy.discretize`), else continuous time.
    name : str
        The system's name.

    Returns
    -------
    control.StateSpace or control.NonlinearIOSystem
        No states; inputs the model's states, outputs its inputs. One gain (or one rule): the
        ``StateSpace`` with D = -K; several: a static ``NonlinearIOSystem``.

    Raises
    ------
    ShapeError
        Gains of the wrong shape, or not finite.
    ParameterError
        A ``dt`` that is not a positive finite number, or that differs from a discrete model's own.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0]]], [[[1.0]]])
    >>> law = tsf.pdc_iosystem(ts, [[1.0]], dt=0.5)
    >>> float(law.D[0, 0]), law.dt
    (-1.0, 0.5)
    """
    import control

    from .controllers.pdc import PDC
    from .simulation.sampled import check_period

    K = np.asarray(gains, dtype=float)
    premise_of = getattr(ts, "premise_of", None)
    if premise_of is not None and K.ndim == 3 and K.shape[0] == max(premise_of) + 1 != ts.n_rules:
        K = K[list(premise_of)]  # one gain per premise, the same at each of its parameter vertices
    law = PDC(ts, K)
    own = getattr(ts, "dt", None)
    period = own if dt is None else check_period(dt)
    if own is not None and abs(period - own) > 1e-12 * own:
        raise ParameterError(f"dt={dt!r} is not the period of this discrete-time model (dt={own:g} s)")
    inputs, outputs = list(ts.state_names), list(ts.input_names)
    tdt = 0 if period is None else float(period)
    n, m = ts.n_states, ts.n_inputs
    if law.gains.shape[0] == 1:
        return control.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((m, 0)), -law.gains[0], dt=tdt,
                          inputs=inputs, outputs=outputs, name=name)

    def output(t, x, u, params):
        h = ts.memberships(np.asarray(u, dtype=float)[None])[0]
        return -np.einsum("j,jmn,n->m", h, law.gains, np.asarray(u, dtype=float))

    return control.NonlinearIOSystem(None, output, inputs=inputs, outputs=outputs, dt=tdt, name=name)


def observer_iosystem(design: Any, *, name: str = "observer_pdc") -> Any:
    """The observer-based PDC law of a design as a python-control system from the measurement y to the input.

    Its states are the estimate x_hat: x_hat' = sum_j g_j (A_j x_hat + B_j u + L_j (y - C x_hat)),
    u = -sum_k g_k K_k x_hat, with the weights g of :class:`tsfuzzy.ObserverPDC` (the measured factors of the
    memberships from y, the others at the estimate).

    Parameters
    ----------
    design : Design
        A certified observer-based design (``tsf.synthesize(ts, measured=...)``).
    name : str
        The system's name.

    Returns
    -------
    control.StateSpace or control.NonlinearIOSystem
        Inputs the measured outputs (``y[k]``), states ``<state>_hat``, outputs the model's inputs. One rule:
        the ``StateSpace`` (A - B K - L C, L, -K, 0); several: a ``NonlinearIOSystem``.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> ts = tsf.TSModel.from_matrices([[[0.0, 1.0], [0.0, 0.0]]], [[[0.0], [1.0]]])
    >>> law = tsf.observer_iosystem(tsf.synthesize(ts, measured=["x1"], decay_rate=0.5))
    >>> law.nstates, law.ninputs, law.noutputs
    (2, 1, 1)
    """
    import control

    from .controllers.observer import ObserverPDC

    law = ObserverPDC.from_design(design)
    ts = design.ts
    p = law.C.shape[0]
    inputs, outputs = [f"y[{k}]" for k in range(p)], list(ts.input_names)
    if ts.n_rules == 1:
        A, B, K, L = ts.As[0], ts.Bs[0], law.gains[0], law.observer_gains[0]
        return control.ss(A - B @ K - L @ law.C, L, -K, np.zeros((K.shape[0], p)), inputs=inputs, outputs=outputs,
                          states=list(law.state_names), name=name)

    def parts(x_hat, y):
        x_hat, y = np.asarray(x_hat, dtype=float), np.asarray(y, dtype=float)
        g = law._weights(x_hat[None], y[None])[0]
        return x_hat, y, g, -np.einsum("j,jmn,n->m", g, law.gains, x_hat)

    def update(t, x_hat, y, params):
        x_hat, y, g, u = parts(x_hat, y)
        rate = ts.As @ x_hat + ts.Bs @ u + law.observer_gains @ (y - law.C @ x_hat)
        return g @ rate

    def output(t, x_hat, y, params):
        return parts(x_hat, y)[3]

    return control.NonlinearIOSystem(update, output, inputs=inputs, outputs=outputs, states=list(law.state_names),
                                     name=name)
