"""Scenario files: loading, overrides, and clear errors that name the field."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from teleosand.errors import FieldError, InvalidParameterError
from teleosand.files.scenario import builtin_names, load_builtin, load_scenario
from teleosand.parts import ConstantCurvaturePart
from teleosand.sim import DepthControl, Recorded, Sinusoid, TrapezoidalMotion

GOOD = """\
name = "test"
preset = "thesis-curved"
grid = "1mm"

[part]
kind = "constant"
length = "250mm"
width = "60mm"
kx = "2/m"
ky = "1.33/m"

[trajectory]
kind = "sinusoid"
amplitude = "85mm"
period = "4s"
periods = 1
sample_rate = "100Hz"

[strategy]
kind = "depth"
depth = "10um"
"""


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scenario.toml"
    p.write_text(text, encoding="utf-8")
    return p


def _error(tmp_path: Path, text: str, *overrides: str) -> FieldError:
    with pytest.raises(FieldError) as info:
        load_scenario(_write(tmp_path, text), list(overrides))
    err = info.value
    assert isinstance(err, InvalidParameterError)
    assert "scenario.toml" in str(err)  # the file is named
    return err


def test_a_good_scenario_loads_in_si_units(tmp_path: Path) -> None:
    s = load_scenario(_write(tmp_path, GOOD))
    assert isinstance(s.part, ConstantCurvaturePart)
    assert (s.part.length, s.part.kx) == (0.25, 2.0)
    assert isinstance(s.trajectory, Sinusoid)
    assert s.trajectory.amplitude == pytest.approx(0.085)
    assert s.trajectory.sample_rate == 100.0
    assert isinstance(s.strategy, DepthControl)
    assert s.strategy.depth == pytest.approx(10e-6)
    assert s.grid == pytest.approx(1e-3)
    assert s.run().depth.max() > 0.0


def test_overrides_change_and_remove_fields(tmp_path: Path) -> None:
    s = load_scenario(
        _write(tmp_path, GOOD),
        ["strategy.width=thesis", "trajectory.periods=2", "part.axis_angle=45deg"],
    )
    assert isinstance(s.strategy, DepthControl)
    assert s.strategy.width == "thesis"
    assert isinstance(s.trajectory, Sinusoid)
    assert s.trajectory.periods == 2
    assert isinstance(s.part, ConstantCurvaturePart)
    assert s.part.axis_angle == pytest.approx(math.pi / 4)
    s = load_scenario(
        _write(tmp_path, GOOD),
        ["strategy.kind=constant-force", "strategy.depth=", "strategy.force=18.5N"],
    )
    assert s.strategy.label == "constant force 18.5 N"


def test_every_builtin_scenario_loads() -> None:
    names = builtin_names()
    assert len([n for n in names if n.startswith("table41-")]) == 8
    for name in names:
        s = load_builtin(name)
        assert s.name == name
    op = load_builtin("operator-unconstrained-depth")
    assert isinstance(op.trajectory, TrapezoidalMotion)
    assert op.trajectory.max_deceleration == math.inf
    assert op.actuation is not None
    assert op.actuation.command_delay == pytest.approx(0.25)


def test_recorded_trajectory_relative_to_the_file(tmp_path: Path) -> None:
    (tmp_path / "path.csv").write_text(
        "t,x,y\n" + "".join(f"{i * 0.01:.2f},{-50 + i},0\n" for i in range(101))
    )
    text = GOOD.split("[trajectory]")[0] + (
        '[trajectory]\nkind = "recorded"\nfile = "path.csv"\nlength_unit = "mm"\n\n'
        '[strategy]\nkind = "constant-force"\nforce = "10N"\n'
    )
    s = load_scenario(_write(tmp_path, text))
    assert isinstance(s.trajectory, Recorded)
    assert s.trajectory.x[-1] == pytest.approx(0.05)
    assert s.run().depth.max() > 0.0


@pytest.mark.parametrize(
    ("old", "new", "field", "fragment"),
    [
        ('grid = "1mm"', 'grid = "1mm"\ngird = "1mm"', "gird", "unknown key"),
        ('kx = "2/m"', 'kx = "2/m"\nradius = "1m"', "part.radius", "unknown key in [part]"),
        ('length = "250mm"', 'length = "250"', "part.length", "unit is missing"),
        ('length = "250mm"', "length = 250", "part.length", "unit is missing"),
        ('length = "250mm"', 'length = "250s"', "part.length", "mm"),
        ('length = "250mm"', 'length = "-250mm"', "part.length", "> 0"),
        ('depth = "10um"', 'depth = "10N"', "strategy.depth", "a length"),
        ('amplitude = "85mm"', 'amplitdue = "85mm"', "trajectory.amplitude", "misspelling"),
        ('amplitude = "85mm"', "amplitude = nan", "trajectory.amplitude", "unit is missing"),
        ('amplitude = "85mm"', 'amplitude = "nan mm"', "trajectory.amplitude", "a length"),
        ('amplitude = "85mm"', 'amplitude = "1e999mm"', "trajectory.amplitude", "finite"),
        ('amplitude = "85mm"', 'amplitude = "120mm"', "trajectory", "keeps the 57 mm pad"),
        ("periods = 1", "periods = 1.5", "trajectory.periods", "whole number"),
        ('kind = "constant"', 'kind = "sphere"', "part.kind", "'flat', 'constant'"),
        ('kind = "depth"', 'kind = "depth"\nwidth = "approx"', "strategy.width", "'exact'"),
        ('preset = "thesis-curved"', 'preset = "nope"', "preset", "thesis-flat"),
        ('grid = "1mm"', 'grid = "1mm"\npad_speed = "20rad/s"', "pad_speed", "pad-rotation"),
        ("[strategy]", "[strategie]", "strategy", "missing"),
    ],
)
def test_bad_fields_are_named(
    tmp_path: Path, old: str, new: str, field: str, fragment: str
) -> None:
    assert old in GOOD
    err = _error(tmp_path, GOOD.replace(old, new, 1))
    assert err.name == field
    assert fragment in str(err)


def test_nan_in_a_recorded_trajectory_names_the_file_row_and_column(tmp_path: Path) -> None:
    (tmp_path / "path.csv").write_text("t,x,y\n0,0,0\n0.1,NaN,0\n0.2,0.002,0\n")
    text = GOOD.replace(
        GOOD[GOOD.index("[trajectory]") : GOOD.index("[strategy]")],
        '[trajectory]\nkind = "recorded"\nfile = "path.csv"\n\n',
    )
    err = _error(tmp_path, text)
    assert err.name == "trajectory.file"
    assert "path.csv:3 x = 'NaN'" in str(err)


def test_invalid_toml_and_bad_overrides(tmp_path: Path) -> None:
    err = _error(tmp_path, GOOD + "\n[part\n")
    assert err.name == "scenario"
    assert "valid TOML" in str(err)
    with pytest.raises(FieldError, match="KEY=VALUE"):
        load_scenario(_write(tmp_path, GOOD), ["nonsense"])
    with pytest.raises(FieldError) as info:
        load_scenario(tmp_path / "missing.toml")
    assert info.value.name == "scenario"


@pytest.mark.parametrize(
    ("content", "fragment"),
    [(b"t,x,y\n0,0,0\n0.1,\xe9,0\n", "not UTF-8"), (None, "No such file")],
)
def test_an_unreadable_recorded_trajectory_is_a_field_error(
    tmp_path: Path, content: bytes | None, fragment: str
) -> None:
    if content is not None:
        (tmp_path / "path.csv").write_bytes(content)
    text = GOOD.replace(
        GOOD[GOOD.index("[trajectory]") : GOOD.index("[strategy]")],
        '[trajectory]\nkind = "recorded"\nfile = "path.csv"\n\n',
    )
    err = _error(tmp_path, text)
    assert err.name == "trajectory.file"
    assert fragment in str(err)


def test_a_scenario_may_let_the_pad_over_the_ends(tmp_path: Path) -> None:
    # amplitude 106 mm on the 250 mm part: 8.5 mm of the 57 mm pad over the end (15 %)
    over = ["trajectory.amplitude=106mm"]
    err = _error(tmp_path, GOOD, *over)
    assert err.name == "trajectory"
    force = ["strategy.kind=constant-force", "strategy.depth=", "strategy.force=18.5N"]
    flat = ["part.kind=flat", "part.kx=", "part.ky="]
    s = load_scenario(_write(tmp_path, GOOD), [*over, *force, *flat, "part.max_overhang=0.3"])
    assert s.max_overhang == 0.3
    r = s.run()
    # over the end the same force presses on less of the pad: 15 % over, 9 % less area
    assert r.offset.max() > 1.08 * r.offset.min()
    assert _error(tmp_path, GOOD, "part.max_overhang=1.5").name == "part.max_overhang"


TOOL_GOOD = """\
name = "palm test"
preset = "palm-quarter-sheet"
grid = "2mm"

