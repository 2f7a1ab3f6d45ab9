"""The excess map from a scan: filler thickness above the nominal surface, with its sigma.

A registered scan of a filled part (part frame, m) and the part's nominal surface give the
:class:`~teleosand.parts.ExcessMap` the to-surface sanding reads. About every grid point the
scan's heights above the nominal surface are fitted by a local quadric (least squares, the
fit :func:`teleosand.files.measurement.scan_difference` makes of a coupon's two scans); its
constant term, times the cosine of the nominal slope there, is the thickness along the
nominal normal, where the window holds ``min_points`` points with some in each of its four
quadrants (a fit that would extrapolate past a hole's rim is a hole too); elsewhere it is
NaN, a hole. The thickness's sigma is the fit's standard error (the residual scatter through
the fit's covariance: ``s / sqrt(n)`` for points centred on the grid point) with the
registration's RMS residual added in quadrature.

The nominal surface is a simulator part (:mod:`teleosand.parts`, through
:func:`~teleosand.geometry.synthetic.surface_of`), any height field of
:mod:`~teleosand.geometry.synthetic`, or a CAD mesh in the part frame
(:class:`~teleosand.geometry.io.Mesh`, heights interpolated linearly over its triangles).

Examples
--------
>>> from teleosand.parts import FlatPart
>>> from teleosand.parts.filler import Dome
>>> part, dome = FlatPart(0.1, 0.04), Dome(0.0, 0.0, radius=0.015, height=0.4e-3)
>>> pts = filled_scan(part, [dome], noise=0.1e-3, rng=np.random.default_rng(0))
>>> m = excess_map(part, pts, spacing=5e-3)
>>> abs(float(m.thickness[4, 10]) - 0.4e-3) < 4 * float(m.sigma[4, 10])
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import LinearNDInterpolator

from ..errors import InvalidParameterError, ScanError
from ..extras import require
from ..parts import ExcessMap, Part
from ..parts.filler import Patch, grid_axes
from .io import Mesh
from .registration import RegisteredScan, RigidTransform
from .synthetic import Surface, surface_of

__all__ = ["DEFAULT_MAX_RESIDUAL", "excess_map", "filled_scan", "plot_excess_map"]

Array = NDArray[np.float64]

DEFAULT_MAX_RESIDUAL = 1e-3
"""Largest registration RMS residual accepted, m (1 mm)."""

_REACH = 20e-3  # nominal heights tabulated this far past the part's ends, m
_MAX_THICKNESS = 10e-3  # far beyond any fairing compound: a scan this far off is elsewhere


class _MeshHeight:
    """A mesh's height z(x, y) over its x-y projection, linear over each triangle."""

    def __init__(self, mesh: Mesh) -> None:
        v = np.asarray(mesh.vertices, dtype=np.float64)
        self._f = LinearNDInterpolator(v[:, :2], v[:, 2])
        self.length = float(np.ptp(v[:, 0]))
        self.width = float(np.ptp(v[:, 1]))
        self.centre = (float(v[:, 0].min()) + 0.5 * self.length,
                       float(v[:, 1].min()) + 0.5 * self.width)  # fmt: skip

    def height(self, x: Any, y: Any) -> Array:
        return np.asarray(self._f(x, y), dtype=np.float64)

    def slopes(self, x: Array, y: Array, step: float) -> tuple[Array, Array]:
        fx = (self.height(x + step, y) - self.height(x - step, y)) / (2 * step)
        fy = (self.height(x, y + step) - self.height(x, y - step)) / (2 * step)
        return fx, fy


def _surface(part: Part) -> Surface:
    # Tabulated just past the part: surface_of's default reach (100 mm more) nears a quarter
    # turn on a strongly curved part, where its tabulated heights lose their accuracy.
    return surface_of(part, extent=0.5 * part.length + _REACH)


