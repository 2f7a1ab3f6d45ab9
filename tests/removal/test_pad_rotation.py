"""The compiled law with the pad's free rotation, against independent integrations.

The compiled kernels write the orbit-averaged speed over the pad as a series in ``(r/R)^2``
and integrate each power in closed form along every polar angle. The references here share
neither: the speed comes from the complete elliptic integral (:func:`mean_circle_speed`), the
pressure-weighted speed is integrated by Gauss quadrature in the radius (:mod:`.polar`) or
by ``scipy.integrate.dblquad`` over the pad in Cartesian coordinates, and the law itself is
solved point by point in Python with scipy's root finders.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.removal import (
    BoundLaw,
    PadRotationSpeed,
    Sander,
    _kernels,
    depth_for_force,
    force_for_depth,
    mean_circle_speed,
    polar,
)

from .test_polar import cartesian_force

KP = 1.362e-9
PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
# Poiree et al.'s sander: 211 rpm pad, 5946 rpm orbit, E = 5 mm, R = 44 mm (sec. 3.3.1)
POIREE = Sander(0.044, 0.005, 5946 * math.pi / 30, 672e3, 0.009)
MODEL = PadRotationSpeed(211 * math.pi / 30)

SHAPES = {
    "flat": (0.0, 0.0),
    "convex": (2.0, 1.33),
    "convex-steep": (20.0, 0.4),
    "sphere": (4.0, 4.0),
    "cylinder": (5.0, 0.0),
    "saddle": (3.0, -2.0),
    "saddle-steep": (10.0, -10.0),
    "concave": (-1.0, -3.0),
    "concave-sphere": (-2.0, -2.0),
}


class PythonPadRotation(PadRotationSpeed):
    """The same model without its series: the law integrates it in Python, point by point."""

    def radial_weights(self, sander: Sander) -> None:
        return None


def offsets(k1: float, k2: float, R: float) -> np.ndarray:
    lo = min(0.0, k2) * R**2 / 2
    hi = max(0.0, k1) * R**2 / 2
    span = max(hi - lo, 1e-4)
    return lo + span * np.array([0.003, 0.1, 0.37, 0.5, 0.77, 0.999, 1.4])


def relative_speed(pad: Sander, model: PadRotationSpeed, r: np.ndarray) -> np.ndarray:
    return np.asarray(mean_circle_speed(pad.orbit_speed, model.pad_speed * r)) / pad.orbit_speed


@pytest.mark.parametrize("ratio", [0.0, 0.1, 0.31, 0.6, 0.8, 0.85])
def test_the_speed_series_is_the_elliptic_integral(ratio: float) -> None:
    """``ratio`` is the rim's speed from the pad's rotation over the orbit speed."""
    model = PadRotationSpeed(ratio * POIREE.orbit_speed / POIREE.pad_radius)
    radial = model.radial_weights(POIREE)
    assert radial is not None
    v0, weights = radial
    assert v0 == POIREE.orbit_speed
    u = np.linspace(0.0, 1.0, 2001)
    series = 1.0 + sum(w * u ** (n + 1) for n, w in enumerate(weights))
    exact = relative_speed(POIREE, model, POIREE.pad_radius * np.sqrt(u))
    np.testing.assert_allclose(series, exact, rtol=2e-14, atol=0.0)


def test_a_rim_nearly_as_fast_as_the_orbit_has_no_series_and_is_solved_in_python() -> None:
    model = PadRotationSpeed(0.95 * POIREE.orbit_speed / POIREE.pad_radius)
    assert model.radial_weights(POIREE) is None
    r = force_for_depth(10e-6, 0.1, 2.0, 1.33, sander=POIREE, preston=KP, speed_model=model)
    back = depth_for_force(r.force, 0.1, 2.0, 1.33, sander=POIREE, preston=KP, speed_model=model)
    assert float(back.depth) == pytest.approx(10e-6, rel=1e-10)


@pytest.mark.parametrize("shape", list(SHAPES))
def test_weighted_force_matches_radial_quadrature_of_the_elliptic_speed(shape: str) -> None:
    k1, k2 = SHAPES[shape]
    R, s = POIREE.pad_radius, POIREE.stiffness
    radial = MODEL.radial_weights(POIREE)
    assert radial is not None
    for d in offsets(k1, k2, R):
        got = _kernels.weighted_force(float(d), k1, k2, R, s, radial[1])
        reference = polar.weighted_integral(
            float(d), k1, k2, R, s, lambda r: relative_speed(POIREE, MODEL, r), nodes=96
        )
        force = polar.weighted_integral(float(d), k1, k2, R, s, nodes=96)
        assert got == pytest.approx(reference, rel=1e-10, abs=1e-12 * force + 1e-15), d
        assert got >= _kernels.force_and_area(float(d), k1, k2, R, s)[0]  # a faster rim


@pytest.mark.slow
@pytest.mark.parametrize("shape", ["convex", "cylinder", "saddle", "concave"])
def test_weighted_force_matches_a_cartesian_integration(shape: str) -> None:
    k1, k2 = SHAPES[shape]
    R, s = POIREE.pad_radius, POIREE.stiffness
    radial = MODEL.radial_weights(POIREE)
    assert radial is not None
    for d in offsets(k1, k2, R)[[1, 3, 5]]:
        reference = cartesian_force(
            float(d), k1, k2, POIREE, lambda r: float(relative_speed(POIREE, MODEL, np.array(r)))
        )
        got = _kernels.weighted_force(float(d), k1, k2, R, s, radial[1])
        # quadpack loses digits on the kink where the pressure reaches zero
        assert got == pytest.approx(reference, rel=1e-6), d


def _points(n: int, seed: int) -> list[tuple[float, float, float, float, float]]:
    """(depth, speed, k1, k2, heading) over every shape."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        kind = k % 5
        a = float(rng.uniform(0.5, 20.0))
        b = float(rng.uniform(0.05, 1.0))
        k1, k2 = [(0.0, 0.0), (a, a * b), (a, 0.0), (a, -b * 10), (-a * b, -a)][kind]
        out.append(
            (
                float(rng.uniform(1e-6, 15e-6)),
                float(rng.uniform(0.02, 0.3)),
                k1,
                k2,
                float(rng.uniform(0.0, 2 * math.pi)),
            )
        )
    return out


