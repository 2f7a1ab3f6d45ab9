"""Curvature of point clouds and meshes against surfaces known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.geometry import (
    MeshCurvature,
    PointCloudCurvature,
    curvature_at,
    mesh_curvature_at,
)
from teleosand.geometry.synthetic import Cylinder, Ellipsoid, Quadric, Sphere, Surface

from .conftest import axis_angle_deg, grid_cloud, on_surface

SURFACES = [
    Sphere(0.5),
    Cylinder(0.75),
    Cylinder(0.6, axis_angle=math.radians(30.0)),
    Ellipsoid(0.4, 0.6, 0.3),
    Quadric(1.5, -1.0),
    Quadric(2.0, 1.33),
]


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.label)
@pytest.mark.parametrize("where", [(0.0, 0.0), (0.03, -0.02), (-0.045, 0.035)])
def test_noise_free_estimates_match_the_fundamental_forms(
    surface: Surface, where: tuple[float, float]
) -> None:
    # The only error left is the quadric's bias over a 40 mm neighbourhood: measured below
    # 0.3 % of k on these surfaces (scripts/curvature_study.py, noise 0).
    cloud = grid_cloud(surface)
    e = curvature_at(cloud, on_surface(surface, *where), radius=0.04)
    truth = surface.principal(*where)
    assert e.ok, e.reason
    scale = max(abs(float(truth.k1)), abs(float(truth.k2)))
    assert e.k1 == pytest.approx(float(truth.k1), abs=3e-3 * scale)
    assert e.k2 == pytest.approx(float(truth.k2), abs=3e-3 * scale)
    assert e.k1 >= e.k2
    assert axis_angle_deg(e.normal, truth.normal) < 0.01
    if float(truth.k1 - truth.k2) > 0.2:
        assert axis_angle_deg(e.k1_direction, truth.k1_direction) < 0.1
        assert axis_angle_deg(e.k2_direction, truth.k2_direction) < 0.1
    assert e.point == pytest.approx(on_surface(surface, *where), abs=1e-6)
    assert e.residual < 2e-6
    assert e.neighbours > 4000


def test_frames_are_orthonormal_and_on_the_tools_side() -> None:
    e = curvature_at(grid_cloud(Ellipsoid(0.4, 0.6, 0.3)), (0.02, 0.01, -0.0006), radius=0.04)
    frame = np.stack([e.k1_direction, e.k2_direction, e.normal])
    assert frame @ frame.T == pytest.approx(np.eye(3), abs=1e-12)
    assert e.normal[2] > 0.99  # the default viewpoint is above


def test_sign_convention_convex_towards_the_viewpoint_is_positive() -> None:
    cloud = grid_cloud(Quadric(2.0, 1.0))  # a dome: convex seen from above
    above = curvature_at(cloud, (0, 0, 0), radius=0.04)
    below = curvature_at(cloud, (0, 0, 0), radius=0.04, viewpoint=(0, 0, -1e3))
    assert (above.k1, above.k2) == pytest.approx((2.0, 1.0), rel=1e-6)
    # Seen from underneath the same dome is a bowl: concave, negative, and k1 >= k2 still.
    assert (below.k1, below.k2) == pytest.approx((-1.0, -2.0), rel=1e-6)
    assert below.normal[2] < -0.99


def test_sphere_mesh_is_convex_along_its_outward_normals() -> None:
    ball = trimesh.creation.icosphere(subdivisions=5, radius=0.5)
    top = mesh_curvature_at(ball, (0.0, 0.0, 0.5), radius=0.05)
    side = mesh_curvature_at(ball, (0.5, 0.0, 0.0), radius=0.05)
    for e, outward in ((top, (0, 0, 1)), (side, (1, 0, 0))):
        assert e.ok, e.reason
        assert (e.k1, e.k2) == pytest.approx((2.0, 2.0), rel=5e-3)
        assert e.normal == pytest.approx(np.array(outward, dtype=float), abs=1e-6)
    inside_out = trimesh.Trimesh(ball.vertices, ball.faces[:, ::-1], process=False)
    e = mesh_curvature_at(inside_out, (0.0, 0.0, 0.5), radius=0.05)
    assert (e.k1, e.k2) == pytest.approx((-2.0, -2.0), rel=5e-3)


def _grid_mesh(pts: np.ndarray, nu: int, nv: int) -> trimesh.Trimesh:
    """Two triangles per cell of an (nv, nu) grid of points, wound as u x v."""
    idx = np.arange(nu * nv).reshape(nv, nu)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    faces = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)]).reshape(-1, 3)
    return trimesh.Trimesh(pts, faces, process=False)


def test_cylinder_mesh_gives_zero_along_the_axis() -> None:
    theta, z = np.meshgrid(np.linspace(-0.6, 0.6, 241), np.linspace(-0.2, 0.2, 81))
    pts = np.column_stack([0.3 * np.cos(theta.ravel()), 0.3 * np.sin(theta.ravel()), z.ravel()])
    e = mesh_curvature_at(_grid_mesh(pts, 241, 81), (0.3, 0.0, 0.0), radius=0.05)
    assert e.ok, e.reason
    assert e.k1 == pytest.approx(1 / 0.3, rel=5e-3)  # the circle is no parabola: +0.4 %
    assert e.k2 == pytest.approx(0.0, abs=1e-4)
    assert axis_angle_deg(e.k2_direction, np.array([0.0, 0.0, 1.0])) < 0.01
    assert e.normal == pytest.approx(np.array([1.0, 0.0, 0.0]), abs=1e-6)


class _Cubic(Surface):
    """``z = -(2 x^2 + y^2) / 2 + 20 x^3``: k = (2, 1) at the origin, bent beyond it."""

    label = "cubic"

    def derivatives(self, x, y):  # type: ignore[no-untyped-def]
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        one = np.ones_like(x)
        return (-(2 * x * x + y * y) / 2 + 20 * x**3, -2 * x + 60 * x * x, -y,
                -2 * one + 120 * x, 0 * one, -one)  # fmt: skip


def test_vertex_areas_keep_an_uneven_tessellation_from_biasing_the_fit() -> None:
    # Fine triangles on x < 0, coarse on x > 0: counting vertices would weigh the fine half
    # four times more and tilt the fit of this bent surface; weighting by area does not.
    surface = _Cubic()
    fine = grid_cloud(surface, 0.06, 1e-3)
    coarse = grid_cloud(surface, 0.06, 4e-3)
    pts = np.vstack([fine[fine[:, 0] < 0], coarse[coarse[:, 0] >= 0]])
    from scipy.spatial import Delaunay

    faces = Delaunay(pts[:, :2]).simplices
    up = np.cross(pts[faces[:, 1]] - pts[faces[:, 0]], pts[faces[:, 2]] - pts[faces[:, 0]])
    faces = np.where((up[:, 2] < 0)[:, None], faces[:, ::-1], faces)
    by_area = MeshCurvature(trimesh.Trimesh(pts, faces, process=False), radius=0.04).at((0, 0, 0))
    by_count = curvature_at(pts, (0, 0, 0), radius=0.04)
    even = curvature_at(fine, (0, 0, 0), radius=0.04)
    assert by_area.ok, by_area.reason
    assert abs(by_area.k1 - even.k1) < 0.2 * abs(by_count.k1 - even.k1)
    assert abs(by_area.k1 - 2.0) < 0.01


def test_many_queries_match_one_at_a_time_serial_and_parallel(rng: np.random.Generator) -> None:
    surface = Ellipsoid(0.4, 0.6, 0.3)
    cloud = grid_cloud(surface)
    cloud[:, 2] += rng.normal(0.0, 5e-4, cloud.shape[0])
    est = PointCloudCurvature(cloud, 0.04)
    xy = rng.uniform(-0.05, 0.05, (40, 2))
    q = np.column_stack([xy, surface.height(xy[:, 0], xy[:, 1])])
    par, ser = est.at_many(q), est.at_many(q, parallel=False)
    one = [est.at(row) for row in q]
    assert np.array_equal(par.k1, ser.k1)
    assert np.array_equal(par.k2_direction, ser.k2_direction)
    assert np.array_equal(par.k1, [e.k1 for e in one])
    assert par[7].k2 == one[7].k2
    assert len(par) == 40
    assert par.ok.all()


def _rotation(a: float, b: float, c: float) -> np.ndarray:
    ca, sa, cb, sb, cc, sc = (f(t) for t in (a, b, c) for f in (math.cos, math.sin))
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rx = np.array([[1, 0, 0], [0, cc, -sc], [0, sc, cc]])
    return rz @ ry @ rx


_CLOUD = grid_cloud(Quadric(2.0, -0.7), half=0.05, spacing=2e-3)
_BASE = curvature_at(_CLOUD, (0.01, 0.0, -1e-4), radius=0.04)


@settings(max_examples=25, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.floats(-1.2, 1.2),
    st.floats(-1.2, 1.2),
    st.floats(-1.0, 1.0),
    st.floats(0.2, 5.0),
)
def test_estimates_move_with_the_scan(a: float, b: float, c: float, shift: float, s: float) -> None:
    # Rotating, translating and scaling the scan (and its viewpoint and radius with it)
    # rotates the frame and divides the curvatures by the scale: nothing depends on the axes.
    R = _rotation(a, b, c)
    t = np.array([shift, -2 * shift, 0.5 * shift])
    moved = (_CLOUD @ R.T) * s + t
    view = (R @ np.array([0.0, 0.0, 1e3])) * s + t
    q = (R @ np.array([0.01, 0.0, -1e-4])) * s + t
    e = curvature_at(moved, q, radius=0.04 * s, viewpoint=view)
    assert e.ok, e.reason
    assert e.k1 * s == pytest.approx(_BASE.k1, rel=1e-7, abs=1e-7)
    assert e.k2 * s == pytest.approx(_BASE.k2, rel=1e-7, abs=1e-7)
    assert axis_angle_deg(e.k1_direction, R @ _BASE.k1_direction) < 1e-4
    assert float(np.dot(e.normal, R @ _BASE.normal)) > 1 - 1e-9
