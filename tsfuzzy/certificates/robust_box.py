"""The largest box of plant parameters a design certifies, by bisection on a scale factor about the nominal point.

:func:`largest_box` scales a requested :class:`~tsfuzzy.ParameterBox`
about its nominal point by a factor s (s = 0 the nominal plant, s = 1 the
requested box), builds the model of each scaled box with the caller's
``model_of`` (e.g. ``lambda box: friction_disturbance_model(servo,
uncertainty=box)``), and certifies it: the fixed ``gains`` with
:func:`tsfuzzy.certify`, or, without gains, a synthesis for that box with
:func:`tsfuzzy.synthesize`. s = 1 first; if that fails, bisection on
[0, 1] until the bracket is narrower than ``resolution``. Every step is a
certificate re-checked in numpy, so the box returned is proved; the search
is a bisection on a test that need not be monotone in s (a synthesis is a
heuristic search over scalings), so the box is *a* certified box at least
as large as every smaller certified step, not a proof that no larger one
exists.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..exceptions import ArgumentTypeError, ParameterError
from ..ts.uncertainty import ParameterBox
from .core.certificate import Certificate

__all__ = ["RobustBox", "largest_box", "search_box"]


@dataclass(frozen=True, eq=False)
class RobustBox:
    """What :func:`largest_box` found.

    Attributes
    ----------
    requested : ParameterBox
        The box asked for (scale 1).
    scale : float or None
        The largest scale factor certified (1.0: the whole requested box); None when not even
        the nominal point certifies.
    box : ParameterBox or None
        ``requested.scaled(scale)``: the box the certificate proves.
    certificate : Certificate
        The certificate of ``box`` (or, with ``scale`` None, the nominal point's failed one).
    gains : ndarray or None
        The gains certified on ``box`` (the given ones, or those synthesized for it).
    ts : TSModel or None
        The model of ``box``.
    steps : tuple of (float, bool, float or None)
        Each scale tried, in order, with its verdict and verified margin.
    """

    requested: ParameterBox
    scale: float | None
    box: ParameterBox | None
    certificate: Certificate
    gains: np.ndarray | None
    ts: Any
    steps: tuple = field(default=())

    @property
    def success(self) -> bool:
        """True when some box (at least the nominal point) is certified."""
        return self.scale is not None

    @property
    def message(self) -> str:
        """One sentence: the box proved, or why none."""
        if self.scale is None or self.box is None:
            return ("not certified even at the nominal point: " + "; ".join(self.certificate.reasons[:1])
                    if self.certificate.reasons else "not certified even at the nominal point")
        if self.scale >= 1.0:
            return f"certified over the whole requested box ({self.box.describe()})"
        return (f"certified over {self.box.describe()}, {self.scale:.3g} times the requested box "
                f"({self.requested.describe()}) about its nominal point; the next larger scale tried failed")


def _check(requested: Any, resolution: float, max_steps: int) -> None:
    if not isinstance(requested, ParameterBox):
        raise ArgumentTypeError(f"box must be a ParameterBox, got {type(requested).__name__} (ParameterBox.of("
                                "{name: (lower, upper)}, nominal) builds one)")
    if not (np.isfinite(resolution) and 0 < resolution < 1):
        raise ParameterError(f"resolution={resolution!r} must be a number in (0, 1): the width of the last "
                             "bracket of scale factors")
    if not isinstance(max_steps, int) or max_steps < 1:
        raise ParameterError(f"max_steps={max_steps!r} must be a positive integer")


def search_box(model_of: Callable[[ParameterBox], Any], requested: ParameterBox,
               attempt: Callable[[Any], tuple[Any, Certificate]], *, resolution: float = 0.05,
               max_steps: int = 12) -> RobustBox:
    """Bisection on the scale of ``requested`` with ``attempt(ts) -> (gains, certificate)`` at each step.

    The shared loop of :func:`largest_box` and of the design pipeline's ``[uncertainty] search = "largest"``
    (which passes its own ``attempt``: the file's synthesis).
    """
    _check(requested, resolution, max_steps)
    steps: list[tuple[float, bool, float | None]] = []
    best: tuple[float, Any, Certificate, Any] | None = None

    def trial(s: float):
        ts = model_of(requested.scaled(s))
        gains, cert = attempt(ts)
        steps.append((s, bool(cert.verified), cert.verified_margin))
        return ts, gains, cert

    ts, gains, cert = trial(1.0)
    if cert.verified:
        return RobustBox(requested, 1.0, requested, cert, gains, ts, tuple(steps))
    lo, hi = 0.0, 1.0
    ts0, g0, c0 = trial(0.0)
    if not c0.verified:
        return RobustBox(requested, None, None, c0, None, None, tuple(steps))
    best = (0.0, g0, c0, ts0)
    while hi - lo > resolution and len(steps) < max_steps + 2:
        mid = 0.5 * (lo + hi)
        ts, gains, cert = trial(mid)
        if cert.verified:
            lo, best = mid, (mid, gains, cert, ts)
        else:
            hi = mid
    s, gains, cert, ts = best
    return RobustBox(requested, s, requested.scaled(s), cert, gains, ts, tuple(steps))


def largest_box(model_of: Callable[[ParameterBox], Any], box: ParameterBox, gains: Any = None, *,
                resolution: float = 0.05, max_steps: int = 12, **options: Any) -> RobustBox:
    """The largest scaling of ``box`` about its nominal point on which a design is certified.

    Parameters
    ----------
    model_of : callable
        ``model_of(box) -> TSModel``: the model whose rules cover ``box``,
        e.g. ``lambda b: tsf.friction_disturbance_model(servo, uncertainty=b)``.
    box : ParameterBox
        The box asked for; its scale 1.
    gains : array_like, optional
        Fixed gains, certified on every scaled box (:func:`tsfuzzy.certify`);
        None synthesizes gains for each (:func:`tsfuzzy.synthesize`).
    resolution : float
        Stop when the bracket of scale factors is narrower than this.
    max_steps : int
        The most bisection steps after the two ends.
    **options
        Passed to :func:`tsfuzzy.certify` or :func:`tsfuzzy.synthesize`
        (``saturation=``, ``output=``, ...).

    Returns
    -------
    RobustBox
        The box proved, its certificate and gains, and every step tried.

    Notes
    -----
    A bisection of a test that need not be monotone in the scale: the
    result is a certified box, and every step is recorded, but a larger
    certified box may exist between the failed steps. Robust analysis and
    synthesis with polytopic models: Boyd et al. (1994), sec. 5.1 and 7.2.

    References
    ----------
    S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, *Linear Matrix
    Inequalities in System and Control Theory*, SIAM, 1994.

    Examples
    --------
    >>> import numpy as np, tsfuzzy as tsf
    >>> box = tsf.ParameterBox.of({"a": (-1.0, 3.0)}, {"a": 1.0})
    >>> model_of = lambda b: tsf.TSModel.from_matrices([[[a]] for a in sorted(set(b.interval("a")))], [[[1.0]]],
    ...                                                uncertainty=b)
    >>> found = tsf.largest_box(model_of, box, np.array([[2.0]]), resolution=0.01)
    >>> round(found.scale, 1), found.box.describe()  # a - 2 < 0 for a < 2: half the box's upper side
    (0.5, 'a in [0.015625, 1.98438]')
    """
    from .entry import certify, synthesize

    if gains is None:
        def attempt(ts):
            design = synthesize(ts, **options)
            return design.gains, design.certificate
    else:
        K = np.asarray(gains, dtype=float)

        def attempt(ts):
            return K, certify(ts, K, **options)
    return search_box(model_of, box, attempt, resolution=resolution, max_steps=max_steps)
