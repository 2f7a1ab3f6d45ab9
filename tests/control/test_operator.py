"""The stick mapping and the thesis's operator profiles (ch. 5-7)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.control import PROFILES, OperatorProfile, StickMapping
from teleosand.errors import InvalidParameterError


def drive(mapping: StickMapping, stick: float, seconds: float, dt: float = 1e-3) -> np.ndarray:
    t0 = mapping._t if mapping._t is not None else 0.0
    n = round(seconds / dt)
    return np.array([mapping.update(t0 + (k + 1) * dt, stick).velocity for k in range(n)])


def test_profiles_are_the_thesis_numbers() -> None:
    assert (PROFILES["ch5"].max_speed, PROFILES["ch5"].max_acceleration) == (0.18, 0.18)
    assert PROFILES["ch5"].end_deceleration == math.inf
    assert (PROFILES["ch6"].max_speed, PROFILES["ch6"].max_acceleration) == (0.126, 0.252)
    assert PROFILES["ch6"].binary
    assert (PROFILES["ch7"].max_speed, PROFILES["ch7"].max_acceleration) == (0.18, 0.12)
    assert PROFILES["ch7"].end_deceleration == 0.12


def test_deadband_analog_and_binary() -> None:
    analog = StickMapping(PROFILES["ch5"], (-1.0, 1.0))
    assert analog.target(0.05) == 0.0
    assert analog.target(0.55) == pytest.approx(0.09)
    assert analog.target(-1.0) == pytest.approx(-0.18)
    assert analog.target(math.nan) == 0.0
    binary = StickMapping(PROFILES["ch6"], (-1.0, 1.0))
    assert binary.target(0.3) == 0.126
    assert binary.target(-0.2) == -0.126


def test_acceleration_limit_and_instant_stop_at_the_end() -> None:
    m = StickMapping(PROFILES["ch5"], (-0.1, 0.1), 0.0)
    v = drive(m, 1.0, 3.0)
    a = np.diff(v) / 1e-3
    assert a.max() <= 0.18 + 1e-9
    assert v.max() == pytest.approx(0.18)
    assert m.position == pytest.approx(0.1)
    assert v[-1] == 0.0
    assert a.min() < -50.0  # the stop at the end is not limited (ch. 5)


def test_ch7_brakes_into_the_end_at_the_bounded_rate() -> None:
    m = StickMapping(PROFILES["ch7"], (-0.1, 0.1), -0.1)
    v = drive(m, 1.0, 4.0)
    a = np.diff(v) / 1e-3
    assert a.min() >= -0.12 - 2e-3  # the envelope sqrt(2 b d), discretised
    assert m.position <= 0.1
    assert v[-1] == pytest.approx(0.0, abs=2e-3)


def test_reversal_mid_travel_is_rate_limited() -> None:
    m = StickMapping(PROFILES["ch6"], (-1.0, 1.0), 0.0)
    drive(m, 1.0, 1.0)
    v = drive(m, -1.0, 1.0)
    assert np.abs(np.diff(v)).max() <= 0.252e-3 + 1e-12
    assert v[-1] == pytest.approx(-0.126)


def test_validation() -> None:
    with pytest.raises(InvalidParameterError):
        OperatorProfile(0.0, 1.0)
    with pytest.raises(InvalidParameterError):
        OperatorProfile(0.1, 1.0, end_deceleration=math.nan)
    with pytest.raises(InvalidParameterError):
        StickMapping(PROFILES["ch5"], (0.1, -0.1))


def test_a_clock_stepped_back_is_adopted_and_the_stick_still_brakes() -> None:
    m = StickMapping(PROFILES["ch5"], (-1.0, 1.0))
    m.update(0.0, 0.0)
    cruising = drive(m, 1.0, 0.5)[-1]  # 0.09 m/s
    assert cruising == pytest.approx(0.09)
    back = 0.5 - 5.0  # the clock steps back by 5 s; the stick is released
    v = np.array([m.update(back + k * 1e-3, 0.0).velocity for k in range(600)])
    assert v[-1] == 0.0  # braked on the new clock, not held at 0.09 m/s until it caught up
    assert np.all(np.diff(v) <= 0.0)


def test_a_broken_stick_reading_asks_for_a_stop() -> None:
    m = StickMapping(PROFILES["ch5"], (-1.0, 1.0))
    assert m.target(1.0005) == pytest.approx(0.18)  # within AXIS_TOLERANCE: full stick
    for stick in (math.nan, math.inf, -1e30, 1.5):
        assert m.target(stick) == 0.0
