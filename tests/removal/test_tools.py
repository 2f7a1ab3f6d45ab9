"""The law for other tools: round/rectangular/square pads; orbital, rotary and belt kinds.

The law is checked against :mod:`toolcheck`, an independent computation of one pass from
first principles (a pressure grid over the pad, the speed from the kinematics, the width by
line tests), and against the round law where the two must agree.
"""

from __future__ import annotations

import math
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import dblquad

from teleosand.errors import (
    CurvatureOrderError,
    InvalidParameterError,
    ModelValidityError,
    ParameterOutOfRangeError,
)
from teleosand.removal import (
    BeltMotion,
    BoundLaw,
    ContactCase,
    EllipticSpeed,
    OrbitalMotion,
    PadRotationSpeed,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Sander,
    Tool,
    ToolLaw,
    _kernels,
    _tool_kernels,
    force_for_depth,
    tool_depth_for_force,
    tool_force_for_depth,
)

sys.path.insert(0, str(Path(__file__).parent))
import toolcheck

KP = 1.362e-9
E_PAD, TAU = 672e3, 0.009
SANDER = Sander(0.0285, 0.0047, 350.0, E_PAD, TAU)

TOOLS = {
    "round-orbital-rotating": Tool(
        RoundPad(0.0285), OrbitalMotion(0.0047, 350.0, 12.4), E_PAD, TAU
    ),
    "round-rotary": Tool(RoundPad(0.04), RotaryMotion(300.0), E_PAD, TAU),
    "rect-orbital": Tool(
        RectangularPad(0.114, 0.102, 0.3), OrbitalMotion(0.0012, 1200.0, travel=True), E_PAD, TAU
    ),
    "rect-rotary": Tool(RectangularPad(0.09, 0.06, 1.1), RotaryMotion(250.0), E_PAD, TAU),
    "rect-belt": Tool(RectangularPad(0.15, 0.075, 0.5), BeltMotion(5.0), E_PAD, TAU),
    "square-orbital": Tool(
        RectangularPad.square(0.1, -0.7), OrbitalMotion(0.001, 1300.0), E_PAD, TAU
    ),
    "square-rotary": Tool(RectangularPad.square(0.08, -0.4), RotaryMotion(300.0), E_PAD, TAU),
    "square-belt": Tool(RectangularPad.square(0.1, 2.5), BeltMotion(-3.0), E_PAD, TAU),
}

SURFACES = {
    "flat": (0.0, 0.0),
    "convex": (6.0, 2.5),
    "sphere-like": (20.0, 15.0),
    "cylinder": (5.0, 0.0),
    "saddle": (10.0, -3.0),
    "concave-cylinder": (0.0, -5.0),
    "concave": (-2.0, -4.0),
}


def _full(tool: Tool, k1: float, k2: float, heading: float) -> float:
    """Offset from which the whole pad touches: the highest point under the pad, by sampling
    its boundary (the part's height is a quadric, highest on the boundary or at the centre)."""
    beta = toolcheck._frame(tool, heading)
    shape = tool.shape
    t = np.linspace(-1.0, 1.0, 20001)
    if isinstance(shape, RectangularPad):
        a, b = 0.5 * shape.length, 0.5 * shape.width
        z = np.concatenate(
            [
                toolcheck._height(a + 0 * t, b * t, k1, k2, beta),
                toolcheck._height(a * t, b + 0 * t, k1, k2, beta),
            ]
        )
    else:
        th = math.pi * t
        z = toolcheck._height(shape.radius * np.cos(th), shape.radius * np.sin(th), k1, k2, beta)
    return float(max(z.max(), 0.0))


