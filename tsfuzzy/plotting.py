"""Figures of simulations and certificates, in one place (matplotlib imported only when a figure is drawn).

- :func:`plot_simulation` (:meth:`tsfuzzy.Simulation.plot`, in :mod:`tsfuzzy.simulation.plot`): every state
  and every input against time, units in the axis labels, the actuator limit on the input panel;
- :func:`plot_region` (:meth:`tsfuzzy.Certificate.plot_region`, in :mod:`tsfuzzy.certificates.core.plot`): the
  certified set x^T P x <= c projected on the plane of two states, the model's box, and trajectories.
"""

from .certificates.core.plot import certified_level, plot_region, projected_ellipse
from .simulation.plot import plot_simulation

__all__ = ["plot_simulation", "plot_region", "projected_ellipse", "certified_level"]
