"""ScannedPart: a part model from a scan, usable wherever the simulator takes a part."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.geometry import ScanError, ScannedPart
from teleosand.geometry.scanned import ROUGH
from teleosand.geometry.synthetic import DepthCamera, Quadric, Sphere, surface_of
from teleosand.parts import ConstantCurvaturePart, Part, VariableCurvaturePart

from .conftest import grid_cloud

PART = ConstantCurvaturePart(0.25, 0.06, kx=2.0, ky=1.33)  # thesis sec. 4.2


@pytest.fixture(scope="module")
def exact_part() -> ScannedPart:
    cloud = DepthCamera(sigma=0.0, spacing=2e-3).scan(
        surface_of(PART), 0.2, 0.1, rng=np.random.default_rng(0)
    )
    return ScannedPart(cloud, PART.length, PART.width, spacing=0.01)


def test_is_a_part_of_the_given_size(exact_part: ScannedPart) -> None:
    assert isinstance(exact_part, Part)
    assert (exact_part.length, exact_part.width) == (0.25, 0.06)
    assert not exact_part.constant_curvature
    assert exact_part.label == "scanned 250 x 60 mm, radius 60 mm"
    assert exact_part.grid.ok.all()
    assert exact_part.grid.k1.shape == (7, 26)


def test_noise_free_scan_gives_the_parts_curvature(exact_part: ScannedPart) -> None:
    x = np.linspace(-0.1, 0.1, 21)
    c = exact_part.curvature(x, 0.0)
    # The fit's bias over the 60 mm neighbourhood: 0.3 % (scripts/curvature_study.py).
    assert c.k1 == pytest.approx(np.full(21, 2.0), rel=3e-3)
    assert c.k2 == pytest.approx(np.full(21, 1.33), rel=3e-3)
    assert np.abs(c.k2_direction[:, 1]) == pytest.approx(np.ones(21), abs=1e-6)
    assert c.k1_direction.shape == (21, 2)


def test_scalar_path_equals_the_vector_path(exact_part: ScannedPart) -> None:
    rng = np.random.default_rng(3)
    for x, y in rng.uniform([-0.125, -0.03], [0.125, 0.03], (50, 2)):
        s = exact_part.curvature(float(x), float(y))
        v = exact_part.curvature(np.array([x]), np.array([y]))
        assert float(s.k1) == pytest.approx(float(v.k1[0]), rel=1e-14)
        assert float(s.k2) == pytest.approx(float(v.k2[0]), rel=1e-14)
        assert s.k2_direction == pytest.approx(v.k2_direction[0], abs=1e-14)
    # At a node the interpolation returns the node's own fit, which a direct fit repeats.
    gx, gy = float(exact_part.grid.x[4]), float(exact_part.grid.y[3])
    direct = exact_part.fit_at(gx, gy)
    node = exact_part.curvature(gx, gy)
    assert float(node.k1) == pytest.approx(direct.k1, rel=1e-9)
    assert float(node.k2) == pytest.approx(direct.k2, rel=1e-9)


def test_broadcasts_like_the_analytic_parts(exact_part: ScannedPart) -> None:
    x, y = np.meshgrid(np.linspace(-0.1, 0.1, 4), np.linspace(-0.02, 0.02, 3))
    c = exact_part.curvature(x, y)
    assert c.k1.shape == (3, 4)
    assert c.k2_direction.shape == (3, 4, 2)
    assert exact_part.curvature(np.zeros(5), 0.01).k1.shape == (5,)


@pytest.mark.parametrize("where", [(0.13, 0.0), (0.0, -0.031), (math.nan, 0.0), (0.0, math.inf)])
def test_off_the_part_raises(exact_part: ScannedPart, where: tuple[float, float]) -> None:
    with pytest.raises(ScanError, match="on the scanned part"):
        exact_part.curvature(*where)
    with pytest.raises(ScanError, match="on the scanned part"):
        exact_part.curvature(np.array([0.0, where[0]]), np.array([0.0, where[1]]))


def test_principal_axes_at_an_angle_are_followed() -> None:
    # The quadric turned by 30 deg: k2 (the flatter axis) at 30 + 90 deg from x.
    angle = math.radians(30.0)
    c, s = math.cos(angle), math.sin(angle)
    pts = grid_cloud(Quadric(2.0, 1.0), half=0.15, spacing=2e-3)
    pts[:, :2] = pts[:, :2] @ np.array([[c, s], [-s, c]])
    part = ScannedPart(pts, 0.1, 0.1, spacing=0.02)
    got = part.curvature(0.0, 0.0)
    assert (float(got.k1), float(got.k2)) == pytest.approx((2.0, 1.0), rel=2e-3)
    k1_axis = got.k1_direction
    assert abs(float(k1_axis[0] * c + k1_axis[1] * s)) == pytest.approx(1.0, abs=1e-6)


def test_umbilic_points_interpolate_without_a_direction() -> None:
    pts = grid_cloud(Sphere(0.5), half=0.15, spacing=2e-3)
    part = ScannedPart(pts, 0.1, 0.1, spacing=0.01)
    c = part.curvature(np.linspace(-0.05, 0.05, 11), 0.013)
    assert c.k1 == pytest.approx(np.full(11, 2.0), rel=4e-3)
    assert c.k1 - c.k2 == pytest.approx(np.zeros(11), abs=1e-3)
    assert np.linalg.norm(c.k2_direction, axis=-1) == pytest.approx(np.ones(11))


def test_a_hole_in_the_scan_is_refused_where_it_matters_only() -> None:
    pts = grid_cloud(Quadric(2.0, 1.33), half=0.2, spacing=2e-3)
    hole = np.hypot(pts[:, 0] - 0.06, pts[:, 1]) < 0.08  # no returns within 80 mm
    part = ScannedPart(pts[~hole], 0.25, 0.06, spacing=0.01)
    assert not part.grid.ok.all()
    assert part.grid.ok.any()
    assert "too few neighbours within the radius" in part.grid.rejections()
    with pytest.raises(ScanError, match="gave a curvature estimate"):
        part.curvature(0.06, 0.0)
    with pytest.raises(ScanError, match="gave a curvature estimate"):
        part.curvature(np.array([-0.1, 0.06]), 0.0)
    want = Quadric(2.0, 1.33).principal(-0.11, 0.0)  # beyond the hole's reach: as if whole
    assert float(part.curvature(-0.11, 0.0).k1) == pytest.approx(float(want.k1), rel=3e-3)


def test_a_step_is_rejected_against_the_scans_own_roughness() -> None:
    # A 15 mm block on one end of a noisy scan: its residual (~3 mm) is within the absolute
    # limit, but three times the rest of the scan's.
    cam = DepthCamera(sigma=1e-3)
    pts = cam.scan(Quadric(2.0, 1.33), 0.22, 0.1, rng=np.random.default_rng(2))
    pts[pts[:, 0] > 0.1, 2] += 0.015
    part = ScannedPart(pts, 0.3, 0.06, spacing=0.01)
    rough = part.grid.status == ROUGH
    assert rough[:, part.grid.x > 0.06].any()
    assert not rough[:, part.grid.x < 0.0].any()
    assert part.grid.ok[:, part.grid.x < 0.0].all()


def test_variable_part_from_a_noisy_scan_is_close_to_the_analytic_part() -> None:
    part = VariableCurvaturePart(0.25, 0.06)
    cloud = DepthCamera(sigma=0.5e-3).scan(
        surface_of(part), 0.225, 0.13, rng=np.random.default_rng(5)
    )
    scanned = ScannedPart(cloud, part.length, part.width)
    x = np.linspace(-0.1, 0.1, 41)
    got, want = scanned.curvature(x, 0.0), part.curvature(x, 0.0)
    # At 0.5 mm noise and the default 60 mm radius the study measured 0.016 1/m RMS; the
    # bias of averaging a varying curvature over the neighbourhood reaches 0.026 1/m at the
    # ends, where the curvature bends most (k'' = 88 1/m^3).
    for g, w in ((got.k1, want.k1), (got.k2, want.k2)):
        assert np.sqrt(np.mean((g - w) ** 2)) < 0.03
        assert np.max(np.abs(g - w)) < 0.06
    heading = np.abs(got.k2_direction[:, 1])  # k2 along y on this part
    assert heading.min() > math.cos(math.radians(3.0))


@pytest.mark.parametrize("bad", [{"length": 0.0}, {"width": -1.0}, {"spacing": math.nan}])
def test_bad_sizes_raise(bad: dict[str, float]) -> None:
    pts = grid_cloud(Quadric(2.0, 1.0), half=0.05, spacing=5e-3)
    kwargs: dict[str, float] = {"length": 0.05, "width": 0.05, **bad}
    length, width = kwargs.pop("length"), kwargs.pop("width")
    with pytest.raises(ScanError):
        ScannedPart(pts, length, width, **kwargs)  # type: ignore[arg-type]
