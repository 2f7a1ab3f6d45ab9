"""Built-in presets carry the thesis's numbers (ch. 4, App. A)."""

from __future__ import annotations

import pytest

from teleosand.errors import InvalidParameterError
from teleosand.files.presets import load_preset, preset_names


def test_thesis_presets() -> None:
    assert set(preset_names()) >= {"thesis-flat", "thesis-curved"}
    flat, curved = load_preset("thesis-flat"), load_preset("thesis-curved")
    assert flat.sander.pad_radius == 0.044
    assert curved.sander.pad_radius == 0.0285
    assert (curved.sander.pad_modulus, curved.sander.pad_thickness) == (672e3, 0.009)
    for p in (flat, curved):
        assert p.sander.eccentricity == 0.0047
        assert p.sander.orbital_speed == 350.0
        assert p.preston.coefficient == 1.362e-9


def test_unknown_preset_lists_the_known_ones() -> None:
    with pytest.raises(InvalidParameterError, match="thesis-curved"):
        load_preset("nope")
