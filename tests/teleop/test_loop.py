"""The loop with failing sources: a part model that raises, a gamepad that goes away."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from teleosand.control import (
    CommandReason,
    ControlInputs,
    ControllerConfig,
    ForceCommand,
    Mode,
    TeleopController,
    TriggerScale,
)
from teleosand.devices import Robot, RobotState, SimClock, SimForceUnit
from teleosand.files.presets import load_preset
from teleosand.parts import ConstantCurvaturePart
from teleosand.sim.metrics import centreline_variation, region
from teleosand.teleop.loop import REASONS, LocalCurvature, TeleopLoop
from teleosand.teleop.operators import (
    DeviceInput,
    FedOperator,
    ScriptedOperator,
    constant_trigger,
    sinusoid_motion,
)
from teleosand.teleop.plants import PLANTS
from teleosand.teleop.run import part_curvature, run_teleop_sim

PRESET = load_preset("thesis-curved")
PART = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33)
AGE, DT, SLEW = 0.05, 1e-3, 500.0


def cfg(**kw: object) -> ControllerConfig:
    return ControllerConfig(PRESET.sander, PRESET.preston, max_input_age=AGE, max_force=80.0,
                            **kw)  # type: ignore[arg-type]  # fmt: skip


def reasons(run_series: dict[str, np.ndarray]) -> list[CommandReason]:
    return [REASONS[int(i)] for i in run_series["reason"]]


def check_invariants(series: dict[str, np.ndarray], fmax: float = 80.0) -> None:
    f = series["force_command"]
    assert np.all(np.isfinite(f))
    assert f.min() >= 0.0
    assert f.max() <= fmax
    rise = np.diff(f)
    assert rise.max() <= SLEW * DT + 1e-9  # rises are slewed (drops to 0 are not)


def test_curvature_source_that_raises_goes_safe_after_the_age_and_recovers() -> None:
    good = part_curvature(PART)
    broken = {"from": 0.5, "to": 0.8}

    def flaky(x: float, y: float) -> LocalCurvature:
        if broken["from"] <= flaky.t < broken["to"]:  # type: ignore[attr-defined]
            raise RuntimeError("part model lost the tool")
        return good(x, y)

    def before_tick(loop: TeleopLoop, t: float) -> None:
        flaky.t = t  # type: ignore[attr-defined]
        loop.curvature = flaky

    run = run_teleop_sim(PART, cfg(), ScriptedOperator(constant_trigger(1.0, Mode.DEPTH)),
                         sinusoid_motion(0.085, 4.0), plant=PLANTS["ideal"], duration=1.2,
                         grid=None, tick=before_tick)  # fmt: skip
    s = run.series
    r = reasons(s)
    t = s["t"]
    check_invariants(s)
    stale = [tk for tk, rk in zip(t, r, strict=True) if rk is CommandReason.STALE_INPUT]
    assert stale, "the watchdog never fired"
    # last good curvature at t = 0.499: stale from the first tick past 0.499 + AGE
    assert stale[0] == pytest.approx(0.499 + AGE + DT, abs=1.5e-3)
    assert stale[-1] == pytest.approx(0.799, abs=1.5e-3)
    assert r[-1] is CommandReason.DEPTH_CONTROL
    assert s["force_command"][-1] > 5.0
    assert run.faults == 300


class DisconnectingGamepad:
    """A gamepad that works, then raises as an unplugged one does."""

    def __init__(self, until: float) -> None:
        self.until = until
        self.t = 0.0

    def read(self, t: float) -> object:
        from teleosand.errors import GamepadDisconnectedError
        from teleosand.teleop.operators import OperatorInput

        if t >= self.until:
            raise GamepadDisconnectedError("unplugged")
        return OperatorInput(0.8, 1.0, Mode.DEPTH, t)


def test_gamepad_disconnect_hovers_and_stops_the_robot() -> None:
    from teleosand.control import PROFILES, StickMapping
    from teleosand.teleop.operators import StickMotion

    motion = StickMotion(StickMapping(PROFILES["ch5"], (-0.09, 0.09), 0.0))
    run = run_teleop_sim(PART, cfg(), DisconnectingGamepad(0.6), motion,  # type: ignore[arg-type]
                         plant=PLANTS["full"], duration=1.5, grid=None)  # fmt: skip
    s = run.series
    check_invariants(s)
    r = reasons(s)
    k = int(np.argmax(s["t"] >= 0.6 - 1e-9))
    first_safe = next(i for i in range(k, len(r)) if r[i] is CommandReason.STALE_INPUT)
    assert s["t"][first_safe] - 0.599 <= AGE + DT + 1e-9
    assert all(x is CommandReason.STALE_INPUT for x in r[first_safe:])
    assert s["command_vx"][-1] == 0.0  # the stick counted as released: the robot braked


@pytest.mark.skipif(os.environ.get("SDL_VIDEODRIVER") not in (None, "dummy"), reason="display")
def test_virtual_gamepad_unplugged_mid_run() -> None:
    from tests.devices.test_gamepad import Virtual, _sdl

    pygame = pytest.importorskip("pygame")
    from teleosand.control import PROFILES, StickMapping
    from teleosand.devices.gamepad import PygameGamepad
    from teleosand.teleop.operators import GamepadOperator, StickMotion

    v = Virtual(_sdl())
    try:
        clock = {"t": 0.0}
        pad = PygameGamepad(v.index, clock=lambda: clock["t"])
        v.axis(0, 0.7)
        v.axis(5, 1.0)

        def before_tick(loop: TeleopLoop, t: float) -> None:
            clock["t"] = t
            if abs(t - 0.4) < 1e-9:
                v.detach()

        motion = StickMotion(StickMapping(PROFILES["ch5"], (-0.09, 0.09), 0.0))
        run = run_teleop_sim(PART, cfg(), GamepadOperator(pad), motion, plant=PLANTS["ideal"],
                             duration=0.6, grid=None, tick=before_tick)  # fmt: skip
        r = reasons(run.series)
        t = run.series["t"]
        assert r[300] is CommandReason.DEPTH_CONTROL  # driven by the virtual gamepad
        first = next(i for i, x in enumerate(r) if x is CommandReason.STALE_INPUT)
        assert 0.4 + AGE - 1e-9 <= t[first] <= 0.4 + AGE + DT + 1e-9
        check_invariants(run.series)
    finally:
        pygame.event.pump()
        pygame.quit()


def run_pass(kx: float, ky: float, depth: float, force: float, plant: str, mode: Mode) -> float:
    part = ConstantCurvaturePart(0.25, 0.06, kx, ky)
    config = ControllerConfig(PRESET.sander, PRESET.preston, targets=TriggerScale(depth, force),
                              max_force=80.0)  # fmt: skip
    p = PLANTS[plant]
    t0 = p.delay + 4.0
    run = run_teleop_sim(part, config, ScriptedOperator(constant_trigger(1.0, mode)),
                         sinusoid_motion(0.085, 4.0), plant=p, duration=t0 + 4.0,
                         window=(t0, t0 + 4.0), centreline_only=True)  # fmt: skip
    assert run.removal is not None
    return centreline_variation(run.removal, region(run.removal, "span")).rms


def test_closed_loop_depth_control_beats_constant_force_unconstrained() -> None:
    """Thesis Table 4.1 through the loop, full non-ideal plant: 0.078 / 0.434 in the thesis."""
    depth = run_pass(2.0, 1.33, 10e-6, 18.5, "full", Mode.DEPTH)
    force = run_pass(2.0, 1.33, 10e-6, 18.5, "full", Mode.FORCE)
    assert depth < 0.5 * force
    assert force == pytest.approx(0.434, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("kx", "ky", "depth", "force", "thesis_force_rms"),
    [(1.328, 0.855, 12e-6, 22.5, 0.397), (0.885, 0.59, 13e-6, 26.0, 0.362)],
)
@pytest.mark.parametrize("plant", ["ideal", "lag+delay", "full"])
def test_closed_loop_table41_curved(
    kx: float, ky: float, depth: float, force: float, thesis_force_rms: float, plant: str
) -> None:
    d = run_pass(kx, ky, depth, force, plant, Mode.DEPTH)
    f = run_pass(kx, ky, depth, force, plant, Mode.FORCE)
    assert d < 0.5 * f
    assert f == pytest.approx(thesis_force_rms, rel=0.03)
    assert math.isfinite(d)


def _ideal_loop(motion_first: bool) -> tuple[TeleopLoop, FedOperator]:
    from teleosand.control import PROFILES, StickMapping, TeleopController
    from teleosand.devices import IdealRobot, SimClock, SimForceUnit
    from teleosand.teleop.operators import StickMotion

    robot = IdealRobot()
    travel = (-0.09, 0.09)
    op = FedOperator(Mode.FORCE, PROFILES["ch5"], travel, lambda: robot.position[0])
    op.feed(DeviceInput(1.0, None, 1.0, 0.0))
    mapping = StickMapping(PROFILES["ch5"], travel, 0.0)
    mapping.update(0.0, 0.0)
    loop = TeleopLoop(TeleopController(cfg()), robot, SimForceUnit(SimClock(), bandwidth=None,
                      min_force=0.0), op, StickMotion(mapping), part_curvature(PART),
                      motion_first=motion_first)  # fmt: skip
    return loop, op


def test_motion_first_gives_the_controller_this_ticks_motion() -> None:
    for first in (False, True):
        loop, op = _ideal_loop(first)
        for k in range(1, 40):
            op.feed(DeviceInput(1.0, None, 1.0, k * DT))
            loop.tick(k * DT)
        s = loop.log.arrays()
        if first:  # the robot is where this tick's command put it
            np.testing.assert_array_equal(s["vx"], s["command_vx"])
        else:  # the robot is where the previous tick's command put it
            np.testing.assert_array_equal(s["vx"][1:], s["command_vx"][:-1])
        assert s["vx"][-1] > 0.0
        assert loop.faults == 0


def test_an_operator_with_nothing_yet_is_no_input_not_a_fault() -> None:
    loop, op = _ideal_loop(True)
    op.feed(None)
    cmd = loop.tick(0.001)
    assert cmd.reason is CommandReason.NO_INPUT
    assert loop.faults == 0
    row = loop.log.frames()[-1]
    assert math.isnan(row.trigger)
    assert math.isnan(row.stick)
    assert row.command_vx == 0.0


@pytest.mark.parametrize("first", [False, True])
def test_a_motion_source_that_raises_is_a_fault_and_the_robot_is_told_to_stop(
    first: bool,
) -> None:
    loop, op = _ideal_loop(first)
    for k in range(1, 20):  # moving, the pad on the part
        op.feed(DeviceInput(1.0, None, 1.0, k * DT))
        loop.tick(k * DT)
    assert loop.log.frames()[-1].command_vx > 0.0

    def broken(t: float, _: object) -> tuple[float, float]:
        raise RuntimeError("motion planner gone")

    loop.motion = broken
    op.feed(DeviceInput(1.0, None, 1.0, 20 * DT))
    cmd = loop.tick(20 * DT)  # does not raise
    row = loop.log.frames()[-1]
    assert loop.faults == 1
    assert str(loop.last_error) == "motion planner gone"
    assert (row.command_vx, row.command_vy) == (0.0, 0.0)
    assert math.isfinite(cmd.force)
    assert row.force_command == cmd.force  # the tick still commanded a force and logged it


def test_stale_operator_input_is_logged_as_no_stick() -> None:
    loop, op = _ideal_loop(False)
    op.feed(DeviceInput(0.7, None, 1.0, DT))
    loop.tick(DT)
    assert loop.log.frames()[-1].stick == pytest.approx(0.7)
    t = DT + 2 * loop.controller.config.max_input_age  # nothing new arrived since
    cmd = loop.tick(t)
    row = loop.log.frames()[-1]
    assert cmd.reason is CommandReason.STALE_INPUT
    assert cmd.force == 0.0
    assert math.isnan(row.stick)  # the motion was not asked for anything
    assert row.command_vx <= loop.log.frames()[-2].command_vx  # braking, not driven on


class SkewedOperator:
    """An operator on a host whose clock runs ``ahead`` s in front; silent from ``until``."""

    def __init__(self, ahead: float, until: float, stick: float = 0.0) -> None:
        self.ahead, self.until, self.stick = ahead, until, stick

    def read(self, t: float) -> object:
        from teleosand.errors import GamepadDisconnectedError
        from teleosand.teleop.operators import OperatorInput

        if t >= self.until:
            raise GamepadDisconnectedError("the publisher stopped")
        return OperatorInput(self.stick, 1.0, Mode.DEPTH, t + self.ahead)


def skewed_run(ahead: float) -> list[CommandReason]:
    run = run_teleop_sim(PART, cfg(), SkewedOperator(ahead, 0.3),  # type: ignore[arg-type]
                         sinusoid_motion(0.085, 4.0), plant=PLANTS["ideal"], duration=1.0,
                         grid=None)  # fmt: skip
    check_invariants(run.series)
    return reasons(run.series)


def test_an_input_stamped_in_the_future_is_not_hidden_by_fresh_ones() -> None:
    # The robot's state is fresh at every tick; the operator's stamp is 3 s ahead.
    r = skewed_run(3.0)
    assert set(r) == {CommandReason.INVALID_INPUT}  # not the force for 3 s after it stopped
    r = skewed_run(0.002)  # within max_future: clock jitter, accepted
    assert r[250] is CommandReason.DEPTH_CONTROL
    assert r[-1] is CommandReason.STALE_INPUT  # aged on its own stamp once it stopped
    first = r.index(CommandReason.STALE_INPUT)
    assert first == pytest.approx(1000 * (0.299 + 0.002 + AGE), abs=1.5)


def stick_run(operator: object, duration: float) -> dict[str, np.ndarray]:
    from teleosand.control import PROFILES, StickMapping
    from teleosand.teleop.operators import StickMotion

    motion = StickMotion(StickMapping(PROFILES["ch5"], (-1.0, 1.0), 0.0))
    run = run_teleop_sim(PART, cfg(), operator, motion, plant=PLANTS["ideal"],  # type: ignore[arg-type]
                         duration=duration, grid=None)  # fmt: skip
    check_invariants(run.series)
    return run.series


def test_an_operator_from_ahead_stays_refused_when_the_clock_catches_up() -> None:
    # Silent from 1 s, its last message stamped 4 s: at 4 s it is no longer ahead.
    s = stick_run(SkewedOperator(3.0, 1.0, stick=0.5), 4.5)
    assert set(reasons(s)) == {CommandReason.INVALID_INPUT, CommandReason.STALE_INPUT}
    assert np.all(s["force_command"] == 0.0)  # 16 N for 50 ms at 4 s, before
    assert np.all(s["command_vx"] == 0.0)


def test_an_operator_stamped_in_the_future_does_not_drive_the_robot() -> None:
    # The operator's host runs 3 s ahead and holds the stick at 0.5, silent from 1 s.
    s = stick_run(SkewedOperator(3.0, 1.0, stick=0.5), 3.5)
    assert set(reasons(s)) == {CommandReason.INVALID_INPUT}
    assert np.all(s["command_vx"] == 0.0)  # refused by the controller, braked by the motion
    assert np.all(np.isnan(s["stick"]))
    # within max_future (clock jitter) the same operator drives it
    s = stick_run(SkewedOperator(0.002, 1.0, stick=0.5), 1.5)
    assert s["command_vx"][500] > 0.05
    assert s["command_vx"][-1] == 0.0  # silent for 0.5 s: braked


def test_after_the_clock_steps_back_an_old_clock_operator_does_not_drive_the_robot() -> None:
    from teleosand.control import PROFILES, StickMapping
    from teleosand.teleop.operators import OperatorInput, StickMotion

    class Silenced:  # live until the clock steps back, then its last message stays
        last: OperatorInput | None = None

        def read(self, t: float) -> OperatorInput:
            if self.last is None or t >= self.last.stamp:
                self.last = OperatorInput(0.5, 1.0, Mode.DEPTH, t)
            return self.last

    robot = SteppingRobot()
    unit = SimForceUnit(SimClock(), bandwidth=None, min_force=0.0)
    motion = StickMotion(StickMapping(PROFILES["ch5"], (-1.0, 1.0), 0.0))
    loop = TeleopLoop(TeleopController(cfg()), robot, unit, Silenced(), motion,
                      part_curvature(PART))  # fmt: skip
    for t in [k * DT for k in range(1000)] + [0.999 - 5.0 + k * DT for k in range(3000)]:
        robot.t = t
        loop.tick(t)
    vx = loop.log.arrays()["command_vx"]
    assert vx[999] > 0.05  # driven before the step
    assert vx[-1] == 0.0  # the old clock's message is in the future: the stick brakes
    assert np.all(np.diff(vx[1000:]) <= 0.0)


@pytest.mark.parametrize("stick", [math.nan, math.inf, 1e30, -1e30, 1.5])
def test_a_broken_stick_reading_is_invalid_input_and_the_robot_stops(stick: float) -> None:
    from teleosand.control import PROFILES, StickMapping
    from teleosand.teleop.operators import StickMotion

    op = ScriptedOperator(lambda t: (stick if t >= 0.3 else 0.5, 1.0, Mode.DEPTH))
    motion = StickMotion(StickMapping(PROFILES["ch5"], (-0.09, 0.09), 0.0))
    run = run_teleop_sim(PART, cfg(), op, motion, plant=PLANTS["ideal"], duration=0.8,
                         grid=None)  # fmt: skip
    s = run.series
    check_invariants(s)
    r = reasons(s)
    broken = s["t"] >= 0.3 - 1e-9
    assert r[100] is CommandReason.DEPTH_CONTROL
    assert {r[i] for i in np.flatnonzero(broken)} == {CommandReason.INVALID_INPUT}
    assert np.all(s["force_command"][broken] == 0.0)
    assert np.all(np.diff(np.abs(s["command_vx"][broken])) <= 0.0)  # braking, not speeding up
    assert s["command_vx"][-1] == 0.0


class SteppingRobot(Robot):
    """A robot that reports whatever clock it is told, moving at the velocity commanded."""

    def __init__(self) -> None:
        self.t = 0.0
        self.velocity = (0.0, 0.0)

    def state(self) -> RobotState:
        return RobotState((0.0, 0.0), self.velocity, self.t)

    def command_velocity(self, velocity: tuple[float, float], t: float) -> None:
        self.velocity = velocity


class FeedRecorder(TeleopController):
    """The controller, keeping the velocity of every tick's inputs."""

    def __init__(self, config: ControllerConfig) -> None:
        super().__init__(config)
        self.fed: list[tuple[float, float] | None] = []

    def step(self, t: float, inputs: ControlInputs | None) -> ForceCommand:
        self.fed.append(None if inputs is None else inputs.velocity)
        return super().step(t, inputs)


