"""Fault injection: bad, stale and random inputs never give an unsafe command."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.control import (
    CommandReason,
    ControlInputs,
    ControllerConfig,
    ForceCommand,
    Mode,
    TeleopController,
    TriggerScale,
)
from teleosand.removal import Sander, TimeWear, VolumeWear, max_force_within_model

from .helpers import KP, config, inputs

SLEW, FMIN, FMAX, AGE, DT = 200.0, 1.0, 40.0, 0.05, 1e-3
GAP, FUTURE = 0.02, 0.005  # the defaults of max_slew_gap and max_future
BAD = [math.nan, math.inf, -math.inf]


def controller() -> TeleopController:
    return TeleopController(
        config(slew_rate=SLEW, min_force=FMIN, max_force=FMAX, max_input_age=AGE)
    )


def check(prev: float, cmd: ForceCommand, dt: float) -> None:
    """The invariants of every command: finite, in range, within the slew limit."""
    f = cmd.force
    assert math.isfinite(f)
    assert f == 0.0 or FMIN <= f <= FMAX
    step = SLEW * min(dt, GAP)  # a long gap between ticks earns no larger step
    if cmd.safe:
        assert f == 0.0
    elif prev == 0.0:
        assert f <= max(FMIN, step) + 1e-12  # touch-down
    elif cmd.model_limited and f < prev:
        pass  # falls to the pad model's bound at once, the safe direction
    else:
        assert abs(f - prev) <= step + 1e-9


def run_until_steady(ctl: TeleopController, n: int = 300) -> float:
    f = 0.0
    for k in range(n):
        cmd = ctl.step(k * DT, inputs(k * DT))
        check(f, cmd, DT)
        f = cmd.force
    assert f > 10.0
    return (n - 1) * DT


BAD_INPUTS = [
    ("velocity", (v, 0.0)) for v in BAD
] + [
    ("velocity", (5.0, 0.0)),  # huge
    ("k1", math.nan), ("k2", -math.inf), ("k1", 1e6), ("k2", 3.0),  # k2 > k1
    ("k2_direction", (0.0, 2.0)), ("k2_direction", (math.nan, 1.0)), ("k2_direction", math.inf),
    ("trigger", math.nan), ("trigger", -0.5), ("trigger", 1.5), ("trigger", math.inf),
    ("orbital_speed", -350.0), ("orbital_speed", math.nan),  # 0 rad/s is a stalled sander
    ("orbital_speed", 1e9), ("mode", "depth"), ("stamp", math.nan),
    ("stick", math.nan), ("stick", -math.inf), ("stick", 1.5), ("stick", "0.5"),
    ("stamps", (("operator", math.nan),)), ("stamps", (("robot", "now"),)), ("stamps", 3.0),
]  # fmt: skip


@pytest.mark.parametrize(("field", "value"), BAD_INPUTS)
def test_invalid_input_gives_zero_force_at_once_and_recovers(field: str, value: object) -> None:
    ctl = controller()
    t = run_until_steady(ctl) + DT
    cmd = ctl.step(t, inputs(t, **{field: value}))
    assert cmd.reason is CommandReason.INVALID_INPUT
    assert cmd.force == 0.0
    assert cmd.fault
    assert cmd.detail  # says what was wrong
    f = 0.0
    for k in range(1, 400):  # recovery: touch-down, then slewed back up
        cmd = ctl.step(t + k * DT, inputs(t + k * DT))
        check(f, cmd, DT)
        f = cmd.force
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    assert f > 10.0


def test_stale_input_reaches_safe_state_within_one_tick_of_the_age() -> None:
    ctl = controller()
    t0 = run_until_steady(ctl)
    frozen = inputs(t0)
    f, k = 0.0, 1
    while True:
        t = t0 + k * DT
        cmd = ctl.step(t, frozen)
        if t - t0 <= AGE:
            assert cmd.reason is CommandReason.DEPTH_CONTROL
        else:
            assert cmd.reason is CommandReason.STALE_INPUT
            assert cmd.force == 0.0
            assert t - t0 <= AGE + DT  # the first tick past the age
            break
        f = cmd.force
        k += 1
    assert f > 0.0
    t = t0 + (k + 1) * DT
    assert ctl.step(t, inputs(t)).reason is CommandReason.DEPTH_CONTROL  # recovers


def test_future_stamp_and_backwards_clock_are_invalid() -> None:
    ctl = controller()
    t = run_until_steady(ctl)
    assert ctl.step(t + DT, inputs(t + 1.0)).reason is CommandReason.INVALID_INPUT
    assert ctl.step(t, inputs(t)).reason is CommandReason.INVALID_INPUT  # t went back
    assert ctl.step(math.nan, inputs(t)).reason is CommandReason.INVALID_INPUT
    assert ctl.step(t + 2 * DT, None).reason is CommandReason.NO_INPUT


def test_negative_speed_components_are_fine_but_negative_trigger_is_not() -> None:
    ctl = controller()
    t = run_until_steady(ctl) + DT
    assert ctl.step(t, inputs(t, velocity=(-0.1, -0.02))).reason is CommandReason.DEPTH_CONTROL


finite = st.floats(allow_nan=True, allow_infinity=True, width=64)
small = st.one_of(st.floats(-0.3, 0.3), finite)
curv = st.one_of(st.floats(-5.0, 5.0), finite)


@st.composite
def tick(draw: st.DrawFn) -> tuple[float, ControlInputs | None]:
    dt = draw(st.sampled_from([1e-3, 1e-3, 1e-3, 2e-3, 0.0, 0.02, 0.08]))
    if draw(st.integers(0, 30)) == 0:
        return dt, None
    k1 = draw(curv)
    k2 = draw(st.one_of(curv, st.just(k1 * 0.66 if math.isfinite(k1) else 0.0)))
    lag = draw(st.sampled_from([0.0, 0.0, 0.0, 0.01, 0.04, 0.06, 1.0, -0.01, math.nan]))
    direction = draw(st.one_of(st.just((0.0, 1.0)), st.tuples(small, small), finite))
    sources = st.tuples(st.sampled_from(["operator", "robot"]), st.sampled_from(
        [0.0, 0.0, 0.01, 0.06, -0.003, -0.01, -3.0, math.nan]))  # fmt: skip
    u = ControlInputs(
        (draw(small), draw(small)),
        k1,
        k2,
        direction,
        draw(st.one_of(st.floats(0.0, 1.0), finite)),
        draw(st.sampled_from([Mode.DEPTH, Mode.FORCE])),
        -lag,  # stamps relative to the tick; shifted by on_clock
        draw(st.one_of(st.none(), st.floats(50.0, 400.0), finite)),
        draw(st.one_of(st.none(), st.floats(-1.0, 1.0), finite)),
        tuple((name, -lag) for name, lag in draw(st.lists(sources, max_size=3))),
    )
    return dt, u


def on_clock(u: ControlInputs, t: float) -> ControlInputs:
    """``u`` with its stamps, drawn relative to the tick, at tick time ``t``."""
    return replace(u, stamp=t + u.stamp, stamps=tuple((n, t + s) for n, s in u.stamps))


def ages_ok(u: ControlInputs, t: float) -> bool:
    """Whether every stamp of ``u`` is within the watchdog's age and not too far ahead."""
    return all(-FUTURE <= t - s <= AGE for s in (u.stamp, *(s for _, s in u.stamps)))


