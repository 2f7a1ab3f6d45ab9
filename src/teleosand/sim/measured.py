"""Measured removal: what a drop indicator or a profilometer read on a sanded coupon.

The thesis measured its test articles with a drop indicator along the centreline (sec. 4.1,
App. A.4: 0.002 mm resolution, positions read off a ruler). A :class:`MeasuredProfile` holds
such a measurement in the part frame, SI units, removal positive: the depth removed at each
position along the centreline (``y = 0``). The readers of centreline files and the difference
of two registered scans live in :mod:`teleosand.files.measurement`; this module is the data
they produce and the simulator's results are compared with.

Examples
--------
>>> p = MeasuredProfile([-0.05, 0.0, 0.05], [10e-6, 12e-6, 10e-6], resolution=2e-6)
>>> p.size, float(p.depth.max()) * 1e6
(3, 12.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import finite_array
from ..errors import InvalidParameterError

__all__ = ["MeasuredProfile"]

Array = NDArray[np.float64]


@dataclass(frozen=True, init=False)
class MeasuredProfile:
    """Removal measured along a coupon's centreline.

    Parameters
    ----------
    x : array_like
        Positions along the centreline in the part frame (the simulator's ``x``), m. Any
        order; stored sorted. No two may be equal.
    depth : array_like
        Depth removed at each position, m, positive where material was removed.
    resolution : float, optional
        The instrument's resolution, m (a drop indicator's 0.002 mm is ``2e-6``): readings are
        multiples of it. ``None`` where it is not known.
    source : str
        Where the measurement came from (a file name, "synthetic", ...).
    """

    x: Array
    depth: Array
    resolution: float | None = None
    source: str = ""

    def __init__(
        self,
        x: ArrayLike,
        depth: ArrayLike,
        *,
        resolution: float | None = None,
        source: str = "",
    ) -> None:
        xs = finite_array("x", x, "m").ravel()
        ds = finite_array("depth", depth, "m").ravel()
        if xs.size != ds.size:
            raise InvalidParameterError(
                "depth", f"{ds.size} values", f"one per position ({xs.size} positions)"
            )
        if xs.size < 2:
            raise InvalidParameterError("x", f"{xs.size} positions", "at least 2")
        order = np.argsort(xs, kind="stable")
        xs, ds = xs[order], ds[order]
        repeated = np.flatnonzero(np.diff(xs) == 0.0)
        if repeated.size:
            raise InvalidParameterError(
                "x", f"{xs[repeated[0]]!r} m twice", "each position measured once"
            )
        if resolution is not None and not (np.isfinite(resolution) and resolution > 0.0):
            raise InvalidParameterError("resolution", resolution, "> 0 m, or None")
        xs.setflags(write=False)
        ds.setflags(write=False)
        object.__setattr__(self, "x", xs)
        object.__setattr__(self, "depth", ds)
        object.__setattr__(self, "resolution", None if resolution is None else float(resolution))
        object.__setattr__(self, "source", str(source))

    @property
    def size(self) -> int:
        """The number of readings."""
        return int(self.x.size)
