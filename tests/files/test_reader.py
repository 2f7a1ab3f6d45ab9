"""The one typed reader of files and parameters: names, units, bounds, leftovers, layers."""

from __future__ import annotations

import math

import pytest

from teleosand.errors import FieldError, InvalidParameterError
from teleosand.files.reader import Fields
from teleosand.files.units import parse_quantity


def _error(call: object, *args: object, **kwargs: object) -> FieldError:
    assert callable(call)
    with pytest.raises(FieldError) as info:
        call(*args, **kwargs)
    assert isinstance(info.value, InvalidParameterError)
    return info.value


def test_quantities_are_parsed_into_si() -> None:
    t = Fields({"a": "250mm", "b": "0.5kHz", "c": "90deg", "d": "2/m", "e": "12000rpm"})
    assert t.quantity("a", "m") == 0.25
    assert t.quantity("b", "Hz") == 500.0
    assert t.quantity("c", "rad") == pytest.approx(math.pi / 2)
    assert t.quantity("d", "1/m") == 2.0
    assert t.quantity("e", "rad/s") == pytest.approx(1256.637, rel=1e-6)
    assert t.quantity("f", "s", "100ms") == pytest.approx(0.1)  # a default with its unit
    assert t.quantity("g", "s", 0.25) == 0.25  # a default in SI
    t.finish()


def test_the_greek_mu_reads_as_the_micro_sign() -> None:
    # Keyboards and spreadsheets type U+03BC where the unit table has U+00B5; they look alike.
    assert parse_quantity("12\u03bcm", "m") == parse_quantity("12\u00b5m", "m") == 12e-6
    assert parse_quantity("12\u03bcm", "m") == parse_quantity("12um", "m")


@pytest.mark.parametrize(
    ("value", "unit", "written"),
    [
        (500, "Hz", "'500Hz'"),
        ("500", "Hz", "'500Hz'"),
        (0.25, "m", "'0.25m'"),
        (2, "1/m", "'2/m'"),
        (18.5, "N", "'18.5N'"),
        (-3, "m/s", "'-3m/s'"),
    ],
)
def test_a_bare_number_is_refused_naming_the_unit_to_write(
    value: object, unit: str, written: str
) -> None:
    err = _error(Fields({"x": value}, source="f.toml", path="t").quantity, "x", unit)
    assert err.name == "t.x"
    assert "the unit is missing" in err.allowed
    assert err.allowed.endswith(f"with one, e.g. {written}")
    assert str(err).startswith("f.toml: t.x = ")


def test_non_finite_and_malformed_quantities() -> None:
    t = Fields({"nan": math.nan, "big": "1e999mm", "word": "fast", "unit": "5s", "list": [1]})
    assert "unit is missing" in _error(t.quantity, "nan", "m").allowed
    assert "finite" in _error(t.quantity, "big", "m").allowed
    assert "a number followed by one of" in _error(t.quantity, "word", "m").allowed
    assert "mm" in _error(t.quantity, "unit", "m").allowed
    assert _error(t.quantity, "list", "m").allowed == "a length with its unit, e.g. '250mm'"


def test_bounds_are_checked_and_named() -> None:
    t = Fields({"zero": "0mm", "neg": "-1N"}, path="limits")
    assert t.quantity("zero", "m", low=0.0) == 0.0
    err = _error(t.quantity, "zero", "m", low=0.0, strict=True)
    assert (err.name, err.value, err.allowed) == ("limits.zero", "0mm", "a length > 0 m")
    assert _error(t.quantity, "neg", "N", low=0.0).allowed == "a force >= 0 N"
    u = Fields({"k": 0.0, "n": 0, "s": 2.5})
    assert _error(u.number, "k", low=0.0, strict=True).allowed == "a finite number > 0 (no unit)"
    assert _error(u.integer, "n", low=1).allowed == "a whole number >= 1 (no unit)"
    assert "whole number" in _error(u.integer, "s").allowed
    assert u.number("s") == 2.5


def test_plain_numbers_flags_and_text() -> None:
    t = Fields({"n": 3, "f": True, "s": "depth", "q": "0.5"})
    assert t.number("n") == 3.0
    assert t.flag("f") is True
    assert t.text("s", choices=("force", "depth")) == "depth"
    err = _error(t.text, "s", choices=("dept", "force"))
    assert err.allowed == "one of 'dept', 'force' (did you mean 'dept'?)"
    assert _error(t.number, "q").allowed == "a finite number (no unit)"  # no strings
    assert _error(t.flag, "n").allowed == "true or false"
    assert _error(t.number, "f").allowed == "a finite number (no unit)"  # a bool is no number


