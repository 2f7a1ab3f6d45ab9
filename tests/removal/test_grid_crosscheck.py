"""Cross-check of the removal law against an independent numerical integration of its model.

``gridcheck`` integrates the pressure of thesis eq. 3.19 over the pad and along the travel
lines from first principles (quadrature and root-finding only, no closed form). Here the law
is asked for the force that removes a depth, and the integrator, given that force, must find
the same average depth, width and compression.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import numpy as np
import pytest

from teleosand.removal import Preston, Sander, depth_for_force, force_for_depth

try:  # tests/ may or may not become a package
    from . import gridcheck
except ImportError:
    import gridcheck

# These tests check the model's mathematics over its whole domain, within the pad model's
# compression bound or beyond it (tests/removal/test_validity.py checks the bound): flag
# results beyond it, never refuse them.
force_for_depth = partial(force_for_depth, beyond_model="flag")
depth_for_force = partial(depth_for_force, beyond_model="flag")

KP = 1.362e-9  # m s^2/kg, thesis Preston coefficient
PRESTON = Preston(KP)
# The two thesis pads: the flat-validation pad (R = 44 mm) and the curved-part pad (28.5 mm),
# both with the 672 kPa / 9 mm pad and E = 4.7 mm, omega_m = 350 rad/s.
PADS = {
    "R44": Sander(0.044, 0.0047, 350.0, 672e3, 0.009),
    "R28.5": Sander(0.0285, 0.0047, 350.0, 672e3, 0.009),
}
SHAPES = ("flat", "convex", "cylinder", "concave", "saddle")
RTOL = 1e-4  # the integrator is good to ~1e-12, so 1e-4 leaves only the law's error


@dataclass(frozen=True)
class Point:
    shape: str
    pad: str
    k1: float
    k2: float
    heading: float
    speed: float
    depth: float

    def __str__(self) -> str:
        return (
            f"{self.shape} pad={self.pad} k1={self.k1!r} k2={self.k2!r} "
            f"heading={self.heading!r} speed={self.speed!r} depth={self.depth!r}"
        )


def _magnitude(rng: np.random.Generator) -> float:
    # Half uniform over 0-20 1/m, half log-uniform from 0.01 1/m, to reach nearly flat parts.
    if rng.random() < 0.5:
        return float(rng.uniform(0.0, 20.0))
    return float(10.0 ** rng.uniform(-2.0, math.log10(20.0)))


def _curvatures(shape: str, rng: np.random.Generator) -> tuple[float, float]:
    if shape == "flat":
        return 0.0, 0.0
    if shape == "cylinder":
        return max(_magnitude(rng), 0.01), 0.0
    a, b = sorted((max(_magnitude(rng), 0.01), max(_magnitude(rng), 0.01)))
    if shape in ("convex", "concave") and rng.random() < 0.1:
        a = b  # spheres: the thesis singles out k1 = k2
    if shape == "convex":
        return b, a
    if shape == "concave":
        if rng.random() < 0.2:
            a = 0.0  # concave cylinder, k1 = 0
        return -a, -b
    return b, -a  # saddle


def sweep(n: int, seed: int) -> list[Point]:
    """``n`` random operating points, the shape classes taking turns."""
    rng = np.random.default_rng(seed)
    points = []
    for i in range(n):
        shape = SHAPES[i % len(SHAPES)]
        k1, k2 = _curvatures(shape, rng)
        points.append(
            Point(
                shape=shape,
                pad=str(rng.choice(list(PADS))),
                k1=k1,
                k2=k2,
                heading=float(rng.uniform(0.0, 2.0 * math.pi)),
                speed=float(rng.uniform(0.01, 0.3)),
                depth=float(rng.uniform(1e-6, 20e-6)),
            )
        )
    return points


def _relative(value: float, reference: float, floor: float = 0.0) -> float:
    return abs(value - reference) / max(abs(reference), floor)


def check(point: Point) -> tuple[dict[str, float], list[str]]:
    """Relative errors of the law at ``point`` and the messages of those above RTOL."""
    pad = PADS[point.pad]
    R = pad.pad_radius
    args = (point.speed, point.k1, point.k2, point.heading)
    try:
        law = force_for_depth(point.depth, *args, sander=pad, preston=PRESTON)
        back = depth_for_force(law.force, *args, sander=pad, preston=PRESTON)
    except Exception as exc:  # a crash is a disagreement too; report it with the inputs
        return {}, [f"{point}: the law raised {exc!r}"]
    grid = gridcheck.removal_for_force(float(law.force), *args, sander=pad, preston=KP)
    errors = {
        "depth": _relative(grid.depth, point.depth),
        "law depth": _relative(float(law.depth), point.depth),
        # relative to R once the width is near zero
        "width": _relative(float(law.width), grid.width, floor=1e-2 * R),
        "compression": _relative(float(law.compression), grid.compression),
        "inverse depth": _relative(float(back.depth), point.depth),
        "inverse width": _relative(float(back.width), grid.width, floor=1e-2 * R),
    }
    numbers = {
        "depth": (grid.depth, point.depth),
        "law depth": (float(law.depth), point.depth),
        "width": (float(law.width), grid.width),
        "compression": (float(law.compression), grid.compression),
        "inverse depth": (float(back.depth), point.depth),
        "inverse width": (float(back.width), grid.width),
    }
    bad = [
        f"{point}: force={float(law.force)!r} case={law.case!r}: {name} "
        f"{numbers[name][0]!r} vs {numbers[name][1]!r} (rel {err:.2e})"
        for name, err in errors.items()
        if not err <= RTOL  # NaN fails too
    ]
    return errors, bad


def run_sweep(points: list[Point]) -> list[str]:
    """Check every point, print the worst errors per shape, return the disagreements."""
    worst: dict[str, dict[str, float]] = {s: {} for s in SHAPES}
    failures: list[str] = []
    for point in points:
        errors, bad = check(point)
        failures.extend(bad)
        for name, err in errors.items():
            worst[point.shape][name] = max(worst[point.shape].get(name, 0.0), err)
    summary = "; ".join(
        f"{shape}: " + " ".join(f"{name}={err:.1e}" for name, err in worst[shape].items())
        for shape in SHAPES
    )
    print(f"grid cross-check, {len(points)} points, max relative errors: {summary}")
    return failures


def _report(failures: list[str]) -> str:
    return f"{len(failures)} disagreements above {RTOL:g}:\n" + "\n".join(failures[:20])


def test_sweep_fast() -> None:
    # A quick pass over every shape class, pad and heading; fixed seed so failures reproduce.
    failures = run_sweep(sweep(60, seed=20220))
    assert not failures, _report(failures)


@pytest.mark.slow
def test_sweep_full() -> None:
    # The thesis's operating range: 1-20 um, 0.01-0.3 m/s, |k| up to 20 1/m, all headings.
    failures = run_sweep(sweep(1000, seed=31415))
    assert not failures, _report(failures)


@pytest.mark.parametrize("pad", list(PADS))
@pytest.mark.parametrize("heading", [0.0, 0.7, math.pi / 2, 4.0])
def test_flat_width_is_pad_diameter(pad: str, heading: float) -> None:
    # On a flat part the whole pad presses, so every line across it removes material.
    sander = PADS[pad]
    R = sander.pad_radius
    law = depth_for_force(30.0, 0.05, 0.0, 0.0, heading, sander=sander, preston=PRESTON)
    grid = gridcheck.removal_for_force(30.0, 0.05, 0.0, 0.0, heading, sander=sander, preston=KP)
    assert law.width == pytest.approx(2 * R, rel=1e-12)
    assert grid.width == pytest.approx(2 * R, rel=1e-12)
    # Uniform pressure f / (pi R^2) over chords 2 sqrt(R^2 - s^2): mean depth kp v f / (2 R v_l).
    expected = KP * sander.eccentricity * sander.orbital_speed * 30.0 / (2 * R * 0.05)
    assert grid.depth == pytest.approx(expected, rel=1e-12)
    assert law.depth == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("pad", list(PADS))
@pytest.mark.parametrize(
    ("k1", "k2"), [(5.0, 5.0), (8.0, 2.0), (3.0, 0.0), (-1.0, -4.0), (6.0, -6.0)]
)
def test_full_contact_width_is_pad_diameter(pad: str, k1: float, k2: float) -> None:
    # With d above the highest point of the part over the pad, the pressure fills the disk.
    sander = PADS[pad]
    R = sander.pad_radius
    heading = 0.9
    touching = 0.5 * max(k1, 0.0) * R * R  # offset at which the last point of the pad presses
    force = 1.5 * gridcheck.pad_force(touching, k1, k2, sander=sander) + 1.0
    law = depth_for_force(force, 0.1, k1, k2, heading, sander=sander, preston=PRESTON)
    grid = gridcheck.removal_for_force(force, 0.1, k1, k2, heading, sander=sander, preston=KP)
    assert grid.offset > 0.5 * max(k1, 0.0) * R * R  # really fully in contact
    assert grid.width == pytest.approx(2 * R, rel=1e-12)
    assert law.width == pytest.approx(2 * R, rel=1e-9)
    assert law.compression == pytest.approx(grid.compression, rel=RTOL)


def test_gridcheck_flat_force_is_pressure_times_area() -> None:
    # Self-check of the integrator: uniform pressure K d over the disk, by polar and by lines.
    sander = PADS["R44"]
    R, K, d = sander.pad_radius, sander.pad_modulus / sander.pad_thickness, 3e-4
    exact = K * d * math.pi * R**2
    assert gridcheck.pad_force(d, 0.0, 0.0, sander=sander) == pytest.approx(exact, rel=1e-14)
    grid = gridcheck.removal_for_offset(d, 0.1, 0.0, 0.0, 1.0, sander=sander, preston=KP)
    assert grid.profile_force == pytest.approx(exact, rel=1e-13)


@pytest.mark.parametrize(("k1", "k2"), [(10.0, 3.0), (20.0, 20.0), (5.0, 0.5)])
def test_gridcheck_ellipse_width_at_axis_headings(k1: float, k2: float) -> None:
    # Self-check: a contact ellipse inside the pad is 2 sqrt(2 d / k) wide across each axis.
    sander, d = PADS["R28.5"], 1e-4
    for heading, k in ((0.0, k1), (math.pi / 2, k2)):
        grid = gridcheck.removal_for_offset(d, 0.1, k1, k2, heading, sander=sander, preston=KP)
        assert grid.width == pytest.approx(2 * math.sqrt(2 * d / k), rel=1e-12)


def test_gridcheck_two_paths_and_scipy_quad_agree() -> None:
    # Self-check: the force integrated over the pad in polar coordinates, the same force as the
    # integral of the travel-line profile, and that profile integral by scipy's adaptive quad
    # must all agree, for every shape class and random offsets.
    rng = np.random.default_rng(7)
    sander = PADS["R28.5"]
    R = sander.pad_radius
    for _ in range(15):
        k1, k2 = sorted(rng.uniform(-20.0, 20.0, 2), reverse=True)
        heading = rng.uniform(0.0, 2.0 * math.pi)
        q_low, q_high = min(0.0, k2) * R * R / 2, max(0.0, k1) * R * R / 2
        d = rng.uniform(q_low, q_high + 0.2 * (q_high - q_low))
        grid = gridcheck.removal_for_offset(d, 0.1, k1, k2, heading, sander=sander, preston=KP)
        quad, quad_error = gridcheck.profile_force_quad(d, heading, k1, k2, sander=sander)
        where = f"k1={k1!r} k2={k2!r} heading={heading!r} d={d!r}"
        assert grid.profile_force == pytest.approx(grid.force, rel=1e-11, abs=1e-12), where
        assert quad == pytest.approx(grid.profile_force, rel=1e-10, abs=1e-12), where
        assert quad_error <= 1e-10 * max(quad, 1e-12), where
