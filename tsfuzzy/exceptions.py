"""Exceptions raised by tsfuzzy.

Every exception subclasses a built-in one, so that ``except ValueError`` keeps
working for callers that do not know tsfuzzy, and :class:`TsfuzzyError` lets a
caller catch everything the library raises on purpose.
"""

from __future__ import annotations

__all__ = [
    "TsfuzzyError",
    "ParameterError",
    "ShapeError",
    "RegionError",
    "NotStabilizableError",
    "NoExactModelError",
    "SolverNotInstalledError",
    "UnknownRelaxationError",
    "SimulationError",
    "DesignFileError",
    "CertificateFileError",
    "NotEnclosableError",
    "ArgumentTypeError",
    "UnknownNameError", "ImmutableError"]


class TsfuzzyError(Exception):
    """Base class of every error tsfuzzy raises on purpose.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> issubclass(tsf.ParameterError, tsf.TsfuzzyError), issubclass(tsf.ParameterError, ValueError)
    (True, True)
    """


class ParameterError(TsfuzzyError, ValueError):
    """A physical or numerical parameter is out of its allowed range.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class ShapeError(TsfuzzyError, ValueError):
    """A matrix or array has the wrong shape, or holds NaN or inf.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class RegionError(TsfuzzyError, ValueError):
    """A region of the state space is empty, inverted or names unknown states.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class NotStabilizableError(TsfuzzyError, ValueError):
    """A rule (A_j, B_j) has an uncontrollable mode that is not stable.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class NoExactModelError(TsfuzzyError, ValueError):
    """The plant has no exact quasi-LPV form with bounded scheduling variables.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class SolverNotInstalledError(TsfuzzyError, ImportError):
    """The requested LMI solver is not installed.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class UnknownRelaxationError(TsfuzzyError, ValueError):
    """The requested PDC relaxation is not in the registry.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class SimulationError(TsfuzzyError, RuntimeError):
    """A simulation diverged or its integrator failed.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class DesignFileError(TsfuzzyError, ValueError):
    """A design file has an unknown key, a wrong type or a bad value.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class CertificateFileError(TsfuzzyError, ValueError):
    """A certificate file cannot be read: not JSON, a schema violation, or arrays that do not fit together.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class NotEnclosableError(TsfuzzyError, ValueError):
    """A function has no interval enclosure: an unsupported operation, or a denominator that may be zero.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class ArgumentTypeError(TsfuzzyError, TypeError):
    """An argument is of the wrong kind (a plant where a Servo is needed, a number where a callable is).

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class ImmutableError(TsfuzzyError, AttributeError):
    """An attribute of an immutable object (a TS model, a certificate) was assigned after construction.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """


class UnknownNameError(TsfuzzyError, KeyError):
    """A state, input or registry entry is named that does not exist.

    Parameters
    ----------
    message : str
        What went wrong: the argument, key or file concerned, and what is allowed.
    """
