"""Registration into the part frame: given transforms, fiducials, ICP; crop and fixture."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.errors import ScanError
from teleosand.geometry.registration import (
    RigidTransform,
    crop_to_part,
    fit_fiducials,
    refine_icp,
    register_scan,
    remove_fixture_plane,
)
from teleosand.geometry.scene import fixture_scan, workpiece_mesh
from teleosand.geometry.synthetic import DepthCamera, Quadric, surface_of
from teleosand.parts import ConstantCurvaturePart

PART = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33)  # thesis sec. 4.2, unconstrained
BLOCK = (PART.length + 0.08, PART.width + 0.08)
POSE = RigidTransform.from_euler("xyz", [172.0, -9.0, 33.0], [0.12, -0.05, 0.55], degrees=True)


def _deg(rad: float) -> float:
    return math.degrees(rad)


# ------------------------------------------------------------------ transforms


@pytest.mark.parametrize(
    ("matrix", "why"),
    [
        (np.diag([1.0, 1.0, 1.001]), "scale"),
        (np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), "shear"),
        (np.diag([1.0, 1.0, -1.0]), "det R = -1"),
    ],
)
def test_a_transform_that_is_not_rigid_is_refused(matrix: np.ndarray, why: str) -> None:
    with pytest.raises(ScanError, match="proper rotation") as err:
        RigidTransform(matrix, np.zeros(3))
    if why == "det R = -1":
        assert "det R = -1" in str(err.value)


def test_a_homogeneous_matrix_round_trips_and_a_bad_one_is_refused() -> None:
    m = POSE.matrix()
    back = RigidTransform.from_matrix(m)
    assert back.error_to(POSE) == pytest.approx((0.0, 0.0), abs=1e-7)
    bad = m.copy()
    bad[3, 0] = 1.0
    with pytest.raises(ScanError, match="last row"):
        RigidTransform.from_matrix(bad)
    with pytest.raises(ScanError, match="4 x 4"):
        RigidTransform.from_matrix(np.eye(3))
    with pytest.raises(ScanError, match="translation"):
        RigidTransform(np.eye(3), [0.0, math.nan, 0.0])


def test_inverse_and_composition() -> None:
    pts = np.random.default_rng(0).normal(size=(10, 3))
    np.testing.assert_allclose(POSE.inverse().apply(POSE.apply(pts)), pts, atol=1e-12)
    twice = POSE.then(POSE)
    np.testing.assert_allclose(twice.apply(pts), POSE.apply(POSE.apply(pts)), atol=1e-12)


# ------------------------------------------------------------------ fiducials


def test_fiducials_recover_an_exact_pose() -> None:
    part = np.array([[0.2, 0.1, -0.05], [-0.2, 0.1, -0.05], [-0.2, -0.1, -0.05], [0, 0, 0.01]])
    fit = fit_fiducials(POSE.apply(part), part)
    d, a = fit.transform.error_to(POSE.inverse())
    assert d < 1e-12
    assert a < 1e-7
    assert fit.residual < 1e-12
    assert fit.pairs == 4


def test_fiducial_noise_shows_in_the_residual() -> None:
    rng = np.random.default_rng(1)
    part = np.array([[0.2, 0.1, 0.0], [-0.2, 0.1, 0.0], [-0.2, -0.1, 0.0], [0.2, -0.1, 0.0]])
    fit = fit_fiducials(POSE.apply(part) + 1e-3 * rng.standard_normal(part.shape), part)
    assert 0.3e-3 < fit.residual < 2e-3
    assert fit.max_residual >= fit.residual
    assert "4 fiducials, residual" in fit.summary()


@pytest.mark.parametrize(
    ("scan", "part", "match"),
    [
        ([[0, 0, 0], [1, 0, 0]], [[0, 0, 0], [1, 0, 0]], "2 pairs"),
        ([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "one line"),
        ([[0, 0, 0], [0, 0, 0], [0, 0, 0]], [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "one line"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 0], [1, 0, 0]], "shapes"),
        ([[0, 0, 0], [1, 0, math.nan], [0, 1, 0]], [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "finite"),
    ],
)
def test_bad_fiducials_are_refused_with_what_is_allowed(
    scan: list[list[float]], part: list[list[float]], match: str
) -> None:
    with pytest.raises(ScanError, match=match) as err:
        fit_fiducials(scan, part)
    assert "at least three pairs" in str(err.value)


# ------------------------------------------------------------------ crop and fixture


def _flat_on_table(with_table: bool) -> np.ndarray:
    rng = np.random.default_rng(2)
    x, y = np.meshgrid(np.linspace(-0.2, 0.2, 201), np.linspace(-0.1, 0.1, 101))
    on = (np.abs(x) <= 0.15) & (np.abs(y) <= 0.05)
    z = np.where(on, 0.0, -0.03)
    pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    if not with_table:
        pts = pts[on.ravel()]
    return pts + 0.5e-3 * rng.standard_normal(pts.shape)


def test_the_fixture_below_a_flat_part_is_removed_and_the_part_kept() -> None:
    pts = _flat_on_table(True)
    kept, plane = remove_fixture_plane(pts)
    assert plane is not None
    assert plane.offset == pytest.approx(-0.03, abs=1e-3)
    assert plane.normal[2] > 0.999
    assert kept.shape[0] == int((pts[:, 2] > -0.015).sum())  # the part's points, all of them
    assert np.all(kept[:, 2] > -0.01)


def test_a_part_alone_is_not_taken_for_a_fixture() -> None:
    pts = _flat_on_table(False)
    kept, plane = remove_fixture_plane(pts)
    assert plane is None
    assert kept.shape == pts.shape


def test_a_curved_part_alone_keeps_all_its_points() -> None:
    """Planes through a dome hold a band of its points; with part of the dome below them, they
    are not the fixture."""
    pts = DepthCamera(sigma=0.5e-3, spacing=2e-3).scan(
        Quadric(2.0, 1.33), 0.16, 0.09, rng=np.random.default_rng(5)
    )
    kept, plane = remove_fixture_plane(pts)
    assert plane is None
    assert kept.shape == pts.shape


def test_crop_keeps_the_part_and_its_margin() -> None:
    pts = np.array([[0.18, 0.0, 0.0], [0.19, 0.0, 0.0], [0.0, 0.09, 0.0], [0.0, 0.1, 0.0]])
    assert crop_to_part(pts, 0.25, 0.06, 0.06).tolist() == [[0.18, 0.0, 0.0], [0.0, 0.09, 0.0]]


# ------------------------------------------------------------------ the three methods


@pytest.fixture(scope="module", params=[0.5e-3, 1.0e-3], ids=["0.5mm", "1mm"])
def scene(request: pytest.FixtureRequest) -> tuple[float, object]:
    sigma = float(request.param)
    s = fixture_scan(
        surface_of(PART), *BLOCK, POSE, camera=DepthCamera(sigma=sigma, spacing=1e-3),
        rng=np.random.default_rng(3),
    )  # fmt: skip
    return sigma, s


@pytest.fixture(scope="module")
def cad() -> object:
    return workpiece_mesh(surface_of(PART), *BLOCK, step=5e-3)


def test_a_given_transform_registers_exactly(scene: tuple[float, object]) -> None:
    _, s = scene
    r = register_scan(s.points, PART.length, PART.width, transform=s.pose.inverse())
    assert r.registration.method == "given"
    assert r.registration.transform.error_to(s.pose.inverse())[0] < 1e-12
    assert r.fixture is not None
    assert r.fixture.offset == pytest.approx(s.fixture_height, abs=1e-3)
    part = PART
    assert np.all(np.abs(r.points[:, 0]) <= 0.5 * part.length + 0.06)
    assert r.points[:, 2].min() > s.fixture_height + 2e-3


def test_fiducials_and_icp_register_within_tolerance(
    scene: tuple[float, object], cad: object
) -> None:
    """Registration error against the known pose (``scripts/registration_study.py`` prints the
    table): four fiducials found with the scan's noise, then ICP against the CAD model."""
    sigma, s = scene
    truth = s.pose.inverse()
    fid = register_scan(
        s.points, PART.length, PART.width, fiducials=(s.fiducials_scan, s.fiducials_part)
    )
    d, a = fid.registration.transform.error_to(truth)
    assert d < 2.5 * sigma / 1e-3 * 1e-3  # 2.5 mm per mm of noise
    assert _deg(a) < 0.8 * sigma / 1e-3
    icp = register_scan(
        s.points, PART.length, PART.width, fiducials=(s.fiducials_scan, s.fiducials_part),
        reference=cad,
    )  # fmt: skip
    d_icp, a_icp = icp.registration.transform.error_to(truth)
    normal = abs(truth.inverse().then(icp.registration.transform).translation[2])
    normal_fid = abs(truth.inverse().then(fid.registration.transform).translation[2])
    assert icp.registration.method == "icp"
    assert icp.registration.residual == pytest.approx(sigma, rel=0.3)
    # The surface fixes the height and the tilt; along it, the part is held only weakly.
    assert normal < 0.05e-3
    assert normal < 0.2 * normal_fid
    assert d_icp < 1.5e-3 * sigma / 1e-3
    assert _deg(a_icp) < 0.35  # mostly about z, which only the curvatures' difference fixes


