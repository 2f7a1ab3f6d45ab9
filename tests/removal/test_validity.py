"""The bound of the linear-elastic pad model: a compression beyond it is refused or flagged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.errors import InvalidParameterError, ModelValidityError, ParameterOutOfRangeError
from teleosand.removal import (
    Sander,
    depth_for_force,
    force_for_depth,
    max_force_within_model,
)
from tests.removal import gridcheck

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)  # thesis-curved preset
KP = 1.362e-9

#: Flat, unconstrained, cylinder, saddle, concave (fully constrained at the bound).
SURFACES = [(0.0, 0.0), (2.0, 1.33), (5.0, 0.0), (5.392, -0.654), (-1.0, -3.0), (20.0, 15.0)]


def test_the_default_bound_is_half_the_pad_thickness() -> None:
    assert PAD.max_compression_fraction == 0.5
    assert PAD.max_compression == pytest.approx(4.5e-3, rel=1e-15)
    assert Sander(0.0285, 0.0047, 350.0, 672e3, 0.009, 0.8).max_compression == pytest.approx(7.2e-3)


@pytest.mark.parametrize("fraction", [0.0, -0.1, 1.5, math.nan, math.inf])
def test_the_fraction_must_be_a_share_of_the_thickness(fraction: float) -> None:
    with pytest.raises(InvalidParameterError, match="max_compression_fraction"):
        Sander(0.0285, 0.0047, 350.0, 672e3, 0.009, fraction)


def test_a_fraction_above_one_is_out_of_range() -> None:
    with pytest.raises(ParameterOutOfRangeError, match="<= 1"):
        Sander(0.0285, 0.0047, 350.0, 672e3, 0.009, 1.01)


@pytest.mark.parametrize("depth", [10.0, 10e-3])
def test_a_depth_beyond_the_bound_is_refused_naming_the_limit(depth: float) -> None:
    with pytest.raises(ModelValidityError) as info:
        force_for_depth(depth, 0.1, 2.0, 1.33, sander=PAD, preston=KP)
    err = info.value
    assert err.name == "depth"
    assert err.limit == PAD.max_compression
    assert err.compression > PAD.max_compression
    assert "4.5 mm" in str(err)
    assert isinstance(err, InvalidParameterError)  # exit code 2 at the command line


def test_a_huge_force_is_refused_by_the_forward_law() -> None:
    with pytest.raises(ModelValidityError, match=r"4\.5 mm") as info:
        depth_for_force(1e6, 0.1, 2.0, 1.33, sander=PAD, preston=KP)
    assert info.value.name == "force"


def test_arrays_name_the_first_element_beyond_the_bound() -> None:
    forces = np.array([[10.0, 20.0], [1e4, 1e5]])
    with pytest.raises(ModelValidityError) as info:
        depth_for_force(forces, 0.1, 2.0, 1.33, sander=PAD, preston=KP)
    assert info.value.name == "force[1, 0]"
    assert info.value.value == "10000 N"  # the input as given, with its unit


def test_flag_mode_marks_each_element_and_keeps_the_numbers() -> None:
    forces = np.array([10.0, 1e4, 50.0, 1e5])
    r = depth_for_force(forces, 0.1, 2.0, 1.33, sander=PAD, preston=KP, beyond_model="flag")
    assert r.within_model.tolist() == [True, False, True, False]  # type: ignore[union-attr]
    assert np.array_equal(r.within_model, np.asarray(r.compression) <= PAD.max_compression)
    inside = depth_for_force(forces[[0, 2]], 0.1, 2.0, 1.33, sander=PAD, preston=KP)
    assert np.array_equal(np.asarray(r.depth)[[0, 2]], inside.depth)
    back = force_for_depth(r.depth, 0.1, 2.0, 1.33, sander=PAD, preston=KP, beyond_model="flag")
    assert np.array_equal(back.within_model, r.within_model)
    one = force_for_depth(10.0, 0.1, 2.0, 1.33, sander=PAD, preston=KP, beyond_model="flag")
    assert one.within_model is False
    assert one.compression == pytest.approx(133.526, rel=1e-5)  # m, on a 9 mm pad
    ok = force_for_depth(10e-6, 0.1, 2.0, 1.33, sander=PAD, preston=KP)
    assert ok.within_model is True


def test_beyond_model_must_be_raise_or_flag() -> None:
    with pytest.raises(InvalidParameterError, match="beyond_model"):
        force_for_depth(1e-6, 0.1, 2.0, 1.33, sander=PAD, preston=KP, beyond_model="ignore")  # type: ignore[arg-type]


def _lowest_point(k1: float, k2: float, R: float) -> float:
    """Lowest point of the part under the pad, by brute force over the disk (not the kernels)."""
    r, theta = np.meshgrid(np.linspace(0.0, R, 401), np.linspace(0.0, 2.0 * math.pi, 2001))
    x, y = r * np.cos(theta), r * np.sin(theta)
    return float(np.min((k2 * x * x + k1 * y * y) / 2.0))


@pytest.mark.parametrize(("k1", "k2"), SURFACES)
def test_the_largest_force_compresses_the_pad_exactly_to_the_bound(k1: float, k2: float) -> None:
    f_max = max_force_within_model(k1, k2, PAD)
    # Independent: the offset for that force by quadrature of the pressure, less the lowest
    # point of the part under the pad, is the largest compression.
    d = gridcheck.offset_for_force(f_max, k1, k2, sander=PAD)
    compression = d - _lowest_point(k1, k2, PAD.pad_radius)
    assert compression == pytest.approx(PAD.max_compression, rel=1e-6)
    # The law accepts the boundary force and refuses a little more.
    r = depth_for_force(f_max * (1.0 - 1e-9), 0.1, k1, k2, 0.7, sander=PAD, preston=KP)
    assert r.within_model is True
    with pytest.raises(ModelValidityError):
        depth_for_force(f_max * (1.0 + 1e-6), 0.1, k1, k2, 0.7, sander=PAD, preston=KP)


def test_the_flat_bound_is_pressure_times_area() -> None:
    want = PAD.stiffness * PAD.max_compression * math.pi * PAD.pad_radius**2
    assert max_force_within_model(0.0, 0.0, PAD) == pytest.approx(want, rel=1e-13)