@settings(max_examples=150, deadline=None)
@given(st.lists(tick(), min_size=1, max_size=120))
def test_random_input_streams_keep_every_invariant(
    stream: list[tuple[float, ControlInputs | None]],
) -> None:
    ctl = controller()
    t, f = 0.0, 0.0
    for dt, u in stream:
        t += dt
        if u is not None:
            u = on_clock(u, t)
        cmd = ctl.step(t, u)
        check(f, cmd, dt)
        if u is None:
            assert cmd.reason is CommandReason.NO_INPUT
        elif not ages_ok(u, t):
            assert cmd.safe
        f = cmd.force


WORN = [
    (VolumeWear(0.4, 1e-7), 0.0),  # wears within the stream
    (VolumeWear(0.0, 1e-12), 1.0),  # worn to nothing: the compensation is unbounded
    (TimeWear(0.5, 0.05), 0.0),
]


@pytest.mark.parametrize(("wear", "used"), WORN)
@settings(max_examples=60, deadline=None)
@given(stream=st.lists(tick(), min_size=1, max_size=120))
def test_random_input_streams_on_a_wearing_sheet_keep_every_invariant(
    wear: VolumeWear | TimeWear, used: float, stream: list[tuple[float, ControlInputs | None]]
) -> None:
    ctl = TeleopController(config(slew_rate=SLEW, min_force=FMIN, max_force=FMAX,
                                  max_input_age=AGE, wear=wear, paper_used=used))  # fmt: skip
    t, f, state = 0.0, 0.0, used
    for dt, u in stream:
        t += dt
        if u is not None:
            u = on_clock(u, t)
        cmd = ctl.step(t, u)
        check(f, cmd, dt)
        if u is None:
            assert cmd.reason is CommandReason.NO_INPUT
        elif not ages_ok(u, t):
            assert cmd.safe
        assert math.isfinite(ctl.paper_used)
        assert ctl.paper_used >= state  # a sheet only wears
        assert wear.floor <= ctl.efficiency <= 1.0
        f, state = cmd.force, ctl.paper_used


