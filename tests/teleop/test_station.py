"""The virtual sanding station: the thesis's motion limits, the controller, the removal."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from teleosand.control import PROFILES, Mode, MotionCueDetector, TriggerScale
from teleosand.parts import FlatPart, VariableCurvaturePart
from teleosand.removal import Preston, Sander, depth_for_force
from teleosand.sim import Samples, Trajectory, simulate
from teleosand.sim.strategy import Strategy
from teleosand.teleop.operators import DeviceInput
from teleosand.teleop.station import SandingStation, surface_heights

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
KP = Preston(1.362e-9)
DT = 1.0 / 60.0


def _station(
    mode: Mode = Mode.FORCE, profile: str = "ch7", part: object = None, **kw: object
) -> SandingStation:
    return SandingStation(
        part or FlatPart(0.25, 0.06),  # type: ignore[arg-type]
        sander=PAD,
        preston=KP,
        mode=mode,
        targets=TriggerScale(7e-6, 18.5),
        profile=PROFILES[profile],
        **kw,  # type: ignore[arg-type]
    )


def _drive(st: SandingStation, script: list[tuple[float, float | None, float | None, float]]):
    """Run (seconds, stick, target, trigger) segments with a fresh input every frame."""
    for seconds, stick, target, trigger in script:
        for _ in range(round(seconds / st.dt)):
            st.step(DeviceInput(stick, target, trigger, st.t))
    return st.series()


@pytest.mark.parametrize("profile", ["ch5", "ch6", "ch7"])
def test_gamepad_motion_keeps_the_thesis_limits(profile: str) -> None:
    p = PROFILES[profile]
    st = _station(profile=profile)
    rng = np.random.default_rng(1)
    script = [
        (float(rng.uniform(0.2, 2.5)), float(rng.uniform(-1, 1)), None, 1.0) for _ in range(20)
    ]
    s = _drive(st, script)
    v, x = s["vx"], s["x"]
    assert np.abs(v).max() <= p.max_speed + 1e-12
    assert np.abs(v).max() > 0.5 * p.max_speed
    accel = np.diff(np.concatenate([[0.0], v])) / DT
    lo, hi = st.travel
    inner = (x > lo + 1e-9) & (x < hi - 1e-9)
    if math.isinf(p.end_deceleration):  # ch. 5, 6: stopped at once at the end of travel only
        assert np.abs(accel[inner]).max() <= p.max_acceleration + 1e-9
    else:  # ch. 7: bounded everywhere, the ends included
        assert np.abs(accel).max() <= p.max_acceleration + 1e-9
    assert x.min() >= lo
    assert x.max() <= hi


def test_mouse_follow_keeps_the_limits_and_reaches_the_pointer() -> None:
    st = _station()
    s = _drive(st, [(3.0, None, 0.05, 0.0), (4.0, None, -0.08, 0.0), (2.0, None, 5.0, 0.0)])
    v = s["vx"]
    assert np.abs(v).max() <= 0.18 + 1e-12
    assert np.abs(np.diff(np.concatenate([[0.0], v])) / DT).max() <= 0.12 + 1e-9
    k1, k2 = round(3.0 / DT) - 1, round(7.0 / DT) - 1
    assert s["x"][k1] == pytest.approx(0.05, abs=1e-3)
    assert s["x"][k2] == pytest.approx(-0.08, abs=2e-3)
    assert s["x"][-1] <= st.travel[1]  # a pointer past the end: the sander stops at the end


@pytest.mark.parametrize("profile", ["ch5", "ch7"])
@pytest.mark.parametrize(("speed", "within"), [(0.002, 0.15), (0.01, 0.25)])
def test_a_pointer_that_stops_reads_stationary_soon(
    profile: str, speed: float, within: float
) -> None:
    # The pointer moves at `speed` for 1 s, then holds: the sander arrives and stops exactly.
    st = _station(Mode.DEPTH, profile)
    for k in range(round(2.0 / DT)):
        st.step(DeviceInput(None, speed * min(k * DT, 1.0), 1.0, st.t))
    onset = next(f.t for f in st.frames if f.t > 1.0 and f.stationary)
    print(f"{profile} {speed * 1e3:g} mm/s: stationary {onset - 1.0:.3f} s after the stop")
    assert onset - 1.0 <= within  # an exponential approach took 0.58 s and 0.72 s
    assert all(f.stationary for f in st.frames if f.t >= onset)
    assert st.frames[-1].command_vx == 0.0
    assert st.frames[-1].x == pytest.approx(speed, abs=1e-4)


@pytest.mark.parametrize("profile", ["ch5", "ch7"])
@pytest.mark.parametrize("speed", [0.002, 0.005, 0.02])
def test_a_pointer_that_keeps_moving_is_never_stationary(profile: str, speed: float) -> None:
    st = _station(Mode.DEPTH, profile)
    for _ in range(round(2.0 / DT)):
        st.step(DeviceInput(None, -0.05 + speed * st.t, 1.0, st.t))
    assert not any(f.stationary for f in st.frames if f.t > 1.0)  # at -50 mm by then
    assert st.frames[-1].x == pytest.approx(-0.05 + speed * st.t, abs=speed * 0.2)  # following


def test_stale_input_lifts_the_pad_and_stops_the_sander() -> None:
    st = _station(input_timeout=0.25)
    _drive(st, [(1.0, 1.0, None, 1.0)])
    assert st.frames[-1].force_command > 0.0
    held = DeviceInput(1.0, None, 1.0, st.t)  # the page stops sending
    for _ in range(60):
        st.step(held)
    f = st.frames
    late = [fr for fr in f[-60:] if fr.t - held.stamp > 0.25]
    assert late
    assert all(fr.force_command == 0.0 and fr.reason == "stale-input" for fr in late)
    assert abs(f[-1].vx) < abs(f[-61].vx)  # braking at the acceleration limit
    none = _station()
    assert none.step(None).reason == "no-input"


def test_depth_mode_stationary_detection_applies_the_constant_force() -> None:
    st = _station(Mode.DEPTH)
    _drive(st, [(1.5, 1.0, None, 1.0), (1.5, 0.0, None, 0.8)])  # move, then hold still
    moving = st.frames[round(1.4 / DT)]
    still = st.frames[-1]
    assert moving.reason == "depth-control"
    assert not moving.stationary
    assert still.vx == 0.0
    assert still.stationary
    assert still.reason == "stationary"
    assert still.force_command == pytest.approx(0.8 * 18.5)
    law = depth_for_force(moving.force_command, abs(moving.vx), 0.0, 0.0, sander=PAD, preston=KP)
    assert float(law.depth) == pytest.approx(7e-6, rel=1e-9)  # the trigger was full


class _Given(Trajectory):
    def __init__(self, s: Samples) -> None:
        self.s = s

    def samples(self) -> Samples:
        return self.s

    @property
    def label(self) -> str:
        return "given"


class _Forces(Strategy):
    def __init__(self, f: np.ndarray) -> None:
        self.f = f

    def forces(self, state: object, **kw: object) -> np.ndarray:
        return self.f

    @property
    def label(self) -> str:
        return "given"


@pytest.mark.parametrize("part", [FlatPart(0.25, 0.06), VariableCurvaturePart(0.25, 0.06)])
def test_frame_by_frame_removal_is_the_simulators_over_the_whole_path(part: object) -> None:
    """Frames of substeps add up to one simulation of the concatenated path."""
    st = _station(Mode.DEPTH, part=part)
    _drive(st, [(1.2, 1.0, None, 1.0), (0.5, -1.0, None, 0.6), (0.6, 0.3, None, 1.0)])
    t, x, v, f = [0.0], [0.0], [0.0], [0.0]
    for prev, fr in zip([None, *st.frames[:-1]], st.frames, strict=True):
        x0 = 0.0 if prev is None else prev.x
        n = max(2, math.ceil(abs(fr.x - x0) / st.grid) + 1)
        s = np.linspace(0.0, 1.0, n)[1:]
        t0, v0, f0 = (0.0, 0.0, 0.0) if prev is None else (prev.t, prev.vx, prev.force_command)
        t += list(t0 + s * st.dt)
        x += list(x0 + s * (fr.x - x0))
        v += list(v0 + s * (fr.vx - v0))
        f += list(f0 + s * (fr.force_command - f0))
    n = len(t)
    whole = simulate(
        part,
        _Given(Samples(np.array(t), np.array(x), np.zeros(n), np.array(v), np.zeros(n))),
        _Forces(np.array(f)),
        sander=PAD,
        preston=KP,
        grid=st.grid,
    )
    assert whole.depth.max() > 1e-6
    np.testing.assert_allclose(st.depth, whole.depth, rtol=1e-9, atol=1e-9 * whole.depth.max())


def test_one_pass_at_constant_speed_leaves_no_frame_ripple() -> None:
    """Sub-stepping at the grid spacing: a 3 mm frame step does not print on the part."""
    st = _station(Mode.FORCE, profile="ch5")
    # To the left end with the pad lifted, then full stick right: 0.18 m/s from x = -6.5 mm.
    _drive(st, [(4.0, None, -1.0, 0.0), (2.0, 1.0, None, 1.0)])
    w = st.window
    x = st.x[w.cols]
    cruise = (x > 0.025) & (x < 0.06)  # the pad's whole diameter passed at 0.18 m/s here
    h = st.centreline[w.cols][cruise]
    # The law's depth is the average across the 2R removal width (eq. 3.5).
    across = st.depth[:, w.cols][:, cruise].sum(axis=0) * st.grid / (2.0 * PAD.pad_radius)
    expected = float(depth_for_force(18.5, 0.18, 0.0, 0.0, sander=PAD, preston=KP).depth)
    assert np.mean(across) == pytest.approx(expected, rel=0.01)
    assert (h.max() - h.min()) / h.mean() < 0.02  # ...evenly along the cruise


def test_window_excludes_a_pad_diameter_at_each_end() -> None:
    st = _station()
    w = st.window
    assert (w.x_min, w.x_max) == pytest.approx((-0.125 + 0.057, 0.125 - 0.057))
    assert (w.y_min, w.y_max) == pytest.approx((-0.5 * 0.0285, 0.5 * 0.0285))  # R/2 band
    assert st.window_depth().shape == (w.rows.stop - w.rows.start, w.cols.stop - w.cols.start)
    assert st.travel == pytest.approx((-0.0965, 0.0965))


def test_surface_heights_of_the_variable_part_bulge_more_on_the_right() -> None:
    part = VariableCurvaturePart(0.25, 0.06)
    x = np.linspace(-0.125, 0.125, 11)
    z = surface_heights(part, x, np.array([0.0, 0.03]))
    assert z[0, 5] == 0.0
    assert z[0, 10] < z[0, 0] < 0.0  # more curvature to the right: a deeper fall
    assert np.all(z[1] < z[0])  # convex across


# -- the station is the teleoperation loop --------------------------------------------------


def _script(st: SandingStation, k: int) -> DeviceInput | None:
    """Stick, then pointer, then silence (stale), then stick again; nothing at first."""
    if k < 3:
        return None
    if k < 150:
        return DeviceInput(0.9, None, 1.0, st.t)
    if k < 200:
        return DeviceInput(None, -0.05, 0.7, st.t)
    if k < 260:
        return DeviceInput(None, -0.05, 0.7, 199 / 60)  # the page stopped sending
    return DeviceInput(-0.6, None, 0.0 if k < 280 else 1.0, st.t)


def _same(a: tuple[object, ...], b: tuple[object, ...]) -> bool:
    return all(x == y or (x != x and y != y) for x, y in zip(a, b, strict=True))


def test_the_station_is_a_teleop_loop_with_an_ideal_plant() -> None:
    from teleosand.devices import IdealRobot, SimForceUnit
    from teleosand.teleop.loop import Frame, TeleopLog, TeleopLoop
    from teleosand.teleop.operators import FedOperator

    st = _station(Mode.DEPTH, part=VariableCurvaturePart(0.25, 0.06))
    assert isinstance(st.loop, TeleopLoop)
    assert st.loop.motion_first
    assert isinstance(st.robot, IdealRobot)
    assert st.loop.robot is st.robot
    assert isinstance(st.force_unit, SimForceUnit)
    assert st.force_unit.tau == 0.0
    assert isinstance(st.operator, FedOperator)
    assert st.loop.operator is st.operator
    assert st.controller is st.loop.controller
    for k in range(320):
        frame = st.step(_script(st, k))
        logged = Frame.from_row(st.loop.log.rows[-1])
        # Every frame is the loop's log row (its contact case the simulated pad's).
        assert _same(frame.row(), logged.row())
        assert frame.force_measured == frame.force_command  # the ideal force unit
        assert frame.command_vx == frame.vx  # the ideal robot
        assert frame.faults == 0
    assert list(st.series()) == list(TeleopLog.COLUMNS)


def test_stale_page_input_is_the_loops_watchdog_and_the_robot_brakes() -> None:
    st = _station(Mode.FORCE, input_timeout=0.25)
    for k in range(320):
        st.step(_script(st, k))
    f = st.frames
    assert [fr.reason for fr in f[:3]] == ["no-input"] * 3
    assert all(math.isnan(fr.trigger) and math.isnan(fr.stick) for fr in f[:3])
    last = 199 / 60
    stale = [fr for fr in f[200:260] if fr.t - last > 0.25 + 1e-9]
    fresh = [fr for fr in f[200:260] if fr.t - last < 0.25 - 1e-9]
    # The controller's max_input_age and the motion's freshness are the one input timeout.
    assert stale
    assert fresh
    assert all(fr.reason == "constant-force" and fr.force_command > 0.0 for fr in fresh)
    assert all(fr.reason == "stale-input" and fr.force_command == 0.0 for fr in stale)
    assert all(fr.stationary_p == 0.0 for fr in stale)  # the watchdog reset the detector
    speeds = [abs(fr.vx) for fr in stale]
    assert speeds[0] > 0.05
    assert speeds[-1] < speeds[0]
    assert all(b <= a for a, b in itertools.pairwise(speeds))  # braking, never pushing on
    assert f[265].reason == "hover"  # a fresh input, trigger released
    assert f[-1].reason == "constant-force"
    assert f[-1].force_command > 0.0


def _follow(st: SandingStation, x: float, target: float) -> float:
    """The pointer-follow rule, written out: close the gap in 0.1 s, brake at 80 %."""
    p = st.profile
    lo, hi = st.travel
    gap = min(max(target, lo), hi) - x
    brake = 0.8 * min(p.max_acceleration, p.end_deceleration)
    speed = min(p.max_speed, math.sqrt(2.0 * brake * abs(gap)), abs(gap) / 0.1)
    if speed <= 0.0:
        return 0.0
    return math.copysign(p.deadband + (1.0 - p.deadband) * speed / p.max_speed, gap)


def test_frames_are_motion_over_the_frame_then_the_force_for_it() -> None:
    """An independent re-run of the frame rule: the stick mapping moves the sander over the
    frame, then the controller sees the new velocity and the curvature at the new position."""
    from teleosand.control import ControlInputs, ControllerConfig, StickMapping, TeleopController

    part = VariableCurvaturePart(0.25, 0.06)
    for mode, profile in ((Mode.DEPTH, "ch7"), (Mode.FORCE, "ch5"), (Mode.DEPTH, "ch6")):
        st = _station(mode, profile, part)
        mapping = StickMapping(PROFILES[profile], st.travel, 0.0)
        mapping.update(0.0, 0.0)
        config = ControllerConfig(
            PAD,
            KP,
            targets=TriggerScale(7e-6, 18.5),
            max_input_age=0.25,
            cues=MotionCueDetector(command_lead=0.0, look_ahead=0.05),
        )
        ctl = TeleopController(config)
        t, x = 0.0, 0.0
        for k in range(320):
            u = _script(st, k)
            frame = st.step(u)
            t += 1.0 / 60.0
            demand = 0.0
            if u is not None and t - u.stamp <= 0.25:
                if u.stick is not None:
                    demand = u.stick
                elif u.target_x is not None:
                    demand = _follow(st, x, u.target_x)
            m = mapping.update(t, demand)
            c = part.curvature(m.position, 0.0)
            e = c.k2_direction
            inputs = None
            if u is not None:
                inputs = ControlInputs(
                    (m.velocity, 0.0),
                    float(c.k1),
                    float(c.k2),
                    (float(e[0]), float(e[1])),
                    u.trigger,
                    mode,
                    u.stamp,
                    commanded_velocity=(m.velocity, 0.0),  # the station commands first
                    command_stamp=t,
                    edge_distance=float(part.end_distance(m.position)),
                    edge_normal=(-1.0 if m.position < 0.0 else 1.0, 0.0),
                )
            cmd = ctl.step(t, inputs)
            x = m.position
            assert (frame.t, frame.x, frame.vx) == (t, m.position, m.velocity)
            assert (frame.force_command, frame.reason) == (cmd.force, cmd.reason.value)
            assert frame.stationary_p == cmd.stationary


def test_station_lets_the_stated_share_of_the_pad_over_the_ends() -> None:
    """Thesis ch. 5: a 0.3 m part with 30 % of the sander allowed over its ends."""
    R = PAD.pad_radius
    st = _station(Mode.DEPTH, profile="ch5", part=FlatPart(0.3, 0.06), max_overhang=0.3)
    assert st.travel[1] == pytest.approx(0.15 - 0.4 * R)
    s = _drive(st, [(2.0, 1.0, None, 1.0), (0.5, 0.0, None, 1.0)])
    assert s["x"][-1] == pytest.approx(st.travel[1])
    at_end = s["x"] > 0.15 - R
    assert at_end.any()
    assert set(s["reason"][at_end]) <= {"depth-control", "stationary"}
    # 30 % over: still pressing, at rest too (stationary, after the detector's 50 ms)
    resting = at_end & (s["reason"] == "stationary")
    assert resting.sum() > 10
    assert np.all(s["force_command"][resting] > 0.0)
    # the removal reaches the part's end, and the grid stops there
    assert st.x[-1] <= 0.15
    assert st.centreline[-1] > 0.0


def test_station_without_overhang_keeps_the_pad_on_the_part() -> None:
    st = _station(part=FlatPart(0.3, 0.06))
    assert st.travel[1] == pytest.approx(0.15 - PAD.pad_radius)
    s = _drive(st, [(3.0, 1.0, None, 1.0)])
    assert s["x"].max() <= st.travel[1] + 1e-12
