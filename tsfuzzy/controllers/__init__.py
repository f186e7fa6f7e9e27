"""Controllers usable in :func:`tsfuzzy.simulate`."""

from .base import Controller, Feedback, StateFeedback
from .pid import PID
from .sliding_mode import SlidingMode

__all__ = ["Controller", "Feedback", "StateFeedback", "PID", "SlidingMode"]
