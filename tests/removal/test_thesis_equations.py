"""The law against the thesis's own equations where they are exact (ch. 3, App. E).

The thesis formulas are written out here from the printed equations, so that a change in the
law that departs from them fails; the partially constrained case with ``width="thesis"`` is
checked against the thesis's model solved by a separate high-precision root finder.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest
from scipy.optimize import brentq

from teleosand.removal import ContactCase, Sander, depth_for_force, force_for_depth

# These tests check the model's mathematics over its whole domain, within the pad model's
# compression bound or beyond it (tests/removal/test_validity.py checks the bound): flag
# results beyond it, never refuse them.
force_for_depth = partial(force_for_depth, beyond_model="flag")
depth_for_force = partial(depth_for_force, beyond_model="flag")

KP = 1.362e-9


def thesis_flat_force(h: float, v: float, pad: Sander) -> float:
    """Eq. 3.46."""
    return 2 * h * pad.pad_radius * v / (pad.eccentricity * pad.orbital_speed * KP)


def thesis_ws(k1: float, k2: float, phi: float) -> float:
    """Eq. 3.27."""
    return 2 * math.sqrt(2 * (math.sin(phi) ** 2 / k2 + math.cos(phi) ** 2 / k1))


def thesis_unconstrained(
    h: float, v: float, k1: float, k2: float, phi: float, pad: Sander
) -> tuple[float, float]:
    """Eqs. 3.47 then 3.30: (force, d)."""
    s = pad.stiffness
    d = (
        h
        * thesis_ws(k1, k2, phi)
        * v
        * math.sqrt(k1 * k2)
        / (pad.eccentricity * pad.orbital_speed * s * math.pi * KP)
    ) ** (2 / 3)
    return s * math.pi * d**2 / math.sqrt(k1 * k2), d


def thesis_full_d(f: float, k1: float, k2: float, pad: Sander) -> float:
    """Eq. 3.48."""
    R = pad.pad_radius
    return f / (pad.stiffness * math.pi * R**2) + R**2 * (k1 + k2) / 8


def thesis_partial_force(d: float, k1: float, k2: float, pad: Sander) -> float:
    """Eqs. 3.41 with 3.45."""
    R, s = pad.pad_radius, pad.stiffness
    th = math.atan(math.sqrt((R**2 * k2 - 2 * d) / (2 * d - R**2 * k1)))
    return s * (
        2 * d**2 / math.sqrt(k1 * k2) * (math.pi / 2 - math.atan(math.sqrt(k1 / k2) * math.tan(th)))
        + 2 * d * R**2 * th
        - R**4 / 4 * k2 * (th + math.sin(2 * th) / 2)
        - R**4 / 4 * k1 * (th - math.sin(2 * th) / 2)
    )


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


@pytest.mark.parametrize(("h", "v"), [(1e-6, 0.01), (10e-6, 0.1), (20e-6, 0.3), (3.7e-6, 0.217)])
def test_flat_reproduces_eq_3_46(h: float, v: float, flat_pad: Sander) -> None:
    r = force_for_depth(h, v, 0.0, 0.0, 0.3, sander=flat_pad, preston=KP)
    assert r.case is ContactCase.FLAT
    assert rel(r.force, thesis_flat_force(h, v, flat_pad)) <= 1e-12
    assert r.width == pytest.approx(2 * flat_pad.pad_radius, rel=1e-15)


def test_unconstrained_reproduces_eqs_3_47_and_3_30(curved_pad: Sander) -> None:
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(400):
        k1, k2 = sorted(rng.uniform(0.5, 20.0, 2), reverse=True)
        h, v, phi = rng.uniform(1e-6, 20e-6), rng.uniform(0.01, 0.3), rng.uniform(0, 2 * np.pi)
        f, d = thesis_unconstrained(h, v, k1, k2, phi, curved_pad)
        if curved_pad.pad_radius < math.sqrt(2 * d / k2):  # eq. 3.21 fails: not this case
            continue
        r = force_for_depth(h, v, k1, k2, phi, sander=curved_pad, preston=KP)
        assert r.case is ContactCase.UNCONSTRAINED
        assert rel(r.force, f) <= 1e-12
        assert rel(r.compression, d) <= 1e-12
        assert rel(r.width, math.sqrt(d) * thesis_ws(k1, k2, phi)) <= 1e-12
        checked += 1
    assert checked > 100


def test_fully_constrained_reproduces_eqs_3_46_and_3_48(curved_pad: Sander) -> None:
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(400):
        k1, k2 = sorted(rng.uniform(0.0, 1.5, 2), reverse=True)
        h, v, phi = rng.uniform(1e-6, 20e-6), rng.uniform(0.01, 0.3), rng.uniform(0, 2 * np.pi)
        f = thesis_flat_force(h, v, curved_pad)
        d = thesis_full_d(f, k1, k2, curved_pad)
        if curved_pad.pad_radius > math.sqrt(2 * d / k1):  # eq. 3.32 fails
            continue
        r = force_for_depth(h, v, k1, k2, phi, sander=curved_pad, preston=KP)
        assert r.case is ContactCase.FULLY_CONSTRAINED
        assert rel(r.force, f) <= 1e-12
        assert rel(r.compression, d) <= 1e-12
        checked += 1
    assert checked > 100


def test_partial_force_matches_eq_3_41(curved_pad: Sander) -> None:
    """The general closed form equals the thesis's partially constrained force."""
    R = curved_pad.pad_radius
    for k1, k2 in [(2.0, 1.33), (1.328, 0.855), (0.885, 0.59), (15.0, 0.4)]:
        for frac in (0.01, 0.3, 0.7, 0.99):
            d = R**2 * (k2 + frac * (k1 - k2)) / 2
            r = depth_for_force(
                thesis_partial_force(d, k1, k2, curved_pad),
                0.1,
                k1,
                k2,
                sander=curved_pad,
                preston=KP,
            )
            assert r.case is ContactCase.PARTIALLY_CONSTRAINED
            assert rel(r.compression, d) <= 1e-11


