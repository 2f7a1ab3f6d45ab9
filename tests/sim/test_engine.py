"""The engine: the same result from every engine, the law's depth and width along a straight
pass, and an independent dwell-time integral on a flat part."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.errors import FieldError, ModelValidityError
from teleosand.parts import ConstantCurvaturePart, FlatPart, Part, VariableCurvaturePart
from teleosand.removal import (
    ContactCase,
    PadRotationSpeed,
    Preston,
    Sander,
    contact_for_force,
    depth_for_force,
    max_force_within_model,
)
from teleosand.removal._accumulate import contacts_for_forces
from teleosand.sim import (
    Actuation,
    ConstantForce,
    DepthControl,
    GivenForces,
    Recorded,
    SimulationResult,
    Sinusoid,
    simulate,
)
from tests.sim.simhelpers import KP, straight_pass

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)


def _all_engines(
    part: Part, traj: object, strategy: object, **kw: object
) -> list[SimulationResult]:
    return [
        simulate(part, traj, strategy, sander=PAD, preston=KP, engine=e, **kw)  # type: ignore[arg-type]
        for e in ("fast", "window", "reference")
    ]


@pytest.mark.parametrize(
    ("part", "traj", "strategy"),
    [
        (FlatPart(0.2, 0.07), Sinusoid(0.06, 2.0, 1, 100.0), ConstantForce(20.0)),
        (
            ConstantCurvaturePart(0.25, 0.06, 1.328, 0.855, math.radians(30)),
            Sinusoid(0.08, 4.0, 1, 100.0, centre_y=0.001),
            DepthControl(12e-6),
        ),
        (  # a saddle and a diagonal stroke: the pad centre lifts off, any heading
            ConstantCurvaturePart(0.25, 0.08, 1.0, -0.6, math.radians(20)),
            Sinusoid(0.05, 2.0, 1, 100.0, direction=math.radians(10)),
            ConstantForce(30.0),
        ),
        (  # concave both ways: the rim carries the load
            ConstantCurvaturePart(0.25, 0.06, -0.5, -1.0),
            Sinusoid(0.08, 4.0, 1, 60.0),
            ConstantForce(25.0),
        ),
        (VariableCurvaturePart(0.25, 0.06), Sinusoid(0.085, 4.0, 1, 100.0), DepthControl(12e-6)),
    ],
)
def test_every_engine_gives_the_same_depth_bit_for_bit(
    part: Part, traj: Sinusoid, strategy: object
) -> None:
    fast, window, reference = _all_engines(part, traj, strategy, grid=1e-3)
    assert reference.depth.max() > 0.0
    np.testing.assert_array_equal(fast.depth, reference.depth)
    np.testing.assert_array_equal(window.depth, reference.depth)


def test_engines_agree_with_non_ideal_actuation_and_pad_rotation() -> None:
    act = Actuation(force_bandwidth=6.0, command_delay=0.25, min_force=2.0)
    part = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33)
    traj = Sinusoid(0.085, 4.0, 1, 100.0)
    for model in (None, PadRotationSpeed(22.1)):
        fast, window, reference = _all_engines(
            part, traj, DepthControl(10e-6), grid=1e-3, actuation=act, speed_model=model
        )
        np.testing.assert_array_equal(fast.depth, reference.depth)
        np.testing.assert_array_equal(window.depth, reference.depth)
        assert fast.force.min() == 2.0
    assert fast.info["engine"] == "window"  # pad-varying speed: the windowed path


@settings(max_examples=25, deadline=None)
@given(
    kx=st.floats(-2.0, 4.0),
    ky=st.floats(-2.0, 4.0),
    angle=st.floats(0.0, math.pi),
    force=st.floats(0.0, 60.0),
    y0=st.floats(-0.001, 0.001),
)
def test_fast_engine_is_the_reference_for_any_surface_and_heading(
    kx: float, ky: float, angle: float, force: float, y0: float
) -> None:
    part = ConstantCurvaturePart(0.16, 0.08, kx, ky, angle)
    traj = Sinusoid(0.03, 1.0, 1, 40.0, centre_y=y0, direction=0.3)
    fast = simulate(part, traj, ConstantForce(force), sander=PAD, preston=KP, grid=1e-3)
    ref = simulate(
        part, traj, ConstantForce(force), sander=PAD, preston=KP, grid=1e-3, engine="reference"
    )
    np.testing.assert_array_equal(fast.depth, ref.depth)
    assert np.all(fast.depth >= 0.0)


def test_more_force_removes_more_everywhere() -> None:
    part = ConstantCurvaturePart(0.25, 0.06, 1.328, 0.855)
    traj = Sinusoid(0.085, 4.0, 1, 100.0)
    lo, hi = (
        simulate(part, traj, ConstantForce(f), sander=PAD, preston=KP, grid=1e-3)
        for f in (20.0, 25.0)
    )
    assert np.all(hi.depth >= lo.depth)
    assert hi.depth.sum() > lo.depth.sum()


@settings(max_examples=50, deadline=None)
@given(
    force=st.lists(st.floats(0.0, 80.0), min_size=1, max_size=8),
    k1=st.floats(-3.0, 5.0),
    k2_frac=st.floats(-1.0, 1.0),
)
def test_compiled_contacts_are_contact_for_force(
    force: list[float], k1: float, k2_frac: float
) -> None:
    k2 = min(k1, k2_frac * abs(k1))
    # Curvatures are snapped by the law (below 1e-9 1/m); the engine feeds the kernel the
    # snapped values, as contact_for_force does.
    k1, k2 = (0.0 if abs(k) < 1e-9 else k for k in (k1, k2))
    f = np.asarray(force)
    offset, case = contacts_for_forces(
        f, np.full(f.size, k1), np.full(f.size, k2), 0.0285, PAD.stiffness
    )
    for i, fi in enumerate(force):
        c = contact_for_force(fi, k1, k2, sander=PAD)
        assert offset[i] == c.offset
        assert ContactCase(int(case[i])) is c.case


@pytest.mark.parametrize(
    ("part", "force"),
    [
        (FlatPart(0.3, 0.09), 40.0),
        (ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33), 18.5),  # unconstrained
        (ConstantCurvaturePart(0.25, 0.06, 1.328, 0.855), 30.0),  # partially constrained
        (ConstantCurvaturePart(0.25, 0.06, 0.885, 0.59), 45.0),  # fully constrained
        (ConstantCurvaturePart(0.25, 0.06, 1.328, 0.855, math.radians(45)), 30.0),
        (ConstantCurvaturePart(0.25, 0.06, 4.0, 0.4, math.radians(45)), 25.0),
        (ConstantCurvaturePart(0.25, 0.06, 3.0, 0.0, math.radians(30)), 25.0),  # cylinder
        (ConstantCurvaturePart(0.25, 0.06, 1.0, -0.5, math.radians(20)), 25.0),  # saddle
    ],
)
def test_straight_pass_gives_the_laws_depth_and_width(
    part: Part, force: float, flat_pad: Sander, curved_pad: Sander
) -> None:
    """Across a straight pass at constant speed and force, the removal's width (where
    anything was removed) and its average over that width are those the law promises."""
    sander = flat_pad if isinstance(part, FlatPart) else curved_pad
    speed = 0.1
    r = simulate(
        part, straight_pass(0.09, speed), ConstantForce(force), sander=sander, preston=KP
    )  # the default grid, 0.25 mm
    assert r.spacing == 0.25e-3
    column = r.depth[:, int(np.argmin(np.abs(r.x)))]  # x = 0, far from both ends
    removed = column > 0.0
    width = removed.sum() * r.spacing
    average = float(column[removed].mean())
    c = part.curvature(0.0, 0.0)
    heading = math.atan2(abs(float(c.k2_direction[1])), abs(float(c.k2_direction[0])))
    law = depth_for_force(
        force, speed, float(c.k1), float(c.k2), heading, sander=sander, preston=KP
    )
    assert width == pytest.approx(law.width, rel=5e-3)
    assert average == pytest.approx(law.depth, rel=5e-3)
    # The removal per unit length, k_p v F / v_l, is held far tighter than the grid's width.
    assert np.trapezoid(column, r.y) == pytest.approx(law.depth * law.width, rel=1e-3)


def _dwell_time(x: np.ndarray, y: np.ndarray, A: float, T: float, R: float) -> np.ndarray:
    """Time (s) the pad covers each point in one period of ``x_c = A sin(2 pi t / T)``.

    The point is covered while ``|x - x_c| <= rho``, ``rho = sqrt(R^2 - y^2)``; the
    sinusoid's centre spends ``(T / pi) (asin(b / A) - asin(a / A))`` per period in
    ``[a, b]`` within ``[-A, A]``: an arcsine law, not a sum over time steps.
    """
    X, Y = np.meshgrid(x, y)
    rho = np.sqrt(np.clip(R * R - Y * Y, 0.0, None))
    a = np.clip(X - rho, -A, A)
    b = np.clip(X + rho, -A, A)
    t = (T / math.pi) * (np.arcsin(b / A) - np.arcsin(a / A))
    return np.where(np.abs(Y) <= R, t, 0.0)


@pytest.mark.parametrize("rate", [1000.0, 4000.0])
def test_flat_constant_force_is_pressure_times_dwell_time(flat_pad: Sander, rate: float) -> None:
    A, T, F = 0.104, 4.0, 40.0
    r = simulate(
        FlatPart(0.3, 0.09),
        Sinusoid(A, T, 1, rate),
        ConstantForce(F),
        sander=flat_pad,
        preston=KP,
        grid=1e-3,
    )
    R = flat_pad.pad_radius
    scale = KP * flat_pad.orbit_speed * F / (math.pi * R * R)  # m of depth per s of cover
    exact = scale * _dwell_time(r.x, r.y, A, T, R)
    # A pad edge passes a point at most 4 times a period; each costs at most one time step.
    assert float(np.abs(r.depth - exact).max()) <= 4.0 * scale / rate
    assert float(np.abs(r.depth - exact).max()) <= 5e-3 * float(exact.max())


def test_centreline_only_is_the_full_grids_row(curved_pad: Sander, preston: Preston) -> None:
    part = ConstantCurvaturePart(0.25, 0.06, 0.885, 0.59)
    traj = Sinusoid(0.085, 4.0, 1, 200.0)
    full = simulate(part, traj, DepthControl(13e-6), sander=curved_pad, preston=preston)
    line = simulate(
        part, traj, DepthControl(13e-6), sander=curved_pad, preston=preston, centreline_only=True
    )
    assert line.depth.shape == (1, full.x.size)
    np.testing.assert_array_equal(line.centreline, full.centreline)


def test_result_records_the_run_and_round_trips(tmp_path: Path, curved_pad: Sander) -> None:
    part = ConstantCurvaturePart(0.25, 0.06, 0.885, 0.59)
    r = simulate(
        part,
        Sinusoid(0.085, 4.0, 1, 200.0),
        DepthControl(13e-6),
        sander=curved_pad,
        preston=KP,
        grid=1e-3,
    )
    assert r.cases_visited == (
        ContactCase.UNCONSTRAINED,
        ContactCase.PARTIALLY_CONSTRAINED,
        ContactCase.FULLY_CONSTRAINED,
    )
    assert r.force[0] > 0.0
    assert r.force[200] < 1e-12  # t = 1 s, a turning point: zero speed, zero force
    path = tmp_path / "run.npz"
    r.save(path)
    back = SimulationResult.load(path)
    for name in SimulationResult.ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    assert back.info == r.info
    assert back.spacing == r.spacing


def test_a_trajectory_off_the_part_names_the_trajectory(curved_pad: Sander) -> None:
    part = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33)
    with pytest.raises(FieldError) as info:
        simulate(
            part, Sinusoid(0.1, 4.0, 1, 100.0), ConstantForce(10.0), sander=curved_pad, preston=KP
        )
    assert info.value.name == "trajectory"
    assert "|x| <= 96.5 mm" in str(info.value)


def test_unknown_engine_and_bad_grid_are_rejected(curved_pad: Sander) -> None:
    part = FlatPart(0.2, 0.07)
    traj = Recorded([0.0, 1.0], [0.0, 0.01], [0.0, 0.0])
    with pytest.raises(FieldError, match="engine"):
        simulate(part, traj, ConstantForce(1.0), sander=curved_pad, preston=KP, engine="gpu")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="grid"):
        simulate(part, traj, ConstantForce(1.0), sander=curved_pad, preston=KP, grid=0.0)


def test_a_force_beyond_the_pad_model_is_refused_naming_the_sample(curved_pad: Sander) -> None:
    part = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33)
    traj = straight_pass(0.05, 0.1, rate=200.0)
    bound = max_force_within_model(2.0, 1.33, curved_pad)
    ok = simulate(part, traj, ConstantForce(bound * (1.0 - 1e-9)), sander=curved_pad,
                  preston=KP, grid=1e-3, centreline_only=True)  # fmt: skip
    assert float(ok.depth.max()) > 0.0
    with pytest.raises(ModelValidityError) as info:
        simulate(part, traj, ConstantForce(bound * 1.001), sander=curved_pad, preston=KP, grid=1e-3)
    assert info.value.name == "strategy force at sample 0 (t = 0 s)"
    assert "at most 4.5 mm" in str(info.value)
    # Forces that rise past the bound part-way are refused at the first sample beyond it.
    n = traj.samples().t.size
    rising = GivenForces(np.linspace(0.0, 2.0 * bound, n))
    with pytest.raises(ModelValidityError) as info:
        simulate(part, traj, rising, sander=curved_pad, preston=KP, grid=1e-3)
    k = int(np.argmax(np.linspace(0.0, 2.0 * bound, n) > bound))
    assert info.value.name.startswith(f"strategy force at sample {k} ")


def test_depth_control_beyond_the_pad_model_is_refused_by_the_simulator(
    curved_pad: Sander,
) -> None:
    part = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33)
    with pytest.raises(ModelValidityError, match=r"strategy force at sample 0 \(t = 0 s\)"):
        simulate(part, straight_pass(0.05, 0.1, rate=200.0), DepthControl(10e-3),
                 sander=curved_pad, preston=KP, grid=1e-3)  # fmt: skip
