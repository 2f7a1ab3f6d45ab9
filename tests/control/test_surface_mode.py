"""The controller's to-surface mode: its tracked removal against the simulator's on the same
run, the tolerance never crossed under fuzzed operators, and the faults - a stale map, a hole,
the pad off the map, no position, a failed registration - that give the safe state."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.control import (
    SAFE_REASONS,
    CommandReason,
    ControlInputs,
    ControllerConfig,
    Mode,
    SurfaceTarget,
    TeleopController,
    fit_removal_factor,
)
from teleosand.errors import FieldError, InvalidParameterError, ScanError
from teleosand.geometry.excess import excess_map, filled_scan
from teleosand.geometry.registration import RegisteredScan, Registration, RigidTransform
from teleosand.parts import ConstantCurvaturePart, ExcessMap, FlatPart, Part
from teleosand.parts.filler import Dome, Strip
from teleosand.removal import BeltMotion, Preston, RectangularPad, Tool, force_for_depth
from teleosand.sim import GivenForces, grid_axis, simulate
from teleosand.sim.trajectory import Recorded

from .helpers import KP, PAD

GRID = 1e-3
TOL = 3e-6


def _excess(part: Part, patches: list[Dome | Strip], grid: float = GRID) -> ExcessMap:
    """The patches summed on the simulator's grid of the part."""
    x, y = grid_axis(part.length, grid), grid_axis(part.width, grid)
    X, Y = np.meshgrid(x, y)
    h = sum((p.thickness(X, Y) for p in patches), np.zeros_like(X))
    return ExcessMap(x, y, h)


def _controller(excess: ExcessMap, min_force: float = 0.0, **kw: object) -> TeleopController:
    target = SurfaceTarget(excess, TOL, **kw)  # type: ignore[arg-type]
    cfg = ControllerConfig(
        PAD, KP, slew_rate=1e4, detector=None, surface=target, min_force=min_force
    )
    return TeleopController(cfg)


def _inputs(part: Part, t: float, x: float, y: float, vx: float, vy: float,
            trigger: float = 1.0, **kw: object) -> ControlInputs:  # fmt: skip
    c = part.curvature(x, y)
    d = np.broadcast_to(c.k2_direction, (2,))
    base: dict[str, object] = dict(
        velocity=(vx, vy), k1=float(c.k1), k2=float(c.k2),
        k2_direction=(float(d[0]), float(d[1])), trigger=trigger, mode=Mode.SURFACE,
        stamp=t, position=(x, y),
    )  # fmt: skip
    base.update(kw)
    return ControlInputs(**base)  # type: ignore[arg-type]


Run = tuple[Recorded, np.ndarray, list[CommandReason]]


def _run(part: Part, ctl: TeleopController, t: np.ndarray, x: np.ndarray, y: np.ndarray,
         trigger: np.ndarray | float = 1.0) -> Run:  # fmt: skip
    """Step the controller along a recorded path with the path's own velocities."""
    path = Recorded(t, x, y)
    s = path.samples()
    trig = np.broadcast_to(np.asarray(trigger, dtype=float), t.shape)
    forces, reasons = np.empty(t.size), []
    for k in range(t.size):
        cmd = ctl.step(s.t[k], _inputs(part, s.t[k], s.x[k], s.y[k], s.vx[k], s.vy[k], trig[k]))
        assert math.isfinite(cmd.force)
        forces[k] = cmd.force
        reasons.append(cmd.reason)
    return path, forces, reasons


def _strokes(duration: float, rate: float = 200.0) -> tuple[np.ndarray, ...]:
    """Back-and-forth strokes along x that drift slowly across y."""
    t = np.arange(0.0, duration, 1.0 / rate)
    return t, 0.06 * np.sin(1.3 * t), 0.01 * np.sin(0.31 * t)


