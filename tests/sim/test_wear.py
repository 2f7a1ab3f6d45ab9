"""The simulator with a wearing sheet: the volume in the grid against the ODE of the sheet,
chained sessions, and a fresh sheet's results to the last bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from teleosand.errors import FieldError
from teleosand.parts import FlatPart
from teleosand.removal import (
    OrbitalMotion,
    PadRotationSpeed,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Sander,
    TimeWear,
    Tool,
    VolumeWear,
)
from teleosand.sim import ConstantForce, GivenForces, Sinusoid, simulate
from teleosand.sim.engine import SimulationResult
from tests.sim.simhelpers import KP

PAD = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
PART = FlatPart(0.3, 0.09)
PERIOD = 4.0
TRAJ = Sinusoid(0.104, PERIOD, 1, 200.0)
WEAR = VolumeWear(0.3, 0.1e-6)  # a fresh sheet would remove several volume scales here


def _force(t: np.ndarray) -> np.ndarray:
    return 25.0 + 12.0 * np.sin(2.0 * math.pi * t / 1.3)


def _ode_volume(model: VolumeWear, rate_per_kp: object, t_end: float, v0: float = 0.0) -> float:
    """The sheet's volume by solve_ivp: dV/dt = eta(V) k_p F(t) v(t)."""

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        a = model.floor
        eta = a + (1.0 - a) * math.exp(-y[0] / model.volume_scale)
        return np.array([eta * KP * rate_per_kp(t)])  # type: ignore[operator]

    sol = solve_ivp(rhs, (0.0, t_end), [v0], method="DOP853", rtol=1e-10, atol=1e-18)
    return float(sol.y[0, -1])


def _grid_volume(r: SimulationResult) -> float:
    return float(r.depth.sum()) * r.spacing**2


def test_round_pad_grid_volume_is_the_sheets_ode() -> None:
    t = TRAJ.samples().t
    r = simulate(PART, TRAJ, GivenForces(_force(t)), sander=PAD, preston=KP, grid=0.5e-3,
                 wear=WEAR)  # fmt: skip
    orbit = PAD.eccentricity * PAD.orbital_speed  # the thesis's abrasive speed, eq. 3.9
    expected = _ode_volume(WEAR, lambda s: float(_force(np.array(s))) * orbit, PERIOD)
    assert r.efficiency is not None
    assert r.efficiency[-1] < 0.5  # the sheet wore well down
    assert _grid_volume(r) == pytest.approx(expected, rel=2e-3)  # the grid's quadrature
    assert r.paper_used == pytest.approx(expected, rel=1e-6)  # the samples' quadrature


def test_palm_sander_grid_volume_is_the_sheets_ode() -> None:
    # turned, so that no edge of the pad lies along a grid line (a whole row counted in)
    palm = Tool(
        RectangularPad(0.09, 0.06, math.radians(20)), OrbitalMotion(0.0025, 1000.0), 672e3, 0.009
    )
    part = FlatPart(0.4, 0.1)
    traj = Sinusoid(0.12, PERIOD, 1, 200.0)
    t = traj.samples().t
    r = simulate(part, traj, GivenForces(_force(t)), tool=palm, preston=KP, grid=0.5e-3,
                 wear=WEAR)  # fmt: skip
    expected = _ode_volume(WEAR, lambda s: float(_force(np.array(s))) * 2.5, PERIOD)
    assert _grid_volume(r) == pytest.approx(expected, rel=1e-3)
    assert r.paper_used == pytest.approx(expected, rel=1e-6)


def test_time_wear_scales_every_point_by_the_sheets_efficiency() -> None:
    model = TimeWear(0.5, 2.0)
    fresh = simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=1e-3)
    worn = simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=1e-3,
                    wear=model, paper_used=100.0)  # fmt: skip
    # 50 time constants in: the floor, to rounding, at every point
    assert worn.efficiency is not None
    np.testing.assert_allclose(worn.efficiency, 0.5, rtol=1e-15)
    np.testing.assert_allclose(worn.depth, 0.5 * fresh.depth, rtol=1e-12, atol=0.0)
    # in contact the whole 4 s (the last sample's weight included)
    assert worn.paper_used == pytest.approx(100.0 + PERIOD)


def test_a_session_continues_where_the_last_run_ended() -> None:
    whole = simulate(PART, Sinusoid(0.104, PERIOD, 2, 200.0), ConstantForce(30.0), sander=PAD,
                     preston=KP, grid=1e-3, wear=WEAR)  # fmt: skip
    first = simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=1e-3,
                     wear=WEAR)  # fmt: skip
    assert first.paper_used is not None
    second = simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=1e-3,
                      wear=WEAR, paper_used=first.paper_used)  # fmt: skip
    assert second.paper_used == pytest.approx(whole.paper_used, rel=1e-12)
    assert _grid_volume(first) + _grid_volume(second) == pytest.approx(
        _grid_volume(whole), rel=1e-9
    )
    assert _grid_volume(second) < _grid_volume(first)  # the same pass on a duller sheet


def test_no_wear_and_a_floor_of_one_are_a_fresh_sheet_to_the_last_bit() -> None:
    fresh = simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=1e-3)
    assert fresh.efficiency is None
    assert fresh.paper_used is None
    same = simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=1e-3,
                    wear=VolumeWear(1.0, 1e-9), paper_used=5e-9)  # fmt: skip
    assert np.array_equal(same.depth, fresh.depth)


def test_worn_results_save_and_load(tmp_path: object) -> None:
    from pathlib import Path

    r = simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=2e-3,
                 wear=WEAR, centreline_only=True)  # fmt: skip
    path = Path(str(tmp_path)) / "r.npz"
    r.save(path)
    back = SimulationResult.load(path)
    assert back.efficiency is not None
    assert r.efficiency is not None
    assert np.array_equal(back.efficiency, r.efficiency)
    assert back.paper_used == r.paper_used
    fresh = simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=2e-3,
                     centreline_only=True)  # fmt: skip
    fresh.save(path)
    assert SimulationResult.load(path).efficiency is None


def test_wear_refuses_a_speed_that_varies_over_the_pad() -> None:
    with pytest.raises(FieldError, match=r"wear.*PadRotationSpeed"):
        simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=2e-3,
                 speed_model=PadRotationSpeed(10.0), wear=WEAR)  # fmt: skip
    rotary = Tool(RoundPad(0.04), RotaryMotion(209.0), 672e3, 0.009)
    with pytest.raises(FieldError, match=r"wear.*rotary"):
        simulate(PART, TRAJ, ConstantForce(30.0), tool=rotary, preston=KP, grid=2e-3,
                 wear=WEAR)  # fmt: skip
    with pytest.raises(FieldError, match="paper_used"):
        simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=2e-3,
                 wear=WEAR, paper_used=-1.0)  # fmt: skip


def test_a_sheet_state_without_a_wear_model_is_refused() -> None:
    with pytest.raises(FieldError, match="0 without a wear model"):
        simulate(PART, TRAJ, ConstantForce(30.0), sander=PAD, preston=KP, grid=2e-3,
                 paper_used=1e-6)  # fmt: skip