@settings(max_examples=100, deadline=None)
@given(st.lists(tick(), min_size=1, max_size=120))
def test_random_streams_on_a_pad_trusted_to_5_percent_stay_within_its_bound(
    stream: list[tuple[float, ControlInputs | None]],
) -> None:
    # Bounds of a few to tens of newtons over these curvatures: the clamp binds often.
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009, max_compression_fraction=0.05)
    ctl = TeleopController(
        ControllerConfig(pad, KP, slew_rate=SLEW, min_force=FMIN, max_force=FMAX, max_input_age=AGE)
    )
    t, f = 0.0, 0.0
    for dt, u in stream:
        t += dt
        if u is not None:
            u = on_clock(u, t)
        cmd = ctl.step(t, u)
        check(f, cmd, dt)
        if not cmd.safe:
            assert u is not None
            assert cmd.force <= max_force_within_model(u.k1, u.k2, pad)
        f = cmd.force


def test_a_falling_bound_lowers_the_force_at_once() -> None:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009, max_compression_fraction=0.05)
    cfg = ControllerConfig(pad, KP, slew_rate=1000.0, targets=TriggerScale(30e-6, 40.0))
    ctl = TeleopController(cfg)
    t = 0.0
    for _ in range(100):  # constant force on a flat part: rises at the slew rate to 40 N
        cmd = ctl.step(t, inputs(t, k1=0.0, k2=0.0, mode=Mode.FORCE))
        t += 1e-3
    assert (cmd.force, cmd.model_limited) == (40.0, False)
    bound = max_force_within_model(2.0, 1.33, pad)  # about 29 N
    assert bound < 40.0 - 1000.0 * 1e-3
    cmd = ctl.step(t, inputs(t, mode=Mode.FORCE))  # onto the curved part
    assert cmd.model_limited
    assert cmd.force == bound
    assert not cmd.safe


HUGE = 10**5000  # an int no float can hold, and too long for repr() (4300 digits)

