"""Built-in presets carry the thesis's numbers (ch. 4, App. A); preset files read back."""

from __future__ import annotations

import json
import tomllib
from dataclasses import replace
from pathlib import Path

import pytest

from teleosand.cli import main
from teleosand.errors import FieldError, InvalidParameterError
from teleosand.files.presets import Preset, load_preset, preset_names, write_preset
from teleosand.files.scenario import Scenario, load_scenario, parse_scenario
from teleosand.removal import OrbitalMotion, Preston, RoundPad, Tool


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


# --- preset files ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", preset_names())
def test_every_builtin_preset_reads_back_from_its_file(tmp_path: Path, name: str) -> None:
    """A preset written to a file reads back as the same tool and coefficient, for every kind
    and shape of tool the built-in presets have."""
    p = load_preset(name)
    write_preset(tmp_path / "copy.toml", p, "a copy\nof a built-in preset")
    back = load_preset(tmp_path / "copy.toml")
    assert back.tool == p.tool
    assert back.preston == p.preston
    assert back.description == p.description
    assert back.name == "copy"


def test_a_rotated_pad_and_a_spinning_pad_read_back(tmp_path: Path) -> None:
    palm = load_preset("palm-quarter-sheet").tool
    rotated = replace(palm, shape=replace(palm.shape, angle=0.5))
    spinning = Tool(RoundPad(0.0285), OrbitalMotion(0.0047, 350.0, pad_speed=20.0), 6.5e5, 0.009,
                    0.4)  # fmt: skip
    for tool in (rotated, spinning):
        write_preset(tmp_path / "t.toml", Preset("t", 'with "quotes"\nand a newline', tool,
                                                 Preston(1e-9)))  # fmt: skip
        back = load_preset(str(tmp_path / "t.toml"))
        assert back.tool == tool
        assert back.description == 'with "quotes"\nand a newline'


def test_a_preset_file_may_give_the_sander_fields(tmp_path: Path) -> None:
    (tmp_path / "pad.toml").write_text(
        'description = "the 57 mm pad, softer"\npad_radius = 0.0285\neccentricity = 0.0047\n'
        "orbital_speed = 350.0\npad_modulus = 5e5\npad_thickness = 0.009\npreston = 1.4e-9\n",
        encoding="utf-8",
    )
    p = load_preset("pad.toml", base=tmp_path)
    assert p.sander.stiffness == pytest.approx(5e5 / 0.009, rel=1e-15)
    assert p.preston.coefficient == 1.4e-9


@pytest.mark.parametrize(
    ("text", "field", "fragment"),
    [
        ("preston = 1e-9\n", "tool", "[tool] table"),
        ('preston = "1e-9"\n[tool]\n', "preston", "finite number"),
        ("preston = -1e-9\n", "preston", "> 0"),
        ("preston = 1e-9\npad_radius = 0.03\n", "eccentricity", "missing"),
        ("preston = 1e-9\nprestn = 2\npad_radius = 0.03\neccentricity = 0.0047\n"
         "orbital_speed = 350.0\npad_modulus = 5e5\npad_thickness = 0.009\n", "prestn",
         "did you mean 'preston'"),
        ('preston = 1e-9\n[tool]\nshape = "round"\ndiameter = "57mm"\nkind = "orbital"\n'
         'eccentricity = "4.7mm"\norbital_speed = "350rad/s"\npad_modulus = "672kPa"\n',
         "tool.pad_thickness", "missing"),
        ("preston = [1\n", "preset", "valid TOML"),
    ],
)  # fmt: skip
def test_bad_preset_files_name_the_field_and_the_file(
    tmp_path: Path, text: str, field: str, fragment: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(FieldError) as info:
        load_preset(path)
    assert info.value.name == field
    assert fragment in str(info.value)
    assert str(path) in str(info.value)


def test_a_missing_preset_file_is_a_field_error(tmp_path: Path) -> None:
    with pytest.raises(FieldError, match="readable file"):
        load_preset(str(tmp_path / "gone.toml"))
    with pytest.raises(InvalidParameterError, match="preset file"):
        load_preset("thesis-curvd")


def test_a_scenario_names_a_preset_file_beside_it(tmp_path: Path) -> None:
    """``preset = "fitted.toml"`` is read relative to the scenario; its coefficient and tool
    run: the depth scales with the coefficient exactly (Preston's law is linear in it)."""
    fitted = Preset("fitted", "", load_preset("thesis-flat").tool, Preston(2 * 1.362e-9))
    write_preset(tmp_path / "presets" / "fitted.toml", fitted)
    text = _SCENARIO.replace('preset = "thesis-flat"', 'preset = "presets/fitted.toml"')
    (tmp_path / "s.toml").write_text(text, encoding="utf-8")
    s = load_scenario(tmp_path / "s.toml")
    assert s.preset.name == "fitted"
    builtin = load_scenario_text(_SCENARIO)
    ratio = (
        s.run(centreline_only=True).centreline.max()
        / builtin.run(centreline_only=True).centreline.max()
    )
    assert ratio == pytest.approx(2.0, rel=1e-12)


def test_a_scenario_names_a_bad_preset_file(tmp_path: Path) -> None:
    (tmp_path / "p.toml").write_text("preston = 0\n", encoding="utf-8")
    text = _SCENARIO.replace('preset = "thesis-flat"', 'preset = "p.toml"')
    (tmp_path / "s.toml").write_text(text, encoding="utf-8")
    with pytest.raises(FieldError) as info:
        load_scenario(tmp_path / "s.toml")
    assert info.value.name == "preston"
    assert "s.toml: preset:" in str(info.value)
    assert "p.toml" in str(info.value)
    text = _SCENARIO.replace('preset = "thesis-flat"', 'preset = "thesis-flatt"')
    (tmp_path / "s.toml").write_text(text, encoding="utf-8")
    with pytest.raises(FieldError, match=r"or a preset file .*did you mean .thesis-flat.\?"):
        load_scenario(tmp_path / "s.toml")


def test_the_cli_preset_option_takes_a_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``teleosand depth --preset FILE``: twice the coefficient, twice the depth."""
    doubled = load_preset("thesis-curved")
    doubled = Preset("d", "", doubled.tool, Preston(2 * doubled.preston.coefficient))
    write_preset(tmp_path / "d.toml", doubled)
    depths = []
    for preset in ("thesis-curved", str(tmp_path / "d.toml")):
        args = ["depth", "--force", "18.5N", "--speed", "0.1m/s", "--k1", "2/m", "--k2",
                "1.33/m", "--preset", preset, "--json"]  # fmt: skip
        assert main(args) == 0
        depths.append(json.loads(capsys.readouterr().out)["depth_m"])
    assert depths[1] == pytest.approx(2 * depths[0], rel=1e-12)
    assert main(["depth", "--force", "18.5N", "--speed", "0.1m/s", "--preset", "nope"]) == 2


_SCENARIO = """
name = "flat"
preset = "thesis-flat"
grid = "1mm"

[part]
kind = "flat"
length = "300mm"
width = "90mm"

[trajectory]
kind = "sinusoid"
amplitude = "104mm"
period = "4s"
sample_rate = "200Hz"

[strategy]
kind = "constant-force"
force = "40N"
"""


def load_scenario_text(text: str) -> Scenario:
    return parse_scenario(tomllib.loads(text))
