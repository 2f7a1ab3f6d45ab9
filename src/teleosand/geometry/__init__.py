"""Part geometry from scans: principal curvatures and directions from point clouds and meshes.

Imports :mod:`teleosand.parts` (for the part interface) and the physics core only; numpy,
scipy, numba, and trimesh/pypcd4 for files (the ``scan`` extra). SI units throughout (m, 1/m,
rad).
"""

from ..errors import ScanError, ScanFormatError
from .curvature import (
    DEFAULT_RADIUS,
    CurvatureEstimate,
    CurvatureEstimates,
    MeshCurvature,
    PointCloudCurvature,
    curvature_at,
    mesh_curvature_at,
)
from .excess import excess_map, filled_scan, plot_excess_map
from .io import Mesh, check_scale, read_mesh, read_points, read_scan
from .scanned import DEFAULT_SPACING, CurvatureGrid, ScannedPart, curvature_grid

__all__ = [
    "DEFAULT_RADIUS",
    "DEFAULT_SPACING",
    "CurvatureEstimate",
    "CurvatureEstimates",
    "CurvatureGrid",
    "Mesh",
    "MeshCurvature",
    "PointCloudCurvature",
    "ScanError",
    "ScanFormatError",
    "ScannedPart",
    "check_scale",
    "curvature_at",
    "curvature_grid",
    "excess_map",
    "filled_scan",
    "mesh_curvature_at",
    "plot_excess_map",
    "read_mesh",
    "read_points",
    "read_scan",
]