HUGE_INPUTS = [
    pytest.param("stamp", HUGE, id="stamp"),
    pytest.param("k1", HUGE, id="k1"),
    pytest.param("k2", -HUGE, id="k2"),
    pytest.param("k2_direction", HUGE, id="angle"),
    pytest.param("k2_direction", (HUGE, 0.0), id="direction"),
    pytest.param("velocity", (HUGE, 0.0), id="vx"),
    pytest.param("velocity", (0.0, -HUGE), id="vy"),
    pytest.param("trigger", HUGE, id="trigger"),
    pytest.param("orbital_speed", HUGE, id="orbital_speed"),
]


@pytest.mark.parametrize(("field", "value"), HUGE_INPUTS)
def test_an_int_too_large_for_a_float_is_invalid_input(field: str, value: object) -> None:
    ctl = controller()
    t = run_until_steady(ctl) + DT
    cmd = ctl.step(t, inputs(t, **{field: value}))
    assert (cmd.reason, cmd.force) == (CommandReason.INVALID_INPUT, 0.0)
    assert field in cmd.detail
    t += DT
    assert ctl.step(t, inputs(t)).reason is CommandReason.DEPTH_CONTROL  # recovers


def test_a_tick_time_too_large_for_a_float_is_invalid_input() -> None:
    ctl = controller()
    t = run_until_steady(ctl) + DT
    cmd = ctl.step(HUGE, inputs(t))
    assert (cmd.reason, cmd.force) == (CommandReason.INVALID_INPUT, 0.0)
    assert cmd.detail.startswith("t:")
    assert ctl.step(t, inputs(t)).reason is CommandReason.DEPTH_CONTROL


def test_a_clock_stepped_back_is_adopted_and_the_next_valid_tick_recovers() -> None:
    ctl = controller()
    t = run_until_steady(ctl) - 5.0  # the clock steps back by 5 s (a bag replayed)
    cmd = ctl.step(t, inputs(t))
    assert (cmd.reason, cmd.force) == (CommandReason.INVALID_INPUT, 0.0)
    detail = cmd.detail
    f = 0.0
    for k in range(1, 300):
        cmd = ctl.step(t + k * DT, inputs(t + k * DT))
        check(f, cmd, DT)
        if k == 1:
            assert cmd.reason is CommandReason.DEPTH_CONTROL  # recovered at once
            assert cmd.force == FMIN  # touch-down
        f = cmd.force
    assert f > 10.0  # slewed back up, on the new clock
    assert "back" in detail


def test_after_a_stalled_loop_the_force_rises_by_at_most_the_stated_tick_gap() -> None:
    ctl = TeleopController(config())  # the defaults: 500 N/s
    t = 0.0
    for _ in range(300):  # constant force at a tenth of the trigger: 1.85 N
        cmd = ctl.step(t, inputs(t, mode=Mode.FORCE, trigger=0.1))
        t += 1e-3
    assert cmd.force == pytest.approx(1.85)
    t += 0.05  # the loop stalls for 50 ms, then the trigger is pulled fully
    cmd = ctl.step(t, inputs(t, mode=Mode.FORCE, trigger=1.0))
    assert cmd.force <= 1.85 + 500.0 * 0.02 + 1e-9  # not 1.85 + 500 N/s * 50 ms = 18.5 N
    assert cmd.slew_limited
    # at 5 Hz each tick counts at most max_slew_gap, not 200 ms
    ctl = TeleopController(config(max_slew_gap=0.01))
    forces = [ctl.step(k * 0.2, inputs(k * 0.2, mode=Mode.FORCE)).force for k in range(6)]
    steps = [b - a for a, b in itertools.pairwise(forces)]
    assert forces[1] == 500.0 * 0.01  # touch-down: at most one gap's rise
    assert max(steps) <= 500.0 * 0.01 + 1e-9
    assert forces[-1] > forces[1]


