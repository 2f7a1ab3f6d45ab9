"""Controller configuration files (TOML with units)."""

from __future__ import annotations

from pathlib import Path

import pytest

from teleosand.control import load_default_detector
from teleosand.errors import InvalidParameterError
from teleosand.files.controller import load_controller_config, parse_controller_config


def test_defaults_are_the_thesis_values() -> None:
    c = parse_controller_config("")
    assert c.targets.max_depth == 10e-6
    assert c.targets.max_force == 18.5
    assert c.stationary_tau == 0.05
    assert c.stationary_threshold == 0.5
    assert c.sander.pad_radius == 0.0285
    assert c.detector == load_default_detector()


def test_every_section_with_units(tmp_path: Path) -> None:
    det = tmp_path / "d.json"
    det.write_text(load_default_detector().to_json(), encoding="utf-8")
    f = tmp_path / "c.toml"
    f.write_text(
        """
preset = "thesis-curved"
targets = "ch6-variable"
width = "thesis"
[limits]
min_force = "2N"
max_force = "0.05kN"
slew_rate = "250N/s"
max_slew_gap = "10ms"
trigger_release = 0.1
[watchdog]
max_input_age = "20ms"
max_future = "1ms"
max_speed = "500mm/s"
max_curvature = "50/m"
min_orbital_speed = "1000rpm"
max_orbital_speed = "12000rpm"
[stationary]
tau = "80ms"
threshold = 0.6
detector = "d.json"
""",
        encoding="utf-8",
    )
    c = load_controller_config(f)
    assert (c.min_force, c.max_force, c.slew_rate, c.trigger_release) == (2.0, 50.0, 250.0, 0.1)
    assert (c.max_input_age, c.max_future, c.max_speed) == (0.02, 0.001, 0.5)
    assert c.max_orbital_speed == pytest.approx(1256.637, rel=1e-6)
    assert (c.max_slew_gap, c.min_orbital_speed) == (0.01, pytest.approx(104.7198, rel=1e-6))
    assert (c.stationary_tau, c.stationary_threshold, c.width) == (0.08, 0.6, "thesis")
    assert c.targets.max_depth == 1.2e-6


@pytest.mark.parametrize(
    "text",
    [
        "[limits]\nslew = 3",  # unknown key
        "nonsense = 1",
        '[limits]\nmax_force = "60"\nmin_force = "70N"',
        '[watchdog]\nmax_input_age = "fast"',
        '[limits]\nslew_rate = "5m"',  # wrong unit
        "[stationary]\nenabled = 3",
        'targets = "ch9"',
        "[limits",
        '[targets]\nmax_depth = "-1um"',
        '[limits]\nmax_slew_gap = "0s"',
        '[watchdog]\nmin_orbital_speed = "2kHz"',  # not an angular speed
        '[watchdog]\nmin_orbital_speed = "3000rad/s"',  # above max_orbital_speed
    ],
)
def test_bad_files_name_the_key(text: str) -> None:
    with pytest.raises(InvalidParameterError):
        parse_controller_config(text)


def test_detection_can_be_disabled() -> None:
    assert parse_controller_config("[stationary]\nenabled = false").detector is None


def test_stationary_method_and_command_lead() -> None:
    c = parse_controller_config(
        '[stationary]\nmethod = "thesis"\ncommand_lead = "120ms"\nlook_ahead = "0.1s"'
    )
    assert c.stationary_method == "thesis"
    assert (c.cues.command_lead, c.cues.look_ahead) == (0.12, 0.1)
    assert parse_controller_config("").stationary_method == "cues"
    with pytest.raises(InvalidParameterError, match=r"stationary\.method"):
        parse_controller_config('[stationary]\nmethod = "gmm"')
    with pytest.raises(InvalidParameterError, match=r"stationary\.command_lead"):
        parse_controller_config('[stationary]\ncommand_lead = "-5ms"')


def test_every_parameter_of_the_cues_is_a_key_with_its_unit() -> None:
    c = parse_controller_config(
        '[stationary]\ncommand_timeout = "250ms"\nrest_command = "1mm/s"\n'
        'moving_speed = "2cm/s"\nvelocity_tau = "30ms"'
    )
    cues = c.cues
    assert (cues.command_timeout, cues.rest_command) == (0.25, pytest.approx(1e-3))
    assert (cues.moving_speed, cues.velocity_tau) == (pytest.approx(0.02), pytest.approx(0.03))
    assert cues.command_lead == 0.25  # the others keep their defaults
    for key, bad in [
        ("command_timeout", '"0s"'),
        ("rest_command", '"-1mm/s"'),
        ("moving_speed", '"0m/s"'),
        ("velocity_tau", '"0s"'),
        ("velocity_tau", "0.02"),  # a bare number: the unit is missing
    ]:
        with pytest.raises(InvalidParameterError, match=rf"stationary\.{key}"):
            parse_controller_config(f"[stationary]\n{key} = {bad}")


def test_the_overhang_limit_is_a_plain_share() -> None:
    assert parse_controller_config("").max_overhang == 0.3
    assert parse_controller_config("[limits]\nmax_overhang = 0.1").max_overhang == 0.1
    for bad in ("1.0", "-0.1", '"30%"'):
        with pytest.raises(InvalidParameterError, match=r"limits\.max_overhang"):
            parse_controller_config(f"[limits]\nmax_overhang = {bad}")


def test_a_preset_file_relative_to_the_configuration(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``preset = "../presets/fitted.toml"`` is read from the configuration's folder, not the
    working directory, and its coefficient and tool are the controller's."""
    from teleosand.files.presets import Preset, load_preset, write_preset
    from teleosand.removal import Preston

    flat = load_preset("thesis-flat")
    write_preset(tmp_path / "presets" / "fitted.toml", Preset("fitted", "", flat.tool,
                 Preston(2.5e-9)))  # fmt: skip
    (tmp_path / "cfg").mkdir()
    (tmp_path / "cfg" / "c.toml").write_text('preset = "../presets/fitted.toml"\n', "utf-8")
    monkeypatch.chdir(tmp_path / "presets")  # a working directory the path does not start from
    c = load_controller_config(tmp_path / "cfg" / "c.toml")
    assert c.preston.coefficient == 2.5e-9
    assert c.tool == flat.tool
    assert c.sander.pad_radius == 0.044


def test_a_bad_preset_in_the_configuration_names_the_field_and_the_file(tmp_path: Path) -> None:
    from teleosand.errors import FieldError

    with pytest.raises(FieldError, match=r"c.toml: preset = 'thesis-flt'.*did you mean"):
        parse_controller_config('preset = "thesis-flt"', source="c.toml")
    (tmp_path / "p.toml").write_text("preston = -1\n", "utf-8")
    with pytest.raises(FieldError) as info:
        parse_controller_config('preset = "p.toml"', base=tmp_path, source="c.toml")
    assert info.value.name == "preston"
    assert str(info.value).startswith("c.toml: preset: ")
    assert str(tmp_path / "p.toml") in str(info.value)


def test_a_missing_preset_file_names_the_configuration_and_the_path(tmp_path: Path) -> None:
    from teleosand.errors import FieldError

    with pytest.raises(FieldError) as info:
        parse_controller_config('preset = "gone.toml"', base=tmp_path, source="c.toml")
    message = str(info.value)
    assert message.startswith("c.toml: preset = ")
    assert str(tmp_path / "gone.toml") in message
    assert "readable file" in message
    assert "None" not in message