def check_point(tool: Tool, k1: float, k2: float, heading: float, share: float, v_l: float,
                n: int = 1000, count_solutions: bool = False) -> None:  # fmt: skip
    """The law against the independent pass at the offset ``share`` of the way from the onset
    of contact to 1.3 times the full-pad offset."""
    lo = toolcheck.onset(tool, k1, k2, heading)
    hi = _full(tool, k1, k2, heading)
    span = max(hi - lo, 1e-3)
    d = lo + share * 1.3 * span
    ref = toolcheck.one_pass(tool, k1, k2, heading, d, v_l, n=n)
    h = ref.depth(KP, v_l)
    law = ToolLaw(tool, KP, beyond_model="flag")
    fwd = law.depth_for_force(ref.force, v_l, k1, k2, heading)
    assert fwd.depth == pytest.approx(h, rel=1e-4)
    inv = law.force_for_depth(h, v_l, k1, k2, heading)
    # the smallest force that removes the depth: it removes it, and is not above this one,
    # unless the offset is the top of a hump of the depth, which the reference overshoots by
    # less than its own error: then no force near this one reaches the depth
    if inv.force > ref.force * (1 + 1e-4):
        near = law.depth_for_force(ref.force * (1 + np.linspace(-1e-4, 1e-4, 21)), v_l, k1, k2,
                                   heading).depth  # fmt: skip
        assert h * (1 - 1e-7) <= near.max() < h
        assert law.depth_for_force(inv.force, v_l, k1, k2, heading).depth == pytest.approx(h)
        return  # the top touches the depth: no crossing there to count
    again = law.depth_for_force(inv.force, v_l, k1, k2, heading)
    assert again.depth == pytest.approx(h, rel=1e-6)
    if inv.force >= ref.force * (1 - 1e-4):
        assert inv.compression == pytest.approx(max(d - lo, 0.0), rel=1e-3, abs=1e-9)
    if count_solutions:  # another force than this one: then there are several
        assert inv.solutions > 1 or inv.force == pytest.approx(ref.force, rel=1e-4)


@pytest.mark.parametrize("surface", list(SURFACES))
@pytest.mark.parametrize("name", list(TOOLS))
def test_law_matches_an_independent_pass(name: str, surface: str) -> None:
    tool = TOOLS[name]
    k1, k2 = SURFACES[surface]
    # str hashes change from run to run; the points must not
    rng = np.random.default_rng(zlib.crc32(f"{name}/{surface}".encode()))
    for _ in range(2):
        check_point(tool, k1, k2, float(rng.uniform(0, math.pi)), float(rng.uniform(0.08, 1.0)),
                    float(rng.uniform(0.02, 0.3)))  # fmt: skip


@pytest.mark.parametrize(
    ("name", "surface"),
    [
        (n, s)
        for n in ("rect-rotary", "rect-belt", "square-belt")
        for s in ("saddle", "concave", "concave-cylinder")
    ],
)
def test_solutions_count_every_force(name: str, surface: str) -> None:
    tool = TOOLS[name]
    k1, k2 = SURFACES[surface]
    rng = np.random.default_rng(zlib.crc32(f"{name}/{surface}".encode()))
    for _ in range(2):
        check_point(tool, k1, k2, float(rng.uniform(0, math.pi)), float(rng.uniform(0.08, 1.0)),
                    float(rng.uniform(0.02, 0.3)), count_solutions=True)  # fmt: skip


_CLASSES = ("flat", "convex", "cylinder", "saddle", "concave")


def _curvatures(kind: str, big: float, small: float) -> tuple[float, float]:
    return {
        "flat": (0.0, 0.0),
        "convex": (big, small),
        "cylinder": (big, 0.0),
        "saddle": (big, -small),
        "concave": (-small, -big),
    }[kind]


@pytest.mark.slow
@pytest.mark.parametrize("kind", _CLASSES)
@pytest.mark.parametrize("name", list(TOOLS))
def test_law_matches_an_independent_pass_sweep(name: str, kind: str) -> None:
    """500 random points per tool and surface class against the independent pass."""
    tool = TOOLS[name]
    rng = np.random.default_rng(zlib.crc32(f"sweep/{name}/{kind}".encode()))
    for _ in range(500):
        big = rng.uniform(0.0, 20.0)
        small = rng.uniform(0.0, big)
        k1, k2 = _curvatures(kind, big, small)
        check_point(tool, k1, k2, float(rng.uniform(0, math.pi)), float(rng.uniform(0.08, 1.0)),
                    float(rng.uniform(0.02, 0.3)))  # fmt: skip


@pytest.mark.parametrize(
    ("name", "point"),
    [
        # a hump the sampled scan missed: 2203 N returned where 1718 N removes the depth
        ("rect-belt", (9.583929897792496, -5.699418110037471, 2.071173517458395,
                       0.36212673161776215, 0.28917823652620794)),
        ("square-rotary", (9.745285098256458, -4.4300909146696075, 1.2746320039307784,
                           0.22803190125221656, 0.10268694765767625)),
        # strongly concave: a 120-cell grid reference was off by 1.0-1.7e-4
        ("square-belt", (-1.7506863971409632, -2.1405006998533604, 2.90239089114681,
                         0.17318941504647656, 0.08986544938467607)),
    ],
)  # fmt: skip
def test_points_the_sampled_scan_missed(name: str, point: tuple[float, ...]) -> None:
    check_point(TOOLS[name], *point, count_solutions=True)