@pytest.mark.parametrize(
    "part",
    [FlatPart(0.24, 0.12), ConstantCurvaturePart(0.24, 0.12, kx=2.0, ky=1.33, axis_angle=0.3)],
    ids=["flat", "doubly-curved"],
)
def test_the_tracked_removal_is_the_simulators_on_the_same_run(part: Part) -> None:
    excess = _excess(part, [Dome(0.0, 0.0, radius=0.05, height=12e-6)])
    ctl = _controller(excess)
    t, x, y = _strokes(6.0)
    path, forces, reasons = _run(part, ctl, t, x, y)
    assert CommandReason.TO_SURFACE in reasons  # it did sand, and lifted somewhere
    assert CommandReason.SURFACE_REACHED in reasons
    r = simulate(part, path, GivenForces(forces, "to-surface"), sander=PAD, preston=KP, grid=GRID)
    assert ctl.tracker is not None
    assert np.array_equal(r.x, excess.x)
    assert np.array_equal(r.y, excess.y)
    assert r.depth.max() > 5e-6
    assert np.abs(ctl.tracker.removed - r.depth).max() <= 1e-9 * r.depth.max()
    # and what the controller says remains is the map less the simulator's removal
    np.testing.assert_allclose(ctl.remaining(), excess.thickness - r.depth, rtol=0, atol=1e-15)


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    height=st.floats(5e-6, 60e-6),
    curved=st.booleans(),
    min_force=st.floats(0.0, 30.0),
    rate=st.sampled_from([30.0, 60.0, 200.0]),
)
def test_the_surface_never_goes_below_the_tolerance(
    seed: int, height: float, curved: bool, min_force: float, rate: float
) -> None:
    """Random strokes, rests, trigger levels, a drive speed that wanders, a force unit that
    cannot press lightly (``min_force``) and slow ticks: the removal of the commanded forces
    (the tracked one, the simulator's to the last bit) stays within the excess plus the
    tolerance everywhere."""
    rng = np.random.default_rng(seed)
    part: Part = (
        ConstantCurvaturePart(0.24, 0.12, kx=2.0, ky=1.33) if curved else FlatPart(0.24, 0.12)
    )
    patches = [
        Dome(rng.uniform(-0.04, 0.04), rng.uniform(-0.02, 0.02), radius=0.04, height=height),
        Strip(0.0, 0.0, length=0.12, width=0.03, height=0.5 * height, angle=rng.uniform(0, 3)),
    ]
    excess = _excess(part, patches, grid=2e-3)
    ctl = _controller(excess, min_force=min_force)
    t = np.arange(0.0, 5.0, 1 / rate)
    # strokes of random speed with rests (held positions) and random trigger levels
    knots = np.linspace(0.0, 5.0, 12)
    xk = rng.uniform(-0.07, 0.07, knots.size)
    xk[rng.random(knots.size) < 0.3] = 0.0
    x = np.interp(t, knots, xk)
    y = np.interp(t, knots, rng.uniform(-0.02, 0.02, knots.size))
    trigger = np.interp(t, knots, rng.uniform(0.0, 1.0, knots.size))
    path = Recorded(t, x, y)
    s = path.samples()
    forces = np.empty(t.size)
    w0 = PAD.orbital_speed
    for k in range(t.size):
        w = w0 * (0.8 + 0.4 * math.sin(3.0 * s.t[k]))  # the drive's measured speed wanders
        u = _inputs(part, s.t[k], s.x[k], s.y[k], s.vx[k], s.vy[k], trigger[k], orbital_speed=w)
        cmd = ctl.step(s.t[k], u)
        assert math.isfinite(cmd.force)
        assert 0.0 <= cmd.force <= ctl.config.max_force
        forces[k] = cmd.force
    assert ctl.tracker is not None
    below = ctl.tracker.removed - excess.thickness
    assert below.max() <= TOL, below.max()


