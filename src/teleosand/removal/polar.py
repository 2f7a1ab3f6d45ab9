"""General semi-analytic contact solver: closed radial integrals, numerical angular quadrature.

In polar coordinates the pressure ``s * max(0, d - c(theta) r^2)`` with
``c = (k2 cos^2 + k1 sin^2) / 2`` has, at every angle, a contact interval in ``r`` and a
closed-form radial integral. Integrating that over the angle with Gauss-Legendre quadrature,
split where the pad's rim enters or leaves the contact, works for every surface shape and for
integrands the closed forms do not cover (a radius-dependent abrasive speed). The law uses the
closed forms in :mod:`._kernels`; this solver cross-checks them and serves the speed models
that weight the pad.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["radial_limits", "weighted_integral"]

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(48)


def radial_limits(
    theta: NDArray[np.float64], d: float, k1: float, k2: float, R: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Inner and outer contact radius (m) along each polar angle; equal where no contact."""
    c = 0.5 * (k2 * np.cos(theta) ** 2 + k1 * np.sin(theta) ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        edge = np.sqrt(np.clip(np.where(c != 0.0, d / c, np.inf), 0.0, R * R))
    # c > 0: the pressure vanishes beyond sqrt(d / c); c < 0: below it (only when d < 0).
    r_out = np.where(c > 0.0, edge, np.where((c < 0.0) | (d >= 0.0), R, 0.0))
    r_in = np.where((c < 0.0) & (d < 0.0), edge, 0.0)
    return r_in, np.maximum(r_out, r_in)


def _breakpoints(d: float, k1: float, k2: float, R: float) -> list[float]:
    """Angles in [0, pi/2] where the rim enters or leaves the contact."""
    rho = 2.0 * d / (R * R)
    points = [0.0, 0.5 * np.pi]
    if k1 > k2 and k2 < rho < k1:
        points.insert(1, float(np.arctan2(np.sqrt(rho - k2), np.sqrt(k1 - rho))))
    if k1 > 0.0 > k2:  # where the surface's height changes sign (saddle asymptotes)
        points.append(float(np.arctan(np.sqrt(-k2 / k1))))
    return sorted(set(points))


def weighted_integral(
    d: float,
    k1: float,
    k2: float,
    R: float,
    stiffness: float,
    weight: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
    *,
    nodes: int = 48,
) -> float:
    """Integral of ``pressure * weight(r)`` over the pad, for offset ``d`` (m).

    With no ``weight`` this is the contact force (N). ``weight`` is a function of the radius
    (m), such as the orbit-averaged abrasive speed of a rotating pad.
    """
    if nodes == 48:
        x, w = _NODES, _WEIGHTS
    else:
        x, w = np.polynomial.legendre.leggauss(nodes)
    total = 0.0
    bps = _breakpoints(d, k1, k2, R)
    for a, b in itertools.pairwise(bps):
        theta = 0.5 * (b - a) * x + 0.5 * (a + b)
        r_in, r_out = radial_limits(theta, d, k1, k2, R)
        c = 0.5 * (k2 * np.cos(theta) ** 2 + k1 * np.sin(theta) ** 2)
        if weight is None:
            radial = (d * (r_out**2 - r_in**2) / 2.0) - c * (r_out**4 - r_in**4) / 4.0
        else:
            r = 0.5 * (r_out - r_in)[:, None] * x[None, :] + 0.5 * (r_out + r_in)[:, None]
            integrand = (d - c[:, None] * r * r) * weight(r) * r
            radial = 0.5 * (r_out - r_in) * (integrand @ w)
        total += 0.5 * (b - a) * float(np.dot(w, radial))
    return 4.0 * stiffness * max(total, 0.0)
