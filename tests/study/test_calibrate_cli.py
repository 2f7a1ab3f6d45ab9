"""``teleosand calibrate`` and the coupon file, run as an engineer would."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import teleosand.files
from teleosand.cli import main
from teleosand.errors import FieldError
from teleosand.files.measurement import read_profile
from teleosand.files.presets import Preset, load_preset
from teleosand.files.scenario import load_builtin
from teleosand.study.calibrate import Coupon, calibrate, load_coupons, write_demo

SCENARIOS = Path(teleosand.files.__file__).parent / "scenarios"


def test_demo_then_calibrate_then_use_the_preset(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The demo's coupons (true k_p 1.5e-9, pad 500 kPa) through the command, its preset
    through ``teleosand depth``: the depth there scales with the fitted k_p."""
    assert main(["calibrate", "--demo", str(tmp_path / "demo")]) == 0
    coupons = tmp_path / "demo" / "coupons.toml"
    assert "teleosand calibrate" in capsys.readouterr().out
    out, figures, record = tmp_path / "fitted.toml", tmp_path / "fig", tmp_path / "fit.json"
    args = ["calibrate", str(coupons), "--fit-modulus", "--out", str(out), "--figures",
            str(figures), "--json", str(record)]  # fmt: skip
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "k_p" in text
    assert "pad modulus" in text
    rec = json.loads(record.read_text(encoding="utf-8"))
    lo, hi = rec["preston_interval"]
    assert lo < 1.5e-9 < hi
    elo, ehi = rec["modulus_interval_Pa"]
    assert elo < 500e3 < ehi
    assert len(rec["coupons"]) == 4
    assert sorted(p.name for p in figures.iterdir()) == [
        "calibration-modulus.png", "calibration-residuals.png",
    ]  # fmt: skip
    fitted = load_preset(out)
    assert fitted.preston.coefficient == rec["preston_m_s2_per_kg"]
    assert fitted.tool.pad_modulus == rec["modulus_Pa"]
    # the same fit from the library, from the files the demo wrote
    file = load_coupons(coupons)
    cal = calibrate(file.coupons, fit_modulus=True, position_error=file.position_error)
    assert cal.preston == rec["preston_m_s2_per_kg"]
    depths = []
    for preset in ("thesis-curved", str(out)):
        law = ["depth", "--force", "10N", "--speed", "0.1m/s", "--preset", preset, "--json"]
        assert main(law) == 0
        depths.append(json.loads(capsys.readouterr().out)["depth_m"])
    assert depths[1] / depths[0] == pytest.approx(cal.preston / 1.362e-9, rel=1e-9)


def test_the_coupon_file_reads_overrides_and_measurements(tmp_path: Path) -> None:
    path = write_demo(tmp_path, seed=3)
    file = load_coupons(path)
    assert file.position_error == 5e-4
    assert [c.name for c in file.coupons] == [f"coupon {i}" for i in range(1, 5)]
    assert file.coupons[3].scenario.strategy.label == "constant force 25 N"
    profile = read_profile(tmp_path / "coupon-2.csv")
    assert np.array_equal(file.coupons[1].profile.depth, profile.depth)
    assert file.coupons[1].profile.resolution == pytest.approx(2e-6, rel=1e-12)


@pytest.mark.parametrize(
    ("edit", "field", "fragment"),
    [
        (("scenario = \"table41-full-force\"", "scenario = \"nope\""), "coupon[2].scenario",
         "built-in scenario"),
        (("measurement = \"coupon-1.csv\"", "measurement = \"gone.csv\""),
         "coupon[0].measurement", "readable"),
        (("set = [\"strategy.force=25N\"]", "set = \"strategy.force=25N\""), "coupon[3].set",
         "list"),
        (("name = \"coupon 1\"", "nmae = \"coupon 1\""), "coupon[0].nmae", "did you mean"),
        (('position_error = "0.5mm"', "position_error = 0.5"), "position_error",
         "unit is missing"),
    ],
)  # fmt: skip
def test_bad_coupon_files_name_the_field(
    tmp_path: Path, edit: tuple[str, str], field: str, fragment: str
) -> None:
    path = write_demo(tmp_path)
    text = path.read_text(encoding="utf-8")
    assert edit[0] in text
    path.write_text(text.replace(edit[0], edit[1], 1), encoding="utf-8")
    with pytest.raises(FieldError) as info:
        load_coupons(path)
    assert info.value.name == field
    assert fragment in str(info.value)


def test_the_command_refuses_what_it_cannot_do(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    empty = tmp_path / "empty.toml"
    empty.write_text('position_error = "0.5mm"\n', encoding="utf-8")
    assert main(["calibrate", str(empty)]) == 2
    assert "[[coupon]]" in capsys.readouterr().err
    assert main(["calibrate"]) == 2
    err = capsys.readouterr().err
    assert "--demo" in err
    assert "None" not in err  # says the file is missing, not a Python value
    path = write_demo(tmp_path)
    assert main(["calibrate", str(path), "--modulus-min", "100kPa"]) == 2
    assert "--fit-modulus" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["calibrate", str(path), "--level", "95"])
    assert info.value.code == 2


def test_a_coupon_file_names_a_scenario_file_that_names_a_preset_file(tmp_path: Path) -> None:
    """Paths chain: the coupon file's scenario beside it, the scenario's preset beside that;
    a coupon sanded by the fitted preset's controller fits the same k_p back."""
    demo = write_demo(tmp_path / "demo")
    file = load_coupons(demo)
    cal = calibrate(file.coupons, fit_modulus=True, position_error=file.position_error)
    cal.write_preset(tmp_path / "presets" / "fitted.toml")
    text = (SCENARIOS / "table41-full-force.toml").read_text(encoding="utf-8")
    text = text.replace('preset = "thesis-curved"', 'preset = "../presets/fitted.toml"')
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "mine.toml").write_text(text, encoding="utf-8")
    (tmp_path / "coupons.toml").write_text(
        '[[coupon]]\nscenario = "runs/mine.toml"\nmeasurement = "demo/coupon-3.csv"\n',
        encoding="utf-8",
    )
    mine = load_coupons(tmp_path / "coupons.toml")
    [coupon] = mine.coupons
    assert coupon.scenario.preset.name == "fitted"
    assert coupon.scenario.preset.preston.coefficient == cal.preston
    assert coupon.scenario.preset.tool.pad_modulus == cal.modulus
    # the fitted preset's tool is the one that runs: the same as the built-in scenario with
    # its pad's modulus replaced by the fitted one (constant force: k_p given is irrelevant)
    s = load_builtin("table41-full-force")
    tool = dataclasses.replace(s.preset.tool, pad_modulus=cal.modulus)
    same = dataclasses.replace(s, preset=Preset("x", "", tool, s.preset.preston))
    by_hand = calibrate([Coupon(same, coupon.profile)], position_error=5e-4)
    assert calibrate(mine.coupons, position_error=5e-4).preston == pytest.approx(
        by_hand.preston, rel=1e-12
    )
