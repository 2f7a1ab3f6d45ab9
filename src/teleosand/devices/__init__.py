"""Devices of the robot PC behind small interfaces, and their simulations.

:mod:`.base` holds the abstract gamepad, force unit and robot; :mod:`.simulated` the simulated
ones; :mod:`.gamepad` the pygame (SDL) gamepad, imported on demand since it needs pygame. The
loop that drives them is :mod:`teleosand.teleop`.
"""

from .base import (
    DeviceError,
    ForceSample,
    ForceUnit,
    Gamepad,
    GamepadDisconnectedError,
    GamepadState,
    Robot,
    RobotState,
)
from .simulated import IdealRobot, SimClock, SimForceUnit, SimRobot

__all__ = [
    "DeviceError",
    "ForceSample",
    "ForceUnit",
    "Gamepad",
    "GamepadDisconnectedError",
    "GamepadState",
    "IdealRobot",
    "Robot",
    "RobotState",
    "SimClock",
    "SimForceUnit",
    "SimRobot",
]