def _nominal(nominal: Part | Surface | Mesh, length: float | None, width: float | None) -> Any:
    if isinstance(nominal, Part):
        if length is not None or width is not None:
            raise InvalidParameterError(
                "length", length, "None with a Part as nominal (the part's own size is used)"
            )
        return _surface(nominal), nominal.length, nominal.width
    if isinstance(nominal, Mesh):
        m = _MeshHeight(nominal)
        if abs(m.centre[0]) > 1e-3 * m.length or abs(m.centre[1]) > 1e-3 * m.width:
            raise ScanError(
                "nominal", f"a mesh centred on {m.centre} m",
                "a mesh of the part centred on the part frame's origin",
            )  # fmt: skip
        return m, m.length if length is None else length, m.width if width is None else width
    if isinstance(nominal, Surface):
        if length is None or width is None:
            raise InvalidParameterError(
                "length", length, "the part's length and width, m, with a Surface as nominal"
            )
        return nominal, float(length), float(width)
    raise InvalidParameterError(
        "nominal", type(nominal).__name__, "a Part, a Surface of geometry.synthetic or a Mesh"
    )


def _heights(surface: Any, x: Array, y: Array, step: float) -> tuple[Array, Array, Array]:
    if isinstance(surface, _MeshHeight):
        return surface.height(x, y), *surface.slopes(x, y, step)
    f, fx, fy, *_ = surface.derivatives(x, y)
    return np.asarray(f), np.asarray(fx), np.asarray(fy)


def _fit(dx: Array, dy: Array, r: Array) -> tuple[float, float]:
    """Constant term of the quadric through the heights ``r`` and its standard error."""
    design = np.column_stack([np.ones_like(dx), dx, dy, dx * dx, dx * dy, dy * dy])
    coef, _, rank, _ = np.linalg.lstsq(design, r, rcond=None)
    dof = r.size - 6
    if rank < 6 or dof < 1:
        return math.nan, math.nan
    resid = r - design @ coef
    s2 = float(resid @ resid) / dof
    cov00 = float(np.linalg.inv(design.T @ design)[0, 0])
    return float(coef[0]), math.sqrt(s2 * cov00)


