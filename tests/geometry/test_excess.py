"""The excess map from a scan: known filler recovered, sigma honest, holes, bad registrations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.errors import InvalidParameterError, ScanError
from teleosand.geometry.excess import excess_map, filled_scan, plot_excess_map
from teleosand.geometry.io import Mesh
from teleosand.geometry.registration import (
    RegisteredScan,
    Registration,
    RigidTransform,
    register_scan,
)
from teleosand.geometry.synthetic import surface_of
from teleosand.parts import ConstantCurvaturePart, FlatPart, Part
from teleosand.parts.filler import Cluster, Dome, Strip, filled_excess

PATCHES = [
    Dome(-0.06, 0.0, radius=0.012, height=0.4e-3),
    Strip(0.0, 0.005, length=0.05, width=0.012, height=0.25e-3, angle=0.6),
    Cluster(0.07, 0.0, radius=0.012, count=7, dome_radius=5e-3, height=0.2e-3, seed=3),
]
NOISE = 0.1e-3  # a structured-light scanner's range noise
SPACING = 2e-3
FLAT = FlatPart(0.2, 0.05)
PARTS = [
    FLAT,
    ConstantCurvaturePart(0.2, 0.05, kx=2.0, ky=1.33),  # thesis sec. 4.2, doubly convex
    ConstantCurvaturePart(0.2, 0.05, kx=5.0, ky=0.0),  # a cylinder, slopes up to 0.5
]
REACH = (0.105, 0.03)  # a scan reaches 5 mm past the part's 200 x 50 mm
POSE = RigidTransform.from_euler("xyz", [170.0, -8.0, 30.0], [0.1, -0.05, 0.5], degrees=True)


def _truth(part: Part) -> np.ndarray:
    return filled_excess(part.length, part.width, PATCHES, SPACING).thickness


@pytest.mark.parametrize("part", PARTS, ids=["flat", "doubly convex", "cylinder"])
def test_known_filler_is_recovered_with_an_honest_sigma(part: Part) -> None:
    pts = filled_scan(part, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(11))
    m = excess_map(part, pts, spacing=SPACING)
    assert m.sigma is not None
    assert m.known.all()
    z = (m.thickness - _truth(part)) / m.sigma
    # About 1250 grid points: all within 5 sigma, and the errors' spread is their sigma.
    assert np.abs(z).max() < 5.0
    assert abs(float(z.mean())) < 0.1
    assert 0.9 < float(z.std()) < 1.1
    # The sigma is the noise over the root of the points in a 4 x 4 mm window (~64 of them),
    # widened by the quadric's six terms.
    assert 1.0 < float(np.median(m.sigma)) / (NOISE / 8.0) < 2.5


def test_without_noise_the_thickness_is_along_the_normal() -> None:
    # The dome sits where the cylinder's slope is 0.31: read vertically it would be 4.8 %
    # (19 um) thicker. Patches wider than the window are followed to 2 % of their height.
    part, patches = PARTS[2], PATCHES[:2]
    pts = filled_scan(part, patches, noise=0.0, extent=REACH, rng=np.random.default_rng(12))
    m = excess_map(part, pts, spacing=SPACING)
    truth = filled_excess(part.length, part.width, patches, SPACING).thickness
    assert np.abs(m.thickness - truth).max() < 0.02 * 0.4e-3


def test_the_bare_surface_reads_zero_and_the_filler_its_height() -> None:
    part = PARTS[1]
    pts = filled_scan(part, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(2))
    m = excess_map(part, pts, spacing=SPACING)
    truth = _truth(part)
    bare, peak = truth == 0.0, truth > 0.3e-3
    assert abs(float(m.thickness[bare].mean())) < 3e-6
    assert float(m.thickness[peak].mean()) == pytest.approx(float(truth[peak].mean()), abs=10e-6)


def test_holes_where_the_scan_has_no_points() -> None:
    hole = (0.03, -0.01, 0.008)
    pts = filled_scan(
        FLAT, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(3), holes=[hole]
    )
    m = excess_map(FLAT, pts, spacing=SPACING)
    X, Y = np.meshgrid(m.x, m.y)
    r = np.hypot(X - hole[0], Y - hole[1])
    reach = SPACING * math.sqrt(2.0)  # half the window's diagonal
    assert np.isnan(m.thickness[r < hole[2] - reach]).all()
    assert (r < hole[2] - reach).sum() >= 9
    assert m.known[r > hole[2] + reach].all()
    assert m.sigma is not None
    assert np.isnan(m.sigma[~m.known]).all()


def test_the_rim_is_a_hole_where_the_scan_stops_short_of_it() -> None:
    rng = np.random.default_rng(10)
    pts = filled_scan(FLAT, PATCHES, noise=NOISE, extent=(0.099, 0.03), rng=rng)
    m = excess_map(FLAT, pts, spacing=SPACING)
    assert not m.known[:, [0, -1]].any()  # x = +-100 mm: points on one side only
    assert m.known[:, 1:-1].all()


def test_a_registered_scan_is_read_in_the_part_frame_with_its_residual() -> None:
    part = PARTS[1]
    seen = filled_scan(
        part, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(4), pose=POSE
    )
    reg = register_scan(seen, part.length, part.width, transform=POSE, remove_fixture=False)
    direct = excess_map(part, reg, spacing=SPACING)
    z = (direct.thickness - _truth(part)) / direct.sigma  # type: ignore[operator]
    assert np.abs(z).max() < 5.0
    rms = 40e-6
    fitted = RegisteredScan(reg.points, Registration(POSE, "fiducials", residual=rms),
                            reg.read, reg.cropped, None)  # fmt: skip
    wider = excess_map(part, fitted, spacing=SPACING)
    assert wider.sigma is not None
    assert direct.sigma is not None
    assert np.allclose(wider.sigma, np.hypot(direct.sigma, rms), rtol=1e-12)
    assert np.array_equal(wider.thickness, direct.thickness)


def test_a_poor_registration_is_refused() -> None:
    pts = filled_scan(FLAT, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(5))
    poor = RegisteredScan(pts, Registration(POSE, "icp", residual=2.5e-3), pts.shape[0], 0, None)
    with pytest.raises(ScanError, match=r"2\.5 mm RMS residual.*max_residual"):
        excess_map(FLAT, poor, spacing=SPACING)
    assert excess_map(FLAT, poor, spacing=SPACING, max_residual=3e-3).known.all()


def test_a_scan_not_in_the_part_frame_is_refused() -> None:
    part = PARTS[1]
    seen = filled_scan(
        part, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(6), pose=POSE
    )
    with pytest.raises(ScanError, match="part frame"):
        excess_map(part, seen, spacing=SPACING)  # the scanner's frame, never registered
    raised = filled_scan(part, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(6))
    raised[:, 2] += 0.05  # in frame across the part, but 50 mm off its surface
    with pytest.raises(ScanError, match="not in the part frame"):
        excess_map(part, raised, spacing=SPACING)


def test_a_cad_mesh_gives_the_analytic_part_s_map() -> None:
    part = PARTS[1]
    surface = surface_of(part)
    nx, ny = 201, 51
    X, Y = np.meshgrid(np.linspace(-0.105, 0.105, nx), np.linspace(-0.03, 0.03, ny))
    vertices = np.column_stack([X.ravel(), Y.ravel(), surface.height(X, Y).ravel()])
    k = np.arange(nx * ny).reshape(ny, nx)[:-1, :-1].ravel()
    faces = np.concatenate([np.column_stack([k, k + 1, k + nx + 1]),
                            np.column_stack([k, k + nx + 1, k + nx])])  # fmt: skip
    mesh = Mesh(vertices, faces.astype(np.int64))
    pts = filled_scan(part, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(7))
    analytic = excess_map(part, pts, spacing=SPACING)
    from_mesh = excess_map(mesh, pts, spacing=SPACING, length=0.2, width=0.05)
    assert from_mesh.shape == analytic.shape
    # The mesh's 1.05 mm facets sag below the surface by k e^2 / 8, about 0.3 um.
    assert np.abs(from_mesh.thickness - analytic.thickness).max() < 2e-6


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"spacing": 0.0}, "spacing"),
        ({"spacing": SPACING, "window": -1.0}, "window"),
        ({"spacing": SPACING, "min_points": 6}, "min_points"),
        ({"spacing": SPACING, "max_residual": math.nan}, "max_residual"),
        ({"spacing": SPACING, "length": 0.2}, "length"),
    ],
)
def test_bad_parameters_are_refused(kwargs: dict[str, float], name: str) -> None:
    pts = np.zeros((10, 3))
    with pytest.raises(InvalidParameterError) as err:
        excess_map(FLAT, pts, **kwargs)  # type: ignore[arg-type]
    assert err.value.name == name


def test_too_sparse_a_scan_is_refused() -> None:
    pts = filled_scan(
        FLAT, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(8), spacing=4e-3
    )
    with pytest.raises(ScanError, match="no grid point"):
        excess_map(FLAT, pts, spacing=1e-3, window=1e-3)


def test_the_figure_is_written(tmp_path: object) -> None:
    pts = filled_scan(FLAT, PATCHES, noise=NOISE, extent=REACH, rng=np.random.default_rng(9),
                      holes=[(0.03, -0.01, 0.008)])  # fmt: skip
    m = excess_map(FLAT, pts, spacing=SPACING)
    out = plot_excess_map(m, tmp_path / "map.png")  # type: ignore[operator]
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
