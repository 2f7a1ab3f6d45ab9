"""Protocol files: the shipped protocols, the thesis's statements, and errors that name fields."""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import Any

import pytest

from teleosand.control import PROFILES
from teleosand.experiments.protocol import (
    FieldError,
    builtin_protocol_names,
    load_builtin_protocol,
    load_protocol,
    parse_protocol,
)

THESIS_STATEMENTS = [  # thesis sec. 5.3, 6.2, 7.1
    "In test A I was able to produce a better end result than in test B",
    "In test A I was able to more precisely remove material than in test B",
    "I found sanding in test A was more intuitive than in test B",
    "I preferred the operation of the sander in test A over test B",
]


def _data(name: str = "ch7-virtual") -> dict[str, Any]:
    text = (
        resources.files("teleosand.experiments")
        .joinpath("protocols", f"{name}.toml")
        .read_text("utf-8")
    )
    return tomllib.loads(text)


def test_builtin_protocols_load() -> None:
    assert builtin_protocol_names() == ["ch5-virtual", "ch7-virtual", "surface-virtual"]
    for name in builtin_protocol_names():
        p = load_builtin_protocol(name)
        assert [s.text for s in p.questionnaire.statements] == THESIS_STATEMENTS
        assert p.questionnaire.points == 7
        assert p.slides[0].kind == "consent"
        assert p.practice is not None


def test_ch7_is_the_revised_experiment() -> None:
    p = load_builtin_protocol("ch7-virtual")
    assert p.operator == PROFILES["ch7"]  # 0.18 m/s, 0.12 m/s^2, bounded end deceleration
    assert {(c.part, c.method) for c in p.conditions} == {
        ("flat", "force"),
        ("flat", "depth"),
        ("variable", "force"),
        ("variable", "depth"),
    }
    assert p.parts["variable"].kind == "variable"
    assert p.to_dict()["parts"]["variable"]["kind"] == "variable"  # the record says what it was
    assert p.parts["flat"].max_force == 18.5  # sec. 6.1
    assert p.parts["variable"].max_force == 20.0
    assert p.comparisons() == {"flat": (0, 1), "variable": (2, 3)}
    assert p.frame_rate == 60.0
    assert p.grid == 0.5e-3


def test_ch5_compares_oversanding_shown_and_hidden() -> None:
    p = load_builtin_protocol("ch5-virtual")
    assert p.operator == PROFILES["ch5"]
    assert set(p.comparisons()) == {"flat", "flat / over-sanding hidden"}


def test_ch5_uses_the_thesis_part_and_overhang() -> None:
    """Thesis ch. 5: "a flat part 0.3 m long and that 30% of the sander is allowed to hang
    over the end of the part"."""
    spec = load_builtin_protocol("ch5-virtual").parts["flat"]
    assert spec.length == pytest.approx(0.3)
    assert spec.max_overhang == 0.3
    assert spec.to_dict()["max_overhang"] == 0.3


def test_ch7_travels_far_enough_for_its_top_speed() -> None:
    """Thesis Fig. 7.1: 0.18 m/s at 0.12 m/s^2 everywhere is reached, briefly: that takes
    v^2 / a = 0.27 m of travel; ch. 5's part (0.3 m, 30 % over the ends) gives 0.277 m."""
    p = load_builtin_protocol("ch7-virtual")
    radius = p.sander.pad_radius
    for spec in p.parts.values():
        travel = spec.length - 2.0 * radius * (1.0 - 2.0 * spec.max_overhang)
        assert travel == pytest.approx(0.2772)
        assert travel > p.operator.max_speed**2 / p.operator.max_acceleration


def test_ch5_shows_the_whole_part_and_ch7_its_window() -> None:
    """Thesis Fig. 5.1: the removal over the whole part; Fig. 7.2: only in the window."""
    assert load_builtin_protocol("ch5-virtual").view == "whole-part"
    ch7 = load_builtin_protocol("ch7-virtual")
    assert (ch7.view, ch7.noise, ch7.swarf) == ("window", False, False)


def test_the_view_noise_and_swarf_are_read_and_recorded_where_set() -> None:
    data = _data()
    for key in ("view", "noise", "swarf"):
        data.pop(key)
    plain = parse_protocol(data)
    assert (plain.view, plain.noise, plain.swarf) == ("window", False, False)  # the defaults
    assert parse_protocol(_data()).fingerprint == plain.fingerprint  # as written in ch7
    assert not {"view", "noise", "swarf"} & set(plain.to_dict())  # old records keep theirs
    data.update(view="whole-part", noise=True, swarf=True)
    p = parse_protocol(data)
    assert (p.view, p.noise, p.swarf) == ("whole-part", True, True)
    assert {k: p.to_dict()[k] for k in ("view", "noise", "swarf")} == {
        "view": "whole-part",
        "noise": True,
        "swarf": True,
    }
    assert len({p.fingerprint, plain.fingerprint}) == 2


