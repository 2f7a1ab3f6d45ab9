"""How even the removal is: the thesis's RMS variation and its relatives, over named regions.

Thesis sec. 4.1 normalises the centreline depth to its maximum and prints eq. 4.1, the RMS
about the *mean* of the normalised depth, over "the section of the part which the center of
the sander completely passes over (ignoring one radius of the sanding pad at each end)". The
numbers of its Table 4.1 come out of neither reading of that text: they are the RMS about the
*maximum*, ``sqrt(mean((h / h_max - 1)^2))``, over the whole span the pad centre passes
(``|x| <= A``), to within 2.5 % in every cell. Both are here, with the min-max spread, over
the span and over the span less a pad radius or diameter at each end, along the centreline
and over an area. Means are integrals over the region (the trapezoidal rule on the grid), so
the numbers do not depend on the grid.

The operator experiments (ch. 5-7) judge a depth profile in metres instead: its mean, its RMS
about the mean and its min-max spread (:func:`spread`, Table 7.1), over a centre section of
the part's grid (:func:`columns_within`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import FieldError
from .engine import SimulationResult

__all__ = [
    "REGION_NAMES",
    "Region",
    "RegionName",
    "Spread",
    "Variation",
    "area_variation",
    "centreline_variation",
    "columns_within",
    "mean_depth_error",
    "mean_depth_variation",
    "region",
    "spread",
    "trapezoid_weights",
    "variation",
]

Array = NDArray[np.float64]
RegionName = Literal["span", "span-less-radius", "span-less-diameter"]
REGION_NAMES: tuple[RegionName, ...] = ("span", "span-less-radius", "span-less-diameter")
_SHRINK = {"span": 0.0, "span-less-radius": 1.0, "span-less-diameter": 2.0}


@dataclass(frozen=True, slots=True)
class Region:
    """A rectangle on the part where the removal is judged, m.

    ``x_min..x_max`` selects the centreline points; the area versions use the whole
    rectangle, ``y_min..y_max`` included.
    """

    name: str
    x_min: float
    x_max: float
    y_min: float
    y_max: float


@dataclass(frozen=True, slots=True)
class Variation:
    """Spread of a depth profile normalised to its maximum ``h~ = h / h_max`` (no units).

    Attributes
    ----------
    rms : float
        ``sqrt(mean((h~ - 1)^2))``, the RMS deviation from the maximum: the reading that
        reproduces thesis Table 4.1.
    rms_eq41 : float
        ``sqrt(mean((h~ - mean(h~))^2))``, eq. 4.1 as printed (RMS about the mean).
    minmax : float
        ``max(h~) - min(h~)``, i.e. ``(h_max - h_min) / h_max``.
    """

    rms: float
    rms_eq41: float
    minmax: float


@dataclass(frozen=True, slots=True)
class Spread:
    """How much a depth profile varies, in its own units (m for depths).

    Attributes
    ----------
    mean : float
        ``mean(h)``.
    rms : float
        ``sqrt(mean((h - mean(h))^2))``, the RMS about the mean: the thesis's "RMS variation"
        of the operator experiments, taken about the mean depth rather than the goal "as this
        eliminates any potential errors from misjudging the goal depth color" (sec. 5.3).
    minmax : float
        ``max(h) - min(h)`` (Fig. 7.4).
    """

    mean: float
    rms: float
    minmax: float


def trapezoid_weights(coords: Array) -> Array:
    """Weights of the trapezoidal rule on the points ``coords`` (m); 1 for a single point."""
    c = np.asarray(coords, dtype=np.float64)
    if c.size == 1:
        return np.ones(1)
    half = 0.5 * np.diff(c)
    w = np.zeros(c.size)
    w[:-1] += half
    w[1:] += half
    return w


def spread(values: Array, weights: Array | None = None) -> Spread:
    """Mean, RMS about the mean and min-max spread of ``values`` (depths, m), in their units.

    Parameters
    ----------
    values : ndarray
        Depths, any shape.
    weights : ndarray, optional
        Quadrature weights of the same shape (:func:`trapezoid_weights`); plain means over
        the points by default.

    Returns
    -------
    Spread
        NaN for no values.

    Examples
    --------
    >>> s = spread(np.array([1.0, 0.5, 1.0, 0.5]))
    >>> s.mean, s.rms, s.minmax
    (0.75, 0.25, 0.5)
    """
    h = np.asarray(values, dtype=np.float64).ravel()
    if not h.size:
        return Spread(math.nan, math.nan, math.nan)
    w = np.ones(h.size) if weights is None else np.asarray(weights, dtype=np.float64).ravel()
    total = float(w.sum())
    mean = float(np.dot(w, h)) / total
    return Spread(
        mean=mean,
        rms=math.sqrt(float(np.dot(w, (h - mean) ** 2)) / total),
        minmax=float(h.max() - h.min()),
    )


def variation(values: Array, weights: Array | None = None) -> Variation:
    """The three spreads of ``values`` (depths, m) normalised to their maximum.

    Parameters
    ----------
    values : ndarray
        Depths, any shape.
    weights : ndarray, optional
        Quadrature weights of the same shape; the means are then integrals over the region
        divided by its size. Equal weights (plain means over the points) by default.

    Returns
    -------
    Variation
        NaN for a profile with no removal.

    Notes
    -----
    The region's metrics below use trapezoidal weights. A plain mean over the grid points
    gives each end point a whole cell where the region holds half of one; on profiles that
    fall steeply at the ends (depth control, Figs 4.3, 4.19) that biases the RMS by about
    2 % at a 0.25 mm grid and converges only as the grid spacing. The trapezoidal RMS moves
    by less than 0.1 % from a 0.5 mm to a 0.03 mm grid.

    Examples
    --------
    >>> v = variation(np.array([1.0, 0.5, 1.0, 0.5]))
    >>> v.rms, v.rms_eq41, v.minmax
    (0.3535533905932738, 0.25, 0.5)
    """
    h = np.asarray(values, dtype=np.float64).ravel()
    w = np.ones(h.size) if weights is None else np.asarray(weights, dtype=np.float64).ravel()
    top = float(h.max()) if h.size else 0.0
    if not top > 0.0:
        return Variation(math.nan, math.nan, math.nan)
    n = h / top
    about_mean = spread(n, w)
    return Variation(
        rms=math.sqrt(float(np.dot(w, (n - 1.0) ** 2)) / float(w.sum())),
        rms_eq41=about_mean.rms,
        minmax=about_mean.minmax,
    )


def region(result: SimulationResult, name: str = "span", *, band: float | None = None) -> Region:
    """The named region of a result: the x-span the pad centre passes, shrunk at both ends.

    Parameters
    ----------
    result : SimulationResult
    name : {"span", "span-less-radius", "span-less-diameter"}
        The span itself, or less one pad radius or one pad diameter at each end.
    band : float, optional
        Half-height of the area versions' rectangle about the y-span of the pad centre, m;
        half a pad radius by default (the middle half of the pad's track).
    """
    if name not in _SHRINK:
        raise FieldError("metrics.region", name, f"one of {', '.join(REGION_NAMES)}")
    R = result.pad_radius
    cut = _SHRINK[name] * R
    x_min, x_max = float(result.pad_x.min()) + cut, float(result.pad_x.max()) - cut
    if x_max < x_min:
        raise FieldError(
            "metrics.region",
            name,
            f"a region the trajectory spans: its x-span is "
            f"{(result.pad_x.max() - result.pad_x.min()) * 1e3:.4g} mm, "
            f"less than {2e3 * cut:.4g} mm",
        )
    b = 0.5 * R if band is None else band
    return Region(name, x_min, x_max, float(result.pad_y.min()) - b, float(result.pad_y.max()) + b)


def columns_within(
    x: Array, x_min: float, x_max: float, spacing: float, *, ends: bool = True
) -> NDArray[np.bool_]:
    """Which grid points ``x`` (m, spacing ``spacing``) lie in ``x_min..x_max`` (m).

    Points on the ends count as inside (``ends`` False: as outside), whatever the rounding of
    the grid's coordinates.

    Examples
    --------
    >>> x = np.array([-0.002, -0.001, 0.0, 0.001])
    >>> columns_within(x, -0.001, 0.0, 1e-3).tolist()
    [False, True, True, False]
    >>> columns_within(x, -0.002, 0.001, 1e-3, ends=False).tolist()
    [False, True, True, False]
    """
    tol = 1e-9 + 1e-6 * spacing
    xs = np.asarray(x, dtype=np.float64)
    if not ends:
        return np.asarray((xs > x_min + tol) & (xs < x_max - tol))
    return np.asarray((xs >= x_min - tol) & (xs <= x_max + tol))


def _columns(result: SimulationResult, where: Region) -> NDArray[np.bool_]:
    selected = columns_within(result.x, where.x_min, where.x_max, result.spacing)
    if not selected.any():
        raise FieldError("metrics.region", where.name, "a region holding grid points")
    return np.asarray(selected)


def centreline_variation(result: SimulationResult, where: Region) -> Variation:
    """:func:`variation` of the centreline depth (``y = 0``) over the region's x-range.

    With ``where = region(result, "span")``, ``.rms`` is the number of thesis Table 4.1.
    """
    cols = _columns(result, where)
    return variation(result.centreline[cols], trapezoid_weights(result.x[cols]))


def area_variation(result: SimulationResult, where: Region) -> Variation:
    """:func:`variation` of the depth over the region's rectangle (an area integral)."""
    tol = 1e-9 + 1e-6 * result.spacing
    rows = (result.y >= where.y_min - tol) & (result.y <= where.y_max + tol)
    if not rows.any():
        raise FieldError("metrics.region", where.name, "a region holding grid rows")
    cols = _columns(result, where)
    w = np.outer(trapezoid_weights(result.y[rows]), trapezoid_weights(result.x[cols]))
    return variation(result.depth[np.ix_(rows, cols)], w)


def mean_depth_variation(result: SimulationResult, where: Region) -> Variation:
    """:func:`variation` of the mean depth across the part (Fig. 4.10) over the x-range."""
    cols = _columns(result, where)
    return variation(result.mean_depth_profile()[cols], trapezoid_weights(result.x[cols]))


def mean_depth_error(result: SimulationResult, where: Region, target: float) -> float:
    """RMS of ``mean depth / target - 1`` over the region's x-range: how well a depth
    controller keeps its promise of ``target`` (m) on average across the part."""
    cols = _columns(result, where)
    w = trapezoid_weights(result.x[cols])
    h = result.mean_depth_profile()[cols]
    return math.sqrt(float(np.dot(w, (h / target - 1.0) ** 2)) / float(w.sum()))
