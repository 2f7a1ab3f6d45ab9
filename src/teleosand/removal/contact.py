"""The contact between a flat, linear-elastic pad and a curved part (thesis sec. 3.4-3.5).

The part under the pad is the quadric ``z = (k2 x^2 + k1 y^2) / 2`` (eq. 3.17) in the pad
frame, x along the direction of minimum curvature; the pressure is
``p = stiffness * max(0, offset - z)`` inside the pad (eqs. 3.18-3.19). This module relates the
contact force to the offset, names the contact case and gives the pressure field; the same
functions serve the law and the simulator, so the two cannot disagree.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..checks import curvature_pair, finite, non_negative
from . import _kernels
from .sander import Sander

__all__ = [
    "Contact",
    "ContactCase",
    "contact_for_force",
    "contact_for_offset",
    "pressure_field",
]


class ContactCase(enum.IntEnum):
    """Which boundary limits the contact region (thesis sec. 3.5).

    The values order the cases by how much of the pad is in contact; ``thesis_code`` gives
    the number the thesis's code (Appendix E) returns for each.
    """

    FLAT = _kernels.FLAT
    """Flat part: the whole pad presses evenly."""
    UNCONSTRAINED = _kernels.UNCONSTRAINED
    """The pressure ellipse lies inside the pad (eq. 3.21); doubly convex parts only."""
    PARTIALLY_CONSTRAINED = _kernels.PARTIAL
    """The pad's rim cuts the contact region but the pad is not full."""
    FULLY_CONSTRAINED = _kernels.FULL
    """The whole pad is in contact (eq. 3.32)."""

    @property
    def thesis_code(self) -> int:
        """The case number of the thesis's ``calculate()``: 0, 1, 3, 2 for this order."""
        return _THESIS_CODES[self]


_THESIS_CODES = {
    ContactCase.FLAT: 0,
    ContactCase.UNCONSTRAINED: 1,
    ContactCase.FULLY_CONSTRAINED: 2,
    ContactCase.PARTIALLY_CONSTRAINED: 3,
}


@dataclass(frozen=True, slots=True)
class Contact:
    """The pad's contact with the part at one force.

    Attributes
    ----------
    force : float
        Contact force, N.
    offset : float
        Compression at the pad centre, m (negative when the centre lifts off a concave or
        saddle-shaped part).
    compression : float
        Maximum pad compression over the contact, m (the thesis's d on convex parts).
    area : float
        Contact area, m^2.
    case : ContactCase
    k1, k2 : float
        Principal curvatures, 1/m.
    """

    force: float
    offset: float
    compression: float
    area: float
    case: ContactCase
    k1: float
    k2: float


def contact_for_offset(offset: float, k1: float, k2: float, *, sander: Sander) -> Contact:
    """The contact at a given centre offset (m).

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> c = contact_for_offset(2e-4, 2.0, 1.33, sander=pad)
    >>> c.case.name, round(c.force, 3)
    ('UNCONSTRAINED', 5.753)
    """
    d = float(finite("offset", offset, "m"))
    c1, c2 = curvature_pair(k1, k2)
    c1, c2 = float(c1), float(c2)
    R, s = sander.pad_radius, sander.stiffness
    force, area = _kernels.force_and_area(d, c1, c2, R, s)
    return Contact(
        force=force,
        offset=max(d, _kernels.min_offset(c2, R)),
        compression=_kernels.max_compression(d, c2, R),
        area=area,
        case=ContactCase(_kernels.classify(d, c1, c2, R)),
        k1=c1,
        k2=c2,
    )


def contact_for_force(force: float, k1: float, k2: float, *, sander: Sander) -> Contact:
    """The contact that carries a given force (N): eqs. 3.30, 3.36, 3.41 inverted.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> c = contact_for_force(26.0, 0.885, 0.59, sander=pad)
    >>> c.case.name, round(c.compression * 1e3, 4)  # mm
    ('PARTIALLY_CONSTRAINED', 0.2839)
    """
    f = float(non_negative("force", force, "N"))
    c1, c2 = curvature_pair(k1, k2)
    d = _kernels.offset_for_force(f, float(c1), float(c2), sander.pad_radius, sander.stiffness)
    return contact_for_offset(d, float(c1), float(c2), sander=sander)


def pressure_field(
    x: Any, y: Any, k1: float, k2: float, offset: float, *, sander: Sander
) -> NDArray[np.float64]:
    """Pad pressure (Pa) at points ``(x, y)`` of the pad frame (m), eq. 3.19.

    ``x`` runs along the k2 principal direction, ``y`` along k1, both from the pad centre;
    points outside the pad carry no pressure. Broadcasts over ``x`` and ``y``.
    """
    xa = np.asarray(x, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    q = 0.5 * (k2 * xa * xa + k1 * ya * ya)
    p = sander.stiffness * np.maximum(offset - q, 0.0)
    return np.where(xa * xa + ya * ya <= sander.pad_radius**2, p, 0.0)
