"""Measured removal files: centreline CSVs in any length unit, and every bad input named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.errors import FieldError, FileFormatError, InvalidInputError, ScanError
from teleosand.files.measurement import (
    read_profile,
    read_scan_difference,
    scan_difference,
    scan_difference_map,
    write_profile,
)
from teleosand.geometry.registration import RigidTransform
from teleosand.geometry.synthetic import surface_of
from teleosand.parts import ConstantCurvaturePart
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


def test_a_spreadsheet_export_with_a_byte_order_mark_reads(tmp_path: Path) -> None:
    path = tmp_path / "excel.csv"
    path.write_text("\ufeffx [cm],depth [mil]\r\n-1,1\r\n1,2\r\n", encoding="utf-8")
    p = read_profile(path)
    assert p.x.tolist() == [-0.01, 0.01]
    assert p.depth.tolist() == pytest.approx([2.54e-5, 5.08e-5], rel=1e-15)


def test_a_spreadsheet_that_quotes_text_and_writes_empty_cells_reads(tmp_path: Path) -> None:
    # as LibreOffice writes it with "quote all text cells", with a third column used for a
    # note elsewhere in the sheet, an empty row and the empty row at the end
    path = tmp_path / "sheet.csv"
    path.write_bytes(
        b'"Position (in)","Depth (in)",\r\n'
        b"-1.25,0.0005,\r\n"
        b",,\r\n"
        b'"0",0.0004,\r\n'
        b'1.25,"0.0006",\r\n'
        b",,\r\n"
    )
    p = read_profile(path)
    assert p.x.tolist() == pytest.approx([-1.25 * INCH, 0.0, 1.25 * INCH], rel=1e-15)
    assert p.depth.tolist() == pytest.approx([5e-4 * INCH, 4e-4 * INCH, 6e-4 * INCH], rel=1e-15)


def test_a_micrometre_typed_with_the_greek_mu_reads(tmp_path: Path) -> None:
    # U+03BC, what a Greek keyboard and most fonts' "mu" give, beside U+00B5, the micro sign;
    # the two look alike, and the error listed the one beside the other as not allowed
    greek = read_profile(_write(tmp_path, "x (mm),depth (\u03bcm)\n-5,10\n5,12\n", "g.csv"))
    micro = read_profile(_write(tmp_path, "x (mm),depth (\u00b5m)\n-5,10\n5,12\n", "m.csv"))
    assert greek.depth.tolist() == micro.depth.tolist() == [1e-05, 1.2e-05]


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


@settings(max_examples=60, deadline=None)
@given(
    x=st.lists(
        st.floats(-10.0, 10.0, allow_nan=False, allow_subnormal=False),
        min_size=2,
        max_size=20,
        unique=True,
    ),
    depth=st.floats(-1e-3, 1e-3, allow_nan=False, allow_subnormal=False),
)
def test_any_profile_comes_back_from_its_file(x: list[float], depth: float) -> None:
    import tempfile

    profile = MeasuredProfile(x, np.linspace(-depth, depth, len(x)) ** 2 + depth)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "p.csv"
        write_profile(path, profile)
        back = read_profile(path)
    np.testing.assert_allclose(back.x, profile.x, rtol=4e-16, atol=1e-300)
    np.testing.assert_allclose(back.depth, profile.depth, rtol=4e-16, atol=1e-300)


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
        ("x [mm],depth [um],note\n0,1,a\n", 1, "a header naming two comma-separated"),
        ("x [mm]\tdepth [um]\n0\t1\n", 1, "a header naming two comma-separated"),
        (
            "position (mm);depth (mm)\n-12,5;0,0102\n",
            1,
            "columns separated by ';', as a spreadsheet writes them where the decimal sign is "
            "a comma: save as CSV with ',' between the columns and '.' as the decimal sign",
        ),
        ("x [mm],speed [mm]\n0,1\n", 1, "the removal (depth or removed)"),
        ("x [mm],x [um]\n0,1\n", 1, "each once"),
        ("x [mm],depth [um]\n0,1\n1,abc\n", 3, "a number (the unit is the column's)"),
        ("x [mm],depth [um]\n0,1\nnan,2\n", 3, "a finite number"),
        ("x [mm],depth [um]\n0,1\n1,inf\n", 3, "a finite number"),
        ("x [mm],depth [um]\n0,1\n1_000,2\n", 3, "a decimal number"),
        ("x [mm],depth [um]\n0,1\n1\n", 3, "two cells separated by a comma"),
        ("x [mm],depth [um]\n0,1\n1,\n", 3, "a number (the unit is the column's)"),
        ("x [mm],depth [um]\n0,1\n,2\n", 3, "a number (the unit is the column's)"),
        ('x [mm],depth [um]\n0,1\n1,"2,5"\n', 3, "a number (the unit is the column's)"),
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


# ---------------------------------------------------------------- two scans

PART = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33)


def _removal(x: np.ndarray) -> np.ndarray:
    """A removal profile with the ends' dip and a bump, m."""
    return 12e-6 * (1.0 + 0.3 * np.cos(2 * np.pi * x / 0.08)) * np.exp(-((x / 0.1) ** 6))


