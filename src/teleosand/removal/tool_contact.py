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

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from . import _tool_kernels as _tk
from .tool import RotaryMotion, RoundPad, Tool

__all__ = ["PadGeometry", "force_for_mean_rate", "offsets_for_forces", "pad_geometry"]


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


def force_for_mean_rate(g: float, k1: float, k2: float, beta: float, pad: PadGeometry) -> float:
    """Contact force (N) whose contact carries ``g`` of the speed-weighted pressure per area.

    ``g`` is the integral of ``p r^n`` over the contact divided by the contact's area (Pa,
    or Pa m for a rotary tool, ``n = 1``): a removal rate per unit area over Preston's
    coefficient and the speed factor ``c`` (thesis sec. 8.2.7 for any tool). The area is the
    force's derivative in the offset over the stiffness, by central differences.

    Parameters
    ----------
    g : float
        Target, Pa (``n = 0``) or Pa m (``n = 1``), > 0.
    k1, k2 : float
        Principal curvatures, 1/m, ``k1 >= k2``.
    beta : float
        Angle from the k2 principal direction to the pad's length axis, rad.
    pad : PadGeometry

    Examples
    --------
    >>> from teleosand.removal import OrbitalMotion, RectangularPad, Tool
    >>> palm = Tool(RectangularPad(0.1, 0.05), OrbitalMotion(0.001, 1200.0), 672e3, 0.009)
    >>> round(force_for_mean_rate(2000.0, 0.0, 0.0, 0.0, pad_geometry(palm)), 6)  # p * area
    10.0
    """
    A, B, C = _tk.quadric(k1, k2, beta)
    onset, full = _tk.offset_limits(pad.shape, pad.a, pad.b, A, B, C)
    s = pad.stiffness

    def weighted(d: float, n: int) -> float:
        return float(_tk.weighted_force(d, pad.shape, pad.a, pad.b, A, B, C, s, n, k1, k2, beta))

    def excess(d: float) -> float:
        h = 1e-6 * (d - onset)
        area = (weighted(d + h, 0) - weighted(d - h, 0)) / (2.0 * h * s)
        return weighted(d, pad.power) / area - g if area > 0.0 else -g

    scale = max(full - onset, 1e-9)
    step = max(2.0 * g / s, 1e-9) if pad.power == 0 else scale
    hi = onset + step
    while excess(hi) < 0.0:
        hi += step
        step *= 2.0
        if not math.isfinite(hi):  # pragma: no cover - excess grows without bound
            raise ValueError(f"no offset carries {g!r}")
    d = brentq(excess, onset + 1e-9 * scale, hi, xtol=1e-15, rtol=1e-12)
    return weighted(d, 0)
