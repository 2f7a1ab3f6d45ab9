"""The simulated force unit and robot (thesis App. A: ~6 Hz, ~250 ms)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.devices import SimClock, SimForceUnit, SimRobot
from teleosand.errors import DeviceError


def test_force_unit_first_order_bandwidth() -> None:
    clock = SimClock()
    unit = SimForceUnit(clock, bandwidth=6.0, min_force=0.0)
    unit.command(10.0, 0.0)
    tau = 1.0 / (2.0 * math.pi * 6.0)
    for t, want in ((tau, 1 - math.exp(-1)), (3 * tau, 1 - math.exp(-3))):
        clock.set(t)
        assert unit.measured().force == pytest.approx(10.0 * want, rel=1e-12)


def test_force_unit_sine_gain_at_bandwidth_is_minus_3_db() -> None:
    clock = SimClock()
    unit = SimForceUnit(clock, bandwidth=6.0, min_force=0.0)
    t = np.arange(0.0, 3.0, 1e-4)
    out = []
    for tk in t:
        clock.set(float(tk))
        out.append(unit.measured().force)
        unit.command(10.0 + 5.0 * math.sin(2 * math.pi * 6.0 * tk), float(tk))
    tail = np.asarray(out)[t > 2.0]
    gain = (tail.max() - tail.min()) / 10.0
    assert gain == pytest.approx(1 / math.sqrt(2), rel=0.01)


def test_force_unit_minimum_force_lift_off_and_seeded_noise() -> None:
    clock = SimClock()
    unit = SimForceUnit(clock, bandwidth=None, min_force=2.0)
    unit.command(0.5, 0.0)
    assert unit.measured().force == 2.0
    unit.command(0.0, 0.0)
    assert unit.measured().force == 0.0
    a = SimForceUnit(SimClock(), bandwidth=None, noise=0.3, seed=4)
    b = SimForceUnit(SimClock(), bandwidth=None, noise=0.3, seed=4)
    fa, fb = [], []
    for _ in range(50):
        a.command(10.0, 0.0)
        b.command(10.0, 0.0)
        fa.append(a.measured().force)
        fb.append(b.measured().force)
    assert fa == fb
    assert np.std(fa) == pytest.approx(0.3, rel=0.35)
    with pytest.raises(DeviceError):
        a.command(math.nan, 0.0)


def test_robot_delay_and_limits() -> None:
    clock = SimClock()
    robot = SimRobot(clock, delay=0.25, max_speed=0.2, max_acceleration=1.0)
    robot.command_velocity((1.0, 0.0), 0.0)
    speeds = []
    for k in range(1, 1001):
        clock.set(k * 1e-3)
        speeds.append(robot.state().velocity[0])
    v = np.asarray(speeds)
    assert np.all(v[:249] == 0.0)  # nothing until the delay has passed
    assert np.diff(v).max() <= 1.0 * 1e-3 + 1e-12
    assert v.max() == pytest.approx(0.2)
    with robot:
        pass
    with pytest.raises(DeviceError):
        robot.state()


def test_ideal_robot_is_the_stick_mappings_commanded_path_to_the_last_bit() -> None:
    from teleosand.control import PROFILES, StickMapping
    from teleosand.devices import IdealRobot

    travel = (-0.0965, 0.0965)
    for profile in ("ch5", "ch6", "ch7"):
        mapping = StickMapping(PROFILES[profile], travel, 0.0)
        mapping.update(0.0, 0.0)
        robot = IdealRobot(bounds=(travel, (-math.inf, math.inf)))
        rng = np.random.default_rng(3)
        stick = 1.0
        for k in range(1, 3000):
            if k % 97 == 0:
                stick = float(rng.uniform(-1.0, 1.0))
            t = k / 60.0
            m = mapping.update(t, stick)
            robot.command_velocity((m.velocity, 0.0), t)
            s = robot.state()
            assert s.position == (m.position, 0.0)
            assert s.velocity == (m.velocity, 0.0)
            assert s.stamp == t
        assert travel[0] <= robot.position[0] <= travel[1]


def test_ideal_robot_refuses_bad_commands_and_stops_when_closed() -> None:
    from teleosand.devices import IdealRobot

    robot = IdealRobot((0.01, 0.02), t0=1.0)
    robot.command_velocity((0.1, -0.1), 1.5)
    assert robot.state().position == pytest.approx((0.06, -0.03))
    robot.command_velocity((0.0, 0.0), 1.0)  # time does not run backwards: no motion
    assert robot.state().position == pytest.approx((0.06, -0.03))
    with pytest.raises(DeviceError):
        robot.command_velocity((math.nan, 0.0), 2.0)
    robot.close()
    assert robot.velocity == (0.0, 0.0)
    with pytest.raises(DeviceError):
        robot.state()
    with pytest.raises(DeviceError):
        robot.command_velocity((0.0, 0.0), 2.0)


def test_an_unlagged_force_unit_without_minimum_or_noise_is_exact() -> None:
    clock = SimClock()
    unit = SimForceUnit(clock, bandwidth=None, min_force=0.0)
    for k, f in enumerate((0.0, 1e-4, 7.3, 18.5, 0.0, 3.0)):
        clock.set(k / 60.0)
        unit.command(f, k / 60.0)
        assert unit.measured().force == f
        assert unit.force_on_part == f