def test_after_the_clock_steps_back_the_commanded_velocity_feed_recovers() -> None:
    robot, ctl = SteppingRobot(), FeedRecorder(cfg())
    unit = SimForceUnit(SimClock(), bandwidth=None, min_force=0.0)
    operator = ScriptedOperator(constant_trigger(1.0, Mode.DEPTH))
    loop = TeleopLoop(ctl, robot, unit, operator, lambda t, op: (0.1, 0.0),
                      part_curvature(PART), velocity_feed=0.0)  # fmt: skip
    for t in [k * DT for k in range(300)] + [0.299 - 5.0 + k * DT for k in range(300)]:
        robot.t = t
        cmd = loop.tick(t)
    assert ctl.fed[-1] == (0.1, 0.0)  # the newest command on the new clock, not none at all
    assert cmd.reason is CommandReason.DEPTH_CONTROL


@pytest.mark.parametrize("first", [False, True])
def test_the_controller_sees_the_newest_motion_command_with_its_time(first: bool) -> None:
    """The stationary detector's lead on the robot: the command last sent, and when."""
    loop, op = _ideal_loop(first)
    seen: list[ControlInputs | None] = []
    step = loop.controller.step

    def spy(t: float, inputs: ControlInputs | None) -> ForceCommand:
        seen.append(inputs)
        return step(t, inputs)

    loop.controller.step = spy  # type: ignore[method-assign]
    for k in range(1, 20):
        op.feed(DeviceInput(1.0, None, 1.0, k * DT))
        loop.tick(k * DT)
    s = loop.log.arrays()
    for k, u in enumerate(seen):
        assert u is not None
        j = k if first else k - 1  # commanded after the step, the previous tick's
        if j < 0:
            assert u.commanded_velocity is None
            continue
        assert u.commanded_velocity == (s["command_vx"][j], s["command_vy"][j])
        assert u.command_stamp == s["t"][j]
