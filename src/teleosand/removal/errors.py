"""Exceptions raised by teleosand.

Every error a caller can provoke with bad input is an :class:`InvalidParameterError`, a
:class:`ValueError`, so ``except ValueError`` keeps working; the subclasses say which kind of
mistake it was and carry the parameter's name, the offending value and what is allowed.
"""

from __future__ import annotations

__all__ = [
    "CurvatureOrderError",
    "InvalidParameterError",
    "NonFiniteParameterError",
    "ParameterOutOfRangeError",
    "SolverError",
    "TeleosandError",
]


class TeleosandError(Exception):
    """Base class of every exception teleosand raises on purpose."""


class InvalidParameterError(TeleosandError, ValueError):
    """A parameter has a value the model cannot accept.

    Attributes
    ----------
    name : str
        The parameter's name as the caller wrote it (``"speed"``, ``"sander.pad_radius"``).
    value : object
        The offending value (for arrays, the first offending element).
    allowed : str
        What would have been accepted, in words (``"finite and >= 0 m/s"``).
    """

    def __init__(self, name: str, value: object, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name} = {value!r} is not allowed: {name} must be {allowed}")


class NonFiniteParameterError(InvalidParameterError):
    """A parameter is NaN or infinite."""


class ParameterOutOfRangeError(InvalidParameterError):
    """A parameter is finite but outside its physical range (a negative speed, say)."""


class CurvatureOrderError(InvalidParameterError):
    """The principal curvatures were given in the wrong order (``k1 < k2``)."""


class SolverError(TeleosandError, RuntimeError):
    """A numerical solver failed to converge; this is a bug, please report the inputs."""