@pytest.mark.parametrize("mode", [Mode.DEPTH, Mode.FORCE])
@pytest.mark.parametrize("speed", [0.0, 1.0, 10.0, 99.0])
def test_an_orbital_speed_below_the_floor_is_a_stalled_sander(mode: Mode, speed: float) -> None:
    ctl = controller()
    t = run_until_steady(ctl) + DT
    cmd = ctl.step(t, inputs(t, mode=mode, orbital_speed=speed))
    assert (cmd.safe, cmd.force) == (True, 0.0)  # not the most force the unit has
    assert cmd.reason is CommandReason.SANDER_STALLED
    assert cmd.fault
    assert "orbital_speed" in cmd.detail
    t += DT
    cmd = ctl.step(t, inputs(t, mode=mode, orbital_speed=350.0))
    assert not cmd.safe  # recovers once the sander is up to speed
    ctl = TeleopController(config(min_orbital_speed=5.0))
    ctl.step(0.0, None)
    stalled = ctl.step(DT, inputs(DT, mode=mode, orbital_speed=speed)).reason
    assert (stalled is CommandReason.SANDER_STALLED) == (speed < 5.0)


def steady_force(ctl: TeleopController, speed: float) -> ForceCommand:
    for k in range(300):
        cmd = ctl.step(k * DT, inputs(k * DT, orbital_speed=speed))
    return cmd


def test_a_slowing_sander_is_not_pressed_harder_than_at_the_law_floor() -> None:
    # "A stalling sander is a fault, not a reason to press harder": the law compensates a
    # slower sander down to law_orbital_floor of its nominal 350 rad/s, no further.
    cmds = {
        speed: steady_force(TeleopController(config(max_force=80.0)), speed)
        for speed in (350.0, 300.0, 280.0, 200.0, 130.0, 100.0)
    }
    forces = {w: c.force for w, c in cmds.items()}
    print({w: round(f, 2) for w, f in forces.items()})
    assert forces[350.0] < forces[300.0] < forces[280.0]  # a droop is compensated
    assert forces[130.0] < 1.4 * forces[350.0]  # 68 N, past the unit's 60 N, before
    assert forces[280.0] == forces[200.0] == forces[130.0] == forces[100.0]
    for speed, cmd in cmds.items():
        assert cmd.reason is CommandReason.DEPTH_CONTROL
        assert ("law_orbital_floor" in cmd.detail) == (speed < 280.0)  # named where it bites
    full = steady_force(TeleopController(config(max_force=80.0, law_orbital_floor=0.2)), 130.0)
    assert full.force == pytest.approx(forces[350.0] * 350.0 / 130.0, rel=0.3)  # compensated
    assert full.detail == ""


@pytest.mark.parametrize("floor", [0.0, -0.1, 1.01, math.nan])
def test_the_law_floor_is_a_share_of_the_nominal_orbital_speed(floor: float) -> None:
    from teleosand.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="law_orbital_floor"):
        config(law_orbital_floor=floor)


@pytest.mark.parametrize("silent", ["operator", "twist", "pose", "curvature", "orbital_speed"])
def test_a_stale_input_names_the_source_that_went_silent(silent: str) -> None:
    ctl = controller()
    t = run_until_steady(ctl) + DT
    names = ("operator", "twist", "pose", "curvature", "orbital_speed")
    stamps = tuple((n, t - 0.2 if n == silent else t - 0.01) for n in names)
    cmd = ctl.step(t, inputs(t - 0.2, stamps=stamps, orbital_speed=350.0))
    print(cmd.detail)
    assert cmd.reason is CommandReason.STALE_INPUT
    assert cmd.detail.startswith(f"{silent} 0.2 s old")  # not "inputs", the oldest of them
    ahead = tuple((n, t + 0.5 if n == silent else t) for n in names)
    cmd = ctl.step(t + DT, inputs(t, stamps=ahead, orbital_speed=350.0))
    assert cmd.reason is CommandReason.INVALID_INPUT
    assert cmd.detail.startswith(f"{silent} stamped")


