"""Every exception teleosand raises on purpose, as one tree organised by cause.

The tree reads as a table of what can go wrong::

    TeleosandError
    ├── InvalidInputError (ValueError)        the caller's input is wrong: fix the input
    │   ├── InvalidParameterError             a value the model cannot accept (name, value, allowed)
    │   │   ├── NonFiniteParameterError       NaN or infinite
    │   │   ├── ParameterOutOfRangeError      finite, outside the physical range
    │   │   ├── CurvatureOrderError           k1 < k2
    │   │   ├── ModelValidityError            beyond the pad model's compression bound
    │   │   ├── FieldError                    a bad field of a file or parameter set (names both)
    │   │   ├── ScanError                     a scan's points cannot give a curvature
    │   │   └── SessionError                  a request the experiment's current step refuses
    │   ├── FileFormatError                   not a file of a supported format
    │   │   └── ScanFormatError               not a point cloud or mesh
    │   └── MessageError                      a message that breaks its schema
    ├── EnvironmentProblemError (RuntimeError)  the machine, not the input: fix the set-up
    │   ├── MissingExtraError (ImportError)   an optional dependency is not installed
    │   ├── RosUnavailableError               ROS 1 cannot be imported
    │   ├── DeviceError                       a device is gone, closed, or answers nonsense
    │   │   ├── GamepadDisconnectedError
    │   │   ├── MalformedMessageError         a device's message cannot be read
    │   │   └── NoMessageYetError             a source has not sent its first message
    │   ├── StorageError                      a database cannot be opened, read or written
    │   └── AddressInUseError                 a server's port is taken
    └── SolverError (RuntimeError)            a numerical solver failed: a bug, please report

Boundaries (the CLI, the page's server, the ROS nodes) catch :class:`TeleosandError` once and
map the cause to one reply: exit code 2 for :class:`InvalidInputError`, 3 for
:class:`EnvironmentProblemError`, 4 for anything else (a bug). Errors keep the standard bases
(``except ValueError`` still catches bad input).
"""

from __future__ import annotations

__all__ = [
    "AddressInUseError",
    "CurvatureOrderError",
    "DeviceError",
    "EnvironmentProblemError",
    "FieldError",
    "FileFormatError",
    "GamepadDisconnectedError",
    "InvalidInputError",
    "InvalidParameterError",
    "MalformedMessageError",
    "MessageError",
    "MissingExtraError",
    "ModelValidityError",
    "NoMessageYetError",
    "NonFiniteParameterError",
    "ParameterOutOfRangeError",
    "ParticipantIdTakenError",
    "RosUnavailableError",
    "ScanError",
    "ScanFormatError",
    "SessionError",
    "SolverError",
    "StorageError",
    "TeleosandError",
]


class TeleosandError(Exception):
    """Base class of every exception teleosand raises on purpose."""


class _NamedValueError(TeleosandError):
    """An error about one named value: what it was and what would have been accepted."""

    def __init__(self, name: str, value: object, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name} = {value!r} is not allowed: {name} must be {allowed}")


# ---------------------------------------------------------------- the input is wrong


class InvalidInputError(TeleosandError, ValueError):
    """The caller's input is wrong; the message says what was wrong and what is allowed."""


class InvalidParameterError(_NamedValueError, InvalidInputError):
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


class NonFiniteParameterError(InvalidParameterError):
    """A parameter is NaN or infinite."""


class ParameterOutOfRangeError(InvalidParameterError):
    """A parameter is finite but outside its physical range (a negative speed, say)."""


class CurvatureOrderError(InvalidParameterError):
    """The principal curvatures were given in the wrong order (``k1 < k2``)."""