def test_a_stale_map_gives_the_safe_state_and_a_rescan_brings_the_pad_back() -> None:
    part = FlatPart(0.24, 0.12)
    excess = _excess(part, [Dome(0.0, 0.0, radius=0.06, height=30e-6)])
    ctl = _controller(excess, scanned_at=0.0, max_age=1.0)
    assert ctl.step(0.5, _inputs(part, 0.5, 0.0, 0.0, 0.05, 0.0)).force == 0.0  # touch-down
    assert ctl.step(0.51, _inputs(part, 0.51, 5e-4, 0.0, 0.05, 0.0)).reason is (
        CommandReason.TO_SURFACE
    )
    cmd = ctl.step(1.2, _inputs(part, 1.2, 0.001, 0.0, 0.05, 0.0))
    assert (cmd.force, cmd.reason) == (0.0, CommandReason.SURFACE_UNKNOWN)
    assert "older than its max_age" in cmd.detail
    ctl.rescanned(excess, scanned_at=1.2)
    assert ctl.tracker is not None
    assert not ctl.tracker.removed.any()
    ctl.step(1.21, _inputs(part, 1.21, 0.0015, 0.0, 0.05, 0.0))
    assert ctl.step(1.22, _inputs(part, 1.22, 0.002, 0.0, 0.05, 0.0)).reason is (
        CommandReason.TO_SURFACE
    )


def test_a_hole_under_the_pad_lifts_it_and_it_comes_back_beyond() -> None:
    part = FlatPart(0.3, 0.12)
    excess = _excess(part, [Strip(0.0, 0.0, length=0.28, width=0.1, height=30e-6)])
    h = excess.thickness.copy()
    h[60, 150] = np.nan  # one unknown cell at x = 0, y = 0
    ctl = _controller(ExcessMap(excess.x, excess.y, h))
    t = np.arange(0.0, 1.6, 1 / 200.0)
    x = -0.08 + 0.1 * t  # over the hole and on
    reasons = []
    for k in range(t.size):
        cmd = ctl.step(t[k], _inputs(part, t[k], x[k], 0.0, 0.1, 0.0))
        reasons.append((x[k], cmd.reason, cmd.force))
    R = PAD.pad_radius
    over = [(f, why) for xk, why, f in reasons if abs(xk) < R - 2e-3]
    assert over
    assert all(f == 0.0 and why is CommandReason.SURFACE_UNKNOWN for f, why in over)
    after = [why for xk, why, _ in reasons if xk > R + 0.01]
    assert after
    assert all(why is CommandReason.TO_SURFACE for why in after)
    before = [why for xk, why, _ in reasons if -0.07 < xk < -R - 2e-3]
    assert before
    assert all(why is CommandReason.TO_SURFACE for why in before)


@pytest.mark.parametrize(
    "position", [None, (math.nan, 0.0), (0.0, math.inf), ("a", 0.0), (0.0,)], ids=repr
)
def test_no_or_a_broken_position_gives_the_safe_state(position: object) -> None:
    part = FlatPart(0.24, 0.12)
    ctl = _controller(_excess(part, [Dome(0.0, 0.0, radius=0.06, height=30e-6)]))
    ctl.step(0.0, _inputs(part, 0.0, 0.0, 0.0, 0.05, 0.0))
    cmd = ctl.step(0.01, _inputs(part, 0.01, 0.0, 0.0, 0.05, 0.0, position=position))
    assert (cmd.force, cmd.reason) == (0.0, CommandReason.SURFACE_UNKNOWN)
    assert cmd.detail.startswith("position:")
    assert cmd.safe
    assert cmd.fault


def test_the_pad_beyond_the_map_and_no_map_give_the_safe_state() -> None:
    part = FlatPart(0.24, 0.12)
    ctl = _controller(_excess(part, [Dome(0.0, 0.0, radius=0.06, height=30e-6)]))
    cmd = ctl.step(0.0, _inputs(part, 0.0, 0.11, 0.0, 0.05, 0.0))  # the pad reaches past x
    assert (cmd.force, cmd.reason) == (0.0, CommandReason.SURFACE_UNKNOWN)
    assert "beyond the excess map" in cmd.detail
    plain = TeleopController(ControllerConfig(PAD, KP, detector=None))
    cmd = plain.step(0.0, _inputs(part, 0.0, 0.0, 0.0, 0.05, 0.0))
    assert (cmd.force, cmd.reason) == (0.0, CommandReason.SURFACE_UNKNOWN)
    assert "no excess map" in cmd.detail
    with pytest.raises(InvalidParameterError, match="SurfaceTarget"):
        plain.remaining()


