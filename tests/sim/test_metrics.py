"""Metrics: the Table 4.1 reading, eq. 4.1 as printed, min-max, regions and area versions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.errors import FieldError
from teleosand.parts import ConstantCurvaturePart
from teleosand.removal import Sander
from teleosand.sim import DepthControl, SimulationResult, Sinusoid, simulate
from teleosand.sim import metrics as m
from tests.sim.simhelpers import KP


def test_variation_of_a_known_profile() -> None:
    h = np.array([2.0, 1.0, 2.0, 1.0])  # normalised: 1, 0.5, 1, 0.5
    v = m.variation(h)
    assert v.rms == pytest.approx(math.sqrt(0.125))  # about the maximum
    assert v.rms_eq41 == pytest.approx(0.25)  # about the mean (eq. 4.1 as printed)
    assert v.minmax == pytest.approx(0.5)
    assert math.isnan(m.variation(np.zeros(3)).rms)


def test_a_flat_profile_has_no_variation() -> None:
    v = m.variation(np.full(7, 3e-6))
    assert (v.rms, v.rms_eq41, v.minmax) == (0.0, 0.0, 0.0)


def test_trapezoidal_weights_integrate_exactly_linear_profiles() -> None:
    x = np.linspace(-0.1, 0.1, 11)
    w = m.trapezoid_weights(x)
    assert w.sum() == pytest.approx(0.2)
    assert np.dot(w, 3.0 * x + 1.0) == pytest.approx(0.2)
    assert m.trapezoid_weights(np.array([0.0])).tolist() == [1.0]


@pytest.fixture(scope="module")
def result() -> SimulationResult:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    return simulate(
        ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33),
        Sinusoid(0.085, 4.0, 1, 200.0),
        DepthControl(10e-6),
        sander=pad,
        preston=KP,
        grid=0.5e-3,
    )


def test_named_regions_shrink_the_span_by_the_pad(result: SimulationResult) -> None:
    span = m.region(result, "span")
    assert (span.x_min, span.x_max) == pytest.approx((-0.085, 0.085))
    r = m.region(result, "span-less-radius")
    assert (r.x_min, r.x_max) == pytest.approx((-0.085 + 0.0285, 0.085 - 0.0285))
    d = m.region(result, "span-less-diameter")
    assert d.x_max == pytest.approx(0.085 - 0.057)
    assert span.y_max == pytest.approx(0.0285 / 2)  # half a pad radius either side
    with pytest.raises(FieldError, match=r"metrics\.region"):
        m.region(result, "middle")


def test_region_metrics_select_the_right_points(result: SimulationResult) -> None:
    where = m.region(result, "span-less-radius")
    inside = (result.x >= where.x_min - 1e-12) & (result.x <= where.x_max + 1e-12)
    expected = m.variation(result.centreline[inside], m.trapezoid_weights(result.x[inside]))
    assert m.centreline_variation(result, where) == expected
    # Depth control evens the removal where the pad passes whole (thesis Fig. 4.15).
    assert m.centreline_variation(result, where).rms < 0.01
    assert m.centreline_variation(result, m.region(result, "span")).rms > 0.05
    # The mean depth across the part matches two passes of 10 um (Fig. 4.10).
    assert m.mean_depth_error(result, where, 20e-6) < 0.02  # the 0.5 mm grid blurs the width


def test_area_variation_over_the_region(result: SimulationResult) -> None:
    where = m.region(result, "span-less-radius", band=0.0)
    # A band of zero height is the centreline alone.
    assert m.area_variation(result, where) == m.centreline_variation(result, where)
    wide = m.area_variation(result, m.region(result, "span-less-radius"))
    assert wide.rms > m.centreline_variation(result, where).rms  # the track is not flat across


def test_spread_is_in_the_profiles_units_and_the_normalised_variation_is_its_share() -> None:
    rng = np.random.default_rng(2)
    x = np.sort(rng.uniform(-0.1, 0.1, 40))
    h = 1e-6 * (2.0 + np.sin(40.0 * x))
    w = m.trapezoid_weights(x)
    s = m.spread(h, w)
    assert s.mean == pytest.approx(float(np.dot(w, h) / w.sum()), rel=1e-15)
    assert s.rms == pytest.approx(math.sqrt(np.dot(w, (h - s.mean) ** 2) / w.sum()), rel=1e-15)
    assert s.minmax == float(h.max() - h.min())
    v = m.variation(h, w)  # the same numbers, normalised to the maximum depth
    assert v.rms_eq41 == pytest.approx(s.rms / h.max(), rel=1e-12)
    assert v.minmax == pytest.approx(s.minmax / h.max(), rel=1e-12)
    assert m.spread(np.zeros(5)) == m.Spread(0.0, 0.0, 0.0)  # no removal: no spread
    empty = m.spread(np.zeros(0))
    assert all(math.isnan(q) for q in (empty.mean, empty.rms, empty.minmax))


def test_columns_within_keeps_the_grid_points_on_the_ends() -> None:
    x = -0.1 + 1e-3 * np.arange(201)  # 1e-3 steps: x == 0.05 only to rounding
    inside = m.columns_within(x, -0.05, 0.05, 1e-3)
    assert inside.sum() == 101
    assert x[inside][0] == pytest.approx(-0.05)
    assert x[inside][-1] == pytest.approx(0.05)
