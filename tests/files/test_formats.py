"""The four formats people write — scenario, protocol, controller configuration, ROS
parameters — follow the same rules, because one reader reads them all."""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import pytest

from teleosand.errors import FieldError
from teleosand.experiments.protocol import parse_protocol
from teleosand.files.controller import parse_controller_config
from teleosand.files.part import parse_part
from teleosand.files.presets import load_preset
from teleosand.files.scenario import parse_scenario
from teleosand.parts import ConstantCurvaturePart, FlatPart, Part, VariableCurvaturePart
from teleosand.ros import ControllerNodeSettings, controller_config_from_params, load_part
from teleosand.ros.settings import PlantNodeSettings

SCENARIO: dict[str, Any] = {
    "name": "test",
    "preset": "thesis-curved",
    "grid": "1mm",
    "part": {"kind": "flat", "length": "250mm", "width": "60mm"},
    "trajectory": {
        "kind": "sinusoid",
        "amplitude": "85mm",
        "period": "4s",
        "sample_rate": "100Hz",
    },
    "strategy": {"kind": "constant-force", "force": "18.5N"},
}
EXTRAS = {
    "max_force": "18.5N",
    "max_depth": "7um",
    "goal_depth": "30um",
    "oversanded_depth": "45um",
}


def _protocol() -> dict[str, Any]:
    text = (
        resources.files("teleosand.experiments")
        .joinpath("protocols", "ch7-virtual.toml")
        .read_text("utf-8")
    )
    return tomllib.loads(text)


def _scenario() -> dict[str, Any]:
    return copy.deepcopy(SCENARIO)


def _raises(call: Any, *args: Any, **kwargs: Any) -> FieldError:
    with pytest.raises(FieldError) as info:
        call(*args, **kwargs)
    return info.value


# ------------------------------------------------------------------ bare numbers


def test_a_bare_number_is_refused_with_the_same_words_in_every_format() -> None:
    scenario = _scenario()
    scenario["strategy"]["force"] = 40
    protocol = _protocol()
    protocol["parts"]["flat"]["max_force"] = 40
    errors = {
        "strategy.force": _raises(parse_scenario, scenario, source="s.toml"),
        "parts.flat.max_force": _raises(parse_protocol, protocol, "p.toml"),
        "limits.max_force": _raises(
            parse_controller_config, "[limits]\nmax_force = 40", source="c.toml"
        ),
        "~limits/max_force": _raises(controller_config_from_params, {"limits": {"max_force": 40}}),
    }
    for name, err in errors.items():
        assert err.name == name
        assert err.value == 40
        assert err.allowed == (
            "a force with its unit; the unit is missing: write 40 with one, e.g. '40N'"
        )
    sources = [str(err).partition(":")[0] for err in errors.values()]
    assert sources == ["s.toml", "p.toml", "c.toml", "ROS parameters"]


def test_the_node_parameters_refuse_bare_numbers_too() -> None:
    err = _raises(ControllerNodeSettings.from_params, {"rate": 500})
    assert str(err) == (
        "ROS parameters: ~rate = 500 is not allowed: ~rate must be a frequency with its unit; "
        "the unit is missing: write 500 with one, e.g. '500Hz'"
    )
    err = _raises(PlantNodeSettings.from_params, {"start": ["1mm", 0]})
    assert err.name == "~start[1]"
    assert err.allowed.endswith("e.g. '0m'")
    # Unitless values stay plain numbers.
    s = ControllerNodeSettings.from_params({"joy": {"trigger_rest": 0, "trigger_full": 1}})
    assert (s.joy.trigger_rest, s.joy.trigger_full) == (0.0, 1.0)
    assert PlantNodeSettings.from_params({"seed": 7}).plant.seed == 7
    assert parse_controller_config("[limits]\ntrigger_release = 0.1").trigger_release == 0.1


# ------------------------------------------------------------------ unknown keys


