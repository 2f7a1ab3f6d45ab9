"""Synthetic filler: pinholes filled with fairing compound, as patches on the nominal surface.

The parts of thesis Fig. 1.1 show pinholes filled with fairing compound that stands proud of
the original contour and is sanded back to it. Each patch here is a smooth bump of known
size, height and position (m, part frame); :func:`filled_excess` sums patches on a grid into
the :class:`~teleosand.parts.ExcessMap` a scan of the filled part would give.

Every bump has the profile ``height * (1 - q)^2`` for ``q < 1`` (0 beyond), ``q`` the squared
normalised distance from its centre: zero slope at its rim, so the compound blends into the
surface, and volume ``pi * a * b * height / 3`` for semi-axes ``a`` and ``b``.

Examples
--------
>>> m = filled_excess(0.3, 0.06, [Dome(0.0, 0.0, radius=0.01, height=0.3e-3)], 1e-3)
>>> m.shape, round(float(m.thickness.max()) * 1e3, 3)
((61, 301), 0.3)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..checks import finite, positive
from ..errors import InvalidParameterError
from .excess import ExcessMap

__all__ = ["Cluster", "Dome", "Patch", "Strip", "filled_excess", "grid_axes"]

Array = NDArray[np.float64]


def _bump(q: Array, height: float) -> Array:
    inside = np.clip(1.0 - q, 0.0, None)
    return np.asarray(height * inside * inside, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class Dome:
    """A round dome of filler: a filled pinhole.

    Parameters
    ----------
    x, y : float
        Centre in the part frame, m.
    radius : float
        Radius of its footprint, m (> 0).
    height : float
        Thickness at its centre, m (> 0).

    Examples
    --------
    >>> d = Dome(0.0, 0.0, radius=0.01, height=0.3e-3)
    >>> float(d.thickness(0.0, 0.0)), float(d.thickness(0.01, 0.0))
    (0.0003, 0.0)
    """

    x: float
    y: float
    radius: float
    height: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", float(finite("x", self.x, "m")))
        object.__setattr__(self, "y", float(finite("y", self.y, "m")))
        object.__setattr__(self, "radius", positive("radius", self.radius, "m"))
        object.__setattr__(self, "height", positive("height", self.height, "m"))

    def thickness(self, x: Any, y: Any) -> Array:
        """Filler thickness at ``(x, y)``, m; broadcasts."""
        dx = np.asarray(x, dtype=np.float64) - self.x
        dy = np.asarray(y, dtype=np.float64) - self.y
        return _bump((dx * dx + dy * dy) / self.radius**2, self.height)

    @property
    def volume(self) -> float:
        """Filler volume, m^3."""
        return math.pi * self.radius**2 * self.height / 3.0


@dataclass(frozen=True, slots=True)
class Strip:
    """An elongated patch of filler at an angle: a filled scratch or seam, elliptical.

    Parameters
    ----------
    x, y : float
        Centre in the part frame, m.
    length, width : float
        Full length and width of its footprint, m (``length >= width > 0``).
    height : float
        Thickness at its centre, m (> 0).
    angle : float
        Angle of its length from the part's x axis, rad (counter-clockwise).

    Examples
    --------
    >>> s = Strip(0.0, 0.0, length=0.04, width=0.008, height=0.2e-3, angle=math.pi / 2)
    >>> float(s.thickness(0.0, 0.019)) > 0.0, float(s.thickness(0.019, 0.0))
    (True, 0.0)
    """

    x: float
    y: float
    length: float
    width: float
    height: float
    angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", float(finite("x", self.x, "m")))
        object.__setattr__(self, "y", float(finite("y", self.y, "m")))
        object.__setattr__(self, "length", positive("length", self.length, "m"))
        object.__setattr__(self, "width", positive("width", self.width, "m"))
        object.__setattr__(self, "height", positive("height", self.height, "m"))
        object.__setattr__(self, "angle", float(finite("angle", self.angle, "rad")))
        if self.width > self.length:
            raise InvalidParameterError(
                "width", self.width, f"<= length ({self.length} m): the length is the long side"
            )

    def thickness(self, x: Any, y: Any) -> Array:
        """Filler thickness at ``(x, y)``, m; broadcasts."""
        dx = np.asarray(x, dtype=np.float64) - self.x
        dy = np.asarray(y, dtype=np.float64) - self.y
        c, s = math.cos(self.angle), math.sin(self.angle)
        u, v = (c * dx + s * dy) / (0.5 * self.length), (c * dy - s * dx) / (0.5 * self.width)
        return _bump(u * u + v * v, self.height)

    @property
    def volume(self) -> float:
        """Filler volume, m^3."""
        return math.pi * self.length * self.width * self.height / 12.0


@dataclass(frozen=True, slots=True)
class Cluster:
    """An irregular cluster of small domes: a patch of pinholes filled together.

    The domes' centres are drawn uniformly in the disk of ``radius`` about ``(x, y)``, their
    radii and heights uniformly between half and all of ``dome_radius`` and ``height``; the
    same ``seed`` gives the same cluster. Where domes overlap their thicknesses add.

    Parameters
    ----------
    x, y : float
        Centre of the cluster, part frame, m.
    radius : float
        Radius of the disk holding the domes' centres, m (> 0).
    count : int
        Number of domes (>= 1).
    dome_radius, height : float
        Largest radius and height of a dome, m (> 0).
    seed : int
        Seed of the draw.

    Examples
    --------
    >>> c = Cluster(0.05, 0.0, radius=0.01, count=6, dome_radius=4e-3, height=0.2e-3)
    >>> len(c.domes), c.volume == sum(d.volume for d in c.domes)
    (6, True)
    """

    x: float
    y: float
    radius: float
    count: int
    dome_radius: float
    height: float
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", float(finite("x", self.x, "m")))
        object.__setattr__(self, "y", float(finite("y", self.y, "m")))
        object.__setattr__(self, "radius", positive("radius", self.radius, "m"))
        object.__setattr__(self, "dome_radius", positive("dome_radius", self.dome_radius, "m"))
        object.__setattr__(self, "height", positive("height", self.height, "m"))
        if isinstance(self.count, bool) or not isinstance(self.count, int) or self.count < 1:
            raise InvalidParameterError("count", self.count, "an integer >= 1")

    @property
    def domes(self) -> tuple[Dome, ...]:
        """The cluster's domes."""
        rng = np.random.default_rng(self.seed)
        r = self.radius * np.sqrt(rng.uniform(0.0, 1.0, self.count))
        a = rng.uniform(0.0, 2.0 * math.pi, self.count)
        size, tall = rng.uniform(0.5, 1.0, (2, self.count))
        return tuple(
            Dome(self.x + r[i] * math.cos(a[i]), self.y + r[i] * math.sin(a[i]),
                 self.dome_radius * size[i], self.height * tall[i])
            for i in range(self.count)
        )  # fmt: skip

    def thickness(self, x: Any, y: Any) -> Array:
        """Filler thickness at ``(x, y)``, m; broadcasts."""
        return np.asarray(sum(d.thickness(x, y) for d in self.domes), dtype=np.float64)

    @property
    def volume(self) -> float:
        """Filler volume, m^3."""
        return float(sum(d.volume for d in self.domes))