[part]
kind = "flat"
length = "400mm"
width = "150mm"

[trajectory]
kind = "sinusoid"
amplitude = "100mm"
period = "4s"
periods = 1
sample_rate = "50Hz"

[strategy]
kind = "depth"
depth = "5um"
"""

BELT_TABLE = """
[tool]
shape = "rectangle"
length = "150mm"
width = "75mm"
angle = "90deg"
kind = "belt"
belt_speed = "5m/s"
pad_modulus = "672kPa"
pad_thickness = "9mm"
"""


def test_a_scenario_names_a_tool_preset(tmp_path: Path) -> None:
    from teleosand.removal import OrbitalMotion, RectangularPad

    s = load_scenario(_write(tmp_path, TOOL_GOOD))
    assert isinstance(s.preset.tool.shape, RectangularPad)
    assert isinstance(s.preset.tool.kind, OrbitalMotion)
    assert s.tool_label.startswith("palm-quarter-sheet: orbital")
    r = s.run()
    assert r.info["tool"].endswith("114 x 102 mm pad at 0 deg")
    assert r.depth.max() > 0.0


def test_a_tool_table_replaces_the_presets_tool_and_keeps_its_coefficient(
    tmp_path: Path,
) -> None:
    from teleosand.removal import BeltMotion

    s = load_scenario(_write(tmp_path, TOOL_GOOD + BELT_TABLE))
    assert isinstance(s.preset.tool.kind, BeltMotion)
    assert s.preset.tool.shape.angle == pytest.approx(math.pi / 2)  # type: ignore[union-attr]
    assert s.preset.preston.coefficient == pytest.approx(1.362e-9)
    assert "with a [tool] table" in s.tool_label
    text = TOOL_GOOD.replace('preset = "palm-quarter-sheet"\n', "preston = 2e-9\n") + BELT_TABLE
    s = load_scenario(_write(tmp_path, text))
    assert s.preset.preston.coefficient == 2e-9
    assert s.tool_label.startswith("[tool] table: belt 5 m/s")


def test_pad_orientation_turns_the_presets_pad_on_the_part(tmp_path: Path) -> None:
    s = load_scenario(_write(tmp_path, TOOL_GOOD), ["pad_orientation=30deg"])
    assert s.preset.tool.shape.angle == pytest.approx(math.radians(30))  # type: ignore[union-attr]
    assert "at 30 deg" in s.run().info["tool"]


@pytest.mark.parametrize(
    ("text", "overrides", "field"),
    [
        (TOOL_GOOD, ["speed_model=elliptic"], "speed_model"),
        (TOOL_GOOD, ["part.max_overhang=0.2"], "part.max_overhang"),
        (TOOL_GOOD, ["preset=rotary-polisher-125", "pad_orientation=10deg"], "pad_orientation"),
        (TOOL_GOOD + BELT_TABLE, ["pad_orientation=10deg"], "pad_orientation"),
        (TOOL_GOOD + BELT_TABLE, ["preset="], "preston"),
        (TOOL_GOOD, ["preset="], "preset"),
        (TOOL_GOOD + BELT_TABLE, ["tool.belt_speed=5mm"], "tool.belt_speed"),
        (TOOL_GOOD, ["part.width=100mm"], "trajectory"),  # the 102 mm pad does not fit
    ],
)
def test_tool_errors_name_the_field(
    tmp_path: Path, text: str, overrides: list[str], field: str
) -> None:
    err = _error(tmp_path, text, *overrides)
    assert err.name == field, str(err)


@pytest.mark.parametrize(
    ("text", "overrides", "fragment"),
    [
        (TOOL_GOOD + BELT_TABLE, ["preset="], "the field is missing"),
        (
            TOOL_GOOD,
            ["preset=rotary-polisher-125", "pad_orientation=10deg"],
            "round pad of rotary-polisher-125 (a round pad is the same at every orientation",
        ),
    ],
)
def test_tool_errors_say_why(
    tmp_path: Path, text: str, overrides: list[str], fragment: str
) -> None:
    assert fragment in str(_error(tmp_path, text, *overrides))


def test_the_tool_scenarios_are_built_in() -> None:
    from teleosand.files.scenario import TOOL_VALIDATION

    names = builtin_names()
    assert len(TOOL_VALIDATION) == 24
    for tool, _, _, name in TOOL_VALIDATION:
        assert name in names
        s = load_builtin(name)
        preset = {"palm": "palm-quarter-sheet", "rotary": "rotary-polisher-125", "belt": "belt-75"}
        assert s.preset.name == preset[tool]


def test_a_round_orbital_tool_table_brings_its_own_speed_model(tmp_path: Path) -> None:
    from teleosand.removal import PadRotationSpeed

    table = """