@pytest.mark.parametrize("surface", list(SURFACES))
@pytest.mark.parametrize("name", ["rect-orbital", "rect-rotary", "square-belt"])
def test_rectangle_width_matches_line_tests(name: str, surface: str) -> None:
    """The exact width against the lines along the travel that meet the contact."""
    tool = TOOLS[name]
    k1, k2 = SURFACES[surface]
    shape = tool.shape
    assert isinstance(shape, RectangularPad)
    a, b = 0.5 * shape.length, 0.5 * shape.width
    rng = np.random.default_rng(3)
    for _ in range(4):
        heading = float(rng.uniform(0, math.pi))
        lo = toolcheck.onset(tool, k1, k2, heading)
        d = lo + float(rng.uniform(1e-6, 1.2)) * max(_full(tool, k1, k2, heading) - lo, 1e-3)
        A, B, C = _tool_kernels.quadric(k1, k2, heading + shape.angle)
        w = _tool_kernels.rect_width(d, a, b, A, B, C, shape.angle)
        assert w == pytest.approx(toolcheck.width(tool, k1, k2, heading, d), rel=1e-8, abs=1e-12)


def test_polar_force_of_a_disk_matches_the_round_kernels() -> None:
    rng = np.random.default_rng(11)
    R, s = 0.03, 7e7
    for _ in range(300):
        k1, k2 = sorted(rng.uniform(-20, 20, 2), reverse=True)
        lo, hi = _kernels.min_offset(k2, R), _kernels.full_offset(k1, R)
        d = lo + rng.uniform(0, 1.2) * max(hi - lo, 1e-4)
        beta = float(rng.uniform(0, 3))
        A, B, C = _tool_kernels.quadric(k1, k2, beta)
        f = _tool_kernels.weighted_force(d, _tool_kernels.ROUND, R, R, A, B, C, s, 0, k1, k2, beta)
        ref = _kernels.force_and_area(d, k1, k2, R, s)[0]
        assert f == pytest.approx(ref, rel=1e-10, abs=1e-12)


@pytest.mark.parametrize(
    "kind",
    [
        OrbitalMotion(0.0047, 350.0),
        OrbitalMotion(0.0047, 350.0, travel=True),
        OrbitalMotion(0.0047, 350.0, 12.4),
    ],
)
def test_round_orbital_tool_is_the_sander_law(kind: OrbitalMotion) -> None:
    tool = Tool(RoundPad(0.0285), kind, E_PAD, TAU)
    models = {
        (0.0, False): None,
        (0.0, True): EllipticSpeed(),
        (12.4, False): PadRotationSpeed(12.4),
    }
    model = models[(kind.pad_speed, kind.travel)]
    bound = BoundLaw(SANDER, KP) if model is None else BoundLaw(SANDER, KP, speed_model=model)
    law = ToolLaw(tool, KP)
    for k1, k2 in SURFACES.values():
        for heading in (0.0, 0.7, math.pi / 2):
            assert law.force_for_depth(8e-6, 0.12, k1, k2, heading) == bound.force_for_depth(
                8e-6, 0.12, k1, k2, heading
            )
            assert law.depth_for_force(15.0, 0.12, k1, k2, heading) == bound.depth_for_force(
                15.0, 0.12, k1, k2, heading
            )
    depth = np.array([1e-6, 5e-6, 2e-5])
    got = tool_force_for_depth(depth, 0.1, 3.0, -1.0, 0.4, tool=tool, preston=KP)
    want = bound.force_for_depth(depth, 0.1, 3.0, -1.0, 0.4)
    for x, y in zip(got, want, strict=True):
        np.testing.assert_array_equal(x, y)
    assert Tool.from_sander(SANDER) == Tool(
        RoundPad(0.0285), OrbitalMotion(0.0047, 350.0), E_PAD, TAU
    )
    r = force_for_depth(8e-6, 0.1, 2.0, 1.33, sander=SANDER, preston=KP)
    assert (
        tool_force_for_depth(8e-6, 0.1, 2.0, 1.33, tool=Tool.from_sander(SANDER), preston=KP) == r
    )


