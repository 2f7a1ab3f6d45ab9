"""A part model built from a scan: curvature cached on a grid, interpolated at runtime.

The scan is taken in part coordinates: x along the part's length, y across it, z towards the
tool (the sander stands above the part, as on the thesis's table), the part centred on the
origin of x and y. Building estimates the principal curvatures at every node of a grid over
the part once, in compiled code shared among the cores; at runtime a query interpolates the
cached grid bilinearly, about a microsecond for a scalar query, so the simulator and the
controller can ask at every step.

What is interpolated is the curvature tensor in the part's x-y plane,
``K = k1 e1 e1^T + k2 e2 e2^T``, not the curvatures and the angle: its components are smooth
even where ``k1 = k2`` and the principal directions are undefined (a sphere, or a part whose
principal curvatures cross), and its eigenvalues at a node are that node's ``k1`` and ``k2``.
A direction and its opposite are the same axis, which the tensor respects by construction.

**Default grid spacing, 5 mm.** The estimates are fits over a 60 mm neighbourhood, so they
vary on that scale; on the variable-curvature part (the steepest change of the thesis's
parts, 0.885 to 2 1/m over 250 mm, ``k'' <= 88 1/m^3``) bilinear interpolation at 5 mm adds
at most ``h^2 k'' / 8 = 3e-4`` 1/m, 2 % of the estimate's own error at 0.5 mm depth noise.
A 300 x 300 mm scan at 1 mm spacing then builds in about 0.2 s on two cores
(``benchmarks/bench_geometry.py``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..checks import at_least
from ..errors import ScanError
from ..parts import Curvature, Part
from . import _kernels as kn
from .curvature import (
    _REASONS,
    DEFAULT_RADIUS,
    CurvatureEstimate,
    PointCloudCurvature,
    _mesh_arrays,
)
from .io import _UNITS, Mesh, check_scale, read_scan

__all__ = ["DEFAULT_SPACING", "CurvatureGrid", "ScannedPart", "curvature_grid"]

Array = NDArray[np.float64]

#: Default spacing of the cached grid, m (see the module notes).
DEFAULT_SPACING = 0.005

#: Status of a node whose surface is too steep for a part model in x-y coordinates.
STEEP = 9
#: Status of a node whose fit is much rougher than the scan's typical fit.
ROUGH = 10
_GRID_REASONS = {
    **_REASONS,
    STEEP: "the surface is steeper than 60 deg to the part's x-y plane",
    ROUGH: "the fit residual is far above the scan's median: an edge, a step or an object",
}
_ROUGH_FLOOR = 1e-4  # m: residuals below this are fine whatever the median (noise-free scans)
_MIN_NORMAL_Z = 0.5  # cos 60 deg: beyond, lengths in x-y are no longer lengths on the part


@dataclass(frozen=True, slots=True)
class CurvatureGrid:
    """Curvature estimates on a regular grid (rows along y, columns along x).

    Attributes
    ----------
    x, y : ndarray
        Node coordinates, m, (nx,) and (ny,), evenly spaced.
    k1, k2 : ndarray
        Principal curvatures at the nodes, 1/m, (ny, nx); NaN where rejected.
    k2_angle : ndarray
        Angle of the k2 direction's projection on the x-y plane from the x axis, rad, in
        (-pi/2, pi/2].
    kxx, kxy, kyy : ndarray
        The curvature tensor in the x-y plane, 1/m (what is interpolated).
    z : ndarray
        Height of the fitted surface at the nodes, m.
    residual, k1_std, k2_std : ndarray
        Quality figures of the fits (m, 1/m, 1/m).
    neighbours, status : ndarray
        Neighbour counts and the codes of the first failed check (0 = ok).
    """

    x: Array
    y: Array
    k1: Array
    k2: Array
    k2_angle: Array
    kxx: Array
    kxy: Array
    kyy: Array
    z: Array
    residual: Array
    k1_std: Array
    k2_std: Array
    neighbours: NDArray[np.int64]
    status: NDArray[np.int64]

    @property
    def ok(self) -> NDArray[np.bool_]:
        """Nodes whose estimate passed every check."""
        return np.asarray(self.status == kn.OK)

    def rejections(self) -> dict[str, int]:
        """How many nodes were rejected, by reason."""
        codes, counts = np.unique(self.status[self.status != kn.OK], return_counts=True)
        return {_GRID_REASONS[int(c)]: int(n) for c, n in zip(codes, counts, strict=True)}


def curvature_grid(
    estimator: PointCloudCurvature,
    x: Any,
    y: Any,
    *,
    rough_ratio: float = 3.0,
    parallel: bool = True,
    progress: bool = False,
) -> CurvatureGrid:
    """Estimates of ``estimator`` at the nodes of the grid ``x`` (nx,) by ``y`` (ny,), m.

    Each node is placed on the scan's sheet that faces the tool, up the z axis (see
    :meth:`PointCloudCurvature.heights`), and fitted there. Besides the estimator's own
    checks, a node is rejected if its surface is steeper than 60 deg to the x-y plane, or if
    its residual exceeds ``rough_ratio`` times the median residual of the grid (and 0.1 mm):
    a quadric fitted across an edge or a step of the part leaves a residual comparable to the
    noise of a single scan, so the absolute limit cannot see it, but it stands out against
    the rest of the same scan. ``progress`` draws a tqdm bar on stderr.
    """
    xa, ya = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    X, Y = np.meshgrid(xa, ya)
    xy = np.column_stack([X.ravel(), Y.ravel()])
    nodes = np.column_stack([xy, estimator.heights(xy)])
    rows = np.empty((nodes.shape[0], kn.N_RESULT))
    chunks: Iterator[int] | Any = range(0, nodes.shape[0], 4096)
    if progress:
        from tqdm import tqdm

        chunks = tqdm(chunks, desc="curvature grid", unit="chunk", leave=False)
    for s in chunks:
        rows[s : s + 4096] = estimator._rows(nodes[s : s + 4096], parallel=parallel)
    status = rows[:, kn.R_STATUS].astype(np.int64)
    status[(status == kn.OK) & (rows[:, kn.R_NORMAL + 2] < _MIN_NORMAL_Z)] = STEEP
    residual = rows[:, kn.R_RESIDUAL]
    if np.any(status == kn.OK):
        typical = float(np.median(residual[status == kn.OK]))
        limit = max(rough_ratio * typical, _ROUGH_FLOOR)
        status[(status == kn.OK) & (residual > limit)] = ROUGH
    bad = status != kn.OK
    k1, k2 = rows[:, kn.R_K1].copy(), rows[:, kn.R_K2].copy()
    d2 = rows[:, kn.R_D2 : kn.R_D2 + 2]
    angle = np.arctan2(d2[:, 1], d2[:, 0])
    angle = np.where(angle > 0.5 * math.pi, angle - math.pi, angle)
    angle = np.where(angle <= -0.5 * math.pi, angle + math.pi, angle)
    c, s_ = np.cos(angle), np.sin(angle)
    kxx = k1 * s_ * s_ + k2 * c * c
    kyy = k1 * c * c + k2 * s_ * s_
    kxy = (k2 - k1) * s_ * c
    for field in (k1, k2, angle, kxx, kyy, kxy):
        field[bad] = np.nan
    shape = (ya.size, xa.size)

    def grid(v: Array) -> Array:
        return np.ascontiguousarray(v.reshape(shape))

    return CurvatureGrid(
        x=xa,
        y=ya,
        k1=grid(k1),
        k2=grid(k2),
        k2_angle=grid(angle),
        kxx=grid(kxx),
        kxy=grid(kxy),
        kyy=grid(kyy),
        z=grid(np.where(bad, nodes[:, 2], rows[:, kn.R_POINT + 2])),
        residual=grid(rows[:, kn.R_RESIDUAL]),
        k1_std=grid(rows[:, kn.R_K1_STD]),
        k2_std=grid(rows[:, kn.R_K2_STD]),
        neighbours=rows[:, kn.R_COUNT].astype(np.int64).reshape(shape),
        status=status.reshape(shape),
    )


def _principal(kxx: Any, kxy: Any, kyy: Any) -> tuple[Array, Array, Array]:
    """k1, k2 and the unit k2 direction (..., 2) of symmetric 2x2 tensors."""
    mean = 0.5 * (kxx + kyy)
    r = np.hypot(0.5 * (kxx - kyy), kxy)
    phi = 0.5 * np.arctan2(2.0 * kxy, kxx - kyy)  # the k1 direction's angle
    k2_dir = np.stack([0.0 - np.sin(phi), np.cos(phi)], axis=-1)  # 0.0 - ...: no -0.0
    return np.asarray(mean + r), np.asarray(mean - r), k2_dir


class ScannedPart(Part):
    """A :class:`~teleosand.parts.Part` whose curvature comes from scanned points.

    Usable wherever the simulator and the controller take a part model. ``curvature``
    raises :class:`~teleosand.geometry.ScanError` at positions off the part or where the
    scan gave no trustworthy estimate (see ``grid.ok`` and ``grid.rejections()``): a part
    model never answers with a curvature it does not have.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Scan in part coordinates, m (see the module notes). It should cover the part and
        about one ``radius`` around it, or the estimates along the part's rim are fitted
        to one side and rejected.
    length, width : float
        Size of the part, m, centred on the origin of the scan's x and y.
    radius : float
        Neighbourhood radius of the curvature fit, m (default 60 mm).
    spacing : float
        Largest spacing of the cached grid, m (default 5 mm; see the module notes).
    rough_ratio : float
        Nodes whose fit residual exceeds this multiple of the grid's median are rejected
        (see :func:`curvature_grid`).
    parallel : bool
        Build the grid on all of numba's threads.
    progress : bool
        Show a progress bar while the grid is built.
    **fit_options
        ``viewpoint`` and the quality thresholds of
        :class:`~teleosand.geometry.PointCloudCurvature`.

    Examples
    --------
    >>> from teleosand.geometry.synthetic import DepthCamera, Quadric
    >>> cloud = DepthCamera(sigma=0.0, spacing=2e-3).scan(
    ...     Quadric(2.0, 1.33), 0.2, 0.1, rng=np.random.default_rng(0))
    >>> part = ScannedPart(cloud, 0.25, 0.06, radius=0.04, spacing=0.01)
    >>> c = part.curvature(0.0, 0.0)
    >>> round(float(c.k1), 3), round(float(c.k2), 3), (c.k2_direction.round(4) + 0.0).tolist()
    (2.0, 1.33, [0.0, 1.0])
    """

    def __init__(
        self,
        points: Any,
        length: float,
        width: float,
        *,
        radius: float = DEFAULT_RADIUS,
        spacing: float = DEFAULT_SPACING,
        rough_ratio: float = 3.0,
        parallel: bool = True,
        progress: bool = False,
        **fit_options: Any,
    ) -> None:
        self.length = at_least("length", length, "m", strict=True, error=ScanError)
        self.width = at_least("width", width, "m", strict=True, error=ScanError)
        self.spacing = at_least("spacing", spacing, "m", strict=True, error=ScanError)
        self.estimator = PointCloudCurvature(points, radius, **fit_options)
        nx = max(2, math.ceil(self.length / self.spacing - 1e-9) + 1)
        ny = max(2, math.ceil(self.width / self.spacing - 1e-9) + 1)
        x = np.linspace(-0.5 * self.length, 0.5 * self.length, nx)
        y = np.linspace(-0.5 * self.width, 0.5 * self.width, ny)
        self.grid = curvature_grid(
            self.estimator, x, y, rough_ratio=rough_ratio, parallel=parallel, progress=progress
        )
        g = self.grid
        self._x0, self._y0 = float(x[0]), float(y[0])
        self._hx, self._hy = float(x[1] - x[0]), float(y[1] - y[0])
        self._nx, self._ny = nx, ny
        # Rejected nodes hold 0 in the interpolated fields; ``_ok`` stops them being used.
        self._kxx = np.nan_to_num(g.kxx)
        self._kxy = np.nan_to_num(g.kxy)
        self._kyy = np.nan_to_num(g.kyy)
        self._ok = g.ok
        # Plain lists for the scalar path: indexing a list of floats beats numpy scalars.
        self._lists = (self._kxx.tolist(), self._kxy.tolist(), self._kyy.tolist(), g.ok.tolist())

    @classmethod
    def from_file(
        cls,
        path: str | Path,
        length: float,
        width: float,
        *,
        scale: float = 1.0,
        drop_invalid: bool = False,
        **options: Any,
    ) -> ScannedPart:
        """A scanned part from a PLY/PCD point cloud or a PLY/STL/OBJ mesh in part
        coordinates; ``scale`` converts the file's unit to m (0.001 for mm).

        A mesh keeps its vertex normals and areas (as :class:`~teleosand.geometry.
        MeshCurvature` does), so the far side of a thin or closed part stays out of the
        fits. Raises :class:`~teleosand.geometry.ScanError` naming the likely unit when the
        scan's size and spacing do not fit ``scale`` (see
        :func:`~teleosand.geometry.check_scale`).
        """
        scan = read_scan(path, scale=scale, drop_invalid=drop_invalid)
        unit = next((u for u, f in _UNITS.items() if math.isclose(f, scale)), f"{scale:g} m")
        if isinstance(scan, Mesh):
            points, normals, area = _mesh_arrays(scan)
            check_scale(points, options.get("radius", DEFAULT_RADIUS), unit=unit)
            options = {"normals": normals, "weights": area, **options}
        else:
            points = scan
            check_scale(points, options.get("radius", DEFAULT_RADIUS), unit=unit)
        return cls(points, length, width, **options)

    @property
    def constant_curvature(self) -> bool:
        return False

    @property
    def label(self) -> str:
        return (
            f"scanned {self.length * 1e3:g} x {self.width * 1e3:g} mm, "
            f"radius {self.estimator.radius * 1e3:g} mm"
        )

    def fit_at(self, x: float, y: float) -> CurvatureEstimate:
        """A direct fit at ``(x, y)`` (m) on the scanned surface, without the grid: slower
        (about 0.1 ms), for diagnostics and as the yardstick of the cached grid."""
        z = float(self.estimator.heights([[x, y]])[0])
        return self.estimator.at((x, y, z))

    def _off_part(self, x: float, y: float) -> ScanError:
        return ScanError(
            "position",
            (x, y),
            f"finite and on the scanned part (|x| <= {0.5 * self.length:g} m, "
            f"|y| <= {0.5 * self.width:g} m)",
        )

    def _no_estimate(self, x: float, y: float) -> ScanError:
        return ScanError(
            "position",
            (x, y),
            "a point where the scan gave a curvature estimate (see grid.ok and "
            f"grid.rejections(): {self.grid.rejections()})",
        )

    def curvature(self, x: Any, y: Any) -> Curvature:
        """Interpolated curvature at ``(x, y)`` (m); broadcasts. Raises
        :class:`~teleosand.geometry.ScanError` off the part or where the scan gave no
        estimate."""
        if isinstance(x, float | int) and isinstance(y, float | int):
            return self._scalar(float(x), float(y))
        if np.ndim(x) == 0 and np.ndim(y) == 0:  # numpy scalars and 0-d arrays
            return self._scalar(float(x), float(y))
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=np.float64),
                                     np.asarray(y, dtype=np.float64))  # fmt: skip
        fx = (xa - self._x0) / self._hx
        fy = (ya - self._y0) / self._hy
        tol = 1e-9
        inside = (fx >= -tol) & (fx <= self._nx - 1 + tol) & (fy >= -tol)
        inside &= fy <= self._ny - 1 + tol  # also False for NaN
        if not np.all(inside):
            k = int(np.argmax(~inside.ravel()))
            raise self._off_part(float(xa.ravel()[k]), float(ya.ravel()[k]))
        fx = np.clip(fx, 0.0, self._nx - 1.0)
        fy = np.clip(fy, 0.0, self._ny - 1.0)
        j0 = np.minimum(fx.astype(np.int64), self._nx - 2)
        i0 = np.minimum(fy.astype(np.int64), self._ny - 2)
        tx, ty = fx - j0, fy - i0
        corners = (
            (i0, j0, (1.0 - tx) * (1.0 - ty)),
            (i0, j0 + 1, tx * (1.0 - ty)),
            (i0 + 1, j0, (1.0 - tx) * ty),
            (i0 + 1, j0 + 1, tx * ty),
        )
        valid = np.ones(xa.shape, dtype=bool)
        for i, j, w in corners:
            valid &= self._ok[i, j] | (w == 0.0)  # a corner of zero weight does not count
        if not np.all(valid):
            k = int(np.argmax(~valid.ravel()))
            raise self._no_estimate(float(xa.ravel()[k]), float(ya.ravel()[k]))
        kxx = sum(w * self._kxx[i, j] for i, j, w in corners)
        kxy = sum(w * self._kxy[i, j] for i, j, w in corners)
        kyy = sum(w * self._kyy[i, j] for i, j, w in corners)
        k1, k2, k2_dir = _principal(np.asarray(kxx), np.asarray(kxy), np.asarray(kyy))
        return Curvature(k1, k2, k2_dir)

    def _scalar(self, x: float, y: float) -> Curvature:
        """The scalar path in plain floats: the controller asks once per tick."""
        fx = (x - self._x0) / self._hx
        fy = (y - self._y0) / self._hy
        tol = 1e-9
        if not (-tol <= fx <= self._nx - 1 + tol and -tol <= fy <= self._ny - 1 + tol):
            raise self._off_part(x, y)
        fx = min(max(fx, 0.0), self._nx - 1.0)
        fy = min(max(fy, 0.0), self._ny - 1.0)
        j0 = min(int(fx), self._nx - 2)
        i0 = min(int(fy), self._ny - 2)
        tx, ty = fx - j0, fy - i0
        lxx, lxy, lyy, ok = self._lists
        weights = ((1.0 - tx) * (1.0 - ty), tx * (1.0 - ty), (1.0 - tx) * ty, tx * ty)
        cells = ((i0, j0), (i0, j0 + 1), (i0 + 1, j0), (i0 + 1, j0 + 1))
        kxx = kxy = kyy = 0.0
        for (i, j), w in zip(cells, weights, strict=True):
            if w == 0.0:
                continue
            if not ok[i][j]:
                raise self._no_estimate(x, y)
            kxx += w * lxx[i][j]
            kxy += w * lxy[i][j]
            kyy += w * lyy[i][j]
        mean = 0.5 * (kxx + kyy)
        r = math.hypot(0.5 * (kxx - kyy), kxy)
        phi = 0.5 * math.atan2(2.0 * kxy, kxx - kyy)
        return Curvature(
            np.array(mean + r),
            np.array(mean - r),
            np.array([0.0 - math.sin(phi), math.cos(phi)]),
        )