[tool]
shape = "round"
diameter = "57mm"
kind = "orbital"
eccentricity = "4.7mm"
orbital_speed = "350rad/s"
pad_speed = "40rad/s"
pad_modulus = "672kPa"
pad_thickness = "9mm"
"""
    s = load_scenario(_write(tmp_path, GOOD + table))
    assert s.speed_model == PadRotationSpeed(40.0)
    err = _error(
        tmp_path, GOOD.replace('grid = "1mm"', 'grid = "1mm"\nspeed_model = "orbit"') + table
    )
    assert err.name == "speed_model"


@pytest.mark.parametrize(
    ("text", "overrides", "fragment"),
    [
        (TOOL_GOOD, ["part.width=100mm"], "wider than the part across y (102 mm > 100 mm)"),
        (TOOL_GOOD, ["part.length=100mm"], "longer than the part along x (114 mm > 100 mm)"),
        (GOOD, ["part.width=50mm"], "wider than the part across y (57 mm > 50 mm)"),
    ],
)
def test_a_pad_larger_than_the_part_is_said_to_fit_nowhere(
    tmp_path: Path, text: str, overrides: list[str], fragment: str
) -> None:
    err = _error(tmp_path, text, *overrides)
    assert err.name == "trajectory"
    assert fragment in str(err)
    assert "<= -" not in str(err)  # no bound the pad centre could never meet


TRAPEZOIDAL = """\
name = "one stroke"
preset = "PRESET"
grid = "1mm"