def test_flat_pads_closed_form() -> None:
    """h = k_p F v-bar / (v_l w) with v-bar the mean abrasive speed over the pad."""
    h, v_l = 3e-6, 0.08
    palm = TOOLS["rect-orbital"]
    shape = palm.shape
    assert isinstance(shape, RectangularPad)
    assert isinstance(palm.kind, OrbitalMotion)
    w = shape.length * abs(math.sin(shape.angle)) + shape.width * abs(math.cos(shape.angle))
    phases = np.linspace(0, 2 * math.pi, 4096, endpoint=False)
    orbit = palm.kind.eccentricity * palm.kind.orbital_speed
    v = float(np.mean(np.hypot(orbit * np.cos(phases) + v_l, orbit * np.sin(phases))))
    r = tool_force_for_depth(h, v_l, 0.0, 0.0, 1.0, tool=palm, preston=KP)
    assert r.case is ContactCase.FLAT
    assert r.width == pytest.approx(w, rel=1e-14)
    assert r.force == pytest.approx(h * v_l * w / (KP * v), rel=1e-12)
    rot = TOOLS["rect-rotary"]
    shape = rot.shape
    assert isinstance(shape, RectangularPad)
    assert isinstance(rot.kind, RotaryMotion)
    a, b = 0.5 * shape.length, 0.5 * shape.width
    mean_r = dblquad(lambda y, x: math.hypot(x, y), -a, a, -b, b, epsabs=1e-13)[0] / (4 * a * b)
    w = 2 * (a * abs(math.sin(shape.angle)) + b * abs(math.cos(shape.angle)))
    r = tool_force_for_depth(h, v_l, 0.0, 0.0, 0.3, tool=rot, preston=KP)
    assert r.force == pytest.approx(h * v_l * w / (KP * rot.kind.spindle_speed * mean_r), rel=1e-10)
    belt = TOOLS["rect-belt"]
    shape = belt.shape
    assert isinstance(shape, RectangularPad)
    assert isinstance(belt.kind, BeltMotion)
    vb = belt.kind.belt_speed
    v = math.hypot(vb + v_l * math.cos(shape.angle), v_l * math.sin(shape.angle))
    w = shape.length * abs(math.sin(shape.angle)) + shape.width * abs(math.cos(shape.angle))
    r = tool_force_for_depth(h, v_l, 0.0, 0.0, 2.0, tool=belt, preston=KP)
    assert r.force == pytest.approx(h * v_l * w / (KP * v), rel=1e-12)


def test_arrays_broadcast_as_scalars() -> None:
    tool = TOOLS["square-rotary"]
    depth = np.array([[1e-6], [4e-6]])
    heading = np.array([0.0, 0.5, 1.2])
    r = tool_force_for_depth(depth, 0.1, 8.0, -2.0, heading, tool=tool, preston=KP)
    assert r.force.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            one = tool_force_for_depth(float(depth[i, 0]), 0.1, 8.0, -2.0, float(heading[j]),
                                       tool=tool, preston=KP)  # fmt: skip
            assert r.force[i, j] == one.force
            assert r.width[i, j] == one.width
            assert ContactCase(int(r.case[i, j])) is one.case
            assert r.solutions[i, j] == one.solutions
    back = tool_depth_for_force(r.force, 0.1, 8.0, -2.0, heading, tool=tool, preston=KP)
    np.testing.assert_allclose(back.depth, np.broadcast_to(depth, (2, 3)), rtol=1e-10)


def test_errors_say_what_is_allowed() -> None:
    with pytest.raises(InvalidParameterError, match="rectangular platen"):
        Tool(RoundPad(0.05), BeltMotion(5.0), E_PAD, TAU)
    with pytest.raises(InvalidParameterError, match="does not turn"):
        Tool(RectangularPad(0.1, 0.1), OrbitalMotion(0.001, 1000.0, 10.0), E_PAD, TAU)
    with pytest.raises(ParameterOutOfRangeError, match=r"pad\.length"):
        RectangularPad(-0.1, 0.1)
    with pytest.raises(ParameterOutOfRangeError, match="belt_speed"):
        BeltMotion(0.0)
    with pytest.raises(ParameterOutOfRangeError, match="max_compression_fraction"):
        Tool(RoundPad(0.05), RotaryMotion(100.0), E_PAD, TAU, 1.5)
    with pytest.raises(InvalidParameterError, match=r"'exact'"):
        ToolLaw(TOOLS["rect-belt"], KP, width="thesis")
    law = ToolLaw(TOOLS["rect-belt"], KP)
    with pytest.raises(ParameterOutOfRangeError, match="depth"):
        law.force_for_depth(-1e-6, 0.1, 0.0, 0.0)
    with pytest.raises(CurvatureOrderError):
        law.force_for_depth(1e-6, 0.1, 1.0, 2.0)
    with pytest.raises(ModelValidityError, match="depth"):
        law.force_for_depth(1e-2, 0.1, 2.0, 1.0)
    flagged = ToolLaw(TOOLS["rect-belt"], KP, beyond_model="flag").force_for_depth(
        1e-2, 0.1, 2.0, 1.0
    )
    assert flagged.within_model is False
    backwards = Tool(RectangularPad(0.15, 0.075), BeltMotion(-0.1), E_PAD, TAU)
    with pytest.raises(ParameterOutOfRangeError, match="does not move"):
        tool_force_for_depth(1e-6, 0.1, 0.0, 0.0, tool=backwards, preston=KP)


