"""The real-time teleoperation controller: inputs in, one force command per tick.

Imports :mod:`teleosand.removal`, numpy and scikit-learn (for fitting only); nothing of the
hardware, the CLI or files from people. SI units throughout (m, s, N, rad).
"""

from .config import STATIONARY_METHODS, TRIGGER_SCALES, ControllerConfig, TriggerScale
from .controller import TeleopController, heading_between
from .detector import (
    MixtureTracker,
    MotionCueDetector,
    MotionCueTracker,
    StationaryDetector,
    StationaryFilter,
    fit_stationary_detector,
    load_default_detector,
)
from .operator import PROFILES, MotionCommand, OperatorProfile, StickMapping
from .signals import (
    AXIS_TOLERANCE,
    SAFE_REASONS,
    CommandReason,
    ControlInputs,
    ForceCommand,
    Mode,
    axis_reading,
)
from .surface import RemovalFit, RemovalTracker, SurfaceDemand, SurfaceTarget, fit_removal_factor

__all__ = [
    "AXIS_TOLERANCE",
    "PROFILES",
    "SAFE_REASONS",
    "STATIONARY_METHODS",
    "TRIGGER_SCALES",
    "CommandReason",
    "ControlInputs",
    "ControllerConfig",
    "ForceCommand",
    "MixtureTracker",
    "Mode",
    "MotionCommand",
    "MotionCueDetector",
    "MotionCueTracker",
    "OperatorProfile",
    "RemovalFit",
    "RemovalTracker",
    "StationaryDetector",
    "StationaryFilter",
    "StickMapping",
    "SurfaceDemand",
    "SurfaceTarget",
    "TeleopController",
    "TriggerScale",
    "axis_reading",
    "fit_removal_factor",
    "fit_stationary_detector",
    "heading_between",
    "load_default_detector",
]