def _surface_points(
    rng: np.random.Generator, step: float, removal: bool, sigma: float
) -> np.ndarray:
    """Points of the part's top on a jittered grid of ``step``, lowered along the normal by
    the removal if asked, with ``sigma`` of noise in z."""
    surf = surface_of(PART)
    gx, gy = np.meshgrid(np.arange(-0.12, 0.12, step), np.arange(-0.008, 0.008, step))
    x = gx.ravel() + rng.uniform(-0.4, 0.4, gx.size) * step
    y = gy.ravel() + rng.uniform(-0.4, 0.4, gx.size) * step
    z, zx, zy, *_ = surf.derivatives(x, y)
    p = np.column_stack([x, y, z])
    if removal:
        n = np.column_stack([-zx, -zy, np.ones_like(z)])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        p -= _removal(x)[:, None] * n
    p[:, 2] += rng.normal(0.0, sigma, x.size)
    return p


@pytest.mark.parametrize(("sigma", "rms", "largest"), [(0.0, 1e-8, 3e-8), (1e-6, 0.4e-6, 1.2e-6)])
def test_the_difference_of_two_scans_recovers_the_removal_along_the_normal(
    sigma: float, rms: float, largest: float
) -> None:
    # 1 um of noise over the ~80 points of the coarser scan in each 4 x 6 mm fit: ~0.25 um.
    # Without noise, 1e-8 m holds only along the normal: the heights' difference is
    # 1/cos(slope) more, 1.6 % (0.13 um) at x = 90 mm on this 2/m part.
    rng = np.random.default_rng(11)
    before = _surface_points(rng, 0.4e-3, False, sigma)
    after = _surface_points(rng, 0.55e-3, True, sigma)  # another sampling
    p = scan_difference(before, after, spacing=2e-3, band=3e-3)
    assert -0.121 < p.x.min() < -0.116
    assert 0.116 < p.x.max() < 0.121
    assert np.allclose(np.diff(p.x), 2e-3)
    error = p.depth - _removal(p.x)
    assert float(np.sqrt(np.mean(error**2))) < rms
    assert float(np.abs(error).max()) < largest


def test_the_map_of_two_scans_recovers_a_removal_that_varies_across_the_part() -> None:
    rng = np.random.default_rng(12)
    surf = surface_of(PART)

    def removal(x: np.ndarray, y: np.ndarray) -> np.ndarray:  # more on the +y side
        return _removal(x) * (1.0 + 20.0 * y)

    scans = []
    for step, removed in ((0.4e-3, False), (0.5e-3, True)):
        gx, gy = np.meshgrid(np.arange(-0.06, 0.06, step), np.arange(-0.02, 0.02, step))
        x = gx.ravel() + rng.uniform(-0.4, 0.4, gx.size) * step
        y = gy.ravel() + rng.uniform(-0.4, 0.4, gx.size) * step
        z, zx, zy, *_ = surf.derivatives(x, y)
        p = np.column_stack([x, y, z])
        if removed:
            n = np.column_stack([-zx, -zy, np.ones_like(z)])
            p -= removal(x, y)[:, None] * n / np.linalg.norm(n, axis=1, keepdims=True)
        scans.append(p)
    m = scan_difference_map(*scans, spacing=4e-3)
    assert m.depth.shape == (m.y.size, m.x.size) == (10, 30)  # -60..56 mm, -20..16 mm
    assert np.isfinite(m.depth).all()
    gx, gy = np.meshgrid(m.x, m.y)
    assert np.abs(m.depth - removal(gx, gy)).max() < 1e-8
    # The centreline row is what scan_difference gives along y = 0.
    line = scan_difference(*scans, spacing=4e-3, band=4e-3)
    row = m.depth[int(np.argmin(np.abs(m.y)))]
    np.testing.assert_allclose(line.depth, row[np.isin(m.x, line.x)], atol=1e-8)


