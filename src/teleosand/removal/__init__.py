"""The physics core: contact model, abrasive-speed models and the force-for-depth law.

Pure numpy/scipy (with numba-compiled kernels); imports nothing else of teleosand. All
quantities are SI floats or arrays: m, s, N, Pa, rad.
"""

from ..errors import (
    CurvatureOrderError,
    InvalidParameterError,
    ModelValidityError,
    NonFiniteParameterError,
    ParameterOutOfRangeError,
    SolverError,
    TeleosandError,
)
from .contact import Contact, ContactCase, contact_for_force, contact_for_offset, pressure_field
from .law import BoundLaw, LawResult, WidthModel, depth_for_force, force_for_depth
from .overhang import (
    Edge,
    contact_at_edge,
    contact_for_force_at_edge,
    depth_for_force_at_edge,
    force_for_depth_at_edge,
    max_force_at_edge,
    overhang_share,
)
from .sander import Preston, Sander
from .speed import EllipticSpeed, OrbitSpeed, PadRotationSpeed, SpeedModel, mean_circle_speed
from .tool import (
    BeltMotion,
    OrbitalMotion,
    PadShape,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Tool,
    ToolKind,
)
from .tool_law import ToolLaw, tool_depth_for_force, tool_force_for_depth
from .validity import BeyondModel, max_force_within_model
from .wear import PaperHistory, TimeWear, VolumeWear, WearModel, efficiency, paper_history

__all__ = [
    "BeltMotion",
    "BeyondModel",
    "BoundLaw",
    "Contact",
    "ContactCase",
    "CurvatureOrderError",
    "Edge",
    "EllipticSpeed",
    "InvalidParameterError",
    "LawResult",
    "ModelValidityError",
    "NonFiniteParameterError",
    "OrbitSpeed",
    "OrbitalMotion",
    "PadRotationSpeed",
    "PadShape",
    "PaperHistory",
    "ParameterOutOfRangeError",
    "Preston",
    "RectangularPad",
    "RotaryMotion",
    "RoundPad",
    "Sander",
    "SolverError",
    "SpeedModel",
    "TeleosandError",
    "TimeWear",
    "Tool",
    "ToolKind",
    "ToolLaw",
    "VolumeWear",
    "WearModel",
    "WidthModel",
    "contact_at_edge",
    "contact_for_force",
    "contact_for_force_at_edge",
    "contact_for_offset",
    "depth_for_force",
    "depth_for_force_at_edge",
    "efficiency",
    "force_for_depth",
    "force_for_depth_at_edge",
    "max_force_at_edge",
    "max_force_within_model",
    "mean_circle_speed",
    "overhang_share",
    "paper_history",
    "pressure_field",
    "tool_depth_for_force",
    "tool_force_for_depth",
]
