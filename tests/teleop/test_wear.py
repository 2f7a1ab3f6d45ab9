"""The loop's removal map on a wearing sheet: the sheet the controller compensates for is the
sheet the simulator sands with."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from teleosand.control import ControllerConfig, Mode
from teleosand.files.presets import load_preset
from teleosand.parts import FlatPart
from teleosand.removal import VolumeWear
from teleosand.teleop.operators import ScriptedOperator, constant_trigger, sinusoid_motion
from teleosand.teleop.plants import PLANTS
from teleosand.teleop.run import TeleopRun, removal_map, run_teleop_sim

PRESET = load_preset("thesis-flat")
PART = FlatPart(0.3, 0.09)
WEAR = VolumeWear(0.4, 0.1e-6)
GRID = 1e-3


def _run(used: float) -> tuple[ControllerConfig, TeleopRun]:
    config = ControllerConfig(PRESET.sander, PRESET.preston, wear=WEAR, paper_used=used,
                              max_force=80.0)  # fmt: skip
    run = run_teleop_sim(PART, config, ScriptedOperator(constant_trigger(1.0, Mode.DEPTH)),
                         sinusoid_motion(0.08, 4.0), plant=PLANTS["ideal"], duration=2.0,
                         rate=500.0, grid=GRID)  # fmt: skip
    return config, run


def _ode_volume(t: np.ndarray, force: np.ndarray, used: float) -> float:
    """The sheet's removal by an ODE solver, the force linear between ticks, v = E omega."""
    pad = PRESET.sander
    rate = PRESET.preston.coefficient * pad.eccentricity * pad.orbital_speed
    a, v0 = WEAR.floor, WEAR.volume_scale

    def rhs(tk: float, y: np.ndarray) -> np.ndarray:
        return np.array([(a + (1 - a) * math.exp(-y[0] / v0)) * rate * np.interp(tk, t, force)])

    sol = solve_ivp(rhs, (t[0], t[-1]), [used], method="DOP853", rtol=1e-10, atol=1e-20,
                    max_step=float(t[1] - t[0]))  # fmt: skip
    return float(sol.y[0, -1]) - used


@pytest.mark.parametrize("used", [0.0, 0.2e-6])
def test_the_removal_map_sands_with_the_configured_sheet(used: float) -> None:
    run = _run(used)[1]
    r = run.removal
    assert r is not None
    s = run.series
    volume = float(r.depth.sum()) * GRID**2
    expected = _ode_volume(s["t"], s["force_on_part"], used)
    assert volume == pytest.approx(expected, rel=2e-3)  # the 1 mm grid's quadrature
    assert r.efficiency[0] == pytest.approx(0.4 + 0.6 * math.exp(-used / 0.1e-6), rel=1e-12)
    assert r.paper_used - used == pytest.approx(expected, rel=1e-6)  # the sheet's own state
    end = 0.4 + 0.6 * math.exp(-(used + expected) / 0.1e-6)
    assert r.efficiency[-1] == pytest.approx(end, rel=1e-3)  # the sheet at the end
    assert r.efficiency[-1] < r.efficiency[0] - 0.05


def test_a_later_window_starts_on_the_sheet_the_earlier_samples_left() -> None:
    config, run = _run(0.0)
    whole = run.removal
    assert whole is not None
    t = run.series["t"]
    late = removal_map(run, PART, config, (1.0, float(t[-1])), GRID)
    k = int(np.searchsorted(t, 1.0))
    # the sheet's state after the window is the whole run's, however the run is cut
    assert late.paper_used == pytest.approx(whole.paper_used, rel=1e-9)
    assert late.efficiency[0] == pytest.approx(float(whole.efficiency[k]), rel=1e-3)
