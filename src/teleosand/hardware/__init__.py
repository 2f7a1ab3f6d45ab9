"""Devices of the robot PC behind small interfaces, their simulations, and the loop.

:mod:`.base` holds the abstract gamepad, force unit and robot; :mod:`.sim` simulated ones;
:mod:`.gamepad` the pygame (SDL) gamepad, imported on demand since it needs pygame;
:mod:`.loop` the teleoperation loop; :mod:`.simulation` runs it all in simulated time.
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
from .loop import (
    GamepadOperator,
    LocalCurvature,
    OperatorInput,
    ScriptedOperator,
    StickMotion,
    TeleopLog,
    TeleopLoop,
)
from .sim import SimClock, SimForceUnit, SimRobot

__all__ = [
    "DeviceError",
    "ForceSample",
    "ForceUnit",
    "Gamepad",
    "GamepadDisconnectedError",
    "GamepadOperator",
    "GamepadState",
    "LocalCurvature",
    "OperatorInput",
    "Robot",
    "RobotState",
    "ScriptedOperator",
    "SimClock",
    "SimForceUnit",
    "SimRobot",
    "StickMotion",
    "TeleopLog",
    "TeleopLoop",
]
