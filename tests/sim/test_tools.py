"""The simulator with any tool: both engines agree on every pad shape x tool kind and part,
and the removal matches independent integrals of Preston's law over the pad."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from teleosand.errors import FieldError
from teleosand.parts import ConstantCurvaturePart, FlatPart, Part
from teleosand.removal import (
    BeltMotion,
    OrbitalMotion,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Sander,
    Tool,
)
from teleosand.removal.tool_contact import offsets_for_forces, pad_geometry
from teleosand.sim import ConstantForce, DepthControl, Recorded, Sinusoid, simulate
from tests.sim.simhelpers import KP, straight_pass

E, T = 672e3, 0.009

TOOLS = {
    "round rotary": Tool(RoundPad(0.05), RotaryMotion(209.0), E, T),
    "rectangle orbital": Tool(
        RectangularPad(0.09, 0.06, math.radians(20)), OrbitalMotion(0.0008, 1466.0), E, T
    ),
    "square orbital, travel": Tool(
        RectangularPad.square(0.07, math.radians(-35)),
        OrbitalMotion(0.001, 1200.0, 0.0, True),
        E,
        T,
    ),
    "rectangle rotary": Tool(RectangularPad(0.08, 0.05, 0.4), RotaryMotion(209.0), E, T),
    "belt": Tool(RectangularPad(0.1, 0.05, math.radians(10)), BeltMotion(5.0), E, T),
    "belt reversed, across": Tool(
        RectangularPad(0.1, 0.05, math.radians(90)), BeltMotion(-3.0), E, T
    ),
}

PARTS = {
    "flat": FlatPart(0.36, 0.16),
    "doubly convex": ConstantCurvaturePart(0.36, 0.16, 2.0, 1.2, math.radians(25)),
    "cylinder": ConstantCurvaturePart(0.36, 0.16, 0.0, 3.0, math.radians(-10)),
    "saddle": ConstantCurvaturePart(0.36, 0.16, 1.5, -0.8, math.radians(30)),
    "concave": ConstantCurvaturePart(0.36, 0.16, -0.6, -1.4, math.radians(15)),
}


@pytest.mark.parametrize("part_name", list(PARTS))
@pytest.mark.parametrize("tool_name", list(TOOLS))
def test_fast_engine_agrees_with_the_straightforward_one(tool_name: str, part_name: str) -> None:
    tool, part = TOOLS[tool_name], PARTS[part_name]
    traj = Sinusoid(0.07, 4.0, 1, 60.0, centre_y=0.002, direction=math.radians(5))
    strategy = DepthControl(4e-6) if part_name in ("flat", "doubly convex") else ConstantForce(15.0)
    runs = {
        e: simulate(part, traj, strategy, tool=tool, preston=KP, grid=1e-3, engine=e)  # type: ignore[arg-type]
        for e in ("fast", "window", "reference")
    }
    ref = runs["reference"].depth
    assert ref.max() > 0.0
    for engine in ("fast", "window"):
        diff = np.abs(runs[engine].depth - ref).max()
        assert diff <= 1e-9 * ref.max(), (engine, diff / ref.max())
    assert runs["fast"].info["tool"].startswith(type(tool.kind).__name__[:4].lower())


def test_a_round_orbital_tool_runs_as_its_sander_bit_for_bit() -> None:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    part = ConstantCurvaturePart(0.25, 0.06, 0.885, 0.59)
    traj = Sinusoid(0.085, 4.0, 1, 200.0)
    a = simulate(part, traj, DepthControl(13e-6), sander=pad, preston=KP, grid=1e-3)
    b = simulate(part, traj, DepthControl(13e-6), tool=Tool.from_sander(pad), preston=KP, grid=1e-3)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.force, b.force)


def test_offsets_carry_the_force_over_the_pad_shape() -> None:
    """The pressure s max(0, d - q) at the offset, summed over a fine grid on the turned
    rectangle, is the force asked for."""
    tool = Tool(RectangularPad(0.1, 0.05), OrbitalMotion(0.001, 1200.0), E, T)
    k1, k2, heading, alpha = 2.0, -0.7, 0.3, 0.5
    force = 25.0
    one = np.ones(1)
    d, comp, _ = offsets_for_forces(
        force * one, k1 * one, k2 * one, heading * one, alpha * one, pad_geometry(tool)
    )
    h = 1e-4
    u, v = np.meshgrid(np.arange(-0.05 + h / 2, 0.05, h), np.arange(-0.025 + h / 2, 0.025, h))
    beta = heading + alpha  # the pad's axis from the k2 direction
    s2 = math.cos(beta) * u - math.sin(beta) * v  # along k2
    s1 = math.sin(beta) * u + math.cos(beta) * v  # along k1
    q = 0.5 * (k2 * s2**2 + k1 * s1**2)
    total = tool.stiffness * np.maximum(d[0] - q, 0.0).sum() * h * h
    assert total == pytest.approx(force, rel=2e-4)
    # the compression is the offset above the lowest point of the part under the pad
    ue, ve = np.meshgrid(np.linspace(-0.05, 0.05, 1001), np.linspace(-0.025, 0.025, 501))
    qe = 0.5 * (k2 * (math.cos(beta) * ue - math.sin(beta) * ve) ** 2
                + k1 * (math.sin(beta) * ue + math.cos(beta) * ve) ** 2)  # fmt: skip
    assert comp[0] == pytest.approx(d[0] - qe.min(), rel=1e-6)


def _pass_depth(tool: Tool, part: Part, force: float, speed: float, forward: bool = True) -> float:
    """Centreline depth in the middle of one straight pass along x, m."""
    traj = straight_pass(0.08, speed, rate=4000.0)  # <= 0.1 mm a step at the pad's edges
    if not forward:
        s = traj.samples()
        traj = Recorded(s.t, s.x[::-1].copy(), s.y, name="backward pass")
    r = simulate(part, traj, ConstantForce(force), tool=tool, preston=KP, grid=0.5e-3)
    mid = int(np.argmin(np.abs(r.x)))
    return float(r.centreline[mid])


def test_palm_pad_at_an_angle_removes_the_dwell_of_its_chord() -> None:
    """Flat part: pressure F / area everywhere on the pad, speed E omega; the centreline
    point dwells for the length of the turned rectangle's chord along x, measured here by
    sampling the line."""
    angle = math.radians(30)
    tool = Tool(RectangularPad(0.09, 0.06, angle), OrbitalMotion(0.0008, 1466.0), E, T)
    force, speed = 20.0, 0.05
    xs = np.linspace(-0.1, 0.1, 2_000_001)
    u = math.cos(angle) * xs
    v = -math.sin(angle) * xs
    chord = ((np.abs(u) <= 0.045) & (np.abs(v) <= 0.03)).mean() * 0.2
    expected = KP * force / (0.09 * 0.06) * 0.0008 * 1466.0 * chord / speed
    got = _pass_depth(tool, FlatPart(0.4, 0.16), force, speed)
    assert got == pytest.approx(expected, rel=2e-3)


@pytest.mark.parametrize("y", [0.0, 0.02])
def test_rotary_pad_removes_omega_r_along_its_chord(y: float) -> None:
    """Flat part, round rotary pad: depth at lateral offset y is k_p p omega times the
    integral of r along the chord over v_l (scipy quadrature)."""
    R, omega, force, speed = 0.05, 209.0, 20.0, 0.05
    tool = Tool(RoundPad(R), RotaryMotion(omega), E, T)
    p = force / (math.pi * R * R)
    half = math.sqrt(R * R - y * y)
    integral, _ = quad(lambda x: math.hypot(x, y), -half, half)
    expected = KP * p * omega * integral / speed
    traj = straight_pass(0.08, speed, rate=4000.0, y=-y)  # the row y = 0 lies y off the path
    r = simulate(FlatPart(0.4, 0.16), traj, ConstantForce(force), tool=tool, preston=KP,
                 grid=0.5e-3)  # fmt: skip
    got = float(r.centreline[int(np.argmin(np.abs(r.x)))])
    assert got == pytest.approx(expected, rel=2e-3)


def test_a_belt_removes_by_its_speed_with_and_against_the_travel() -> None:
    """Belt along x: v_b + v_l one way, |v_b - v_l| the other (the force and dwell equal)."""
    vb, vl = 2.0, 0.4
    tool = Tool(RectangularPad(0.1, 0.05), BeltMotion(vb), E, T)
    part = FlatPart(0.4, 0.16)
    with_belt = _pass_depth(tool, part, 20.0, vl, forward=True)
    against = _pass_depth(tool, part, 20.0, vl, forward=False)
    assert with_belt / against == pytest.approx((vb + vl) / (vb - vl), rel=1e-9)
    expected = KP * 20.0 / (0.1 * 0.05) * (vb + vl) * 0.1 / vl  # dwell of the 100 mm length
    assert with_belt == pytest.approx(expected, rel=2e-3)


def test_orientation_on_the_part_a_half_turn_is_the_same_a_reflection_is_not() -> None:
    part = ConstantCurvaturePart(0.36, 0.16, 2.0, 0.6, math.radians(30))
    traj = Sinusoid(0.07, 4.0, 1, 60.0)

    def run(angle: float) -> np.ndarray:
        tool = Tool(RectangularPad(0.09, 0.05, angle), OrbitalMotion(0.0008, 1466.0), E, T)
        return simulate(part, traj, ConstantForce(15.0), tool=tool, preston=KP, grid=1e-3).depth

    a, half_turn, mirrored = run(0.35), run(0.35 + math.pi), run(-0.35)
    np.testing.assert_allclose(half_turn, a, rtol=0, atol=1e-12 * a.max())
    assert np.abs(mirrored - a).max() > 0.05 * a.max()


def test_a_sinusoid_under_a_belt_removes_differently_each_way() -> None:
    """Depth control asks each direction for its own speed: the forces differ by the speed
    ratio, and the depth per direction is the target."""
    vb = 1.0
    tool = Tool(RectangularPad(0.1, 0.05), BeltMotion(vb), E, T)
    part = FlatPart(0.4, 0.16)
    r = simulate(part, Sinusoid(0.1, 4.0, 1, 100.0), DepthControl(5e-6), tool=tool, preston=KP,
                 grid=1e-3)  # fmt: skip
    forward = (r.speed > 0.05) & (np.cos(r.heading) > 0.0)  # along +x (k2 along x)
    backward = (r.speed > 0.05) & (np.cos(r.heading) < 0.0)
    assert forward.any()
    assert backward.any()
    for sel, sign in ((forward, 1.0), (backward, -1.0)):
        v = r.speed[sel]
        # h = k_p |v_b + v_l| F / (v_l w): F = h v_l w / (k_p |v_b +- v_l|)
        np.testing.assert_allclose(r.force[sel], 5e-6 * v * 0.05 / (KP * np.abs(vb + sign * v)),
                                   rtol=1e-9)  # fmt: skip


@pytest.mark.parametrize("tool_name", ["round rotary", "rectangle orbital", "belt"])
@pytest.mark.parametrize("part_name", ["flat", "doubly convex", "cylinder"])
def test_depth_control_removes_its_target_on_average_across_the_track(
    tool_name: str, part_name: str
) -> None:
    """A straight pass at constant speed under depth control: the mean depth across the
    removal width, in the middle of the pass, is the target."""
    target = 4e-6
    traj = straight_pass(0.06, 0.05, rate=400.0)
    r = simulate(PARTS[part_name], traj, DepthControl(target), tool=TOOLS[tool_name],
                 preston=KP, grid=0.25e-3)  # fmt: skip
    mid = np.abs(r.x) <= 0.005
    assert r.mean_depth_profile()[mid].mean() == pytest.approx(target, rel=0.02)


def test_a_rectangular_pad_must_stay_on_the_part_and_has_no_overhang() -> None:
    tool = TOOLS["rectangle orbital"]
    with pytest.raises(FieldError, match="trajectory"):
        simulate(FlatPart(0.2, 0.06), Sinusoid(0.05, 4.0, 1, 50.0), ConstantForce(10.0),
                 tool=tool, preston=KP)  # fmt: skip
    with pytest.raises(FieldError, match="max_overhang"):
        simulate(FlatPart(0.36, 0.16), Sinusoid(0.05, 4.0, 1, 50.0), ConstantForce(10.0),
                 tool=tool, preston=KP, max_overhang=0.2)  # fmt: skip
    with pytest.raises(FieldError, match="tool"):
        simulate(FlatPart(0.36, 0.16), Sinusoid(0.05, 4.0, 1, 50.0), ConstantForce(10.0),
                 preston=KP)  # fmt: skip


def test_constant_removal_rate_holds_the_rate_per_area_with_any_tool() -> None:
    """On a flat part the pressure is F / area everywhere on the pad: the rate per area is
    k_p p v for a palm pad, and k_p p omega (2R/3) for a round rotary pad (the mean radius of
    a disk)."""
    from teleosand.sim import ConstantRemovalRate

    part, traj = FlatPart(0.36, 0.16), Sinusoid(0.07, 4.0, 1, 20.0)
    palm = Tool(RectangularPad(0.09, 0.06, 0.3), OrbitalMotion(0.0008, 1466.0), E, T)
    rate = 20e-6
    r = simulate(part, traj, ConstantRemovalRate(rate), tool=palm, preston=KP, grid=2e-3)
    np.testing.assert_allclose(r.force, rate / (KP * 0.0008 * 1466.0) * 0.09 * 0.06, rtol=1e-6)
    R, omega = 0.05, 209.0
    disk = Tool(RoundPad(R), RotaryMotion(omega), E, T)
    r = simulate(part, traj, ConstantRemovalRate(rate), tool=disk, preston=KP, grid=2e-3)
    p = rate / (KP * omega * 2.0 * R / 3.0)
    np.testing.assert_allclose(r.force, p * math.pi * R * R, rtol=1e-6)


def test_constant_removal_rate_on_a_belt_follows_the_belt_speed() -> None:
    """Belt along the travel: v = v_b + v_l one way and |v_b - v_l| the other."""
    from teleosand.sim import ConstantRemovalRate

    vb, rate = 1.0, 20e-6
    belt = Tool(RectangularPad(0.1, 0.05), BeltMotion(vb), E, T)
    r = simulate(FlatPart(0.4, 0.16), Sinusoid(0.1, 4.0, 1, 20.0), ConstantRemovalRate(rate),
                 tool=belt, preston=KP, grid=2e-3)  # fmt: skip
    v = vb + np.where(np.cos(r.heading) > 0.0, 1.0, -1.0) * r.speed
    np.testing.assert_allclose(r.force, rate / (KP * np.abs(v)) * 0.1 * 0.05, rtol=1e-6)


def test_constant_removal_rate_on_a_cylinder_holds_the_mean_pressure() -> None:
    """Curved: the force over the contact area found by counting grid cells under pressure."""
    from teleosand.sim import ConstantRemovalRate

    palm = Tool(RectangularPad(0.09, 0.06), OrbitalMotion(0.0008, 1466.0), E, T)
    part = ConstantCurvaturePart(0.36, 0.16, 0.0, 4.0)
    rate = 20e-6
    r = simulate(part, straight_pass(0.02, 0.05, rate=50.0), ConstantRemovalRate(rate),
                 tool=palm, preston=KP, grid=2e-3)  # fmt: skip
    d = float(r.offset[0])
    h = 2e-5
    _, v = np.meshgrid(np.arange(-0.045 + h / 2, 0.045, h), np.arange(-0.03 + h / 2, 0.03, h))
    area = ((d - 0.5 * 4.0 * v**2) > 0.0).sum() * h * h  # k1 = 4 /m across the travel
    mean_pressure = float(r.force[0]) / area
    assert mean_pressure == pytest.approx(rate / (KP * 0.0008 * 1466.0), rel=1e-3)