[part]
kind = "flat"
length = "500mm"
width = "200mm"

[trajectory]
kind = "trapezoidal"
start = ["START", "0mm"]
end = ["END", "0mm"]
max_speed = "50mm/s"
max_acceleration = "10m/s^2"
sample_rate = "1kHz"

[strategy]
kind = "constant-force"
force = "20N"
"""


@pytest.mark.parametrize(
    ("preset", "start", "abrasive_speed", "area", "length"),
    [
        ("palm-quarter-sheet", "-150mm", 0.8e-3 * 14000 * 2 * math.pi / 60, 0.114 * 0.102, 0.114),
        ("belt-75", "-150mm", 5.0 + 0.05, 0.150 * 0.075, 0.150),  # with the belt
        ("belt-75", "150mm", 5.0 - 0.05, 0.150 * 0.075, 0.150),  # against it
    ],
)
def test_a_constant_speed_stroke_removes_what_preston_gives_by_hand(
    tmp_path: Path, preset: str, start: str, abrasive_speed: float, area: float, length: float
) -> None:
    """The docs' hand check: k_p v_a F / A for the L / v the whole pad spends over a point."""
    end = start[1:] if start.startswith("-") else "-" + start
    text = TRAPEZOIDAL.replace("PRESET", preset).replace("START", start).replace("END", end)
    r = load_scenario(_write(tmp_path, text)).run()
    centre = r.depth[np.argmin(np.abs(r.y)), np.argmin(np.abs(r.x))]
    by_hand = 1.362e-9 * abrasive_speed * 20.0 / area * (length / 0.05)
    assert centre == pytest.approx(by_hand, rel=2e-3)