Patch = Dome | Strip | Cluster


def grid_axes(length: float, width: float, spacing: float) -> tuple[Array, Array]:
    """The axes of a grid of ``spacing`` over a part ``length x width`` centred on the origin.

    Parameters
    ----------
    length, width : float
        The part's size, m (> 0).
    spacing : float
        Grid step, m (> 0, at most half the width); the grid holds the origin and reaches
        as near the edges as whole steps allow.

    Returns
    -------
    (ndarray, ndarray)
        ``x`` and ``y``, m.

    Examples
    --------
    >>> x, y = grid_axes(0.3, 0.06, 0.02)
    >>> x.size, y.round(3).tolist()
    (15, [-0.02, 0.0, 0.02])
    """
    length, width = positive("length", length, "m"), positive("width", width, "m")
    spacing = positive("spacing", spacing, "m")
    if spacing > 0.5 * width:
        raise InvalidParameterError("spacing", spacing, f"<= half the width ({width / 2} m)")
    axes = []
    for size in (length, width):
        half = math.floor(0.5 * size / spacing + 1e-9)
        axes.append(np.arange(-half, half + 1, dtype=np.float64) * spacing)
    return axes[0], axes[1]


def filled_excess(
    part_length: float,
    part_width: float,
    patches: Sequence[Patch],
    spacing: float,
    *,
    source: str = "synthetic filler",
) -> ExcessMap:
    """The excess map of a part with filler ``patches``: their thicknesses summed on a grid.

    Parameters
    ----------
    part_length, part_width : float
        The part's size, m; the grid is :func:`grid_axes`.
    patches : sequence of Dome, Strip or Cluster
        The filler.
    spacing : float
        Grid step, m.
    source : str
        The map's ``source``.

    Returns
    -------
    ExcessMap
        Thickness ``>= 0`` everywhere, m, exact (``sigma`` zero).

    Examples
    --------
    >>> m = filled_excess(0.3, 0.06, [Strip(0.0, 0.0, 0.04, 0.01, 0.2e-3, 0.5)], 0.5e-3)
    >>> round(float(m.thickness.sum()) * 0.5e-3**2 * 1e9, 2)  # mm^3, of pi 40 10 0.2 / 12
    20.94
    """
    for p in patches:
        if not isinstance(p, Dome | Strip | Cluster):
            raise InvalidParameterError("patches", type(p).__name__, "Dome, Strip or Cluster")
    x, y = grid_axes(part_length, part_width, spacing)
    X, Y = np.meshgrid(x, y)
    h = np.zeros_like(X)
    for p in patches:
        h += p.thickness(X, Y)
    return ExcessMap(x, y, h, sigma=np.zeros_like(h), source=source)
