"""What remains to be sanded: the filler over the nominal surface, as a map on the part.

The job of "sweep and sand" (thesis ch. 1) is to remove the fairing compound down to the
original contour and nowhere deeper. An :class:`ExcessMap` holds how much material lies above
the nominal surface at each point of a grid in the part frame (m, along the surface's normal),
and how well that is known. It is made from a registered scan of the filled part and the
nominal surface (:mod:`teleosand.geometry`), or synthetically; the controller's to-surface
mode, the dwell-time bound and the analysis all read it.

Examples
--------
>>> import numpy as np
>>> x, y = np.linspace(-0.1, 0.1, 5), np.linspace(-0.02, 0.02, 3)
>>> m = ExcessMap(x, y, np.full((3, 5), 50e-6), sigma=np.full((3, 5), 2e-6))
>>> m.shape, m.spacing, m.known.all()
((3, 5), (0.05, 0.02), np.True_)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import finite_array
from ..errors import InvalidParameterError

__all__ = ["ExcessMap"]

Array = NDArray[np.float64]


def _axis(name: str, values: ArrayLike) -> Array:
    a = finite_array(name, values, "m").ravel()
    if a.size < 2:
        raise InvalidParameterError(name, f"{a.size} values", "at least 2 grid positions")
    steps = np.diff(a)
    if not (steps > 0.0).all() or not np.allclose(steps, steps[0], rtol=1e-9, atol=0.0):
        raise InvalidParameterError(name, "uneven or decreasing", "evenly spaced, increasing, m")
    return a


@dataclass(frozen=True, init=False)
class ExcessMap:
    """Material above the nominal surface on a regular grid of the part frame.

    Parameters
    ----------
    x, y : array_like
        The grid's axes in the part frame, m, evenly spaced and increasing.
    thickness : array_like
        Excess at each grid point, m, shape ``(y.size, x.size)``, along the nominal surface's
        normal: positive where filler lies above the surface, 0 where the surface is bare,
        negative where the part is already below it. NaN where it is not known (a hole in the
        scan).
    sigma : array_like, optional
        Standard uncertainty of ``thickness``, m, same shape, ``>= 0`` (NaN where the
        thickness is); ``None`` where it is not known.
    source : str
        Where the map came from.
    """

    x: Array
    y: Array
    thickness: Array
    sigma: Array | None = None
    source: str = ""

    def __init__(
        self,
        x: ArrayLike,
        y: ArrayLike,
        thickness: ArrayLike,
        *,
        sigma: ArrayLike | None = None,
        source: str = "",
    ) -> None:
        xs, ys = _axis("x", x), _axis("y", y)
        h = np.array(thickness, dtype=np.float64)
        if h.shape != (ys.size, xs.size):
            raise InvalidParameterError(
                "thickness", f"shape {h.shape}", f"shape (y.size, x.size) = {(ys.size, xs.size)}"
            )
        if np.isinf(h).any():
            raise InvalidParameterError("thickness", "inf", "finite values in m, or NaN (unknown)")
        s: Array | None = None
        if sigma is not None:
            s = np.array(sigma, dtype=np.float64)
            if s.shape != h.shape:
                raise InvalidParameterError("sigma", f"shape {s.shape}", f"shape {h.shape}")
            bad = np.isinf(s) | (s < 0.0) | (np.isnan(s) & ~np.isnan(h))
            if bad.any():
                raise InvalidParameterError(
                    "sigma", "negative, inf or NaN where the thickness is known", ">= 0 m"
                )
            s.setflags(write=False)
        for a in (xs, ys, h):
            a.setflags(write=False)
        object.__setattr__(self, "x", xs)
        object.__setattr__(self, "y", ys)
        object.__setattr__(self, "thickness", h)
        object.__setattr__(self, "sigma", s)
        object.__setattr__(self, "source", str(source))

    @property
    def shape(self) -> tuple[int, int]:
        """``(y.size, x.size)``."""
        return (int(self.y.size), int(self.x.size))

    @property
    def spacing(self) -> tuple[float, float]:
        """The grid's steps along x and y, m."""
        return (float(self.x[1] - self.x[0]), float(self.y[1] - self.y[0]))

    @property
    def known(self) -> NDArray[np.bool_]:
        """Where the thickness is known (not NaN)."""
        return ~np.isnan(self.thickness)