def test_the_compiled_law_matches_the_law_solved_in_python() -> None:
    """Same roots, counts and cases as the Python path; the depth each force removes, from a
    fine radial and angular quadrature of the elliptic speed, is the target. (The Python path
    itself integrates over the angle with 48 nodes, good to about 3e-7 near a saddle's
    asymptote, hence the looser comparison with it.)"""
    compiled = BoundLaw(POIREE, KP, speed_model=MODEL, beyond_model="flag")
    python = BoundLaw(
        POIREE, KP, speed_model=PythonPadRotation(MODEL.pad_speed), beyond_model="flag"
    )
    R, s = POIREE.pad_radius, POIREE.stiffness
    for depth, speed, k1, k2, heading in _points(60, 4):
        a = compiled.force_for_depth(depth, speed, k1, k2, heading)
        b = python.force_for_depth(depth, speed, k1, k2, heading)
        assert a.force == pytest.approx(float(b.force), rel=1e-6), (k1, k2, heading)
        assert a.solutions == int(b.solutions)
        assert a.case == int(b.case)
        d = _kernels.offset_for_force(a.force, k1, k2, R, s)
        weighted = polar.weighted_integral(
            d, k1, k2, R, s, lambda r: relative_speed(POIREE, MODEL, r), nodes=192
        )
        removed = KP * POIREE.orbit_speed * weighted / (a.width * speed)
        assert removed == pytest.approx(depth, rel=1e-10), (k1, k2, heading)
        c = compiled.depth_for_force(a.force, speed, k1, k2, heading)
        assert c.depth == pytest.approx(depth, rel=1e-10)
        assert c.depth == pytest.approx(
            float(python.depth_for_force(a.force, speed, k1, k2, heading).depth), rel=1e-6
        )


def test_one_point_and_an_array_give_the_same_results_bit_for_bit() -> None:
    law = BoundLaw(POIREE, KP, speed_model=MODEL, beyond_model="flag")
    points = _points(40, 9)
    many = law.force_for_depth(*(np.array(c) for c in zip(*points, strict=True)))
    for i, point in enumerate(points):
        one = law.force_for_depth(*point)
        assert one.force == many.force[i]
        assert one.width == many.width[i]
        assert one.solutions == many.solutions[i]


def test_the_pads_rotation_lowers_the_force_by_about_its_speed_gain() -> None:
    """On a flat part the whole pad touches: the force falls by the pad-averaged speed's
    gain over the orbit speed, 1.2 % for Poiree's sander (DESIGN.md)."""
    plain = force_for_depth(10e-6, 0.1, 0.0, 0.0, sander=POIREE, preston=KP)
    rotating = force_for_depth(10e-6, 0.1, 0.0, 0.0, sander=POIREE, preston=KP, speed_model=MODEL)
    gain = float(MODEL.mean_speed(POIREE, 0.1)) / POIREE.orbit_speed
    assert plain.force / rotating.force == pytest.approx(gain, rel=1e-12)
    assert 100 * (1 - 1 / gain) == pytest.approx(1.2, abs=0.05)