def excess_map(
    nominal: Part | Surface | Mesh,
    scan: RegisteredScan | ArrayLike,
    *,
    spacing: float,
    window: float | None = None,
    min_points: int = 12,
    length: float | None = None,
    width: float | None = None,
    max_residual: float = DEFAULT_MAX_RESIDUAL,
    source: str = "",
) -> ExcessMap:
    """Filler thickness above the nominal surface from a registered scan, on a grid.

    Parameters
    ----------
    nominal : Part, Surface or Mesh
        The nominal surface in the part frame: a simulator part, a height field of
        :mod:`teleosand.geometry.synthetic`, or the part's CAD mesh (centred on the origin).
    scan : RegisteredScan or array_like, shape (N, 3)
        The filled part's scan in the part frame, m (points given alone are taken as
        registered exactly).
    spacing : float
        Grid step, m (:func:`teleosand.parts.filler.grid_axes` over the part).
    window : float, optional
        Side of the square of points fitted about each grid point, m; ``2 * spacing`` by
        default. Narrower follows small patches closer, with a larger sigma.
    min_points : int
        Fewest points a fit takes (>= 7, one more than a quadric's terms), an eighth of them
        (at least 2) in each quadrant of the window; grid points with fewer are holes.
    length, width : float, optional
        The part's size, m: required with a ``Surface`` as nominal, the mesh's x-y extent
        by default with a ``Mesh``, not given with a ``Part`` (its own).
    max_residual : float
        Largest registration RMS residual accepted, m.
    source : str
        The map's ``source``.

    Returns
    -------
    ExcessMap
        Thickness along the nominal normal, m, and its sigma; NaN at holes.

    Raises
    ------
    ScanError
        The registration's residual is above ``max_residual``, the scan has no grid point
        with enough points, or the scan lies farther from the nominal surface than any
        filler (10 mm median): it is not in the part frame.
    """
    if not (np.isfinite(spacing) and spacing > 0.0):
        raise InvalidParameterError("spacing", spacing, "> 0 m")
    half = 0.5 * (2.0 * spacing if window is None else window)
    if not (np.isfinite(half) and half > 0.0):
        raise InvalidParameterError("window", window, "> 0 m")
    if isinstance(min_points, bool) or not isinstance(min_points, int) or min_points < 7:
        raise InvalidParameterError("min_points", min_points, "an integer >= 7")
    if not (np.isfinite(max_residual) and max_residual >= 0.0):
        raise InvalidParameterError("max_residual", max_residual, ">= 0 m")
    surface, part_length, part_width = _nominal(nominal, length, width)
    reg_rms = 0.0
    if isinstance(scan, RegisteredScan):
        reg_rms = float(scan.registration.residual)
        if not reg_rms <= max_residual:
            raise ScanError(
                "scan.registration",
                f"a registration with {reg_rms * 1e3:.3g} mm RMS residual",
                f"one within {max_residual * 1e3:.3g} mm RMS (max_residual): register the "
                "scan again, with more fiducials or ICP against the part's model",
            )
        pts = np.asarray(scan.points, dtype=np.float64)
    else:
        pts = np.asarray(scan, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] == 0:
        raise ScanError("scan", f"an array of shape {pts.shape}", "points of shape (N, 3), m")
    if not np.isfinite(pts).all():
        raise ScanError("scan", "non-finite points", "finite coordinates, m")
    gx, gy = grid_axes(part_length, part_width, spacing)
    pts = pts[(np.abs(pts[:, 0]) <= gx[-1] + half) & (np.abs(pts[:, 1]) <= gy[-1] + half)]
    f, _, _ = _heights(surface, pts[:, 0], pts[:, 1], 0.25 * spacing)
    rise = pts[:, 2] - f
    ok = np.isfinite(rise)
    pts, rise = pts[ok], rise[ok]
    if pts.shape[0] < min_points:
        raise ScanError(
            "scan", f"{pts.shape[0]} points over the part",
            "a scan of the part in the part frame: check the registration and the unit",
        )  # fmt: skip
    off = float(np.median(np.abs(rise)))
    if off > _MAX_THICKNESS:
        raise ScanError(
            "scan", f"a scan {off * 1e3:.3g} mm (median) from the nominal surface",
            f"filler within {_MAX_THICKNESS * 1e3:.3g} mm of it: the scan is not in the part "
            "frame (check the registration, the unit and the nominal part)",
        )  # fmt: skip
    X, Y = np.meshgrid(gx, gy)
    _, fx, fy = _heights(surface, X, Y, 0.25 * spacing)
    cosine = 1.0 / np.sqrt(1.0 + fx * fx + fy * fy)
    each = max(2, min_points // 8)
    thick = np.full(X.shape, np.nan)
    se = np.full(X.shape, np.nan)
    for j, x0 in enumerate(gx):
        col = np.abs(pts[:, 0] - x0) <= half
        cp, cr = pts[col], rise[col]
        for i, y0 in enumerate(gy):
            near = np.abs(cp[:, 1] - y0) <= half
            if near.sum() < min_points:
                continue
            dx, dy = (cp[near, 0] - x0) / half, (cp[near, 1] - y0) / half
            quadrants = np.bincount(2 * (dx >= 0.0) + (dy >= 0.0), minlength=4)
            if quadrants.min() < each:  # a quadric extrapolated past a hole's rim is wild
                continue
            thick[i, j], se[i, j] = _fit(dx, dy, cr[near])
    thick *= cosine
    sigma = np.hypot(se * cosine, reg_rms)
    if not np.isfinite(thick).any():
        raise ScanError(
            "scan", f"no grid point with {min_points} scan points within the window",
            "a denser scan, a wider window or fewer min_points",
        )  # fmt: skip
    return ExcessMap(gx, gy, thick, sigma=sigma, source=source)


def filled_scan(
    nominal: Part | Surface,
    patches: Sequence[Patch],
    *,
    noise: float,
    rng: np.random.Generator,
    spacing: float = 0.5e-3,
    extent: tuple[float, float] | None = None,
    holes: Sequence[tuple[float, float, float]] = (),
    pose: RigidTransform | None = None,
) -> Array:
    """A synthetic scan of a filled part: points on the nominal surface plus the filler.

    Each return lies at a jittered pixel of a grid of ``spacing`` in the part's x-y plane,
    on the nominal surface moved along its normal by the patches' thickness, then moved along
    z by Gaussian noise of sd ``noise`` (a scanner looking down the part's normal).

    Parameters
    ----------
    nominal : Part or Surface
        The nominal surface (part frame).
    patches : sequence of Dome, Strip or Cluster
        The filler.
    noise : float
        Standard deviation of the scanner's range noise, m (a structured-light scanner
        about 0.05 mm, a re-scan with a depth camera 0.5 mm).
    rng : numpy.random.Generator
        Source of the jitter and noise.
    spacing : float
        Pixel spacing on the part, m.
    extent : (float, float), optional
        Half-length and half-width scanned, m; the part's by default (required for a
        Surface).
    holes : sequence of (x, y, radius)
        Disks with no return (occlusions, glare), m.
    pose : RigidTransform, optional
        Scanner to part frame: the points are returned in the scanner's frame,
        ``pose.inverse()`` applied.

    Returns
    -------
    ndarray, shape (N, 3)
        The returns, m.
    """
    if not (np.isfinite(noise) and noise >= 0.0):
        raise InvalidParameterError("noise", noise, ">= 0 m")
    if not (np.isfinite(spacing) and spacing > 0.0):
        raise InvalidParameterError("spacing", spacing, "> 0 m")
    if isinstance(nominal, Part):
        half_x, half_y = 0.5 * nominal.length, 0.5 * nominal.width
        surface: Surface = _surface(nominal)
    else:
        if extent is None:
            raise InvalidParameterError("extent", extent, "(half-length, half-width) in m")
        half_x, half_y = 0.0, 0.0
        surface = nominal
    if extent is not None:
        half_x, half_y = float(extent[0]), float(extent[1])
    nx, ny = round(2 * half_x / spacing) + 1, round(2 * half_y / spacing) + 1
    X, Y = np.meshgrid(np.linspace(-half_x, half_x, nx), np.linspace(-half_y, half_y, ny))
    x = np.clip(X.ravel() + rng.uniform(-0.5, 0.5, X.size) * spacing, -half_x, half_x)
    y = np.clip(Y.ravel() + rng.uniform(-0.5, 0.5, Y.size) * spacing, -half_y, half_y)
    keep = np.ones(x.size, dtype=bool)
    for hx, hy, hr in holes:
        keep &= (x - hx) ** 2 + (y - hy) ** 2 > hr * hr
    x, y = x[keep], y[keep]
    f, fx, fy, *_ = surface.derivatives(x, y)
    n = np.column_stack([-fx, -fy, np.ones_like(fx)]) / np.sqrt(1.0 + fx * fx + fy * fy)[:, None]
    t = np.zeros_like(x)
    for p in patches:
        t += p.thickness(x, y)
    pts = np.column_stack([x, y, f]) + t[:, None] * n
    pts[:, 2] += noise * rng.standard_normal(x.size)
    return pts if pose is None else pose.inverse().apply(pts)


def plot_excess_map(excess: ExcessMap, path: str | Path, title: str = "") -> Path:
    """Two maps, the excess thickness and its sigma (µm), holes grey and hatched.

    Parameters
    ----------
    excess : ExcessMap
        The map.
    path : str or Path
        PNG file to write; its folder is created.
    title : str
        Figure title.

    Returns
    -------
    Path
        The file written.
    """
    figure = require("plots", "matplotlib.figure")
    agg = require("plots", "matplotlib.backends.backend_agg")
    x_mm, y_mm = excess.x * 1e3, excess.y * 1e3
    long_part = np.ptp(x_mm) > 2.5 * np.ptp(y_mm)
    fig = figure.Figure(figsize=(9.0, 5.6) if long_part else (10.0, 4.2), layout="constrained")
    agg.FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1) if long_part else fig.subplots(1, 2)
    sigma = excess.sigma if excess.sigma is not None else np.full(excess.shape, np.nan)
    holes = int((~excess.known).sum())
    panels = (
        (excess.thickness * 1e6, "excess thickness (µm)", "viridis"),
        (sigma * 1e6, "sigma (µm)", "magma"),
    )
    extent = (x_mm[0], x_mm[-1], y_mm[0], y_mm[-1])
    for ax, (values, label, cmap) in zip(axes, panels, strict=True):
        ax.set_facecolor("0.85")
        ax.fill_between([extent[0], extent[1]], extent[2], extent[3], facecolor="0.85",
                        edgecolor="0.5", hatch="///", linewidth=0.0, zorder=0)  # fmt: skip
        mesh = ax.pcolormesh(x_mm, y_mm, np.ma.masked_invalid(values), cmap=cmap,
                             shading="nearest", zorder=1)  # fmt: skip
        fig.colorbar(mesh, ax=ax, label=label, shrink=0.9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
    head = title or excess.source or "excess map"
    fig.suptitle(f"{head}: {holes} of {excess.thickness.size} grid points unknown (hatched)")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    return out