class ModelValidityError(InvalidParameterError):
    """A force or depth that needs more pad compression than the pad model is valid for.

    The linear-elastic pad (thesis eq. 3.18) holds only while the largest compression stays
    below :attr:`Sander.max_compression <teleosand.removal.Sander.max_compression>`; ``name``
    and ``value`` are the input that asks for more (for arrays, the first such element, named
    with its index), ``compression`` what it would need and ``limit`` the bound, both m.

    Examples
    --------
    >>> print(ModelValidityError("force", 1e6, compression=5.3, limit=0.0045))
    force = 1000000.0 is not allowed: force must be one that compresses the pad by at most \
4.5 mm (the bound of the linear-elastic pad model); it would need 5300 mm
    """

    def __init__(self, name: str, value: object, *, compression: float, limit: float) -> None:
        self.compression = compression
        self.limit = limit
        super().__init__(
            name,
            value,
            f"one that compresses the pad by at most {limit * 1e3:.4g} mm (the bound of the "
            f"linear-elastic pad model); it would need {compression * 1e3:.6g} mm",
        )


class FieldError(InvalidParameterError):
    """A field of a file or parameter set is missing, unknown, malformed or inconsistent.

    ``name`` is the field as its author wrote it (``"part.length"`` in a TOML file,
    ``"~limits/max_force"`` for a ROS parameter); ``source``, when known, is the file or
    namespace it came from and prefixes the message.

    Examples
    --------
    >>> print(FieldError("part.length", "104", "a length with its unit, e.g. '250mm'",
    ...                  source="my.toml"))
    my.toml: part.length = '104' is not allowed: part.length must be a length with its unit, \
e.g. '250mm'
    """

    def __init__(
        self, name: str, value: object, allowed: str, *, source: str | None = None
    ) -> None:
        super().__init__(name, value, allowed)
        self.source = source
        if source is not None:
            self.args = (f"{source}: {self.args[0]}",)


class ScanError(InvalidParameterError):
    """A scan's points are unusable: empty, non-finite, or too few for the neighbourhood."""


class SessionError(InvalidParameterError):
    """A request that an experiment session's current step does not allow, or a bad answer."""


class ParticipantIdTakenError(SessionError):
    """The participant ID given to a new participant is another participant's already."""

    def __init__(self, label: str) -> None:
        super().__init__("participant ID", label, "an ID no other participant has")
        self.args = (f"the participant ID {label!r} is already taken",)


class FileFormatError(InvalidInputError):
    """A file is not in a format teleosand reads."""


class ScanFormatError(FileFormatError):
    """A file is not a point cloud or mesh in a supported format."""


class MessageError(InvalidInputError):
    """A message (from the page, say) that does not fit its schema; the text says why."""


# ---------------------------------------------------------------- the environment is wrong


class EnvironmentProblemError(TeleosandError, RuntimeError):
    """Something the machine must provide is missing or failing; the input may be fine."""


class MissingExtraError(EnvironmentProblemError, ImportError):
    """A feature needs an optional dependency that is not installed.

    Examples
    --------
    >>> print(MissingExtraError("virtual", "fastapi"))
    this feature needs the optional dependency 'fastapi': pip install 'teleosand[virtual]'
    """

    def __init__(self, extra: str, module: str) -> None:
        self.extra = extra
        self.module = module
        super().__init__(
            f"this feature needs the optional dependency {module!r}: "
            f"pip install 'teleosand[{extra}]'"
        )


class RosUnavailableError(EnvironmentProblemError):
    """rospy or the ROS message packages cannot be imported."""


class DeviceError(EnvironmentProblemError):
    """A device failed: it is gone, closed, or answered nonsense."""


class GamepadDisconnectedError(DeviceError):
    """The gamepad was unplugged (or never found)."""


class MalformedMessageError(DeviceError):
    """A device's message arrived but cannot be read: too few axes, a wrong frame, ..."""


class NoMessageYetError(DeviceError):
    """A source has not sent its first message: no input yet, which is no failure of it."""


class StorageError(_NamedValueError, EnvironmentProblemError):
    """A database cannot be opened, read or written, or is not a teleosand database.

    Attributes
    ----------
    name, value, allowed
        As for :class:`InvalidParameterError`: what was found and what is needed.
    """


class AddressInUseError(EnvironmentProblemError):
    """A server cannot listen: its address and port are taken."""


# ---------------------------------------------------------------- a bug


class SolverError(TeleosandError, RuntimeError):
    """A numerical solver failed to converge; this is a bug, please report the inputs."""
