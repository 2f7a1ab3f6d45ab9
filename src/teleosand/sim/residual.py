"""How close a removal came to the surface: the excess left and the area sanded too deep.

"Sweep and sand" (thesis ch. 1) removes the filler down to the nominal surface and nowhere
deeper. Given the :class:`~teleosand.parts.ExcessMap` before sanding and the removal on the
same grid (m), :func:`residual_metrics` gives, over the band the pad swept
(:func:`swept_band`):

- **residual excess RMS**: the RMS of ``max(excess - removal, 0)`` over the cells of the band
  where there was filler (excess > 0) - what is still proud of the surface;
- **over-sanded area**: the area of the cells (anywhere on the map) where the removal went
  deeper than the excess plus a tolerance - below the surface, beyond what is allowed; as m^2
  and as a share of the band's area;
- **deepest over-sanding**: the largest ``removal - excess`` (m, 0 if none).

Cells are equal (the grid is regular), so the RMS is a plain mean over cells and an area is a
count of cells times a cell's area. The experiment analysis, the acceptance study and the
dwell-time bound all take these numbers from here.

Examples
--------
>>> import numpy as np
>>> from teleosand.parts import ExcessMap
>>> x, y = np.arange(-5, 6) * 1e-3, np.arange(-2, 3) * 1e-3
>>> e = ExcessMap(x, y, np.where(np.abs(x) <= 2e-3, 10e-6, 0.0)[None, :].repeat(5, 0))
>>> m = residual_metrics(e, np.full(e.shape, 6e-6), tolerance=2e-6,
...                      band=swept_band(x, y, (-5e-3, 5e-3), 10e-3))
>>> round(m.residual_rms * 1e6, 3), round(m.over_sanded_area * 1e6, 3)  # um, mm^2
(4.0, 30.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import non_negative, positive
from ..errors import InvalidParameterError
from ..parts import ExcessMap

__all__ = ["ResidualMetrics", "residual_metrics", "swept_band"]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ResidualMetrics:
    """What a removal left of the excess, and where it went too deep; SI units.

    Attributes
    ----------
    residual_rms : float
        RMS of ``max(excess - removal, 0)`` over the filled cells of the band, m (NaN if the
        band holds no filler).
    over_sanded_area : float
        Area of the known cells where ``removal > excess + tolerance``, m^2.
    over_sanded_share : float
        ``over_sanded_area`` over the band's area, 0 to 1 (it may exceed 1 if a removal
        outside the band goes too deep).
    max_over_sanding : float
        Largest ``removal - excess`` over the known cells, m, >= 0.
    filled_area : float
        Area of the band's cells with excess > 0, m^2.
    band_area : float
        Area of the band's known cells, m^2.
    """

    residual_rms: float
    over_sanded_area: float
    over_sanded_share: float
    max_over_sanding: float
    filled_area: float
    band_area: float


def swept_band(
    x: ArrayLike, y: ArrayLike, travel: tuple[float, float], pad_radius: float, y0: float = 0.0
) -> NDArray[np.bool_]:
    """The grid points the pad covers somewhere along its travel along x at ``y0``.

    Parameters
    ----------
    x, y : array_like
        The grid's axes, m.
    travel : (float, float)
        The ends of the pad centre's travel along x, m.
    pad_radius : float
        The pad's radius, m.
    y0 : float
        The line the pad's centre moves along, m.

    Returns
    -------
    ndarray of bool
        Shape ``(y.size, x.size)``: within ``pad_radius`` of the segment of travel (a
        stadium; boundary included).

    Examples
    --------
    >>> b = swept_band(np.arange(-3, 4) * 1.0, np.arange(-2, 3) * 1.0, (-1.0, 1.0), 1.0)
    >>> b.astype(int)
    array([[0, 0, 0, 0, 0, 0, 0],
           [0, 0, 1, 1, 1, 0, 0],
           [0, 1, 1, 1, 1, 1, 0],
           [0, 0, 1, 1, 1, 0, 0],
           [0, 0, 0, 0, 0, 0, 0]])
    """
    r = positive("pad_radius", pad_radius, "m")
    lo, hi = float(travel[0]), float(travel[1])
    if not hi >= lo:
        raise InvalidParameterError("travel", travel, "(low, high) with low <= high, m")
    xs = np.asarray(x, dtype=np.float64)[None, :]
    ys = np.asarray(y, dtype=np.float64)[:, None] - float(y0)
    dx = np.maximum(np.maximum(lo - xs, xs - hi), 0.0)  # distance along x past the segment
    return np.asarray(dx * dx + ys * ys <= r * r * (1.0 + 1e-12))


def residual_metrics(
    excess: ExcessMap, removal: ArrayLike, *, tolerance: float, band: ArrayLike
) -> ResidualMetrics:
    """The residual excess and the over-sanding of ``removal`` against ``excess``.

    Parameters
    ----------
    excess : ExcessMap
        The excess before sanding, m (NaN cells are left out everywhere).
    removal : array_like
        Depth removed on the map's grid, m, shape ``excess.shape``.
    tolerance : float
        Removal beyond the excess allowed before a cell counts as over-sanded, m, >= 0.
    band : array_like of bool
        The cells the pad swept (:func:`swept_band`), shape ``excess.shape``.

    Returns
    -------
    ResidualMetrics
    """
    h = np.asarray(removal, dtype=np.float64)
    b = np.asarray(band, dtype=bool)
    for name, a in (("removal", h), ("band", b)):
        if a.shape != excess.shape:
            raise InvalidParameterError(name, f"shape {a.shape}", f"the map's {excess.shape}")
    if not np.isfinite(h).all():
        raise InvalidParameterError("removal", "NaN or inf", "finite depths, m")
    tol = float(non_negative("tolerance", tolerance, "m"))
    e = excess.thickness
    known = excess.known
    dx, dy = excess.spacing
    cell = dx * dy
    filled = known & b & (np.nan_to_num(e) > 0.0)
    left = np.clip(np.nan_to_num(e) - h, 0.0, None)
    rms = float(np.sqrt(np.mean(left[filled] ** 2))) if filled.any() else float("nan")
    below = np.where(known, h - np.nan_to_num(e), -np.inf)
    over = below > tol
    band_area = float((known & b).sum()) * cell
    area = float(over.sum()) * cell
    return ResidualMetrics(
        residual_rms=rms,
        over_sanded_area=area,
        over_sanded_share=area / band_area if band_area > 0.0 else float("nan"),
        max_over_sanding=float(max(0.0, below.max())) if known.any() else 0.0,
        filled_area=float(filled.sum()) * cell,
        band_area=band_area,
    )
