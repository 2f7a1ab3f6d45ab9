"""The to-surface mode on simulated plants: a force unit that lags its commands by 6 Hz keeps
pressing after a lift, and the controller that is told so keeps the part itself - the
simulator's removal of the force on the part - within the tolerance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.control import ControllerConfig, Mode, SurfaceTarget
from teleosand.parts import ConstantCurvaturePart, ExcessMap
from teleosand.parts.filler import Dome
from teleosand.removal import Preston, Sander
from teleosand.sim import grid_axis
from teleosand.teleop.operators import ScriptedOperator, constant_trigger, sinusoid_motion
from teleosand.teleop.plants import PLANTS
from teleosand.teleop.run import run_teleop_sim

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
KP = Preston(1.362e-9)
PART = ConstantCurvaturePart(0.25, 0.1, kx=2.0, ky=1.33)
GRID = 2e-3
TOL = 4e-6


def _run(plant: str, told: bool) -> tuple[float, float]:
    """The deepest the part goes below its nominal surface (m) and the filler left (m)."""
    x, y = grid_axis(PART.length, GRID), grid_axis(PART.width, GRID)
    X, Y = np.meshgrid(x, y)
    excess = ExcessMap(x, y, Dome(0.0, 0.0, radius=0.12, height=25e-6).thickness(X, Y))
    bandwidth = PLANTS[plant].force_bandwidth
    lag = 0.0 if bandwidth is None or not told else 1.0 / (2.0 * math.pi * bandwidth)
    config = ControllerConfig(
        PAD, KP, max_force=80.0, detector=None, surface=SurfaceTarget(excess, TOL),
        force_response=lag,
    )  # fmt: skip
    run = run_teleop_sim(
        PART, config, ScriptedOperator(constant_trigger(1.0, Mode.SURFACE)),
        sinusoid_motion(0.08, 2.0), plant=PLANTS[plant], duration=8.0, rate=500.0, grid=GRID,
    )  # fmt: skip
    assert run.removal is not None
    assert np.array_equal(run.removal.x, x)
    left = excess.thickness - run.removal.depth
    return float(-left.min()), float(left[np.abs(y) < 0.01].max())


@pytest.mark.parametrize("plant", ["ideal", "lag"])
def test_the_part_stays_within_the_tolerance_when_the_controller_knows_its_force_unit(
    plant: str,
) -> None:
    deepest, left = _run(plant, told=True)
    assert deepest <= TOL * (1.0 + 1e-6)
    assert left < 0.5 * 25e-6  # and it did sand


def test_a_lag_the_controller_is_not_told_of_takes_the_part_past_the_tolerance() -> None:
    deepest, _ = _run("lag", told=False)
    assert deepest > TOL * 1.05