def test_icp_from_a_rough_guess_and_a_guess_too_far(cad: object) -> None:
    s = fixture_scan(
        surface_of(PART), *BLOCK, POSE, camera=DepthCamera(sigma=0.0, spacing=1e-3),
        rng=np.random.default_rng(4),
    )  # fmt: skip
    truth = s.pose.inverse()
    on_part = s.pose.apply(register_scan(s.points, PART.length, PART.width, transform=truth).points)
    rough = truth.then(RigidTransform.from_euler("xyz", [1.0, -1.0, 1.5], [2e-3, -2e-3, 2e-3],
                                                 degrees=True))  # fmt: skip
    fit = refine_icp(on_part, cad, rough)
    d, a = fit.transform.error_to(truth)
    # Along the surface only the rim fixes the part: to about the scan's 1 mm spacing.
    assert d < 1e-3
    assert _deg(a) < 0.1
    far = truth.then(RigidTransform(np.eye(3), [0.0, 0.0, 0.05]))
    with pytest.raises(ScanError, match="first guess"):
        refine_icp(on_part, cad, far)


def test_transform_and_fiducials_together_are_refused() -> None:
    pts = np.zeros((10, 3))
    with pytest.raises(ScanError, match="one of transform and fiducials"):
        register_scan(pts, 0.1, 0.1, transform=POSE, fiducials=(pts[:3], pts[:3]))


def test_a_registration_that_leaves_nothing_on_the_part_says_so() -> None:
    s = Quadric(1.0, 1.0)
    x, y = np.meshgrid(np.linspace(-0.1, 0.1, 21), np.linspace(-0.1, 0.1, 21))
    pts = np.column_stack([x.ravel(), y.ravel(), s.height(x, y).ravel()])
    away = RigidTransform(np.eye(3), [5.0, 0.0, 0.0])
    with pytest.raises(ScanError, match="the file's unit"):
        register_scan(pts, 0.1, 0.1, transform=away)
