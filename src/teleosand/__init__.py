"""teleosand: material-removal control for teleoperated robotic orbital sanding.

The removal law (thesis Devine 2022, ch. 3) is re-exported here::

    from teleosand import Sander, force_for_depth
"""

from .errors import InvalidParameterError
from .files.presets import Preset, load_preset, preset_names
from .removal import (
    ContactCase,
    EllipticSpeed,
    LawResult,
    OrbitSpeed,
    PadRotationSpeed,
    Preston,
    Sander,
    depth_for_force,
    force_for_depth,
)

__all__ = [
    "ContactCase",
    "EllipticSpeed",
    "InvalidParameterError",
    "LawResult",
    "OrbitSpeed",
    "PadRotationSpeed",
    "Preset",
    "Preston",
    "Sander",
    "depth_for_force",
    "force_for_depth",
    "load_preset",
    "preset_names",
]

__version__ = "0.1.0"
