"""``teleosand curvature``, through the parser that ``add_parsers`` builds."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from pypcd4 import PointCloud

from teleosand.cli import main
from teleosand.geometry.synthetic import DepthCamera, Quadric


def run(*argv: str) -> int:
    return main(list(argv))


@pytest.fixture(scope="module")
def scan_mm(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A noisy scan of the thesis's unconstrained part, written in mm by trimesh."""
    pts = DepthCamera(sigma=0.5e-3).scan(
        Quadric(2.0, 1.33), 0.15, 0.1, rng=np.random.default_rng(0)
    )
    path = tmp_path_factory.mktemp("scans") / "part_mm.ply"
    trimesh.PointCloud(pts * 1e3).export(path)
    return path


def test_prints_curvatures_directions_and_quality(
    scan_mm: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert run("curvature", str(scan_mm), "--at", "0mm,0mm", "--file-unit", "mm") == 0
    out = capsys.readouterr().out
    assert "k1 " in out
    assert "1/m" in out
    assert "normal" in out
    assert "neighbours within 60 mm" in out
    k1 = float(out.split("k1 ")[1].split()[0])
    assert k1 == pytest.approx(2.0, abs=0.05)


def test_json_output(scan_mm: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = run("curvature", str(scan_mm), "--at", "1cm,0mm,0mm", "--file-unit", "mm",
               "--radius", "50mm", "--json")  # fmt: skip
    rec = json.loads(capsys.readouterr().out)
    assert code == 0
    assert rec["ok"] is True
    assert rec["query_m"] == [0.01, 0.0, 0.0]
    assert rec["radius_m"] == 0.05
    assert rec["k1_per_m"] == pytest.approx(2.0, abs=0.08)
    assert rec["k2_per_m"] == pytest.approx(1.33, abs=0.08)
    assert abs(rec["k1_direction"][0]) > 0.99  # k1 along x
    assert rec["quality"]["neighbours"] > 7000
    assert rec["quality"]["residual_m"] == pytest.approx(5e-4, rel=0.2)


def test_figure(scan_mm: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "maps" / "k.png"
    code = run("curvature", str(scan_mm), "--at", "0mm,0mm", "--file-unit", "mm",
               "--figure", str(out), "--spacing", "10mm")  # fmt: skip
    assert code == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "figure" in capsys.readouterr().out


def test_mesh_is_oriented_by_its_normals(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=5, radius=500.0).export(path)
    assert run("curvature", str(path), "--at", "0m,0m,-0.5m", "--file-unit", "mm", "--json") == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["kind"] == "mesh"
    assert rec["k1_per_m"] == pytest.approx(2.0, rel=0.01)  # convex from outside, underneath
    assert rec["normal"] == pytest.approx([0.0, 0.0, -1.0], abs=1e-6)


def test_rejected_estimate_exits_1(scan_mm: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run("curvature", str(scan_mm), "--at", "400mm,0mm", "--file-unit", "mm") == 1
    assert "REJECTED" in capsys.readouterr().out
    assert run("curvature", str(scan_mm), "--at", "400mm,0mm", "--file-unit", "mm",
               "--json") == 1  # fmt: skip
    rec = json.loads(capsys.readouterr().out)
    assert rec["ok"] is False
    assert rec["k1_per_m"] is None
    assert "neighbours" in rec["reason"]


def test_unreadable_files_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    empty = tmp_path / "empty.pcd"
    empty.write_bytes(b"")
    assert run("curvature", str(empty), "--at", "0mm,0mm") == 2
    assert "empty" in capsys.readouterr().err
    assert run("curvature", str(tmp_path / "missing.ply"), "--at", "0mm,0mm") == 2
    assert "no such file" in capsys.readouterr().err


def test_nan_returns_need_drop_invalid(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pts = (
        DepthCamera(sigma=0.0, spacing=2e-3)
        .scan(Quadric(2.0, 1.33), 0.1, 0.1, rng=np.random.default_rng(0))
        .astype(np.float32)
    )
    pts[::50] = np.nan
    path = tmp_path / "organised.pcd"
    PointCloud.from_xyz_points(pts).save(path)
    assert run("curvature", str(path), "--at", "0mm,0mm") == 2
    assert "drop_invalid" in capsys.readouterr().err
    assert run("curvature", str(path), "--at", "0mm,0mm", "--drop-invalid", "--json") == 0
    assert json.loads(capsys.readouterr().out)["k1_per_m"] == pytest.approx(2.0, rel=0.01)


@pytest.mark.parametrize(
    "argv",
    [
        ["--at", "10mm"],
        ["--at", "1kg,0mm"],
        ["--at", "0mm,0mm", "--radius", "3N"],
        ["--at", "nanmm,0mm"],
        ["--at", "0mm,0mm", "--viewpoint", "0mm,0mm"],
        ["--at", "0,0"],
        ["--at", "0mm,0mm", "--radius", "60"],
    ],
)
def test_bad_arguments_are_usage_errors(
    argv: list[str], scan_mm: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        run("curvature", str(scan_mm), *argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("teleosand curvature: argument --")  # one line, no usage dump
    assert err.count("\n") == 1


def test_a_radius_in_metres_is_metres(scan_mm: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # "--radius 60m": the whole 300 mm scan is a speck in that ball, and the fit says so.
    assert run("curvature", str(scan_mm), "--at", "0mm,0mm", "--radius", "60m",
               "--file-unit", "mm", "--json") == 1  # fmt: skip
    assert json.loads(capsys.readouterr().out)["reason"] == "the quadric fit is ill-conditioned"


def test_a_bare_number_is_an_error_that_shows_the_unit(
    scan_mm: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        run("curvature", str(scan_mm), "--at", "0mm,0mm", "--radius", "60")
    assert "the unit is missing: write 60 with one, e.g. '60mm'" in capsys.readouterr().err


def test_a_millimetre_scan_read_as_metres_names_the_unit(
    scan_mm: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # It used to be refused as "too few neighbours within the radius", with no hint.
    assert run("curvature", str(scan_mm), "--at", "0mm,0mm") == 2
    err = capsys.readouterr().err
    assert "it looks like mm" in err
    assert "--file-unit mm" in err
    assert err.count("\n") == 1


def test_a_metre_scan_read_as_millimetres_names_the_unit(
    scan_mm: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    metres = tmp_path / "part_m.ply"
    trimesh.PointCloud(np.asarray(trimesh.load(scan_mm).vertices) * 1e-3).export(metres)
    assert run("curvature", str(metres), "--at", "0mm,0mm", "--file-unit", "mm") == 2
    assert "it looks like m:" in capsys.readouterr().err
    assert run("curvature", str(metres), "--at", "0mm,0mm") == 0


def test_drop_invalid_applies_to_a_mesh_ply(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ball = trimesh.creation.icosphere(subdivisions=5, radius=0.5)
    v = np.array(ball.vertices)
    v[np.argmin(v[:, 2])] = np.nan  # one vertex without a return, far from the query
    path = tmp_path / "ball.ply"
    trimesh.Trimesh(v, ball.faces, process=False).export(path)
    assert run("curvature", str(path), "--at", "0m,0m,0.5m") == 2
    assert "drop_invalid" in capsys.readouterr().err
    assert run("curvature", str(path), "--at", "0m,0m,0.5m", "--drop-invalid", "--json") == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["kind"] == "mesh"
    assert rec["points"] == v.shape[0] - 1
    assert rec["k1_per_m"] == pytest.approx(2.0, rel=0.01)
