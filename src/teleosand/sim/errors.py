"""Exceptions of the simulator, on the removal core's hierarchy."""

from __future__ import annotations

from ..removal import InvalidParameterError

__all__ = ["ScenarioError"]


class ScenarioError(InvalidParameterError):
    """A scenario is malformed or inconsistent: a bad field, or a trajectory off the part.

    ``name`` is the field's dotted path as written in a scenario file (``"part.length"``,
    ``"trajectory"``); ``source``, when known, is the file it came from and prefixes the
    message.

    Examples
    --------
    >>> err = ScenarioError("part.length", "104", "a length with a unit, e.g. '250mm'")
    >>> print(err)
    part.length = '104' is not allowed: part.length must be a length with a unit, e.g. '250mm'
    """

    def __init__(
        self, name: str, value: object, allowed: str, *, source: str | None = None
    ) -> None:
        super().__init__(name, value, allowed)
        self.source = source
        if source is not None:
            self.args = (f"{source}: {self.args[0]}",)
