"""The controller with a wearing sheet: its tracked state against an ODE solver, the
compensated force against the law of a duller sheet, limits, faults and a new sheet."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from teleosand.control import CommandReason, ControllerConfig, Mode, TeleopController
from teleosand.errors import InvalidParameterError
from teleosand.removal import (
    OrbitalMotion,
    Preston,
    RotaryMotion,
    RoundPad,
    TimeWear,
    Tool,
    VolumeWear,
    depth_for_force,
)
from tests.control.helpers import KP, PAD, config, inputs

WEAR = VolumeWear(0.4, 2e-6)
DT = 0.01


def _run(ctl: TeleopController, n: int, t0: float = 0.0, **kw: object) -> list[float]:
    forces = []
    for k in range(n):
        t = t0 + k * DT
        forces.append(ctl.step(t, inputs(t, **kw)).force)
    return forces


def test_compensated_force_removes_the_target_with_the_duller_sheet() -> None:
    used = 3e-6
    ctl = TeleopController(config(wear=WEAR, paper_used=used, slew_rate=1e6, detector=None))
    eta = 0.4 + 0.6 * math.exp(-used / 2e-6)
    assert ctl.efficiency == pytest.approx(eta, rel=1e-15)
    ctl.step(0.0, inputs(0.0))
    cmd = ctl.step(DT, inputs(DT))  # the touch-down's 0 N held: the sheet is unchanged
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    # the sheet's Preston coefficient is eta k_p: its depth for the command is the target
    worn = Preston(KP.coefficient * ctl.efficiency)
    got = depth_for_force(cmd.force, 0.1, 2.0, 1.33, 0.5 * math.pi, sander=PAD, preston=worn)
    assert float(got.depth) == pytest.approx(10e-6, rel=1e-9)
    fresh = TeleopController(config(slew_rate=1e6, detector=None))
    fresh.step(0.0, inputs(0.0))
    assert cmd.force > fresh.step(DT, inputs(DT)).force


def test_tracked_sheet_is_the_ode_of_the_commands() -> None:
    ctl = TeleopController(config(wear=VolumeWear(0.4, 0.5e-6), detector=None))
    speeds = 0.05 + 0.05 * np.sin(np.arange(600) * 0.02) ** 2
    forces = []
    for k, v in enumerate(speeds):
        t = k * DT
        forces.append(ctl.step(t, inputs(t, velocity=(float(v), 0.0))).force)
    # each command is held until the next tick, at the speed the next tick measures
    rates = KP.coefficient * np.array(forces[:-1]) * PAD.orbit_speed

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        k = min(int(t / DT), rates.size - 1)
        return np.array([(0.4 + 0.6 * math.exp(-y[0] / 0.5e-6)) * rates[k]])

    sol = solve_ivp(rhs, (0.0, DT * rates.size), [0.0], method="RK45", rtol=1e-10, atol=1e-20,
                    max_step=DT / 4)  # fmt: skip
    assert ctl.paper_used == pytest.approx(float(sol.y[0, -1]), rel=1e-6)
    assert ctl.efficiency < 0.9  # the sheet wore in 6 s of depth control


def test_the_limit_wins_and_says_so() -> None:
    ctl = TeleopController(config(wear=VolumeWear(0.01, 1e-6), paper_used=1e-3, slew_rate=1e6,
                                  detector=None))  # fmt: skip
    _run(ctl, 2)
    cmd = ctl.step(2 * DT, inputs(2 * DT))
    assert cmd.force == 60.0
    assert cmd.saturated
    assert "wear" in cmd.detail
    assert "max_force 60 N" in cmd.detail


def test_a_sheet_worn_to_nothing_gives_a_finite_limited_force() -> None:
    ctl = TeleopController(config(wear=VolumeWear(0.0, 1e-12), paper_used=1.0, slew_rate=1e6,
                                  detector=None))  # fmt: skip
    assert ctl.efficiency == 0.0
    forces = _run(ctl, 5)
    assert all(math.isfinite(f) and 0.0 <= f <= 60.0 for f in forces)
    assert forces[-1] > 0.0


def test_bad_inputs_still_give_the_safe_state() -> None:
    ctl = TeleopController(config(wear=WEAR, detector=None))
    _run(ctl, 10)
    used = ctl.paper_used
    for bad in (dict(velocity=(math.nan, 0.0)), dict(k1=math.inf), dict(trigger=math.nan)):
        cmd = ctl.step(1.0, inputs(1.0, **bad))
        assert cmd.force == 0.0
        assert cmd.reason is CommandReason.INVALID_INPUT
    assert ctl.paper_used == used  # an invalid tick measures nothing
    assert math.isfinite(ctl.efficiency)


def test_a_new_sheet_restores_the_efficiency() -> None:
    ctl = TeleopController(config(wear=WEAR, paper_used=5e-6))
    assert ctl.efficiency < 0.5
    ctl.paper_changed()
    assert ctl.paper_used == 0.0
    assert ctl.efficiency == 1.0
    ctl.paper_changed(1e-6)
    assert ctl.efficiency == pytest.approx(0.4 + 0.6 * math.exp(-0.5))
    with pytest.raises(InvalidParameterError, match="paper_used"):
        ctl.paper_changed(-1.0)
    ctl.reset()  # the controller's state, not the sheet
    assert ctl.paper_used == 1e-6


def test_time_wear_ages_only_in_contact() -> None:
    ctl = TeleopController(config(wear=TimeWear(0.5, 60.0), detector=None))
    _run(ctl, 101)  # 1 s of depth control: the first tick's touch-down has no time step
    assert ctl.paper_used == pytest.approx(1.0 - DT, rel=1e-9)
    _run(ctl, 100, t0=1.01, trigger=0.0)  # hovering
    assert ctl.paper_used == pytest.approx(1.0, rel=1e-9)  # the last contact command's tick


def test_a_floor_of_one_commands_what_no_wear_commands() -> None:
    plain = TeleopController(config())
    worn = TeleopController(config(wear=VolumeWear(1.0, 1e-9)))
    for k in range(50):
        t = k * DT
        u = inputs(t, velocity=(0.02 + 0.002 * k, 0.0))
        assert worn.step(t, u) == plain.step(t, u)


def test_constant_force_mode_is_not_compensated() -> None:
    ctl = TeleopController(config(wear=WEAR, paper_used=5e-6, slew_rate=1e6))
    _run(ctl, 1, mode=Mode.FORCE)
    assert ctl.step(DT, inputs(DT, mode=Mode.FORCE)).force == pytest.approx(18.5)


def test_configuration_refuses_what_it_cannot_track() -> None:
    rotary = Tool(RoundPad(0.05), RotaryMotion(209.0), 672e3, 0.009)
    with pytest.raises(InvalidParameterError, match="wear"):
        ControllerConfig(rotary, KP, wear=WEAR)
    turning = Tool(RoundPad(0.0285), OrbitalMotion(0.0047, 350.0, 5.0), 672e3, 0.009)
    with pytest.raises(InvalidParameterError, match="wear"):
        ControllerConfig(turning, KP, wear=WEAR)
    with pytest.raises(InvalidParameterError, match="wear"):
        config(wear=0.5)
    with pytest.raises(InvalidParameterError, match="paper_used"):
        config(wear=WEAR, paper_used=math.nan)


def test_a_sheet_state_without_a_wear_model_is_refused() -> None:
    # paper_used means nothing without a model: silently ignoring it would hide a typo.
    with pytest.raises(InvalidParameterError, match="0 without a wear model"):
        config(paper_used=1e-6)
    assert config(paper_used=0.0).paper_used == 0.0