def test_a_failed_registration_raises_before_anything_changes() -> None:
    """A re-scan whose registration fails never reaches the controller: excess_map raises,
    and the map and the tracked removal in use stay as they were."""
    part = FlatPart(0.24, 0.12)
    excess = _excess(part, [Dome(0.0, 0.0, radius=0.05, height=40e-6)])
    ctl = _controller(excess)
    t, x, y = _strokes(1.0)
    _run(part, ctl, t, x, y)
    assert ctl.tracker is not None
    before = ctl.tracker.removed.copy()
    target = ctl.surface
    rng = np.random.default_rng(4)
    points = filled_scan(part, [Dome(0.0, 0.0, radius=0.05, height=40e-6)], noise=1e-5, rng=rng)
    poor = RegisteredScan(
        points, Registration(RigidTransform.identity(), "icp", residual=2.5e-3), len(points), 0,
        None,
    )  # fmt: skip
    with pytest.raises(ScanError, match="max_residual"):
        excess_map(part, poor, spacing=GRID)
    off = points + np.array([0.0, 0.0, 0.05])  # 50 mm off the part's surface
    with pytest.raises(ScanError, match="not in the part frame"):
        excess_map(part, off, spacing=GRID)
    assert ctl.surface is target
    np.testing.assert_array_equal(ctl.tracker.removed, before)
    # a map on another grid is refused by the controller itself, with the state kept
    other = _excess(part, [Dome(0.0, 0.0, radius=0.05, height=40e-6)], grid=2e-3)
    with pytest.raises(FieldError, match="grid"):
        ctl.rescanned(other)
    assert ctl.surface is target
    np.testing.assert_array_equal(ctl.tracker.removed, before)


def _sanded_for_two_seconds() -> tuple[Part, ExcessMap, TeleopController]:
    """A controller after 2 s of strokes over a 40 um dome on a flat part."""
    part = FlatPart(0.24, 0.12)
    excess = _excess(part, [Dome(0.0, 0.0, radius=0.06, height=40e-6)])
    ctl = _controller(excess)
    t, x, y = _strokes(2.0)
    _run(part, ctl, t, x, y)
    return part, excess, ctl


def test_a_rescan_replaces_the_tracked_estimate() -> None:
    _, excess, ctl = _sanded_for_two_seconds()
    assert ctl.tracker is not None
    assert ctl.tracker.removed.max() > 1e-6
    measured = ExcessMap(excess.x, excess.y, np.full(excess.shape, 10e-6))
    ctl.rescanned(measured, scanned_at=2.0)
    np.testing.assert_array_equal(ctl.remaining(), measured.thickness)
    assert ctl.surface is not None
    assert ctl.surface.scanned_at == 2.0


def test_other_modes_track_too_but_do_not_stop_at_the_surface() -> None:
    part = FlatPart(0.24, 0.12)
    excess = _excess(part, [Dome(0.0, 0.0, radius=0.06, height=2e-6)])
    ctl = _controller(excess)
    t, x, y = _strokes(3.0)
    s = Recorded(t, x, y).samples()
    for k in range(t.size):
        u = _inputs(part, s.t[k], s.x[k], s.y[k], s.vx[k], s.vy[k], mode=Mode.FORCE)
        cmd = ctl.step(s.t[k], u)
        assert cmd.reason in (CommandReason.CONSTANT_FORCE, *SAFE_REASONS)
    assert ctl.tracker is not None
    assert (ctl.tracker.removed - excess.thickness).max() > TOL  # the operator's choice


