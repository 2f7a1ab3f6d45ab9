"""Synthetic filler patches: shapes, volumes against quadrature, the summed excess map."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import dblquad

from teleosand.errors import InvalidParameterError
from teleosand.parts.filler import Cluster, Dome, Strip, filled_excess, grid_axes

DOME = Dome(0.01, -0.005, radius=0.012, height=0.4e-3)
STRIP = Strip(-0.02, 0.004, length=0.05, width=0.01, height=0.25e-3, angle=0.6)
CLUSTER = Cluster(0.05, 0.0, radius=0.012, count=7, dome_radius=5e-3, height=0.2e-3, seed=3)


def _quad(patch: Dome | Strip) -> float:
    """Volume by adaptive quadrature over the footprint, in the patch's own axes, m^3."""
    if isinstance(patch, Dome):
        a = b = patch.radius
        angle = 0.0
    else:
        a, b, angle = 0.5 * patch.length, 0.5 * patch.width, patch.angle
    c, s = math.cos(angle), math.sin(angle)

    def f(v: float, u: float) -> float:
        return float(patch.thickness(patch.x + c * u - s * v, patch.y + s * u + c * v))

    edge = lambda u: b * math.sqrt(max(0.0, 1.0 - (u / a) ** 2))  # noqa: E731
    value, _ = dblquad(f, -a, a, lambda u: -edge(u), edge, epsabs=1e-18, epsrel=1e-10)
    return float(value)


@pytest.mark.parametrize("patch", [DOME, STRIP])
def test_volume_matches_quadrature(patch: Dome | Strip) -> None:
    assert patch.volume == pytest.approx(_quad(patch), rel=1e-8)


def test_cluster_volume_matches_a_fine_grid() -> None:
    # A grid of 0.05 mm, not the map's: the midpoint sum of the domes' thickness.
    step = 5e-5
    x = np.arange(0.03, 0.07, step) + step / 2
    y = np.arange(-0.02, 0.02, step) + step / 2
    X, Y = np.meshgrid(x, y)
    assert CLUSTER.volume == pytest.approx(float(CLUSTER.thickness(X, Y).sum()) * step**2,
                                           rel=1e-4)  # fmt: skip
    assert len({(d.x, d.y) for d in CLUSTER.domes}) == 7
    assert all(math.hypot(d.x - 0.05, d.y) <= 0.012 for d in CLUSTER.domes)
    assert CLUSTER.domes == Cluster(0.05, 0.0, 0.012, 7, 5e-3, 0.2e-3, seed=3).domes
    assert CLUSTER.domes != Cluster(0.05, 0.0, 0.012, 7, 5e-3, 0.2e-3, seed=4).domes


def test_strip_lies_along_its_angle() -> None:
    c, s = math.cos(STRIP.angle), math.sin(STRIP.angle)
    along = STRIP.thickness(STRIP.x + 0.024 * c, STRIP.y + 0.024 * s)
    across = STRIP.thickness(STRIP.x - 0.006 * s, STRIP.y + 0.006 * c)
    assert float(along) > 0.0
    assert float(across) == 0.0


def test_filled_excess_sums_the_patches() -> None:
    patches = [DOME, STRIP, CLUSTER]
    m = filled_excess(0.2, 0.05, patches, 0.25e-3)
    assert (m.thickness >= 0.0).all()
    assert m.sigma is not None
    assert (m.sigma == 0.0).all()
    total = float(m.thickness.sum()) * 0.25e-3**2
    assert total == pytest.approx(sum(p.volume for p in patches), rel=1e-3)
    # Overlaps add: the dome's centre carries the strip's thickness there too.
    i, j = int(np.argmin(np.abs(m.y - DOME.y))), int(np.argmin(np.abs(m.x - DOME.x)))
    expected = DOME.thickness(m.x[j], m.y[i]) + STRIP.thickness(m.x[j], m.y[i])
    assert m.thickness[i, j] == pytest.approx(float(expected), rel=1e-12)


def test_grid_axes_are_centred_and_inside_the_part() -> None:
    x, y = grid_axes(0.25, 0.06, 7e-3)
    assert x[0] == -x[-1]
    assert y[0] == -y[-1]
    assert 0.125 - 7e-3 < x[-1] <= 0.125
    assert np.allclose(np.diff(x), 7e-3)
    assert 0.0 in x


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: Dome(0.0, 0.0, radius=0.0, height=1e-4), "radius"),
        (lambda: Dome(0.0, math.nan, radius=0.01, height=1e-4), "y"),
        (lambda: Strip(0.0, 0.0, 0.01, 0.02, 1e-4), "width"),
        (lambda: Cluster(0.0, 0.0, 0.01, 0, 1e-3, 1e-4), "count"),
        (lambda: Cluster(0.0, 0.0, 0.01, 2.5, 1e-3, 1e-4), "count"),
        (lambda: grid_axes(0.3, 0.06, 0.04), "spacing"),
        (lambda: filled_excess(0.3, 0.06, ["dome"], 1e-3), "patches"),  # type: ignore[list-item]
    ],
)
def test_bad_parameters_are_refused(make: object, name: str) -> None:
    with pytest.raises(InvalidParameterError) as err:
        make()  # type: ignore[operator]
    assert err.value.name == name
