"""Plants: the simulated devices of each set of non-idealities, built in one place."""

from __future__ import annotations

import math

import pytest

from teleosand.control import ControllerConfig, Mode
from teleosand.devices import SimClock, SimForceUnit, SimRobot
from teleosand.files.presets import load_preset
from teleosand.parts import FlatPart
from teleosand.teleop.operators import ScriptedOperator, constant_trigger, sinusoid_motion
from teleosand.teleop.plants import PLANTS, Plant, PlantDevices
from teleosand.teleop.run import run_teleop_sim


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_the_devices_carry_the_plants_non_idealities(name: str) -> None:
    p = PLANTS[name]
    clock = SimClock()
    d = p.devices(clock, start=(0.01, -0.002), max_speed=0.3, max_acceleration=1.5)
    assert isinstance(d.robot, SimRobot)
    assert isinstance(d.force_unit, SimForceUnit)
    assert (d.robot.delay, d.robot.max_speed, d.robot.max_acceleration) == (p.delay, 0.3, 1.5)
    assert d.robot.position == (0.01, -0.002)
    assert d.robot.velocity_noise == p.velocity_noise
    tau = 0.0 if p.force_bandwidth is None else 1.0 / (2.0 * math.pi * p.force_bandwidth)
    assert d.force_unit.tau == pytest.approx(tau, rel=1e-15)
    assert (d.force_unit.min_force, d.force_unit.noise) == (p.min_force, p.force_noise)
    default = p.devices(SimClock())
    assert (default.robot.max_speed, default.robot.max_acceleration) == (
        SimRobot.MAX_SPEED,
        SimRobot.MAX_ACCELERATION,
    )


def test_the_noise_is_seeded_per_device() -> None:
    noisy = Plant(None, 0.0, force_noise=0.5, velocity_noise=1e-3, seed=9)
    a, b = noisy.devices(SimClock()), noisy.devices(SimClock())
    for d in (a, b):
        d.force_unit.command(10.0, 0.0)
    assert a.force_unit.measured().force == b.force_unit.measured().force
    assert a.robot.state().velocity == b.robot.state().velocity


def test_a_simulated_run_builds_its_devices_from_the_plant(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    built: list[tuple[Plant, tuple[float, float]]] = []
    original = Plant.devices

    def spy(self: Plant, clock: SimClock, **kw: object) -> PlantDevices:
        built.append((self, kw["start"]))  # type: ignore[arg-type]
        return original(self, clock, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(Plant, "devices", spy)
    preset = load_preset("thesis-flat")
    run_teleop_sim(
        FlatPart(0.3, 0.09),
        ControllerConfig(preset.sander, preset.preston),
        ScriptedOperator(constant_trigger(1.0, Mode.FORCE)),
        sinusoid_motion(0.05, 4.0),
        plant=PLANTS["full"],
        duration=0.05,
        grid=None,
        start=(0.002, 0.0),
    )
    assert built == [(PLANTS["full"], (0.002, 0.0))]
