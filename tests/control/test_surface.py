"""Sanding to the surface: the tracked removal against the simulator's on the same run, the
target against the true remaining after a re-scan, and the refusals the controller maps to
its safe state."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.control.surface import RemovalTracker, SurfaceTarget
from teleosand.errors import FieldError, InvalidParameterError
from teleosand.parts import ConstantCurvaturePart, ExcessMap, FlatPart, Part
from teleosand.removal import Preston, Sander
from teleosand.sim import ConstantForce, SimulationResult, Sinusoid, simulate
from teleosand.sim.trajectory import Recorded, Trajectory

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
KP = Preston(1.362e-9)


def _signed_heading(vx: float, vy: float, e2: np.ndarray) -> float:
    """Angle from the travel to the k2 direction (from x at rest), rad."""
    travel = math.atan2(vy, vx) if math.hypot(vx, vy) > 0.0 else 0.0
    return math.atan2(e2[1], e2[0]) - travel


def _track(r: SimulationResult, part: Part, trajectory: Trajectory, kp: Preston) -> RemovalTracker:
    """Feed the simulator's own samples and forces to a tracker, tick by tick."""
    s = trajectory.samples()
    e2 = part.curvature(s.x, s.y).k2_direction
    e2 = np.broadcast_to(e2, (s.t.size, 2))
    tr = RemovalTracker(r.x, r.y, PAD, kp)
    for k in range(s.t.size):
        tr.add(
            s.t[k], s.x[k], s.y[k], s.vx[k], s.vy[k], r.force[k], r.k1[k], r.k2[k],
            _signed_heading(s.vx[k], s.vy[k], e2[k]),
        )  # fmt: skip
    return tr


def test_tracked_removal_is_the_simulators_on_a_turned_doubly_curved_part() -> None:
    # principal axes turned against the path, which wanders in x and y: every heading
    part = ConstantCurvaturePart(0.2, 0.1, kx=2.0, ky=1.33, axis_angle=0.4)
    t = np.linspace(0.0, 3.0, 301)
    trajectory = Recorded(t, 0.05 * np.sin(2.0 * t), 0.015 * np.sin(3.1 * t + 0.3))
    r = simulate(part, trajectory, ConstantForce(30.0), sander=PAD, preston=KP, grid=1e-3)
    tr = _track(r, part, trajectory, KP)
    assert r.depth.max() > 5e-6
    assert np.abs(tr.removed - r.depth).max() <= 1e-9 * r.depth.max()


def test_tracked_removal_is_the_simulators_on_a_flat_sinusoid_with_rests() -> None:
    part = FlatPart(0.2, 0.08)
    trajectory = Sinusoid(0.06, 4.0, 1, 100.0)  # at rest at both ends of its swing
    r = simulate(part, trajectory, ConstantForce(20.0), sander=PAD, preston=KP, grid=1e-3)
    tr = _track(r, part, trajectory, KP)
    assert np.abs(tr.removed - r.depth).max() <= 1e-9 * r.depth.max()


def test_a_tick_touches_only_the_pads_window() -> None:
    g = np.arange(-0.1, 0.1001, 1e-3)
    tr = RemovalTracker(g, g, PAD, KP)
    tr.add(0.0, 0.0, 0.0, 0.05, 0.0, 30.0, 0.0, 0.0, 0.0)
    tr.add(0.01, 5e-4, 0.0, 0.05, 0.0, 30.0, 0.0, 0.0, 0.0)
    X, Y = np.meshgrid(g, g)
    near = (np.hypot(X, Y) <= PAD.pad_radius) | (np.hypot(X - 5e-4, Y) <= PAD.pad_radius)
    assert (tr.removed[~near] == 0.0).all()
    # flat pad: uniform pressure F / (pi R^2) at the orbit's speed E omega, for 0.01 s
    expected = KP.coefficient * 30.0 / (math.pi * PAD.pad_radius**2) * 0.0047 * 350.0 * 0.01
    assert tr.removed[100, 100] == pytest.approx(expected, rel=2e-3)