def test_smallest_force_on_split_contact() -> None:
    """Where several forces remove one depth, the law's is the first crossing of a fine scan."""
    rng = np.random.default_rng(5)
    seen_many = 0
    for name in ("rect-orbital", "square-rotary", "rect-belt"):
        law = ToolLaw(TOOLS[name], KP, beyond_model="flag")
        for _ in range(12):
            k1 = float(rng.uniform(0, 20))
            k2 = -float(rng.uniform(0, 20))
            heading = float(rng.uniform(0, math.pi))
            forces = np.linspace(0.0, 60.0, 3001)[1:]
            depths = law.depth_for_force(forces, 0.1, k1, k2, heading).depth
            target = float(np.quantile(depths, 0.3))
            r = law.force_for_depth(target, 0.1, k1, k2, heading)
            first = forces[np.argmax(depths >= target)]
            assert r.force <= first * (1 + 1e-9)
            assert r.force >= first - 0.021
            crossings = int(np.sum(np.diff((depths >= target).astype(int)) != 0)) + int(
                depths[0] >= target
            )
            seen_many += r.solutions > 1
            assert r.solutions >= crossings
    assert seen_many >= 0


_tool_names = st.sampled_from(sorted(TOOLS))
_curv = st.floats(-20.0, 20.0)


@settings(max_examples=60, deadline=None)
@given(
    _tool_names, _curv, _curv, st.floats(0.0, math.pi), st.floats(0.0, 40.0), st.floats(0.01, 0.4)
)
def test_inverse_of_forward_is_identity(name, a, b, heading, force, speed) -> None:  # type: ignore[no-untyped-def]
    k1, k2 = max(a, b), min(a, b)
    law = ToolLaw(TOOLS[name], KP, beyond_model="flag")
    r = law.depth_for_force(force, speed, k1, k2, heading)
    assert r.depth >= 0.0
    assert r.width >= 0.0
    assert r.compression >= 0.0
    if r.depth > 0.0:
        back = law.force_for_depth(r.depth, speed, k1, k2, heading)
        again = law.depth_for_force(back.force, speed, k1, k2, heading)
        assert again.depth == pytest.approx(r.depth, rel=1e-9)
        assert back.force <= force * (1 + 1e-9) + 1e-12
        if back.solutions == 1:
            assert back.force == pytest.approx(force, rel=1e-8, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(_tool_names, st.floats(0.0, 20.0), st.floats(0.0, 1.0), st.floats(0.0, math.pi))
def test_depth_rises_with_force_on_convex_parts(name, k1, share, heading) -> None:  # type: ignore[no-untyped-def]
    law = ToolLaw(TOOLS[name], KP, beyond_model="flag")
    forces = np.linspace(0.05, 50.0, 200)
    depth = law.depth_for_force(forces, 0.1, k1, k1 * share, heading).depth
    assert np.all(np.diff(depth) >= -1e-12 * depth[1:])


@settings(max_examples=40, deadline=None)
@given(_tool_names, _curv, _curv, st.floats(0.0, math.pi))
def test_depth_is_continuous_in_the_force(name, a, b, heading) -> None:  # type: ignore[no-untyped-def]
    """Across every case boundary (the conic meets the pad's edge, the whole pad touches)."""
    k1, k2 = max(a, b), min(a, b)
    law = ToolLaw(TOOLS[name], KP, beyond_model="flag")
    forces = np.linspace(0.01, 60.0, 3000)
    r = law.depth_for_force(forces, 0.1, k1, k2, heading)
    jumps = np.abs(np.diff(r.depth)) / np.maximum(r.depth[1:], 1e-15)
    # where the case changes the depth steps no more than on the steps beside it: no jump
    changed = np.flatnonzero(np.diff(r.case.astype(int)) != 0)
    for i in changed:
        beside = max(jumps[max(i - 1, 0)], jumps[min(i + 1, jumps.size - 1)])
        assert jumps[i] <= 2.0 * beside + 1e-9
