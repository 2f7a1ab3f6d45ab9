"""A pass that runs over the end of a part, against an independent numerical integration.

The reference takes the pad's offset at each distance from the end from the brute-force grid
of ``tests/removal/edgecheck.py`` (cells of the pad on the part, summed), and integrates
Preston's law at chosen points of the part over the pad centre's path with the trapezoidal
rule on a path ten times finer than the simulator's samples: no code of
:mod:`teleosand.removal` or :mod:`teleosand.sim` is used for it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from teleosand.errors import FieldError
from teleosand.parts import ConstantCurvaturePart, FlatPart, Part
from teleosand.removal import Edge, Sander, force_for_depth, force_for_depth_at_edge
from teleosand.sim import ConstantForce, DepthControl, Recorded, SimulationResult, simulate
from tests.removal.edgecheck import EdgeGrid
from tests.sim.simhelpers import KP

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
R = PAD.pad_radius
K = PAD.pad_modulus / PAD.pad_thickness
V_ABRASIVE = PAD.eccentricity * PAD.orbital_speed
SPEED = 0.1  # m/s
LENGTH = 0.3  # the thesis's ch. 5 part
X_END = 0.5 * LENGTH - 0.4 * R  # 30 % of the pad over the end
X_START = X_END - 4.0 * R
PARTS = {
    "flat": FlatPart(LENGTH, 0.06),
    # travel along the k1 axis (heading pi/2), as on the thesis's curved parts
    "curved": ConstantCurvaturePart(LENGTH, 0.06, kx=2.0, ky=1.33),
}
CELLS = 1000
HALF_PI = 0.5 * math.pi


def outward_pass(samples: int = 2241) -> Recorded:
    """Constant speed from well inside the part to 30 % of the pad over its end."""
    x = np.linspace(X_START, X_END, samples)
    return Recorded((x - X_START) / SPEED, x, np.zeros(samples), name="pass over the end")


def _grid(part: Part, e: float) -> EdgeGrid:
    c = part.curvature(0.0, 0.0)
    return EdgeGrid(float(c.k1), float(c.k2), 0.5 * math.pi, e, 0.5 * math.pi, sander=PAD,
                    cells=CELLS)  # fmt: skip


def _reference_depth(
    part: Part, offset_at: CubicSpline, points: list[tuple[float, float]]
) -> np.ndarray:
    """Preston's depth at ``points`` from the pad's offset along the path (trapezoidal rule)."""
    c = part.curvature(0.0, 0.0)
    k1, k2 = float(c.k1), float(c.k2)  # k2 along y on the curved part, k1 along x
    xc = np.linspace(X_START, X_END, 40_001)
    d = offset_at(np.minimum(0.5 * LENGTH - xc, 1.2 * R))  # uncut beyond R
    out = []
    for px, py in points:
        dx, dy = px - xc, py
        # the part's quadric in part coordinates: k1 along x here (k2 along y) or flat
        q = 0.5 * (k1 * dx * dx + k2 * dy * dy)
        p = np.where(
            (dx * dx + dy * dy <= R * R) & (px <= 0.5 * LENGTH), K * np.maximum(d - q, 0.0), 0.0
        )
        out.append(KP * V_ABRASIVE / SPEED * np.trapezoid(p, xc))
    return np.asarray(out)


POINTS = [(X_END - 2.0 * R, 0.0), (X_END - R, 0.0), (X_END - 0.5 * R, 0.01), (X_END, 0.0),
          (0.5 * LENGTH - 0.2 * R, -0.012), (0.5 * LENGTH, 0.0)]  # fmt: skip


def _at_grid_points(r: SimulationResult) -> tuple[np.ndarray, list[tuple[float, float]]]:
    """The simulated depth at the grid points nearest :data:`POINTS`, and those points."""
    idx = [(int(np.argmin(abs(r.y - py))), int(np.argmin(abs(r.x - px)))) for px, py in POINTS]
    return (
        np.array([r.depth[i, j] for i, j in idx]),
        [(float(r.x[j]), float(r.y[i])) for i, j in idx],
    )


@pytest.mark.parametrize("name", PARTS)
def test_constant_force_over_the_end_matches_independent_integration(name: str) -> None:
    part = PARTS[name]
    r = simulate(part, outward_pass(), ConstantForce(18.5), sander=PAD, preston=KP,
                 grid=0.25e-3, max_overhang=0.3)  # fmt: skip
    # the reference's offsets: the grid's offset for 18.5 N at distances from the end
    e = np.linspace(0.35 * R, 1.2 * R, 18)
    offset_at = CubicSpline(e, [_grid(part, float(v)).offset_for_force(18.5) for v in e])
    sim, points = _at_grid_points(r)
    ref = _reference_depth(part, offset_at, points)
    np.testing.assert_allclose(sim, ref, rtol=3e-3, atol=1e-3 * float(ref.max()))
    # the pressure redistributes: the offset for the same force rises as the edge cuts the
    # contact (on the curved part only once it reaches the pressure ellipse)
    inside = r.offset[r.pad_x <= 0.5 * LENGTH - R]
    assert np.ptp(inside) == 0.0
    assert r.offset[-1] > 1.04 * inside[0]
    assert np.all(np.diff(r.offset[r.pad_x > 0.5 * LENGTH - R]) >= -1e-15 * r.offset[-1])


@pytest.mark.parametrize("name", PARTS)
def test_depth_control_force_over_the_end_matches_independent_integration(name: str) -> None:
    part = PARTS[name]
    target = 7e-6
    r = simulate(part, outward_pass(), DepthControl(target), sander=PAD, preston=KP,
                 grid=0.25e-3, max_overhang=0.3)  # fmt: skip
    checked = 0
    for e in (1.2 * R, 0.9 * R, 0.6 * R, 0.4 * R):
        k = int(np.argmin(abs(0.5 * LENGTH - r.pad_x - e)))
        grid, v = _grid(part, 0.5 * LENGTH - float(r.pad_x[k])), float(r.speed[k])
        # the grid's offset whose pass removes the target depth at this speed
        d = brentq(lambda d, g=grid, v=v: g.at_offset(d, v, KP).depth - target, 1e-7, 2e-3)
        ref = grid.at_offset(d, v, KP).force
        assert r.force[k] == pytest.approx(ref, rel=3e-3), f"{name} e = {e / R:.1f} R"
        checked += 1
    assert checked == 4
    # and the removal, given those forces
    e = np.linspace(0.35 * R, 1.2 * R, 18)
    forces = np.interp(e, (0.5 * LENGTH - r.pad_x)[::-1], r.force[::-1])
    offsets = [
        _grid(part, float(v)).offset_for_force(float(f)) for v, f in zip(e, forces, strict=True)
    ]
    sim, points = _at_grid_points(r)
    ref = _reference_depth(part, CubicSpline(e, offsets), points)
    np.testing.assert_allclose(sim, ref, rtol=3e-3, atol=1e-3 * float(ref.max()))


@pytest.mark.parametrize("name", PARTS)
@pytest.mark.parametrize("strategy", [ConstantForce(18.5), DepthControl(7e-6)], ids=str)
def test_every_newton_presses_on_the_part(name: str, strategy: object) -> None:
    """The volume removed is k_p v times the impulse of the force: nothing is lost past the end."""
    part = PARTS[name]
    r = simulate(part, outward_pass(), strategy, sander=PAD, preston=KP, grid=0.25e-3,  # type: ignore[arg-type]
                 max_overhang=0.3)  # fmt: skip
    wx = np.full(r.x.size, r.spacing)
    wx[[0, -1]] *= 0.5  # the grid's end columns sit on the part's ends
    volume = float(np.sum(r.depth * wx[None, :])) * r.spacing
    impulse = float(np.trapezoid(r.force, r.t))
    assert volume == pytest.approx(KP * V_ABRASIVE * impulse, rel=1e-3)
    assert r.x.max() <= 0.5 * LENGTH


def test_overhang_beyond_the_limit_is_refused() -> None:
    part = PARTS["flat"]
    x = np.linspace(0.0, 0.5 * LENGTH - 0.3 * R, 200)  # 35 % over the end
    path = Recorded(x / SPEED, x, np.zeros(x.size))
    with pytest.raises(FieldError, match="30% of it over the ends"):
        simulate(part, path, ConstantForce(10.0), sander=PAD, preston=KP, max_overhang=0.3)
    with pytest.raises(FieldError, match="trajectory"):
        simulate(part, path, ConstantForce(10.0), sander=PAD, preston=KP)
    for bad in (-0.1, 1.0, math.nan):
        with pytest.raises(FieldError if bad == 1.0 else Exception, match="max_overhang"):
            simulate(part, path, ConstantForce(10.0), sander=PAD, preston=KP, max_overhang=bad)


@pytest.mark.parametrize("name", PARTS)
def test_every_engine_gives_the_same_depth_over_the_end(name: str) -> None:
    part, path = PARTS[name], outward_pass(400)
    maps = [
        simulate(
            part,
            path,
            ConstantForce(18.5),
            sander=PAD,
            preston=KP,
            grid=0.5e-3,
            max_overhang=0.3,
            engine=engine,
        ).depth
        for engine in ("fast", "window", "reference")
    ]
    np.testing.assert_array_equal(maps[0], maps[1])
    np.testing.assert_array_equal(maps[0], maps[2])


@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize("end", [1.0, -1.0])
def test_a_pass_along_the_end_cuts_the_width_across_travel(direction: float, end: float) -> None:
    """Travel along y beside an end: the end's normal is across travel, the width is cut."""
    part = FlatPart(LENGTH, 0.12)
    x = end * (0.5 * LENGTH - 0.5 * R)  # half a radius inside either end
    y = direction * np.linspace(-0.02, 0.02, 201)
    path = Recorded(np.abs(y - y[0]) / SPEED, np.full(y.size, x), y)
    r = simulate(part, path, DepthControl(5e-6), sander=PAD, preston=KP, grid=0.5e-3,
                 max_overhang=0.3)  # fmt: skip
    # flat: k2 along x; travel along y is heading pi/2, the end's normal along k2: angle 0
    cut = force_for_depth_at_edge(5e-6, SPEED, 0.0, 0.0, HALF_PI, Edge(0.5 * R, 0.0),
                                  sander=PAD, preston=KP).force  # fmt: skip
    uncut = force_for_depth(5e-6, SPEED, 0.0, 0.0, sander=PAD, preston=KP).force
    np.testing.assert_allclose(r.force[1:-1], cut, rtol=1e-9)
    assert cut == pytest.approx(0.75 * uncut, rel=1e-9)  # the width: R + R/2 of 2R
