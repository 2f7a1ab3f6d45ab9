"""ROS time, status and diagnostics without rospy: the sim-time pacer on an injected clock,
the numeric status, the diagnostic level, the command line's private parameters.

None of these needs rospy; they run in the default suite.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import pytest

from teleosand.control import CommandReason, ControllerConfig, ForceCommand, Mode, TeleopController
from teleosand.devices import ForceSample, ForceUnit, Gamepad, GamepadState, IdealRobot
from teleosand.errors import NoMessageYetError, ParameterOutOfRangeError
from teleosand.removal import ContactCase, Preston, Sander
from teleosand.ros.node import command_line_params
from teleosand.ros.pacing import SimTimePacer
from teleosand.ros.settings import load_part
from teleosand.ros.status import (
    DIAGNOSTIC_ERROR,
    DIAGNOSTIC_OK,
    DIAGNOSTIC_WARN,
    STATUS_VALUES,
    diagnostic_level,
    diagnostic_values,
    status_payload,
    status_values,
)
from teleosand.ros2.names import NodeNames
from teleosand.teleop.loop import TeleopLoop
from teleosand.teleop.operators import GamepadOperator
from teleosand.teleop.run import part_curvature


class DrivenClock:
    """A /clock played from a list: each poll of the pacer takes the next value (or stops)."""

    def __init__(self, values: Iterable[float]) -> None:
        self.values = list(values)
        self.i = 0
        self.polls = 0

    def after(self, last: float | None, timeout: float) -> float:
        self.polls += 1
        if self.i < len(self.values):
            self.i += 1
        return self.values[self.i - 1] if self.i else 0.0

    def stopped(self) -> bool:
        return self.i >= len(self.values) and self.polls > len(self.values)


def ticks_of(rate: float, values: list[float]) -> tuple[list[float], SimTimePacer]:
    clock = DrivenClock(values)
    jumps: list[tuple[float, float]] = []
    pacer = SimTimePacer(
        rate,
        clock_after=clock.after,
        stopped=clock.stopped,
        on_jump=lambda a, b: jumps.append((a, b)),
    )
    out = []
    while (t := pacer.wait()) is not None:
        out.append(t)
    pacer.jumps = jumps  # type: ignore[attr-defined]
    return out, pacer


def test_no_tick_before_the_first_clock_message_nor_while_it_stands_still() -> None:
    ticks, pacer = ticks_of(100.0, [0.0] * 50)
    assert ticks == []
    ticks, pacer = ticks_of(100.0, [0.0] * 5 + [42.0] * 200)
    assert ticks == [42.0]
    assert pacer.ticks == 1


@pytest.mark.parametrize("clock_hz", [1000.0, 400.0, 300.0, 200.0, 100.0, 37.0])
def test_a_running_clock_gives_one_tick_per_period_of_its_time(clock_hz: float) -> None:
    rate, start, seconds = 100.0, 5000.0, 3.0
    n = int(seconds * clock_hz)
    # Each message repeated, as when the pacer polls faster than the clock moves.
    values = [start + k / clock_hz for k in range(n) for _ in range(3)]
    ticks, pacer = ticks_of(rate, values)
    steps = np.diff(ticks)
    assert np.all(steps > 0.0)  # every tick a new time, never one repeated
    assert len(set(ticks)) == len(ticks)
    if clock_hz >= rate:
        # One tick per period of ROS time, over the whole run (counted independently:
        # the 10 ms marks that the clock's span covers).
        span = values[-1] - values[0]
        assert len(ticks) == math.floor(span * rate + 1e-6) + 1
        assert np.all(steps < 1.0 / rate + 1.0 / clock_hz + 1e-9)
        assert pacer.skipped == 0
    else:
        # A clock coarser than the period: one tick per message, the deadlines in between
        # counted as skipped.
        assert len(ticks) == n
        assert pacer.skipped > 0


def test_a_clock_that_jumps_back_restarts_the_deadlines_from_it() -> None:
    forward = [100.0 + k * 0.002 for k in range(100)]  # to 100.198 s
    back = [20.0 + k * 0.002 for k in range(100)]
    ticks, pacer = ticks_of(100.0, forward + back)
    assert pacer.resets == 1
    assert pacer.jumps == [(pytest.approx(100.19), 20.0)]  # type: ignore[attr-defined]
    i = ticks.index(20.0)
    assert np.all(np.diff(ticks[:i]) > 0.0)
    assert np.all(np.diff(ticks[i:]) > 0.0)
    assert np.allclose(np.diff(ticks[i:]), 0.01)
    assert len(ticks[i:]) == 20


def test_the_sim_time_pacer_refuses_a_rate_that_is_not_positive() -> None:
    with pytest.raises(ParameterOutOfRangeError, match="rate"):
        SimTimePacer(0.0, clock_after=lambda last, timeout: 1.0, stopped=lambda: False)


# ------------------------------------------------------------------ status, diagnostics


def _payload(cmd: ForceCommand, mode: Mode | None = Mode.DEPTH) -> dict[str, object]:
    return status_payload(
        cmd, threshold=0.5, mode=mode, faults=1, recent_faults=0, last_error=None, ticks=9,
        skipped=2,
    )  # fmt: skip


def test_the_numeric_status_follows_its_documented_layout() -> None:
    cmd = ForceCommand(
        3.0, 21.5, CommandReason.DEPTH_CONTROL, 22.0, 0.25, ContactCase.PARTIALLY_CONSTRAINED
    )
    values = status_values(_payload(cmd), cmd, speed=0.05, trigger=0.8, tick_rate=99.5)
    assert len(values) == len(STATUS_VALUES)
    named = dict(zip(STATUS_VALUES, values, strict=True))
    assert named == {
        "force": 21.5,
        "requested": 22.0,
        "speed": 0.05,
        "trigger": 0.8,
        "stationary_probability": 0.25,
        "stationary": 0.0,
        "safe": 0.0,
        "fault": 0.0,
        "case": float(ContactCase.PARTIALLY_CONSTRAINED.value),
        "mode": 0.0,
        "faults": 1.0,
        "skipped": 2.0,
        "tick_rate": 99.5,
    }
    idle = ForceCommand(3.0, 0.0, CommandReason.NO_INPUT)
    got = dict(
        zip(
            STATUS_VALUES,
            status_values(_payload(idle, None), idle, speed=None, trigger=None, tick_rate=None),
            strict=True,
        )
    )
    assert got["case"] == -1.0
    assert got["mode"] == -1.0
    assert got["safe"] == 1.0
    assert math.isnan(got["speed"])
    assert math.isnan(got["trigger"])


@pytest.mark.parametrize(
    ("reason", "faults", "skipped", "level"),
    [
        (CommandReason.DEPTH_CONTROL, 0, 0, DIAGNOSTIC_OK),
        (CommandReason.HOVER, 0, 0, DIAGNOSTIC_OK),
        (CommandReason.DEPTH_CONTROL, 1, 0, DIAGNOSTIC_WARN),
        (CommandReason.CONSTANT_FORCE, 0, 4, DIAGNOSTIC_WARN),
        (CommandReason.NO_INPUT, 0, 0, DIAGNOSTIC_WARN),
        (CommandReason.OFF_PART, 0, 0, DIAGNOSTIC_WARN),
        (CommandReason.STALE_INPUT, 0, 0, DIAGNOSTIC_ERROR),
        (CommandReason.INVALID_INPUT, 0, 0, DIAGNOSTIC_ERROR),
        (CommandReason.SANDER_STALLED, 0, 0, DIAGNOSTIC_ERROR),
    ],
)
def test_the_diagnostic_level_follows_the_reason_and_recent_trouble(
    reason: CommandReason, faults: int, skipped: int, level: int
) -> None:
    cmd = ForceCommand(1.0, 0.0, reason)
    assert diagnostic_level(cmd, recent_faults=faults, recent_skipped=skipped) == level


def test_the_diagnostic_key_values_name_the_inputs_ages_and_the_clock() -> None:
    cmd = ForceCommand(1.0, 0.0, CommandReason.STALE_INPUT, detail="operator 0.2 s old")
    got = dict(
        diagnostic_values(
            _payload(cmd),
            ages={"operator": 0.2, "twist": None},
            tick_rate=None,
            rate=100.0,
            clock="ros (/clock)",
        )
    )
    assert got["reason"] == "stale-input"
    assert got["detail"] == "operator 0.2 s old"
    assert got["age operator (s)"] == "0.2000"
    assert got["age twist (s)"] == "none yet"
    assert got["clock"] == "ros (/clock)"
    assert got["late ticks (skipped deadlines)"] == "2"
    assert got["tick rate (Hz)"] == ""


# ------------------------------------------------------------------ names, parameters, faults


def test_the_command_lines_private_parameters_are_named_for_removal() -> None:
    args = ["_rat:=100", "joy:=/gamepad", "__name:=sander", "__ns:=/cell1", "_a/b:=1", "_:=x"]
    assert command_line_params(args) == ["~rat", "~a/b"]


def test_a_private_name_in_ros1_spelling_resolves_under_the_ros2_node() -> None:
    names = NodeNames("ctl", "/cell1")
    assert names.resolve("~status") == names.resolve("~/status") == "/cell1/ctl/status"


class _SilentGamepad(Gamepad):
    def read(self) -> GamepadState:
        raise NoMessageYetError("no message on /joy yet")


class _NullForceUnit(ForceUnit):
    def command(self, force: float, t: float) -> None:
        self._checked_command(force)

    def measured(self) -> ForceSample:
        return ForceSample(math.nan, math.nan)


def test_a_source_not_heard_from_yet_is_not_a_fault(curved_pad: Sander, preston: Preston) -> None:
    part = load_part("table41-unconstrained-depth")
    loop = TeleopLoop(
        TeleopController(ControllerConfig(curved_pad, preston)),
        IdealRobot(),
        _NullForceUnit(),
        GamepadOperator(_SilentGamepad(), Mode.DEPTH),
        lambda t, op: (0.0, 0.0),
        part_curvature(part),
    )
    for k in range(10):
        assert loop.tick(k * 0.01).reason is CommandReason.NO_INPUT
    assert loop.faults == 0
    assert loop.last_error is None


def test_the_status_schedule_keeps_its_rate_over_ticks_that_do_not_divide_it() -> None:
    """10 Hz of status from a 100 Hz loop whose ticks jitter: 10.0 a second, not 9.x."""
    pytest.importorskip("cyclonedds", reason="the ROS 2 core's messages need the ros2 extra")
    from teleosand.ros.settings import ControllerNodeSettings, controller_config_from_params
    from teleosand.ros2.ports import ControllerCore

    settings = ControllerNodeSettings.from_params({"rate": "100Hz"})
    sent: list[int] = []
    core = ControllerCore(
        settings,
        controller_config_from_params({}),
        load_part(settings.part),
        {"joy": "/joy", "twist": "/tool_twist"},
        lambda port, t_ns, value: sent.append(t_ns) if port == "status" else None,
    )
    rng = np.random.default_rng(3)
    t0 = 1_000_000_000_000_000_000
    n = 2000  # 20 s
    for k in range(n):
        core.tick(t0 + k * 10_000_000 + int(rng.uniform(0.0, 2e6)))  # up to 2 ms late
    assert len(sent) == pytest.approx(n / 10, abs=1)