@pytest.mark.parametrize(
    ("key", "value", "allowed"),
    [
        ("view", "whole", "one of 'window', 'whole-part' (did you mean 'whole-part'?)"),
        ("view", "Window", "one of 'window', 'whole-part'"),
        ("view", 1, "one of 'window', 'whole-part'"),
        ("noise", "on", "true or false"),
        ("noise", 1, "true or false"),
        ("swarf", "yes", "true or false"),
    ],
)
def test_bad_view_noise_or_swarf_say_what_is_allowed(key: str, value: object, allowed: str) -> None:
    data = _data()
    data[key] = value
    with pytest.raises(FieldError) as err:
        parse_protocol(data, "p.toml")
    text = str(err.value)
    assert text.startswith(f"p.toml: {key}")
    assert allowed in text


def test_parts_have_names_for_the_participant() -> None:
    p = load_builtin_protocol("ch7-virtual")
    assert p.parts["flat"].display_name == "Flat part"
    assert p.parts["variable"].display_name == "Part of varying curvature"
    data = _data()
    data["parts"]["variable"]["title"] = "  Wing panel "
    spec = parse_protocol(data).parts["variable"]
    assert (spec.title, spec.display_name) == ("Wing panel", "Wing panel")
    assert spec.to_dict()["title"] == "Wing panel"
    assert "title" not in p.parts["variable"].to_dict()
    for bad in ("", "x" * 61, 3):
        data["parts"]["variable"]["title"] = bad
        with pytest.raises(FieldError, match=r"parts\.variable\.title"):
            parse_protocol(data)


@pytest.mark.parametrize("bad", [-0.1, 1.0, "30%"])
def test_max_overhang_is_a_share_below_one(bad: object) -> None:
    data = _data("ch5-virtual")
    data["parts"]["flat"]["max_overhang"] = bad
    with pytest.raises(FieldError, match=r"parts\.flat\.max_overhang"):
        parse_protocol(data)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_williams_squares_balance_positions_and_carry_over(n: int) -> None:
    from teleosand.experiments.protocol import williams_square

    rows = williams_square(n)
    assert len(rows) == (n if n % 2 == 0 else 2 * n)
    per = len(rows) // n
    for k in range(n):
        assert sorted(r[k] for r in rows) == sorted(list(range(n)) * per)
    pairs = [(r[k], r[k + 1]) for r in rows for k in range(n - 1)]
    counts = {(a, b): pairs.count((a, b)) for a in range(n) for b in range(n) if a != b}
    assert len(set(counts.values())) == 1  # each condition follows each other equally often


def test_orders_are_permutations_fixed_by_the_participant_number_and_varied() -> None:
    p = load_builtin_protocol()
    orders = [p.order_for(n) for n in range(1, 41)]
    assert all(sorted(o) == [0, 1, 2, 3] for o in orders)
    assert orders == [p.order_for(n) for n in range(1, 41)]
    assert len(set(orders)) > 10  # 24 permutations exist; the Williams blocks meet many
    first = [o[0] for o in orders]
    assert all(first.count(i) >= 4 for i in range(4))  # each condition comes first sometimes


def test_fingerprint_follows_content() -> None:
    a, b = load_builtin_protocol(), load_builtin_protocol()
    assert a.fingerprint == b.fingerprint
    data = _data()
    data["trial_duration"] = "91s"
    assert parse_protocol(data).fingerprint != a.fingerprint


def test_units_are_parsed() -> None:
    data = _data()
    data["parts"]["flat"]["goal_depth"] = "0.03mm"
    data["trial_duration"] = "1.5min"
    p = parse_protocol(data)
    assert p.parts["flat"].goal_depth == pytest.approx(30e-6)
    assert p.trial_duration == 90.0


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda d: d.update(trial_duraton="90s"), "trial_duraton"),
        (lambda d: d["parts"]["flat"].update(length="250"), "parts.flat.length"),  # no unit
        (lambda d: d["parts"]["flat"].update(length="250kg"), "parts.flat.length"),
        (lambda d: d["parts"]["flat"].update(goal_depth="-1um"), "parts.flat.goal_depth"),
        (lambda d: d["parts"]["flat"].update(oversanded_depth="20um"), "oversanded_depth"),
        (lambda d: d["parts"]["flat"].update(width="40mm"), "parts.flat.width"),
        (lambda d: d["parts"]["flat"].update(kind="saddle"), "parts.flat.kind"),
        (lambda d: d["conditions"].pop(), "conditions"),
        (lambda d: d["conditions"][0].update(method="hybrid"), "conditions[0].method"),
        (lambda d: d["conditions"][0].update(part="round"), "conditions[0].part"),
        (lambda d: d["slides"].reverse(), "slides[0].kind"),
        (lambda d: d["colours"].update(goal="yellow"), "colours.goal"),
        (lambda d: d.update(operator="ch9"), "operator"),
        (lambda d: d.update(preset="nope"), "preset"),
        (lambda d: d["questionnaire"]["statements"][1].update(id="better-result"), "statements"),
        (lambda d: d.update(time_scale=-1.0), "time_scale"),
        (lambda d: d.update(seed=1.5), "seed"),
    ],
)
def test_errors_name_the_field_and_file(change: Any, field: str) -> None:
    data = _data()
    change(data)
    with pytest.raises(FieldError) as err:
        parse_protocol(data, "p.toml")
    assert field in str(err.value)
    assert str(err.value).startswith("p.toml: ")


