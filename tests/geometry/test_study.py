"""A small version of scripts/curvature_study.py: the defaults hold on noisy scans.

Depth noise 0.5 mm (1 sigma at 0.5 m, along the ray, ~range^2), 1 mm spacing, the default
60 mm radius; one noise realisation. The study measured RMS errors of 0.013-0.016 1/m and
direction errors below 1 deg at these settings.
"""

from __future__ import annotations

import numpy as np
import pytest

from teleosand.geometry import DEFAULT_RADIUS, PointCloudCurvature
from teleosand.geometry.synthetic import (
    Cylinder,
    DepthCamera,
    Ellipsoid,
    Quadric,
    Sphere,
    Surface,
    surface_of,
)
from teleosand.parts import VariableCurvaturePart

CASES = [
    ("sphere", Sphere(0.5), 0.15, 0.15, False),
    ("cylinder", Cylinder(0.75), 0.15, 0.15, False),
    ("ellipsoid", Ellipsoid(0.4, 0.6, 0.3), 0.15, 0.15, False),
    ("saddle", Quadric(1.5, -1.0), 0.15, 0.15, False),
    ("variable", surface_of(VariableCurvaturePart(0.25, 0.06)), 0.225, 0.1, True),
]


def errors(
    surface: Surface, half_x: float, half_y: float, centreline: bool, radius: float, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """k errors (1/m), k1-direction errors (deg, where anisotropic), reported std (1/m)."""
    rng = np.random.default_rng(seed)
    cloud = DepthCamera(sigma=0.5e-3).scan(surface, half_x, half_y, rng=rng)
    if centreline:
        xy = np.column_stack([np.linspace(-0.1, 0.1, 9), np.zeros(9)])
    else:
        xy = np.vstack([[0.0, 0.0], rng.uniform(-0.06, 0.06, (8, 2))])
    q = np.column_stack([xy, surface.height(xy[:, 0], xy[:, 1])])
    est = PointCloudCurvature(cloud, radius).at_many(q)
    truth = surface.principal(xy[:, 0], xy[:, 1])
    assert est.ok.all()
    dk = np.concatenate([est.k1 - truth.k1, est.k2 - truth.k2])
    aniso = truth.k1 - truth.k2 > 0.2
    cos = np.abs(np.sum(est.k1_direction * truth.k1_direction, axis=1))[aniso]
    return dk, np.degrees(np.arccos(np.clip(cos, 0, 1))), np.concatenate([est.k1_std, est.k2_std])


@pytest.mark.parametrize(("name", "surface", "hx", "hy", "line"), CASES, ids=[c[0] for c in CASES])
def test_default_radius_at_half_a_millimetre_of_noise(
    name: str, surface: Surface, hx: float, hy: float, line: bool
) -> None:
    dk, ddir, std = errors(surface, hx, hy, line, DEFAULT_RADIUS, seed=0)
    rms = float(np.sqrt(np.mean(dk**2)))
    assert rms < 0.03, name
    if ddir.size:
        assert float(np.sqrt(np.mean(ddir**2))) < 2.0
    # The reported standard error is the right size (the study: 1.0-1.4 times the error).
    assert 0.5 < float(np.sqrt(np.mean(std**2))) / rms < 2.5


def test_noise_falls_as_the_cube_of_the_radius() -> None:
    surface = Sphere(0.5)
    small = errors(surface, 0.15, 0.15, False, 0.03, seed=1)[0]
    large = errors(surface, 0.15, 0.15, False, 0.06, seed=1)[0]
    ratio = np.sqrt(np.mean(small**2) / np.mean(large**2))
    assert 5.0 < ratio < 12.0  # 2^3 = 8 for noise-dominated errors