@pytest.mark.parametrize("phi", [0.0, 0.4, math.pi / 2, 2.2])
def test_thesis_width_reproduces_the_thesis_partial_model(phi: float, curved_pad: Sander) -> None:
    """``width="thesis"``: eq. 3.49 solved exactly, i.e. depth(d) with min(2R, sqrt(d) w_s)."""
    R, k1, k2 = curved_pad.pad_radius, 1.328, 0.855
    ev = curved_pad.eccentricity * curved_pad.orbital_speed
    for h, v in [(12e-6, 0.08), (12e-6, 0.13), (13e-6, 0.1)]:

        def error(d: float, h: float = h, v: float = v) -> float:
            w = min(2 * R, math.sqrt(d) * thesis_ws(k1, k2, phi))
            return KP * ev * thesis_partial_force(d, k1, k2, curved_pad) / (w * v) - h

        lo, hi = R**2 * k2 / 2 * (1 + 1e-12), R**2 * k1 / 2 * (1 - 1e-12)
        if error(lo) > 0 or error(hi) < 0:
            continue
        d = brentq(error, lo, hi, xtol=1e-18, rtol=1e-15)
        r = force_for_depth(h, v, k1, k2, phi, sander=curved_pad, preston=KP, width="thesis")
        assert r.case is ContactCase.PARTIALLY_CONSTRAINED
        assert rel(r.compression, d) <= 1e-10
        assert rel(r.force, thesis_partial_force(d, k1, k2, curved_pad)) <= 1e-10


def test_exact_and_thesis_width_agree_on_principal_headings(curved_pad: Sander) -> None:
    for phi in (0.0, math.pi / 2, math.pi, 3 * math.pi / 2):
        a = force_for_depth(12e-6, 0.13, 1.328, 0.855, phi, sander=curved_pad, preston=KP)
        b = force_for_depth(
            12e-6, 0.13, 1.328, 0.855, phi, sander=curved_pad, preston=KP, width="thesis"
        )
        assert rel(a.force, b.force) <= 1e-10


def test_thesis_width_overestimates_at_intermediate_headings(curved_pad: Sander) -> None:
    """DESIGN.md: min(2R, sqrt(d) w_s) is too wide off the principal directions."""
    R = curved_pad.pad_radius
    k2 = 0.5
    for ratio, excess in [
        (1.5, 0.0045),
        (2, 0.015),
        (3, 0.035),
        (5, 0.078),
        (10, 0.16),
        (30, 0.37),
    ]:
        k1 = ratio * k2
        worst = 0.0
        for frac in np.linspace(0.01, 0.99, 60):
            d = R**2 * (k2 + frac * (k1 - k2)) / 2
            f = thesis_partial_force(d, k1, k2, curved_pad)
            for phi in np.linspace(0, math.pi / 2, 91):
                exact = depth_for_force(f, 0.1, k1, k2, phi, sander=curved_pad, preston=KP)
                thesis = depth_for_force(
                    f, 0.1, k1, k2, phi, sander=curved_pad, preston=KP, width="thesis"
                )
                worst = max(worst, thesis.width / exact.width)
        assert worst - 1 == pytest.approx(excess, rel=0.12)
