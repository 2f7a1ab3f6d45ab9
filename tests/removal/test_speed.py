"""Abrasive-speed models against quadrature of their defining integrals (thesis sec. 3.3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate
from scipy.special import ellipe

from teleosand.removal import (
    EllipticSpeed,
    OrbitSpeed,
    PadRotationSpeed,
    Sander,
    depth_for_force,
    force_for_depth,
    mean_circle_speed,
)


def eq_3_12(omega: float, E: float, v_l: float) -> float:
    """Mean of |v_s(t) + v_l| over one orbit, by quadrature of eq. 3.11."""
    period = 2 * math.pi / omega

    def speed(t: float) -> float:
        return math.hypot(E * omega * math.sin(omega * t) + v_l, E * omega * math.cos(omega * t))

    return integrate.quad(speed, 0, period, epsabs=0, epsrel=1e-13, limit=200)[0] / period


def eq_3_13(omega: float, E: float, v_l: float) -> float:
    """Eq. 3.13 as printed (scipy's ellipe takes the parameter m)."""
    a, b = v_l - omega * E, omega * E + v_l
    return (
        abs(a) * ellipe(-4 * omega * E * v_l / a**2) + abs(b) * ellipe(4 * omega * E * v_l / b**2)
    ) / math.pi


@pytest.mark.parametrize("v_l", [0.0, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0])
def test_elliptic_speed_is_eq_3_13_and_eq_3_12(v_l: float, curved_pad: Sander) -> None:
    v = EllipticSpeed().mean_speed(curved_pad, v_l)
    assert v == pytest.approx(eq_3_12(350.0, 0.0047, v_l), rel=1e-12)
    if v_l not in (0.0, 350.0 * 0.0047):
        assert v == pytest.approx(eq_3_13(350.0, 0.0047, v_l), rel=1e-12)


def test_elliptic_speed_where_eq_3_13_has_zero_times_infinity(curved_pad: Sander) -> None:
    v_l = curved_pad.orbit_speed  # travel speed equal to the orbit speed
    assert EllipticSpeed().mean_speed(curved_pad, v_l) == pytest.approx(
        eq_3_12(350.0, 0.0047, v_l), rel=1e-12
    )


@pytest.mark.parametrize(("v_l", "percent"), [(0.1, -0.09), (0.2, -0.37), (0.3, -0.83)])
def test_orbit_speed_error_against_exact(v_l: float, percent: float, curved_pad: Sander) -> None:
    """DESIGN.md: v = E omega_m is off by -0.09 %, -0.37 %, -0.83 % at 0.1, 0.2, 0.3 m/s."""
    ratio = OrbitSpeed().mean_speed(curved_pad, v_l) / EllipticSpeed().mean_speed(curved_pad, v_l)
    assert 100 * (ratio - 1) == pytest.approx(percent, abs=0.006)


def test_mean_circle_speed_broadcasts() -> None:
    a = np.array([1.0, 2.0, 0.0])
    out = mean_circle_speed(a, 1.0)
    assert out.shape == (3,)
    assert out[2] == pytest.approx(1.0)


def test_pad_rotation_lowers_speed_by_1_2_percent_with_poirees_numbers() -> None:
    """Sec. 3.3.1: R = 44 mm, E = 5 mm, 5946 rpm orbit, 211 rpm pad (DESIGN.md: 1.2 %)."""
    pad = Sander(0.044, 0.005, 5946 * 2 * math.pi / 60, 672e3, 0.009)
    model = PadRotationSpeed(211 * 2 * math.pi / 60)
    pad_mean = model.mean_speed(pad, 0.0)
    # independent: area average over the disk of the time average of eq. 3.8
    omega_p, omega_m, E, R = 211 * math.pi / 30, 5946 * math.pi / 30, 0.005, 0.044

    def v_s(t: float, r: float) -> float:
        return math.sqrt(
            max(
                0.0,
                r * r * omega_p**2
                + E * E * omega_m**2
                + 2 * r * E * omega_p * omega_m * math.cos(t),
            )
        )

    inner = integrate.dblquad(
        lambda t, r: v_s(t, r) * r, 0, R, 0, 2 * math.pi, epsabs=0, epsrel=1e-11
    )[0]
    reference = inner / (2 * math.pi) * 2 / R**2
    assert pad_mean == pytest.approx(reference, rel=1e-9)
    assert 100 * (1 - E * omega_m / pad_mean) == pytest.approx(1.2, abs=0.05)
    # on a flat part the contact-weighted mean is the pad mean
    assert model.contact_weighted_speed(pad, 0.1, 0.0, 0.0, 1e-4) == pytest.approx(
        pad_mean, rel=1e-9
    )


def test_law_with_pad_rotation_round_trips(curved_pad: Sander) -> None:
    model = PadRotationSpeed(22.0)
    for k1, k2, phi in [(0.0, 0.0, 0.0), (2.0, 1.33, 1.2), (1.328, 0.855, 0.4), (3.0, -2.0, 0.7)]:
        r = force_for_depth(
            10e-6, 0.12, k1, k2, phi, sander=curved_pad, preston=1.362e-9, speed_model=model
        )
        back = depth_for_force(
            r.force, 0.12, k1, k2, phi, sander=curved_pad, preston=1.362e-9, speed_model=model
        )
        assert back.depth == pytest.approx(10e-6, rel=1e-10)
        plain = force_for_depth(10e-6, 0.12, k1, k2, phi, sander=curved_pad, preston=1.362e-9)
        assert r.force < plain.force  # a faster abrasive needs less force
