"""The three devices of the robot PC, each a small abstract base class.

A gamepad is read, a force unit is commanded and measured, a robot is commanded a velocity
and read back. Each is a context manager whose ``close()`` releases the device; a ROS
adapter implements the same few methods. The simulated devices in
:mod:`teleosand.devices.simulated` implement them too, so the loop cannot tell them apart.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from types import TracebackType
from typing import Self

from ..errors import DeviceError

__all__ = [
    "Device",
    "ForceSample",
    "ForceUnit",
    "Gamepad",
    "GamepadState",
    "Robot",
    "RobotState",
]


class Device:
    """A context manager around a device: ``with Robot(...) as robot: ...``.

    Implementations call :meth:`_require_open` before using the device, and extend
    :meth:`close` (which marks it closed), so that a closed device raises the same error
    everywhere.
    """

    #: What the device is called in errors ("force unit", "robot", ...).
    kind = "device"
    _closed = False

    def _require_open(self) -> None:
        if self._closed:
            raise DeviceError(f"{self.kind} is closed")

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Release the device; safe to call more than once. Later use raises DeviceError.

        Implementations that hold more than the flag extend this and call it.
        """
        self._closed = True


@dataclass(frozen=True, slots=True)
class GamepadState:
    """One reading of the gamepad.

    Attributes
    ----------
    stick : float
        Deflection of the motion stick, -1..1 (positive moves along +axis).
    trigger : float
        The force/depth trigger, 0 (released) .. 1 (pulled).
    mode_pressed : bool
        Whether the mode button is held.
    stamp : float
        When it was read, s.
    """

    stick: float
    trigger: float
    mode_pressed: bool
    stamp: float


class Gamepad(Device, ABC):
    """The operator's gamepad."""

    kind = "gamepad"

    @abstractmethod
    def read(self) -> GamepadState:
        """The latest state; raises :class:`GamepadDisconnectedError` once it is gone."""


@dataclass(frozen=True, slots=True)
class ForceSample:
    """A force measurement: ``force`` in N at ``stamp`` in s."""

    force: float
    stamp: float


class ForceUnit(Device, ABC):
    """The active contact flange that presses the sander on the part."""

    kind = "force unit"

    def _checked_command(self, force: float) -> float:
        """``force`` as a float, if the unit is open and it is a finite force >= 0 N."""
        self._require_open()
        f = float(force)
        if not (math.isfinite(f) and f >= 0.0):
            raise DeviceError(f"force command {f!r} N: a finite force >= 0 N")
        return f

    @abstractmethod
    def command(self, force: float, t: float) -> None:
        """Command ``force`` (N, >= 0; 0 lifts the pad) at time ``t`` (s)."""

    @abstractmethod
    def measured(self) -> ForceSample:
        """The latest measured contact force."""


@dataclass(frozen=True, slots=True)
class RobotState:
    """The tool's measured pose and velocity over the part.

    Attributes
    ----------
    position : tuple of float
        Tool (pad-centre) position ``(x, y)`` in the part frame, m.
    velocity : tuple of float
        Tool velocity ``(vx, vy)`` in the part frame, m/s.
    stamp : float
        When it was measured, s (of a state put together from several measurements, the
        oldest's).
    stamps : tuple of (str, float)
        The stamps of those measurements by name (a ROS robot's ``("twist", s)`` and
        ``("pose", s)``), s, for the controller to judge each on its own; empty for one.
    """

    position: tuple[float, float]
    velocity: tuple[float, float]
    stamp: float
    stamps: tuple[tuple[str, float], ...] = ()


class Robot(Device, ABC):
    """The arm that carries the force unit and the sander over the part."""

    kind = "robot"

    def _checked_velocity(self, velocity: tuple[float, float]) -> tuple[float, float]:
        """``velocity`` as floats, if the robot is open and both components are finite."""
        self._require_open()
        vx, vy = float(velocity[0]), float(velocity[1])
        if not (math.isfinite(vx) and math.isfinite(vy)):
            raise DeviceError(f"velocity command ({vx!r}, {vy!r}) m/s: finite numbers")
        return vx, vy

    @abstractmethod
    def command_velocity(self, velocity: tuple[float, float], t: float) -> None:
        """Command the tool velocity ``(vx, vy)`` (m/s, part frame) at time ``t`` (s)."""

    @abstractmethod
    def state(self) -> RobotState:
        """The latest measured state."""
