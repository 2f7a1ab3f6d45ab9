"""Devices of the robot PC behind small interfaces, and their simulations.

:mod:`.base` holds the abstract gamepad, force unit and robot; :mod:`.simulated` the simulated
ones; :mod:`.gamepad` the pygame (SDL) gamepad, imported on demand since it needs pygame. The
loop that drives them is :mod:`teleosand.teleop`. A device that fails raises
:class:`~teleosand.errors.DeviceError` (or :class:`~teleosand.errors.GamepadDisconnectedError`).
"""

from .base import (
    ForceSample,
    ForceUnit,
    Gamepad,
    GamepadState,
    Robot,
    RobotState,
)
from .simulated import IdealRobot, SimClock, SimForceUnit, SimRobot

__all__ = [
    "ForceSample",
    "ForceUnit",
    "Gamepad",
    "GamepadState",
    "IdealRobot",
    "Robot",
    "RobotState",
    "SimClock",
    "SimForceUnit",
    "SimRobot",
]
