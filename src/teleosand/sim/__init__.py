"""The removal simulator: where a strategy's forces remove material over a part.

Imports :mod:`teleosand.removal` only; SI units throughout (m, s, N, Pa, rad).
"""

from .actuation import Actuation
from .engine import Engine, SimulationResult, grid_axis, simulate
from .strategy import (
    Clipped,
    ConstantForce,
    ConstantRemovalRate,
    DepthControl,
    GivenForces,
    Strategy,
    ToolState,
)
from .trajectory import Recorded, Samples, Sinusoid, Trajectory, TrapezoidalMotion

__all__ = [
    "Actuation",
    "Clipped",
    "ConstantForce",
    "ConstantRemovalRate",
    "DepthControl",
    "Engine",
    "GivenForces",
    "Recorded",
    "Samples",
    "SimulationResult",
    "Sinusoid",
    "Strategy",
    "ToolState",
    "Trajectory",
    "TrapezoidalMotion",
    "grid_axis",
    "simulate",
]
