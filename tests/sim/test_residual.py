"""The residual excess and the over-sanded area, against cell-by-cell sums."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.errors import InvalidParameterError
from teleosand.parts import ExcessMap
from teleosand.sim.residual import residual_metrics, swept_band


def _brute_band(x: np.ndarray, y: np.ndarray, travel: tuple[float, float], r: float) -> np.ndarray:
    # distance to the segment sampled densely along it
    s = np.linspace(travel[0], travel[1], 4001)
    out = np.zeros((y.size, x.size), dtype=bool)
    for i, yi in enumerate(y):
        for j, xj in enumerate(x):
            out[i, j] = float(np.min(np.hypot(xj - s, yi))) <= r + 1e-4
    return out


def test_swept_band_is_the_stadium_about_the_travel() -> None:
    x, y = np.arange(-40, 41) * 1e-3, np.arange(-15, 16) * 1e-3
    got = swept_band(x, y, (-0.02, 0.015), 0.0105)
    # away from the rim (within the sampling's 0.1 mm) the two agree everywhere
    inner = _brute_band(x, y, (-0.02, 0.015), 0.0105 - 2e-4)
    outer = _brute_band(x, y, (-0.02, 0.015), 0.0105 + 2e-4)
    assert (got >= inner).all()
    assert (got <= outer).all()
    assert inner.sum() > 100
    with pytest.raises(InvalidParameterError, match="travel"):
        swept_band(x, y, (0.01, -0.01), 0.01)


def test_metrics_match_a_cell_by_cell_count() -> None:
    rng = np.random.default_rng(5)
    x, y = np.arange(30) * 2e-3, np.arange(12) * 1e-3 - 5e-3
    thickness = np.clip(rng.normal(5e-6, 6e-6, (12, 30)), -2e-6, None)
    thickness[3, 4] = thickness[7, 20] = math.nan  # holes
    e = ExcessMap(x, y, thickness)
    removal = rng.uniform(0.0, 12e-6, (12, 30))
    band = rng.random((12, 30)) < 0.7
    m = residual_metrics(e, removal, tolerance=1.5e-6, band=band)

    squares, n_filled, n_over, n_band, deepest = 0.0, 0, 0, 0, 0.0
    for i in range(12):
        for j in range(30):
            t = thickness[i, j]
            if math.isnan(t):
                continue
            n_band += bool(band[i, j])
            if band[i, j] and t > 0.0:
                squares += max(t - removal[i, j], 0.0) ** 2
                n_filled += 1
            n_over += removal[i, j] > t + 1.5e-6
            deepest = max(deepest, removal[i, j] - t)
    cell = 2e-3 * 1e-3
    assert m.residual_rms == pytest.approx(math.sqrt(squares / n_filled), rel=1e-12)
    assert m.over_sanded_area == pytest.approx(n_over * cell, rel=1e-12)
    assert m.band_area == pytest.approx(n_band * cell, rel=1e-12)
    assert m.over_sanded_share == pytest.approx(n_over / n_band, rel=1e-12)
    assert m.filled_area == pytest.approx(n_filled * cell, rel=1e-12)
    assert m.max_over_sanding == pytest.approx(deepest, rel=1e-12)


def test_untouched_filler_leaves_its_own_rms_and_nothing_over_sanded() -> None:
    x, y = np.arange(-20, 21) * 1e-3, np.arange(-10, 11) * 1e-3
    X, Y = np.meshgrid(x, y)
    thickness = 20e-6 * np.clip(1.0 - (X**2 + Y**2) / 0.01**2, 0.0, None)
    e = ExcessMap(x, y, thickness)
    m = residual_metrics(e, np.zeros(e.shape), tolerance=0.0, band=np.ones(e.shape, bool))
    filled = thickness > 0.0
    assert m.residual_rms == pytest.approx(float(np.sqrt(np.mean(thickness[filled] ** 2))))
    assert (m.over_sanded_area, m.max_over_sanding) == (0.0, 0.0)
    # an empty band: no filler to judge
    none = residual_metrics(e, np.zeros(e.shape), tolerance=0.0, band=np.zeros(e.shape, bool))
    assert math.isnan(none.residual_rms)
    assert math.isnan(none.over_sanded_share)


def test_bad_inputs_are_refused() -> None:
    e = ExcessMap([0.0, 1e-3], [0.0, 1e-3], np.zeros((2, 2)))
    ok = np.ones((2, 2), bool)
    with pytest.raises(InvalidParameterError, match="removal"):
        residual_metrics(e, np.zeros((3, 2)), tolerance=0.0, band=ok)
    with pytest.raises(InvalidParameterError, match="removal"):
        residual_metrics(e, np.full((2, 2), np.nan), tolerance=0.0, band=ok)
    with pytest.raises(InvalidParameterError, match="band"):
        residual_metrics(e, np.zeros((2, 2)), tolerance=0.0, band=np.ones(3, bool))
    with pytest.raises(InvalidParameterError, match="tolerance"):
        residual_metrics(e, np.zeros((2, 2)), tolerance=-1e-6, band=ok)
