"""Bad input gets a specific ValueError naming the parameter and what is allowed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.errors import (
    CurvatureOrderError,
    InvalidParameterError,
    NonFiniteParameterError,
    ParameterOutOfRangeError,
)
from teleosand.removal import ContactCase, Preston, Sander, depth_for_force, force_for_depth

KP = 1.362e-9
GOOD = {"depth": 10e-6, "speed": 0.1, "k1": 2.0, "k2": 1.33, "heading": 0.5}


def call(**overrides: object) -> object:
    args = {**GOOD, **overrides}
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    return force_for_depth(
        args["depth"],
        args["speed"],
        args["k1"],
        args["k2"],
        args["heading"],
        sander=pad,
        preston=KP,
    )


@pytest.mark.parametrize("name", ["depth", "speed", "k1", "k2", "heading"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_inputs_are_named(name: str, bad: float) -> None:
    with pytest.raises(NonFiniteParameterError, match=rf"^{name} = .* must be a finite") as err:
        call(**{name: bad})
    assert err.value.name == name
    assert isinstance(err.value, ValueError)


@pytest.mark.parametrize("name", ["depth", "speed", "k1", "k2", "heading"])
def test_non_finite_in_arrays_are_named(name: str) -> None:
    with pytest.raises(NonFiniteParameterError, match=name):
        call(**{name: np.array([GOOD[name], math.nan])})


@pytest.mark.parametrize(("name", "unit"), [("depth", "m"), ("speed", "m/s")])
def test_negative_depth_and_speed(name: str, unit: str) -> None:
    with pytest.raises(ParameterOutOfRangeError, match=f">= 0 {unit}"):
        call(**{name: -1e-6})


def test_negative_force() -> None:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    with pytest.raises(ParameterOutOfRangeError, match=r"force = -1.0 .* >= 0 N"):
        depth_for_force(-1.0, 0.1, 2.0, 1.0, sander=pad, preston=KP)


def test_curvatures_in_the_wrong_order() -> None:
    with pytest.raises(CurvatureOrderError, match=r"k1 = 1.0 .* >= k2 = 2.0"):
        call(k1=1.0, k2=2.0)
    with pytest.raises(CurvatureOrderError):
        call(k1=np.array([2.0, 1.0]), k2=np.array([1.0, 2.0]))


@pytest.mark.parametrize(
    "field", ["pad_radius", "eccentricity", "orbital_speed", "pad_modulus", "pad_thickness"]
)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan])
def test_sander_rejects_non_positive(field: str, bad: float) -> None:
    values = {
        "pad_radius": 0.0285,
        "eccentricity": 0.0047,
        "orbital_speed": 350.0,
        "pad_modulus": 672e3,
        "pad_thickness": 0.009,
        field: bad,
    }
    with pytest.raises(InvalidParameterError, match=f"sander.{field}") as err:
        Sander(**values)
    assert "> 0" in err.value.allowed or "finite" in err.value.allowed


@pytest.mark.parametrize("bad", [0.0, -1e-9, math.inf])
def test_preston_rejects_non_positive(bad: float) -> None:
    with pytest.raises(InvalidParameterError, match=r"preston\.coefficient"):
        Preston(bad)


def test_unknown_width_model() -> None:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    with pytest.raises(InvalidParameterError, match="'exact' or 'thesis'"):
        force_for_depth(1e-5, 0.1, 1.0, 0.5, sander=pad, preston=KP, width="approx")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="k2 < 0"):
        force_for_depth(1e-5, 0.1, 1.0, -0.5, sander=pad, preston=KP, width="thesis")


@pytest.mark.parametrize(
    ("k1", "k2", "case"),
    [
        (0.0, 0.0, ContactCase.FLAT),
        (2.0, 1.33, ContactCase.UNCONSTRAINED),
        (5.0, 0.0, ContactCase.PARTIALLY_CONSTRAINED),
        (3.0, -2.0, ContactCase.PARTIALLY_CONSTRAINED),
    ],
)
def test_zero_speed_gives_zero_force_and_names_the_case(
    k1: float, k2: float, case: ContactCase
) -> None:
    r = call(speed=0.0, k1=k1, k2=k2)
    assert r.force == 0.0  # type: ignore[attr-defined]
    assert r.case is case  # type: ignore[attr-defined]
    arr = call(speed=np.array([0.0, 0.1]), k1=k1, k2=k2)
    assert arr.force[0] == 0.0
    assert arr.force[1] > 0.0


def test_stationary_sander_with_force_removes_without_bound() -> None:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    assert depth_for_force(10.0, 0.0, 2.0, 1.0, sander=pad, preston=KP).depth == math.inf
    assert depth_for_force(0.0, 0.0, 2.0, 1.0, sander=pad, preston=KP).depth == 0.0
