"""Parts: where the tool is on the part, and the surface's principal curvatures there.

A :class:`Part` answers ``curvature(x, y)`` over its extent in the part frame (SI units). The
analytic parts of the thesis live in :mod:`.analytic`; parts measured from scans are
:class:`teleosand.geometry.ScannedPart`. What remains to be sanded above the nominal surface
is an :class:`ExcessMap` (:mod:`.excess`); synthetic filler patches make one
(:mod:`.filler`).
"""

from .analytic import ConstantCurvaturePart, Curvature, FlatPart, Part, VariableCurvaturePart
from .excess import ExcessMap
from .filler import Cluster, Dome, Strip, filled_excess

__all__ = [
    "Cluster",
    "ConstantCurvaturePart",
    "Curvature",
    "Dome",
    "ExcessMap",
    "FlatPart",
    "Part",
    "Strip",
    "VariableCurvaturePart",
    "filled_excess",
]