@pytest.mark.parametrize(
    ("field", "value"),
    [("t", math.nan), ("x", math.inf), ("vy", math.nan), ("force", math.nan), ("force", -1.0),
     ("k1", math.inf), ("heading", math.nan)],
)  # fmt: skip
def test_non_finite_or_negative_inputs_are_refused_and_change_nothing(
    field: str, value: float
) -> None:
    g = np.arange(-0.05, 0.0501, 1e-3)
    tr = RemovalTracker(g, g, PAD, KP)
    good = dict(t=0.0, x=0.0, y=0.0, vx=0.05, vy=0.0, force=30.0, k1=0.0, k2=0.0, heading=0.0)
    tr.add(**good)
    before = tr.removed.copy()
    with pytest.raises(InvalidParameterError, match=field):
        tr.add(**{**good, "t": 0.01, field: value})
    assert np.array_equal(tr.removed, before)
    assert tr.last_time == 0.0
    tr.add(**{**good, "t": 0.01})
    assert tr.removed.max() > 0.0


def test_ticks_out_of_order_are_refused() -> None:
    g = np.arange(-0.05, 0.0501, 1e-3)
    tr = RemovalTracker(g, g, PAD, KP)
    tr.add(1.0, 0.0, 0.0, 0.0, 0.0, 30.0, 0.0, 0.0, 0.0)
    for t in (1.0, 0.5):
        with pytest.raises(InvalidParameterError, match="time order"):
            tr.add(t, 0.0, 0.0, 0.0, 0.0, 30.0, 0.0, 0.0, 0.0)
    assert (tr.removed == 0.0).all()


