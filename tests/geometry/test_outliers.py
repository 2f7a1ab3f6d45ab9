"""Stray returns: rejected by default, and counted.

Reference: the analytic curvature of the scanned quadric (its fundamental forms).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.geometry import PointCloudCurvature
from teleosand.geometry.synthetic import DepthCamera, Quadric

from .conftest import axis_angle_deg

SURFACE = Quadric(2.0, 1.33)  # thesis sec. 4.2, unconstrained


def scan_with_outliers(seed: int, share: float = 0.01) -> np.ndarray:
    """0.5 mm of range noise, and ``share`` of the returns moved 5-20 mm up or down."""
    rng = np.random.default_rng(seed)
    pts = DepthCamera(sigma=0.5e-3).scan(SURFACE, 0.15, 0.1, rng=rng)
    bad = rng.random(pts.shape[0]) < share
    pts[bad, 2] += rng.choice([-1.0, 1.0], bad.sum()) * rng.uniform(5e-3, 20e-3, bad.sum())
    return pts


def queries() -> np.ndarray:
    X, Y = np.meshgrid(np.linspace(-0.06, 0.06, 4), np.linspace(-0.03, 0.03, 3))
    x, y = X.ravel(), Y.ravel()
    return np.column_stack([x, y, SURFACE.height(x, y)])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_percent_of_outliers_is_rejected_by_default(seed: int) -> None:
    q = queries()
    e = PointCloudCurvature(scan_with_outliers(seed)).at_many(q)
    want = SURFACE.principal(q[:, 0], q[:, 1])
    assert e.ok.all()
    # 0.5 mm of noise alone gives 0.013 1/m RMS at 60 mm (docs/scans.md); the outliers
    # kept gave 0.054-0.091 1/m and 3.5 deg here.
    assert np.abs(e.k1 - want.k1).max() < 0.04
    assert np.abs(e.k2 - want.k2).max() < 0.04
    worst = max(
        axis_angle_deg(a, b) for a, b in zip(e.k1_direction, want.k1_direction, strict=True)
    )
    assert worst < 2.5
    assert e.excluded is not None
    share = e.excluded / (e.neighbours + e.excluded)
    assert np.all((share > 0.005) & (share < 0.02))  # the 1 %, and hardly any good point


def test_the_rejection_is_reported_and_can_be_turned_off() -> None:
    pts = scan_with_outliers(0)
    robust = PointCloudCurvature(pts).at((0.0, 0.0, 0.0))
    assert robust.ok
    assert robust.excluded > 50
    kept = PointCloudCurvature(pts, outlier_cut=math.inf).at((0.0, 0.0, 0.0))
    assert kept.excluded == 0
    assert kept.neighbours == robust.neighbours + robust.excluded


def test_a_clean_scan_loses_no_point() -> None:
    x, y = np.meshgrid(np.linspace(-0.1, 0.1, 201), np.linspace(-0.1, 0.1, 201))
    cloud = np.column_stack([x.ravel(), y.ravel(), SURFACE.height(x, y).ravel()])
    e = PointCloudCurvature(cloud).at((0.0, 0.0, 0.0))
    assert e.excluded == 0
    assert (e.k1, e.k2) == pytest.approx((2.0, 1.33), rel=3e-3)
