"""Measured removal files: centreline CSVs in any length unit, and every bad input named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from teleosand.errors import FieldError, FileFormatError, InvalidInputError
from teleosand.files.measurement import read_profile, write_profile
from teleosand.sim.measured import MeasuredProfile

INCH = 0.0254


def _write(tmp_path: Path, text: str, name: str = "coupon.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_a_drop_indicator_file_in_inches(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "# coupon 1, constant force (written by hand)\n"
        "# resolution: 0.0001in\n"
        "\n"
        "position (in),depth (in)\n"
        "1.5, 0.0004\n"
        "-1.5,0.0006\n"
        "  0 ,0.0003\n",
    )
    p = read_profile(path)
    assert p.x.tolist() == pytest.approx([-1.5 * INCH, 0.0, 1.5 * INCH], rel=1e-15)
    assert p.depth.tolist() == pytest.approx([6e-4 * INCH, 3e-4 * INCH, 4e-4 * INCH], rel=1e-15)
    assert p.resolution == pytest.approx(2.54e-6, rel=1e-15)
    assert p.source == str(path)


def test_a_profilometer_file_in_mm_and_um_columns_swapped(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "# source: profilometer, coupon 7\nremoved [um],x [mm]\n12.5,-100\n10,0\n11.25,100\n",
    )
    p = read_profile(path)
    assert p.x.tolist() == [-0.1, 0.0, 0.1]
    assert p.depth.tolist() == pytest.approx([12.5e-6, 10e-6, 11.25e-6], rel=1e-15)
    assert p.resolution is None
    assert p.source == "profilometer, coupon 7"


@pytest.mark.parametrize("resolution", [None, 2.54e-6])
def test_write_then_read_gives_the_profile_back(tmp_path: Path, resolution: float | None) -> None:
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(-0.12, 0.12, 40))
    depth = rng.uniform(-1e-6, 30e-6, 40)
    profile = MeasuredProfile(x, depth, resolution=resolution, source="synthetic\ncoupon")
    path = tmp_path / "round.csv"
    write_profile(path, profile)
    back = read_profile(path)
    np.testing.assert_allclose(back.x, profile.x, rtol=1e-15, atol=1e-20)
    np.testing.assert_allclose(back.depth, profile.depth, rtol=1e-15, atol=1e-22)
    if resolution is None:
        assert back.resolution is None
    else:
        assert back.resolution == pytest.approx(resolution, rel=1e-15)
    assert back.source == "synthetic coupon"


def _error(path: Path) -> InvalidInputError:
    with pytest.raises(InvalidInputError) as info:
        read_profile(path)
    return info.value


@pytest.mark.parametrize(
    ("text", "line", "says"),
    [
        ("x,depth [um]\n0,1\n1,2\n", 1, "'x [mm]' (the unit is missing)"),
        ("x [mm],depth [furlong]\n0,1\n1,2\n", 1, "a length unit, one of m, mm, um"),
        ("x [mm],height [mm]\n0,1\n1,2\n", 1, "the surface before sanding minus the surface"),
        ("x [mm],depth [um],note\n0,1,a\n", 1, "a header naming two columns"),
        ("x [mm],speed [mm]\n0,1\n", 1, "the removal (depth or removed)"),
        ("x [mm],x [um]\n0,1\n", 1, "each once"),
        ("x [mm],depth [um]\n0,1\n1,abc\n", 3, "a number (the unit is the column's)"),
        ("x [mm],depth [um]\n0,1\nnan,2\n", 3, "a finite number"),
        ("x [mm],depth [um]\n0,1\n1,inf\n", 3, "a finite number"),
        ("x [mm],depth [um]\n0,1\n1\n", 3, "two cells separated by a comma"),
        ("x [mm],depth [um]\n0,1\n5,2\n0.0,3\n", 4, "line 2 has the same position"),
        ("# resolution: 0.0001\nx [mm],depth [um]\n0,1\n1,2\n", 1, "the unit is missing"),
        ("# resolution: -1um\nx [mm],depth [um]\n0,1\n1,2\n", 1, "a length > 0"),
    ],
)
def test_a_bad_cell_or_header_is_named_with_file_line_and_column(
    tmp_path: Path, text: str, line: int, says: str
) -> None:
    path = _write(tmp_path, text)
    err = _error(path)
    assert isinstance(err, FieldError)
    assert str(err).startswith(f"{path}: line {line}: ")
    assert says in str(err)


def test_the_column_is_named_in_a_cell_error(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, "x [mm],depth [um]\n0,1\n1,1..2\n"))
    assert isinstance(err, FieldError)
    assert err.name == "column 'depth [um]'"
    assert err.value == "1..2"


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("", "the file is empty"),
        ("# only a comment\n\n", "the file is only comments"),
        ("x [mm],depth [um]\n", "0 reading(s) below the header"),
        ("x [mm],depth [um]\n0,1\n", "1 reading(s) below the header"),
    ],
)
def test_an_empty_or_short_file_is_refused(tmp_path: Path, text: str, says: str) -> None:
    path = _write(tmp_path, text)
    err = _error(path)
    assert isinstance(err, FileFormatError)
    assert str(err).startswith(f"{path}: ")
    assert says in str(err)


def test_a_missing_file_is_a_field_error(tmp_path: Path) -> None:
    err = _error(tmp_path / "nowhere.csv")
    assert isinstance(err, FieldError)
    assert "a readable file" in str(err)