def _uniform(value: float, n: int = 41) -> ExcessMap:
    g = (np.arange(n) - n // 2) * 1e-3
    return ExcessMap(g, g, np.full((n, n), value))


def test_stale_map_is_refused() -> None:
    goal = SurfaceTarget(_uniform(30e-6), 2e-6, scanned_at=10.0, max_age=60.0)
    zero = np.zeros(goal.excess.shape)
    assert goal.target_depth(zero, 0.0, 0.0, 0.01, 50e-6, now=69.0).reason == "remaining"
    late = goal.target_depth(zero, 0.0, 0.0, 0.01, 50e-6, now=70.5)
    assert (late.reason, late.depth) == ("stale_map", 0.0)
    # an age limit with no clock to judge it by refuses too
    assert goal.target_depth(zero, 0.0, 0.0, 0.01, 50e-6).reason == "stale_map"


def test_holes_off_map_and_done_give_zero_with_a_reason() -> None:
    m = _uniform(30e-6)
    h = m.thickness.copy()
    h[20, 24] = np.nan  # 4 mm from the centre
    goal = SurfaceTarget(ExcessMap(m.x, m.y, h), 2e-6)
    zero = np.zeros(h.shape)
    assert goal.target_depth(zero, 0.0, 0.0, 0.005, 50e-6).reason == "hole"
    assert goal.target_depth(zero, 0.0, 0.0, 0.003, 50e-6).reason == "remaining"
    assert goal.target_depth(zero, 0.018, 0.0, 0.003, 50e-6).reason == "off_map"
    done = goal.target_depth(np.full(h.shape, 33e-6), -0.01, 0.0, 0.003, 50e-6)
    assert (done.reason, done.depth) == ("done", 0.0)
    capped = goal.target_depth(zero, -0.01, 0.0, 0.003, 10e-6)
    assert capped.depth == 10e-6


def test_the_target_is_the_mean_bounded_by_the_lowest_cell_plus_the_tolerance() -> None:
    rng = np.random.default_rng(3)
    m = _uniform(0.0)
    h = 40e-6 + 5e-6 * rng.standard_normal(m.shape)
    goal = SurfaceTarget(ExcessMap(m.x, m.y, h), 4e-6)
    X, Y = np.meshgrid(m.x, m.y)
    under = np.hypot(X - 0.002, Y + 0.001) <= 0.006
    d = goal.target_depth(np.zeros(h.shape), 0.002, -0.001, 0.006, 1.0)
    assert d.mean_remaining == pytest.approx(float(np.mean(h[under])), rel=1e-12)
    assert d.depth == pytest.approx(min(float(np.mean(h[under])), h[under].min() + 4e-6))


def test_grids_must_agree() -> None:
    goal = SurfaceTarget(_uniform(30e-6), 2e-6)
    g = np.arange(-0.02, 0.0201, 1e-3)
    with pytest.raises(FieldError, match="grid"):
        goal.remaining(RemovalTracker(g, g, PAD, KP))
    with pytest.raises(FieldError, match="shape"):
        goal.remaining(np.zeros((3, 3)))


def test_a_rescan_corrects_the_drift_of_a_wrong_preston_coefficient() -> None:
    part = FlatPart(0.2, 0.08)
    trajectory = Sinusoid(0.06, 4.0, 2, 50.0)
    truth = simulate(part, trajectory, ConstantForce(40.0), sander=PAD, preston=KP, grid=1e-3)
    start = 150e-6
    excess = ExcessMap(truth.x, truth.y, np.full(truth.depth.shape, start))
    wrong = Preston(1.2 * KP.coefficient)  # the coefficient believed is 20 % high
    tracker = _track(truth, part, trajectory, wrong)
    goal = SurfaceTarget(excess, 2e-6)
    X, Y = np.meshgrid(truth.x, truth.y)
    under = np.hypot(X, Y) <= PAD.pad_radius
    true_mean = float(np.mean(start - truth.depth[under]))
    drift = goal.target_depth(tracker, 0.0, 0.0, PAD.pad_radius, 1.0).mean_remaining
    # tracking alone believes 20 % more was removed
    removed = float(np.mean(truth.depth[under]))
    assert removed > 20e-6
    assert true_mean - drift == pytest.approx(0.2 * removed, rel=1e-6)
    # a scan of the true state with 5 um noise: the target follows the truth again
    rng = np.random.default_rng(7)
    scan = start - truth.depth + 5e-6 * rng.standard_normal(truth.depth.shape)
    new = goal.rescanned(
        ExcessMap(truth.x, truth.y, scan, sigma=np.full(scan.shape, 5e-6)), tracker, scanned_at=8.0
    )
    assert (tracker.removed == 0.0).all()
    after = new.target_depth(tracker, 0.0, 0.0, PAD.pad_radius, 1.0).mean_remaining
    # the mean of about 2500 cells of 5 um noise: 0.1 um standard error
    assert abs(after - true_mean) < 0.5e-6 < 0.1 * abs(drift - true_mean)
    # and tracking continues from the scan
    tracker.add(8.01, 0.0, 0.0, 0.0, 0.0, 40.0, 0.0, 0.0, 0.0)
    assert tracker.removed.max() > 0.0


@settings(max_examples=80, deadline=None)
@given(
    data=st.data(),
    tolerance=st.floats(0.0, 10e-6),
    trigger=st.floats(1e-6, 60e-6),
    radius=st.floats(1.5e-3, 6e-3),
    holes=st.integers(0, 4),
)
def test_the_target_never_takes_the_surface_below_the_tolerance(
    data: st.DataObject, tolerance: float, trigger: float, radius: float, holes: int
) -> None:
    n = 21
    g = (np.arange(n) - n // 2) * 1e-3
    values = data.draw(st.lists(st.floats(-5e-6, 60e-6), min_size=n * n, max_size=n * n))
    h = np.array(values).reshape(n, n)
    for _ in range(holes):
        h[data.draw(st.integers(0, n - 1)), data.draw(st.integers(0, n - 1))] = np.nan
    goal = SurfaceTarget(ExcessMap(g, g, h), tolerance)
    path = data.draw(st.lists(st.tuples(st.floats(-0.012, 0.012), st.floats(-0.012, 0.012)),
                              min_size=1, max_size=25))  # fmt: skip
    removed = np.zeros(h.shape)
    X, Y = np.meshgrid(g, g)
    for px, py in path:
        d = goal.target_depth(removed, px, py, radius, trigger)
        assert 0.0 <= d.depth <= trigger
        # the model followed exactly: the depth removed over the pad's disk
        removed[np.hypot(X - px, Y - py) <= radius] += d.depth
    known = ~np.isnan(h)
    assert (removed[~known] == 0.0).all()
    floor = np.maximum(h[known] + tolerance, 0.0)
    assert (removed[known] <= floor * (1.0 + 1e-12) + 1e-18).all()
