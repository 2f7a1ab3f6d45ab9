"""Readers, tested on files the libraries themselves write (trimesh, pypcd4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from pypcd4 import Encoding, PointCloud

from teleosand.geometry import ScanError, ScanFormatError, read_mesh, read_points


@pytest.fixture
def cloud() -> np.ndarray:
    rng = np.random.default_rng(7)
    return rng.uniform(-0.1, 0.1, (500, 3))


def test_ply_point_cloud_round_trips(tmp_path: Path, cloud: np.ndarray) -> None:
    path = tmp_path / "scan.ply"
    trimesh.PointCloud(cloud).export(path)
    assert read_points(path) == pytest.approx(cloud, abs=1e-7)  # trimesh writes float32
    assert read_points(path, scale=1e-3) == pytest.approx(cloud * 1e-3, abs=1e-10)


@pytest.mark.parametrize("encoding", [Encoding.ASCII, Encoding.BINARY, Encoding.BINARY_COMPRESSED])
def test_pcd_round_trips(tmp_path: Path, cloud: np.ndarray, encoding: Encoding) -> None:
    path = tmp_path / "scan.pcd"
    PointCloud.from_xyz_points(cloud.astype(np.float32)).save(path, encoding=encoding)
    got = read_points(path)
    assert got.dtype == np.float64
    assert got == pytest.approx(cloud, abs=1e-7)  # stored as float32


def test_pcd_with_extra_fields_reads_x_y_z(tmp_path: Path, cloud: np.ndarray) -> None:
    path = tmp_path / "scan.pcd"
    data = np.column_stack([cloud, np.arange(500.0)]).astype(np.float32)
    PointCloud.from_xyzi_points(data).save(path)
    assert read_points(path) == pytest.approx(cloud, abs=1e-7)


@pytest.mark.parametrize("suffix", [".ply", ".stl", ".obj"])
def test_meshes_round_trip(tmp_path: Path, suffix: str) -> None:
    ball = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    path = tmp_path / f"part{suffix}"
    ball.export(path)
    mesh = read_mesh(path)
    # STL stores triangles, not shared vertices: compare the triangles themselves.
    want = np.sort(ball.vertices[ball.faces].reshape(-1, 9), axis=0)
    got = np.sort(mesh.vertices[mesh.faces].reshape(-1, 9), axis=0)
    assert got == pytest.approx(want, abs=1e-6)
    assert read_points(path).shape[1] == 3
    normals = mesh.vertex_normals()
    outward = np.sum(normals * mesh.vertices, axis=1)
    assert np.all(outward > 0)  # the winding survived the file


def test_mesh_in_millimetres(tmp_path: Path) -> None:
    box = trimesh.creation.box(extents=(100.0, 50.0, 10.0))
    box.export(tmp_path / "box.stl")
    mesh = read_mesh(tmp_path / "box.stl", scale=1e-3)
    assert np.ptp(mesh.vertices, axis=0) == pytest.approx([0.1, 0.05, 0.01])


@pytest.mark.parametrize("suffix", [".ply", ".pcd", ".stl", ".obj"])
def test_empty_files_raise(tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    with pytest.raises(ScanFormatError, match="empty"):
        read_points(path)


@pytest.mark.parametrize("suffix", [".ply", ".pcd", ".stl", ".obj"])
@pytest.mark.parametrize(
    "content",
    [b"this is not a scan\n1 2 3\n", b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4],
    ids=["text", "png"],
)
def test_files_of_the_wrong_format_raise(tmp_path: Path, suffix: str, content: bytes) -> None:
    path = tmp_path / f"bad{suffix}"
    path.write_bytes(content)
    with pytest.raises(ScanFormatError, match=str(path.name)):
        read_points(path)


def test_a_pcd_written_as_ply_raises(tmp_path: Path, cloud: np.ndarray) -> None:
    pcd = tmp_path / "scan.pcd"
    PointCloud.from_xyz_points(cloud.astype(np.float32)).save(pcd)
    ply = tmp_path / "scan.ply"
    ply.write_bytes(pcd.read_bytes())
    with pytest.raises(ScanFormatError, match=r"scan\.ply"):
        read_points(ply)


def test_pcd_without_coordinates_raises(tmp_path: Path) -> None:
    path = tmp_path / "rgb.pcd"
    PointCloud.from_points(np.ones((10, 1), np.float32), ("intensity",), (np.float32,)).save(path)
    with pytest.raises(ScanFormatError, match="x, y, z"):
        read_points(path)


def test_unsupported_and_missing_files_raise(tmp_path: Path) -> None:
    (tmp_path / "scan.xyz").write_text("0 0 0\n")
    with pytest.raises(ScanFormatError, match=r"unsupported format \.xyz; supported: \.ply"):
        read_points(tmp_path / "scan.xyz")
    with pytest.raises(ScanFormatError, match="no such file"):
        read_points(tmp_path / "missing.ply")
    with pytest.raises(ScanFormatError, match="unsupported"):
        read_mesh(tmp_path / "scan.pcd")  # a PCD holds no mesh


def test_point_cloud_is_no_mesh(tmp_path: Path, cloud: np.ndarray) -> None:
    path = tmp_path / "scan.ply"
    trimesh.PointCloud(cloud).export(path)
    with pytest.raises(ScanFormatError, match="no triangles"):
        read_mesh(path)


def test_nan_returns_raise_or_are_dropped(tmp_path: Path, cloud: np.ndarray) -> None:
    organised = cloud.astype(np.float32)
    organised[[3, 10, 11]] = np.nan  # no-return pixels of an organised depth cloud
    path = tmp_path / "organised.pcd"
    PointCloud.from_xyz_points(organised).save(path)
    with pytest.raises(ScanError, match="3 non-finite points of 500"):
        read_points(path)
    kept = read_points(path, drop_invalid=True)
    assert kept.shape == (497, 3)
    nothing = tmp_path / "nothing.pcd"
    PointCloud.from_xyz_points(np.full((4, 3), np.nan, np.float32)).save(nothing)
    with pytest.raises(ScanError, match="no finite point"):
        read_points(nothing, drop_invalid=True)


def test_an_ascii_stl_with_a_byte_that_is_not_utf8_reads(tmp_path: Path) -> None:
    # trimesh decodes such a file with charset-normalizer, which the `scan` extra declares.
    box = trimesh.creation.box(extents=(0.1, 0.05, 0.01))
    text = trimesh.exchange.stl.export_stl_ascii(box).replace("solid", "solid caf\xe9", 1)
    path = tmp_path / "latin1.stl"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(UnicodeDecodeError):
        path.read_bytes().decode("utf-8")
    mesh = read_mesh(path)
    assert mesh.faces.shape == (12, 3)
    assert np.ptp(mesh.vertices, axis=0) == pytest.approx([0.1, 0.05, 0.01])


def test_drop_invalid_drops_a_meshs_invalid_vertices_and_their_triangles(
    tmp_path: Path,
) -> None:
    ball = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    v = np.array(ball.vertices)
    v[[0, 7]] = np.nan
    path = tmp_path / "holes.ply"
    trimesh.Trimesh(v, ball.faces, process=False).export(path)
    with pytest.raises(ScanError, match="2 non-finite vertices of 162"):
        read_mesh(path)
    mesh = read_mesh(path, drop_invalid=True)
    assert mesh.vertices.shape == (160, 3)
    assert np.isfinite(mesh.vertices).all()
    used = np.isin(np.arange(ball.faces.shape[0]), np.nonzero(np.isin(ball.faces, [0, 7]))[0])
    assert mesh.faces.shape == (int((~used).sum()), 3)
    # The kept triangles are the same triangles as before, vertex for vertex.
    assert mesh.vertices[mesh.faces] == pytest.approx(ball.vertices[ball.faces[~used]])
    assert read_points(path, drop_invalid=True).shape == (160, 3)