def test_the_axis_tolerance_holds_for_the_stick_and_the_trigger_alike() -> None:
    ctl = controller()
    t = run_until_steady(ctl)
    for stick, trigger, ok in [
        (1.0009, 1.0, True),
        (-1.0009, 1.0, True),
        (0.0, 1.0009, True),  # refused before, where a stick that far out was accepted
        (0.0, -0.0009, True),
        (1.0011, 1.0, False),
        (0.0, 1.0011, False),
        (0.0, -0.0011, False),
    ]:
        t += DT
        cmd = ctl.step(t, inputs(t, stick=stick, trigger=trigger))
        assert (cmd.reason is not CommandReason.INVALID_INPUT) == ok, (stick, trigger, cmd.detail)
    t += DT
    full = ctl.step(t, inputs(t, mode=Mode.FORCE, trigger=1.0009))
    assert full.requested == pytest.approx(config().targets.max_force)  # read as full, no more


@pytest.mark.parametrize("future", [0.1, 1.0, 5.0])
def test_max_future_must_be_below_max_input_age(future: float) -> None:
    from teleosand.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match=r"max_future.*max_input_age"):
        config(max_future=future)


moment = st.one_of(st.floats(-0.02, 0.02), st.floats(-0.4, 0.4), st.just(0.0), finite)
angle = st.one_of(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.just(0.0), finite)


@st.composite
def loaded_tick(draw: st.DrawFn) -> tuple[float, ControlInputs | None]:
    """Mostly valid ticks in contact (flat or curved), with moments and a tilt drawn, some
    of them broken: the stream reaches the tilted law and its faults."""
    dt = draw(st.sampled_from([1e-3, 1e-3, 1e-3, 2e-3, 0.02, 0.08]))
    if draw(st.integers(0, 40)) == 0:
        return dt, None
    if draw(st.booleans()):
        k1 = k2 = 0.0
    else:
        k1 = draw(st.floats(-3.0, 5.0))
        k2 = draw(st.floats(-3.0, k1))
    heading = draw(st.floats(-math.pi, math.pi))
    speed = draw(st.floats(0.0, 0.3))
    pair = st.one_of(st.tuples(moment, moment), st.tuples(moment, moment), st.none())
    tilt = st.one_of(st.tuples(angle, angle), st.tuples(angle, angle), st.none())
    u = inputs(
        0.0,
        velocity=(speed * math.cos(heading), speed * math.sin(heading)),
        k1=k1,
        k2=k2,
        k2_direction=draw(st.floats(-math.pi, math.pi)),
        trigger=draw(st.floats(0.0, 1.0)),
        mode=draw(st.sampled_from([Mode.DEPTH, Mode.FORCE])),
        moments=draw(pair),
        tilt=draw(tilt),
        stamps=(("moments", -draw(st.sampled_from([0.0, 0.0, 0.0, 0.0, 0.01, 0.2]))),),
    )
    return dt, u


@pytest.mark.parametrize("source", ["measured", "tilt"])
@settings(max_examples=40, deadline=None)
@given(stream=st.lists(loaded_tick(), min_size=1, max_size=60))
def test_random_moments_and_tilts_keep_every_invariant(
    source: str, stream: list[tuple[float, ControlInputs | None]]
) -> None:
    from teleosand.removal.tilt import tipping_force

    ctl = TeleopController(
        config(slew_rate=SLEW, min_force=FMIN, max_force=FMAX, max_input_age=AGE, moments=source)
    )
    t, f = 0.0, 0.0
    for dt, u in stream:
        t += dt
        if u is not None:
            u = on_clock(u, t)
        cmd = ctl.step(t, u)
        check(f, cmd, dt)
        if not cmd.safe:
            assert u is not None
            assert cmd.force <= max_force_within_model(u.k1, u.k2, ctl.config.sander) + 1e-9
            pair = u.moments if source == "measured" else u.tilt
            assert pair is not None
            assert all(math.isfinite(x) for x in pair)
            if source == "measured":
                assert cmd.force > tipping_force(*pair, sander=ctl.config.sander)
        f = cmd.force
