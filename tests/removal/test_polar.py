"""Closed-form force and area against independent integrations of the pressure.

``polar.weighted_integral`` integrates the closed radial integral numerically over the angle;
``scipy.integrate.dblquad`` integrates the pressure itself in Cartesian coordinates. Both
cover every surface shape; the closed forms must agree with each.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np
import pytest
from scipy import integrate

from teleosand.removal import Sander, contact_for_offset, polar

SHAPES = {
    "convex": (2.0, 1.33),
    "convex-steep": (20.0, 0.4),
    "sphere": (4.0, 4.0),
    "cylinder": (5.0, 0.0),
    "saddle": (3.0, -2.0),
    "saddle-steep": (10.0, -10.0),
    "concave": (-1.0, -3.0),
    "concave-cylinder": (0.0, -4.0),
    "concave-sphere": (-2.0, -2.0),
}


def offsets(k1: float, k2: float, R: float) -> np.ndarray:
    lo = min(0.0, k2) * R**2 / 2
    hi = max(0.0, k1) * R**2 / 2
    span = max(hi - lo, 1e-4)
    return lo + span * np.array([0.003, 0.1, 0.37, 0.5, 0.77, 0.999, 1.4])


def cartesian_force(
    d: float, k1: float, k2: float, pad: Sander, weight: Callable[[float], float] | None = None
) -> float:
    """The pressure (times ``weight`` of the radius, m) integrated over the pad by
    ``dblquad`` in Cartesian coordinates, N."""
    R = pad.pad_radius

    def p(y: float, x: float) -> float:
        pressure = max(0.0, d - 0.5 * (k2 * x * x + k1 * y * y))
        if weight is None or pressure == 0.0:
            return pressure
        return pressure * weight(math.hypot(x, y))

    # The kink where the pressure reaches zero costs quadpack its error estimate; the
    # comparison below, not quadpack's estimate, is what decides.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        value, _ = integrate.dblquad(
            p,
            -R,
            R,
            lambda x: -math.sqrt(R * R - x * x),
            lambda x: math.sqrt(R * R - x * x),
            epsabs=1e-13 if weight is None else 1e-14,
            epsrel=1e-10,
        )
    return pad.stiffness * value


@pytest.mark.parametrize("shape", SHAPES)
def test_closed_form_matches_polar_quadrature(shape: str, curved_pad: Sander) -> None:
    k1, k2 = SHAPES[shape]
    R, s = curved_pad.pad_radius, curved_pad.stiffness
    for d in offsets(k1, k2, R):
        c = contact_for_offset(d, k1, k2, sander=curved_pad)
        reference = polar.weighted_integral(d, k1, k2, R, s, nodes=96)
        assert c.force == pytest.approx(reference, rel=1e-10, abs=1e-12)
        # area = d(force)/d(offset) / stiffness, by a central difference of the quadrature
        h = 1e-7 * R**2 * (abs(k1) + abs(k2) + 1.0)
        slope = (
            polar.weighted_integral(d + h, k1, k2, R, s, nodes=96)
            - polar.weighted_integral(d - h, k1, k2, R, s, nodes=96)
        ) / (2 * h * s)
        assert c.area == pytest.approx(slope, rel=1e-5, abs=1e-12)


@pytest.mark.parametrize("shape", ["convex", "cylinder", "saddle", "concave"])
def test_closed_form_matches_cartesian_integral(shape: str, curved_pad: Sander) -> None:
    k1, k2 = SHAPES[shape]
    for d in offsets(k1, k2, curved_pad.pad_radius)[1:5]:
        c = contact_for_offset(d, k1, k2, sander=curved_pad)
        assert c.force == pytest.approx(cartesian_force(d, k1, k2, curved_pad), rel=2e-6)


def test_radial_limits_bound_the_contact(curved_pad: Sander) -> None:
    """Sampled pressure is positive exactly between the radial limits."""
    R = curved_pad.pad_radius
    theta = np.linspace(0, 2 * np.pi, 73)
    for k1, k2 in SHAPES.values():
        for d in offsets(k1, k2, R):
            r_in, r_out = polar.radial_limits(theta, d, k1, k2, R)
            r = np.linspace(0, R, 401)[None, :]
            c = 0.5 * (k2 * np.cos(theta) ** 2 + k1 * np.sin(theta) ** 2)[:, None]
            pressure = d - c * r * r
            tol = 1e-12 * R**2 * (abs(k1) + abs(k2))
            between = (r > r_in[:, None] + 1e-9) & (r < r_out[:, None] - 1e-9)
            outside = (r < r_in[:, None] - 1e-9) | (r > r_out[:, None] + 1e-9)
            assert not np.any(between & (pressure < -tol))
            assert not np.any(outside & (pressure > tol))
