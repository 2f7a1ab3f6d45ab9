"""Principal curvatures and directions from points: local PCA, then a quadric fit.

At a query point the scan points within ``radius`` give a tangent plane by weighted principal
component analysis; in that frame a weighted least-squares fit of the height

    w = a u^2 + b u v + c v^2 + d u + e v + f

is refitted once over the plane tangent to the first fit, and its first and second
fundamental forms at the query's foot give the shape operator. Its eigenvalues are the
principal curvatures, reported with teleosand's sign convention: positive where the part
bulges towards the tool, which stands on the side of ``normal`` (the camera's side for a
point cloud, the side the vertex normals point to for a mesh). The thesis's eq. 3.17 measures
the part's height away from the pad, so ``k = -kappa`` for the normal curvature ``kappa`` of
the fitted height.

Weights are Epanechnikov's ``1 - r^2 / radius^2`` of the distance ``r`` from the query (zero
at the rim, so the estimate is continuous as the query moves). The fit is computed from the
neighbours' weighted moments in one compiled pass (see :mod:`._kernels`).

**Default radius, 60 mm.** ``scripts/curvature_study.py`` measured the errors against the
analytic values on synthetic scans (1 mm spacing, camera 0.5 m above, Gaussian range noise
along the ray of 0.5-2 mm at 0.5 m, growing with range squared) of a sphere, a cylinder, an
ellipsoid, a saddle and the variable-curvature part, whose radii of curvature are 0.5 m and
more. The noise's share of the error falls as ``radius^-3``, the fit's bias grows as
``radius^2``. At 60 mm the RMS errors of ``k1, k2`` are 0.013-0.016 1/m at 0.5 mm noise,
0.026-0.030 1/m at 1 mm, 0.053-0.063 1/m at 2 mm (about 1, 2 and 3.5 % of the thesis's
curvatures), the k1 direction within 1, 2 and 4 deg RMS; the bias alone is at most 0.012 1/m
RMS (the variable part, whose curvature the neighbourhood averages). 40 mm lets 3.8 times
more noise through (5-7.5 % at 1 mm); 80 mm halves the noise again but nearly doubles the
bias and needs 80 mm of scan around every point asked. For a camera noisier than 1 mm at the
part's range, pass ``radius=0.08``.

**One sheet, no outliers.** A ball around a point of a thin or closed part also holds its far
side, and real scans hold stray returns. A mesh's neighbours are only those whose normals
face as the query's nearest vertex faces (within 60 deg), so the far side of a slab never
enters its top's fit. In a cloud, which has no normals, two sheets one behind the other near
the query's axis are told apart by the gap between their residuals, and the sheet on the
viewpoint's side is kept. Then points further from the fit than ``outlier_cut`` (5) robust
standard deviations (1.4826 times the median absolute residual) and than
``min_outlier_distance`` (1 mm) are dropped and the fit is repeated; ``excluded`` says how many
points went. Gaussian noise puts 6e-7 of its points beyond five standard deviations, so a
clean or merely noisy scan is fitted as before; stray returns 5-20 mm off a scan with 0.5 mm
of noise, 1 % of it, gave errors of 0.05-0.09 1/m and 3.5 deg when kept, 0.03 1/m and 2 deg
dropped (``tests/geometry/test_outliers.py``).

**Quality.** Every estimate carries its neighbour count, the weighted RMS residual, standard
errors of ``k1`` and ``k2`` from the fit's covariance, and ``ok``; an estimate that fails a
check (too few neighbours, neighbours along a line, an ill-conditioned fit, a query at the
edge of the scan, a large residual, an uncertain curvature, no telling which side is the
tool's) has ``ok = False``, a ``reason``, and NaN curvatures, so it cannot be used by mistake.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..checks import at_least
from ..errors import ScanError
from . import _kernels as kn

__all__ = [
    "DEFAULT_RADIUS",
    "MIN_NEIGHBOURS",
    "CurvatureEstimate",
    "CurvatureEstimates",
    "MeshCurvature",
    "MeshLike",
    "PointCloudCurvature",
    "curvature_at",
    "mesh_curvature_at",
]

Array = NDArray[np.float64]

#: Default neighbourhood radius, m (chosen by ``scripts/curvature_study.py``; see the module).
DEFAULT_RADIUS = 0.06

#: Estimates from fewer neighbours than this are rejected: six unknowns need a margin.
MIN_NEIGHBOURS = 15

# numba's fallback threading layer (workqueue) aborts on concurrent parallel launches from
# several Python threads; one build at a time costs nothing where the layer is OpenMP or TBB.
_PARALLEL = threading.Lock()

_REASONS = {
    kn.TOO_FEW: "too few neighbours within the radius",
    kn.NOT_A_SURFACE: "the neighbours lie along a line (or a thin strip): no surface to fit",
    kn.ILL_CONDITIONED: "the quadric fit is ill-conditioned",
    kn.NON_FINITE: "the quadric fit gave non-finite coefficients",
    kn.RESIDUAL: "the fit residual exceeds max_residual: not a smooth surface here",
    kn.OFF_CENTRE: "the query is at the edge of the scan: its neighbours lie to one side",
    kn.UNCERTAIN: "the curvature's standard error exceeds max_curvature_std",
    kn.SIDE: "cannot tell the tool's side: the view is edge-on or the normals disagree",
}


@dataclass(frozen=True, slots=True)
class CurvatureEstimate:
    """Principal curvatures and directions estimated at one point.

    Attributes
    ----------
    k1, k2 : float
        Principal curvatures, 1/m, ``k1 >= k2``, positive where convex towards ``normal``.
    k1_direction, k2_direction : ndarray
        Unit tangent vectors (3,) of the principal directions (each defined up to sign).
    normal : ndarray
        Unit surface normal (3,), on the tool's side.
    point : ndarray
        The fitted surface point under the query (3,), m.
    residual : float
        Weighted RMS distance of the neighbours from the fitted quadric, m.
    k1_std, k2_std : float
        Standard errors of ``k1`` and ``k2`` from the fit's covariance, 1/m.
    neighbours : int
        Number of points in the fit.
    offset : float
        Distance of the neighbours' weighted centroid from the query along the tangent
        plane, as a fraction of the radius (about 0 inside a scan, 0.3 or more at its edge).
    ok : bool
        Whether the estimate passed the quality checks; if not, ``reason`` says why and the
        curvatures and directions are NaN.
    reason : str
        Empty when ``ok``.
    excluded : int
        Points within the radius left out of the fit as outliers or as the far sheet of a
        thin part (see the module notes); ``neighbours`` counts those that were used.
    """

    k1: float
    k2: float
    k1_direction: Array
    k2_direction: Array
    normal: Array
    point: Array
    residual: float
    k1_std: float
    k2_std: float
    neighbours: int
    offset: float
    ok: bool
    reason: str = ""
    excluded: int = 0


@dataclass(frozen=True, slots=True)
class CurvatureEstimates:
    """Estimates at many points: the fields of :class:`CurvatureEstimate` as arrays.

    ``k1`` etc. have shape (n,), the vectors (n, 3); ``status`` holds the code of the first
    failed check (0 where ``ok``); :meth:`reason` turns it into words.
    """

    k1: Array
    k2: Array
    k1_direction: Array
    k2_direction: Array
    normal: Array
    point: Array
    residual: Array
    k1_std: Array
    k2_std: Array
    neighbours: NDArray[np.int64]
    offset: Array
    status: NDArray[np.int64]
    excluded: NDArray[np.int64] | None = None

    @property
    def ok(self) -> NDArray[np.bool_]:
        return np.asarray(self.status == kn.OK)

    def reason(self, i: int) -> str:
        """Why estimate ``i`` was rejected ("" if it was not)."""
        return _REASONS.get(int(self.status[i]), "")

    def __len__(self) -> int:
        return int(self.k1.size)

    def __getitem__(self, i: int) -> CurvatureEstimate:
        return _estimate(
            np.concatenate(
                [
                    [self.k1[i], self.k2[i]],
                    self.k1_direction[i],
                    self.k2_direction[i],
                    self.normal[i],
                    self.point[i],
                    [self.residual[i], self.k1_std[i], self.k2_std[i], self.offset[i]],
                    [self.status[i], self.neighbours[i]],
                    [0 if self.excluded is None else self.excluded[i]],
                ]
            )
        )


def _estimate(row: Array) -> CurvatureEstimate:
    status = int(row[kn.R_STATUS])
    ok = status == kn.OK
    nan3 = np.full(3, np.nan)

    def vec(k: int) -> Array:
        return row[k : k + 3].copy() if ok else nan3.copy()

    return CurvatureEstimate(
        k1=float(row[kn.R_K1]) if ok else math.nan,
        k2=float(row[kn.R_K2]) if ok else math.nan,
        k1_direction=vec(kn.R_D1),
        k2_direction=vec(kn.R_D2),
        normal=row[kn.R_NORMAL : kn.R_NORMAL + 3].copy(),
        point=row[kn.R_POINT : kn.R_POINT + 3].copy(),
        residual=float(row[kn.R_RESIDUAL]),
        k1_std=float(row[kn.R_K1_STD]),
        k2_std=float(row[kn.R_K2_STD]),
        neighbours=int(row[kn.R_COUNT]),
        offset=float(row[kn.R_OFFSET]),
        ok=ok,
        reason=_REASONS.get(status, ""),
        excluded=int(row[kn.R_EXCLUDED]),
    )


def _estimates(rows: Array) -> CurvatureEstimates:
    status = rows[:, kn.R_STATUS].astype(np.int64)
    bad = status != kn.OK
    masked = rows.copy()
    for k in (kn.R_K1, kn.R_K2, *range(kn.R_D1, kn.R_D2 + 3)):
        masked[bad, k] = np.nan
    return CurvatureEstimates(
        k1=masked[:, kn.R_K1],
        k2=masked[:, kn.R_K2],
        k1_direction=masked[:, kn.R_D1 : kn.R_D1 + 3],
        k2_direction=masked[:, kn.R_D2 : kn.R_D2 + 3],
        normal=masked[:, kn.R_NORMAL : kn.R_NORMAL + 3],
        point=masked[:, kn.R_POINT : kn.R_POINT + 3],
        residual=masked[:, kn.R_RESIDUAL],
        k1_std=masked[:, kn.R_K1_STD],
        k2_std=masked[:, kn.R_K2_STD],
        neighbours=rows[:, kn.R_COUNT].astype(np.int64),
        offset=masked[:, kn.R_OFFSET],
        status=status,
        excluded=rows[:, kn.R_EXCLUDED].astype(np.int64),
    )


def _check_points(points: Any, name: str = "points") -> Array:
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ScanError(name, type(points).__name__, "an (N, 3) array of x, y, z in m") from err
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ScanError(name, f"an array of shape {pts.shape}", "an (N, 3) array of x, y, z in m")
    if pts.shape[0] == 0:
        raise ScanError(name, "an empty cloud", "at least one point")
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        raise ScanError(
            name,
            f"{int(bad.sum())} non-finite points (first at index {int(np.argmax(bad))})",
            "finite coordinates; drop invalid returns first (read_points(..., drop_invalid=True))",
        )
    return np.ascontiguousarray(pts)


def _vector3(name: str, value: Any) -> Array:
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScanError(name, value, "three finite coordinates in m") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ScanError(name, np.asarray(value).tolist(), "three finite coordinates in m")
    return v


class PointCloudCurvature:
    """Curvature estimator over one point cloud, with its neighbour index built once.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Scan points, m, finite.
    radius : float
        Neighbourhood radius, m (default 60 mm, see the module notes).
    viewpoint : array_like, shape (3,)
        A point on the tool's side of the surface, m (the camera); normals point towards it.
        The default, 1 km up the z axis, suits a part seen from above.
    min_neighbours : int
        Fewer neighbours than this reject the estimate (at least 6).
    max_residual : float
        Fits whose weighted RMS residual exceeds this, m, are rejected as not a smooth
        surface (default 10 mm: only gross failures; noise of 2 mm gives about 2 mm).
    max_curvature_std : float
        Estimates whose ``k1_std`` or ``k2_std`` exceeds this, 1/m, are rejected (default:
        no limit; set it to what the caller can tolerate).
    outlier_cut : float
        Points further from the fit than this many robust standard deviations of the
        residuals (1.4826 times their median absolute value) are dropped and the fit is
        repeated (default 5; ``math.inf`` keeps every point).
    min_outlier_distance : float
        No point within this distance of the fit, m, is an outlier, and two sheets closer
        than this are one (default 1 mm).
    max_offset : float
        Estimates whose neighbours' centroid lies further than this fraction of the radius
        from the query, along the surface, are rejected as extrapolated past the scan's edge
        (default 0.4: a query on a straight edge of the scan has 0.34, 0.1 radius beyond it
        0.40, at a square corner 0.48).
    min_spread : float
        Smallest ratio of the neighbours' second to first in-plane variance (default 0.01);
        below it the neighbours lie along a line and the fit is rejected.
    normals : array_like, shape (N, 3), optional
        Outward normals at the points (a mesh's vertex normals): they, not ``viewpoint``,
        then tell the tool's side.
    weights : array_like, shape (N,), optional
        Non-negative weights of the points (a mesh's vertex areas), multiplying the radial
        weight.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> xy = rng.uniform(-0.05, 0.05, (4000, 2))
    >>> z = -(1.0 * xy[:, 0] ** 2 + 3.0 * xy[:, 1] ** 2) / 2   # convex, k = 3 along y
    >>> est = PointCloudCurvature(np.column_stack([xy, z]), radius=0.03)
    >>> e = est.at((0.0, 0.0, 0.0))
    >>> round(e.k1, 6), round(e.k2, 6), e.ok
    (3.0, 1.0, True)
    >>> np.round(np.abs(e.k1_direction), 6).tolist()
    [0.0, 1.0, 0.0]
    >>> far = est.at((1.0, 0.0, 0.0))
    >>> far.ok, far.reason
    (False, 'too few neighbours within the radius')
    """

    def __init__(
        self,
        points: Any,
        radius: float = DEFAULT_RADIUS,
        *,
        viewpoint: Any = (0.0, 0.0, 1.0e3),
        min_neighbours: int = MIN_NEIGHBOURS,
        max_residual: float = 0.01,
        max_curvature_std: float = math.inf,
        max_offset: float = 0.4,
        min_spread: float = 0.01,
        normals: Any = None,
        weights: Any = None,
        outlier_cut: float = 5.0,
        min_outlier_distance: float = 1e-3,
    ) -> None:
        pts = _check_points(points)
        self.radius = at_least("radius", radius, "m", strict=True, error=ScanError)
        self.viewpoint = _vector3("viewpoint", viewpoint)
        self.min_neighbours = max(int(min_neighbours), 6)
        self.max_residual = at_least(
            "max_residual", max_residual, "m", strict=True, error=ScanError
        )
        self.max_curvature_std = at_least(
            "max_curvature_std",
            max_curvature_std,
            "1/m",
            infinite=True,
            strict=True,
            error=ScanError,
        )
        self.max_offset = at_least(
            "max_offset", max_offset, "(fraction of the radius)", strict=True, error=ScanError
        )
        self.min_spread = at_least(
            "min_spread", min_spread, "(a variance ratio)", strict=True, error=ScanError
        )
        self.outlier_cut = at_least(
            "outlier_cut", outlier_cut, "(robust standard deviations)", infinite=True,
            strict=True, error=ScanError,
        )  # fmt: skip
        self.min_outlier_distance = at_least(
            "min_outlier_distance", min_outlier_distance, "m", strict=True, error=ScanError
        )
        n = pts.shape[0]
        nrm = np.zeros((0, 3))
        if normals is not None:
            nrm = _check_points(normals, "normals")
            if nrm.shape[0] != n:
                raise ScanError("normals", f"{nrm.shape[0]} normals", f"one per point ({n})")
        mass = np.ones(n)
        if weights is not None:
            mass = np.asarray(weights, dtype=np.float64)
            if mass.shape != (n,) or not np.all(np.isfinite(mass)) or np.any(mass < 0.0):
                raise ScanError("weights", f"shape {mass.shape}", f"{n} finite weights >= 0")
        self.points = pts
        self.normals: Array | None = nrm if nrm.shape[0] else None
        self._flat_tree: Any = None
        self._flat_z: Array = np.empty(0)
        self._limits = np.empty(kn.N_LIMITS)
        self._limits[kn.L_COUNT] = self.min_neighbours
        self._limits[kn.L_SPREAD] = self.min_spread
        # Normal equations in radius units: a healthy patch is below 1e4.
        self._limits[kn.L_CONDITION] = 1e10
        self._limits[kn.L_OFFSET] = self.max_offset
        self._limits[kn.L_RESIDUAL] = self.max_residual
        self._limits[kn.L_STD] = self.max_curvature_std
        # |cos| between normal and the tool's side: beyond 84 deg is edge-on.
        self._limits[kn.L_SIDE] = 0.1
        self._limits[kn.L_OUTLIER_CUT] = self.outlier_cut
        self._limits[kn.L_OUTLIER_FLOOR] = self.min_outlier_distance
        self._index(pts, mass, nrm)

    def _index(self, pts: Array, mass: Array, normals: Array) -> None:
        """Sort the points into square cells of the x-y plane (see :mod:`._kernels`)."""
        n = pts.shape[0]
        lo = pts[:, :2].min(axis=0)
        span = pts[:, :2].max(axis=0) - lo
        # Quarter-radius cells: a query's columns then cover little more than its disk.
        cell = self.radius / 4.0
        while math.prod(int(s // cell) + 1 for s in span) > max(4 * n, 4096):
            cell *= 2.0  # a sparse cloud over a wide area: bound the index's memory
        nx, ny = (int(s // cell) + 1 for s in span)
        ix = np.minimum(((pts[:, 0] - lo[0]) // cell).astype(np.int64), nx - 1)
        iy = np.minimum(((pts[:, 1] - lo[1]) // cell).astype(np.int64), ny - 1)
        key = ix * ny + iy
        order = np.argsort(key, kind="stable")
        counts = np.bincount(key, minlength=nx * ny)
        self._start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        sorted_pts = pts[order]
        self._px = np.ascontiguousarray(sorted_pts[:, 0])
        self._py = np.ascontiguousarray(sorted_pts[:, 1])
        self._pz = np.ascontiguousarray(sorted_pts[:, 2])
        self._mass = np.ascontiguousarray(mass[order])
        self._normals = np.ascontiguousarray(normals[order] if normals.shape[0] else normals)
        self._grid = np.array([lo[0], lo[1], cell])
        self._shape = np.array([nx, ny], dtype=np.int64)

    def heights(self, xy: Any) -> Array:
        """The height of the scan's sheet that faces the tool (up the z axis) above each point
        ``xy`` (n, 2), m: a place on the scan to ask for a curvature.

        Of the 16 points nearest in x-y (a mesh's: those facing up), the front group is kept
        when a gap wider than ``min_outlier_distance`` and than the group's own spread parts
        it, with a quarter of them or more, from those below (the far side of a thin or
        closed part); the height is the median z of that group, or of all 16.
        """
        from scipy.spatial import cKDTree

        q = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if not np.all(np.isfinite(q)):
            raise ScanError("xy", "non-finite", "finite x, y in m")
        if self._flat_tree is None:
            up = np.ones(self.points.shape[0], dtype=bool)
            if self.normals is not None and np.any(self.normals[:, 2] > 0.0):
                up = self.normals[:, 2] > 0.0
            self._flat_z = self.points[up, 2]
            self._flat_tree = cKDTree(self.points[up, :2])
        k = min(16, self._flat_z.size)
        _, near = self._flat_tree.query(q, k=k)
        z = -np.sort(-self._flat_z[np.asarray(near).reshape(q.shape[0], k)], axis=1)
        # Row i, split j: the front group is z[i, :j + 1], the gap below it z[i, j] - z[i, j + 1].
        gap = z[:, :-1] - z[:, 1:]
        spread = z[:, :1] - z[:, :-1]
        least = max(k // 4, 1)
        split = (gap > np.maximum(spread, self.min_outlier_distance)) & (
            np.arange(k - 1) >= least - 1
        )
        j = np.where(split.any(axis=1), np.argmax(split, axis=1), k - 1)
        front = np.where(np.arange(k) <= j[:, None], z, np.nan)
        return np.asarray(np.nanmedian(front, axis=1))

    def _rows(self, queries: Array, parallel: bool) -> Array:
        out = np.empty((queries.shape[0], kn.N_RESULT))
        args = (
            self._px, self._py, self._pz, self._mass, self._normals, self._start, self._grid,
            self._shape, queries, self.radius, self.viewpoint, self._limits, out,
        )  # fmt: skip
        if parallel and queries.shape[0] > 1:
            with _PARALLEL:
                kn.fit_parallel(*args)
        else:
            kn.fit_serial(*args)
        return out

    def at(self, query: Any) -> CurvatureEstimate:
        """The estimate at ``query`` (3,), m: a point on or near the surface, not
        necessarily a scan point."""
        q = _vector3("query", query)
        return _estimate(self._rows(q[None, :], parallel=False)[0])

    def at_many(self, queries: Any, *, parallel: bool = True) -> CurvatureEstimates:
        """Estimates at every row of ``queries`` (n, 3), m, shared among numba's threads."""
        q = _check_points(queries, "queries")
        return _estimates(self._rows(q, parallel=parallel))


class MeshLike(Protocol):
    """A triangle mesh: :class:`~teleosand.geometry.Mesh` or a ``trimesh.Trimesh``."""

    @property
    def vertices(self) -> Any: ...

    @property
    def faces(self) -> Any: ...


def _mesh_arrays(mesh: MeshLike) -> tuple[Array, Array, Array]:
    """Vertices, area-weighted unit vertex normals and vertex areas (a third of each face's)."""
    v = _check_points(getattr(mesh, "vertices", None), "mesh.vertices")
    try:
        f = np.asarray(mesh.faces, dtype=np.int64)
    except (TypeError, ValueError, AttributeError) as err:
        raise ScanError("mesh.faces", "unreadable", "an (M, 3) array of vertex indices") from err
    if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] == 0:
        raise ScanError("mesh.faces", f"an array of shape {f.shape}", "(M, 3) triangles, M > 0")
    if f.min() < 0 or f.max() >= v.shape[0]:
        raise ScanError("mesh.faces", "indices out of range", f"indices in 0..{v.shape[0] - 1}")
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    normals = np.zeros_like(v)
    area = np.zeros(v.shape[0])
    face_area = 0.5 * np.linalg.norm(cross, axis=1)
    for corner in range(3):
        np.add.at(normals, f[:, corner], cross)
        np.add.at(area, f[:, corner], face_area / 3.0)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    unit = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    return v, unit, area


class MeshCurvature(PointCloudCurvature):
    """Curvature estimator over a triangle mesh's vertices.

    The same fit as :class:`PointCloudCurvature`, with each vertex weighted by its area (a
    third of its faces'), so that a fine tessellation in one place does not pull the fit
    there, and the tool's side taken from the vertex normals (as the faces are wound, so
    outward on a closed mesh: convex is positive).

    Parameters
    ----------
    mesh : Mesh or trimesh.Trimesh
        Vertices (N, 3) in m and faces (M, 3).
    radius : float
        Neighbourhood radius, m.
    **options
        The quality thresholds of :class:`PointCloudCurvature`.

    Examples
    --------
    >>> import trimesh
    >>> ball = trimesh.creation.icosphere(subdivisions=5, radius=0.5)
    >>> e = MeshCurvature(ball, radius=0.05).at((0.0, 0.0, 0.5))
    >>> round(e.k1, 2), round(e.k2, 2), (np.round(e.normal, 3) + 0.0).tolist()
    (2.0, 2.0, [0.0, 0.0, 1.0])
    """

    def __init__(self, mesh: MeshLike, radius: float = DEFAULT_RADIUS, **options: Any) -> None:
        vertices, normals, area = _mesh_arrays(mesh)
        super().__init__(vertices, radius, normals=normals, weights=area, **options)


def curvature_at(
    points: Any, query: Any, radius: float = DEFAULT_RADIUS, **options: Any
) -> CurvatureEstimate:
    """Principal curvatures and directions of a point cloud at ``query``.

    A convenience for one query; build a :class:`PointCloudCurvature` to ask many.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Scan points, m.
    query : array_like, shape (3,)
        Where to estimate, m: on or near the surface.
    radius : float
        Neighbourhood radius, m.
    **options
        ``viewpoint`` and the quality thresholds of :class:`PointCloudCurvature`.

    Examples
    --------
    >>> x, y = np.meshgrid(np.linspace(-0.1, 0.1, 201), np.linspace(-0.1, 0.1, 201))
    >>> z = np.sqrt(0.5**2 - x**2 - y**2) - 0.5      # the top of a 0.5 m sphere
    >>> e = curvature_at(np.column_stack([x.ravel(), y.ravel(), z.ravel()]), (0, 0, 0))
    >>> round(e.k1, 3), round(e.k2, 3), e.neighbours   # 0.3 % above 1 / 0.5 m: the quartic
    (2.006, 2.006, 11245)
    """
    return PointCloudCurvature(points, radius, **options).at(query)


def mesh_curvature_at(
    mesh: MeshLike, query: Any, radius: float = DEFAULT_RADIUS, **options: Any
) -> CurvatureEstimate:
    """Principal curvatures and directions of a triangle mesh at ``query`` (see
    :class:`MeshCurvature`)."""
    return MeshCurvature(mesh, radius, **options).at(query)
