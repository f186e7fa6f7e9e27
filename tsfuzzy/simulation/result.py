"""The result of :func:`tsfuzzy.simulate`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._display import cut, input_unit, section_html, table_html, verdict_html, with_unit
from ..exceptions import UnknownNameError

if TYPE_CHECKING:
    import control

__all__ = ["Simulation"]


@dataclass(frozen=True, eq=False)
class Simulation:
    """Trajectories of a closed loop.

    Arrays have the time axis first for a single run, and the batch axis
    first, then time, for a batch: ``x`` is (T, n) or (N, T, n), ``u`` is
    (T, m) or (N, T, m), ``friction`` and ``reference`` (T,) or (N, T).

    Attributes
    ----------
    t : ndarray, shape (T,)
    x : ndarray
        Plant states, named by ``state_names``.
    u : ndarray
        Plant inputs as applied: the controller's command clipped to ``u_max``.
    friction : ndarray
        Friction force in N.
    reference : ndarray
        The position setpoint.
    controller_states : ndarray
        The controller's own states (PID integrator, filters), same layout as x.
    method : str
        Integration method used.
    status : int
        0: reached t_final.
    message : str
    u_commanded : ndarray or None
        What the controller commanded (equal to ``u`` without a limit), same layout as u.
    u_max : ndarray of shape (m,) or None
        The actuator limit of the run (None: no limit).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    friction: np.ndarray
    reference: np.ndarray
    controller_states: np.ndarray
    state_names: tuple[str, ...]
    method: str
    status: int = 0
    message: str = "reached t_final"
    u_commanded: np.ndarray | None = None
    u_max: np.ndarray | None = None

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def batch(self) -> bool:
        return self.x.ndim == 3

    def state(self, name: str) -> np.ndarray:
        """The trajectory of the state ``name``: (T,) or (N, T)."""
        try:
            k = self.state_names.index(name)
        except ValueError:
            raise UnknownNameError(f"no state {name!r}; states are {self.state_names}") from None
        return self.x[..., k]

    @property
    def saturated(self) -> np.ndarray:
        """Boolean array like ``u``: True where the command exceeded the limit (all False without one)."""
        if self.u_max is None or self.u_commanded is None:
            return np.zeros(np.shape(self.u), dtype=bool)
        return np.abs(self.u_commanded) > self.u_max

    @property
    def saturated_time(self) -> np.ndarray:
        """Time in s each input spent at its limit, (m,) or (N, m): the trapezoid rule on the output grid."""
        s = self.saturated.astype(float)
        s = np.moveaxis(s, -2, -1)  # (..., m, T)
        # np.trapz is gone from numpy >= 2 (and its stubs), np.trapezoid is missing before 2.0
        integrate = np.trapezoid if hasattr(np, "trapezoid") else getattr(np, "trapz")
        return integrate(s, self.t, axis=-1)

    @property
    def saturated_fraction(self) -> np.ndarray:
        """Fraction of the run each input spent at its limit, (m,) or (N, m)."""
        return self.saturated_time / (self.t[-1] - self.t[0])

    @property
    def peak_input(self) -> np.ndarray:
        """Largest |u| applied, per input: (m,) or (N, m)."""
        return np.max(np.abs(self.u), axis=-2)

    @property
    def error(self) -> np.ndarray:
        """Position error reference - position (the first state is the position)."""
        return self.reference - self.x[..., 0]

    def to_response(self, *, input_names=None, title: str | None = None) -> "control.TimeResponseData":
        """The trajectories as python-control's ``TimeResponseData`` (what ``control.input_output_response`` returns).

        Laid out as :func:`tsfuzzy.to_iosystem` names the same loop: the outputs
        are the plant's states, then its inputs as applied (clipped to
        ``u_max``); the states are the plant's, then the controller's
        (``controller.<name>``); the inputs are the applied inputs. A batch
        becomes a multi-trace response (one trace per run).

        Parameters
        ----------
        input_names : sequence of str, optional
            Names of the plant's inputs (default ``u`` for one input, ``u[0]``, ``u[1]``, ... for more).
        title : str, optional
            The response's title.

        Returns
        -------
        control.TimeResponseData
            Arrays (signals, time) for one run, (signals, runs, time) for a batch.

        Examples
        --------
        >>> import numpy as np, tsfuzzy as tsf
        >>> plant = tsf.NonlinearPlant(lambda t, x, u: -x + u, ["x"], ["u"])
        >>> sim = tsf.simulate(plant, tsf.StateFeedback(np.array([[1.0]])), x0=[1.0], t_final=1.0, n_points=11)
        >>> resp = sim.to_response()
        >>> resp.outputs.shape, resp.output_labels
        ((2, 11), ['x', 'u'])
        """
        import control

        m = self.u.shape[-1]
        names = list(input_names) if input_names is not None else (["u"] if m == 1 else [f"u[{k}]" for k in range(m)])
        if len(names) != m:
            raise UnknownNameError(f"input_names={list(names)!r} names {len(names)} inputs; the run has {m}")
        nc = self.controller_states.shape[-1] if np.ndim(self.controller_states) == self.x.ndim else 0
        ctrl = [f"controller.{k}" for k in range(nc)]

        def signals(*arrays):  # (..., T, k) pieces -> (k, T) or (k, N, T)
            a = np.concatenate([np.asarray(x, dtype=float) for x in arrays], axis=-1)
            return np.moveaxis(a, -1, 0)

        states = (self.x, self.controller_states) if nc else (self.x,)
        return control.TimeResponseData(
            np.asarray(self.t, dtype=float), signals(self.x, self.u), signals(*states), signals(self.u),
            output_labels=[*self.state_names, *names], state_labels=[*self.state_names, *ctrl],
            input_labels=names, title=title, multi_trace=self.batch)

    # --- for a notebook ---------------------------------------------------------------------------
    def _verdict(self) -> str:
        return self.message if self.success else f"FAILED: {cut(self.message)}"

    def _display_numbers(self):
        """(item, text) pairs: the numbers that matter, with units where the state names tell them."""
        unit = input_unit(self.state_names)
        rows = [("method", self.method), ("t_final", f"{float(self.t[-1]):g} s"),
                ("states", ", ".join(self.state_names))]
        if self.batch:
            rows.append(("runs", str(self.x.shape[0])))
        if np.size(self.u):
            peak = np.max(self.peak_input, axis=0) if self.batch else self.peak_input
            rows.append(("peak |u|", ", ".join(with_unit(p, unit, ".3g") for p in np.atleast_1d(peak))))
        if self.u_max is not None:
            rows.append(("limit |u| <=", ", ".join(with_unit(p, unit, "g") for p in np.atleast_1d(self.u_max))))
            if len(self.t) > 1 and self.t[-1] > self.t[0]:
                frac = self.saturated_fraction
                frac = np.max(frac, axis=0) if self.batch else frac
                rows.append(("saturated" + (" (worst run)" if self.batch else ""),
                             ", ".join(f"{100 * f:.3g}% of the time" for f in np.atleast_1d(frac))))
        return rows

    def __repr__(self) -> str:
        return f"Simulation({self._verdict()}, " + ", ".join(f"{a} {b}" for a, b in self._display_numbers()) + ")"

    def _repr_html_(self) -> str:
        return section_html("simulation", verdict_html(self.success, f"Simulation: {self._verdict()}"),
                            table_html(self._display_numbers(), ("item", "value")))

    def plot(self, *, states=None, axes=None, title: str | None = None, units=None):
        """Draw every state and input against time (see :func:`tsfuzzy.plotting.plot_simulation`).

        Parameters
        ----------
        states : sequence of str, optional
            The states to draw (default: all).
        axes : sequence of matplotlib Axes, optional
            One per state drawn plus one per input.
        title : str, optional
        units : mapping, optional
            ``{name: unit}`` for names the shipped plants do not use (the input's under "u").

        Returns
        -------
        ndarray of matplotlib Axes
            The states' panels, then the inputs' (with the actuator limit, if any, dashed).
        """
        from .plot import plot_simulation

        return plot_simulation(self, states=states, axes=axes, title=title, units=units)
