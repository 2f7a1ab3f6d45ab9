"""Scenario files: loading, overrides, and clear errors that name the field."""

from __future__ import annotations

import math
from pathlib import Path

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
