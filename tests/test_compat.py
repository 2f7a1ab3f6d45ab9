"""The Appendix E interface returns the thesis's case numbers over the exact law."""

from __future__ import annotations

import math

import pytest

from teleosand.compat import OrbitalDepthControl
from teleosand.errors import InvalidParameterError
from teleosand.removal import Sander, force_for_depth

STIFFNESS = 672e3 / 0.009


def controller(**kwargs: float) -> OrbitalDepthControl:
    base = {"R": 0.0285, "E": 0.0047, "stiffness": STIFFNESS, "omega_m": 350.0}
    return OrbitalDepthControl(**{**base, **kwargs})


@pytest.mark.parametrize(
    ("k1", "k2", "hbar", "vl", "code"),
    [
        (0.0, 0.0, 10e-6, 0.1, 0),  # flat
        (2.0, 1.33, 10e-6, 0.05, 1),  # unconstrained
        (0.885, 0.59, 13e-6, 0.3, 2),  # fully constrained
        (1.328, 0.855, 12e-6, 0.12, 3),  # partially constrained
    ],
)
def test_case_numbers_and_forces(k1: float, k2: float, hbar: float, vl: float, code: int) -> None:
    force, case = controller(k1=k1, k2=k2, hbar=hbar).calculate(vl=vl)
    assert case == code
    pad = Sander(0.0285, 0.0047, 350.0, STIFFNESS, 1.0)
    expected = force_for_depth(hbar, vl, k1, k2, math.pi / 2, sander=pad, preston=1.362e-9)
    assert force == pytest.approx(float(expected.force), rel=1e-14)


def test_attributes_persist_between_calls_and_negative_speed_is_folded() -> None:
    odc = controller(k1=2.0, k2=1.33, hbar=10e-6)
    f1, _ = odc.calculate(vl=-0.1)
    assert odc.vl == 0.1
    f2, _ = odc.calculate()
    assert f1 == f2


def test_thesis_defaults_and_cylinders() -> None:
    odc = OrbitalDepthControl(stiffness=STIFFNESS, omega_m=350.0, hbar=10e-6, vl=0.1)
    assert (odc.R, odc.E, odc.kp, odc.phi) == (0.0445, 0.0048, 1.362e-9, math.pi / 2)
    force, case = odc.calculate(k1=3.0, k2=0.0)  # the thesis's code raises here
    assert force > 0
    assert case == 3


def test_thesis_width_option_changes_only_the_partial_case() -> None:
    state = {"k1": 5.0, "k2": 0.5, "hbar": 6e-6, "phi": 0.7}
    exact = controller(**state).calculate(vl=0.1)
    thesis = controller(**state)
    thesis.width = "thesis"
    assert exact[1] == thesis.calculate(vl=0.1)[1] == 3
    # the thesis's width is too wide at 0.7 rad, so it asks for more force than needed
    assert thesis.calculate(vl=0.1)[0] > exact[0] * 1.03
    thesis.phi = math.pi / 2
    assert thesis.calculate(vl=0.1)[0] == pytest.approx(
        controller(**{**state, "phi": math.pi / 2}).calculate(vl=0.1)[0], rel=1e-12
    )


def test_unknown_attribute_and_bad_values_raise() -> None:
    with pytest.raises(InvalidParameterError, match="v1"):
        controller(v1=0.1)  # the misprint of the thesis's listing
    with pytest.raises(InvalidParameterError, match="stiffness"):
        controller(stiffness=0.0, k1=1.0, k2=0.5, hbar=1e-5).calculate(vl=0.1)
    with pytest.raises(InvalidParameterError, match="k1"):
        controller(k1=0.5, k2=1.0, hbar=1e-5).calculate(vl=0.1)