def test_a_missing_field_suggests_the_present_misspelling() -> None:
    err = _error(Fields({"amplitdue": "8mm"}, path="trajectory").quantity, "amplitude", "m")
    assert err.name == "trajectory.amplitude"
    assert "missing; is 'amplitdue' a misspelling?" in err.allowed


def test_leftover_keys_are_errors_that_list_the_known_keys() -> None:
    t = Fields({"grid": "1mm", "gird": "1mm"}, source="s.toml")
    t.quantity("grid", "m")
    t.text("name", "x")
    err = _error(t.finish)
    assert err.name == "gird"
    assert err.value == "1mm"
    assert err.allowed == (
        "absent: unknown key at the top level; did you mean 'grid'? (known: grid, name)"
    )
    t.finish(ignore=("gird",))


def test_names_follow_the_style() -> None:
    toml = Fields({"conditions": [{"method": "x"}, {"method": "y"}]})
    tables = toml.tables("conditions")
    assert tables[1].name("method") == "conditions[1].method"
    assert toml.sub("part", {}).name("length") == "part.length"
    ros = Fields({"limits": {"max_force": 1}}, source="ROS parameters", style="ros")
    assert ros.name("rate") == "~rate"
    limits = ros.sub("limits")
    assert limits.name("max_force") == "~limits/max_force"
    err = _error(limits.quantity, "max_force", "N")
    assert str(err).startswith("ROS parameters: ~limits/max_force = 1 is not allowed")
    err = _error(Fields({"limits": 3}, style="ros").sub, "limits")
    assert (err.name, err.allowed) == ("~limits", "a namespace")
    err = _error(Fields({"part": "flat"}).sub, "part")
    assert (err.name, err.allowed) == ("part", "a table")


def test_points_are_two_quantities_or_two_numbers() -> None:
    t = Fields({"start": ["-85mm", "0mm"], "axis": [0, 2], "bad": ["1mm", 2], "one": ["1mm"]})
    assert t.point("start", "m") == (-0.085, 0.0)
    assert t.point("axis", None) == (0.0, 2.0)
    assert t.point("absent", "m", (1.0, 2.0)) == (1.0, 2.0)
    err = _error(t.point, "bad", "m")
    assert err.name == "bad[1]"
    assert "write 2 with one, e.g. '2m'" in err.allowed
    assert "a pair [x, y]" in _error(t.point, "one", "m").allowed


def test_tables_of_named_entries_and_arrays_of_tables() -> None:
    t = Fields({"parts": {"flat": {}, "curved": {}}, "slides": [{"kind": "consent"}]})
    parts = t.sub("parts")
    assert parts.all_keys() == ["flat", "curved"]
    parts.finish()
    (slide,) = t.tables("slides")
    assert slide.text("kind") == "consent"
    assert t.tables("conditions") == []
    assert "array of tables" in _error(Fields({"slides": {"a": 1}}).tables, "slides").allowed


def test_layers_merge_key_by_key_and_errors_name_the_source_of_the_value() -> None:
    params = {"limits": {"slew_rate": "100N/s", "max_forse": "1N"}, "preset": "thesis-flat"}
    file = {"limits": {"max_force": 45, "slew_rate": "300N/s"}, "preset": "x", "width": "exact"}
    top = Fields.layered([(params, "ROS parameters"), (file, "t.toml")], style="ros")
    assert top.text("preset") == "thesis-flat"
    assert top.text("width") == "exact"
    limits = top.sub("limits")
    assert limits.quantity("slew_rate", "N/s") == 100.0
    err = _error(limits.quantity, "max_force", "N")
    assert str(err).startswith("t.toml: ~limits/max_force = 45 is not allowed")
    err = _error(limits.finish)
    assert str(err).startswith("ROS parameters: ~limits/max_forse = '1N'")
    assert "did you mean 'max_force'?" in err.allowed
    # A value that is not a table above replaces a table below, and the other way round.
    over = Fields.layered([({"targets": "ch6-constant"}, "a"), ({"targets": {"x": 1}}, "b")])
    assert over.raw("targets") == "ch6-constant"
    under = Fields.layered([({"t": {"x": "1mm"}}, "a"), ({"t": "name"}, "b")])
    assert under.sub("t").quantity("x", "m") == 0.001


def test_a_bare_angle_is_told_to_say_degrees() -> None:
    with pytest.raises(FieldError, match=r"write 30 with one, e\.g\. '30deg'"):
        Fields({"angle": 30}, path="tool").quantity("angle", "rad")
    with pytest.raises(InvalidParameterError, match=r"e\.g\. '30deg'"):
        parse_quantity("30", "rad", name="--heading", require_unit=True)