def test_scans_registered_by_fiducials_and_a_transform_from_a_coupon_file(
    tmp_path: Path,
) -> None:
    trimesh = pytest.importorskip("trimesh")
    rng = np.random.default_rng(5)
    before = _surface_points(rng, 0.5e-3, False, 1e-6)
    after = _surface_points(rng, 0.6e-3, True, 1e-6)
    # The after scan seen 0.4 deg tilted and 0.7 mm off: four fiducials on the fixture fix it.
    pose = RigidTransform.from_euler("xyz", [0.4, -0.2, 0.3], [7e-4, -3e-4, 2e-4], degrees=True)
    marks = np.array([[-0.14, -0.05, -0.02], [0.14, -0.05, -0.02], [0.14, 0.05, -0.02],
                      [-0.14, 0.05, 0.0]])  # fmt: skip
    seen = pose.apply(marks) + rng.normal(0.0, 0.5e-6, marks.shape)
    # The before scan in a scanner frame a known transform takes back.
    scanner = RigidTransform.from_euler("xyz", [180.0, 0.0, 25.0], [0.1, 0.02, 0.5], degrees=True)
    trimesh.PointCloud(scanner.apply(before) * 1e3).export(tmp_path / "before.ply")
    trimesh.PointCloud(pose.apply(after) * 1e3).export(tmp_path / "after.ply")
    back = scanner.inverse()
    from scipy.spatial.transform import Rotation

    angles = Rotation.from_matrix(back.rotation).as_euler("xyz", degrees=True)
    lines = [
        'spacing = "2mm"',
        'band = "3mm"',
        "[before]",
        'file = "before.ply"',
        'unit = "mm"',
        "[before.transform]",
        f"rotation = {[f'{a:.12f}deg' for a in angles]}",
        f"translation = {[f'{v * 1e3:.9f}mm' for v in back.translation]}",
        "[after]",
        'file = "after.ply"',
        'unit = "mm"',
    ]
    for a, b in zip(seen, marks, strict=True):
        lines += [
            "[[after.fiducials]]",
            f"scan = {[f'{v * 1e3:.6f}mm' for v in a]}",
            f"part = {[f'{v * 1e3:.6f}mm' for v in b]}",
        ]
    coupon = tmp_path / "coupon.toml"
    coupon.write_text("\n".join(lines) + "\n")
    p = read_scan_difference(coupon)
    error = p.depth - _removal(p.x)
    assert float(np.sqrt(np.mean(error**2))) < 0.45e-6
    assert float(np.abs(error).max()) < 1.5e-6
    assert p.source == str(coupon)
    # Without the fiducials, the offset alone reads as tens of micrometres of removal.
    coupon.write_text("\n".join(lines[:-12]) + "\n")
    wrong = read_scan_difference(coupon)
    assert float(np.abs(wrong.depth - _removal(wrong.x)).max()) > 20e-6


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ('[before]\nfile = "b.ply"\n', "after = None"),
        ('spasing = "2mm"\n[before]\nfile = "b.ply"\n[after]\nfile = "a.ply"\n', "spacing"),
        ('[before]\nfile = "nothere.ply"\n[after]\nfile = "a.ply"\n', "no such file"),
        ('[before]\nfile = "b.ply"\nunit = "ft"\n[after]\nfile = "a.ply"\n', "one of 'm'"),
    ],
)
def test_a_bad_coupon_file_names_the_key(tmp_path: Path, text: str, says: str) -> None:
    trimesh = pytest.importorskip("trimesh")
    rng = np.random.default_rng(0)
    for name in ("b.ply", "a.ply"):
        trimesh.PointCloud(_surface_points(rng, 2e-3, False, 0.0)).export(tmp_path / name)
    coupon = _write(tmp_path, text, "coupon.toml")
    with pytest.raises(FieldError) as info:
        read_scan_difference(coupon)
    assert str(info.value).startswith(f"{coupon}: ")
    assert says in str(info.value)


def test_scans_that_do_not_overlap_are_refused() -> None:
    rng = np.random.default_rng(1)
    before = _surface_points(rng, 1e-3, False, 0.0)
    after = before + np.array([0.3, 0.0, 0.0])
    with pytest.raises(ScanError, match="scans that overlap along the centreline"):
        scan_difference(before, after)
