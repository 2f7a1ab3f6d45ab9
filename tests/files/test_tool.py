"""The ``[tool]`` table and the tool presets: every key checked, errors that name the field."""

from __future__ import annotations

import math

import pytest

from teleosand.errors import FieldError, InvalidParameterError
from teleosand.files.presets import load_preset, preset_names, round_orbital_preset_names
from teleosand.files.reader import Fields
from teleosand.files.tool import describe_tool, read_tool
from teleosand.removal import (
    BeltMotion,
    OrbitalMotion,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Sander,
    Tool,
)

PAD = {"pad_modulus": "672kPa", "pad_thickness": "9mm"}


def _read(**table: object) -> Tool:
    return read_tool(Fields({**PAD, **table}, source="s.toml", path="tool"))


def test_each_shape_and_kind_reads_in_si() -> None:
    palm = _read(shape="rectangle", length="114mm", width="102mm", angle="90deg",
                 kind="orbital", eccentricity="0.8mm", orbital_speed="14000rpm")  # fmt: skip
    assert palm.shape == RectangularPad(0.114, 0.102, math.pi / 2)
    assert palm.kind == OrbitalMotion(0.0008, 14000 * 2 * math.pi / 60)
    assert (palm.pad_modulus, palm.pad_thickness) == (672e3, 0.009)
    disk = _read(shape="round", diameter="125mm", kind="rotary", spindle_speed="2000rpm")
    assert disk.shape == RoundPad(0.0625)
    assert isinstance(disk.kind, RotaryMotion)
    belt = _read(shape="square", side="100mm", kind="belt", belt_speed="-3m/s")
    assert belt.shape == RectangularPad(0.1, 0.1)
    assert belt.kind == BeltMotion(-3.0)
    ros = _read(
        shape="round",
        diameter="57mm",
        kind="orbital",
        eccentricity="4.7mm",
        orbital_speed="350rad/s",
        pad_speed="12.4rad/s",
        max_compression_fraction=0.4,
    )
    assert ros.kind == OrbitalMotion(0.0047, 350.0, 12.4)
    assert ros.max_compression_fraction == 0.4


@pytest.mark.parametrize(
    ("table", "field", "allowed"),
    [
        ({"shape": "oval"}, "tool.shape", "one of 'round', 'rectangle', 'square'"),
        ({"shape": "round", "diameter": 125}, "tool.diameter", "unit is missing"),
        (
            {
                "shape": "round",
                "diameter": "125mm",
                "side": "1mm",
                "kind": "rotary",
                "spindle_speed": "1rad/s",
            },
            "tool.side",
            "known: diameter",
        ),
        (
            {"shape": "round", "diameter": "125mm", "kind": "belt", "belt_speed": "5m/s"},
            "tool.kind",
            "rectangular platen",
        ),
        (
            {"shape": "square", "side": "0.1m", "kind": "belt", "belt_speed": "0m/s"},
            "tool.belt_speed",
            "non-zero",
        ),
        (
            {
                "shape": "square",
                "side": "0.1m",
                "kind": "orbital",
                "eccentricity": "1mm",
                "orbital_speed": "1000rpm",
                "pad_speed": "5rad/s",
            },
            "tool.pad_speed",
            "does not turn",
        ),
        (
            {"shape": "square", "side": "-0.1m", "kind": "rotary", "spindle_speed": "1rad/s"},
            "tool.side",
            "> 0",
        ),
        (
            {
                "shape": "square",
                "side": "0.1m",
                "kind": "rotary",
                "spindle_speed": "1rad/s",
                "max_compression_fraction": 1.5,
            },
            "tool.max_compression_fraction",
            "<= 1",
        ),
    ],
)
def test_bad_tables_name_the_field(table: dict[str, object], field: str, allowed: str) -> None:
    with pytest.raises(FieldError) as err:
        _read(**table)
    message = str(err.value)
    assert message.startswith("s.toml: ")
    assert field in message
    assert allowed in message


def test_tool_presets_are_the_tools_they_describe() -> None:
    assert {"palm-quarter-sheet", "rotary-polisher-125", "belt-75"} <= set(preset_names())
    palm = load_preset("palm-quarter-sheet").tool
    assert isinstance(palm.shape, RectangularPad)
    assert isinstance(palm.kind, OrbitalMotion)
    assert 2 * palm.kind.eccentricity == pytest.approx(1.6e-3)
    disk = load_preset("rotary-polisher-125").tool
    assert disk.shape == RoundPad(0.0625)
    assert isinstance(disk.kind, RotaryMotion)
    belt = load_preset("belt-75").tool
    assert belt.kind == BeltMotion(5.0)
    assert belt.shape == RectangularPad(0.15, 0.075)
    assert describe_tool(belt) == "150 x 75 mm belt at 5 m/s"


def test_a_round_orbital_preset_is_its_sander_and_others_say_why_not() -> None:
    curved = load_preset("thesis-curved")
    assert curved.tool == Tool.from_sander(curved.sander)
    assert curved.sander == Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    assert round_orbital_preset_names() == ["thesis-curved", "thesis-flat"]
    with pytest.raises(InvalidParameterError, match=r"round orbital sander.s preset.*belt"):
        _ = load_preset("belt-75").sander