def test_the_configuration_refuses_what_the_tracker_cannot_follow() -> None:
    part = FlatPart(0.24, 0.12)
    target = SurfaceTarget(_excess(part, [Dome(0.0, 0.0, radius=0.06, height=2e-6)]), TOL)
    belt = Tool(RectangularPad(0.15, 0.075), BeltMotion(5.0), 672e3, 0.009)
    with pytest.raises(InvalidParameterError, match="round orbital"):
        ControllerConfig(belt, KP, surface=target)
    with pytest.raises(InvalidParameterError, match="moments"):
        ControllerConfig(PAD, KP, surface=target, moments="tilt", tilt=(0.01, 0.0))
    with pytest.raises(InvalidParameterError, match="SurfaceTarget"):
        ControllerConfig(PAD, KP, surface="map.npz")  # type: ignore[arg-type]
    assert dataclasses.replace(ControllerConfig(PAD, KP), surface=target).surface is target


def test_the_removal_factor_between_two_scans_is_found_within_its_error() -> None:
    """Two noisy maps of a part sanded with a coefficient 0.8 of the tracker's: the fitted
    factor lies within three standard errors of 0.8, its error the maps' sigma over the
    tracked removal's size (independent cells here)."""
    rng = np.random.default_rng(5)
    g = np.arange(-0.05, 0.0501, 1e-3)
    X, Y = np.meshgrid(g, g)
    tracked = 20e-6 * np.exp(-(X**2 + Y**2) / 0.03**2)
    sigma = np.full(X.shape, 2e-6)
    before = ExcessMap(g, g, 40e-6 + rng.normal(0.0, 2e-6, X.shape), sigma=sigma)
    after_true = 40e-6 - 0.8 * tracked
    after = ExcessMap(g, g, after_true + rng.normal(0.0, 2e-6, X.shape), sigma=sigma)
    fit = fit_removal_factor(before, after, tracked)
    used = tracked >= 0.2 * tracked.max()
    assert fit.cells == int(used.sum())
    expected_se = 1.0 / math.sqrt(float(np.sum(tracked[used] ** 2)) / (2 * (2e-6) ** 2))
    assert fit.standard_error == pytest.approx(expected_se, rel=1e-9)
    assert abs(fit.factor - 0.8) < 3.0 * fit.standard_error
    with pytest.raises(InvalidParameterError, match="no removal"):
        fit_removal_factor(before, after, np.zeros(X.shape))


def test_a_refitted_coefficient_drives_the_law_and_the_tracker_from_then_on() -> None:
    part, excess, ctl = _sanded_for_two_seconds()
    assert ctl.tracker is not None
    measured = ExcessMap(excess.x, excess.y, excess.thickness - 0.5 * ctl.tracker.removed)
    fit = ctl.rescanned(measured, scanned_at=2.0, refit_preston=True)
    assert fit is not None
    assert fit.factor == pytest.approx(0.5, rel=1e-9)
    assert ctl.config.preston.coefficient == pytest.approx(0.5 * KP.coefficient, rel=1e-9)
    assert ctl.tracker.preston == ctl.config.preston
    # removal is linear in k_p: the law now asks the force the old one asked for twice the
    # depth, and the tracker counts half the removal of the same force
    half = Preston(0.5 * KP.coefficient)
    assert force_for_depth(5e-6, 0.05, 0.0, 0.0, 0.0, sander=PAD, preston=half).force == (
        pytest.approx(force_for_depth(10e-6, 0.05, 0.0, 0.0, 0.0, sander=PAD, preston=KP).force)
    )
    again = ctl.step(2.11, _inputs(part, 2.11, 0.0, 0.0, 0.05, 0.0))
    assert again.reason is CommandReason.TO_SURFACE
    # a factor beyond the range believed changes nothing
    target = ctl.surface
    ctl.step(2.2, _inputs(part, 2.2, 0.005, 0.0, 0.05, 0.0))
    wild = ExcessMap(excess.x, excess.y, measured.thickness - 10.0 * ctl.tracker.removed)
    with pytest.raises(InvalidParameterError, match="preston factor"):
        ctl.rescanned(wild, refit_preston=True)
    assert ctl.surface is target
    assert ctl.config.preston.coefficient == pytest.approx(0.5 * KP.coefficient, rel=1e-9)
