"""Parts: principal curvatures and directions at any point."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.errors import InvalidParameterError
from teleosand.parts import ConstantCurvaturePart, FlatPart, VariableCurvaturePart


def test_flat_part_has_zero_curvature_everywhere() -> None:
    c = FlatPart(0.3, 0.09).curvature(np.linspace(-0.1, 0.1, 5), 0.01)
    assert c.k1.shape == (5,)
    assert np.all(c.k1 == 0.0)
    assert np.all(c.k2 == 0.0)


def test_constant_part_names_k1_along_the_more_curved_axis() -> None:
    # Thesis sec. 4.2: 2 1/m "in the x axis", 1.33 "in the y axis": k1 along x.
    c = ConstantCurvaturePart(0.25, 0.06, kx=2.0, ky=1.33).curvature(0.01, -0.02)
    assert (float(c.k1), float(c.k2)) == (2.0, 1.33)
    assert c.k2_direction.tolist() == [0.0, 1.0]
    assert c.k1_direction.tolist() == [-1.0, 0.0]


def test_constant_part_with_flatter_x_axis_swaps_directions() -> None:
    c = ConstantCurvaturePart(0.25, 0.06, kx=0.5, ky=1.5).curvature(0.0, 0.0)
    assert (float(c.k1), float(c.k2)) == (1.5, 0.5)
    assert c.k2_direction.tolist() == [1.0, 0.0]


def test_turned_axes_give_unit_principal_directions() -> None:
    c = ConstantCurvaturePart(0.25, 0.06, 1.328, 0.855, math.radians(30)).curvature(0.0, 0.0)
    d2, d1 = c.k2_direction, c.k1_direction
    assert np.linalg.norm(d2) == pytest.approx(1.0)
    assert float(np.dot(d1, d2)) == pytest.approx(0.0, abs=1e-15)
    # kx lies at 30 deg and is the larger: the k2 axis is at 120 deg.
    assert math.degrees(math.atan2(d2[1], d2[0])) == pytest.approx(120.0)


def test_variable_part_blends_smoothly_from_left_to_right() -> None:
    part = VariableCurvaturePart(0.25, 0.06)
    x = np.linspace(-0.125, 0.125, 201)
    c = part.curvature(x, 0.0)
    assert c.k1[0] == pytest.approx(0.885)
    assert c.k2[-1] == pytest.approx(1.33)
    assert np.all(np.diff(c.k1) > 0.0)  # lower curvature on the left (Fig. 6.1)
    assert np.all(c.k1 >= c.k2)
    # Flat at both ends: the raised cosine has zero slope there.
    assert c.k1[1] - c.k1[0] < 1e-2 * (c.k1[101] - c.k1[100])
    # Independent of y.
    np.testing.assert_array_equal(part.curvature(x, 0.02).k1, c.k1)


def test_variable_part_with_equal_ends_is_constant() -> None:
    assert VariableCurvaturePart(0.2, 0.05, 1.0, 0.5, 1.0, 0.5).constant_curvature
    assert not VariableCurvaturePart(0.2, 0.05).constant_curvature


def test_contains_checks_the_whole_pad() -> None:
    part = FlatPart(0.3, 0.09)
    assert part.contains(0.106, 0.0, margin=0.044)
    assert not part.contains(0.107, 0.0, margin=0.044)
    assert not part.contains(0.0, 0.002, margin=0.044)


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: FlatPart(-0.3, 0.09), "part.length"),
        (lambda: FlatPart(0.3, math.nan), "part.width"),
        (lambda: ConstantCurvaturePart(0.25, 0.06, math.inf, 1.0), "part.kx"),
        (lambda: VariableCurvaturePart(0.25, 0.06, ky_right=math.nan), "part.ky_right"),
    ],
)
def test_bad_part_parameters_name_the_field(make: object, name: str) -> None:
    with pytest.raises(InvalidParameterError) as info:
        make()  # type: ignore[operator]
    assert info.value.name == name
