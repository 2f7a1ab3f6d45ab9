"""Synthetic scans: surfaces whose curvatures are known exactly, seen by a noisy depth camera.

Every surface is a height field ``z = f(x, y)`` (z towards the camera and the tool) with its
first and second derivatives in closed form, so its principal curvatures and directions at
any point follow exactly from the fundamental forms of the graph; those are the reference
values the estimators of :mod:`.curvature` are checked against (``tests/geometry``,
``scripts/curvature_study.py``).

:class:`PartSurface` gives the parts of the simulator (:mod:`teleosand.parts`) a shape:
along the centreline ``y = 0`` its principal curvatures are exactly the part's ``kx(x)`` and
``ky(x)``, with the principal directions along x and y, as the simulator assumes.

:class:`DepthCamera` samples a surface like a consumer depth camera looking down from
``height``: one return per ``spacing`` on the part, each displaced along its viewing ray by
Gaussian noise whose standard deviation grows with the square of the range (the usual model
of triangulating and time-of-flight cameras; ``sigma`` is quoted at ``reference_range``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicHermiteSpline

from ..errors import ScanError
from ..parts import ConstantCurvaturePart, FlatPart, Part, VariableCurvaturePart

__all__ = [
    "Cylinder",
    "DepthCamera",
    "Ellipsoid",
    "PartSurface",
    "Principal",
    "Quadric",
    "Sphere",
    "Surface",
    "surface_of",
]

Array = NDArray[np.float64]
Derivatives = tuple[Array, Array, Array, Array, Array, Array]


@dataclass(frozen=True, slots=True)
class Principal:
    """Exact principal curvatures (1/m, ``k1 >= k2``, positive convex towards +z), unit
    principal directions ``(..., 3)`` and the upward unit normal ``(..., 3)``."""

    k1: Array
    k2: Array
    k1_direction: Array
    k2_direction: Array
    normal: Array


class Surface(ABC):
    """A height field ``z = f(x, y)``, m, with exact derivatives."""

    @abstractmethod
    def derivatives(self, x: Any, y: Any) -> Derivatives:
        """``f, f_x, f_y, f_xx, f_xy, f_yy`` at ``(x, y)`` (m); broadcasts."""

    @property
    @abstractmethod
    def label(self) -> str:
        """A short description for tables."""

    def height(self, x: Any, y: Any) -> Array:
        """``f(x, y)``, m."""
        return self.derivatives(x, y)[0]

    def principal(self, x: Any, y: Any) -> Principal:
        """Principal curvatures and directions at ``(x, y)`` from the fundamental forms.

        Examples
        --------
        >>> p = Quadric(2.0, -1.0).principal(0.0, 0.0)   # a saddle
        >>> float(p.k1), float(p.k2), (p.k1_direction + 0.0).tolist()
        (2.0, -1.0, [1.0, 0.0, 0.0])
        """
        _, fx, fy, fxx, fxy, fyy = (np.asarray(a, dtype=np.float64) for a in self.derivatives(x, y))
        E, F, G = 1.0 + fx * fx, fx * fy, 1.0 + fy * fy
        root = np.sqrt(1.0 + fx * fx + fy * fy)
        L, M, N = fxx / root, fxy / root, fyy / root
        det = E * G - F * F
        H = (E * N - 2.0 * F * M + G * L) / (2.0 * det)
        K = (L * N - M * M) / det
        disc = np.sqrt(np.maximum(H * H - K, 0.0))
        kappa = H - disc  # the most negative: the largest convex curvature k1
        a0, a1 = M - kappa * F, -(L - kappa * E)
        b0, b1 = N - kappa * G, -(M - kappa * F)
        use_b = b0 * b0 + b1 * b1 > a0 * a0 + a1 * a1
        x0, x1 = np.where(use_b, b0, a0), np.where(use_b, b1, a1)
        umbilic = x0 * x0 + x1 * x1 < 1e-30
        x0, x1 = np.where(umbilic, 1.0, x0), np.where(umbilic, 0.0, x1)
        zero = np.zeros_like(fx)
        Xu = np.stack(np.broadcast_arrays(1.0 + zero, zero, fx), axis=-1)
        Xv = np.stack(np.broadcast_arrays(zero, 1.0 + zero, fy), axis=-1)
        d1 = x0[..., None] * Xu + x1[..., None] * Xv
        d1 /= np.linalg.norm(d1, axis=-1, keepdims=True)
        normal = np.stack(np.broadcast_arrays(-fx, -fy, 1.0 + zero), axis=-1) / root[..., None]
        d2 = np.cross(normal, d1)
        return Principal(0.0 - (H - disc), 0.0 - (H + disc), d1, d2, normal)  # no -0.0


@dataclass(frozen=True, slots=True)
class Quadric(Surface):
    """``z = -(kx x^2 + ky y^2) / 2``: curvatures ``kx``, ``ky`` (1/m) at the origin, a
    saddle if they differ in sign (thesis eq. 3.17)."""

    kx: float
    ky: float

    @property
    def label(self) -> str:
        kind = "saddle" if self.kx * self.ky < 0 else "quadric"
        return f"{kind} k = ({self.kx:g}, {self.ky:g}) 1/m at the origin"

    def derivatives(self, x: Any, y: Any) -> Derivatives:
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, np.float64))
        one = np.ones_like(xa)
        return (
            -(self.kx * xa * xa + self.ky * ya * ya) / 2.0,
            -self.kx * xa,
            -self.ky * ya,
            -self.kx * one,
            0.0 * one,
            -self.ky * one,
        )


@dataclass(frozen=True, slots=True)
class Sphere(Surface):
    """The top of a sphere of ``radius`` (m), apex at the origin: ``k1 = k2 = 1/radius``."""

    radius: float

    @property
    def label(self) -> str:
        return f"sphere R = {self.radius * 1e3:g} mm"

    def derivatives(self, x: Any, y: Any) -> Derivatives:
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, np.float64))
        r2 = self.radius**2
        s = np.sqrt(r2 - xa * xa - ya * ya)
        s3 = s**3
        return (
            s - self.radius,
            -xa / s,
            -ya / s,
            -(r2 - ya * ya) / s3,
            -xa * ya / s3,
            -(r2 - xa * xa) / s3,
        )


@dataclass(frozen=True, slots=True)
class Cylinder(Surface):
    """The top of a cylinder of ``radius`` (m) whose axis lies at ``axis_angle`` (rad) from
    x in the x-y plane: ``k1 = 1/radius`` across the axis, ``k2 = 0`` along it."""

    radius: float
    axis_angle: float = 0.5 * math.pi

    @property
    def label(self) -> str:
        return (
            f"cylinder R = {self.radius * 1e3:g} mm, axis at {math.degrees(self.axis_angle):g} deg"
        )

    def derivatives(self, x: Any, y: Any) -> Derivatives:
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, np.float64))
        c, s = math.cos(self.axis_angle), math.sin(self.axis_angle)
        xi = -s * xa + c * ya  # across the axis
        root = np.sqrt(self.radius**2 - xi * xi)
        f1 = -xi / root
        f2 = -(self.radius**2) / root**3
        return (root - self.radius, -s * f1, c * f1, s * s * f2, -s * c * f2, c * c * f2)


@dataclass(frozen=True, slots=True)
class Ellipsoid(Surface):
    """The top of the ellipsoid ``x^2/a^2 + y^2/b^2 + (z + c)^2/c^2 = 1`` (semi-axes in m),
    apex at the origin, where the curvatures are ``c/a^2`` along x and ``c/b^2`` along y."""

    a: float
    b: float
    c: float

    @property
    def label(self) -> str:
        return (
            f"ellipsoid {self.a * 1e3:g} x {self.b * 1e3:g} x {self.c * 1e3:g} mm, "
            f"k = ({self.c / self.a**2:.3g}, {self.c / self.b**2:.3g}) 1/m at the apex"
        )

    def derivatives(self, x: Any, y: Any) -> Derivatives:
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, np.float64))
        a2, b2, c = self.a**2, self.b**2, self.c
        g = 1.0 - xa * xa / a2 - ya * ya / b2
        rg = np.sqrt(g)
        g3 = g * rg
        return (
            c * rg - c,
            -c * xa / (a2 * rg),
            -c * ya / (b2 * rg),
            -c / (a2 * rg) - c * xa * xa / (a2 * a2 * g3),
            -c * xa * ya / (a2 * b2 * g3),
            -c / (b2 * rg) - c * ya * ya / (b2 * b2 * g3),
        )


class PartSurface(Surface):
    """A surface whose principal curvatures along its centreline ``y = 0`` are ``kx(x)`` along
    x and ``ky(x)`` across it (1/m, positive convex).

    The centreline ``z0(x)`` is the plane curve of curvature ``kx`` (its tangent angle
    ``theta`` has ``sin theta = -integral of kx``); across it the section is the parabola
    ``-kappa(x) y^2 / 2`` with ``kappa = ky * sqrt(1 + z0'^2)``, so that the normal curvature
    across the tilted centreline is exactly ``ky``. On the centreline ``f_xy = 0``: the
    principal directions are along x and y.

    Parameters
    ----------
    kx, ky : callable
        Curvatures (1/m) as functions of x (m), vectorised.
    extent : float
        Half-length (m) over which the centreline is tabulated; heights beyond are NaN.
    step : float
        Tabulation step of the centreline, m (its height is a cubic Hermite interpolant with
        exact slopes, accurate to ~1e-15 m at the default).
    label : str
        Description for tables.
    """

    def __init__(
        self,
        kx: Callable[[Array], Array],
        ky: Callable[[Array], Array],
        extent: float,
        *,
        step: float = 5e-4,
        label: str = "part surface",
    ) -> None:
        self.kx, self.ky, self.extent, self._label = kx, ky, float(extent), label
        xs = np.linspace(-self.extent, self.extent, 2 * math.ceil(self.extent / step) + 1)
        k = np.asarray(kx(xs), dtype=np.float64)
        # S(x) = integral of kx from 0, by Hermite-exact Simpson steps on the table.
        mid = np.asarray(kx(0.5 * (xs[1:] + xs[:-1])), dtype=np.float64)
        dS = (xs[1] - xs[0]) / 6.0 * (k[:-1] + 4.0 * mid + k[1:])
        S = np.concatenate([[0.0], np.cumsum(dS)])
        S -= np.interp(0.0, xs, S)
        if np.any(np.abs(S) >= 1.0):
            raise ScanError("extent", extent, "a length over which the centreline turns < 90 deg")
        self._S = CubicHermiteSpline(xs, S, k)
        slope = -S / np.sqrt(1.0 - S * S)
        z0 = np.concatenate([[0.0], np.cumsum(0.5 * (slope[1:] + slope[:-1]) * (xs[1] - xs[0]))])
        # The trapezoid's O(h^2) error is removed by one Richardson-like Hermite correction.
        curv = -k / (1.0 - S * S) ** 1.5  # z0''
        z0 -= np.concatenate([[0.0], np.cumsum((curv[1:] - curv[:-1]) * (xs[1] - xs[0]) ** 2 / 12)])
        z0 -= np.interp(0.0, xs, z0)
        self._z0 = CubicHermiteSpline(xs, z0, slope)

    @property
    def label(self) -> str:
        return self._label

    def _kappa(self, x: Array) -> Array:
        S = np.asarray(self._S(x), dtype=np.float64)
        return np.asarray(self.ky(x), dtype=np.float64) / np.sqrt(1.0 - S * S)

    def derivatives(self, x: Any, y: Any) -> Derivatives:
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, np.float64))
        inside = np.abs(xa) <= self.extent
        xc = np.where(inside, xa, 0.0)
        S = self._S(xc)
        c2 = 1.0 - S * S
        z0, z1 = self._z0(xc), -S / np.sqrt(c2)
        z2 = -np.asarray(self.kx(xc), dtype=np.float64) / c2**1.5
        # kappa' and kappa'' by central differences: kappa is smooth and only enters off the
        # centreline, where the reference values are second-order in y anyway.
        h = 1e-4
        kp, k0, km = self._kappa(xc + h), self._kappa(xc), self._kappa(xc - h)
        d1, d2 = (kp - km) / (2 * h), (kp - 2 * k0 + km) / (h * h)
        y2 = ya * ya
        out = (
            z0 - k0 * y2 / 2,
            z1 - d1 * y2 / 2,
            -k0 * ya,
            z2 - d2 * y2 / 2,
            -d1 * ya,
            -k0 + 0.0 * ya,
        )
        return tuple(np.where(inside, v, np.nan) for v in out)  # type: ignore[return-value]


def surface_of(part: Part, extent: float | None = None) -> PartSurface:
    """The :class:`PartSurface` of a simulator part (flat, constant or variable curvature).

    ``extent`` (m) defaults to the part's half-length plus 100 mm, room for a scan of the
    fixture around it. A :class:`~teleosand.parts.ConstantCurvaturePart` must have its
    principal axes along x and y (``axis_angle = 0``).

    Examples
    --------
    >>> from teleosand.parts import ConstantCurvaturePart
    >>> s = surface_of(ConstantCurvaturePart(0.25, 0.06, kx=2.0, ky=1.33))
    >>> p = s.principal([-0.1, 0.0, 0.1], 0.0)
    >>> p.k1.round(12).tolist(), p.k2.round(12).tolist()
    ([2.0, 2.0, 2.0], [1.33, 1.33, 1.33])
    """
    ext = 0.5 * part.length + 0.1 if extent is None else float(extent)
    if isinstance(part, FlatPart):
        return PartSurface(np.zeros_like, np.zeros_like, ext, label=part.label)
    if isinstance(part, ConstantCurvaturePart):
        if part.axis_angle != 0.0:
            raise ScanError("part.axis_angle", part.axis_angle, "0 (axes along x and y)")
        kx, ky = part.kx, part.ky
        return PartSurface(
            lambda x: np.full(np.shape(x), kx),
            lambda x: np.full(np.shape(x), ky),
            ext,
            label=part.label,
        )
    if isinstance(part, VariableCurvaturePart):
        p = part
        return PartSurface(
            lambda x: p.kx_left + (p.kx_right - p.kx_left) * p.blend(x),
            lambda x: p.ky_left + (p.ky_right - p.ky_left) * p.blend(x),
            ext,
            label=part.label,
        )
    raise ScanError(
        "part", type(part).__name__, "a FlatPart, ConstantCurvaturePart or VariableCurvaturePart"
    )


@dataclass(frozen=True, slots=True)
class DepthCamera:
    """A depth camera above a part, with range noise along its rays.

    Parameters
    ----------
    sigma : float
        Standard deviation of the range noise at ``reference_range``, m.
    height : float
        Height of the camera above the surface's origin (on the z axis), m.
    reference_range : float
        Range at which ``sigma`` holds, m; the noise scales as ``(range / reference)^2``.
    spacing : float
        Spacing of the returns on the part, m (about 1 mm for an L515 at 0.5 m).

    Examples
    --------
    >>> cam = DepthCamera(sigma=1e-3)
    >>> pts = cam.scan(Sphere(0.5), 0.05, 0.05, rng=np.random.default_rng(0))
    >>> pts.shape
    (10201, 3)
    """

    sigma: float = 1e-3
    height: float = 0.5
    reference_range: float = 0.5
    spacing: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("height", "reference_range", "spacing"):
            if not getattr(self, name) > 0.0:
                raise ScanError(name, getattr(self, name), "> 0 m")
        if not self.sigma >= 0.0:
            raise ScanError("sigma", self.sigma, ">= 0 m")

    def scan(
        self, surface: Surface, half_x: float, half_y: float, *, rng: np.random.Generator
    ) -> Array:
        """Noisy returns (N, 3), m, from the rectangle ``|x| <= half_x``, ``|y| <= half_y``.

        The returns sit on a regular grid of the part's x-y plane (a pixel grid projected on
        a nearly flat part) before the noise moves them along their rays.
        """
        nx = round(2 * half_x / self.spacing) + 1
        ny = round(2 * half_y / self.spacing) + 1
        x, y = np.meshgrid(np.linspace(-half_x, half_x, nx), np.linspace(-half_y, half_y, ny))
        p = np.column_stack([x.ravel(), y.ravel(), surface.height(x, y).ravel()])
        ray = p - np.array([0.0, 0.0, self.height])
        rng_m = np.linalg.norm(ray, axis=1)
        sd = self.sigma * (rng_m / self.reference_range) ** 2
        return np.asarray(p + (rng.standard_normal(rng_m.size) * sd / rng_m)[:, None] * ray)
