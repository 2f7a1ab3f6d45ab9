"""Brute-force integrator of a pad cut by a straight edge of the part, for cross-checking.

Stated from first principles and nothing more, as :mod:`gridcheck` states the uncut model:

- part surface ``q(x, y) = (k2 x**2 + k1 y**2) / 2``, x along the k2 principal direction;
- a flat pad disk of radius R at the origin, pressure ``p = K max(0, d - q)`` on the points of
  the disk that are on the part, ``p . n <= e`` with ``n = (cos angle, sin angle)``, and none
  beyond; ``K = pad_modulus / pad_thickness``; the offset ``d`` set by the force;
- travel at ``heading`` from the x axis; the depth at perpendicular offset ``s`` is
  ``kp v / v_l`` times the line integral of the pressure along travel, ``v = E omega_m``; the
  width is the measure of the offsets with removal, the depth its average over them.

Every number is a sum over a fine uniform grid of cells laid along travel and across it: the
force and area are sums of the cells' pressure and of the cells in contact, the line integrals
sums along the grid's rows, the width the number of rows with removal times the spacing. No
closed form and no code of :mod:`teleosand.removal` is used; of the ``Sander`` only the
attributes are read. The grid's error is of the order of its spacing over the pad radius
(about 1e-3 at 2000 cells across), far above the error of the model's quadrature.

Examples
--------
>>> from types import SimpleNamespace
>>> pad = SimpleNamespace(pad_radius=0.0285, eccentricity=0.0047, orbital_speed=350.0,
...                       pad_modulus=672e3, pad_thickness=0.009)
>>> g = EdgeGrid(0.0, 0.0, 0.0, 0.0, 0.0, sander=pad, cells=1000)
>>> half = 3.141592653589793 * 0.0285**2 / 2
>>> abs(g.force(1e-4) / (672e3 / 0.009 * 1e-4 * half) - 1) < 5e-3  # half the pad
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import optimize

Array = NDArray[np.float64]


@dataclass(frozen=True)
class EdgePass:
    """One pass of the brute-force model at one offset."""

    force: float
    offset: float
    area: float
    compression: float
    width: float
    depth: float


class EdgeGrid:
    """The pad's cells on the part, for one surface, heading and edge.

    Parameters
    ----------
    k1, k2 : float
        Principal curvatures, 1/m.
    heading : float
        Direction of travel from the k2 axis, rad.
    distance : float
        Signed distance from the pad centre to the edge, m (positive: centre on the part).
    angle : float
        Direction of the edge's outward normal from the k2 axis, rad.
    sander : object
        ``pad_radius``, ``pad_modulus``, ``pad_thickness``, ``eccentricity``,
        ``orbital_speed`` are read.
    cells : int
        Cells across the pad's diameter, in each direction.
    """

    def __init__(
        self,
        k1: float,
        k2: float,
        heading: float,
        distance: float,
        angle: float,
        *,
        sander: Any,
        cells: int = 2000,
    ) -> None:
        R = float(sander.pad_radius)
        self.R = R
        self.K = float(sander.pad_modulus) / float(sander.pad_thickness)
        self.abrasive = float(sander.eccentricity) * float(sander.orbital_speed)
        self.h = 2.0 * R / cells
        c = -R + self.h * (np.arange(cells) + 0.5)
        along, across = np.meshgrid(c, c, indexing="xy")  # rows: one offset across travel
        tx, ty = math.cos(heading), math.sin(heading)
        x = along * tx - across * ty
        y = along * ty + across * tx
        on_pad = x * x + y * y <= R * R
        on_part = x * math.cos(angle) + y * math.sin(angle) <= distance
        self.mask = on_pad & on_part
        self.q = np.where(self.mask, 0.5 * (k2 * x * x + k1 * y * y), np.inf)
        flat = np.sort(self.q[self.mask])
        self._sorted = flat
        self._cumsum = np.concatenate([[0.0], np.cumsum(flat)])

    def force(self, d: float) -> float:
        """Sum of the cells' pressure times their area at offset ``d``, N."""
        n = int(np.searchsorted(self._sorted, d, side="left"))
        return self.K * self.h * self.h * (n * d - float(self._cumsum[n]))

    def offset_for_force(self, force: float) -> float:
        """The offset at which :meth:`force` equals ``force``, m."""
        lo = float(self._sorted[0])
        hi = float(self._sorted[-1]) + force / (self.K * self.h * self.h * self._sorted.size)
        return float(optimize.brentq(lambda d: self.force(d) - force, lo, hi + 1e-12, xtol=1e-16))

    def at_offset(self, d: float, speed: float, preston: float) -> EdgePass:
        """Force, area, compression, width and average depth of one pass at offset ``d``."""
        p = np.where(self.mask, self.K * np.maximum(d - self.q, 0.0), 0.0)
        pressed = p > 0.0
        lines = p.sum(axis=1) * self.h  # N/m along each row (a line along travel)
        removing = lines > 0.0
        width = float(removing.sum()) * self.h
        depth = preston * self.abrasive / speed * float(lines.sum()) * self.h / width
        return EdgePass(
            force=float(p.sum()) * self.h * self.h,
            offset=d,
            area=float(pressed.sum()) * self.h * self.h,
            compression=float(np.max(np.where(pressed, d - self.q, 0.0))),
            width=width,
            depth=depth if width > 0.0 else 0.0,
        )

    def at_force(self, force: float, speed: float, preston: float) -> EdgePass:
        """:meth:`at_offset` at the offset that carries ``force`` (N)."""
        return self.at_offset(self.offset_for_force(force), speed, preston)