def test_custom_operator_table(tmp_path: Any) -> None:
    data = _data()
    data["operator"] = {"max_speed": "0.126m/s", "max_acceleration": "0.252m/s^2", "binary": True}
    p = parse_protocol(data)
    assert (p.operator.max_speed, p.operator.max_acceleration, p.operator.binary) == (
        0.126,
        0.252,
        True,
    )


def test_load_protocol_file_errors(tmp_path: Any) -> None:
    with pytest.raises(FieldError, match="readable file"):
        load_protocol(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n", encoding="utf-8")
    with pytest.raises(FieldError, match="valid TOML"):
        load_protocol(bad)


def _fitted_preset_file(path: Any, coefficient: float, name: str = "thesis-curved") -> None:
    from teleosand.files.presets import Preset, load_preset, write_preset
    from teleosand.removal import Preston

    write_preset(path, Preset("fitted", "", load_preset(name).tool, Preston(coefficient)))


def test_a_preset_file_relative_to_the_protocol(tmp_path: Any, monkeypatch: Any) -> None:
    """A protocol's ``preset`` may be a preset file, read from the protocol's folder; its
    sander and coefficient run the trials, and its values are in the protocol's record."""
    from teleosand.experiments.session import station_for

    _fitted_preset_file(tmp_path / "presets" / "fitted.toml", 2.5e-9)
    text = resources.files("teleosand.experiments").joinpath("protocols", "ch7-virtual.toml")
    written = text.read_text("utf-8").replace(
        'preset = "thesis-curved"', 'preset = "../presets/fitted.toml"'
    )
    assert "../presets/fitted.toml" in written
    (tmp_path / "study").mkdir()
    path = tmp_path / "study" / "p.toml"
    path.write_text(written, "utf-8")
    monkeypatch.chdir(tmp_path / "presets")  # a working directory the path does not start from
    p = load_protocol(path)
    builtin = load_builtin_protocol()
    assert p.preston.coefficient == 2.5e-9
    assert p.sander == builtin.sander
    assert station_for(p, p.conditions[0]).preston.coefficient == 2.5e-9
    # the record names the values, so that a changed file is a changed protocol
    assert p.to_dict()["preset_values"]["preston"] == 2.5e-9
    assert p.fingerprint != builtin.fingerprint
    _fitted_preset_file(tmp_path / "presets" / "fitted.toml", 2.6e-9)
    assert load_protocol(path).fingerprint != p.fingerprint
    assert "preset_values" not in builtin.to_dict()  # the stored records keep their prints


def test_a_protocol_refuses_a_preset_file_of_another_tool(tmp_path: Any) -> None:
    _fitted_preset_file(tmp_path / "palm.toml", 1e-9, "palm-quarter-sheet")
    data = _data()
    data["preset"] = "palm.toml"
    with pytest.raises(FieldError) as info:
        parse_protocol(data, "p.toml", tmp_path)
    assert info.value.name == "preset"
    assert "round orbital" in str(info.value)
    (tmp_path / "bad.toml").write_text("preston = 1e-9\n", "utf-8")
    data["preset"] = "bad.toml"
    with pytest.raises(FieldError, match=r"^p.toml: preset: .*bad.toml"):
        parse_protocol(data, "p.toml", tmp_path)


def test_a_replaced_preset_cannot_keep_the_one_read() -> None:
    import dataclasses

    from teleosand.errors import InvalidParameterError

    p = load_builtin_protocol()
    with pytest.raises(InvalidParameterError, match="loaded_preset"):
        dataclasses.replace(p, preset="thesis-flat")
    flat = dataclasses.replace(p, preset="thesis-flat", loaded_preset=None)
    assert flat.sander.pad_radius == 0.044
