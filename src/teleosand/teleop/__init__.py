"""The closed loop of the robot PC, written once: operator, robot and part in; force out.

:mod:`.loop` is one tick (read, decide, command) and its log; :mod:`.operators` the sources of
the operator's stick, trigger and mode; :mod:`.plants` the simulated hardware; :mod:`.run` a
run in simulated time and the material it removes; :mod:`.station` the virtual sanding station
(the loop with an ideal plant, stepped one frame at a time); :mod:`.warmup` compiles the
kernels a loop runs before it runs; :mod:`.plots` its figures. The CLI,
the ROS nodes and the virtual environment all run this loop.
"""

from .loop import CurvatureSource, Frame, LocalCurvature, TeleopLog, TeleopLoop
from .operators import (
    DeviceInput,
    FedOperator,
    GamepadOperator,
    Motion,
    OperatorInput,
    OperatorSource,
    ScriptedOperator,
    StickMotion,
    sinusoid_motion,
    stroke_script,
)
from .plants import PLANTS, Plant, PlantDevices
from .run import TeleopRun, part_curvature, removal_map, run_teleop_sim

__all__ = [
    "PLANTS",
    "CurvatureSource",
    "DeviceInput",
    "FedOperator",
    "Frame",
    "GamepadOperator",
    "LocalCurvature",
    "Motion",
    "OperatorInput",
    "OperatorSource",
    "Plant",
    "PlantDevices",
    "ScriptedOperator",
    "StickMotion",
    "TeleopLog",
    "TeleopLoop",
    "TeleopRun",
    "part_curvature",
    "removal_map",
    "run_teleop_sim",
    "sinusoid_motion",
    "stroke_script",
]
