"""The ``[wear]`` table of scenarios and controller configurations."""

from __future__ import annotations

import pytest

from teleosand.errors import FieldError
from teleosand.files.controller import parse_controller_config
from teleosand.files.scenario import load_builtin
from teleosand.removal import TimeWear, VolumeWear

BASE = "table41-unconstrained-depth"
COARSE = ["grid=2mm", "trajectory.sample_rate=100Hz"]


def test_scenario_wear_table_runs_a_dulling_sheet() -> None:
    s = load_builtin(BASE, [*COARSE, "wear.floor=0.4", "wear.volume_scale=1cm^3",
                            "wear.used=0.5cm^3"])  # fmt: skip
    assert s.wear == VolumeWear(0.4, 1e-6)
    assert s.paper_used == pytest.approx(0.5e-6)
    r = s.run(centreline_only=True)
    fresh = load_builtin(BASE, COARSE).run(centreline_only=True)
    assert fresh.efficiency is None
    assert r.efficiency is not None
    assert r.paper_used is not None
    assert r.paper_used > 0.5e-6
    assert float(r.depth.max()) < 0.85 * float(fresh.depth.max())  # eta(0.5 V0) = 0.76 at most


def test_scenario_time_wear() -> None:
    s = load_builtin(BASE, [*COARSE, "wear.model=time", "wear.floor=0.5",
                            "wear.time_constant=10min", "wear.used=90s"])  # fmt: skip
    assert s.wear == TimeWear(0.5, 600.0)
    assert s.paper_used == 90.0


@pytest.mark.parametrize(
    ("setting", "key", "says"),
    [
        ("wear.volume_scale=10", "wear.volume_scale", "cm^3"),
        ("wear.volume_scale=10s", "wear.volume_scale", "m^3"),
        ("wear.floor=1.5", "wear.floor", "<= 1"),
        ("wear.time_constant=10s", "wear.time_constant", "absent with model = 'volume'"),
        ("wear.colour=red", "wear.colour", "unknown key in [wear]"),
    ],
)
def test_scenario_wear_table_names_bad_keys(setting: str, key: str, says: str) -> None:
    base = ["wear.floor=0.4", "wear.volume_scale=10cm^3"]
    with pytest.raises(FieldError, match=key) as info:
        load_builtin(BASE, [*base, setting])
    assert says in str(info.value)
    assert "table41-unconstrained-depth.toml" in str(info.value)


def test_controller_wear_table() -> None:
    cfg = parse_controller_config('[wear]\nfloor = 0.4\nvolume_scale = "10cm^3"\nused = "2cm^3"')
    assert cfg.wear == VolumeWear(0.4, 10e-6)
    assert cfg.paper_used == pytest.approx(2e-6)
    assert parse_controller_config("").wear is None


def test_controller_wear_table_refused_for_a_rotary_tool() -> None:
    text = 'preset = "rotary-polisher-125"\n[wear]\nfloor = 0.4\nvolume_scale = "10cm^3"'
    with pytest.raises(FieldError, match=r"c\.toml: wear\.model") as info:
        parse_controller_config(text, source="c.toml")
    assert "abrasive speed constant" in str(info.value)


def test_scenario_wear_refused_for_a_rotary_tool() -> None:
    with pytest.raises(FieldError, match=r"tools-rotary-flat-force\.toml: wear = ") as info:
        load_builtin("tools-rotary-flat-force", ["wear.floor=0.4", "wear.volume_scale=1cm^3"])
    assert "abrasive speed constant" in str(info.value)


def test_ros_parameters_name_the_wear_key() -> None:
    from teleosand.files.controller import controller_config_from_mapping

    with pytest.raises(FieldError, match="~wear/volume_scale") as info:
        controller_config_from_mapping(
            {"wear": {"floor": 0.4, "volume_scale": 10}}, source="ROS parameters", style="ros"
        )
    assert "cm^3" in str(info.value)