def test_an_unknown_key_suggests_the_near_spelling_in_every_format() -> None:
    scenario = _scenario()
    scenario["trajectory"]["centre_xx"] = "1mm"
    protocol = _protocol()
    protocol["time_scal"] = 2.0
    errors = [
        (_raises(parse_scenario, scenario, source="s.toml"), "trajectory.centre_xx", "centre_x"),
        (_raises(parse_protocol, protocol, "p.toml"), "time_scal", "time_scale"),
        (
            _raises(parse_controller_config, '[limits]\nmax_forse = "40N"'),
            "limits.max_forse",
            "max_force",
        ),
        (
            _raises(controller_config_from_params, {"watchdog": {"max_imput_age": "50ms"}}),
            "~watchdog/max_imput_age",
            "max_input_age",
        ),
        (_raises(ControllerNodeSettings.from_params, {"rat": "100Hz"}), "~rat", "rate"),
        (_raises(PlantNodeSettings.from_params, {"dealy": "0.1s"}), "~dealy", "delay"),
    ]
    for err, name, near in errors:
        assert err.name == name
        assert err.allowed.startswith("absent: unknown ")
        assert f"did you mean {near!r}?" in err.allowed
        assert near in err.allowed.partition("(known: ")[2]


def test_a_protocol_part_knows_its_extra_fields() -> None:
    protocol = _protocol()
    protocol["parts"]["flat"]["goal_colour"] = "#ffffff"
    err = _raises(parse_protocol, protocol, "p.toml")
    assert err.name == "parts.flat.goal_colour"
    known = (
        "filler, goal_depth, kind, length, max_depth, max_force, max_overhang, oversanded_depth, "
        "title, tolerance, width"
    )
    assert f"(known: {known})" in err.allowed


# ------------------------------------------------------------------ part tables

TABLES: list[tuple[dict[str, str], Part]] = [
    ({"kind": "flat", "length": "250mm", "width": "60mm"}, FlatPart(0.25, 0.06)),
    (
        {
            "kind": "constant",
            "length": "0.25m",
            "width": "60mm",
            "kx": "2/m",
            "ky": "1.33/m",
            "axis_angle": "90deg",
        },
        ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33, 1.5707963267948966),
    ),
    (
        {"kind": "variable", "length": "250mm", "width": "60mm", "kx_right": "2.5/m"},
        VariableCurvaturePart(0.25, 0.06, kx_right=2.5),
    ),
]


def _part_file(tmp_path: Path, table: dict[str, str]) -> str:
    path = tmp_path / "part.toml"
    path.write_text("[part]\n" + "".join(f'{k} = "{v}"\n' for k, v in table.items()), "utf-8")
    return str(path)


def _read_everywhere(table: dict[str, str], tmp_path: Path) -> list[Part]:
    scenario = _scenario()
    scenario["part"] = table
    protocol = _protocol()
    protocol["parts"]["flat"] = {**table, **EXTRAS}
    return [
        parse_scenario(scenario).part,
        parse_protocol(protocol).parts["flat"].part,
        load_part(_part_file(tmp_path, table)),
        parse_part(table),
    ]


@pytest.mark.parametrize(("table", "want"), TABLES)
def test_a_part_table_reads_the_same_in_scenario_protocol_and_ros(
    table: dict[str, str], want: Part, tmp_path: Path
) -> None:
    parts = _read_everywhere(table, tmp_path)
    assert parts == [want] * 4
    assert {type(p) for p in parts} == {type(want)}


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"kind": "constant-curvature"}, "kind"),  # the protocols' old vocabulary
        ({"length": "250"}, "length"),
        ({"width": "-60mm"}, "width"),
        ({"radius": "1m"}, "radius"),
    ],
)
def test_a_bad_part_table_is_refused_with_the_same_words_everywhere(
    change: dict[str, str], key: str, tmp_path: Path
) -> None:
    table = {**TABLES[0][0], **change}
    scenario = _scenario()
    scenario["part"] = table
    protocol = _protocol()
    protocol["parts"]["flat"] = {**table, **EXTRAS}
    errors = [
        (f"part.{key}", _raises(parse_scenario, scenario)),
        (f"parts.flat.{key}", _raises(parse_protocol, protocol)),
        (f"part.{key}", _raises(load_part, _part_file(tmp_path, table))),
    ]
    assert [err.name for _, err in errors] == [name for name, _ in errors]
    # Only where the table is and, for a protocol, its trigger scale and depths differ.
    allowed = {
        err.allowed.partition(" (known: ")[0].replace(f"[{name.rpartition('.')[0]}]", "[T]")
        for name, err in errors
    }
    assert len(allowed) == 1, allowed
    if key == "kind":
        assert allowed == {
            "one of 'flat', 'constant', 'variable', 'scan' (did you mean 'constant'?)"
        }


