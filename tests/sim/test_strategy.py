"""Strategies: constant force, depth control (the law) and constant removal rate per area."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.removal import (
    EllipticSpeed,
    OrbitSpeed,
    Preston,
    Sander,
    contact_for_force,
    force_for_depth,
)
from teleosand.sim import ConstantForce, ConstantRemovalRate, DepthControl, ToolState


def _state(speed: float, k1: float, k2: float, heading: float = math.pi / 2) -> ToolState:
    return ToolState(*(np.array([v], dtype=float) for v in (speed, k1, k2, heading)))


def test_constant_force_is_constant(curved_pad: Sander, preston: Preston) -> None:
    s = ToolState(*(np.linspace(0.0, 1.0, 4) for _ in range(4)))
    f = ConstantForce(18.5).forces(s, sander=curved_pad, preston=preston, speed_model=OrbitSpeed())
    assert f.tolist() == [18.5] * 4


def test_depth_control_is_the_law(curved_pad: Sander, preston: Preston) -> None:
    speeds = np.array([0.0, 0.05, 0.1, 0.13])
    s = ToolState(speeds, np.full(4, 1.328), np.full(4, 0.855), np.full(4, 0.7))
    model = EllipticSpeed()
    f = DepthControl(12e-6, "thesis").forces(
        s, sander=curved_pad, preston=preston, speed_model=model
    )
    law = force_for_depth(
        12e-6,
        speeds,
        1.328,
        0.855,
        0.7,
        sander=curved_pad,
        preston=preston,
        speed_model=model,
        width="thesis",
    )
    np.testing.assert_array_equal(f, law.force)
    assert f[0] == 0.0  # at rest the law asks for nothing


@settings(max_examples=40, deadline=None)
@given(
    k1=st.floats(0.0, 5.0),
    ratio=st.floats(-1.0, 1.0),
    rate=st.floats(5e-6, 80e-6),
)
def test_removal_rate_holds_the_mean_contact_pressure(k1: float, ratio: float, rate: float) -> None:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    kp = 1.362e-9
    k2 = ratio * k1
    f = ConstantRemovalRate(rate).forces(
        _state(0.1, k1, k2), sander=pad, preston=Preston(kp), speed_model=OrbitSpeed()
    )
    c = contact_for_force(float(f[0]), k1, k2, sander=pad)
    # Removal rate per unit area: k_p v F / A (thesis sec. 8.2.7).
    assert kp * pad.orbit_speed * c.force / c.area == pytest.approx(rate, rel=1e-9)


def test_removal_rate_on_a_flat_part_is_a_constant_force(
    flat_pad: Sander, preston: Preston
) -> None:
    s = ToolState(np.array([0.0, 0.1, 0.2]), np.zeros(3), np.zeros(3), np.full(3, 1.0))
    f = ConstantRemovalRate(30e-6).forces(
        s, sander=flat_pad, preston=preston, speed_model=OrbitSpeed()
    )
    expected = 30e-6 / (preston.coefficient * flat_pad.orbit_speed) * math.pi * 0.044**2
    np.testing.assert_allclose(f, expected, rtol=1e-9)


def test_given_forces_are_the_forces_and_must_match_the_samples(
    curved_pad: Sander, preston: Preston
) -> None:
    from teleosand.errors import FieldError
    from teleosand.sim import GivenForces

    s = ToolState(*(np.linspace(0.0, 1.0, 4) for _ in range(4)))
    f = np.array([0.0, 5.0, 10.0, 2.5])
    g = GivenForces(f, "recorded forces")
    assert g.label == "recorded forces"
    assert g.forces(s, sander=curved_pad, preston=preston, speed_model=OrbitSpeed()) is f
    with pytest.raises(FieldError, match="4 samples"):
        GivenForces(f[:3]).forces(s, sander=curved_pad, preston=preston, speed_model=OrbitSpeed())
