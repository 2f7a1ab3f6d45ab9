"""Parts to be sanded: their size and the principal curvatures at every point.

A part is a rectangle ``length x width`` (m) in its own coordinates, x along the length and
centred on the origin; the grid of the simulator covers it. Its ends, ``x = +-length / 2``,
are straight edges across the part that a pad may hang over (:meth:`Part.end_distance`); its
sides are not. What the removal model needs of
the surface is the local quadric under the pad (thesis eq. 3.17): the principal curvatures
``k1 >= k2`` (1/m, positive where convex) and the principal directions at the pad centre.
Lengths along the surface are taken equal to lengths in the part's (x, y) coordinates: the
parts of the thesis have radii of curvature of 0.5 m or more, so over the pad the difference
is below 0.1 %.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..checks import positive, scalar

__all__ = [
    "ConstantCurvaturePart",
    "Curvature",
    "FlatPart",
    "Part",
    "VariableCurvaturePart",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Curvature:
    """Principal curvatures and directions at points of a part.

    Attributes
    ----------
    k1, k2 : ndarray
        Principal curvatures, 1/m, ``k1 >= k2``.
    k2_direction : ndarray
        Unit vector of the ``k2`` principal direction in part coordinates, shape
        ``(..., 2)``; the ``k1`` direction is this vector turned by +90 degrees.
    """

    k1: Array
    k2: Array
    k2_direction: Array

    @property
    def k1_direction(self) -> Array:
        """Unit vector of the ``k1`` principal direction, shape ``(..., 2)``."""
        d = self.k2_direction
        return np.stack([0.0 - d[..., 1], d[..., 0]], axis=-1)


def _axis(angle: float) -> tuple[float, float]:
    """Unit vector at ``angle`` (rad), exact along the coordinate axes."""
    c, s = math.cos(angle), math.sin(angle)
    # cos(pi/2) is 6e-17, not 0: snap so that axis-aligned parts rotate grid offsets exactly.
    return (0.0 if abs(c) < 1e-15 else c, 0.0 if abs(s) < 1e-15 else s)


def _principal(kx: Array, ky: Array, axis: tuple[float, float]) -> tuple[Array, Array, Array]:
    """k1, k2 and the k2 direction from normal curvatures along ``axis`` and across it."""
    along = np.broadcast_to(np.asarray(axis, dtype=np.float64), (*kx.shape, 2))
    across = np.stack([0.0 - along[..., 1], along[..., 0]], axis=-1)  # 0.0 - 0.0 is +0.0
    k2_along = (kx <= ky)[..., None]  # the flatter direction is the k2 axis
    return np.maximum(kx, ky), np.minimum(kx, ky), np.where(k2_along, along, across)


class Part(ABC):
    """A part of size ``length x width`` (m) centred on the origin, x along the length."""

    length: float
    width: float

    @abstractmethod
    def curvature(self, x: Any, y: Any) -> Curvature:
        """Principal curvatures (1/m) and directions at points ``(x, y)`` (m); broadcasts."""

    @property
    @abstractmethod
    def constant_curvature(self) -> bool:
        """Whether the curvature is the same everywhere."""

    @property
    def label(self) -> str:
        """A short description for tables and figure titles."""
        return f"{type(self).__name__} {self.length * 1e3:g} x {self.width * 1e3:g} mm"

    def _check_extent(self) -> None:
        """Validate ``length`` and ``width`` in ``__post_init__`` (frozen dataclasses)."""
        object.__setattr__(self, "length", positive("part.length", self.length, "m"))
        object.__setattr__(self, "width", positive("part.width", self.width, "m"))

    def contains(
        self, x: Any, y: Any, margin: float = 0.0, overhang: float = 0.0
    ) -> NDArray[np.bool_]:
        """Whether the disk of radius ``margin`` (m) around each ``(x, y)`` is on the part.

        ``overhang`` is the share of the disk's diameter (0 to 1) that may lie beyond the
        part's ends, ``x = +-length / 2``; across the part the whole disk must be on it.

        Examples
        --------
        >>> part = FlatPart(0.3, 0.06)
        >>> bool(part.contains(0.135, 0.0, margin=0.0285))  # 13.5 mm over the end
        False
        >>> bool(part.contains(0.135, 0.0, margin=0.0285, overhang=0.3))  # 17.1 mm allowed
        True
        """
        xa, ya = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        tol = 1e-9 * max(self.length, self.width)  # forgive rounding of "edge-to-edge" paths
        reach = margin - 2.0 * margin * overhang  # how far past the centre the disk must fit
        return (np.abs(xa) + reach <= 0.5 * self.length + tol) & (
            np.abs(ya) + margin <= 0.5 * self.width + tol
        )

    def end_distance(self, x: Any) -> NDArray[np.float64]:
        """Signed distance (m) from ``x`` to the nearer end of the part, positive on it.

        The ends are the straight edges ``x = +-length / 2`` across the part; the outward
        normal of the nearer one is ``(sign(x), 0)`` (``+x`` at ``x = 0``).

        Examples
        --------
        >>> FlatPart(0.3, 0.06).end_distance([-0.16, 0.0, 0.14]).round(3).tolist()
        [-0.01, 0.15, 0.01]
        """
        return np.asarray(0.5 * self.length - np.abs(np.asarray(x, dtype=np.float64)))


@dataclass(frozen=True, slots=True)
class FlatPart(Part):
    """A flat part (thesis sec. 4.1).

    Parameters
    ----------
    length, width : float
        Size along x and y, m.

    Examples
    --------
    >>> c = FlatPart(0.3, 0.09).curvature(0.0, 0.0)
    >>> float(c.k1), float(c.k2)
    (0.0, 0.0)
    """

    length: float
    width: float

    def __post_init__(self) -> None:
        self._check_extent()

    @property
    def constant_curvature(self) -> bool:
        return True

    @property
    def label(self) -> str:
        return f"flat {self.length * 1e3:g} x {self.width * 1e3:g} mm"

    def curvature(self, x: Any, y: Any) -> Curvature:
        shape = np.broadcast_shapes(np.shape(x), np.shape(y))
        zero = np.zeros(shape)
        k2_dir = np.broadcast_to(np.array([1.0, 0.0]), (*shape, 2)).copy()
        return Curvature(zero, zero.copy(), k2_dir)


@dataclass(frozen=True, slots=True)
class ConstantCurvaturePart(Part):
    """A part of constant curvature, e.g. the doubly convex parts of thesis sec. 4.2-4.4.

    Parameters
    ----------
    length, width : float
        Size along x and y, m.
    kx, ky : float
        Normal curvatures, 1/m, along the direction at ``axis_angle`` from the x axis and
        across it (the thesis's "curvature in the x axis" and "in the y axis" when
        ``axis_angle`` is 0). These are the principal curvatures; positive is convex.
    axis_angle : float
        Angle from the part's x axis to the direction of ``kx``, rad. Turning the principal
        axes against the length lets a pass along x travel at any heading.

    Examples
    --------
    >>> c = ConstantCurvaturePart(0.25, 0.06, kx=2.0, ky=1.33).curvature(0.0, 0.0)
    >>> float(c.k1), float(c.k2), c.k2_direction.tolist()  # k2 = 1.33 lies along y
    (2.0, 1.33, [0.0, 1.0])
    """

    length: float
    width: float
    kx: float
    ky: float
    axis_angle: float = 0.0

    def __post_init__(self) -> None:
        self._check_extent()
        object.__setattr__(self, "kx", scalar("part.kx", self.kx, "1/m"))
        object.__setattr__(self, "ky", scalar("part.ky", self.ky, "1/m"))
        object.__setattr__(self, "axis_angle", scalar("part.axis_angle", self.axis_angle, "rad"))

    @property
    def constant_curvature(self) -> bool:
        return True

    @property
    def label(self) -> str:
        turned = f", axes at {math.degrees(self.axis_angle):g} deg" if self.axis_angle else ""
        return (
            f"curved {self.length * 1e3:g} x {self.width * 1e3:g} mm, "
            f"k = ({self.kx:g}, {self.ky:g}) 1/m{turned}"
        )

    def curvature(self, x: Any, y: Any) -> Curvature:
        shape = np.broadcast_shapes(np.shape(x), np.shape(y))
        k1, k2, k2_dir = _principal(
            np.full(shape, self.kx), np.full(shape, self.ky), _axis(self.axis_angle)
        )
        return Curvature(k1, k2, k2_dir)


@dataclass(frozen=True, slots=True)
class VariableCurvaturePart(Part):
    """A part whose curvature grows along its length, lower on the left (thesis Fig. 6.1).

    The thesis shows this part (sec. 6.1) but gives no formula. The choice made here: the
    normal curvatures along x and across it blend from ``(kx_left, ky_left)`` at
    ``x = -length/2`` to ``(kx_right, ky_right)`` at ``x = +length/2`` by a raised cosine,

        k(x) = k_left + (k_right - k_left) * (1 - cos(pi * xi)) / 2,  xi = x / length + 1/2,

    smooth, monotonic and flat at both ends; the curvature does not depend on y and the
    principal directions stay along x and y. The defaults run from the fully constrained part
    of sec. 4.4 (0.885, 0.59) to the unconstrained part of sec. 4.2 (2, 1.33), so that one
    pass at constant depth meets every convex contact case.

    Parameters
    ----------
    length, width : float
        Size along x and y, m.
    kx_left, ky_left, kx_right, ky_right : float
        Normal curvatures along x and along y at the two ends, 1/m.

    Examples
    --------
    >>> part = VariableCurvaturePart(0.25, 0.06)
    >>> c = part.curvature([-0.125, 0.0, 0.125], 0.0)
    >>> c.k1.round(4).tolist(), c.k2.round(4).tolist()
    ([0.885, 1.4425, 2.0], [0.59, 0.96, 1.33])
    """

    length: float
    width: float
    kx_left: float = 0.885
    ky_left: float = 0.59
    kx_right: float = 2.0
    ky_right: float = 1.33

    def __post_init__(self) -> None:
        self._check_extent()
        for name in ("kx_left", "ky_left", "kx_right", "ky_right"):
            object.__setattr__(self, name, scalar(f"part.{name}", getattr(self, name), "1/m"))

    @property
    def constant_curvature(self) -> bool:
        return self.kx_left == self.kx_right and self.ky_left == self.ky_right

    @property
    def label(self) -> str:
        return (
            f"variable {self.length * 1e3:g} x {self.width * 1e3:g} mm, "
            f"k = ({self.kx_left:g}, {self.ky_left:g}) to ({self.kx_right:g}, "
            f"{self.ky_right:g}) 1/m"
        )

    def blend(self, x: Any) -> Array:
        """The raised-cosine weight of the right-hand curvatures at ``x`` (m), 0 to 1."""
        xi = np.clip(np.asarray(x, dtype=np.float64) / self.length + 0.5, 0.0, 1.0)
        return np.asarray(0.5 * (1.0 - np.cos(np.pi * xi)))

    def curvature(self, x: Any, y: Any) -> Curvature:
        shape = np.broadcast_shapes(np.shape(x), np.shape(y))
        b = np.broadcast_to(self.blend(x), shape)
        kx = self.kx_left + (self.kx_right - self.kx_left) * b
        ky = self.ky_left + (self.ky_right - self.ky_left) * b
        k1, k2, k2_dir = _principal(kx, ky, (1.0, 0.0))
        return Curvature(k1, k2, k2_dir)