# ------------------------------------------------------------------ ROS names and sources


def test_a_parameter_error_names_the_parameter_and_where_its_value_came_from(
    tmp_path: Path,
) -> None:
    err = _raises(controller_config_from_params, {"watchdog": {"max_input_age": "fast"}})
    assert err.name == "~watchdog/max_input_age"
    assert str(err).startswith("ROS parameters: ~watchdog/max_input_age = 'fast'")
    path = tmp_path / "teleop.toml"
    path.write_text('[limits]\nmax_force = 60\nslew_rate = "300N/s"\n', encoding="utf-8")
    err = _raises(controller_config_from_params, {"limits": {"slew_rate": "1N/s"}}, path)
    assert err.name == "~limits/max_force"
    assert str(err).startswith(f"{path} (~config): ~limits/max_force = 60 is not allowed")
    # The same value given as a parameter is the parameter's fault, not the file's.
    err = _raises(controller_config_from_params, {"limits": {"max_force": 60}}, path)
    assert str(err).startswith("ROS parameters: ~limits/max_force = 60")
    path.write_text('[limits]\nmax_forse = "60N"\n', encoding="utf-8")
    err = _raises(controller_config_from_params, {}, path)
    assert (err.name, err.source) == ("~limits/max_forse", f"{path} (~config)")
    # A value the configuration refuses as a whole is named by its key, with its source.
    path.write_text('[limits]\nmin_force = "70N"\n', encoding="utf-8")
    err = _raises(controller_config_from_params, {"limits": {"max_force": "65N"}}, path)
    assert (err.name, err.value, err.source) == ("~limits/max_force", "65N", "ROS parameters")
    err = _raises(ControllerNodeSettings.from_params, {"operator": {"travel": "-5mm"}})
    assert (err.name, err.allowed) == ("~operator/travel", "a length > 0 m")


def test_the_file_and_the_parameters_merge_as_mappings_with_no_toml_round_trip(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def no_toml(text: str) -> dict[str, Any]:
        raise AssertionError(f"TOML parsed from the parameters: {text!r}")

    load_preset()  # the built-in presets are TOML: read them first
    monkeypatch.setattr(tomllib, "loads", no_toml)
    cfg = controller_config_from_params({"limits": {"max_force": "40N"}, "width": "thesis"})
    assert (cfg.max_force, cfg.width) == (40.0, "thesis")
    monkeypatch.undo()

    # Strings that TOML would have to escape, or cannot hold, are read exactly.
    odd = 'my "odd"\ndetector\x7f.json'
    err = _raises(controller_config_from_params, {"stationary": {"detector": odd}})
    assert err.name == "~stationary/detector"
    assert err.value == str(Path.cwd() / odd)
    assert "readable file" in err.allowed
    err = _raises(controller_config_from_params, {"preset": 'thesis-"flat"\n'})
    assert (err.name, err.value) == ("~preset", 'thesis-"flat"\n')
    # Keys that are not bare TOML keys keep their spelling in the name.
    for key in ("max.force", "max force", 'max"force'):
        err = _raises(controller_config_from_params, {"limits": {key: "40N"}})
        assert err.name == f"~limits/{key}"
        assert "did you mean 'max_force'?" in err.allowed


def test_a_ros_part_table_names_its_fields_once() -> None:
    from teleosand.files.part import parse_part

    with pytest.raises(FieldError) as info:
        parse_part(
            {"kind": "constant", "length": "250mm", "width": "60mm", "kx": "2", "ky": "1/m"},
            style="ros",
            path="~part",
        )
    assert info.value.name == "~part/kx"
