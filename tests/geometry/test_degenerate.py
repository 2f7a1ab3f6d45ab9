"""Degenerate input gives a clear error or a rejected estimate, never a silent curvature."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from teleosand.errors import InvalidParameterError
from teleosand.geometry import (
    CurvatureEstimate,
    Mesh,
    MeshCurvature,
    PointCloudCurvature,
    ScanError,
    curvature_at,
    mesh_curvature_at,
)
from teleosand.geometry.synthetic import Quadric

from .conftest import grid_cloud


def assert_rejected(e: CurvatureEstimate, words: str) -> None:
    assert not e.ok
    assert words in e.reason
    assert math.isnan(e.k1)
    assert math.isnan(e.k2)
    assert np.isnan(e.k1_direction).all()
    assert np.isnan(e.k2_direction).all()


def test_too_few_neighbours_is_rejected() -> None:
    cloud = grid_cloud(Quadric(2.0, 1.0), half=0.01, spacing=5e-3)  # 25 points
    assert_rejected(curvature_at(cloud, (0, 0, 0), radius=0.006), "too few neighbours")
    e = curvature_at(cloud, (0, 0, 0), radius=0.006, min_neighbours=4)
    assert e.neighbours == 5  # the floor of 6 stays: five points cannot fix six unknowns
    assert_rejected(e, "too few")


def test_query_far_from_the_scan_is_rejected() -> None:
    cloud = grid_cloud(Quadric(2.0, 1.0), half=0.05, spacing=2e-3)
    assert_rejected(curvature_at(cloud, (1.0, 0.0, 0.0)), "too few neighbours")


def test_collinear_points_are_rejected() -> None:
    t = np.linspace(-0.05, 0.05, 500)
    line = np.column_stack([t, 0.5 * t, -(t**2)])
    assert_rejected(curvature_at(line, (0, 0, 0), radius=0.04), "along a line")
    # A line with noise across it is still a line, not a surface.
    rng = np.random.default_rng(0)
    noisy = line + rng.normal(0.0, 2e-4, line.shape)
    assert_rejected(curvature_at(noisy, (0, 0, 0), radius=0.04), "along a line")


def test_two_scan_lines_are_rejected_as_ill_conditioned() -> None:
    # Two parallel lines span a plane, but v takes two values: v^2 is the constant's twin.
    t = np.linspace(-0.04, 0.04, 400)
    pts = np.vstack([np.column_stack([t, np.full_like(t, y), -(t**2)]) for y in (-0.01, 0.01)])
    assert_rejected(curvature_at(pts, (0, 0, 0), radius=0.05), "ill-conditioned")


def test_identical_points_are_rejected() -> None:
    pts = np.zeros((100, 3))
    assert_rejected(curvature_at(pts, (0, 0, 0)), "along a line")


def test_nan_points_raise_naming_the_first() -> None:
    cloud = grid_cloud(Quadric(2.0, 1.0), half=0.02, spacing=2e-3)
    cloud[37, 1] = np.nan
    with pytest.raises(ScanError, match=r"1 non-finite points \(first at index 37\)"):
        PointCloudCurvature(cloud)
    cloud[37, 1] = np.inf
    with pytest.raises(ScanError, match="drop_invalid"):
        curvature_at(cloud, (0, 0, 0))


@pytest.mark.parametrize(
    ("points", "words"),
    [
        (np.zeros((0, 3)), "empty cloud"),
        (np.zeros((10, 2)), "shape"),
        (np.zeros(3), "shape"),
        ("not points", "array"),
    ],
)
def test_unusable_point_arrays_raise(points: object, words: str) -> None:
    with pytest.raises(ScanError, match=words):
        PointCloudCurvature(points)


@pytest.mark.parametrize("query", [(0.0, 0.0), (0.0, np.nan, 0.0), (np.inf, 0.0, 0.0)])
def test_bad_queries_raise(query: tuple[float, ...]) -> None:
    est = PointCloudCurvature(grid_cloud(Quadric(2.0, 1.0), half=0.02, spacing=2e-3))
    with pytest.raises(ScanError, match="query"):
        est.at(query)


@pytest.mark.parametrize(
    ("option", "value"),
    [("radius", 0.0), ("radius", -1.0), ("radius", math.nan), ("max_residual", -1e-3),
     ("max_curvature_std", 0.0), ("viewpoint", (0.0, 1.0))],
)  # fmt: skip
def test_bad_options_raise(option: str, value: object) -> None:
    cloud = grid_cloud(Quadric(2.0, 1.0), half=0.02, spacing=2e-3)
    with pytest.raises(InvalidParameterError, match=option):  # ScanError is one
        PointCloudCurvature(cloud, **{option: value})  # type: ignore[arg-type]


def test_a_step_in_the_surface_is_rejected_by_its_residual() -> None:
    # The default limit (10 mm) catches gross failures only; a caller who knows the camera
    # sets it to a few times the noise. A 30 mm step leaves a residual of 7 mm.
    cloud = grid_cloud(Quadric(0.0, 0.0), half=0.08, spacing=1e-3)
    cloud[cloud[:, 0] > 0, 2] += 0.03
    e = curvature_at(cloud, (0, 0, 0.015), radius=0.06, max_residual=5e-3)
    assert_rejected(e, "residual")
    assert e.residual == pytest.approx(7.3e-3, rel=0.05)
    assert_rejected(curvature_at(cloud, (0, 0, 0.015), radius=0.06, max_residual=1e-3), "resid")


def test_large_standard_error_is_rejected_when_a_limit_is_set() -> None:
    rng = np.random.default_rng(1)
    cloud = grid_cloud(Quadric(2.0, 1.0), half=0.05, spacing=1e-3)
    cloud[:, 2] += rng.normal(0.0, 2e-3, cloud.shape[0])
    loose = curvature_at(cloud, (0, 0, 0), radius=0.03)
    assert loose.ok
    assert loose.k1_std > 0.2
    strict = curvature_at(cloud, (0, 0, 0), radius=0.03, max_curvature_std=0.1)
    assert_rejected(strict, "standard error")
    assert strict.k1_std == loose.k1_std  # the figures stay for the caller to see


def test_query_beyond_the_edge_of_the_scan_is_rejected() -> None:
    cloud = grid_cloud(Quadric(2.0, 1.0), half=0.1, spacing=1e-3)
    inside = curvature_at(cloud, (0.1, 0.0, -0.01), radius=0.04)  # on the edge: half a disk
    assert inside.ok
    assert inside.offset == pytest.approx(0.34, abs=0.02)
    beyond = curvature_at(cloud, (0.11, 0.0, -0.012), radius=0.04)
    assert_rejected(beyond, "edge of the scan")


def test_edge_on_view_is_rejected() -> None:
    cloud = grid_cloud(Quadric(2.0, 1.0), half=0.05, spacing=2e-3)
    assert_rejected(curvature_at(cloud, (0, 0, 0), viewpoint=(1e3, 0.0, 0.0)), "tool's side")


def test_mesh_with_inconsistent_winding_is_rejected() -> None:
    cloud = grid_cloud(Quadric(2.0, 1.0), half=0.05, spacing=2e-3)
    n = 51
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    faces = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)]).reshape(-1, 3)
    good = mesh_curvature_at(Mesh(cloud, faces), (0, 0, 0), radius=0.04)
    assert good.ok
    assert good.k1 == pytest.approx(2.0, rel=1e-6)
    faces[::2] = faces[::2, ::-1]  # every other triangle turned over: no outside any more
    assert_rejected(mesh_curvature_at(Mesh(cloud, faces), (0, 0, 0), radius=0.04), "side")


@pytest.mark.parametrize(
    ("faces", "words"),
    [
        (np.zeros((0, 3), dtype=np.int64), "M > 0"),
        (np.array([[0, 1, 99]]), "out of range"),
        (np.array([[0, 1]]), "shape"),
    ],
)
def test_broken_meshes_raise(faces: np.ndarray, words: str) -> None:
    with pytest.raises(ScanError, match=words):
        MeshCurvature(Mesh(np.zeros((4, 3)), faces))


def test_mesh_with_nan_vertices_raises() -> None:
    box = trimesh.creation.box()
    v = np.array(box.vertices)
    v[2] = np.nan
    with pytest.raises(ScanError, match="non-finite"):
        MeshCurvature(Mesh(v, np.asarray(box.faces)))
