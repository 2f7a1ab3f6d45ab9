"""The force unit's lag, the robot's delay and the minimum force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.sim import Actuation


def test_ideal_actuation_passes_the_command() -> None:
    t = np.linspace(0.0, 1.0, 11)
    f = np.linspace(0.0, 10.0, 11)
    assert Actuation().ideal
    np.testing.assert_array_equal(Actuation().apply(t, f), f)


def test_first_order_lag_matches_the_exponential_step_response() -> None:
    t = np.linspace(0.0, 1.0, 2001)
    u = np.where(np.arange(t.size) < 400, 0.0, 10.0)  # a step at t[400] = 0.2 s
    f = Actuation(force_bandwidth=6.0).apply(t, u)
    tau = 1.0 / (2.0 * math.pi * 6.0)
    # Each command is held until the next sample, so the response is exact at the samples.
    expected = 10.0 * -np.expm1(-(t[400:] - t[400]) / tau)
    np.testing.assert_allclose(f[400:], expected, atol=1e-9)
    assert np.all(f[:400] == 0.0)


def test_delay_applies_later_commands_now() -> None:
    t = np.linspace(0.0, 2.0, 2001)
    u = np.sin(t)
    f = Actuation(command_delay=0.25).apply(t, u)
    inside = t <= 2.0 - 0.25
    np.testing.assert_allclose(f[inside], np.sin(t[inside] + 0.25), atol=1e-6)
    assert f[-1] == pytest.approx(u[-1])  # held past the end


def test_minimum_force_raises_small_forces() -> None:
    t = np.linspace(0.0, 1.0, 5)
    f = Actuation(min_force=2.0).apply(t, np.array([0.0, 1.0, 3.0, 0.5, 5.0]))
    assert f.tolist() == [2.0, 2.0, 3.0, 2.0, 5.0]
    assert Actuation(min_force=2.0).label == "min 2 N"
