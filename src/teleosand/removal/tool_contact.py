"""The contact of any :class:`~.tool.Tool` for given forces: the pad's offset, sample by sample.

The simulator needs, for each force, the offset ``d`` of the pad at which the pressure
``s * max(0, d - q)`` over the pad's own shape carries that force. It is read off the law
itself (:func:`~teleosand.removal._tool_kernels.law` from the force), whose compression plus
the onset of contact (the lowest point of the part under the pad) is the offset, so that the
depth the simulator removes and the depth the law promises rest on one contact model.

Angles are the law's: ``heading`` from the k2 principal direction to the travel, ``alpha``
from the travel to the pad's length axis (rad); the part under the pad is the quadric turned
by ``heading + alpha``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from . import _tool_kernels as _tk
from .tool import RotaryMotion, RoundPad, Tool

__all__ = ["PadGeometry", "offsets_for_forces", "pad_geometry"]


@dataclass(frozen=True, slots=True)
class PadGeometry:
    """A tool's pad as the kernels see it.

    Attributes
    ----------
    shape : int
        ``0`` round, ``1`` rectangular (the kernels' ``ROUND`` and ``RECT``).
    a, b : float
        Radius and radius (round), or half-length along the pad's length axis and
        half-width across it (rectangular), m.
    power : int
        ``n`` of the abrasive speed ``c r^n``: 1 for a rotary tool, 0 otherwise.
    stiffness : float
        Pressure per unit compression, Pa/m.

    Examples
    --------
    >>> from teleosand.removal import RectangularPad, RotaryMotion, Tool
    >>> pad_geometry(Tool(RectangularPad(0.1, 0.06), RotaryMotion(200.0), 672e3, 0.009))
    PadGeometry(shape=1, a=0.05, b=0.03, power=1, stiffness=74666666.66666667)
    """

    shape: int
    a: float
    b: float
    power: int
    stiffness: float


def pad_geometry(tool: Tool) -> PadGeometry:
    """The :class:`PadGeometry` of ``tool``."""
    shape = tool.shape
    power = 1 if isinstance(tool.kind, RotaryMotion) else 0
    if isinstance(shape, RoundPad):
        return PadGeometry(_tk.ROUND, shape.radius, shape.radius, power, tool.stiffness)
    return PadGeometry(_tk.RECT, 0.5 * shape.length, 0.5 * shape.width, power, tool.stiffness)


@numba.njit(cache=True, nogil=True)
def _offsets(
    force: np.ndarray, k1: np.ndarray, k2: np.ndarray, heading: np.ndarray,
    alpha: np.ndarray, shape: int, a: float, b: float, s: float, n: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    m = force.size
    offset = np.empty(m)
    compression = np.empty(m)
    case = np.empty(m, dtype=np.int8)
    for k in range(m):
        A, B, C = _tk.quadric(k1[k], k2[k], heading[k] + alpha[k])
        onset, _ = _tk.offset_limits(shape, a, b, A, B, C)
        _, comp, _, _, c, _ = _tk.law(
            force[k], True, shape, a, b, k1[k], k2[k], s, n, heading[k], alpha[k]
        )
        offset[k] = onset + comp
        compression[k] = comp
        case[k] = c
    return offset, compression, case


def offsets_for_forces(
    force: NDArray[np.float64],
    k1: NDArray[np.float64],
    k2: NDArray[np.float64],
    heading: NDArray[np.float64],
    alpha: NDArray[np.float64],
    pad: PadGeometry,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int8]]:
    """Offset, compression and contact case of the pad under each force.

    Parameters
    ----------
    force : ndarray
        Contact forces, N, >= 0 (checked by the caller).
    k1, k2 : ndarray
        Principal curvatures under the pad centre, 1/m, ``k1 >= k2``.
    heading : ndarray
        Angle from the k2 principal direction to the travel, rad.
    alpha : ndarray
        Angle from the travel to the pad's length axis, rad.
    pad : PadGeometry

    Returns
    -------
    offset : ndarray
        ``d`` of the pressure ``s * max(0, d - q)``, m (negative where the part is concave
        under the pad's centre and the rim carries the load).
    compression : ndarray
        The pad's largest compression, ``d`` less the onset of contact, m.
    case : ndarray
        :class:`~teleosand.removal.ContactCase` values, int8.

    Examples
    --------
    >>> from teleosand.removal import OrbitalMotion, RectangularPad, Tool
    >>> palm = Tool(RectangularPad(0.114, 0.102), OrbitalMotion(0.0008, 1466.0), 672e3, 0.009)
    >>> one = np.ones(1)
    >>> d, comp, case = offsets_for_forces(20.0 * one, 0 * one, 0 * one, 0 * one, 0 * one,
    ...                                    pad_geometry(palm))
    >>> round(float(d[0]) * 1e6, 3)  # um: F / (s * area) on a flat part
    23.036
    """
    f, c1, c2, psi, al = (
        np.ascontiguousarray(v, dtype=np.float64) for v in (force, k1, k2, heading, alpha)
    )
    offset, compression, case = _offsets(
        f, c1, c2, psi, al, pad.shape, pad.a, pad.b, pad.stiffness, pad.power
    )
    return offset, compression, case
